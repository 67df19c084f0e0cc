//! What the dashboard shows, computed in Rust so that the page only draws: columns of a ride,
//! min/max decimation for display, altitude and slope from pressure and speed, the gyroscope
//! spectrum of a pedalling window, and the calibration (its JSON schema and how it is applied).
//!
//! Nothing here estimates the mounting: that is [`crate::estimate`]. Decimation is for drawing
//! only; the estimator always sees every sample.

use serde::{Deserialize, Serialize};

use crate::estimate::{altitude_from_pressure_m, Estimate, Estimator};
use crate::frame::{from_rows, roll_pitch_yaw_deg, vec3};
use crate::{Error, Result, Sample};

/// The `schema` value of calibration JSON files this version writes and reads.
pub const CALIBRATION_SCHEMA: &str = "veloframe.calibration/1";

/// A channel that only some rows carry: the times that have a value and the values.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct SparseSeries {
    /// Times of the rows that carry a value, seconds.
    pub time_s: Vec<f64>,
    /// The values, in the channel's unit.
    pub value: Vec<f64>,
}

/// A ride as columns (one `Vec` per channel), the shape plotting libraries want.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Columns {
    /// Sample times, seconds.
    pub time_s: Vec<f64>,
    /// Accelerometer x, y, z (sensor frame), m/s², one entry per sample.
    pub accelerometer_mps2: [Vec<f64>; 3],
    /// Gyroscope x, y, z (sensor frame), °/s, one entry per sample.
    pub gyroscope_dps: [Vec<f64>; 3],
    /// Wheel speed, m/s, at the rows that carry it.
    pub speed_mps: SparseSeries,
    /// Cadence, rpm, at the rows that carry it.
    pub cadence_rpm: SparseSeries,
    /// Barometric pressure, Pa, at the rows that carry it.
    pub pressure_pa: SparseSeries,
}

impl Columns {
    /// Splits samples into columns.
    pub fn from_samples(samples: &[Sample]) -> Columns {
        let n = samples.len();
        let mut c = Columns {
            time_s: Vec::with_capacity(n),
            accelerometer_mps2: std::array::from_fn(|_| Vec::with_capacity(n)),
            gyroscope_dps: std::array::from_fn(|_| Vec::with_capacity(n)),
            ..Columns::default()
        };
        for s in samples {
            c.time_s.push(s.time_s);
            for k in 0..3 {
                c.accelerometer_mps2[k].push(s.accelerometer_mps2[k]);
                c.gyroscope_dps[k].push(s.gyroscope_dps[k]);
            }
            for (series, value) in [
                (&mut c.speed_mps, s.speed_mps),
                (&mut c.cadence_rpm, s.cadence_rpm),
                (&mut c.pressure_pa, s.pressure_pa),
            ] {
                if let Some(v) = value {
                    series.time_s.push(s.time_s);
                    series.value.push(v);
                }
            }
        }
        c
    }

    /// A dense column by name: `acc_x_mps2`, `acc_y_mps2`, `acc_z_mps2`, `gyro_x_dps`,
    /// `gyro_y_dps`, `gyro_z_dps` (the canonical CSV names) or `time_s`.
    pub fn dense(&self, name: &str) -> Option<&[f64]> {
        Some(match name {
            "time_s" => &self.time_s,
            "acc_x_mps2" => &self.accelerometer_mps2[0],
            "acc_y_mps2" => &self.accelerometer_mps2[1],
            "acc_z_mps2" => &self.accelerometer_mps2[2],
            "gyro_x_dps" => &self.gyroscope_dps[0],
            "gyro_y_dps" => &self.gyroscope_dps[1],
            "gyro_z_dps" => &self.gyroscope_dps[2],
            _ => return None,
        })
    }

    /// A sparse channel by name: `speed_mps`, `cadence_rpm`, `pressure_pa`.
    pub fn sparse(&self, name: &str) -> Option<&SparseSeries> {
        match name {
            "speed_mps" => Some(&self.speed_mps),
            "cadence_rpm" => Some(&self.cadence_rpm),
            "pressure_pa" => Some(&self.pressure_pa),
            _ => None,
        }
    }
}

/// Series reduced for display: one shared time column and one column per input series.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Decimated {
    /// Times, seconds, increasing.
    pub time_s: Vec<f64>,
    /// One column per input series, each as long as `time_s`.
    pub values: Vec<Vec<f64>>,
}

/// Reduces series that share the time column `time_s` to at most about `2 · buckets` points
/// between `start_s` and `end_s`, keeping each bucket's minimum and maximum (in the order they
/// occur), so that peaks stay visible when a long ride is drawn at screen width.
///
/// One sample either side of the range is kept so that lines run to the plot's edges. When the
/// range holds no more than `2 · buckets` samples they are returned unchanged. `NaN` values are
/// ignored in the minimum and maximum; a bucket with no finite value gives `NaN`.
pub fn decimate_min_max(
    time_s: &[f64],
    series: &[&[f64]],
    start_s: f64,
    end_s: f64,
    buckets: usize,
) -> Result<Decimated> {
    if let Some(bad) = series.iter().find(|s| s.len() != time_s.len()) {
        return Err(Error::InvalidArgument(format!(
            "decimate: a series has {} values but the time column has {}",
            bad.len(),
            time_s.len()
        )));
    }
    if !(start_s.is_finite() && end_s.is_finite() && start_s <= end_s) {
        return Err(Error::InvalidArgument(format!(
            "decimate: the range {start_s} s .. {end_s} s is not an increasing pair of finite numbers"
        )));
    }
    if buckets == 0 {
        return Err(Error::InvalidArgument(
            "decimate: buckets must be at least 1".to_string(),
        ));
    }
    let first = time_s.partition_point(|&t| t < start_s).saturating_sub(1);
    let last = (time_s.partition_point(|&t| t <= end_s) + 1).min(time_s.len());
    let mut out = Decimated {
        time_s: Vec::new(),
        values: vec![Vec::new(); series.len()],
    };
    if first >= last {
        return Ok(out);
    }
    if last - first <= 2 * buckets {
        out.time_s = time_s[first..last].to_vec();
        out.values = series.iter().map(|s| s[first..last].to_vec()).collect();
        return Ok(out);
    }
    let width_s = (end_s - start_s).max(f64::MIN_POSITIVE) / buckets as f64;
    let bucket_of =
        |t: f64| (((t - start_s) / width_s).floor().max(-1.0) as i64).min(buckets as i64);
    let mut i = first;
    while i < last {
        let bucket = bucket_of(time_s[i]);
        let mut j = i + 1;
        while j < last && bucket_of(time_s[j]) == bucket {
            j += 1;
        }
        if j - i == 1 {
            out.time_s.push(time_s[i]);
            for (column, s) in out.values.iter_mut().zip(series) {
                column.push(s[i]);
            }
        } else {
            out.time_s.push(time_s[i]);
            out.time_s.push(time_s[j - 1]);
            for (column, s) in out.values.iter_mut().zip(series) {
                let (mut min, mut max) = ((f64::INFINITY, 0usize), (f64::NEG_INFINITY, 0usize));
                for (k, &v) in s[i..j].iter().enumerate() {
                    if v < min.0 {
                        min = (v, k);
                    }
                    if v > max.0 {
                        max = (v, k);
                    }
                }
                if min.0.is_finite() {
                    let (a, b) = if min.1 <= max.1 {
                        (min.0, max.0)
                    } else {
                        (max.0, min.0)
                    };
                    column.push(a);
                    column.push(b);
                } else {
                    column.push(f64::NAN);
                    column.push(f64::NAN);
                }
            }
        }
        i = j;
    }
    Ok(out)
}

/// Altitude over time (metres) from a pressure series (pascal): the estimator's barometric
/// formula, smoothed by a first-order low-pass of time constant `time_constant_s` (the
/// estimator's `altitude_time_constant_s`, so the plot shows what it sees). Pressures outside
/// 20–120 kPa or not finite are left out.
pub fn altitude_profile(pressure: &SparseSeries, time_constant_s: f64) -> SparseSeries {
    let mut out = SparseSeries::default();
    let mut state: Option<(f64, f64)> = None; // (time_s, altitude_m)
    for (&t, &p) in pressure.time_s.iter().zip(&pressure.value) {
        if !crate::limits::is_plausible_pressure_pa(p) {
            continue;
        }
        let h = altitude_from_pressure_m(p);
        let smoothed = match state {
            None => h,
            Some((t0, old)) if time_constant_s > 0.0 => {
                old + (1.0 - (-(t - t0).max(0.0) / time_constant_s).exp()) * (h - old)
            }
            Some(_) => h,
        };
        state = Some((t, smoothed));
        out.time_s.push(t);
        out.value.push(smoothed);
    }
    out
}

/// Distance ridden (metres) at each of `at_s` (increasing times), integrating the speed series,
/// each speed held until the next reading. Zero before the first reading.
pub fn distance_at_m(speed: &SparseSeries, at_s: &[f64]) -> Vec<f64> {
    let mut out = Vec::with_capacity(at_s.len());
    let (mut k, mut distance_m) = (0usize, 0.0);
    let mut last_t: Option<f64> = None;
    let mut current_mps = 0.0;
    for &t in at_s {
        while k < speed.time_s.len() && speed.time_s[k] <= t {
            if let Some(t0) = last_t {
                distance_m += current_mps * (speed.time_s[k] - t0);
            }
            last_t = Some(speed.time_s[k]);
            current_mps = if speed.value[k].is_finite() {
                speed.value[k].max(0.0)
            } else {
                0.0
            };
            k += 1;
        }
        let partial = last_t.map_or(0.0, |t0| current_mps * (t - t0));
        out.push(distance_m + partial);
    }
    out
}

/// Road slope, percent (rise over distance), at each altitude point: the altitude change across
/// the neighbouring points that span at least `span_m` of distance ridden, centred on the point.
/// `NaN` where less than half the span was ridden (standing still) or no speed is known.
pub fn slope_percent(altitude: &SparseSeries, speed: &SparseSeries, span_m: f64) -> SparseSeries {
    let distance = distance_at_m(speed, &altitude.time_s);
    let n = distance.len();
    let mut value = Vec::with_capacity(n);
    let (mut lo, mut hi) = (0usize, 0usize);
    for i in 0..n {
        while lo < i && distance[i] - distance[lo + 1] >= span_m / 2.0 {
            lo += 1;
        }
        hi = hi.max(i);
        while hi + 1 < n && distance[hi] - distance[i] < span_m / 2.0 {
            hi += 1;
        }
        let run_m = distance[hi] - distance[lo];
        value.push(if run_m >= span_m / 2.0 && run_m > 0.0 {
            100.0 * (altitude.value[hi] - altitude.value[lo]) / run_m
        } else {
            f64::NAN
        });
    }
    SparseSeries {
        time_s: altitude.time_s.clone(),
        value,
    }
}

/// The amplitude spectrum of the three gyroscope axes over one time window.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Spectrum {
    /// Frequencies, hertz, from 0 in equal steps.
    pub frequency_hz: Vec<f64>,
    /// Amplitude of gyroscope x, y, z at each frequency, °/s (a sine of amplitude A reads A).
    pub amplitude_dps: [Vec<f64>; 3],
    /// Mean cadence in the window, hertz (revolutions per second), when the ride has cadence.
    pub cadence_hz: Option<f64>,
    /// First sample time used, seconds.
    pub window_start_s: f64,
    /// Last sample time used, seconds.
    pub window_end_s: f64,
    /// Number of samples in the window.
    pub samples: usize,
}

/// The gyroscope amplitude spectrum (paper Fig. 5b) of the samples in
/// `[window_start_s, window_start_s + window_s)`, from 0 to `max_frequency_hz` in steps of
/// `step_hz`. Uses a Hann window and the samples' own time stamps (a direct Fourier sum), so
/// irregular sampling is handled; the mean of each axis is removed first.
pub fn gyroscope_spectrum(
    samples: &[Sample],
    window_start_s: f64,
    window_s: f64,
    max_frequency_hz: f64,
    step_hz: f64,
) -> Result<Spectrum> {
    let valid = |v: f64| v.is_finite() && v > 0.0;
    if !(window_start_s.is_finite() && valid(window_s) && valid(max_frequency_hz) && valid(step_hz))
    {
        return Err(Error::InvalidArgument(format!(
            "spectrum: window start {window_start_s} s, length {window_s} s, max {max_frequency_hz} Hz \
             and step {step_hz} Hz must be finite, and the last three positive"
        )));
    }
    let bins = (max_frequency_hz / step_hz).floor() as usize + 1;
    if bins > 100_000 {
        return Err(Error::InvalidArgument(format!(
            "spectrum: {bins} frequencies asked for; at most 100000"
        )));
    }
    let end_s = window_start_s + window_s;
    let first = samples.partition_point(|s| s.time_s < window_start_s);
    let last = samples.partition_point(|s| s.time_s < end_s);
    let window = &samples[first..last.max(first)];
    if window.len() < 8 {
        return Err(Error::InvalidArgument(format!(
            "spectrum: the window {window_start_s:.1} s .. {end_s:.1} s holds {} samples; need at least 8",
            window.len()
        )));
    }
    let (t0, t1) = (window[0].time_s, window[window.len() - 1].time_s);
    let span = (t1 - t0).max(f64::MIN_POSITIVE);
    let hann: Vec<f64> = window
        .iter()
        .map(|s| 0.5 - 0.5 * (2.0 * std::f64::consts::PI * (s.time_s - t0) / span).cos())
        .collect();
    let hann_sum: f64 = hann.iter().sum::<f64>().max(f64::MIN_POSITIVE);
    let frequency_hz: Vec<f64> = (0..bins).map(|k| k as f64 * step_hz).collect();
    let mut mean = [0.0; 3];
    for s in window {
        for (m, g) in mean.iter_mut().zip(s.gyroscope_dps) {
            *m += g / window.len() as f64;
        }
    }
    // X_a(f_k) = Σ_n v_a(n)·e^(−i·2π·k·Δf·(t_n − t0)): one sine and cosine per sample, then the
    // k-th power by repeated complex multiplication (wasm has no fast sin/cos).
    let mut re = [vec![0.0; bins], vec![0.0; bins], vec![0.0; bins]];
    let mut im = re.clone();
    for (s, w) in window.iter().zip(&hann) {
        let theta = 2.0 * std::f64::consts::PI * step_hz * (s.time_s - t0);
        let (base_re, base_im) = (theta.cos(), -theta.sin());
        let v: [f64; 3] = std::array::from_fn(|a| (s.gyroscope_dps[a] - mean[a]) * w);
        let (mut z_re, mut z_im) = (1.0, 0.0);
        for k in 0..bins {
            for a in 0..3 {
                re[a][k] += v[a] * z_re;
                im[a][k] += v[a] * z_im;
            }
            (z_re, z_im) = (
                z_re * base_re - z_im * base_im,
                z_re * base_im + z_im * base_re,
            );
        }
    }
    let amplitude_dps: [Vec<f64>; 3] = std::array::from_fn(|a| {
        re[a]
            .iter()
            .zip(&im[a])
            .map(|(r, i)| 2.0 * (r * r + i * i).sqrt() / hann_sum)
            .collect()
    });
    let cadences: Vec<f64> = window
        .iter()
        .filter_map(|s| s.cadence_rpm)
        .filter(|c| c.is_finite())
        .collect();
    let cadence_hz =
        (!cadences.is_empty()).then(|| cadences.iter().sum::<f64>() / cadences.len() as f64 / 60.0);
    Ok(Spectrum {
        frequency_hz,
        amplitude_dps,
        cadence_hz,
        window_start_s: t0,
        window_end_s: t1,
        samples: window.len(),
    })
}

/// A mounting calibration as the dashboard exports it (`schema` = [`CALIBRATION_SCHEMA`]).
/// Its JSON Schema (cargo feature `schema`) is printed by `examples/calibration_schema.rs`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct Calibration {
    /// Always [`CALIBRATION_SCHEMA`] for this version.
    pub schema: String,
    /// Rotation sensor → bike frame, row-major: `m_BF = R · m_SF`.
    pub rotation_sf_to_bf: [[f64; 3]; 3],
    /// The same rotation as roll, pitch, yaw, degrees (`R = Rz(yaw)·Ry(pitch)·Rx(roll)`).
    pub roll_pitch_yaw_deg: [f64; 3],
    /// Accelerometer bias in the sensor frame, m/s² (subtracted before rotating).
    pub acc_bias_sf_mps2: [f64; 3],
    /// Gyroscope bias in the sensor frame, °/s (subtracted before rotating).
    pub gyro_bias_sf_dps: [f64; 3],
    /// Per sensor axis, whether the accelerometer bias was estimated (false: not known yet).
    pub acc_bias_known: [bool; 3],
    /// `"2d"` or `"3d"`: the estimator's mounting model.
    pub mode: String,
    /// Mounting angle about the bike's y axis in 2D mode, degrees.
    pub mounting_angle_2d_deg: Option<f64>,
    /// The estimator's status when exported.
    pub status: String,
    /// One-sigma orientation uncertainty, degrees, when the estimator gives one.
    pub orientation_uncertainty_deg: Option<f64>,
    /// Whether the sensor turns with the handlebar (then the mounting holds only for straight steering).
    pub turns_with_handlebar: Option<bool>,
    /// Estimation method name.
    pub method: String,
    /// Name of the ride the calibration came from.
    pub source_name: String,
    /// Samples the estimator used.
    pub samples_seen: u64,
    /// veloframe version that wrote the file.
    pub veloframe_version: String,
}

impl Calibration {
    /// A calibration from its rotation and biases; the other fields take neutral values
    /// (3D mode, status `"calibrated"`) and can be set afterwards.
    /// Fails when `rotation_sf_to_bf` is not close to a proper rotation.
    pub fn new(
        rotation_sf_to_bf: [[f64; 3]; 3],
        acc_bias_sf_mps2: [f64; 3],
        gyro_bias_sf_dps: [f64; 3],
    ) -> Result<Calibration> {
        let rotation = from_rows(rotation_sf_to_bf).ok_or_else(|| {
            Error::InvalidArgument(format!(
                "calibration: {rotation_sf_to_bf:?} is not a rotation matrix"
            ))
        })?;
        Ok(Calibration {
            schema: CALIBRATION_SCHEMA.to_string(),
            rotation_sf_to_bf: crate::frame::rows(&rotation),
            roll_pitch_yaw_deg: roll_pitch_yaw_deg(&rotation),
            acc_bias_sf_mps2,
            gyro_bias_sf_dps,
            acc_bias_known: [true; 3],
            mode: "3d".to_string(),
            mounting_angle_2d_deg: None,
            status: "calibrated".to_string(),
            orientation_uncertainty_deg: None,
            turns_with_handlebar: None,
            method: String::new(),
            source_name: String::new(),
            samples_seen: 0,
            veloframe_version: env!("CARGO_PKG_VERSION").to_string(),
        })
    }

    /// The calibration an estimate gives, for the ride `source_name`; an error saying why when
    /// the mounting is not known yet.
    pub fn from_estimate(e: &Estimate, source_name: &str) -> Result<Calibration> {
        let rotation = e.rotation_sf_to_bf.ok_or_else(|| {
            Error::InvalidArgument(format!(
                "not calibrated yet ({}): the mounting is not known, so there is nothing to export",
                if e.reasons.is_empty() {
                    "no reason given".to_string()
                } else {
                    e.reasons.join("; ")
                }
            ))
        })?;
        let mut c = Calibration::new(rotation, e.acc_bias_sf_mps2, e.gyro_bias_sf_dps)?;
        c.acc_bias_known = e.acc_bias_known;
        c.mode = e.mode.name().to_string();
        c.status = e.status.name().to_string();
        c.method = e.method.name().to_string();
        c.mounting_angle_2d_deg = e.mounting_angle_2d_deg;
        c.orientation_uncertainty_deg = e.orientation_uncertainty_deg;
        c.turns_with_handlebar = Some(e.turns_with_handlebar);
        c.source_name = source_name.to_string();
        c.samples_seen = e.samples_seen;
        Ok(c)
    }

    /// Reads calibration JSON; fails on another schema or a matrix that is not a rotation.
    pub fn from_json(text: &str, source: &str) -> Result<Calibration> {
        let parse_error = |message: String| Error::Parse {
            location: crate::Location {
                source: source.to_string(),
                ..Default::default()
            },
            message,
        };
        let c: Calibration = serde_json::from_str(text)
            .map_err(|e| parse_error(format!("not a veloframe calibration: {e}")))?;
        if c.schema != CALIBRATION_SCHEMA {
            return Err(parse_error(format!(
                "schema {:?}; this version reads {CALIBRATION_SCHEMA:?}",
                c.schema
            )));
        }
        if from_rows(c.rotation_sf_to_bf).is_none() {
            return Err(parse_error(
                "rotation_sf_to_bf is not a rotation matrix".to_string(),
            ));
        }
        Ok(c)
    }

    /// Pretty-printed JSON.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).unwrap_or_default()
    }

    /// One sample in the bike frame: biases removed in the sensor frame, then rotated
    /// (`a_BF = R·(a_SF − b_acc)`, `ω_BF = R·(ω_SF − b_gyro)`); the other channels are copied.
    pub fn to_bike_frame(&self, sample: &Sample) -> Sample {
        let r = nalgebra::Matrix3::from_fn(|i, j| self.rotation_sf_to_bf[i][j]);
        let a = r * (vec3(sample.accelerometer_mps2) - vec3(self.acc_bias_sf_mps2));
        let g = r * (vec3(sample.gyroscope_dps) - vec3(self.gyro_bias_sf_dps));
        Sample {
            accelerometer_mps2: [a.x, a.y, a.z],
            gyroscope_dps: [g.x, g.y, g.z],
            ..*sample
        }
    }
}

/// Every sample in the bike frame (see [`Calibration::to_bike_frame`]).
pub fn bike_frame_samples(samples: &[Sample], calibration: &Calibration) -> Vec<Sample> {
    samples
        .iter()
        .map(|s| calibration.to_bike_frame(s))
        .collect()
}

/// Geodesic angle (degrees) from each rotation in a history to `reference` (the truth, or the
/// final estimate): how the mounting estimate converges. Entries without a rotation, or whose
/// matrix is not a rotation, are left out. `None` when `reference` is not a rotation.
pub fn angles_to_reference_deg(
    history: &[(f64, Option<[[f64; 3]; 3]>)],
    reference: [[f64; 3]; 3],
) -> Option<SparseSeries> {
    let reference = from_rows(reference)?;
    let mut out = SparseSeries::default();
    for (t, rotation) in history {
        if let Some(r) = rotation.and_then(from_rows) {
            out.time_s.push(*t);
            out.value
                .push(crate::frame::angle_between_deg(&r, &reference));
        }
    }
    Some(out)
}

/// How far an estimate is from a simulated ride's truth.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TruthComparison {
    /// The true rotation sensor → bike, row-major.
    pub truth_rotation_sf_to_bf: [[f64; 3]; 3],
    /// The true rotation as roll, pitch, yaw, degrees.
    pub truth_roll_pitch_yaw_deg: [f64; 3],
    /// The true accelerometer bias, sensor frame, m/s².
    pub truth_acc_bias_sf_mps2: [f64; 3],
    /// The true gyroscope bias, sensor frame, °/s.
    pub truth_gyro_bias_sf_dps: [f64; 3],
    /// Geodesic angle between the estimated and true rotation, degrees (None: no estimate yet).
    pub mounting_error_deg: Option<f64>,
    /// Length of the accelerometer bias error vector, milli-g (None: bias not estimated yet).
    pub acc_bias_error_mg: Option<f64>,
}

/// Compares an estimated rotation and accelerometer bias with the truth. Fails when the truth's
/// matrix is not a rotation; an estimated matrix that is not a rotation counts as no estimate.
pub fn compare_with_truth(
    estimated_rotation: Option<[[f64; 3]; 3]>,
    estimated_acc_bias_sf_mps2: Option<[f64; 3]>,
    truth_rotation_sf_to_bf: [[f64; 3]; 3],
    truth_acc_bias_sf_mps2: [f64; 3],
    truth_gyro_bias_sf_dps: [f64; 3],
) -> Result<TruthComparison> {
    let truth = from_rows(truth_rotation_sf_to_bf).ok_or_else(|| {
        Error::InvalidArgument(format!(
            "truth: {truth_rotation_sf_to_bf:?} is not a rotation matrix"
        ))
    })?;
    let mounting_error_deg = estimated_rotation
        .and_then(from_rows)
        .map(|r| crate::frame::angle_between_deg(&r, &truth));
    let acc_bias_error_mg = estimated_acc_bias_sf_mps2.map(|b| {
        (vec3(b) - vec3(truth_acc_bias_sf_mps2)).norm() / crate::STANDARD_GRAVITY_MPS2 * 1000.0
    });
    Ok(TruthComparison {
        truth_rotation_sf_to_bf,
        truth_roll_pitch_yaw_deg: roll_pitch_yaw_deg(&truth),
        truth_acc_bias_sf_mps2,
        truth_gyro_bias_sf_dps,
        mounting_error_deg,
        acc_bias_error_mg,
    })
}

/// How the mounting estimate converged: the geodesic angle (degrees) of each history snapshot to
/// `truth` when there is one (a simulated ride), else to the estimator's current rotation.
/// `None` while there is no reference rotation.
pub fn convergence_deg(
    estimator: &Estimator,
    truth_rotation_sf_to_bf: Option<[[f64; 3]; 3]>,
) -> Option<SparseSeries> {
    let reference = truth_rotation_sf_to_bf.or_else(|| estimator.estimate().rotation_sf_to_bf)?;
    let history: Vec<(f64, Option<[[f64; 3]; 3]>)> = estimator
        .history()
        .iter()
        .map(|s| (s.time_s, s.rotation_sf_to_bf))
        .collect();
    angles_to_reference_deg(&history, reference)
}

/// A simulated ride's truth next to an estimate: the rotation error, and the accelerometer bias
/// error once every axis of the bias is estimated.
#[cfg(feature = "sim")]
pub fn compare_estimate_with_truth(
    estimate: Option<&Estimate>,
    truth: &crate::sim::Truth,
) -> Result<TruthComparison> {
    let rotation = estimate.and_then(|e| e.rotation_sf_to_bf);
    let bias = estimate
        .filter(|e| e.acc_bias_known.iter().all(|k| *k))
        .map(|e| e.acc_bias_sf_mps2);
    compare_with_truth(
        rotation,
        bias,
        truth.rotation_sf_to_bf,
        truth.acc_bias_sf_mps2,
        truth.gyro_bias_sf_dps,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::frame::{from_roll_pitch_yaw_deg, rows};

    fn ramp(n: usize) -> (Vec<f64>, Vec<f64>) {
        let t: Vec<f64> = (0..n).map(|i| i as f64 * 0.01).collect();
        let y: Vec<f64> = t.iter().map(|t| (t * 3.0).sin()).collect();
        (t, y)
    }

    #[test]
    fn decimation_keeps_the_envelope_and_bounds_the_point_count() {
        let (t, mut y) = ramp(360_000);
        y[123_456] = 50.0; // a spike must survive decimation
        y[200_000] = -40.0;
        let d = decimate_min_max(&t, &[&y, &t], 0.0, 3600.0, 1000).unwrap();
        assert!(d.time_s.len() <= 2 * 1001 + 2, "{}", d.time_s.len());
        assert_eq!(d.values[0].len(), d.time_s.len());
        let max = d.values[0].iter().cloned().fold(f64::MIN, f64::max);
        let min = d.values[0].iter().cloned().fold(f64::MAX, f64::min);
        assert_eq!((max, min), (50.0, -40.0));
        assert!(d.time_s.windows(2).all(|w| w[0] <= w[1]));
        // The second series is the time itself: its min and max are the bucket's ends.
        assert_eq!(d.values[1], d.time_s);
    }

    #[test]
    fn decimation_of_a_short_range_returns_the_samples_with_one_either_side() {
        let (t, y) = ramp(1000);
        let d = decimate_min_max(&t, &[&y], 1.0, 2.0, 500).unwrap();
        assert_eq!(d.time_s.len(), 103);
        assert!((d.time_s[0] - 0.99).abs() < 1e-12 && (d.time_s[102] - 2.01).abs() < 1e-12);
        assert_eq!(d.values[0][1], y[100]);
        assert!(decimate_min_max(&t, &[&y[..10]], 0.0, 1.0, 10).is_err());
        assert!(decimate_min_max(&t, &[&y], 2.0, 1.0, 10).is_err());
        assert!(decimate_min_max(&t, &[&y], 0.0, 1.0, 0).is_err());
        assert!(decimate_min_max(&[], &[&[]], 0.0, 1.0, 4)
            .unwrap()
            .time_s
            .is_empty());
    }

    #[test]
    fn altitude_and_slope_follow_the_barometric_formula() {
        let sea_level_pa = 101_325.0;
        // Riding at 5 m/s up a 4 % slope for 100 s: 0.2 m of climb per second.
        let speed = SparseSeries {
            time_s: (0..=100).map(f64::from).collect(),
            value: vec![5.0; 101],
        };
        let altitude = SparseSeries {
            time_s: (0..=100).map(f64::from).collect(),
            value: (0..=100).map(|i| 300.0 + 0.2 * f64::from(i)).collect(),
        };
        let distance = distance_at_m(&speed, &[0.0, 10.0, 10.5]);
        assert_eq!(distance, vec![0.0, 50.0, 52.5]);
        let slope = slope_percent(&altitude, &speed, 40.0);
        assert!(
            (slope.value[50] - 4.0).abs() < 1e-9,
            "{:?}",
            slope.value[50]
        );
        let pressure = SparseSeries {
            time_s: vec![0.0, 1.0, 2.0],
            value: vec![sea_level_pa, f64::NAN, -3.0],
        };
        let profile = altitude_profile(&pressure, 5.0);
        assert_eq!(profile.value.len(), 1);
        assert!(profile.value[0].abs() < 1e-9);
        // The low-pass filter follows a step in altitude with its time constant.
        let step = SparseSeries {
            time_s: vec![0.0, 5.0],
            value: vec![sea_level_pa, sea_level_pa - 12.0],
        };
        let h = altitude_profile(&step, 5.0).value;
        let full = crate::estimate::altitude_from_pressure_m(sea_level_pa - 12.0);
        assert!(
            (h[1] - full * (1.0 - (-1.0_f64).exp())).abs() < 1e-9,
            "{h:?}"
        );
        // Standing still: no slope.
        let still = SparseSeries {
            time_s: vec![0.0],
            value: vec![0.0],
        };
        assert!(slope_percent(&altitude, &still, 40.0).value[50].is_nan());
    }

    #[test]
    fn spectrum_peaks_at_the_cadence_with_the_sine_amplitude() {
        // 70 rpm pedalling (1.1667 Hz) shows as a 6 °/s roll-rate oscillation on gyroscope y.
        let f = 70.0 / 60.0;
        let samples: Vec<Sample> = (0..1000)
            .map(|i| {
                let t = i as f64 * 0.01;
                let mut s = Sample::imu(
                    t,
                    [0.0, 0.0, 9.81],
                    [
                        0.5,
                        6.0 * (2.0 * std::f64::consts::PI * f * t).sin() + 1.0,
                        0.0,
                    ],
                );
                s.cadence_rpm = Some(70.0);
                s
            })
            .collect();
        let s = gyroscope_spectrum(&samples, 0.0, 10.0, 5.0, 0.01).unwrap();
        let (peak, amplitude) = s.amplitude_dps[1]
            .iter()
            .enumerate()
            .fold((0, 0.0), |b, (k, &a)| if a > b.1 { (k, a) } else { b });
        assert!(
            (s.frequency_hz[peak] - f).abs() < 0.02,
            "{}",
            s.frequency_hz[peak]
        );
        assert!((amplitude - 6.0).abs() < 0.3, "{amplitude}");
        assert!(s.amplitude_dps[0].iter().all(|a| *a < 1e-9));
        assert!((s.cadence_hz.unwrap() - f).abs() < 1e-12);
        assert_eq!(s.samples, 1000);
        assert!(gyroscope_spectrum(&samples, 20.0, 10.0, 5.0, 0.01).is_err());
        assert!(gyroscope_spectrum(&samples, 0.0, 10.0, 5.0, 0.0).is_err());
    }

    #[test]
    fn calibration_applies_bias_then_rotation_and_round_trips_json() {
        let r = from_roll_pitch_yaw_deg([10.0, -20.0, 95.0]);
        let bias = [0.3, -0.2, 0.5];
        let c = Calibration::new(rows(&r), bias, [0.1, 0.0, 0.0]).unwrap();
        let gravity_sf = r.inverse() * crate::Vec3::new(0.0, 0.0, 9.81);
        let raw = Sample::imu(
            2.0,
            [
                gravity_sf.x + bias[0],
                gravity_sf.y + bias[1],
                gravity_sf.z + bias[2],
            ],
            [0.1, 0.0, 0.0],
        );
        let bf = c.to_bike_frame(&raw);
        for (got, want) in bf.accelerometer_mps2.iter().zip([0.0, 0.0, 9.81]) {
            assert!((got - want).abs() < 1e-9, "{bf:?}");
        }
        assert!(bf.gyroscope_dps.iter().all(|g| g.abs() < 1e-12));
        assert_eq!(bf.time_s, 2.0);
        for (got, want) in c.roll_pitch_yaw_deg.iter().zip([10.0, -20.0, 95.0]) {
            assert!((got - want).abs() < 1e-9);
        }
        let json = c.to_json();
        assert!(json.contains("\"schema\": \"veloframe.calibration/1\""));
        assert_eq!(Calibration::from_json(&json, "x.json").unwrap(), c);
        let other = json.replace("calibration/1", "calibration/9");
        assert!(Calibration::from_json(&other, "x.json").is_err());
        assert!(Calibration::from_json("{", "x.json").is_err());
        assert!(Calibration::new(
            [[2.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
            bias,
            bias
        )
        .is_err());
        assert_eq!(bike_frame_samples(&[raw, raw], &c).len(), 2);
    }

    #[test]
    fn columns_split_dense_and_sparse_channels() {
        let mut a = Sample::imu(0.0, [1.0, 2.0, 3.0], [4.0, 5.0, 6.0]);
        a.speed_mps = Some(3.0);
        let mut b = Sample::imu(0.01, [7.0, 8.0, 9.0], [1.0, 1.0, 1.0]);
        b.pressure_pa = Some(100_000.0);
        let c = Columns::from_samples(&[a, b]);
        assert_eq!(c.dense("acc_z_mps2").unwrap(), &[3.0, 9.0]);
        assert_eq!(c.dense("gyro_y_dps").unwrap(), &[5.0, 1.0]);
        assert_eq!(c.sparse("speed_mps").unwrap().time_s, vec![0.0]);
        assert_eq!(c.sparse("pressure_pa").unwrap().value, vec![100_000.0]);
        assert!(c.sparse("cadence_rpm").unwrap().value.is_empty());
        assert!(c.dense("nope").is_none());
    }

    #[test]
    fn truth_comparison_gives_the_geodesic_error_and_the_bias_error() {
        let truth = from_roll_pitch_yaw_deg([0.0, 30.0, 90.0]);
        let est = crate::frame::rotation_about(crate::Vec3::x(), 3.0_f64.to_radians()) * truth;
        let g = crate::STANDARD_GRAVITY_MPS2;
        let c = compare_with_truth(
            Some(rows(&est)),
            Some([0.01 * g, 0.0, 0.0]),
            rows(&truth),
            [0.0, 0.0, 0.0],
            [0.0; 3],
        )
        .unwrap();
        assert!((c.mounting_error_deg.unwrap() - 3.0).abs() < 1e-9);
        assert!((c.acc_bias_error_mg.unwrap() - 10.0).abs() < 1e-9);
        assert!((c.truth_roll_pitch_yaw_deg[1] - 30.0).abs() < 1e-9);
        let none = compare_with_truth(None, None, rows(&truth), [0.0; 3], [0.0; 3]).unwrap();
        assert_eq!(
            (none.mounting_error_deg, none.acc_bias_error_mg),
            (None, None)
        );
        assert!(compare_with_truth(None, None, [[0.0; 3]; 3], [0.0; 3], [0.0; 3]).is_err());
    }

    #[test]
    #[cfg(feature = "sim")]
    fn calibration_from_an_estimate_corrects_like_the_estimator() {
        use crate::estimate::{Estimator, Settings};
        let fresh = Estimator::new(Settings::default()).unwrap();
        let err = Calibration::from_estimate(&fresh.estimate(), "empty").unwrap_err();
        assert!(err.to_string().contains("not calibrated yet"), "{err}");
        let scenario = crate::sim::Scenario::named("commute_hills").unwrap();
        let ride = crate::sim::simulate(&scenario, 1, 600.0);
        let mut estimator = Estimator::new(Settings::default()).unwrap();
        estimator.update_batch(&ride.samples);
        let e = estimator.estimate();
        let c = Calibration::from_estimate(&e, "commute").unwrap();
        assert_eq!(c.status, e.status.name());
        assert_eq!(c.source_name, "commute");
        for s in ride.samples.iter().step_by(997) {
            let (acc, gyro) = estimator.correct(s);
            let bf = c.to_bike_frame(s);
            for k in 0..3 {
                assert!((bf.accelerometer_mps2[k] - acc[k]).abs() < 1e-9);
                assert!((bf.gyroscope_dps[k] - gyro[k]).abs() < 1e-9);
            }
        }
        let truth = compare_with_truth(
            e.rotation_sf_to_bf,
            None,
            ride.truth.rotation_sf_to_bf,
            ride.truth.acc_bias_sf_mps2,
            ride.truth.gyro_bias_sf_dps,
        )
        .unwrap();
        assert!(truth.mounting_error_deg.unwrap() < 10.0, "{truth:?}");
        let both = compare_estimate_with_truth(Some(&e), &ride.truth).unwrap();
        assert_eq!(both.mounting_error_deg, truth.mounting_error_deg);
        assert_eq!(
            both.acc_bias_error_mg.is_some(),
            e.acc_bias_known.iter().all(|k| *k)
        );
        let none = compare_estimate_with_truth(None, &ride.truth).unwrap();
        assert_eq!(none.mounting_error_deg, None);
        let to_truth = convergence_deg(&estimator, Some(ride.truth.rotation_sf_to_bf)).unwrap();
        let last = *to_truth.value.last().unwrap();
        assert!(
            (last - truth.mounting_error_deg.unwrap()).abs() < 1.0,
            "{last}"
        );
        let to_final = convergence_deg(&estimator, None).unwrap();
        assert!(to_final.value.last().unwrap().abs() < 1.0);
        assert!(convergence_deg(&fresh, None).is_none());
    }

    #[test]
    fn convergence_is_the_angle_to_the_reference() {
        let truth = from_roll_pitch_yaw_deg([0.0, 10.0, 0.0]);
        let off = from_roll_pitch_yaw_deg([0.0, 14.0, 0.0]);
        let history = [
            (1.0, None),
            (2.0, Some(rows(&off))),
            (3.0, Some(rows(&truth))),
        ];
        let c = angles_to_reference_deg(&history, rows(&truth)).unwrap();
        assert_eq!(c.time_s, vec![2.0, 3.0]);
        assert!(
            (c.value[0] - 4.0).abs() < 1e-9 && c.value[1].abs() < 1e-9,
            "{c:?}"
        );
        assert!(angles_to_reference_deg(&history, [[0.0; 3]; 3]).is_none());
    }
}
