//! The `veloframe estimate RIDE --json` object: the estimator's [`Estimate`] plus what was read
//! (`input`), with the reader's warnings before the estimator's. A contract other tools rely on:
//! keys are added, never renamed.

use crate::estimate::Estimate;
use crate::read::RideSummary;

/// The `estimate --json` object as one line of JSON (keys sorted, as serde_json writes maps).
pub fn estimate_json(ride: &RideSummary, estimate: &Estimate) -> String {
    let mut value = serde_json::to_value(estimate).unwrap_or_default();
    if let Some(object) = value.as_object_mut() {
        let mut warnings = serde_json::to_value(&ride.warnings).unwrap_or_default();
        if let (Some(all), Some(more)) = (
            warnings.as_array_mut(),
            object.get("warnings").and_then(|w| w.as_array()).cloned(),
        ) {
            all.extend(more);
        }
        object.insert("warnings".into(), warnings);
        object.insert(
            "input".into(),
            serde_json::json!({
                "file": ride.source_name,
                "format": ride.format,
                "samples": ride.samples,
                "duration_s": ride.duration_s,
                "channels": ride.channels,
            }),
        );
    }
    value.to_string()
}

/// The JSON Lines object of a ride that could not be read (batch mode):
/// `{"file": the path given, "error": {"kind", "message", "location"}}`.
pub fn error_json(file: &str, error: &crate::Error) -> String {
    use crate::Error;
    let (kind, location) = match error {
        Error::Parse { location, .. } => ("parse", serde_json::to_value(location).ok()),
        Error::Io { .. } => ("io", None),
        Error::InvalidSetting { .. } => ("invalid_setting", None),
        Error::InvalidArgument(_) => ("invalid_argument", None),
    };
    serde_json::json!({
        "file": file,
        "error": {
            "kind": kind,
            "message": error.to_string(),
            "location": location,
        },
    })
    .to_string()
}
