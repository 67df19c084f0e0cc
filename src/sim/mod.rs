//! The ride simulator: e-bike rides with a known mounting, biases and events (ground truth).
//!
//! [`simulate`] turns a [`Scenario`] and a seed into sensor [`Sample`](crate::Sample)s and their
//! [`Truth`]; [`simulate_with_states`] also returns the true kinematic state of every row
//! ([`RideState`]). The physical model is described in `docs/simulator.md`:
//! - lateral dynamics (`lateral.rs`): the linearised Whipple–Carvallo benchmark bicycle
//!   ([`bicycle`]), balanced by a speed-scheduled steer-torque rider ([`rider`]), perturbed by
//!   cadence-locked pedalling torques, integrated with RK4 at ≤ 5 ms steps; kinematic (foot down)
//!   below walking speed;
//! - longitudinal plan ([`route`]) and road ([`grade`]): stops, ride-offs, cruising, coasting,
//!   braking, bends, grades up to ±8 %;
//! - sensors ([`sensors`]): BMI160-like IMU at a lever arm and mounting, reed-switch wheel and crank
//!   sensors, barometer;
//! - physics variants ([`models`]): alternative models for each effect (sway, vibration, fork,
//!   lever arm, biases, 1 kHz sampling with decimation, GPS speed, a handlebar sensor ahead of the
//!   steer axis, grade changes, pitching), chosen per scenario, by name ([`variants`]) or per seed.
//!
//! Frames: the bike frame (BF) is ISO 8855 (x forward along the road, y left, z up) attached to the
//! rear frame, so it rolls with the lean and pitches with the road (and with the fork's dip). The
//! world frame is x east, y north, z up. The reference point is the rear wheel's contact point.

pub mod bicycle;
pub mod decimate;
pub mod gps;
pub mod grade;
mod kinematics;
mod lateral;
pub mod models;
pub mod mount;
mod output;
mod phone;
mod physics;
mod pitch;
pub mod rider;
mod rider_draws;
pub mod rng;
pub mod route;
pub mod scenario;
pub mod sensors;
mod sway;
mod truth;
pub mod vibration;

pub use models::{variants, ModelChoice, ModelDraws, Models, VariantInfo};
pub use mount::{MountMotion, REMOUNT_DURATION_S, STEER_AXIS_TILT_RAD};
pub use scenario::{Mount, Scenario};
pub use truth::{BrakingTruth, RideState, SimulatedRide, Truth};

/// Below this speed the bike is walked or stands (kinematic lean); above, the rider balances it.
pub const BALANCE_SPEED_MPS: f64 = 1.5;
/// Leaving balanced riding below this speed (hysteresis), m/s.
const WALK_SPEED_MPS: f64 = 1.3;
/// Longest integration step, s.
const MAX_STEP_S: f64 = 0.005;
/// Internal rate of the decimated IMU model, Hz.
pub const DECIMATED_INTERNAL_RATE_HZ: f64 = 1000.0;

/// Simulates `duration_s` seconds of the scenario. Deterministic: the same arguments give the same
/// ride, bit for bit. A non-finite or negative duration gives an empty ride.
pub fn simulate(scenario: &Scenario, seed: u64, duration_s: f64) -> SimulatedRide {
    output::run(scenario, seed, duration_s, None)
}

/// Like [`simulate`], and also returns the true state of every sample row (for physics tests and
/// for judging an estimator against the moment-by-moment truth).
pub fn simulate_with_states(
    scenario: &Scenario,
    seed: u64,
    duration_s: f64,
) -> (SimulatedRide, Vec<RideState>) {
    let mut states = Vec::new();
    let ride = output::run(scenario, seed, duration_s, Some(&mut states));
    (ride, states)
}
