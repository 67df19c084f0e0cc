//! Road vibration models ([`super::models::VibrationModel`]): an additive specific force and a
//! little angular rate at the sensor.
//!
//! - speed-proportional (the baseline): broadband, σ = `road_roughness_per_mps`·v vertically
//!   (0.4σ forward, 0.3σ sideways) plus a wheel-rate component 0.3σ·sin(wheel angle);
//! - white: independent Gaussian samples, vertical rms `R`·min(v/5 m/s, 1);
//! - band-limited: the same rms, white noise through a resonant band-pass biquad (centre 8–30 Hz,
//!   Q 1–3), normalised to unit rms.
//!
//! In the white and band-limited models the angular vibration is white, 0.5/1.0/0.3 °/s per m/s²
//! of the current vertical rms about x/y/z.

use super::rng::Rng;
use crate::frame::Vec3;

/// Speed from which the white and band-limited models reach their full rms, m/s.
pub const FULL_VIBRATION_SPEED_MPS: f64 = 5.0;

/// A resonant band-pass filter (RBJ cookbook, 0 dB peak), scaled so white noise of unit variance
/// comes out with unit variance.
#[derive(Debug, Clone, Copy)]
pub struct BandPass {
    b: [f64; 3],
    a: [f64; 2],
    gain: f64,
}

/// One channel's filter memory (direct form I).
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct Memory {
    x: [f64; 2],
    y: [f64; 2],
}

impl BandPass {
    /// A band-pass at `centre_hz` with quality factor `q`, for samples at `rate_hz`.
    pub fn new(centre_hz: f64, q: f64, rate_hz: f64) -> Self {
        let w0 = std::f64::consts::TAU * centre_hz / rate_hz;
        let alpha = w0.sin() / (2.0 * q);
        let a0 = 1.0 + alpha;
        let mut filter = BandPass {
            b: [alpha / a0, 0.0, -alpha / a0],
            a: [-2.0 * w0.cos() / a0, (1.0 - alpha) / a0],
            gain: 1.0,
        };
        // Output variance for unit white input = Σ h[n]² (the impulse response's energy).
        let mut memory = Memory::default();
        let mut energy = 0.0;
        for n in 0..200_000 {
            let h = filter.step(&mut memory, if n == 0 { 1.0 } else { 0.0 });
            energy += h * h;
            if n > 1000 && h.abs() < 1e-12 && memory.y[1].abs() < 1e-12 {
                break;
            }
        }
        filter.gain = 1.0 / energy.sqrt().max(1e-12);
        filter
    }

    fn step(&self, m: &mut Memory, x: f64) -> f64 {
        let y = self.b[0] * x + self.b[1] * m.x[0] + self.b[2] * m.x[1]
            - self.a[0] * m.y[0]
            - self.a[1] * m.y[1];
        m.x = [x, m.x[0]];
        m.y = [y, m.y[0]];
        y
    }
}

/// The road vibration of one ride.
#[derive(Debug, Clone)]
pub(crate) enum Vibration {
    SpeedProportional {
        roughness_per_mps: f64,
    },
    White {
        rms_mps2: f64,
    },
    BandLimited {
        rms_mps2: f64,
        filter: BandPass,
        memory: [Memory; 3],
    },
}

impl Vibration {
    /// The rms the white and band-limited models apply at `speed_mps`, m/s² (vertical).
    fn rms_at(rms_mps2: f64, speed_mps: f64) -> f64 {
        rms_mps2 * (speed_mps / FULL_VIBRATION_SPEED_MPS).clamp(0.0, 1.0)
    }

    /// A band-limited model at `rate_hz` (the physics rate).
    pub fn band_limited(rms_mps2: f64, centre_hz: f64, q: f64, rate_hz: f64) -> Self {
        Vibration::BandLimited {
            rms_mps2,
            filter: BandPass::new(centre_hz, q, rate_hz),
            memory: [Memory::default(); 3],
        }
    }

    /// The next sample: (specific force m/s², angular rate °/s), bike frame.
    pub fn sample(&mut self, speed_mps: f64, wheel_phase_rad: f64, rng: &mut Rng) -> (Vec3, Vec3) {
        match self {
            Vibration::SpeedProportional { roughness_per_mps } => {
                let sigma = *roughness_per_mps * speed_mps;
                let force = Vec3::new(
                    rng.gaussian(0.4 * sigma),
                    rng.gaussian(0.3 * sigma),
                    rng.gaussian(sigma) + 0.3 * sigma * wheel_phase_rad.sin(),
                );
                let rate = Vec3::new(
                    rng.gaussian(0.5 * sigma),
                    rng.gaussian(1.0 * sigma),
                    rng.gaussian(0.3 * sigma),
                );
                (force, rate)
            }
            Vibration::White { rms_mps2 } => {
                let sigma = Self::rms_at(*rms_mps2, speed_mps);
                let force = Vec3::new(
                    rng.gaussian(0.4 * sigma),
                    rng.gaussian(0.3 * sigma),
                    rng.gaussian(sigma),
                );
                (force, angular(sigma, rng))
            }
            Vibration::BandLimited {
                rms_mps2,
                filter,
                memory,
            } => {
                let sigma = Self::rms_at(*rms_mps2, speed_mps);
                let scale = [0.4, 0.3, 1.0];
                let force = Vec3::from_fn(|i, _| {
                    let unit = filter.gain * filter.step(&mut memory[i], rng.normal());
                    scale[i] * sigma * unit
                });
                (force, angular(sigma, rng))
            }
        }
    }
}

fn angular(sigma: f64, rng: &mut Rng) -> Vec3 {
    Vec3::new(
        rng.gaussian(0.5 * sigma),
        rng.gaussian(1.0 * sigma),
        rng.gaussian(0.3 * sigma),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn band_pass_has_unit_gain_for_white_noise() {
        let filter = BandPass::new(15.0, 2.0, 1000.0);
        let mut memory = Memory::default();
        let mut rng = Rng::new(4);
        let n = 200_000;
        let sum2: f64 = (0..n)
            .map(|_| (filter.gain * filter.step(&mut memory, rng.normal())).powi(2))
            .sum();
        let rms = (sum2 / n as f64).sqrt();
        assert!((rms - 1.0).abs() < 0.02, "rms {rms}");
    }
}
