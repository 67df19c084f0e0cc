//! The estimator's outputs: status, estimate snapshot, events, history.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::Warning;

/// How far the calibration has come.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Status {
    /// No orientation yet.
    #[default]
    Uncalibrated,
    /// The mounting rotation is known; the biases are not converged yet.
    OrientationFound,
    /// Orientation and accelerometer biases converged.
    Calibrated,
    /// The data shows the mount is not rigid (or otherwise cannot be calibrated); see reasons.
    NotCalibratable,
}

impl Status {
    /// The snake_case name, as serialized.
    pub fn name(&self) -> &'static str {
        match self {
            Status::Uncalibrated => "uncalibrated",
            Status::OrientationFound => "orientation_found",
            Status::Calibrated => "calibrated",
            Status::NotCalibratable => "not_calibratable",
        }
    }
}

/// What a reason is about: a stable code for programs (the live page turns it into what the rider
/// should do), serialised in snake_case.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ReasonCode {
    /// More accepted brakings are needed (`have`/`need` in brakings).
    MoreBrakings,
    /// More steady pedalling is needed (`have`/`need` in seconds of analysed sway windows).
    MorePedalling,
    /// A standstill is needed (`have`/`need` in seconds).
    MoreStandstill,
    /// More constant-speed stretches are needed (`have`/`need` in events).
    MoreConstantSpeed,
    /// The orientation's 95 % bound is still too wide (`have`/`need` in degrees).
    OrientationBound,
    /// The accelerometer bias's 95 % bound is still too wide (`have`/`need` in g).
    BiasBound,
    /// The IMU is sampled too slowly for the method (`have`/`need` in Hz).
    SampleRateTooLow,
    /// There is no speed channel.
    NoSpeed,
    /// There is no barometer channel.
    NoBarometer,
    /// There is no cadence channel and the gyroscope spectrum found no pedalling line.
    NoCadence,
    /// The mount is not rigid.
    MountNotRigid,
    /// The sensor was remounted during the ride; the calibration restarted.
    Remounted,
    /// 2D mode was chosen but gravity contradicts it.
    ModeMismatch,
    /// Nothing specific is missing yet, the orientation is simply not determined.
    NotDetermined,
}

/// One reason the estimate is not further along, for programs and for people.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Reason {
    /// What it is about.
    pub code: ReasonCode,
    /// The same sentence as in `Estimate::reasons`.
    pub message: String,
    /// How much has been seen, in `unit`, where counted.
    pub have: Option<f64>,
    /// How much is needed, in `unit`, where counted.
    pub need: Option<f64>,
    /// The unit of `have` and `need` ("brakings", "s", "events", "deg", "g", "Hz").
    pub unit: Option<String>,
}

impl Reason {
    /// A reason without counts.
    pub fn new(code: ReasonCode, message: impl Into<String>) -> Reason {
        Reason {
            code,
            message: message.into(),
            have: None,
            need: None,
            unit: None,
        }
    }

    /// A reason with how much has been seen and how much is needed.
    pub fn counted(
        code: ReasonCode,
        message: impl Into<String>,
        have: f64,
        need: f64,
        unit: &str,
    ) -> Reason {
        Reason {
            have: Some(have),
            need: Some(need),
            unit: Some(unit.to_string()),
            ..Reason::new(code, message)
        }
    }
}

/// Counts of detected events.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize, Default)]
pub struct EventCounts {
    /// Brakings whose deceleration vector was used.
    pub braking_accepted: u64,
    /// Brakings that were detected but not used (see `rejections`).
    pub braking_rejected: u64,
    /// Pedalling windows analysed for the tip-steer (sway) motion.
    pub tip_steer_windows: u64,
    /// Constant-speed events used for the bias.
    pub constant_speed_events: u64,
    /// Standstills used for the gyroscope bias.
    pub standstills: u64,
    /// Rejected events by reason (the reason's leading words, without numbers).
    pub rejections: BTreeMap<String, u64>,
}

/// The kind of a detected event.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EventKind {
    /// A braking (deceleration vector, eqs. 3–5).
    Braking,
    /// A pedalling window analysed for the tip-steer motion (eq. 6).
    TipSteerWindow,
    /// A stretch of constant speed (bias event, eq. 14).
    ConstantSpeed,
    /// The bike standing still (gyroscope bias).
    Standstill,
}

/// One detected event, accepted or rejected.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Event {
    /// What was detected.
    pub kind: EventKind,
    /// Start, s (sample time).
    pub start_s: f64,
    /// End, s (sample time).
    pub end_s: f64,
    /// Whether it entered the estimate.
    pub accepted: bool,
    /// Why it was rejected (or a note), in words.
    pub reason: Option<String>,
    /// The vector it gave, sensor frame: deceleration vector a_dec (m/s²) for a braking, unit
    /// tip-steer axis for a sway window, mean accelerometer (m/s²) for a constant-speed event, mean
    /// gyroscope (deg/s) for a standstill.
    pub vector_sf: Option<[f64; 3]>,
}

/// A snapshot of the estimate for plots.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Snapshot {
    /// Sample time, s.
    pub time_s: f64,
    /// Rotation sensor→bike, row-major, when known.
    pub rotation_sf_to_bf: Option<[[f64; 3]; 3]>,
    /// Roll, pitch, yaw of the rotation, deg, when known.
    pub roll_pitch_yaw_deg: Option<[f64; 3]>,
    /// Accelerometer bias, sensor frame, m/s².
    pub acc_bias_sf_mps2: [f64; 3],
    /// Gyroscope bias, sensor frame, deg/s.
    pub gyro_bias_sf_dps: [f64; 3],
    /// Status at that time.
    pub status: Status,
}

/// A cheap snapshot of everything the estimator knows.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Estimate {
    /// How far the calibration has come.
    pub status: Status,
    /// Why it is not further along, in plain words.
    pub reasons: Vec<String>,
    /// The same reasons as `reasons` (same order and length), each with a code and, where it
    /// applies, how much of what is still needed has been seen.
    pub reason_details: Vec<Reason>,
    /// `"2d"` or `"3d"`.
    pub mode: String,
    /// `"robust"` or `"paper"`.
    pub method: String,
    /// Rotation sensor→bike, row-major (`m_BF = R·m_SF`), `None` while unknown.
    pub rotation_sf_to_bf: Option<[[f64; 3]; 3]>,
    /// `frame::roll_pitch_yaw_deg` of the rotation, deg.
    pub roll_pitch_yaw_deg: Option<[f64; 3]>,
    /// 2D mode: the rotation is `R = R_y(θ)` = [[cos θ, 0, sin θ], [0, 1, 0], [−sin θ, 0, cos θ]]
    /// with this θ in degrees, i.e. the bike's forward axis in sensor coordinates is
    /// (cos θ, 0, sin θ). The paper's γ (eq. 8) is θ + 90°.
    pub mounting_angle_2d_deg: Option<f64>,
    /// About 1σ orientation uncertainty from the spread of the events, deg.
    pub orientation_uncertainty_deg: Option<f64>,
    /// The geodesic orientation error that is not exceeded with 95 % probability, deg: from the
    /// covariance of the event residuals, a floor for what the event spread cannot show, and
    /// Student-t factors for few events. See docs/estimator.md.
    pub orientation_bound_95_deg: Option<f64>,
    /// 95 % bounds of the rotation error about bike x, y and z, deg (y: the forward axis tilting
    /// up or down; z: the forward axis turning left or right; x: the lateral axis rolling).
    pub orientation_bound_95_axes_deg: Option<[f64; 3]>,
    /// 95 % bounds of the accelerometer-bias error per sensor axis, m/s² (`None` while the biases
    /// are not all known).
    pub acc_bias_bound_95_mps2: Option<[f64; 3]>,
    /// The sensor turns with the steering (phone on the handlebar); the rotation is for
    /// straight-ahead steering.
    pub turns_with_handlebar: bool,
    /// Accelerometer bias (measured − true), sensor frame, m/s².
    pub acc_bias_sf_mps2: [f64; 3],
    /// Gyroscope bias (measured − true), sensor frame, deg/s.
    pub gyro_bias_sf_dps: [f64; 3],
    /// Which sensor axes' accelerometer bias has been estimated.
    pub acc_bias_known: [bool; 3],
    /// Event counts.
    pub events: EventCounts,
    /// Ride time (from the first sample) when an orientation first became available, s.
    pub time_to_orientation_s: Option<f64>,
    /// Ride time when accelerometer-bias estimates first became available on all axes, s.
    pub time_to_bias_s: Option<f64>,
    /// How late the speedometer's speed is against the accelerometer, s, as the fit over every
    /// speed change found it (0 for a wheel sensor; GPS speed is typically 0.3–1.5 s late); `None`
    /// until the fit has enough spans. Brakings are taken that much earlier.
    #[serde(default)]
    pub speed_lag_s: Option<f64>,
    /// Samples given to the estimator.
    pub samples_seen: u64,
    /// Samples flagged as unusable (not finite, time not increasing) and skipped.
    pub samples_rejected: u64,
    /// Problems found in the input (time gaps, flagged samples).
    pub warnings: Vec<Warning>,
}
