//! Shared by the command-line tests: run the built `veloframe` binary, and a scratch folder per
//! test binary.

use std::path::PathBuf;
use std::process::{Command, Output};

/// Runs `veloframe ARGS…` and waits for it.
pub fn veloframe(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_veloframe"))
        .args(args)
        .output()
        .expect("the veloframe binary runs")
}

/// Runs `veloframe simulate --scenario S --seed N --duration D --out RIDE EXTRA…` and fails the
/// test, with its stderr, when it fails.
pub fn simulate(ride: &str, scenario: &str, seed: &str, duration_s: &str, extra: &[&str]) {
    let args = [
        "--scenario",
        scenario,
        "--seed",
        seed,
        "--duration",
        duration_s,
        "--out",
        ride,
    ];
    let out = veloframe(&[&["simulate"], &args[..], extra].concat());
    assert!(
        out.status.success(),
        "simulate {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// A path `name` in a scratch folder of this test process (`veloframe-TAG-PID` in the temp dir).
pub fn scratch(tag: &str, name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("veloframe-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}
