//! A fixed-capacity ring buffer (allocated once; pushing never allocates).

/// Fixed-capacity ring buffer; the oldest element is overwritten when full.
#[derive(Debug, Clone)]
pub(crate) struct Ring<T: Copy + Default> {
    /// Reserved whole at the start and filled as elements arrive: a short ride never touches (and
    /// so never pays the page faults of) the capacity it does not reach.
    data: Vec<T>,
    capacity: usize,
    head: usize,
    len: usize,
}

impl<T: Copy + Default> Ring<T> {
    /// A ring holding at most `capacity` (≥ 1) elements.
    pub(crate) fn new(capacity: usize) -> Self {
        let capacity = capacity.max(1);
        Ring {
            data: Vec::with_capacity(capacity),
            capacity,
            head: 0,
            len: 0,
        }
    }

    /// Appends, overwriting the oldest element when full.
    #[inline]
    pub(crate) fn push(&mut self, value: T) {
        // No division on the hot path: indices wrap by one comparison.
        let cap = self.capacity;
        let mut idx = self.head + self.len;
        if idx >= cap {
            idx -= cap;
        }
        if idx == self.data.len() {
            self.data.push(value);
        } else {
            self.data[idx] = value;
        }
        if self.len < cap {
            self.len += 1;
        } else {
            self.head += 1;
            if self.head == cap {
                self.head = 0;
            }
        }
    }

    /// Number of stored elements.
    pub(crate) fn len(&self) -> usize {
        self.len
    }

    /// Removes everything (keeps the allocation).
    pub(crate) fn clear(&mut self) {
        self.head = 0;
        self.len = 0;
    }

    /// The `i`-th oldest element (0 = oldest).
    #[inline]
    pub(crate) fn get(&self, i: usize) -> Option<&T> {
        if i < self.len {
            let mut idx = self.head + i;
            if idx >= self.capacity {
                idx -= self.capacity;
            }
            Some(&self.data[idx])
        } else {
            None
        }
    }

    /// The newest element.
    pub(crate) fn last(&self) -> Option<&T> {
        if self.len == 0 {
            None
        } else {
            self.get(self.len - 1)
        }
    }

    /// Elements from oldest to newest.
    pub(crate) fn iter(&self) -> impl DoubleEndedIterator<Item = &T> + '_ {
        (0..self.len).map(move |i| &self.data[(self.head + i) % self.capacity])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn overwrites_oldest_when_full() {
        let mut r = Ring::new(3);
        for v in 1..=5 {
            r.push(v);
        }
        assert_eq!(r.len(), 3);
        assert_eq!(r.iter().copied().collect::<Vec<_>>(), vec![3, 4, 5]);
        assert_eq!(r.last(), Some(&5));
        assert_eq!(r.get(0), Some(&3));
        assert_eq!(r.get(3), None);
        r.clear();
        assert_eq!(r.len(), 0);
        assert_eq!(r.last(), None);
    }

    #[test]
    fn a_ring_cleared_before_it_filled_reuses_what_it_holds() {
        let mut r = Ring::new(4);
        r.push(1);
        r.push(2);
        r.clear();
        for v in 10..=15 {
            r.push(v);
        }
        assert_eq!(r.iter().copied().collect::<Vec<_>>(), vec![12, 13, 14, 15]);
        assert_eq!((r.get(0), r.get(3), r.get(4)), (Some(&12), Some(&15), None));
    }
}
