//! `veloframe estimate` over several rides (JSON Lines in the order given, error lines, exit
//! code, stdin), a closed stdout, help per subcommand and shell completions.

use std::io::Write;
use std::path::PathBuf;
use std::process::{Command, Stdio};

mod cli_support;
use cli_support::veloframe;

fn scratch(name: &str) -> PathBuf {
    cli_support::scratch("batch", name)
}

fn simulated(name: &str, scenario: &str, seed: &str) -> String {
    let path = scratch(name);
    let path = path.to_str().unwrap();
    cli_support::simulate(path, scenario, seed, "120", &[]);
    path.to_string()
}

#[test]
fn several_rides_give_json_lines_in_order_with_error_lines_and_exit_1() {
    let a = simulated("a.csv", "flat", "1");
    let b = simulated("b.csv", "motor_2d", "2");
    let bad = scratch("bad.csv");
    std::fs::write(&bad, "time_s,acc_x_mps2\n").unwrap();
    let bad = bad.to_str().unwrap();
    let missing = "/nonexistent/ride.csv";
    let out = veloframe(&[
        "estimate", &a, bad, &b, missing, &a, "--json", "--jobs", "2",
    ]);
    assert_eq!(
        out.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stdout = String::from_utf8(out.stdout).unwrap();
    let lines: Vec<serde_json::Value> = stdout
        .lines()
        .map(|l| serde_json::from_str(l).expect("each line is JSON"))
        .collect();
    assert_eq!(lines.len(), 5, "{stdout}");
    assert_eq!(lines[0]["input"]["file"], "a.csv");
    assert_eq!(lines[2]["input"]["file"], "b.csv");
    assert_eq!(lines[2]["mode"], "2d");
    assert_eq!(lines[4], lines[0], "the same ride gives the same line");
    assert_eq!(lines[1]["file"], bad);
    assert_eq!(lines[1]["error"]["kind"], "parse");
    assert!(lines[1]["error"]["message"]
        .as_str()
        .unwrap()
        .contains("bad.csv"));
    assert_eq!(lines[3]["file"], missing);
    assert_eq!(lines[3]["error"]["kind"], "io");
    // Each line of a batch is the single-file object.
    let single = veloframe(&["estimate", &b, "--json"]);
    assert_eq!(
        String::from_utf8(single.stdout).unwrap().trim(),
        stdout.lines().nth(2).unwrap()
    );
    let summary = String::from_utf8_lossy(&out.stderr);
    assert!(
        summary.contains("5 rides: 3 estimated, 2 failed"),
        "{summary}"
    );

    let ok = veloframe(&["estimate", &a, &b, "--json"]);
    assert_eq!(ok.status.code(), Some(0));
    assert_eq!(String::from_utf8(ok.stdout).unwrap().lines().count(), 2);
}

#[test]
fn a_dash_reads_the_ride_from_stdin() {
    let a = simulated("stdin.csv", "flat", "3");
    let mut child = Command::new(env!("CARGO_BIN_EXE_veloframe"))
        .args(["estimate", "-", "--json"])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let bytes = std::fs::read(&a).unwrap();
    child.stdin.take().unwrap().write_all(&bytes).unwrap();
    let out = child.wait_with_output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let piped: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let from_file: serde_json::Value =
        serde_json::from_slice(&veloframe(&["estimate", &a, "--json"]).stdout).unwrap();
    assert_eq!(piped["input"]["file"], "stdin");
    assert_eq!(piped["rotation_sf_to_bf"], from_file["rotation_sf_to_bf"]);
    assert_eq!(piped["input"]["samples"], from_file["input"]["samples"]);
}

#[test]
fn a_closed_stdout_ends_quietly_without_a_panic() {
    let a = simulated("pipe.csv", "flat", "4");
    for args in [
        vec!["estimate", &a, "--json"],
        vec!["estimate", &a],
        vec!["estimate", &a, &a, &a, "--json"],
    ] {
        let mut child = Command::new(env!("CARGO_BIN_EXE_veloframe"))
            .args(&args)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        // The reading end closes before veloframe writes a byte.
        drop(child.stdout.take());
        let out = child.wait_with_output().unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(!stderr.contains("panicked"), "{args:?}: {stderr}");
        assert!(!stderr.contains("Broken pipe"), "{args:?}: {stderr}");
        assert_eq!(out.status.code(), Some(0), "{args:?}: {stderr}");
    }
    // And as a shell runs it.
    let shell = Command::new("sh")
        .arg("-c")
        .arg(format!(
            "'{}' estimate '{a}' --json | head -c 100",
            env!("CARGO_BIN_EXE_veloframe")
        ))
        .output()
        .unwrap();
    assert_eq!(shell.stdout.len(), 100);
    assert!(!String::from_utf8_lossy(&shell.stderr).contains("panicked"));
}

#[test]
fn every_subcommand_has_help_and_completions_are_printed() {
    for (command, flag) in [
        ("estimate", "--calibration-out"),
        ("simulate", "--scenario"),
        ("apply", "--calibration"),
        ("completions", "SHELL"),
    ] {
        let out = veloframe(&[command, "--help"]);
        assert!(out.status.success());
        let help = String::from_utf8_lossy(&out.stdout);
        assert!(help.contains(flag), "{command}: {help}");
    }
    let bash = veloframe(&["completions", "bash"]);
    assert!(bash.status.success());
    let script = String::from_utf8_lossy(&bash.stdout);
    assert!(
        script.contains("_veloframe") && script.contains("--calibration-out"),
        "{script}"
    );
    let unknown = veloframe(&["completions", "tcsh"]);
    assert_eq!(unknown.status.code(), Some(2));
    let jobs = veloframe(&["estimate", "x.csv", "--jobs", "0"]);
    assert_eq!(jobs.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&jobs.stderr).contains("--jobs \"0\""));
    let two_calibrations =
        veloframe(&["estimate", "a.csv", "b.csv", "--calibration-out", "c.json"]);
    assert_eq!(two_calibrations.status.code(), Some(2));
}
