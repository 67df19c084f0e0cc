//! What each ride draws for its rider: the pedalling sway torques and phases, the cadence offset and
//! the suspension fork's stiffness, and the cadence a rider chooses at a speed.

use super::rng::Rng;

/// The rider (and fork) of one ride.
#[derive(Debug, Clone, Copy)]
pub(crate) struct RiderDraws {
    /// Pedalling roll torque at typical sway, N·m (scaled by the scenario's `sway_scale`).
    pub pedal_roll_base_nm: f64,
    /// Pedalling steer torque at typical sway, N·m.
    pub pedal_steer_base_nm: f64,
    /// Phase of the roll torque to the crank, rad.
    pub pedal_roll_phase: f64,
    /// Phase of the steer torque to the crank, rad.
    pub pedal_steer_phase: f64,
    /// This rider's cadence offset from the typical one, rpm.
    pub cadence_offset_rpm: f64,
    /// Suspension fork: nose-down dip per m/s² of braking, rad (0 without a fork).
    pub fork_dip_per_mps2: f64,
    /// Suspension fork: bob amplitude at twice the cadence, rad (0 without a fork).
    pub fork_bob_rad: f64,
}

impl RiderDraws {
    /// The draws in their fixed order from the rider stream. The fork's numbers come from `rng`
    /// when the scenario has a fork (`scenario_fork`); a fork only the model set adds
    /// (`model_fork`) draws them from `extra` instead, so the rider stream is never shifted.
    pub fn draw(
        sway_scale: f64,
        scenario_fork: bool,
        model_fork: Option<bool>,
        rng: &mut Rng,
        extra: &mut Rng,
    ) -> Self {
        let sway = sway_scale.max(0.0);
        let pedal_roll_base_nm = sway * rng.uniform(2.0, 5.0);
        let pedal_steer_base_nm = sway * rng.uniform(0.1, 0.25);
        let pedal_roll_phase = rng.uniform(0.0, std::f64::consts::TAU);
        let pedal_steer_phase = pedal_roll_phase + rng.uniform(-2.0, 2.0);
        let cadence_offset_rpm = rng.gaussian(6.0);
        let fork = |r: &mut Rng| {
            (
                r.uniform(0.6, 1.0_f64).to_radians(),
                r.uniform(0.1, 0.25_f64).to_radians(),
            )
        };
        let drawn = if scenario_fork { fork(rng) } else { (0.0, 0.0) };
        let (fork_dip_per_mps2, fork_bob_rad) = match model_fork {
            None => drawn,
            Some(false) => (0.0, 0.0),
            Some(true) if scenario_fork => drawn,
            Some(true) => fork(extra),
        };
        RiderDraws {
            pedal_roll_base_nm,
            pedal_steer_base_nm,
            pedal_roll_phase,
            pedal_steer_phase,
            cadence_offset_rpm,
            fork_dip_per_mps2,
            fork_bob_rad,
        }
    }
}

/// Cadence a rider chooses at a speed: ~24 rpm at 5 km/h to ~80 rpm at 30 km/h, plus the rider's
/// own offset.
pub(crate) fn preferred_cadence_rpm(speed_mps: f64, rider_offset_rpm: f64) -> f64 {
    let kmh = speed_mps * 3.6;
    (24.0 + (kmh - 5.0) * (80.0 - 24.0) / 25.0 + rider_offset_rpm).clamp(20.0, 110.0)
}
