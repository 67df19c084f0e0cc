//! What a simulated ride returns: the sensor rows, the ground truth, and the true state per row.

use serde::{Deserialize, Serialize};

use super::models::{ModelDraws, Models};
use super::scenario::Scenario;
use crate::frame::Mode;
use crate::Sample;

/// A simulated ride: the sensor rows and the ground truth.
#[derive(Debug, Clone)]
pub struct SimulatedRide {
    /// The sensor stream (sensor frame), one row per IMU sample.
    pub samples: Vec<Sample>,
    /// What really happened.
    pub truth: Truth,
}

/// One braking manoeuvre, as ridden.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BrakingTruth {
    /// Start, s.
    pub start_s: f64,
    /// End, s.
    pub end_s: f64,
    /// Mean deceleration (speed lost over the duration), m/s².
    pub mean_deceleration_mps2: f64,
    /// Speed at the start, m/s.
    pub start_speed_mps: f64,
    /// Ended at standstill.
    pub came_to_stop: bool,
    /// Happened in a bend (planned so, or the heading changed by more than 15° or turned at more
    /// than 5 °/s on average during it).
    pub while_turning: bool,
}

/// The ground truth of a simulated ride.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Truth {
    /// Scenario name.
    pub scenario: String,
    /// Seed the ride was simulated with.
    pub seed: u64,
    /// Ride duration, s.
    pub duration_s: f64,
    /// `"2d"` (rotation about the bike y axis only) or `"3d"`.
    pub mode: Mode,
    /// Mounting, row-major, `m_BF = R·m_SF` (handlebar: at straight-ahead steering; remount: the
    /// first mounting; loose: the nominal one the strap wanders about). The moment-by-moment
    /// mounting is in [`RideState::rotation_sf_to_bf`].
    pub rotation_sf_to_bf: [[f64; 3]; 3],
    /// Accelerometer offsets at the start, sensor frame, m/s².
    pub acc_bias_sf_mps2: [f64; 3],
    /// Gyroscope offsets at the start, sensor frame, °/s.
    pub gyro_bias_sf_dps: [f64; 3],
    /// Asymptotic warm-up drift of the accelerometer offsets, m/s²:
    /// offset(t) = start + drift·(1 − e^(−t/τ)).
    pub acc_bias_drift_sf_mps2: [f64; 3],
    /// Asymptotic warm-up drift of the gyroscope offsets, °/s.
    pub gyro_bias_drift_sf_dps: [f64; 3],
    /// Time constant τ of the offsets' drift, s.
    pub bias_drift_time_constant_s: f64,
    /// Accelerometer scale-factor errors per sensor axis (fractions).
    pub acc_scale_error: [f64; 3],
    /// Gyroscope scale-factor errors per sensor axis (fractions).
    pub gyro_scale_error: [f64; 3],
    /// Braking manoeuvres.
    pub braking_events: Vec<BrakingTruth>,
    /// `"rigid"`, `"handlebar"`, `"loose"` or `"remount"`.
    pub mount: String,
    /// Whether an estimator should be able to calibrate this ride (false for a loose mount and for
    /// rides without usable braking).
    pub expected_calibratable: bool,
    /// When the mounting started to change (remount scenario), s: at the first standstill (after
    /// half a second stopped) from `remount_time_fraction` of the ride on, or 180 s after that
    /// point while riding; the sensor then turns smoothly to its new mounting within
    /// `mount::REMOUNT_DURATION_S`. `None` if the ride ended first.
    pub remount_time_s: Option<f64>,
    /// The mounting after the change (remount scenario), row-major.
    pub rotation_after_remount_sf_to_bf: Option<[[f64; 3]; 3]>,
    /// Lever arm from the rear contact point to the sensor, bike frame, m.
    pub lever_arm_bf_m: [f64; 3],
    /// Rear wheel circumference the speed sensor uses, m.
    pub wheel_circumference_m: f64,
    /// Whether the bike has a suspension fork.
    pub suspension_fork: bool,
    /// Altitude at the start, m.
    pub start_altitude_m: f64,
    /// The scenario's parameters.
    pub parameters: Scenario,
    /// The physics variant: a name of [`super::variants`] (`baseline` for the original models),
    /// `drawn` when the scenario draws its models per seed, or `custom`.
    #[serde(default = "baseline_name")]
    pub variant: String,
    /// The physics models this ride used (drawn ones resolved for the seed).
    #[serde(default)]
    pub models: Models,
    /// What the alternative models drew for this ride.
    #[serde(default)]
    pub model_draws: ModelDraws,
}

fn baseline_name() -> String {
    "baseline".to_string()
}

/// The true state of the bike at one sample row (bike frame ISO 8855 unless said otherwise).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RideState {
    /// Time, s (nominal, without timestamp jitter).
    pub time_s: f64,
    /// Forward speed, m/s.
    pub speed_mps: f64,
    /// Forward acceleration along the road, m/s².
    pub acceleration_mps2: f64,
    /// Distance ridden, m.
    pub distance_m: f64,
    /// Road grade, fraction (positive uphill).
    pub grade: f64,
    /// Altitude above sea level, m.
    pub altitude_m: f64,
    /// Position of the reference point (rear contact point) in the world (x east, y north, z up,
    /// from the start), m.
    pub position_m: [f64; 3],
    /// Roll, rad, ISO sign: positive = leaning right.
    pub roll_rad: f64,
    /// Roll rate, rad/s.
    pub roll_rate_rps: f64,
    /// Steer angle about the upward steer axis, rad, ISO sign: positive = steering left.
    pub steer_rad: f64,
    /// Heading (yaw) in the world, rad, positive = counter-clockwise (left).
    pub heading_rad: f64,
    /// Yaw rate, rad/s, positive = turning left.
    pub yaw_rate_rps: f64,
    /// Pitch of the rear frame, rad, ISO sign: positive = nose down (−atan(grade) + fork dip).
    pub pitch_rad: f64,
    /// Nose-down pitch from the suspension fork, rad.
    pub fork_dip_rad: f64,
    /// The rider's desired lean (bends), rad, ISO sign (0 = riding straight).
    pub lean_reference_rad: f64,
    /// Pedalling.
    pub pedalling: bool,
    /// Braking.
    pub braking: bool,
    /// Cadence, rpm (0 when not pedalling).
    pub cadence_rpm: f64,
    /// Crank angle, rad (cumulative).
    pub crank_angle_rad: f64,
    /// Error-free specific force at the sensor, bike frame, m/s² (road vibration included).
    pub specific_force_bf_mps2: [f64; 3],
    /// Error-free angular rate of the sensor, bike frame, °/s (vibration included).
    pub angular_rate_bf_dps: [f64; 3],
    /// The mounting at this row, row-major, `m_BF = R·m_SF`.
    pub rotation_sf_to_bf: [[f64; 3]; 3],
    /// The sensor's position relative to the reference point at this row, bike frame, m (the
    /// lever arm; it moves only for a handlebar sensor ahead of the steer axis).
    #[serde(default)]
    pub lever_arm_bf_m: [f64; 3],
}
