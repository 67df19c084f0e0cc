//! Physics model variants: for each effect the simulator can use one of several independent models,
//! so an estimator is validated across models, not only across seeds of one world.
//!
//! A [`Models`] value picks one model per effect; a named variant ([`variants`]) is a preset of it.
//! `baseline` is the simulator as it was before variants existed (every library scenario uses it by
//! default, giving the same rides as before); `drawn` picks every effect's model from the seed.
//! The numbers each model draws per ride are in [`ModelDraws`] (in the truth).

use serde::{Deserialize, Serialize};

use super::rng::Rng;

/// Pedalling sway (roll and steer at the cadence).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum SwayModel {
    /// Roll and steer torques at the cadence drive the benchmark bicycle (the baseline).
    #[default]
    PedallingTorque,
    /// The rider drives roll and steer directly at the cadence: roll 0.4–1.5°, steer giving a yaw
    /// rate of 2–8 °/s, steer lagging roll by 30–120° (drawn per ride).
    RiderDriven,
}

/// Road vibration.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum VibrationModel {
    /// Broadband, σ proportional to speed (`road_roughness_per_mps`) plus a wheel-rate part (the
    /// baseline).
    #[default]
    SpeedProportional,
    /// White noise, vertical rms 0.5–3 m/s² (drawn per ride) from 5 m/s on, less when slower.
    White,
    /// Band-limited (a resonance at 8–30 Hz, Q 1–3), vertical rms 0.5–3 m/s² from 5 m/s on.
    BandLimited,
}

/// Suspension fork.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum ForkModel {
    /// As the scenario says (`suspension_fork`; the baseline).
    #[default]
    Scenario,
    /// A fork that dips under braking and bobs with pedalling, whatever the scenario says.
    Dip,
    /// A rigid fork, whatever the scenario says.
    Rigid,
}

/// Lever arm from the reference point to the sensor.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum LeverArmModel {
    /// As the scenario says or draws for its mount (the baseline).
    #[default]
    Scenario,
    /// Anywhere within 1 m of the rear contact point, in any direction above the ground (length
    /// 0.2–1 m, direction uniform over the upper half-sphere, z ≥ 0.05 m). A fixed lever arm of
    /// the scenario (motor unit, handlebar) is kept.
    Anywhere,
}

/// Accelerometer offsets.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum BiasModel {
    /// As the scenario says (BMI160: 40 mg 1σ, clipped at 0.15 g; the baseline).
    #[default]
    Scenario,
    /// Uniform in ±0.15 g per axis (the datasheet's limit).
    Large,
}

/// How the IMU samples.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum ImuRateModel {
    /// Physics and sensor at the output rate (the baseline).
    #[default]
    Direct,
    /// Physics and sensor (noise, vibration) at 1 kHz, low-passed (zero-phase windowed-sinc FIR,
    /// 201 taps, cut-off 0.43 × the output rate) and decimated to the output rate.
    Decimated1khz,
}

/// Where the `speed_mps` channel comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum SpeedModel {
    /// A reed switch, one pulse per wheel revolution (the baseline).
    #[default]
    ReedSwitch,
    /// GPS speed over ground at 1 Hz, lagging the true speed by 0.3–1.5 s (drawn per ride), with
    /// 0.1 m/s noise.
    Gps1hz,
}

/// Where a handlebar-mounted sensor sits.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum HandlebarModel {
    /// On the steer axis: steering turns it without moving it (the baseline).
    #[default]
    OnSteerAxis,
    /// Ahead of the steer axis by 0.05–0.2 m (and up to ±0.05 m to the side): steering turns it
    /// and swings it about the axis, so it translates as well as rotates.
    AheadOfSteerAxis,
}

/// How the road's grade changes along the route.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum GradeModel {
    /// A smooth sum of three sinusoids in distance (the baseline).
    #[default]
    Sinusoids,
    /// Constant grades over 60–400 m, joined by vertical curves of 10–40 m.
    Ramps,
}

/// How the rear frame pitches beyond following the road.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum PitchModel {
    /// The frame follows the road's slope (plus the fork; the baseline).
    #[default]
    RoadFollowing,
    /// Plus tyre and frame compliance: nose-down 0.1–0.4° per m/s² of deceleration (a 2.4 Hz
    /// damped spring), and pitch from road unevenness under the two wheels (1–3 sinusoids of
    /// 3–15 m wavelength, 2–6 mm amplitude in all (an ISO 8608 class A–B road)).
    Compliant,
}

/// One model per effect.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(default)]
pub struct Models {
    /// Pedalling sway.
    pub sway: SwayModel,
    /// Road vibration.
    pub vibration: VibrationModel,
    /// Suspension fork.
    pub fork: ForkModel,
    /// Lever arm.
    pub lever_arm: LeverArmModel,
    /// Accelerometer offsets.
    pub biases: BiasModel,
    /// IMU sampling.
    pub imu_rate: ImuRateModel,
    /// Speed channel.
    pub speed: SpeedModel,
    /// Handlebar mount position (handlebar mounts only).
    pub handlebar: HandlebarModel,
    /// Grade changes.
    pub grade: GradeModel,
    /// Frame pitching.
    pub pitch: PitchModel,
}

/// Which models a scenario uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ModelChoice {
    /// These models for every seed.
    Fixed(Models),
    /// Every effect's model drawn from the seed ([`Models::drawn`]).
    DrawnPerSeed,
}

impl Default for ModelChoice {
    fn default() -> Self {
        ModelChoice::Fixed(Models::default())
    }
}

/// A named variant: a name for the command line and the accuracy report, and what it changes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct VariantInfo {
    /// snake_case name (`veloframe simulate --variant NAME`).
    pub name: &'static str,
    /// What differs from the baseline, in words.
    pub description: &'static str,
}

const fn info(name: &'static str, description: &'static str) -> VariantInfo {
    VariantInfo { name, description }
}

const VARIANTS: &[VariantInfo] = &[
    info(
        "baseline",
        "The simulator's original models (the default of every scenario).",
    ),
    info(
        "rider_sway",
        "Rider-driven sway: roll 0.4–1.5°, yaw 2–8 °/s, steer lag 30–120°.",
    ),
    info(
        "white_vibration",
        "White road vibration, 0.5–3 m/s² rms vertical.",
    ),
    info(
        "band_vibration",
        "Band-limited road vibration (8–30 Hz), 0.5–3 m/s² rms vertical.",
    ),
    info(
        "fork_dip",
        "A suspension fork on every ride: dips under braking, bobs with pedalling.",
    ),
    info(
        "lever_arm_1m",
        "Lever arm anywhere within 1 m of the rear contact point.",
    ),
    info(
        "large_biases",
        "Accelerometer offsets uniform in ±0.15 g per axis.",
    ),
    info(
        "imu_1khz",
        "Physics and IMU at 1 kHz, anti-alias filtered and decimated to 100 Hz.",
    ),
    info(
        "gps_speed",
        "Speed from 1 Hz GPS lagging 0.3–1.5 s instead of a reed switch.",
    ),
    info(
        "handlebar_ahead",
        "A handlebar sensor 0.05–0.2 m ahead of the steer axis.",
    ),
    info(
        "ramps",
        "Constant grades joined by short vertical curves instead of sinusoids.",
    ),
    info(
        "compliant_pitch",
        "Tyre/frame pitch under deceleration and from road unevenness.",
    ),
    info(
        "all_alternatives",
        "Every effect on its non-baseline model at once.",
    ),
    info(
        "drawn",
        "Every effect's model drawn from the seed (deterministic per seed).",
    ),
];

/// The named variants, `baseline` first and `drawn` last.
pub fn variants() -> &'static [VariantInfo] {
    VARIANTS
}

impl Models {
    /// Every effect on its alternative model (the handlebar ahead, the fork on).
    pub fn all_alternatives() -> Self {
        Models {
            sway: SwayModel::RiderDriven,
            vibration: VibrationModel::BandLimited,
            fork: ForkModel::Dip,
            lever_arm: LeverArmModel::Anywhere,
            biases: BiasModel::Large,
            imu_rate: ImuRateModel::Decimated1khz,
            speed: SpeedModel::Gps1hz,
            handlebar: HandlebarModel::AheadOfSteerAxis,
            grade: GradeModel::Ramps,
            pitch: PitchModel::Compliant,
        }
    }

    /// Each effect's model drawn independently from the seed: the baseline or an alternative with
    /// equal odds (vibration: a third each; the fork: scenario, dip or rigid with 1/2, 1/4, 1/4).
    pub fn drawn(seed: u64) -> Self {
        let mut rng = Rng::stream(seed, "models");
        let mut coin = || rng.chance(0.5);
        let sway = coin().then_some(SwayModel::RiderDriven);
        let lever_arm = coin().then_some(LeverArmModel::Anywhere);
        let biases = coin().then_some(BiasModel::Large);
        let imu_rate = coin().then_some(ImuRateModel::Decimated1khz);
        let speed = coin().then_some(SpeedModel::Gps1hz);
        let handlebar = coin().then_some(HandlebarModel::AheadOfSteerAxis);
        let grade = coin().then_some(GradeModel::Ramps);
        let pitch = coin().then_some(PitchModel::Compliant);
        let vibration = match (rng.uniform01() * 3.0) as u32 {
            0 => VibrationModel::SpeedProportional,
            1 => VibrationModel::White,
            _ => VibrationModel::BandLimited,
        };
        let fork = match (rng.uniform01() * 4.0) as u32 {
            0 => ForkModel::Dip,
            1 => ForkModel::Rigid,
            _ => ForkModel::Scenario,
        };
        Models {
            sway: sway.unwrap_or_default(),
            vibration,
            fork,
            lever_arm: lever_arm.unwrap_or_default(),
            biases: biases.unwrap_or_default(),
            imu_rate: imu_rate.unwrap_or_default(),
            speed: speed.unwrap_or_default(),
            handlebar: handlebar.unwrap_or_default(),
            grade: grade.unwrap_or_default(),
            pitch: pitch.unwrap_or_default(),
        }
    }

    /// The models of a named variant (not `drawn`, which depends on the seed: see
    /// [`ModelChoice::named`]).
    pub fn named(name: &str) -> Option<Self> {
        let base = Models::default();
        Some(match name {
            "baseline" => base,
            "rider_sway" => Models {
                sway: SwayModel::RiderDriven,
                ..base
            },
            "white_vibration" => Models {
                vibration: VibrationModel::White,
                ..base
            },
            "band_vibration" => Models {
                vibration: VibrationModel::BandLimited,
                ..base
            },
            "fork_dip" => Models {
                fork: ForkModel::Dip,
                ..base
            },
            "lever_arm_1m" => Models {
                lever_arm: LeverArmModel::Anywhere,
                ..base
            },
            "large_biases" => Models {
                biases: BiasModel::Large,
                ..base
            },
            "imu_1khz" => Models {
                imu_rate: ImuRateModel::Decimated1khz,
                ..base
            },
            "gps_speed" => Models {
                speed: SpeedModel::Gps1hz,
                ..base
            },
            "handlebar_ahead" => Models {
                handlebar: HandlebarModel::AheadOfSteerAxis,
                ..base
            },
            "ramps" => Models {
                grade: GradeModel::Ramps,
                ..base
            },
            "compliant_pitch" => Models {
                pitch: PitchModel::Compliant,
                ..base
            },
            "all_alternatives" => Models::all_alternatives(),
            _ => return None,
        })
    }

    /// The name of the named variant with exactly these models, or `"custom"`.
    pub fn variant_name(&self) -> &'static str {
        VARIANTS
            .iter()
            .find(|v| Models::named(v.name).as_ref() == Some(self))
            .map_or("custom", |v| v.name)
    }
}

impl ModelChoice {
    /// The choice for a variant name of [`variants`] (`drawn` included), or `None`.
    pub fn named(name: &str) -> Option<Self> {
        if name == "drawn" {
            return Some(ModelChoice::DrawnPerSeed);
        }
        Models::named(name).map(ModelChoice::Fixed)
    }

    /// The models for one seed.
    pub fn resolve(&self, seed: u64) -> Models {
        match self {
            ModelChoice::Fixed(models) => *models,
            ModelChoice::DrawnPerSeed => Models::drawn(seed),
        }
    }

    /// The variant name the truth records: `drawn`, a named variant, or `custom`.
    pub fn variant_name(&self) -> &'static str {
        match self {
            ModelChoice::Fixed(models) => models.variant_name(),
            ModelChoice::DrawnPerSeed => "drawn",
        }
    }
}

/// The numbers the alternative models drew for one ride (`None` where the model is not in use).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
#[serde(default)]
pub struct ModelDraws {
    /// Rider-driven sway: roll amplitude at the cadence, degrees.
    pub sway_roll_amplitude_deg: Option<f64>,
    /// Rider-driven sway: amplitude of the yaw rate the steering produces, °/s.
    pub sway_yaw_rate_amplitude_dps: Option<f64>,
    /// Rider-driven sway: how far the steer oscillation lags the roll oscillation, degrees.
    pub sway_steer_lag_deg: Option<f64>,
    /// White or band-limited vibration: vertical rms from 5 m/s on, m/s².
    pub vibration_rms_mps2: Option<f64>,
    /// Band-limited vibration: centre frequency, Hz.
    pub vibration_centre_hz: Option<f64>,
    /// Band-limited vibration: quality factor.
    pub vibration_q: Option<f64>,
    /// GPS speed: lag behind the true speed, s.
    pub gps_lag_s: Option<f64>,
    /// Handlebar ahead of the steer axis: the sensor's offset from the axis at straight-ahead
    /// steering, bike frame, m.
    pub handlebar_offset_bf_m: Option<[f64; 3]>,
    /// Compliant pitch: nose-down pitch per m/s² of deceleration, degrees.
    pub compliance_pitch_deg_per_mps2: Option<f64>,
    /// Internal physics and IMU rate before decimation, Hz.
    pub internal_rate_hz: Option<f64>,
}
