//! Scenario parameters and the named scenario library.

use serde::{Deserialize, Serialize};

use super::models::{ModelChoice, Models};
use crate::error::check_setting as check;

/// How the sensor is attached.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Mount {
    /// Bolted to the rear frame (frame tube, motor unit, rack).
    Rigid,
    /// On the handlebar or stem: turns with the steering about the steer axis.
    Handlebar,
    /// Loosely strapped: the orientation wanders slowly and jumps at jolts.
    Loose,
    /// Rigid, but taken off and put back differently at `remount_time_fraction` of the ride.
    Remount,
}

impl Mount {
    /// The snake_case name used in the truth (`"rigid"`, `"handlebar"`, `"loose"`, `"remount"`).
    pub fn as_str(self) -> &'static str {
        match self {
            Mount::Rigid => "rigid",
            Mount::Handlebar => "handlebar",
            Mount::Loose => "loose",
            Mount::Remount => "remount",
        }
    }
}

/// Every parameter of a simulated ride. Ranges `[low, high]` are drawn from per seed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Scenario {
    /// Library name (snake_case).
    pub name: String,
    /// What the scenario exercises, in words.
    pub description: String,
    /// IMU output rate, Hz (all rows are IMU rows).
    pub sample_rate_hz: f64,
    /// Standard deviation of the timestamp jitter, s (0 = exact timestamps).
    pub timestamp_jitter_s: f64,
    /// How the sensor is attached.
    pub mount: Mount,
    /// A motor-unit style mounting: rotation about the bike y axis only (sensor y = bike y).
    pub planar_mount: bool,
    /// Lever arm from the reference point (rear wheel contact point) to the sensor, bike frame, m;
    /// `None` = drawn per seed for the mount type.
    pub lever_arm_m: Option<[f64; 3]>,
    /// Cruising speed range, m/s.
    pub cruise_speed_mps: [f64; 2],
    /// Standard deviation of the slow wander of the cruising speed, m/s.
    pub speed_wander_mps: f64,
    /// Duration of a cruising stretch between braking manoeuvres, s.
    pub cruise_duration_s: [f64; 2],
    /// Probability that a slowing-down manoeuvre ends in a stop.
    pub stop_probability: f64,
    /// Duration of a stop, s.
    pub stop_duration_s: [f64; 2],
    /// Probability of coasting (no pedalling) for a few seconds before slowing down.
    pub coast_probability: f64,
    /// Everyday braking deceleration range, m/s².
    pub braking_deceleration_mps2: [f64; 2],
    /// Probability that a braking is hard (4–6 m/s²).
    pub hard_braking_probability: f64,
    /// Whether the rider brakes usably at all; `false` = coasts to stops, brakes only very gently
    /// or while turning.
    pub usable_braking: bool,
    /// Probability that a braking happens while turning.
    pub braking_while_turning_probability: f64,
    /// Mean number of bends per minute of cruising.
    pub turns_per_minute: f64,
    /// Largest lean in a bend, degrees.
    pub max_turn_lean_deg: f64,
    /// Largest road grade magnitude, fraction (0.08 = 8 %).
    pub max_grade: f64,
    /// Length scale of the grade changes, m.
    pub grade_wavelength_m: [f64; 2],
    /// Road vibration: standard deviation of the broadband vertical acceleration per m/s of speed,
    /// (m/s²)/(m/s).
    pub road_roughness_per_mps: f64,
    /// A suspension fork that dips the frame nose-down under braking and bobs with pedalling.
    pub suspension_fork: bool,
    /// Scale of the pedalling-induced roll and steer sway (1 = typical rider).
    pub sway_scale: f64,
    /// Whether a crank cadence sensor is present.
    pub cadence_sensor: bool,
    /// Whether a barometer is present.
    pub barometer: bool,
    /// Barometer output rate, Hz.
    pub barometer_rate_hz: f64,
    /// Rear wheel circumference range, m.
    pub wheel_circumference_m: [f64; 2],
    /// Speed and cadence sensors report 0 after this long without a pulse, s.
    pub pulse_timeout_s: f64,
    /// Accelerometer offset standard deviation per axis, m/s².
    pub accelerometer_bias_sigma_mps2: f64,
    /// Accelerometer offset limit per axis, m/s² (offsets are clipped to it).
    pub accelerometer_bias_limit_mps2: f64,
    /// Gyroscope offset standard deviation per axis, °/s.
    pub gyroscope_bias_sigma_dps: f64,
    /// Scale-factor error standard deviation per axis (0.005 = 0.5 %).
    pub scale_error_sigma: f64,
    /// Loose mount: standard deviation of the slow orientation wander, degrees.
    pub loose_wander_deg: f64,
    /// Loose mount: mean number of jolts (sudden small rotations) per minute.
    pub loose_jolts_per_minute: f64,
    /// Remount: when the mounting changes, as a fraction of the ride duration.
    pub remount_time_fraction: f64,
    /// The physics models (default: the baseline's; see [`super::variants`]).
    #[serde(default)]
    pub models: ModelChoice,
}

const G: f64 = crate::frame::STANDARD_GRAVITY_MPS2;

impl Default for Scenario {
    fn default() -> Self {
        Scenario {
            name: "commute_hills".into(),
            description: "Commute over hills with junction stops, everyday braking, bends.".into(),
            sample_rate_hz: 100.0,
            timestamp_jitter_s: 0.0,
            mount: Mount::Rigid,
            planar_mount: false,
            lever_arm_m: None,
            cruise_speed_mps: [4.5, 7.5],
            speed_wander_mps: 0.4,
            cruise_duration_s: [20.0, 60.0],
            stop_probability: 0.6,
            stop_duration_s: [2.0, 15.0],
            coast_probability: 0.4,
            braking_deceleration_mps2: [0.7, 2.6],
            hard_braking_probability: 0.05,
            usable_braking: true,
            braking_while_turning_probability: 0.1,
            turns_per_minute: 1.5,
            max_turn_lean_deg: 18.0,
            max_grade: 0.08,
            grade_wavelength_m: [150.0, 600.0],
            road_roughness_per_mps: 0.06,
            suspension_fork: false,
            sway_scale: 1.0,
            cadence_sensor: true,
            barometer: true,
            barometer_rate_hz: 25.0,
            wheel_circumference_m: [2.1, 2.3],
            pulse_timeout_s: 3.0,
            accelerometer_bias_sigma_mps2: 0.040 * G,
            accelerometer_bias_limit_mps2: 0.15 * G,
            gyroscope_bias_sigma_dps: 3.0,
            scale_error_sigma: 0.005,
            loose_wander_deg: 4.0,
            loose_jolts_per_minute: 1.0,
            remount_time_fraction: 0.5,
            models: ModelChoice::default(),
        }
    }
}

const NAMES: &[&str] = &[
    "commute_hills",
    "flat",
    "stop_and_go",
    "suspension_fork",
    "motor_2d",
    "rack_lever_arm",
    "no_cadence",
    "no_barometer",
    "large_biases",
    "rough_road",
    "weak_sway",
    "handlebar_phone",
    "loose_mount",
    "remount",
    "no_braking",
];

impl Scenario {
    /// The names of the scenario library.
    pub fn names() -> &'static [&'static str] {
        NAMES
    }

    /// The named scenario, or `None` for a name not in [`Scenario::names`].
    pub fn named(name: &str) -> Option<Scenario> {
        let base = Scenario::default();
        let with = |description: &str| Scenario {
            name: name.to_string(),
            description: description.to_string(),
            ..base.clone()
        };
        let s = match name {
            "commute_hills" => base.clone(),
            "flat" => Scenario {
                max_grade: 0.005,
                ..with("Flat roads: the grade stays under 0.5 %; stops, braking, bends.")
            },
            "stop_and_go" => Scenario {
                cruise_duration_s: [8.0, 25.0],
                stop_probability: 0.8,
                stop_duration_s: [3.0, 25.0],
                cruise_speed_mps: [3.5, 6.0],
                ..with("City traffic: short stretches, many stops and ride-offs, long waits.")
            },
            "suspension_fork" => Scenario {
                suspension_fork: true,
                ..with("Suspension fork: the frame pitches nose-down 1–3° under braking, bobs with pedalling.")
            },
            "motor_2d" => Scenario {
                planar_mount: true,
                lever_arm_m: Some([0.45, 0.0, 0.3]),
                ..with("Motor unit: the mounting is a rotation about the bike y axis only (2D).")
            },
            "rack_lever_arm" => Scenario {
                ..with("Luggage rack: sensor 0.6–0.8 m behind/above the reference point, large lever-arm terms.")
            },
            "no_cadence" => Scenario {
                cadence_sensor: false,
                ..with("No crank cadence sensor: the cadence channel is absent.")
            },
            "no_barometer" => Scenario {
                barometer: false,
                ..with("No barometer: the pressure channel is absent; grade only from the IMU.")
            },
            "large_biases" => Scenario {
                accelerometer_bias_sigma_mps2: 0.09 * G,
                ..with("Large accelerometer offsets, up to 0.15 g per axis.")
            },
            "rough_road" => Scenario {
                road_roughness_per_mps: 0.25,
                ..with("Rough road: vibration 1–2 m/s² at cruising speed.")
            },
            "weak_sway" => Scenario {
                sway_scale: 0.25,
                ..with("Smooth rider: a quarter of the usual pedalling sway.")
            },
            "handlebar_phone" => Scenario {
                mount: Mount::Handlebar,
                lever_arm_m: Some([0.775, 0.0, 1.0]),
                ..with("Phone on the handlebar: turns with the steering about the tilted steer axis.")
            },
            "loose_mount" => Scenario {
                mount: Mount::Loose,
                ..with("Loose strap: the orientation wanders several degrees and jumps at jolts; not calibratable.")
            },
            "remount" => Scenario {
                mount: Mount::Remount,
                ..with("The sensor is remounted differently half-way through the ride.")
            },
            "no_braking" => Scenario {
                usable_braking: false,
                coast_probability: 1.0,
                ..with("No usable braking: the rider coasts to stops, brakes only gently or in bends.")
            },
            _ => return None,
        };
        Some(s)
    }

    /// The lever arm for this scenario and the drawn numbers: the fixed one if given, otherwise one
    /// typical for the mount (frame tube; rack for `rack_lever_arm`).
    pub(crate) fn draw_lever_arm(&self, rng: &mut super::rng::Rng) -> [f64; 3] {
        if let Some(r) = self.lever_arm_m {
            return r;
        }
        if self.name == "rack_lever_arm" {
            return [
                rng.uniform(-0.35, -0.15),
                rng.uniform(-0.05, 0.05),
                rng.uniform(0.6, 0.75),
            ];
        }
        [
            rng.uniform(0.2, 0.7),
            rng.uniform(-0.05, 0.05),
            rng.uniform(0.3, 0.9),
        ]
    }

    /// This scenario with other physics models.
    pub fn with_models(self, models: Models) -> Self {
        Scenario {
            models: ModelChoice::Fixed(models),
            ..self
        }
    }

    /// This scenario with a named physics variant of [`super::variants`] (`drawn` included), or
    /// `None` for an unknown name.
    pub fn with_variant(self, name: &str) -> Option<Self> {
        let models = ModelChoice::named(name)?;
        Some(Scenario { models, ..self })
    }

    /// Checks that every parameter is in its valid range, naming the first that is not.
    /// [`crate::sim::simulate`] never fails, but with out-of-range values (say from a user's JSON)
    /// it may produce meaningless data; call this first on untrusted scenarios.
    pub fn validate(&self) -> crate::Result<()> {
        self.validate_sampling()?;
        self.validate_plan()?;
        self.validate_road_and_rider()?;
        self.validate_sensors()?;
        self.validate_mount()
    }

    fn validate_sampling(&self) -> crate::Result<()> {
        let r = self.sample_rate_hz;
        check(
            "sample_rate_hz",
            r,
            r > 0.0 && r <= 10_000.0,
            "0 < rate <= 10000 Hz",
        )?;
        let jitter = self.timestamp_jitter_s;
        check(
            "timestamp_jitter_s",
            jitter,
            jitter >= 0.0,
            "a finite value >= 0 s",
        )?;
        if let Some(arm) = self.lever_arm_m {
            for v in arm {
                check("lever_arm_m", v, v.abs() <= 3.0, "components within ±3 m")?;
            }
        }
        Ok(())
    }

    fn validate_plan(&self) -> crate::Result<()> {
        range(
            "cruise_speed_mps",
            self.cruise_speed_mps,
            [1.0, 12.0],
            "low <= high within 1–12 m/s",
        )?;
        non_negative("speed_wander_mps", self.speed_wander_mps)?;
        range(
            "cruise_duration_s",
            self.cruise_duration_s,
            [1.0, 1e6],
            "low <= high, from 1 s",
        )?;
        range(
            "stop_duration_s",
            self.stop_duration_s,
            [0.5, 1e6],
            "low <= high, from 0.5 s",
        )?;
        probability("stop_probability", self.stop_probability)?;
        probability("coast_probability", self.coast_probability)?;
        probability("hard_braking_probability", self.hard_braking_probability)?;
        probability(
            "braking_while_turning_probability",
            self.braking_while_turning_probability,
        )?;
        range(
            "braking_deceleration_mps2",
            self.braking_deceleration_mps2,
            [0.1, 9.0],
            "low <= high within 0.1–9 m/s²",
        )?;
        non_negative("turns_per_minute", self.turns_per_minute)
    }

    fn validate_road_and_rider(&self) -> crate::Result<()> {
        let lean = self.max_turn_lean_deg;
        check(
            "max_turn_lean_deg",
            lean,
            (0.0..=30.0).contains(&lean),
            "0–30°",
        )?;
        let grade = self.max_grade;
        check("max_grade", grade, (0.0..=0.3).contains(&grade), "0–0.3")?;
        range(
            "grade_wavelength_m",
            self.grade_wavelength_m,
            [1.0, 1e6],
            "low <= high, from 1 m",
        )?;
        non_negative("road_roughness_per_mps", self.road_roughness_per_mps)?;
        non_negative("sway_scale", self.sway_scale)
    }

    fn validate_sensors(&self) -> crate::Result<()> {
        let baro = self.barometer_rate_hz;
        check(
            "barometer_rate_hz",
            baro,
            baro > 0.0 && baro <= self.sample_rate_hz,
            "0 < rate <= sample_rate_hz",
        )?;
        range(
            "wheel_circumference_m",
            self.wheel_circumference_m,
            [0.5, 4.0],
            "low <= high within 0.5–4 m",
        )?;
        let timeout = self.pulse_timeout_s;
        check(
            "pulse_timeout_s",
            timeout,
            timeout > 0.0,
            "a finite value > 0 s",
        )?;
        non_negative(
            "accelerometer_bias_sigma_mps2",
            self.accelerometer_bias_sigma_mps2,
        )?;
        non_negative(
            "accelerometer_bias_limit_mps2",
            self.accelerometer_bias_limit_mps2,
        )?;
        non_negative("gyroscope_bias_sigma_dps", self.gyroscope_bias_sigma_dps)?;
        non_negative("scale_error_sigma", self.scale_error_sigma)
    }

    fn validate_mount(&self) -> crate::Result<()> {
        non_negative("loose_wander_deg", self.loose_wander_deg)?;
        non_negative("loose_jolts_per_minute", self.loose_jolts_per_minute)?;
        probability("remount_time_fraction", self.remount_time_fraction)
    }

    /// Whether a mounting estimator should be able to calibrate this ride.
    pub fn expected_calibratable(&self) -> bool {
        self.usable_braking && self.mount != Mount::Loose
    }
}

/// A `[low, high]` range with low <= high inside `limits`.
fn range(
    field: &'static str,
    r: [f64; 2],
    limits: [f64; 2],
    expected: &'static str,
) -> crate::Result<()> {
    check(field, r[0], r[0] >= limits[0] && r[0] <= r[1], expected)?;
    check(field, r[1], r[1] <= limits[1], expected)
}

fn probability(field: &'static str, p: f64) -> crate::Result<()> {
    check(
        field,
        p,
        (0.0..=1.0).contains(&p),
        "a probability in [0, 1]",
    )
}

fn non_negative(field: &'static str, x: f64) -> crate::Result<()> {
    check(field, x, x >= 0.0, "a finite value >= 0")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_name_resolves_to_a_scenario_of_that_name() {
        for name in Scenario::names() {
            let s = Scenario::named(name).expect(name);
            assert_eq!(&s.name, name);
            assert!(!s.description.is_empty());
        }
        assert!(Scenario::named("no_such_ride").is_none());
        assert_eq!(Scenario::names().len(), 15);
    }

    #[test]
    fn library_scenarios_are_valid_and_bad_values_are_named() {
        for name in Scenario::names() {
            let s = Scenario::named(name).expect(name);
            assert_eq!(s.validate(), Ok(()), "{name}");
        }
        let bad = Scenario {
            cruise_speed_mps: [6.0, 3.0],
            ..Scenario::default()
        };
        match bad.validate() {
            Err(crate::Error::InvalidSetting { field, value, .. }) => {
                assert_eq!(field, "cruise_speed_mps");
                assert_eq!(value, 6.0);
            }
            other => panic!("expected an invalid setting, got {other:?}"),
        }
        let nan_rate = Scenario {
            sample_rate_hz: f64::NAN,
            ..Scenario::default()
        };
        assert!(nan_rate.validate().is_err());
        // simulate() still copes with it (falls back to 100 Hz) instead of panicking.
        assert_eq!(crate::sim::simulate(&nan_rate, 1, 1.0).samples.len(), 101);
    }

    #[test]
    fn scenario_round_trips_through_json() {
        let s = Scenario::named("handlebar_phone").expect("known");
        let json = serde_json::to_string(&s).expect("serialise");
        assert!(json.contains("\"mount\":\"handlebar\""));
        let back: Scenario = serde_json::from_str(&json).expect("parse");
        assert_eq!(back, s);
    }

    #[test]
    fn models_round_trip_and_scenario_json_without_them_means_the_baseline() {
        for name in ["drawn", "all_alternatives", "imu_1khz"] {
            let s = Scenario::default().with_variant(name).expect("known");
            let json = serde_json::to_string(&s).expect("serialise");
            let back: Scenario = serde_json::from_str(&json).expect("parse");
            assert_eq!(back, s, "{name}");
        }
        let mut value = serde_json::to_value(Scenario::default()).expect("serialise");
        value.as_object_mut().expect("object").remove("models");
        let old: Scenario = serde_json::from_value(value).expect("a scenario from before variants");
        assert_eq!(old.models, ModelChoice::default());
        assert_eq!(old.models.variant_name(), "baseline");
    }
}
