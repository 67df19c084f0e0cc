//! Evidence kept per block of time, for delete-one-block jackknife covariances.
//!
//! Events close in time share errors that their scatter does not show: a grade change, the bike
//! pitching over a crest, a gust, the rider's posture, a stretch of rough road. A covariance that
//! treats every event as independent is then too small. Summing the events per block of
//! [`BLOCK_S`] and leaving out one block at a time gives a covariance that holds whatever the
//! errors within a block share; the number of blocks gives its degrees of freedom.

use std::ops::{Add, Sub};

/// Length of a block, s: longer than the errors that neighbouring events share, and short enough
/// that a 15-minute ride has about fifteen blocks.
pub(crate) const BLOCK_S: f64 = 60.0;
/// Most blocks kept: beyond, neighbours merge pairwise and the block length doubles (the memory
/// of a long ride stays bounded).
const MAX_BLOCKS: usize = 64;
/// Fewest blocks for a jackknife.
pub(crate) const MIN_BLOCKS: usize = 5;

/// Sums of some evidence `T` per block of time, oldest first.
#[derive(Debug, Clone)]
pub(crate) struct Blocks<T> {
    /// Start time (s) and sum of each block.
    blocks: Vec<(f64, T)>,
    block_s: f64,
}

impl<T> Default for Blocks<T> {
    fn default() -> Self {
        Blocks {
            blocks: Vec::new(),
            block_s: BLOCK_S,
        }
    }
}

impl<T: Copy + Default + Add<Output = T> + Sub<Output = T>> Blocks<T> {
    /// Adds an event that started at `time_s` (times never decrease).
    pub(crate) fn add(&mut self, time_s: f64, value: &T) {
        let open = self
            .blocks
            .last()
            .is_some_and(|(t0, _)| time_s < t0 + self.block_s);
        if !open {
            self.blocks.push((time_s, T::default()));
        }
        if let Some((_, sum)) = self.blocks.last_mut() {
            *sum = *sum + *value;
        }
        if self.blocks.len() > MAX_BLOCKS {
            self.blocks = self
                .blocks
                .chunks(2)
                .map(|c| (c[0].0, c.iter().fold(T::default(), |a, (_, b)| a + *b)))
                .collect();
            self.block_s *= 2.0;
        }
    }

    /// Number of blocks.
    pub(crate) fn len(&self) -> usize {
        self.blocks.len()
    }

    /// The total minus each block in turn.
    pub(crate) fn leave_one_out<'a>(&'a self, total: &'a T) -> impl Iterator<Item = T> + 'a {
        self.blocks.iter().map(move |(_, b)| *total - *b)
    }
}

/// The jackknife variance of a scalar from its leave-one-block-out values,
/// `(B−1)/B Σ (θ_b − θ̄)²`, and B (one pass, no allocation); `None` for fewer than two values.
pub(crate) fn jackknife_variance(values: impl Iterator<Item = f64>) -> Option<(f64, usize)> {
    let (mut n, mut sum, mut sum2) = (0usize, 0.0, 0.0);
    for v in values {
        n += 1;
        sum += v;
        sum2 += v * v;
    }
    if n < 2 {
        return None;
    }
    let b = n as f64;
    let mean = sum / b;
    Some(((sum2 - mean * sum).max(0.0) * (b - 1.0) / b, n))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn events_sum_per_block_and_blocks_merge_beyond_the_limit() {
        let mut b = Blocks::<f64>::default();
        for i in 0..(BLOCK_S as usize * 3) {
            b.add(i as f64, &1.0);
        }
        assert_eq!(b.len(), 3);
        let total = BLOCK_S * 3.0;
        let out: Vec<f64> = b.leave_one_out(&total).collect();
        assert_eq!(out, vec![2.0 * BLOCK_S; 3]);
        for i in 0..(BLOCK_S as usize * (MAX_BLOCKS + 1)) {
            b.add(BLOCK_S * 3.0 + i as f64, &1.0);
        }
        assert!(b.len() <= MAX_BLOCKS, "{} blocks", b.len());
    }

    #[test]
    fn the_jackknife_of_a_mean_is_the_variance_of_the_mean() {
        // θ_b = mean without block b; for blocks of equal size the jackknife gives s²/B.
        let x = [1.0, 2.0, 4.0, 7.0, 11.0];
        let sum: f64 = x.iter().sum();
        let loo: Vec<f64> = x.iter().map(|v| (sum - v) / 4.0).collect();
        assert!(jackknife_variance([1.0].into_iter()).is_none());
        let mean = sum / 5.0;
        let s2 = x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / 4.0;
        let (v, n) = jackknife_variance(loo.into_iter()).unwrap();
        assert_eq!(n, 5);
        assert!((v - s2 / 5.0).abs() < 1e-12);
    }
}
