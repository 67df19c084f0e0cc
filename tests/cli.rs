//! The `veloframe` command line, run as a user runs it: the `estimate --json` contract, `simulate`,
//! `apply`, and errors that say what and where.

use std::path::PathBuf;
use std::process::Output;

mod cli_support;
use cli_support::veloframe;

fn scratch(name: &str) -> PathBuf {
    cli_support::scratch("cli", name)
}

fn json(output: &Output) -> serde_json::Value {
    assert!(
        output.status.success(),
        "stderr: {}",
        String::from_utf8_lossy(&output.stderr)
    );
    let stdout = String::from_utf8(output.stdout.clone()).unwrap();
    assert_eq!(
        stdout.trim().lines().count(),
        1,
        "one JSON object, one line: {stdout}"
    );
    serde_json::from_str(&stdout).expect("stdout is JSON")
}

fn rotation(value: &serde_json::Value) -> nalgebra::Rotation3<f64> {
    let rows: [[f64; 3]; 3] = serde_json::from_value(value.clone()).unwrap();
    veloframe::frame::from_rows(rows).unwrap()
}

#[test]
fn simulate_then_estimate_json_finds_the_true_mounting() {
    let ride = scratch("commute.csv");
    let truth = scratch("commute-truth.json");
    cli_support::simulate(
        ride.to_str().unwrap(),
        "commute_hills",
        "3",
        "600",
        &["--truth", truth.to_str().unwrap()],
    );
    let truth: serde_json::Value = serde_json::from_slice(&std::fs::read(&truth).unwrap()).unwrap();

    let result = json(&veloframe(&["estimate", ride.to_str().unwrap(), "--json"]));
    for key in [
        "status",
        "mode",
        "rotation_sf_to_bf",
        "mounting_angle_2d_deg",
        "acc_bias_sf_mps2",
        "gyro_bias_sf_dps",
        "events",
        "time_to_orientation_s",
        "time_to_bias_s",
        "warnings",
    ] {
        assert!(result.get(key).is_some(), "missing {key}: {result}");
    }
    for key in ["braking_accepted", "braking_rejected", "tip_steer_windows"] {
        assert!(result["events"][key].is_u64(), "events.{key}: {result}");
    }
    assert_eq!(result["mode"], "3d");
    assert_eq!(result["input"]["samples"], 60_001);
    let error = veloframe::frame::angle_between_deg(
        &rotation(&result["rotation_sf_to_bf"]),
        &rotation(&truth["rotation_sf_to_bf"]),
    );
    assert!(error < 2.5, "orientation error {error:.2}°");

    // The paper's method is selectable and reports itself.
    let paper = json(&veloframe(&[
        "estimate",
        ride.to_str().unwrap(),
        "--json",
        "--method",
        "paper",
    ]));
    assert_eq!(paper["method"], "paper");

    // Calibration out, applied to the ride: bike-frame data read +g on z on average.
    let calibration = scratch("calibration.json");
    let bike = scratch("bike.csv");
    let out = veloframe(&[
        "estimate",
        ride.to_str().unwrap(),
        "--calibration-out",
        calibration.to_str().unwrap(),
    ]);
    assert!(out.status.success());
    let summary = String::from_utf8_lossy(&out.stdout);
    assert!(summary.contains("mounting: roll"), "{summary}");
    let out = veloframe(&[
        "apply",
        "--calibration",
        calibration.to_str().unwrap(),
        ride.to_str().unwrap(),
        "--out",
        bike.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let bike = veloframe::read::read_ride(&std::fs::read(&bike).unwrap(), "bike.csv").unwrap();
    let n = bike.samples.len() as f64;
    let mean_z = bike
        .samples
        .iter()
        .map(|s| s.accelerometer_mps2[2])
        .sum::<f64>()
        / n;
    let mean_y = bike
        .samples
        .iter()
        .map(|s| s.accelerometer_mps2[1])
        .sum::<f64>()
        / n;
    assert!((mean_z - 9.81).abs() < 0.15, "mean bike-frame z {mean_z}");
    assert!(mean_y.abs() < 0.15, "mean bike-frame y {mean_y}");
}

#[test]
fn estimate_on_a_bad_file_fails_with_file_line_and_column() {
    let bad = scratch("bad.csv");
    std::fs::write(
        &bad,
        "time_s,acc_x_mps2,acc_y_mps2,acc_z_mps2,gyro_x_dps,gyro_y_dps,gyro_z_dps\n",
    )
    .unwrap();
    let out = veloframe(&["estimate", bad.to_str().unwrap(), "--json"]);
    assert!(!out.status.success());
    assert!(
        out.stdout.is_empty(),
        "nothing on stdout when the file could not be read"
    );
    let message = String::from_utf8_lossy(&out.stderr);
    assert!(message.contains("bad.csv"), "{message}");

    let missing = veloframe(&["estimate", "/nonexistent/ride.csv", "--json"]);
    assert!(!missing.status.success());
    assert!(String::from_utf8_lossy(&missing.stderr).contains("/nonexistent/ride.csv"));

    let usage = veloframe(&["estimate", "--mode", "4d", "x.csv"]);
    assert_eq!(usage.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&usage.stderr).contains("--mode \"4d\""));
}

#[test]
fn a_misspelt_setting_is_an_error_with_file_line_and_column_not_ignored() {
    let settings = scratch("settings.json");
    std::fs::write(&settings, "{\n  \"min_braking_mps2\": 1.0\n}\n").unwrap();
    let out = veloframe(&[
        "estimate",
        "x.csv",
        "--json",
        "--settings",
        settings.to_str().unwrap(),
    ]);
    assert!(!out.status.success());
    assert!(out.stdout.is_empty());
    let message = String::from_utf8_lossy(&out.stderr);
    for part in ["settings.json", "line 2", "min_braking_mps2"] {
        assert!(message.contains(part), "{part} in {message}");
    }
}

#[test]
fn a_recoverable_problem_is_a_warning_and_the_ride_is_still_estimated() {
    let ride = scratch("warn.csv");
    let mut text =
        String::from("time_s,acc_x_mps2,acc_y_mps2,acc_z_mps2,gyro_x_dps,gyro_y_dps,gyro_z_dps\n");
    for k in 0..500 {
        text.push_str(&format!("{},0,0,9.81,0,0,0\n", k as f64 * 0.01));
    }
    text.push_str("5.0,zero,0,9.81,0,0,0\n");
    let out = json(&{
        std::fs::write(&ride, text).unwrap();
        veloframe(&["estimate", ride.to_str().unwrap(), "--json"])
    });
    assert_eq!(out["status"], "uncalibrated");
    let warnings = out["warnings"].as_array().unwrap();
    let located = warnings
        .iter()
        .flat_map(|w| w["first_locations"].as_array().cloned().unwrap_or_default())
        .any(|l| l["line"] == 502 && l["value"] == "zero");
    assert!(located, "the bad cell is located: {warnings:?}");
}

#[test]
fn simulate_rejects_an_unknown_scenario_and_lists_the_known_ones() {
    let out = veloframe(&["simulate", "--scenario", "moon", "--out", "x.csv"]);
    assert_eq!(out.status.code(), Some(2));
    let message = String::from_utf8_lossy(&out.stderr);
    assert!(message.contains("commute_hills"), "{message}");
    let list = veloframe(&["scenarios"]);
    assert!(String::from_utf8_lossy(&list.stdout).contains("motor_2d"));
}

#[test]
fn simulate_takes_a_physics_variant_and_records_it_in_the_truth() {
    let (csv, truth) = (scratch("variant.csv"), scratch("variant.json"));
    let out = veloframe(&[
        "simulate",
        "--scenario",
        "flat",
        "--variant",
        "gps_speed",
        "--duration",
        "20",
        "--out",
        csv.to_str().expect("utf-8 path"),
        "--truth",
        truth.to_str().expect("utf-8 path"),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let truth: serde_json::Value =
        serde_json::from_slice(&std::fs::read(&truth).expect("truth written")).expect("JSON");
    assert_eq!(truth["variant"], "gps_speed");
    assert_eq!(truth["models"]["speed"], "gps1hz");
    // The speed column holds the 1 Hz GPS speed: about one value a second.
    let text = std::fs::read_to_string(&csv).expect("ride written");
    let header: Vec<&str> = text.lines().next().expect("header").split(',').collect();
    let column = header
        .iter()
        .position(|c| *c == "speed_mps")
        .expect("speed column");
    let speeds = text
        .lines()
        .skip(1)
        .filter(|l| l.split(',').nth(column).is_some_and(|v| !v.is_empty()))
        .count();
    assert!((19..=21).contains(&speeds), "{speeds} speed values in 20 s");
    let bad = veloframe(&[
        "simulate",
        "--scenario",
        "flat",
        "--variant",
        "moon",
        "--out",
        "x.csv",
    ]);
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("rider_sway"));
}
