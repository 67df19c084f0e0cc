//! Whole-process figures for `veloframe estimate`: wall time (median of 7 runs, after one warm-up)
//! and peak memory (the largest resident set of any run, from `wait4`), on generated rides:
//! one of 1 hour and one of 4 hours (100 Hz, `commute_hills`), and 100 rides of 15 minutes in
//! one batch with `--jobs 2`.
//!
//! ```text
//! cargo build --release && cargo run --release --example cli_speed
//! ```
//! The rides are written once (by `veloframe simulate`) to `target/cli-speed/` and reused. Runs
//! on Linux (it reads each child's peak resident memory with `wait4`; that figure includes this
//! process's own few MB, which it starts from at the spawn).

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::Instant;

use veloframe::sim;

const RUNS: usize = 7;

fn veloframe_binary() -> PathBuf {
    // target/release/examples/cli_speed → target/release/veloframe
    let exe = std::env::current_exe().expect("own path");
    let dir = exe.parent().and_then(Path::parent).expect("target/release");
    let bin = dir.join("veloframe");
    assert!(
        bin.exists(),
        "{} is missing: run `cargo build --release` first",
        bin.display()
    );
    bin
}

/// Writes a ride with `veloframe simulate` (in another process, so that this one stays small:
/// on Linux a child's peak-memory figure starts from its parent's at the spawn).
fn write_ride(bin: &Path, path: &Path, scenario: &str, seed: u64, duration_s: f64) {
    if path.exists() {
        return;
    }
    let status = Command::new(bin)
        .args([
            "simulate",
            "--scenario",
            scenario,
            "--seed",
            &seed.to_string(),
        ])
        .args(["--duration", &duration_s.to_string(), "--out"])
        .arg(path)
        .stderr(Stdio::null())
        .status()
        .expect("veloframe simulate runs");
    assert!(status.success(), "veloframe simulate failed");
}

// The child is reaped by `wait4` (which also gives its peak memory), not by `Child::wait`.
#[allow(clippy::zombie_processes)]
/// One run: wall time, s; CPU time (user + system), s; the child's peak resident set, bytes.
fn run_once(bin: &Path, args: &[String]) -> (f64, f64, u64) {
    let started = Instant::now();
    let child = Command::new(bin)
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("veloframe runs");
    let mut status = 0;
    // SAFETY: an all-zero rusage is a valid value, and wait4 writes into it for our own child.
    let mut usage: libc::rusage = unsafe { std::mem::zeroed() };
    let pid = child.id() as libc::pid_t;
    // SAFETY: waits for the child spawned above; the pointers are to live locals.
    let waited = unsafe { libc::wait4(pid, &mut status, 0, &mut usage) };
    let wall_s = started.elapsed().as_secs_f64();
    assert_eq!(waited, pid, "wait4");
    assert!(libc::WIFEXITED(status), "veloframe did not exit normally");
    let seconds = |t: libc::timeval| t.tv_sec as f64 + t.tv_usec as f64 * 1e-6;
    let cpu_s = seconds(usage.ru_utime) + seconds(usage.ru_stime);
    // ru_maxrss is in KiB on Linux.
    (wall_s, cpu_s, usage.ru_maxrss as u64 * 1024)
}

fn measure(label: &str, bin: &Path, args: &[String], shown: &str) {
    run_once(bin, args);
    let mut walls = Vec::with_capacity(RUNS);
    let mut cpus = Vec::with_capacity(RUNS);
    let mut peak = 0u64;
    for _ in 0..RUNS {
        let (wall_s, cpu_s, rss) = run_once(bin, args);
        walls.push(wall_s);
        cpus.push(cpu_s);
        peak = peak.max(rss);
    }
    walls.sort_by(f64::total_cmp);
    cpus.sort_by(f64::total_cmp);
    println!(
        "{label}: wall median {:.3} s (min {:.3}, max {:.3}, {RUNS} runs), CPU median {:.3} s, \
         peak RSS {:.1} MB\n    veloframe {shown}",
        walls[RUNS / 2],
        walls[0],
        walls[RUNS - 1],
        cpus[RUNS / 2],
        peak as f64 / 1e6,
    );
}

fn main() {
    let bin = veloframe_binary();
    let dir = PathBuf::from("target/cli-speed");
    std::fs::create_dir_all(&dir).expect("target/cli-speed");
    let one_hour = dir.join("ride-1h.csv");
    let four_hours = dir.join("ride-4h.csv");
    write_ride(&bin, &one_hour, "commute_hills", 1, 3600.0);
    write_ride(&bin, &four_hours, "commute_hills", 2, 4.0 * 3600.0);
    let mut batch = Vec::new();
    for k in 0..100u64 {
        let path = dir.join(format!("ride-15min-{k:03}.csv"));
        let scenario = sim::Scenario::names()[k as usize % 13];
        write_ride(&bin, &path, scenario, k + 1, 900.0);
        batch.push(path.to_string_lossy().into_owned());
    }
    let size_mb = |p: &Path| std::fs::metadata(p).map_or(0.0, |m| m.len() as f64 / 1e6);
    let load = std::fs::read_to_string("/proc/loadavg").unwrap_or_default();
    println!(
        "rides: 1 h {:.1} MB, 4 h {:.1} MB, 100 × 15 min; {} cores; load average {}",
        size_mb(&one_hour),
        size_mb(&four_hours),
        std::thread::available_parallelism().map_or(1, |n| n.get()),
        load.split_whitespace()
            .take(3)
            .collect::<Vec<_>>()
            .join(" ")
    );
    let path = |p: &Path| p.to_string_lossy().into_owned();
    for jobs in ["1", "2"] {
        for (label, ride) in [("1-hour ride", &one_hour), ("4-hour ride", &four_hours)] {
            let args = vec![
                "estimate".to_string(),
                path(ride),
                "--json".into(),
                "--jobs".into(),
                jobs.into(),
            ];
            measure(
                &format!("{label}, --jobs {jobs}"),
                &bin,
                &args,
                &args.join(" "),
            );
        }
    }
    let mut args = vec!["estimate".to_string()];
    args.extend(batch);
    args.extend(["--json".to_string(), "--jobs".into(), "2".into()]);
    let mut shown = args.clone();
    shown.splice(1..101, ["target/cli-speed/ride-15min-*.csv".to_string()]);
    measure(
        "100 rides of 15 minutes, --jobs 2",
        &bin,
        &args,
        &shown.join(" "),
    );
}
