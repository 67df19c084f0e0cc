//! Prints the JSON Schema of the calibration file (`"schema": "veloframe.calibration/1"`),
//! generated from [`veloframe::analysis::Calibration`] so it cannot drift from the code.
//!
//! Run with `cargo run --features schema --example calibration_schema`; `scripts/package.sh`
//! ships its output in the npm package as `calibration.schema.json`.

use veloframe::analysis::{Calibration, CALIBRATION_SCHEMA};

fn main() {
    let mut schema =
        serde_json::to_value(schemars::schema_for!(Calibration)).expect("a JSON Schema is JSON");
    // The one value of `schema` this version writes and reads.
    schema["$id"] = format!("https://veloframe.invalid/schemas/{CALIBRATION_SCHEMA}.json").into();
    schema["title"] = "veloframe calibration file".into();
    schema["properties"]["schema"]["const"] = CALIBRATION_SCHEMA.into();
    println!(
        "{}",
        serde_json::to_string_pretty(&schema).expect("a JSON value prints")
    );
}
