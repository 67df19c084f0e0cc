//! The JavaScript boundary: the only module that imports `wasm-bindgen`. It only converts.
//!
//! Numbers cross as typed arrays (`Float64Array`); settings and reports cross as plain JS objects
//! through JSON (`serde_json` here, `JSON.parse`/`JSON.stringify` in JS), so new fields of a Rust
//! struct appear in JS without a change here and an estimate is the very object
//! `veloframe estimate --json` prints. (`serde-wasm-bindgen` did this before; serde_json, which
//! the calibration file needs anyway, made the estimator module 3 kB gzipped smaller:
//! docs/package.md.) Errors are returned as JS `Error` objects (`?` through `JsError: From<E: Error>`), never
//! as panics. The work is done in [`crate::read`], [`crate::estimate`], [`crate::analysis`],
//! [`crate::columns`] and (cargo feature `sim`) `crate::sim`.
//!
//! - `estimator`: the streaming `Estimator` of the npm package (`push(columns)`, `estimate()`);
//! - `ride`: `readRideBytes` (the package's `readRide`), `applyCalibration`;
//! - `session` (feature `www`): the dashboard's `Session` (a whole ride, plots, spectra, exports)
//!   and `SessionReader` (a file read into a `Session` piece by piece);
//! - `live` (feature `www`): the live page's `LiveSession`;
//! - `sim` (feature `sim`): `scenarioNames`, `simulateRide`.
//!
//! The npm package's estimator entry is built without `sim` and `www`; `veloframe/full` with both.

use js_sys::{Float64Array, Object, Reflect, JSON};
use serde::{de::DeserializeOwned, Serialize};
use wasm_bindgen::prelude::*;

use crate::estimate::{Estimator, Settings};
use crate::{Error, SampleColumns};

mod estimator;
#[cfg(feature = "www")]
mod live;
mod ride;
#[cfg(feature = "www")]
mod session;
#[cfg(feature = "sim")]
mod sim;

pub use estimator::StreamingEstimator;
#[cfg(feature = "www")]
pub use live::LiveSession;
pub use ride::{apply_calibration, read_ride_bytes};
#[cfg(feature = "www")]
pub use session::{Session, SessionReader};
#[cfg(feature = "sim")]
pub use sim::{scenario_names, simulate_ride};

#[wasm_bindgen(typescript_custom_section)]
const TS_TYPES: &'static str = r#"
/** Samples as one typed array per channel (entry i of each belongs to sample i); the optional
 * channels hold NaN where a row carries no new value. Plain arrays are accepted too. */
export interface Columns {
  time_s: Float64Array; acc_x_mps2: Float64Array; acc_y_mps2: Float64Array; acc_z_mps2: Float64Array;
  gyro_x_dps: Float64Array; gyro_y_dps: Float64Array; gyro_z_dps: Float64Array;
  speed_mps?: Float64Array; cadence_rpm?: Float64Array; pressure_pa?: Float64Array;
}
/** The estimator's result: the keys of `veloframe estimate RIDE --json` but `input` (see README). */
export interface Estimate {
  status: "uncalibrated" | "orientation_found" | "calibrated" | "not_calibratable";
  mode: "2d" | "3d";
  method: "robust" | "paper";
  reasons: string[];
  rotation_sf_to_bf: number[][] | null;
  roll_pitch_yaw_deg: number[] | null;
  acc_bias_sf_mps2: number[];
  gyro_bias_sf_dps: number[];
  samples_seen: number;
  [key: string]: unknown;
}
/** Estimator settings (`veloframe estimate --settings`); missing fields take their defaults, an unknown one is an error. */
export type Settings = Record<string, unknown>;
/** A calibration file (`"schema": "veloframe.calibration/1"`, see calibration.schema.json). */
export interface Calibration {
  schema: "veloframe.calibration/1";
  rotation_sf_to_bf: number[][];
  acc_bias_sf_mps2: number[];
  gyro_bias_sf_dps: number[];
  [key: string]: unknown;
}
/** A ride as read: what it is, what the reader noticed, and its samples as columns. */
export interface RideData {
  source_name: string; format: string; samples: number; duration_s: number;
  channels: { has_speed: boolean; has_cadence: boolean; has_pressure: boolean; speed_source: "wheel" | "gps" | "none" };
  warnings: { code: string; message: string; count: number; [key: string]: unknown }[];
  columns: Columns;
}
"#;

/// The crate version, so a page can show what it runs.
#[wasm_bindgen]
pub fn version() -> String {
    env!("CARGO_PKG_VERSION").to_string()
}

/// Any serde value as a plain JS object, through its JSON text (NaN and infinities become `null`,
/// as in the CLI's JSON).
fn to_js<T: Serialize + ?Sized>(value: &T) -> Result<JsValue, JsError> {
    let text = serde_json::to_string(value)?;
    JSON::parse(&text)
        .map_err(|_| Error::InvalidArgument("JSON.parse failed on our JSON".into()).into())
}

/// A JS value (`undefined`/`null`: `T::default()`) as a serde type, through `JSON.stringify`.
/// `what` names the value in the error.
fn from_js<T: DeserializeOwned + Default>(value: JsValue, what: &str) -> Result<T, JsError> {
    if value.is_undefined() || value.is_null() {
        return Ok(T::default());
    }
    let text = JSON::stringify(&value)
        .ok()
        .and_then(|s| s.as_string())
        .ok_or_else(|| Error::InvalidArgument(format!("{what}: not a JSON value")))?;
    serde_json::from_str(&text).map_err(|e| Error::InvalidArgument(format!("{what}: {e}")).into())
}

/// The one place settings cross: a JS settings object (`undefined`/`null`: defaults; missing
/// fields: defaults) made into an estimator, which checks every value.
fn estimator_from_js(settings: JsValue) -> Result<Estimator, JsError> {
    Ok(Estimator::new(from_js::<Settings>(settings, "settings")?)?)
}

/// The estimator's default settings as a plain object.
#[wasm_bindgen(js_name = defaultSettings, unchecked_return_type = "Settings")]
pub fn default_settings() -> Result<JsValue, JsError> {
    to_js(&Settings::default())
}

/// Checks a settings object (fields missing take their defaults) and returns it complete; an
/// unknown or out-of-range value gives an `Error` naming it.
#[wasm_bindgen(js_name = checkSettings, unchecked_return_type = "Settings")]
pub fn check_settings(
    #[wasm_bindgen(unchecked_param_type = "Settings | undefined")] settings: JsValue,
) -> Result<JsValue, JsError> {
    to_js(estimator_from_js(settings)?.settings())
}

/// Columns from a JS object with one array per channel ([`SampleColumns::names`]); any array-like
/// (typed array or plain array) is taken. Absent optional channels stay absent.
fn columns_from_js(object: &JsValue) -> Result<SampleColumns, JsError> {
    if !object.is_object() {
        return Err(Error::InvalidArgument(
            "columns: expected an object with one array per channel (time_s, acc_x_mps2, …)".into(),
        )
        .into());
    }
    let mut columns = SampleColumns::default();
    for name in SampleColumns::names() {
        let value = Reflect::get(object, &JsValue::from_str(name))
            .map_err(|_| Error::InvalidArgument(format!("columns: could not read {name}")))?;
        if !value.is_undefined() && !value.is_null() {
            columns.set(name, Float64Array::new(&value).to_vec())?;
        }
    }
    Ok(columns)
}

/// Columns as a JS object with one `Float64Array` per present channel.
fn columns_to_js(columns: &SampleColumns) -> Result<Object, JsError> {
    let object = Object::new();
    for (name, values) in columns.present() {
        Reflect::set(
            &object,
            &JsValue::from_str(name),
            &Float64Array::from(values),
        )
        .map_err(|_| Error::InvalidArgument(format!("columns: could not set {name}")))?;
    }
    Ok(object)
}

/// Sets `key` of a JS object (one that this module made, so setting cannot fail in practice).
fn set_key(object: &JsValue, key: &str, value: &JsValue) -> Result<(), JsError> {
    Reflect::set(object, &JsValue::from_str(key), value)
        .map(|_| ())
        .map_err(|_| Error::InvalidArgument(format!("could not set {key} on the result")).into())
}

/// The rows as canonical ride CSV text ([`crate::read::write_canonical_csv`]: header + one line
/// per row, `None` = empty cell, every number in Rust's shortest round-trip form). Fails on a
/// non-finite value, naming the row and the column.
#[cfg(feature = "www")]
pub(crate) fn canonical_csv(samples: &[crate::Sample]) -> crate::Result<String> {
    let mut out = Vec::with_capacity(64 + samples.len() * 96);
    crate::read::write_canonical_csv(samples, &mut out)?;
    String::from_utf8(out).map_err(|e| {
        Error::InvalidArgument(format!(
            "canonical_csv: the writer produced non-UTF-8 text: {e}"
        ))
    })
}
