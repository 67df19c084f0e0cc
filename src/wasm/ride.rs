//! Ride files in, calibrated columns out: `readRideBytes` (wrapped by the package's
//! `readRide(files)`) and `applyCalibration`.

use js_sys::{Uint8Array, JSON};
use serde::Serialize;
use wasm_bindgen::prelude::*;

use crate::analysis::{bike_frame_samples, Calibration};
use crate::read::{Channels, Ride};
use crate::{Error, SampleColumns, Warning};

use super::{columns_from_js, columns_to_js, set_key, to_js};

/// Reads one ride from one or more files (a phone export may come as several CSVs or a ZIP);
/// `names[i]` is the file name of `files[i]`. A file that cannot be read is an `Error` naming
/// the file, line, column and value.
pub(crate) fn read_files(names: Vec<String>, files: Vec<Uint8Array>) -> crate::Result<Ride> {
    if names.len() != files.len() || names.is_empty() {
        return Err(Error::InvalidArgument(format!(
            "read: {} names for {} files; give one name per file, at least one file",
            names.len(),
            files.len()
        )));
    }
    let bytes: Vec<Vec<u8>> = files.iter().map(|f| f.to_vec()).collect();
    if names.len() == 1 {
        return crate::read::read_ride(&bytes[0], &names[0]);
    }
    let pairs: Vec<(&str, &[u8])> = names
        .iter()
        .zip(&bytes)
        .map(|(n, b)| (n.as_str(), b.as_slice()))
        .collect();
    crate::read::read_ride_files(&pairs)
}

/// What a ride is, without its samples (those cross as `columns`).
#[derive(Serialize)]
struct RideInfo<'a> {
    source_name: &'a str,
    format: &'a str,
    samples: usize,
    duration_s: f64,
    channels: &'a Channels,
    warnings: &'a [Warning],
}

/// `{source_name, format, samples, duration_s, channels, warnings, columns}` for a ride.
pub(crate) fn ride_to_js(ride: &Ride) -> Result<JsValue, JsError> {
    let duration_s = match (ride.samples.first(), ride.samples.last()) {
        (Some(a), Some(b)) => b.time_s - a.time_s,
        _ => 0.0,
    };
    let object = to_js(&RideInfo {
        source_name: &ride.source_name,
        format: &ride.format,
        samples: ride.samples.len(),
        duration_s,
        channels: &ride.channels,
        warnings: &ride.warnings,
    })?;
    let columns = columns_to_js(&SampleColumns::from_samples(&ride.samples))?;
    set_key(&object, "columns", &columns)?;
    Ok(object)
}

/// Reads a ride from files' bytes (the package's `readRide(files)` takes `File`s and calls this).
#[wasm_bindgen(js_name = readRideBytes, unchecked_return_type = "RideData")]
pub fn read_ride_bytes(names: Vec<String>, files: Vec<Uint8Array>) -> Result<JsValue, JsError> {
    ride_to_js(&read_files(names, files)?)
}

/// Samples in the bike frame: biases removed, then rotated (`a_BF = R·(a_SF − b_acc)`). The
/// calibration is the file's JSON text or the parsed object; the result has the same channels.
#[wasm_bindgen(js_name = applyCalibration, unchecked_return_type = "Columns")]
pub fn apply_calibration(
    #[wasm_bindgen(unchecked_param_type = "Calibration | string")] calibration: JsValue,
    #[wasm_bindgen(unchecked_param_type = "Columns")] columns: JsValue,
) -> Result<JsValue, JsError> {
    let text = match calibration.as_string() {
        Some(text) => text,
        None => JSON::stringify(&calibration)
            .ok()
            .and_then(|s| s.as_string())
            .ok_or_else(|| Error::InvalidArgument("calibration: not JSON".into()))?,
    };
    let calibration = Calibration::from_json(&text, "calibration")?;
    let samples = columns_from_js(&columns)?.to_samples()?;
    let bike = bike_frame_samples(&samples, &calibration);
    Ok(columns_to_js(&SampleColumns::from_samples(&bike))?.into())
}
