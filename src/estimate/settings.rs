//! Every threshold, window and gain of the estimator, with units in the names and documented
//! defaults. Missing fields in serialized settings take their default.

use serde::{Deserialize, Serialize};

use crate::error::check_setting as check;
use crate::Result;

/// Which estimation method runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Method {
    /// The default and most accurate method: sway plane from the complex cadence-frequency
    /// spectrum of the gyroscope, robust combination of all braking vectors, bias from sums
    /// re-rotated with the current orientation.
    #[default]
    Robust,
    /// Faithful to Schnee et al. 2020: eq. 6 sway ("tip-steer") vector with four sign variants,
    /// `y = ts × a_dec` (eq. 9), proportional bias feedback with gains β and η.
    Paper,
}

impl std::fmt::Display for Method {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl Method {
    /// `"robust"` or `"paper"`, as serialized.
    pub fn name(&self) -> &'static str {
        match self {
            Method::Robust => "robust",
            Method::Paper => "paper",
        }
    }
}

/// Whether the mounting is a general 3D rotation or a rotation about the bike's y axis only.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
pub enum ModeChoice {
    /// Decide from the data: 2D when the estimated lateral axis lies along sensor +y.
    #[default]
    #[serde(rename = "auto")]
    Auto,
    /// Sensor y is bike y (sensor in the motor unit); only the angle about y is estimated.
    #[serde(rename = "2d")]
    TwoD,
    /// General 3D mounting.
    #[serde(rename = "3d")]
    ThreeD,
}

/// All tunable numbers of the estimator. Defaults are the values in each field's doc.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Settings {
    /// Estimation method. Default `robust`.
    pub method: Method,
    /// 2D / 3D choice. Default `auto`.
    pub mode: ModeChoice,
    /// Highest sample rate the preallocated buffers are sized for, Hz. Default 400.
    pub max_sample_rate_hz: f64,
    /// Length of the raw-sample ring buffer, s (must hold a braking with its steady window and a
    /// constant-speed event). Default 20.
    pub buffer_duration_s: f64,
    /// A step between samples longer than this is a gap: all windows restart. Default 0.5 s.
    pub max_time_gap_s: f64,
    /// No speed update for this long means the wheel stands still (speed 0). Default 3 s.
    pub speed_timeout_s: f64,
    /// No cadence value for this long means no pedalling. Default 3 s.
    pub cadence_timeout_s: f64,
    /// A braking: speed falls at least this fast between consecutive wheel updates (the paper's
    /// everyday brakings are 0.7–2.6 m/s²; gentler slowing is mostly coasting). Default 0.7 m/s².
    pub braking_min_deceleration_mps2: f64,
    /// Shortest braking, s. Default 1.0.
    pub braking_min_duration_s: f64,
    /// Lowest speed at the start of a braking, m/s. Default 2.0.
    pub braking_min_speed_mps: f64,
    /// Steady-speed window before a braking (m_I), s. Default 1.5.
    pub braking_steady_window_s: f64,
    /// Steady window: the speeds in it may spread by at most this times the window length,
    /// m/s² (0.35 × 1.5 s = 0.53 m/s). Default 0.35.
    pub braking_steady_max_acceleration_mps2: f64,
    /// Largest change of the mean attitude between the steady window and the braking (from the
    /// bias-corrected gyroscope), deg. The robust method corrects a_dec for it; the paper method
    /// only rejects. Default 3.0.
    pub braking_max_rotation_deg: f64,
    /// Robust method: the same limit when the change is corrected for, deg. Default 10.
    pub braking_max_corrected_rotation_deg: f64,
    /// Largest mean angular rate (turning) over steady window and braking, deg/s. Default 3.0.
    pub braking_max_turn_rate_dps: f64,
    /// |a_dec| must be within this factor of the speed-derived deceleration (both ways). Default 2.0.
    pub braking_magnitude_ratio_max: f64,
    /// Robust method: also take the forward axis from the regression of the constant-speed
    /// events' accelerometer on their expected forward force (grades, speed changes) and combine
    /// it with the brakings'. Default true.
    pub slope_forward_axis: bool,
    /// Robust method: braking vectors farther than this from the consensus are outliers, deg.
    /// Default 8.
    pub braking_outlier_cone_deg: f64,
    /// Sway analysis window, s (paper: 300 samples at 100 Hz). Default 3.0.
    pub sway_window_s: f64,
    /// Lowest cadence for a sway window, rpm. Default 20.
    pub sway_min_cadence_rpm: f64,
    /// Largest relative cadence variation ((max − min)/mean) inside a window. Default 0.25.
    pub sway_max_cadence_variation: f64,
    /// Lowest speed during a sway window, m/s. Default 1.5.
    pub sway_min_speed_mps: f64,
    /// Largest mean angular rate during a sway window (turning), deg/s. Default 8.
    pub sway_max_turn_rate_dps: f64,
    /// Standstill analysis block, s; consecutive quiet blocks form a standstill. Default 0.5.
    pub standstill_block_s: f64,
    /// Shortest standstill, s. Default 1.0.
    pub standstill_min_duration_s: f64,
    /// Largest gyroscope standard deviation (per axis) at standstill, deg/s. Default 0.5.
    pub standstill_max_gyroscope_std_dps: f64,
    /// Largest accelerometer standard deviation (per axis) at standstill, m/s². Default 0.15.
    pub standstill_max_accelerometer_std_mps2: f64,
    /// Shortest constant-speed event, s. Default 4.
    pub constant_speed_min_duration_s: f64,
    /// Longest constant-speed event (longer runs are split), s. Default 12.
    pub constant_speed_max_duration_s: f64,
    /// Largest speed change within a constant-speed event (from its first speed), m/s.
    /// Default 0.5.
    pub constant_speed_max_speed_change_mps: f64,
    /// Lowest speed for a constant-speed event, m/s. Default 2.5.
    pub constant_speed_min_speed_mps: f64,
    /// Largest mean angular rate during a constant-speed event (turning), deg/s. Default 3.
    pub constant_speed_max_turn_rate_dps: f64,
    /// Shortest distance of a constant-speed event (slope baseline), m. Default 15.
    pub constant_speed_min_distance_m: f64,
    /// Time constant of the barometric-altitude low-pass, s. Default 1.0.
    pub altitude_time_constant_s: f64,
    /// Largest believable road grade |sin θ|. Default 0.25.
    pub max_road_grade: f64,
    /// Paper method: proportional bias-feedback gain β for the bike x and z axes. Default 0.2.
    pub bias_gain_beta: f64,
    /// Paper method: proportional bias-feedback gain η for the bike y axis. Default 0.2.
    pub bias_gain_eta: f64,
    /// Accepted brakings needed before an orientation is reported. Default 1.
    pub orientation_min_braking_events: u32,
    /// Sway windows needed before a 3D orientation is reported. Default 3. (Settings key
    /// `orientation_min_tip_steer_windows`, as it always was; `orientation_min_sway_windows` is
    /// read too.)
    #[serde(
        rename = "orientation_min_tip_steer_windows",
        alias = "orientation_min_sway_windows"
    )]
    pub orientation_min_sway_windows: u32,
    /// Status "calibrated" needs at least this many accepted brakings. Default 3.
    pub calibrated_min_braking_events: u32,
    /// Status "calibrated" needs at least this many sway windows. Default 20. (Settings key
    /// `calibrated_min_tip_steer_windows`; `calibrated_min_sway_windows` is read too.)
    #[serde(
        rename = "calibrated_min_tip_steer_windows",
        alias = "calibrated_min_sway_windows"
    )]
    pub calibrated_min_sway_windows: u32,
    /// Status "calibrated" needs at least this many constant-speed events. Default 10.
    pub calibrated_min_constant_speed_events: u32,
    /// Status "calibrated" needs the orientation uncertainty below this, deg. Default 2.0.
    pub calibrated_max_orientation_uncertainty_deg: f64,
    /// Status "calibrated" needs `orientation_bound_95_deg` at or below this, deg. Default 1.5.
    pub calibrated_max_orientation_bound_95_deg: f64,
    /// Status "calibrated" needs the largest per-axis 95 % accelerometer-bias bound at or below
    /// this, g (rides without a barometer: the lateral axis only). Default 0.01.
    pub calibrated_max_acc_bias_bound_95_g: f64,
    /// Hysteresis: once calibrated, the status stays while both bounds are within this factor of
    /// their limits. Default 1.25.
    pub calibrated_release_factor: f64,
    /// Added in quadrature to each axis's 1σ before the 95 % bounds, deg: the error all events
    /// share, which their scatter cannot show. Default 0.15.
    pub orientation_bound_floor_deg: f64,
    /// Below this mean IMU sample rate the method does not work (cadence-frequency sway, braking
    /// windows): the ride is never calibrated and the reason says so, Hz. Default 20.
    pub min_sample_rate_hz: f64,
    /// Bias estimates are reported once this many constant-speed events were used. Default 3.
    pub bias_min_constant_speed_events: u32,
    /// Auto mode: 2D when the lateral axis is within this angle of sensor +y, deg. Default 4.
    pub mode_2d_tolerance_deg: f64,
    /// Mount not rigid when the RMS angle of braking vectors around their mean exceeds this, deg,
    /// while there is no fit over every speed change (the paper's method, or too few spans yet;
    /// with the fit, such brakings are only searched for a remount's split). Default 12.
    pub rigid_max_braking_spread_deg: f64,
    /// Mount not rigid when more than this fraction of braking vectors are outliers (same
    /// condition). Default 0.5.
    pub rigid_max_outlier_fraction: f64,
    /// Rigidity is judged once this many brakings were accepted. Default 4.
    pub rigid_min_braking_events: u32,
    /// Mount not rigid when the lateral tilt of the sensor against the bike (from 2-s means of the
    /// bike-frame lateral specific force not explained by turning) wanders by more than this RMS,
    /// deg. Default 2.0.
    pub rigid_max_lateral_wander_deg: f64,
    /// Handlebar detection: the sensor turns with the steering when the bike-frame lateral
    /// specific force grows with the path curvature (yaw rate / speed) by more than this gain,
    /// m/s² per rad/m (a handlebar sensor gives about g·tan λ·wheelbase ≈ 3). Default 1.2.
    pub handlebar_min_gain_mps2_per_radpm: f64,
    /// Handlebar detection needs this much turning evidence: Σ (curvature − mean)² · block time,
    /// rad²/m²·s. Default 0.01.
    pub handlebar_min_evidence: f64,
    /// Remount: the 5-s gravity direction leaves the 120-s direction by more than this, deg.
    /// Default 25.
    pub remount_min_angle_deg: f64,
    /// Remount: for at least this long, s. Default 15.
    pub remount_min_duration_s: f64,
    /// Interval between history snapshots, s (doubled when the history is full). Default 1.
    pub history_interval_s: f64,
    /// Most history snapshots kept (memory bound). Default 4096.
    pub history_max_snapshots: usize,
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            method: Method::Robust,
            mode: ModeChoice::Auto,
            max_sample_rate_hz: 400.0,
            buffer_duration_s: 20.0,
            max_time_gap_s: 0.5,
            speed_timeout_s: 3.0,
            cadence_timeout_s: 3.0,
            braking_min_deceleration_mps2: 0.7,
            braking_min_duration_s: 1.0,
            braking_min_speed_mps: 2.0,
            braking_steady_window_s: 1.5,
            braking_steady_max_acceleration_mps2: 0.35,
            braking_max_rotation_deg: 3.0,
            braking_max_corrected_rotation_deg: 10.0,
            braking_max_turn_rate_dps: 3.0,
            braking_magnitude_ratio_max: 2.0,
            braking_outlier_cone_deg: 8.0,
            slope_forward_axis: true,
            sway_window_s: 3.0,
            sway_min_cadence_rpm: 20.0,
            sway_max_cadence_variation: 0.25,
            sway_min_speed_mps: 1.5,
            sway_max_turn_rate_dps: 8.0,
            standstill_block_s: 0.5,
            standstill_min_duration_s: 1.0,
            standstill_max_gyroscope_std_dps: 0.5,
            standstill_max_accelerometer_std_mps2: 0.15,
            constant_speed_min_duration_s: 4.0,
            constant_speed_max_duration_s: 12.0,
            constant_speed_max_speed_change_mps: 0.5,
            constant_speed_min_speed_mps: 2.5,
            constant_speed_max_turn_rate_dps: 3.0,
            constant_speed_min_distance_m: 15.0,
            altitude_time_constant_s: 1.0,
            max_road_grade: 0.25,
            bias_gain_beta: 0.2,
            bias_gain_eta: 0.2,
            orientation_min_braking_events: 1,
            orientation_min_sway_windows: 3,
            calibrated_min_braking_events: 3,
            calibrated_min_sway_windows: 20,
            calibrated_min_constant_speed_events: 10,
            calibrated_max_orientation_uncertainty_deg: 2.0,
            calibrated_max_orientation_bound_95_deg: 1.5,
            calibrated_max_acc_bias_bound_95_g: 0.01,
            calibrated_release_factor: 1.25,
            orientation_bound_floor_deg: 0.15,
            min_sample_rate_hz: 20.0,
            bias_min_constant_speed_events: 3,
            mode_2d_tolerance_deg: 4.0,
            rigid_max_braking_spread_deg: 12.0,
            rigid_max_outlier_fraction: 0.5,
            rigid_min_braking_events: 4,
            rigid_max_lateral_wander_deg: 2.0,
            handlebar_min_gain_mps2_per_radpm: 1.2,
            handlebar_min_evidence: 0.01,
            remount_min_angle_deg: 25.0,
            remount_min_duration_s: 15.0,
            history_interval_s: 1.0,
            history_max_snapshots: 4096,
        }
    }
}

fn positive(field: &'static str, value: f64) -> Result<()> {
    check(field, value, value > 0.0, "a finite number > 0")
}

impl Settings {
    /// Checks every field's range; the error names the first offending field.
    pub fn validate(&self) -> Result<()> {
        self.validate_windows()?;
        self.validate_events()?;
        self.validate_status()?;
        self.validate_mount()?;
        Ok(())
    }

    /// Sample rate, buffers, timeouts and the braking windows.
    fn validate_windows(&self) -> Result<()> {
        check(
            "max_sample_rate_hz",
            self.max_sample_rate_hz,
            (1.0..=10_000.0).contains(&self.max_sample_rate_hz),
            "1 to 10000 Hz",
        )?;
        check(
            "buffer_duration_s",
            self.buffer_duration_s,
            (2.0..=120.0).contains(&self.buffer_duration_s),
            "2 to 120 s",
        )?;
        positive("max_time_gap_s", self.max_time_gap_s)?;
        positive(
            "calibrated_max_orientation_bound_95_deg",
            self.calibrated_max_orientation_bound_95_deg,
        )?;
        positive(
            "calibrated_max_acc_bias_bound_95_g",
            self.calibrated_max_acc_bias_bound_95_g,
        )?;
        check(
            "calibrated_release_factor",
            self.calibrated_release_factor,
            (1.0..=10.0).contains(&self.calibrated_release_factor),
            "1 to 10",
        )?;
        check(
            "orientation_bound_floor_deg",
            self.orientation_bound_floor_deg,
            (0.0..=10.0).contains(&self.orientation_bound_floor_deg),
            "0 to 10 deg",
        )?;
        check(
            "min_sample_rate_hz",
            self.min_sample_rate_hz,
            (0.0..=1000.0).contains(&self.min_sample_rate_hz),
            "0 to 1000 Hz",
        )?;
        positive("speed_timeout_s", self.speed_timeout_s)?;
        positive("cadence_timeout_s", self.cadence_timeout_s)?;
        positive(
            "braking_min_deceleration_mps2",
            self.braking_min_deceleration_mps2,
        )?;
        positive("braking_min_duration_s", self.braking_min_duration_s)?;
        check(
            "braking_min_speed_mps",
            self.braking_min_speed_mps,
            self.braking_min_speed_mps >= 0.0,
            "a finite number ≥ 0",
        )?;
        Ok(())
    }

    /// Sway, standstill and constant-speed events.
    fn validate_events(&self) -> Result<()> {
        positive("braking_steady_window_s", self.braking_steady_window_s)?;
        check(
            "braking_steady_window_s",
            self.braking_steady_window_s,
            self.braking_steady_window_s + self.braking_min_duration_s < self.buffer_duration_s,
            "steady window + shortest braking shorter than buffer_duration_s",
        )?;
        positive(
            "braking_steady_max_acceleration_mps2",
            self.braking_steady_max_acceleration_mps2,
        )?;
        positive("braking_max_rotation_deg", self.braking_max_rotation_deg)?;
        positive(
            "braking_max_corrected_rotation_deg",
            self.braking_max_corrected_rotation_deg,
        )?;
        positive("braking_max_turn_rate_dps", self.braking_max_turn_rate_dps)?;
        check(
            "braking_magnitude_ratio_max",
            self.braking_magnitude_ratio_max,
            self.braking_magnitude_ratio_max >= 1.0,
            "a finite number ≥ 1",
        )?;
        check(
            "braking_outlier_cone_deg",
            self.braking_outlier_cone_deg,
            self.braking_outlier_cone_deg > 0.0 && self.braking_outlier_cone_deg < 90.0,
            "0 to 90 degrees",
        )?;
        check(
            "sway_window_s",
            self.sway_window_s,
            self.sway_window_s >= 0.5 && self.sway_window_s < self.buffer_duration_s,
            "0.5 s to buffer_duration_s",
        )?;
        positive("sway_min_cadence_rpm", self.sway_min_cadence_rpm)?;
        positive(
            "sway_max_cadence_variation",
            self.sway_max_cadence_variation,
        )?;
        check(
            "sway_min_speed_mps",
            self.sway_min_speed_mps,
            self.sway_min_speed_mps >= 0.0,
            "a finite number ≥ 0",
        )?;
        positive("sway_max_turn_rate_dps", self.sway_max_turn_rate_dps)?;
        Ok(())
    }

    /// Altitude, gains and the status thresholds.
    fn validate_status(&self) -> Result<()> {
        positive("standstill_block_s", self.standstill_block_s)?;
        positive("standstill_min_duration_s", self.standstill_min_duration_s)?;
        positive(
            "standstill_max_gyroscope_std_dps",
            self.standstill_max_gyroscope_std_dps,
        )?;
        positive(
            "standstill_max_accelerometer_std_mps2",
            self.standstill_max_accelerometer_std_mps2,
        )?;
        positive(
            "constant_speed_min_duration_s",
            self.constant_speed_min_duration_s,
        )?;
        check(
            "constant_speed_max_duration_s",
            self.constant_speed_max_duration_s,
            self.constant_speed_max_duration_s >= self.constant_speed_min_duration_s
                && self.constant_speed_max_duration_s < self.buffer_duration_s,
            "between constant_speed_min_duration_s and buffer_duration_s",
        )?;
        positive(
            "constant_speed_max_speed_change_mps",
            self.constant_speed_max_speed_change_mps,
        )?;
        check(
            "constant_speed_min_speed_mps",
            self.constant_speed_min_speed_mps,
            self.constant_speed_min_speed_mps >= 0.0,
            "a finite number ≥ 0",
        )?;
        positive(
            "constant_speed_max_turn_rate_dps",
            self.constant_speed_max_turn_rate_dps,
        )?;
        positive(
            "constant_speed_min_distance_m",
            self.constant_speed_min_distance_m,
        )?;
        positive("altitude_time_constant_s", self.altitude_time_constant_s)?;
        check(
            "max_road_grade",
            self.max_road_grade,
            self.max_road_grade > 0.0 && self.max_road_grade < 1.0,
            "0 to 1",
        )?;
        check(
            "bias_gain_beta",
            self.bias_gain_beta,
            self.bias_gain_beta > 0.0 && self.bias_gain_beta <= 1.0,
            "0 < β ≤ 1",
        )?;
        Ok(())
    }

    /// Mount checks and history.
    fn validate_mount(&self) -> Result<()> {
        check(
            "bias_gain_eta",
            self.bias_gain_eta,
            self.bias_gain_eta > 0.0 && self.bias_gain_eta <= 1.0,
            "0 < η ≤ 1",
        )?;
        let counts = [
            (
                "orientation_min_braking_events",
                self.orientation_min_braking_events,
            ),
            (
                "calibrated_min_braking_events",
                self.calibrated_min_braking_events,
            ),
            (
                "bias_min_constant_speed_events",
                self.bias_min_constant_speed_events,
            ),
            ("rigid_min_braking_events", self.rigid_min_braking_events),
        ];
        for (field, value) in counts {
            check(field, f64::from(value), value >= 1, "an integer ≥ 1")?;
        }
        positive(
            "calibrated_max_orientation_uncertainty_deg",
            self.calibrated_max_orientation_uncertainty_deg,
        )?;
        check(
            "mode_2d_tolerance_deg",
            self.mode_2d_tolerance_deg,
            self.mode_2d_tolerance_deg > 0.0 && self.mode_2d_tolerance_deg < 45.0,
            "0 to 45 degrees",
        )?;
        positive(
            "rigid_max_braking_spread_deg",
            self.rigid_max_braking_spread_deg,
        )?;
        check(
            "rigid_max_outlier_fraction",
            self.rigid_max_outlier_fraction,
            self.rigid_max_outlier_fraction > 0.0 && self.rigid_max_outlier_fraction <= 1.0,
            "0 to 1",
        )?;
        positive(
            "handlebar_min_gain_mps2_per_radpm",
            self.handlebar_min_gain_mps2_per_radpm,
        )?;
        positive("handlebar_min_evidence", self.handlebar_min_evidence)?;
        positive(
            "rigid_max_lateral_wander_deg",
            self.rigid_max_lateral_wander_deg,
        )?;
        check(
            "remount_min_angle_deg",
            self.remount_min_angle_deg,
            self.remount_min_angle_deg > 0.0 && self.remount_min_angle_deg < 180.0,
            "0 to 180 degrees",
        )?;
        positive("remount_min_duration_s", self.remount_min_duration_s)?;
        positive("history_interval_s", self.history_interval_s)?;
        check(
            "history_max_snapshots",
            self.history_max_snapshots as f64,
            (2..=1_000_000).contains(&self.history_max_snapshots),
            "2 to 1000000",
        )?;
        Ok(())
    }

    /// Capacity of the raw-sample ring buffer, samples.
    pub(crate) fn buffer_capacity(&self) -> usize {
        (self.buffer_duration_s * self.max_sample_rate_hz).ceil() as usize + 8
    }

    /// Capacity of one sway window, samples.
    pub(crate) fn sway_capacity(&self) -> usize {
        (self.sway_window_s * self.max_sample_rate_hz * 1.5).ceil() as usize + 8
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Error;

    #[test]
    fn defaults_validate_and_missing_fields_take_defaults() {
        Settings::default().validate().unwrap();
        let s: Settings =
            serde_json::from_str(r#"{"method":"paper","mode":"2d","sway_window_s":4.0}"#).unwrap();
        assert_eq!(s.method, Method::Paper);
        assert_eq!(s.mode, ModeChoice::TwoD);
        assert_eq!(s.sway_window_s, 4.0);
        assert_eq!(s.max_time_gap_s, 0.5);
        assert_eq!(
            serde_json::to_string(&ModeChoice::ThreeD).unwrap(),
            "\"3d\""
        );
    }

    #[test]
    fn invalid_setting_names_the_field() {
        let s = Settings {
            bias_gain_beta: 1.5,
            ..Settings::default()
        };
        match s.validate() {
            Err(Error::InvalidSetting { field, value, .. }) => {
                assert_eq!(field, "bias_gain_beta");
                assert_eq!(value, 1.5);
            }
            other => panic!("expected InvalidSetting, got {other:?}"),
        }
        let s = Settings {
            max_time_gap_s: f64::NAN,
            ..Settings::default()
        };
        assert!(matches!(
            s.validate(),
            Err(Error::InvalidSetting {
                field: "max_time_gap_s",
                ..
            })
        ));
    }
}
