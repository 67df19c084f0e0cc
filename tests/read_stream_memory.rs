//! Streaming the canonical CSV holds a bounded amount of memory, whatever the ride's length: the
//! peak of live heap bytes (a counting allocator) is the same for 50,000 rows and for 500,000.

use std::alloc::{GlobalAlloc, Layout, System};
use std::io::Read;
use std::sync::atomic::{AtomicUsize, Ordering};

use veloframe::read::{stream_ride, StreamOptions};

struct Counting;

static LIVE: AtomicUsize = AtomicUsize::new(0);
static PEAK: AtomicUsize = AtomicUsize::new(0);

// SAFETY: forwards to the system allocator, only counting sizes.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let live = LIVE.fetch_add(layout.size(), Ordering::Relaxed) + layout.size();
        PEAK.fetch_max(live, Ordering::Relaxed);
        // SAFETY: same layout as asked.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        LIVE.fetch_sub(layout.size(), Ordering::Relaxed);
        // SAFETY: allocated above with this layout.
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

/// A canonical CSV of `rows` rows, made as it is read (never held whole).
struct Generated {
    rows: u64,
    next: u64,
    pending: Vec<u8>,
    at: usize,
}

impl Read for Generated {
    fn read(&mut self, out: &mut [u8]) -> std::io::Result<usize> {
        if self.at == self.pending.len() {
            self.pending.clear();
            self.at = 0;
            if self.next == 0 {
                self.pending.extend_from_slice(
                    b"time_s,acc_x_mps2,acc_y_mps2,acc_z_mps2,gyro_x_dps,gyro_y_dps,gyro_z_dps,speed_mps\n",
                );
            }
            while self.pending.len() < 8192 && self.next < self.rows {
                let k = self.next;
                let line = format!(
                    "{},0.{k},-0.25,9.81,0.5,-1.5,{},5.5\n",
                    k as f64 * 0.01,
                    k % 7
                );
                self.pending.extend_from_slice(line.as_bytes());
                self.next += 1;
            }
        }
        let n = out.len().min(self.pending.len() - self.at);
        out[..n].copy_from_slice(&self.pending[self.at..self.at + n]);
        self.at += n;
        Ok(n)
    }
}

fn peak_bytes(rows: u64, threads: usize) -> usize {
    let input = Generated {
        rows,
        next: 0,
        pending: Vec::new(),
        at: 0,
    };
    let options = StreamOptions {
        threads,
        chunk_bytes: 256 * 1024,
    };
    let mut count = 0u64;
    let before = LIVE.load(Ordering::Relaxed);
    PEAK.store(before, Ordering::Relaxed);
    let summary = stream_ride(input, "generated.csv", &options, &mut |_| count += 1).unwrap();
    assert_eq!(summary.samples, rows);
    assert_eq!(count, rows);
    PEAK.load(Ordering::Relaxed) - before
}

#[test]
fn peak_memory_does_not_grow_with_the_number_of_rows() {
    for threads in [1, 2] {
        let short = peak_bytes(50_000, threads);
        let long = peak_bytes(500_000, threads);
        // 500,000 rows are 30 MB of text and 56 MB of samples: none of it may be held.
        assert!(long < 8 << 20, "{threads} threads: peak {long} bytes");
        assert!(
            long < short + short / 4 + (256 << 10),
            "{threads} threads: {short} bytes for 50,000 rows, {long} for 500,000"
        );
    }
}
