//! Sway analysis of pedalling windows (paper §3.2, eq. 6; the paper calls the sway "tip-steer").
//!
//! While pedalling, the bike rolls and steers at the cadence frequency; both rotations are about
//! axes in the bike x–z plane. Each window of `sway_window_s` gives:
//! - the complex DFT amplitude `c ∈ ℂ³` of the gyroscope at the cadence (mean removed, Hann window,
//!   phase integrated from the cadence channel over the actual timestamps). `Re c` and `Im c` both
//!   lie in the bike x–z plane whatever the roll/steer phase (robust method);
//! - the paper's eq. 6 vector `ϑ_j = Σ_k |ω_kj · cos(2π k F_cad / F_s)|` with the sign variant
//!   (of four) whose projected gyroscope signal has the largest amplitude (paper method).

use crate::frame::Vec3;

/// One gyroscope sample inside a window.
#[derive(Debug, Clone, Copy, Default)]
struct SwaySample {
    time_s: f64,
    gyroscope_dps: [f64; 3],
    cadence_rpm: f64,
}

/// The result of one complete window.
#[derive(Debug, Clone, Copy)]
pub(crate) struct SwayWindow {
    /// First sample time, s.
    pub start_s: f64,
    /// Last sample time, s.
    pub end_s: f64,
    /// Real part of the cadence-frequency amplitude, deg/s.
    pub re: Vec3,
    /// Imaginary part of the cadence-frequency amplitude, deg/s.
    pub im: Vec3,
    /// Paper eq. 6 vector with the chosen sign variant.
    pub sway_paper: Vec3,
    /// Mean gyroscope, deg/s (raw, bias not removed).
    pub mean_gyroscope_dps: Vec3,
    /// Mean accelerometer, m/s² (raw).
    pub mean_accelerometer_mps2: Vec3,
    /// Relative cadence variation (max − min) / mean.
    pub cadence_variation: f64,
}

/// Collects pedalling samples into windows.
#[derive(Debug, Clone)]
pub(crate) struct SwayAccumulator {
    buffer: Vec<SwaySample>,
    capacity: usize,
    acc_sum: Vec3,
}

impl SwayAccumulator {
    /// Preallocates a window of `capacity` samples.
    pub(crate) fn new(capacity: usize) -> Self {
        SwayAccumulator {
            buffer: Vec::with_capacity(capacity),
            capacity,
            acc_sum: Vec3::zeros(),
        }
    }

    /// Drops the current window.
    pub(crate) fn restart(&mut self) {
        self.buffer.clear();
        self.acc_sum = Vec3::zeros();
    }

    /// Adds a pedalling sample; returns a finished window when `window_s` is covered.
    #[inline]
    pub(crate) fn push(
        &mut self,
        time_s: f64,
        accelerometer_mps2: &[f64; 3],
        gyroscope_dps: &[f64; 3],
        cadence_rpm: f64,
        window_s: f64,
    ) -> Option<SwayWindow> {
        if self.buffer.len() >= self.capacity {
            // Sample rate above the buffer sizing: the window cannot be analysed whole.
            self.restart();
        }
        self.buffer.push(SwaySample {
            time_s,
            gyroscope_dps: *gyroscope_dps,
            cadence_rpm,
        });
        self.acc_sum += Vec3::new(
            accelerometer_mps2[0],
            accelerometer_mps2[1],
            accelerometer_mps2[2],
        );
        let start = self.buffer[0].time_s;
        if time_s - start >= window_s && self.buffer.len() >= 16 {
            let w = self.analyse();
            self.restart();
            Some(w)
        } else {
            None
        }
    }

    fn strongest_line(&self, mean: &Vec3, start_s: f64, duration: f64) -> (Vec3, Vec3) {
        let mut best = (0.0, Vec3::zeros(), Vec3::zeros());
        for step in 0..=30 {
            let f = 0.5 + 0.05 * f64::from(step);
            let (mut re, mut im, mut wsum) = (Vec3::zeros(), Vec3::zeros(), 0.0);
            for s in &self.buffer {
                let g =
                    Vec3::new(s.gyroscope_dps[0], s.gyroscope_dps[1], s.gyroscope_dps[2]) - mean;
                let x = s.time_s - start_s;
                let hann = 0.5 * (1.0 - (std::f64::consts::TAU * x / duration).cos());
                let (sin, cos) = (std::f64::consts::TAU * f * x).sin_cos();
                re += g * (hann * cos);
                im -= g * (hann * sin);
                wsum += hann;
            }
            let power = re.norm_squared() + im.norm_squared();
            if power > best.0 && wsum > 0.0 {
                best = (power, re * (2.0 / wsum), im * (2.0 / wsum));
            }
        }
        (best.1, best.2)
    }

    fn analyse(&self) -> SwayWindow {
        let n = self.buffer.len();
        let nf = n as f64;
        let start_s = self.buffer[0].time_s;
        let end_s = self.buffer[n - 1].time_s;
        let duration = (end_s - start_s).max(1e-9);
        let mut mean = Vec3::zeros();
        let (mut cmin, mut cmax, mut csum) = (f64::INFINITY, f64::NEG_INFINITY, 0.0);
        for s in &self.buffer {
            mean += Vec3::new(s.gyroscope_dps[0], s.gyroscope_dps[1], s.gyroscope_dps[2]);
            cmin = cmin.min(s.cadence_rpm);
            cmax = cmax.max(s.cadence_rpm);
            csum += s.cadence_rpm;
        }
        mean /= nf;
        let cadence_mean = csum / nf;

        // Robust: complex amplitude at the (time-varying) cadence, Hann-weighted, actual times.
        let mut re = Vec3::zeros();
        let mut im = Vec3::zeros();
        // Phasors advanced by small rotations instead of three trigonometric calls per sample:
        // e^{iδ} ≈ 1 − δ²/2 + δ⁴/24 + i(δ − δ³/6) (error δ⁵/120 ≈ 3·10⁻⁸ per step at 100 Hz).
        let advance = |c: &mut f64, s: &mut f64, delta: f64| {
            let d2 = delta * delta;
            let (dc, ds) = (1.0 - d2 * (0.5 - d2 / 24.0), delta * (1.0 - d2 / 6.0));
            let (c0, s0) = (*c, *s);
            *c = c0 * dc - s0 * ds;
            *s = s0 * dc + c0 * ds;
        };
        let (mut cad_cos, mut cad_sin) = (1.0_f64, 0.0_f64);
        let (mut hann_cos, mut hann_sin) = (1.0_f64, 0.0_f64);
        let mut prev_t = start_s;
        let mut wsum = 0.0;
        // Paper eq. 6: k index and the window's mean sample rate F_s, mean cadence F_cad.
        let fs = (nf - 1.0) / duration;
        let fcad = cadence_mean / 60.0;
        let (step_sin, step_cos) = (std::f64::consts::TAU * fcad / fs).sin_cos();
        let (mut paper_cos, mut paper_sin) = (1.0_f64, 0.0_f64);
        let mut paper = Vec3::zeros();
        for s in self.buffer.iter() {
            let g = Vec3::new(s.gyroscope_dps[0], s.gyroscope_dps[1], s.gyroscope_dps[2]) - mean;
            let dt = s.time_s - prev_t;
            prev_t = s.time_s;
            advance(
                &mut cad_cos,
                &mut cad_sin,
                std::f64::consts::TAU * (s.cadence_rpm / 60.0) * dt,
            );
            advance(
                &mut hann_cos,
                &mut hann_sin,
                std::f64::consts::TAU * dt / duration,
            );
            let hann = 0.5 * (1.0 - hann_cos);
            re += g * (hann * cad_cos);
            im -= g * (hann * cad_sin);
            wsum += hann;
            let c = paper_cos;
            paper += Vec3::new((g.x * c).abs(), (g.y * c).abs(), (g.z * c).abs());
            let (c0, s0) = (paper_cos, paper_sin);
            paper_cos = c0 * step_cos - s0 * step_sin;
            paper_sin = s0 * step_cos + c0 * step_sin;
        }
        let scale = if wsum > 0.0 { 2.0 / wsum } else { 0.0 };
        re *= scale;
        im *= scale;
        if cadence_mean <= 0.0 {
            // No cadence channel: the sway frequency is the strongest line of the gyroscope
            // spectrum between 0.5 and 2 Hz (roll and steer/yaw are in the bike x–z plane at any
            // frequency).
            let (r, i) = self.strongest_line(&mean, start_s, duration);
            re = r;
            im = i;
        }

        // Paper §3.2: four sign variants; the one whose projected signal has the largest
        // amplitude (variance) is the sway vector.
        let variants = [
            Vec3::new(paper.x, paper.y, paper.z),
            Vec3::new(-paper.x, paper.y, paper.z),
            Vec3::new(paper.x, -paper.y, paper.z),
            Vec3::new(paper.x, paper.y, -paper.z),
        ];
        let mut energy = [0.0_f64; 4];
        for s in &self.buffer {
            let g = Vec3::new(s.gyroscope_dps[0], s.gyroscope_dps[1], s.gyroscope_dps[2]) - mean;
            for (e, v) in energy.iter_mut().zip(variants.iter()) {
                let p = v.dot(&g);
                *e += p * p;
            }
        }
        let mut best = 0;
        for i in 1..4 {
            if energy[i] > energy[best] {
                best = i;
            }
        }
        SwayWindow {
            start_s,
            end_s,
            re,
            im,
            sway_paper: variants[best],
            mean_gyroscope_dps: mean,
            mean_accelerometer_mps2: self.acc_sum / nf,
            cadence_variation: if cadence_mean > 0.0 {
                (cmax - cmin) / cadence_mean
            } else {
                0.0
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A sway at a known cadence about two known axes with a phase shift between them: the
    /// complex amplitude spans exactly their plane, and the paper vector picks the right signs.
    #[test]
    fn sinusoidal_sway_at_cadence_gives_its_plane() {
        let roll_axis = Vec3::new(0.6, 0.0, 0.8); // unit
        let steer_axis = Vec3::new(-0.8, 0.0, 0.6); // unit, ⊥ roll_axis, both ⊥ y
        let cadence_rpm = 60.0;
        let mut acc = SwayAccumulator::new(1000);
        let bias = Vec3::new(2.0, -3.0, 1.0);
        let mut out = None;
        for k in 0..400 {
            let t = k as f64 * 0.01 + 0.001 * ((k * 7 % 5) as f64); // jittered times
            let ph = std::f64::consts::TAU * t;
            let g = roll_axis * (10.0 * ph.cos()) + steer_axis * (4.0 * (ph + 1.2).cos()) + bias;
            if let Some(w) = acc.push(t, &[0.0, 0.0, 9.81], &[g.x, g.y, g.z], cadence_rpm, 3.0) {
                out = Some(w);
                break;
            }
        }
        let w = out.expect("a window");
        assert!(w.end_s - w.start_s >= 3.0);
        // Both parts lie in the x–z plane: no y content.
        assert!(w.re.y.abs() < 0.05 * w.re.norm(), "{:?}", w.re);
        assert!(w.im.y.abs() < 0.05 * w.im.norm().max(1.0), "{:?}", w.im);
        // Amplitude of the roll component ≈ 10 deg/s: |c|² = 10² + 4².
        let amp2 = w.re.norm_squared() + w.im.norm_squared();
        assert!(
            (amp2.sqrt() - (100.0f64 + 16.0).sqrt()).abs() < 0.6,
            "{amp2}"
        );
        assert!((w.mean_gyroscope_dps - bias).norm() < 0.3);
        // Paper vector: the dominant roll axis signs (x and z same sign).
        let ts = w.sway_paper.normalize();
        assert!(ts.x * ts.z > 0.0, "{ts:?}");
        assert!(ts.y.abs() < 0.1);
    }
}
