//! The JavaScript boundary of the live path: a [`LiveSession`] wraps a
//! [`crate::live::LiveAssembler`] and a [`crate::estimate::Estimator`], keeps every row it
//! assembled (the recording), feeds each row to the estimator once, and writes the recording as a
//! canonical ride CSV.
//!
//! The browser only moves bytes: `push(characteristicUuid, bytes, receiveTime_s)` for Bluetooth
//! notifications, `pushDeviceMotion` / `pushGenericSensorMotion` / `pushGeolocationSpeed` for the
//! phone's sensors. Rows cross back as columns (`Float64Array`s, NaN where a row carries no new
//! value); status and settings as plain JS objects through `serde-wasm-bindgen`. Errors are JS
//! `Error`s, never panics.
//!
//! Part of the one binding module (`src/wasm/`); shares its conversions with the dashboard's
//! [`super::Session`].

use wasm_bindgen::prelude::*;

use crate::analysis::Calibration;
use crate::estimate::{Estimator, Settings};
use crate::live::thingy::ThingyMotionConfig;
use crate::live::veloframe_imu::{encode_frame, ImuFormat};
use crate::live::{LiveAssembler, LiveSettings, SourceKind};
use crate::Sample;

use super::{canonical_csv, to_js};

fn js_error(context: &str, error: impl std::fmt::Display) -> JsError {
    JsError::new(&format!("{context}: {error}"))
}

/// Three numbers from a JS array, or an error naming the argument.
fn triple(name: &str, values: &[f64]) -> Result<[f64; 3], JsError> {
    <[f64; 3]>::try_from(values).map_err(|_| {
        JsError::new(&format!(
            "LiveSession: {name} needs 3 numbers (x, y, z), got {}",
            values.len()
        ))
    })
}

/// One row of [`LiveSession::source_kinds`]: what the page must request and subscribe to.
#[derive(serde::Serialize)]
struct SourceKindInfo {
    kind: SourceKind,
    label: &'static str,
    service_uuid: &'static str,
    characteristic_uuid: &'static str,
}

/// A live recording: the assembler that merges the sources, every row it produced, the estimator
/// fed with those rows, and how far the page has taken the rows as columns.
#[wasm_bindgen]
pub struct LiveSession {
    assembler: LiveAssembler,
    estimator: Estimator,
    samples: Vec<Sample>,
    /// Rows `..columns_taken` have been handed to the page by `takeColumns`.
    columns_taken: usize,
}

#[wasm_bindgen]
impl LiveSession {
    /// A session with the given `LiveSettings` and estimator `Settings` (JS objects;
    /// `undefined`/`null` for the defaults: 2.13 m wheel circumference, 0.25 s receive gap, the
    /// estimator's default method …).
    #[wasm_bindgen(constructor)]
    pub fn new(settings: JsValue, estimator_settings: JsValue) -> Result<LiveSession, JsError> {
        let settings: LiveSettings = super::from_js(settings, "LiveSession settings")?;
        let assembler =
            LiveAssembler::new(settings).map_err(|e| js_error("LiveSession settings", e))?;
        let estimator = super::estimator_from_js(estimator_settings)?;
        Ok(LiveSession {
            assembler,
            estimator,
            samples: Vec::new(),
            columns_taken: 0,
        })
    }

    /// The default `LiveSettings` as a JS object.
    #[wasm_bindgen(js_name = defaultSettings)]
    pub fn default_settings() -> Result<JsValue, JsError> {
        to_js(&LiveSettings::default())
    }

    /// Every source the assembler decodes: `[{kind, label, service_uuid, characteristic_uuid}]`
    /// (lowercase 128-bit UUIDs, as Web Bluetooth reports them).
    #[wasm_bindgen(js_name = sourceKinds)]
    pub fn source_kinds() -> Result<JsValue, JsError> {
        let kinds: Vec<SourceKindInfo> = SourceKind::ALL
            .iter()
            .map(|k| SourceKindInfo {
                kind: *k,
                label: k.label(),
                service_uuid: k.service_uuid(),
                characteristic_uuid: k.characteristic_uuid(),
            })
            .collect();
        to_js(&kinds)
    }

    /// The 9 bytes to write to the Thingy:52 motion configuration characteristic (EF680401-…) to
    /// set its motion processing rate, `rate_hz` 5–200.
    #[wasm_bindgen(js_name = thingyMotionConfig)]
    pub fn thingy_motion_config(rate_hz: u16) -> Result<Vec<u8>, JsError> {
        ThingyMotionConfig::with_rate_hz(rate_hz)
            .encode()
            .map(|b| b.to_vec())
            .map_err(|e| js_error("thingyMotionConfig", e))
    }

    /// A veloframe IMU profile format characteristic value (12 bytes): nominal sample interval in
    /// µs, accelerometer LSB per g, gyroscope LSB per °/s (for simulators and tests).
    #[wasm_bindgen(js_name = encodeImuFormat)]
    pub fn encode_imu_format(
        sample_interval_us: u16,
        accelerometer_lsb_per_g: f32,
        gyroscope_lsb_per_dps: f32,
    ) -> Vec<u8> {
        ImuFormat {
            sample_interval_us,
            accelerometer_lsb_per_g,
            gyroscope_lsb_per_dps,
        }
        .encode()
        .to_vec()
    }

    /// A veloframe IMU profile frame: `sequence`, device timestamp of the first sample (µs) and
    /// the samples' counts, 6 per sample (accelerometer x, y, z, gyroscope x, y, z).
    #[wasm_bindgen(js_name = encodeImuFrame)]
    pub fn encode_imu_frame(
        sequence: u16,
        first_timestamp_us: u32,
        counts: &[i16],
    ) -> Result<Vec<u8>, JsError> {
        if counts.is_empty() || counts.len() % 6 != 0 {
            return Err(JsError::new(&format!(
                "encodeImuFrame: counts must be 6 per sample (at least one sample), got {}",
                counts.len()
            )));
        }
        let samples: Vec<[i16; 6]> = counts
            .chunks_exact(6)
            .map(|c| [c[0], c[1], c[2], c[3], c[4], c[5]])
            .collect();
        encode_frame(sequence, first_timestamp_us, &samples)
            .map_err(|e| js_error("encodeImuFrame", e))
    }

    /// Feeds one notification (or read value) of the characteristic `characteristic_uuid`
    /// (16-bit or 128-bit, any case) received at `receive_time_s` (page clock, s). Returns the
    /// rows ready. Undecodable bytes are counted in the status and returned as the error.
    pub fn push(
        &mut self,
        characteristic_uuid: &str,
        bytes: &[u8],
        receive_time_s: f64,
    ) -> Result<usize, JsError> {
        let kind = SourceKind::from_characteristic_uuid(characteristic_uuid).ok_or_else(|| {
            JsError::new(&format!(
                "LiveSession.push: {characteristic_uuid:?} is not a characteristic veloframe decodes"
            ))
        })?;
        let ready = self
            .assembler
            .push(kind, bytes, receive_time_s)
            .map_err(|e| js_error(kind.label(), e))?;
        Ok(ready)
    }

    /// Feeds one `devicemotion` event: time (s), `accelerationIncludingGravity` x, y, z (m/s²),
    /// `rotationRate` alpha, beta, gamma (°/s, the rates about device x, y, z) and `interval`
    /// (ms). A missing value (NaN) is counted as `not_finite` and returned as the error.
    #[wasm_bindgen(js_name = pushDeviceMotion)]
    pub fn push_device_motion(
        &mut self,
        time_s: f64,
        acceleration_including_gravity_mps2: &[f64],
        rotation_rate_dps: &[f64],
        interval_ms: f64,
    ) -> Result<usize, JsError> {
        let acceleration = triple(
            "accelerationIncludingGravity",
            acceleration_including_gravity_mps2,
        )?;
        let rotation = triple("rotationRate", rotation_rate_dps)?;
        self.assembler
            .push_device_motion(time_s, acceleration, rotation, interval_ms)
            .map_err(|e| js_error("devicemotion", e))
    }

    /// Feeds one Generic Sensor API reading: the `Accelerometer`'s timestamp (s), x, y, z (m/s²,
    /// specific force), the latest `Gyroscope` x, y, z in °/s (rad/s × 180/π) and the time since
    /// the previous reading (ms). Same frame and rules as `pushDeviceMotion`, its own source label
    /// (`"Generic Sensor API"`).
    #[wasm_bindgen(js_name = pushGenericSensorMotion)]
    pub fn push_generic_sensor_motion(
        &mut self,
        time_s: f64,
        accelerometer_mps2: &[f64],
        gyroscope_dps: &[f64],
        interval_ms: f64,
    ) -> Result<usize, JsError> {
        let acceleration = triple("Accelerometer", accelerometer_mps2)?;
        let rotation = triple("Gyroscope", gyroscope_dps)?;
        self.assembler
            .push_generic_sensor_motion(time_s, acceleration, rotation, interval_ms)
            .map_err(|e| js_error("Generic Sensor API", e))
    }

    /// Feeds a GNSS speed (m/s) taken at `time_s` (page clock).
    #[wasm_bindgen(js_name = pushGeolocationSpeed)]
    pub fn push_geolocation_speed(
        &mut self,
        time_s: f64,
        speed_mps: f64,
    ) -> Result<usize, JsError> {
        self.assembler
            .push_geolocation_speed(time_s, speed_mps)
            .map_err(|e| js_error("geolocation", e))
    }

    /// Moves the assembled rows into the recording and feeds them to the estimator; returns how
    /// many were added.
    pub fn drain(&mut self) -> usize {
        let before = self.samples.len();
        self.assembler.drain_into(&mut self.samples);
        if let Some(new_rows) = self.samples.get(before..) {
            self.estimator.update_batch(new_rows);
        }
        self.samples.len() - before
    }

    /// Settles the rows the assembler holds open for late speeds and cadences (the ride or the
    /// replay ended, or the sources went quiet): they go to the recording and the estimator.
    /// Returns how many rows were added.
    pub fn flush(&mut self) -> usize {
        self.assembler.flush();
        self.drain()
    }

    /// The estimate so far (status, reasons, `rotation_sf_to_bf`, `roll_pitch_yaw_deg`, biases,
    /// event counts, `time_to_orientation_s` …) as a plain JS object. Drains first.
    pub fn estimate(&mut self) -> Result<JsValue, JsError> {
        self.drain();
        to_js(&self.estimator.estimate())
    }

    /// The current estimate as the calibration file the dashboard exports (JSON, `schema:
    /// "veloframe.calibration/1"`), `source_name` naming the recording; an `Error` saying why
    /// while the mounting is not known yet. Drains first.
    #[wasm_bindgen(js_name = calibrationJson)]
    pub fn calibration_json(&mut self, source_name: &str) -> Result<String, JsError> {
        self.drain();
        let calibration = Calibration::from_estimate(&self.estimator.estimate(), source_name)?;
        Ok(calibration.to_json())
    }

    /// The estimator's snapshots over time (time, rotation, roll/pitch/yaw, status), the last
    /// `max_snapshots` of them.
    pub fn history(&self, max_snapshots: usize) -> Result<JsValue, JsError> {
        let history = self.estimator.history();
        let from = history.len().saturating_sub(max_snapshots);
        to_js(&history.get(from..).unwrap_or(&[]))
    }

    /// The default estimator `Settings` as a JS object.
    #[wasm_bindgen(js_name = defaultEstimatorSettings)]
    pub fn default_estimator_settings() -> Result<JsValue, JsError> {
        to_js(&Settings::default())
    }

    /// The rows recorded since the previous call, as 10 `Float64Array` columns in the canonical
    /// CSV order (`time_s`, accelerometer x, y, z m/s², gyroscope x, y, z °/s, `speed_mps`,
    /// `cadence_rpm`, `pressure_pa`; NaN = no new value). Drains first.
    #[wasm_bindgen(js_name = takeColumns)]
    pub fn take_columns(&mut self) -> js_sys::Array {
        self.drain();
        let rows = self.samples.get(self.columns_taken..).unwrap_or(&[]);
        self.columns_taken = self.samples.len();
        columns(rows)
    }

    /// All recorded rows as columns (as [`LiveSession::take_columns`], from the first row).
    #[wasm_bindgen(js_name = allColumns)]
    pub fn all_columns(&mut self) -> js_sys::Array {
        self.drain();
        columns(&self.samples)
    }

    /// Rows recorded so far (after draining), including the rows still held open.
    #[wasm_bindgen(js_name = sampleCount)]
    pub fn sample_count(&mut self) -> usize {
        self.drain();
        self.samples.len() + self.assembler.status().samples_held
    }

    /// The assembler's status: per source received/decoded/rejected counts with reasons, the
    /// measured rate (`rate_hz`), rows emitted, the row-driving source, lost samples, gap markers,
    /// clock adjustments, warnings.
    pub fn status(&self) -> Result<JsValue, JsError> {
        to_js(&self.assembler.status())
    }

    /// The whole recording as canonical ride CSV text, with the rows still held open as they are
    /// now (a later speed may still land on them; [`LiveSession::flush`] settles them).
    #[wasm_bindgen(js_name = rideCsv)]
    pub fn ride_csv(&mut self) -> Result<String, JsError> {
        self.drain();
        let held: Vec<Sample> = self.assembler.held_rows().copied().collect();
        if held.is_empty() {
            return canonical_csv(&self.samples).map_err(|e| js_error("rideCsv", e));
        }
        let mut rows = self.samples.clone();
        rows.extend(held);
        canonical_csv(&rows).map_err(|e| js_error("rideCsv", e))
    }
}

fn columns(rows: &[Sample]) -> js_sys::Array {
    let opt = |v: Option<f64>| v.unwrap_or(f64::NAN);
    let getters: [&dyn Fn(&Sample) -> f64; 10] = [
        &|s| s.time_s,
        &|s| s.accelerometer_mps2[0],
        &|s| s.accelerometer_mps2[1],
        &|s| s.accelerometer_mps2[2],
        &|s| s.gyroscope_dps[0],
        &|s| s.gyroscope_dps[1],
        &|s| s.gyroscope_dps[2],
        &|s| opt(s.speed_mps),
        &|s| opt(s.cadence_rpm),
        &|s| opt(s.pressure_pa),
    ];
    let out = js_sys::Array::new();
    for get in getters {
        let column: Vec<f64> = rows.iter().map(get).collect();
        out.push(&js_sys::Float64Array::from(column.as_slice()));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn canonical_csv_has_the_header_and_empty_cells() {
        let mut a = Sample::imu(0.5, [0.0, -0.1, 9.80665], [1.0, 2.0, 3.0]);
        a.speed_mps = Some(4.25);
        let b = Sample::imu(0.51, [0.0, 0.0, 1.0], [0.0, 0.0, 0.0]);
        let csv = canonical_csv(&[a, b]).expect("finite rows");
        let lines: Vec<&str> = csv.lines().collect();
        assert_eq!(
            lines[0],
            "time_s,acc_x_mps2,acc_y_mps2,acc_z_mps2,gyro_x_dps,gyro_y_dps,gyro_z_dps,speed_mps,cadence_rpm,pressure_pa"
        );
        assert_eq!(lines[1], "0.5,0,-0.1,9.80665,1,2,3,4.25,,");
        assert_eq!(lines[2], "0.51,0,0,1,0,0,0,,,");
        assert_eq!(lines.len(), 3);
    }

    #[test]
    fn canonical_csv_rejects_non_finite_values_naming_row_and_column() {
        let a = Sample::imu(0.0, [0.0, f64::NAN, 0.0], [0.0; 3]);
        let message = canonical_csv(&[Sample::default(), a])
            .expect_err("NaN must be refused")
            .to_string();
        assert!(message.contains("sample 1"), "{message}");
        assert!(message.contains("acc_y_mps2"), "{message}");
    }
}
