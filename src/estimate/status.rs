//! The estimator's outputs: status, estimate snapshot, events, history.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use super::Method;
use crate::frame::Mode;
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

impl std::fmt::Display for Status {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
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

/// Why an event was not used: the keys of `EventCounts::rejections`, serialised as the words
/// they always were (the JSON's contract), which [`Rejection::name`] holds (their one place). The
/// variants are in the byte order of those words, so the map's key order in the JSON is the order
/// it had with string keys (a test checks it).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Rejection {
    /// A braking accepted before a remount (its vector belongs to the old mounting).
    BeforeRemount,
    /// The braking did not fit in the sample ring.
    BrakingLongerThanBuffer,
    /// The braking's vector is too far from the consensus of the others (robust method).
    BrakingOutlier,
    /// No deceleration vector could be taken.
    BrakingWithoutVector,
    /// A sway window whose cadence varied too much.
    CadenceNotSteady,
    /// The constant-speed event did not fit in the sample ring.
    ConstantSpeedLongerThanBuffer,
    /// The accelerometer's deceleration and the wheel speed's disagree.
    DecelerationDisagrees,
    /// The barometer's grade is beyond `max_road_grade`.
    ImplausibleGrade,
    /// A constant-speed event without a barometer (the slope is unknown).
    NoBarometer,
    /// No speed samples covered the steady window before the braking.
    NoSteadySpeed,
    /// The gyroscope saw the attitude change during the braking.
    OrientationChanged,
    /// The speed varied too much in the steady window before the braking.
    SpeedNotSteady,
    /// A constant-speed event or a sway window in a turn.
    Turning,
    /// A braking in a turn.
    TurningDuringBraking,
}

impl Rejection {
    /// Every rejection, in the order of their names.
    pub const ALL: [Rejection; 14] = [
        Rejection::BeforeRemount,
        Rejection::BrakingLongerThanBuffer,
        Rejection::BrakingOutlier,
        Rejection::BrakingWithoutVector,
        Rejection::CadenceNotSteady,
        Rejection::ConstantSpeedLongerThanBuffer,
        Rejection::DecelerationDisagrees,
        Rejection::ImplausibleGrade,
        Rejection::NoBarometer,
        Rejection::NoSteadySpeed,
        Rejection::OrientationChanged,
        Rejection::SpeedNotSteady,
        Rejection::Turning,
        Rejection::TurningDuringBraking,
    ];

    /// The words, as serialised (the key in `rejections`).
    pub fn name(&self) -> &'static str {
        match self {
            Rejection::BeforeRemount => "before the sensor was remounted",
            Rejection::BrakingLongerThanBuffer => "braking longer than the sample buffer",
            Rejection::BrakingOutlier => "braking outlier against consensus",
            Rejection::BrakingWithoutVector => "braking without a vector",
            Rejection::CadenceNotSteady => "cadence not steady",
            Rejection::ConstantSpeedLongerThanBuffer => {
                "constant-speed event longer than the sample buffer"
            }
            Rejection::DecelerationDisagrees => "deceleration disagrees with wheel speed",
            Rejection::ImplausibleGrade => "implausible road grade",
            Rejection::NoBarometer => "no barometer: slope unknown",
            Rejection::NoSteadySpeed => "no steady speed before braking",
            Rejection::OrientationChanged => "orientation changed during braking",
            Rejection::SpeedNotSteady => "speed not steady before braking",
            Rejection::Turning => "turning",
            Rejection::TurningDuringBraking => "turning during braking",
        }
    }
}

impl Serialize for Rejection {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.serialize_str(self.name())
    }
}

impl<'de> Deserialize<'de> for Rejection {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        let word = String::deserialize(deserializer)?;
        Rejection::ALL
            .into_iter()
            .find(|r| r.name() == word)
            .ok_or_else(|| serde::de::Error::custom(format!("unknown rejection {word:?}")))
    }
}

impl std::fmt::Display for Rejection {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Counts of detected events.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize, Default)]
pub struct EventCounts {
    /// Brakings whose deceleration vector was used.
    pub braking_accepted: u64,
    /// Brakings that were detected but not used (see `rejections`).
    pub braking_rejected: u64,
    /// Pedalling windows analysed for the sway (JSON key `tip_steer_windows`, as it always was).
    #[serde(rename = "tip_steer_windows")]
    pub sway_windows: u64,
    /// Constant-speed events used for the bias.
    pub constant_speed_events: u64,
    /// Standstills used for the gyroscope bias.
    pub standstills: u64,
    /// Rejected events by reason (serialised as the reason's words, in their byte order).
    pub rejections: BTreeMap<Rejection, u64>,
}

/// The kind of a detected event.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EventKind {
    /// A braking (deceleration vector, eqs. 3–5).
    Braking,
    /// A pedalling window analysed for the sway (eq. 6; the paper's "tip-steer"), serialised as
    /// `"tip_steer_window"` as it always was.
    #[serde(rename = "tip_steer_window")]
    SwayWindow,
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
    /// sway axis for a sway window, mean accelerometer (m/s²) for a constant-speed event, mean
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
    pub mode: Mode,
    /// `"robust"` or `"paper"`.
    pub method: Method,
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rejections_serialise_as_their_words_in_the_order_string_keys_had() {
        for r in Rejection::ALL {
            assert_eq!(
                serde_json::to_string(&r).unwrap(),
                format!("\"{}\"", r.name())
            );
            let back: Rejection = serde_json::from_str(&format!("\"{r}\"")).unwrap();
            assert_eq!(back, r);
        }
        // The enum's order is the byte order of the words…
        let mut by_name = Rejection::ALL;
        by_name.sort_by_key(|r| r.name());
        assert_eq!(by_name, Rejection::ALL);
        let mut by_enum = Rejection::ALL;
        by_enum.sort();
        assert_eq!(by_enum, Rejection::ALL);
        // …so the JSON map is the one string keys gave, key order included.
        let typed: BTreeMap<Rejection, u64> = Rejection::ALL
            .iter()
            .rev()
            .enumerate()
            .map(|(i, &r)| (r, i as u64))
            .collect();
        let words: BTreeMap<String, u64> = typed
            .iter()
            .map(|(r, &n)| (r.name().to_string(), n))
            .collect();
        assert_eq!(
            serde_json::to_string(&typed).unwrap(),
            serde_json::to_string(&words).unwrap()
        );
        let back: BTreeMap<Rejection, u64> =
            serde_json::from_str(&serde_json::to_string(&words).unwrap()).unwrap();
        assert_eq!(back, typed);
    }

    #[test]
    fn mode_and_method_serialise_as_before() {
        assert_eq!(serde_json::to_string(&Mode::TwoD).unwrap(), "\"2d\"");
        assert_eq!(serde_json::to_string(&Mode::ThreeD).unwrap(), "\"3d\"");
        assert_eq!(
            serde_json::to_string(&Method::Robust).unwrap(),
            "\"robust\""
        );
        assert_eq!(serde_json::to_string(&Method::Paper).unwrap(), "\"paper\"");
        for m in [Mode::TwoD, Mode::ThreeD] {
            assert_eq!(serde_json::to_string(&m).unwrap(), format!("\"{m}\""));
        }
        let kind = serde_json::to_string(&EventKind::SwayWindow).unwrap();
        assert_eq!(kind, "\"tip_steer_window\"");
    }
}
