//! The rider-driven sway model ([`super::models::SwayModel::RiderDriven`]): the rider moves roll and
//! steer directly at the cadence, on top of the balanced bicycle's own motion.
//!
//! Roll `φ_s = L·A_φ·sin(θ)` and steer `δ_s = L·A_δ(v)·sin(θ − lag)`, θ the crank angle plus a
//! rider phase, L the pedalling level (0–1, ramping with a 0.5 s time constant). The steer
//! amplitude is chosen so the yaw rate it produces through the steering kinematics,
//! `ψ' = (v·δ + c·δ')·cos λ / w`, has the drawn amplitude: `A_δ = Y·w / (cos λ·√(v² + (c·ω)²))`,
//! at most 6°.

use super::rng::Rng;

/// Largest steer amplitude the model asks of a rider, rad.
const MAX_STEER_AMPLITUDE_RAD: f64 = 6.0 * std::f64::consts::PI / 180.0;

/// One rider's drawn sway.
#[derive(Debug, Clone, Copy)]
pub(crate) struct RiderSway {
    /// Roll amplitude, rad (0.4–1.5°).
    pub roll_amplitude_rad: f64,
    /// Amplitude of the yaw rate the steering produces, rad/s (2–8 °/s).
    pub yaw_rate_amplitude_rps: f64,
    /// Steer lag behind roll, rad (30–120°).
    pub steer_lag_rad: f64,
    phase_rad: f64,
}

/// Angle, rate and acceleration of one sway component.
pub(crate) type Motion = [f64; 3];

impl RiderSway {
    /// Draws a rider.
    pub fn draw(rng: &mut Rng) -> Self {
        RiderSway {
            roll_amplitude_rad: rng.uniform(0.4, 1.5_f64).to_radians(),
            yaw_rate_amplitude_rps: rng.uniform(2.0, 8.0_f64).to_radians(),
            steer_lag_rad: rng.uniform(30.0, 120.0_f64).to_radians(),
            phase_rad: rng.uniform(0.0, std::f64::consts::TAU),
        }
    }

    /// Steer amplitude at a speed and cadence (crank rate `omega_rps`), rad, for a bicycle of
    /// `wheelbase_m`, `trail_m`, steer axis tilt `tilt_rad`.
    pub fn steer_amplitude_rad(
        &self,
        speed_mps: f64,
        omega_rps: f64,
        geometry: (f64, f64, f64),
    ) -> f64 {
        let (wheelbase_m, trail_m, tilt_rad) = geometry;
        let gain = tilt_rad.cos() * speed_mps.hypot(trail_m * omega_rps) / wheelbase_m;
        if gain <= 1e-9 {
            return 0.0;
        }
        (self.yaw_rate_amplitude_rps / gain).min(MAX_STEER_AMPLITUDE_RAD)
    }

    /// Roll and steer sway (ISO roll sign = paper's; steer in the paper's sign, positive right),
    /// each as (angle, rate, acceleration), at crank angle `crank_rad` turning at `omega_rps`,
    /// pedalling level `level` changing at `level_rate` per s, steer amplitude `steer_rad`.
    pub fn at(
        &self,
        crank_rad: f64,
        omega_rps: f64,
        level: f64,
        level_rate: f64,
        steer_rad: f64,
    ) -> (Motion, Motion) {
        let wave = |amplitude: f64, phase: f64| -> Motion {
            let (s, c) = (crank_rad + phase).sin_cos();
            [
                level * amplitude * s,
                level_rate * amplitude * s + level * amplitude * omega_rps * c,
                2.0 * level_rate * amplitude * omega_rps * c
                    - level * amplitude * omega_rps * omega_rps * s,
            ]
        };
        (
            wave(self.roll_amplitude_rad, self.phase_rad),
            wave(steer_rad, self.phase_rad - self.steer_lag_rad),
        )
    }
}
