//! The `estimate --json` contract byte for byte: the JSON of a few rides (the fixtures of
//! tests/data and simulated rides that have rejections of every common kind, a remount, the paper
//! method, 2D), and two calibration files, must equal the files in tests/data/golden/, written by the code at main before the
//! estimator's codes became typed (issue 14). Every key, string value and key order is compared,
//! and the numbers too, so an accuracy change to the estimator shows here as well: check that the
//! only differences are the numbers you meant to change, then write the files anew with
//! `VELOFRAME_BLESS=1 cargo test --test cli_golden`.

use std::path::{Path, PathBuf};

mod cli_support;
use cli_support::veloframe;

/// (golden name, ride (tests run in the crate's folder), extra `estimate` arguments) for the fixtures.
const FIXTURES: &[(&str, &str, &[&str])] = &[
    ("canonical", "tests/data/canonical.csv", &[]),
    ("semicolon", "tests/data/semicolon_g_dps_ms.csv", &[]),
    ("unitless", "tests/data/unitless_epoch_ns.csv", &[]),
    ("fit", "tests/data/bike_computer.fit", &[]),
    ("phyphox", "tests/data/phyphox.zip", &[]),
    ("sensor_logger", "tests/data/sensor_logger.zip", &[]),
];

/// (golden name, scenario, seed, seconds, extra `estimate` arguments) for simulated rides.
const SIMULATED: &[(&str, &str, &str, &str, &[&str])] = &[
    ("commute_hills", "commute_hills", "3", "600", &[]),
    (
        "commute_hills_paper",
        "commute_hills",
        "3",
        "600",
        &["--method", "paper"],
    ),
    ("stop_and_go", "stop_and_go", "2", "900", &[]),
    ("remount", "remount", "1", "900", &[]),
    ("motor_2d", "motor_2d", "4", "600", &["--mode", "2d"]),
    ("no_barometer", "no_barometer", "1", "600", &[]),
    ("handlebar_phone", "handlebar_phone", "1", "600", &[]),
];

/// Simulated rides whose calibration file (`veloframe.calibration/1`) is compared too.
const CALIBRATIONS: &[&str] = &["commute_hills_paper", "motor_2d"];

fn golden(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/golden")
        .join(format!("{name}.json"))
}

/// `veloframe estimate RIDE --json ARGS…` (the JSON names the ride by its file name only).
fn estimate_json(ride: &str, args: &[&str]) -> String {
    let mut all = vec!["estimate", ride, "--json"];
    all.extend_from_slice(args);
    let out = veloframe(&all);
    assert!(
        out.status.success(),
        "{ride}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

/// Compares with the golden file, or writes it with `VELOFRAME_BLESS=1`; returns a difference.
fn check(name: &str, json: &str) -> Option<String> {
    let path = golden(name);
    if std::env::var_os("VELOFRAME_BLESS").is_some() {
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        std::fs::write(&path, json).unwrap();
        return None;
    }
    let want = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path:?}: {e}"));
    (want != json).then(|| {
        let at = want
            .bytes()
            .zip(json.bytes())
            .position(|(a, b)| a != b)
            .unwrap_or(want.len().min(json.len()));
        let from = at.saturating_sub(80);
        format!(
            "{name}: differs at byte {at}\n  golden: …{}\n  now:    …{}",
            String::from_utf8_lossy(&want.as_bytes()[from..(at + 80).min(want.len())]),
            String::from_utf8_lossy(&json.as_bytes()[from..(at + 80).min(json.len())])
        )
    })
}

#[test]
fn estimate_json_of_the_fixtures_is_unchanged_byte_for_byte() {
    let differences: Vec<String> = FIXTURES
        .iter()
        .filter_map(|(name, ride, args)| check(name, &estimate_json(ride, args)))
        .collect();
    assert!(differences.is_empty(), "{}", differences.join("\n"));
}

#[test]
fn estimate_json_of_simulated_rides_is_unchanged_byte_for_byte() {
    let mut differences = Vec::new();
    let mut kinds = std::collections::BTreeSet::new();
    for (name, scenario, seed, duration, args) in SIMULATED {
        let ride = cli_support::scratch("golden", &format!("{name}.csv"));
        let ride = ride.to_str().unwrap();
        cli_support::simulate(ride, scenario, seed, duration, &[]);
        let json = estimate_json(ride, args);
        let value: serde_json::Value = serde_json::from_str(&json).unwrap();
        kinds.extend(
            value["events"]["rejections"]
                .as_object()
                .unwrap()
                .keys()
                .cloned(),
        );
        differences.extend(check(name, &json));
        if CALIBRATIONS.contains(name) {
            let file = cli_support::scratch("golden", &format!("{name}.calibration.json"));
            let file = file.to_str().unwrap();
            let out = veloframe(&[&["estimate", ride, "--calibration-out", file], *args].concat());
            assert!(out.status.success());
            let text = std::fs::read_to_string(file).unwrap();
            differences.extend(check(&format!("{name}.calibration"), &text));
        }
    }
    assert!(differences.is_empty(), "{}", differences.join("\n"));
    // The rides say several rejection reasons at once, so the key order of the map is compared.
    assert!(kinds.len() >= 4, "rejection kinds seen: {kinds:?}");
}
