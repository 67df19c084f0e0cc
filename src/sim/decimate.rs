//! Anti-aliased decimation ([`super::models::ImuRateModel::Decimated1khz`]): the IMU's internal
//! samples (physics, vibration and noise at a high rate) are low-passed by a zero-phase FIR and
//! every `factor`-th is kept, as a sensor's digital filter does before its output register.
//!
//! The filter is a Blackman-windowed sinc (hand-written: 20 lines, no filter-design crate needed)
//! centred on the output instant, so it adds no delay; at the ride's two ends the first and last
//! internal samples are repeated.

/// Number of FIR taps (odd: the filter is centred on the output sample).
pub const TAPS: usize = 201;
/// Cut-off as a fraction of the output rate (0.5 = the output's Nyquist frequency).
pub const CUTOFF_PER_OUTPUT_RATE: f64 = 0.43;

/// Channels filtered together (accelerometer x, y, z and gyroscope x, y, z).
pub type Channels = [f64; 6];

/// A streaming zero-phase FIR decimator.
#[derive(Debug, Clone)]
pub struct AntiAliasDecimator {
    taps: Vec<f64>,
    factor: usize,
    /// The last `TAPS` inputs, oldest first, as a ring from `head`.
    ring: Vec<Channels>,
    head: usize,
    /// Inputs pushed so far.
    pushed: usize,
    last: Channels,
}

/// Low-pass taps: a windowed sinc with cut-off `cutoff` (fraction of the input rate), unit DC gain.
pub fn low_pass_taps(cutoff: f64, taps: usize) -> Vec<f64> {
    let m = (taps - 1) as f64;
    let mut h: Vec<f64> = (0..taps)
        .map(|n| {
            let x = n as f64 - m / 2.0;
            let sinc = if x == 0.0 {
                2.0 * cutoff
            } else {
                (std::f64::consts::TAU * cutoff * x).sin() / (std::f64::consts::PI * x)
            };
            let phase = std::f64::consts::TAU * n as f64 / m;
            let blackman = 0.42 - 0.5 * phase.cos() + 0.08 * (2.0 * phase).cos();
            sinc * blackman
        })
        .collect();
    let sum: f64 = h.iter().sum();
    for v in &mut h {
        *v /= sum;
    }
    h
}

impl AntiAliasDecimator {
    /// Keeps every `factor`-th of the inputs, low-passed at [`CUTOFF_PER_OUTPUT_RATE`] of the
    /// output rate.
    pub fn new(factor: usize) -> Self {
        let factor = factor.max(1);
        AntiAliasDecimator {
            taps: low_pass_taps(CUTOFF_PER_OUTPUT_RATE / factor as f64, TAPS),
            factor,
            ring: vec![[0.0; 6]; TAPS],
            head: 0,
            pushed: 0,
            last: [0.0; 6],
        }
    }

    /// The decimation factor.
    pub fn factor(&self) -> usize {
        self.factor
    }

    /// Adds input `pushed` (0, 1, …); returns `(output index, value)` once an output's window is
    /// complete (input `k·factor` is output `k`, available `TAPS/2` inputs later).
    pub fn push(&mut self, x: Channels) -> Option<(usize, Channels)> {
        if self.pushed == 0 {
            // Rows before the start repeat the first one.
            self.ring.fill(x);
        }
        self.ring[self.head] = x;
        self.head = (self.head + 1) % TAPS;
        self.pushed += 1;
        self.last = x;
        let centre = (self.pushed - 1).checked_sub(TAPS / 2)?;
        (centre % self.factor == 0).then(|| (centre / self.factor, self.output()))
    }

    /// The outputs still waiting for inputs after the last one, the last input repeated; call
    /// once at the end.
    pub fn finish(&mut self) -> Vec<(usize, Channels)> {
        let Some(last_input) = self.pushed.checked_sub(1) else {
            return Vec::new();
        };
        let mut out = Vec::new();
        for _ in 0..TAPS / 2 {
            let x = self.last;
            let centre_before = self.pushed.checked_sub(TAPS / 2);
            if centre_before.is_some_and(|c| c > last_input) {
                break;
            }
            if let Some(o) = self.push(x) {
                if o.0 * self.factor <= last_input {
                    out.push(o);
                }
            }
        }
        out
    }

    fn output(&self) -> Channels {
        let mut y = [0.0; 6];
        for (m, tap) in self.taps.iter().enumerate() {
            let x = &self.ring[(self.head + m) % TAPS];
            for c in 0..6 {
                y[c] += tap * x[c];
            }
        }
        y
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_output_comes_out_once_in_order_and_a_constant_passes_unchanged() {
        for inputs in [1, 7, 100, 101, 250, 1001] {
            let mut d = AntiAliasDecimator::new(10);
            let mut outs: Vec<(usize, Channels)> = (0..inputs)
                .filter_map(|_| d.push([1.0, 2.0, 3.0, 4.0, 5.0, 6.0]))
                .collect();
            outs.extend(d.finish());
            let expected = (inputs - 1) / 10 + 1;
            assert_eq!(outs.len(), expected, "{inputs} inputs");
            for (k, (index, value)) in outs.iter().enumerate() {
                assert_eq!(*index, k);
                assert!((value[2] - 3.0).abs() < 1e-12, "{value:?}");
            }
        }
    }
}
