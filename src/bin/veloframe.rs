//! The `veloframe` command line: `estimate`, `simulate`, `apply`, `scenarios`.
//!
//! `veloframe estimate RIDE --json` prints exactly one JSON object on stdout (a contract other tools
//! rely on); errors go to stderr with a non-zero exit code.

use std::path::Path;
use std::process::ExitCode;

use veloframe::estimate::{Estimate, Estimator, Method, ModeChoice, Settings};
use veloframe::{read, Error};

const USAGE: &str = "\
veloframe — IMU mounting and bias estimation for e-bikes

usage:
  veloframe estimate RIDE [--json] [--mode auto|2d|3d] [--method robust|paper]
                          [--settings SETTINGS.json] [--calibration-out CALIBRATION.json]
  veloframe simulate --scenario NAME [--variant NAME] [--seed N] [--duration SECONDS] --out RIDE.csv [--truth TRUTH.json]
  veloframe apply --calibration CALIBRATION.json RIDE --out BIKE_FRAME.csv
  veloframe scenarios
  veloframe --version

RIDE is any supported ride file (canonical CSV, other CSV dialects, phyphox, Sensor Logger, FIT);
several files of one phone export can be given as a .zip.";

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match run(&args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(CliError::Usage(message)) => {
            eprintln!("veloframe: {message}\n\n{USAGE}");
            ExitCode::from(2)
        }
        Err(CliError::Failed(message)) => {
            eprintln!("veloframe: {message}");
            ExitCode::from(1)
        }
    }
}

enum CliError {
    Usage(String),
    Failed(String),
}

impl From<Error> for CliError {
    fn from(e: Error) -> Self {
        CliError::Failed(e.to_string())
    }
}

/// Parsed `--flag value` pairs and positional arguments.
struct Args {
    positional: Vec<String>,
    flags: Vec<(String, Option<String>)>,
}

impl Args {
    fn parse(raw: &[String], with_value: &[&str], switches: &[&str]) -> Result<Args, CliError> {
        let mut positional = Vec::new();
        let mut flags = Vec::new();
        let mut it = raw.iter();
        while let Some(a) = it.next() {
            if let Some(name) = a.strip_prefix("--") {
                let (name, inline) = match name.split_once('=') {
                    Some((n, v)) => (n, Some(v.to_string())),
                    None => (name, None),
                };
                if with_value.contains(&name) {
                    let value = match inline {
                        Some(v) => v,
                        None => it
                            .next()
                            .cloned()
                            .ok_or_else(|| CliError::Usage(format!("--{name} needs a value")))?,
                    };
                    flags.push((name.to_string(), Some(value)));
                } else if switches.contains(&name) && inline.is_none() {
                    flags.push((name.to_string(), None));
                } else {
                    return Err(CliError::Usage(format!("unknown option --{name}")));
                }
            } else {
                positional.push(a.clone());
            }
        }
        Ok(Args { positional, flags })
    }

    fn value(&self, name: &str) -> Option<&str> {
        self.flags
            .iter()
            .rev()
            .find(|(n, _)| n == name)
            .and_then(|(_, v)| v.as_deref())
    }

    fn switch(&self, name: &str) -> bool {
        self.flags.iter().any(|(n, _)| n == name)
    }

    fn one_positional(&self, what: &str) -> Result<&str, CliError> {
        match self.positional.as_slice() {
            [one] => Ok(one),
            [] => Err(CliError::Usage(format!("missing {what}"))),
            more => Err(CliError::Usage(format!(
                "expected one {what}, got {}: {}",
                more.len(),
                more.join(" ")
            ))),
        }
    }
}

fn run(args: &[String]) -> Result<(), CliError> {
    let (command, rest) = match args.split_first() {
        Some((c, rest)) => (c.as_str(), rest),
        None => return Err(CliError::Usage("no command given".into())),
    };
    match command {
        "estimate" => estimate(rest),
        "simulate" => simulate(rest),
        "apply" => apply(rest),
        "scenarios" => {
            for name in veloframe::sim::Scenario::names() {
                println!("{name}");
            }
            Ok(())
        }
        "--version" | "-V" => {
            println!("veloframe {}", env!("CARGO_PKG_VERSION"));
            Ok(())
        }
        "--help" | "-h" | "help" => {
            println!("{USAGE}");
            Ok(())
        }
        other => Err(CliError::Usage(format!("unknown command {other:?}"))),
    }
}

fn read_file(path: &str) -> Result<Vec<u8>, CliError> {
    std::fs::read(path).map_err(|e| {
        CliError::Failed(
            Error::Io {
                path: path.to_string(),
                message: e.to_string(),
            }
            .to_string(),
        )
    })
}

fn write_file(path: &str, bytes: &[u8]) -> Result<(), CliError> {
    std::fs::write(path, bytes).map_err(|e| {
        CliError::Failed(
            Error::Io {
                path: path.to_string(),
                message: e.to_string(),
            }
            .to_string(),
        )
    })
}

fn file_name(path: &str) -> String {
    Path::new(path)
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| path.to_string())
}

fn read_ride(path: &str) -> Result<read::Ride, CliError> {
    let bytes = read_file(path)?;
    Ok(read::read_ride(&bytes, &file_name(path))?)
}

fn settings_from(args: &Args) -> Result<Settings, CliError> {
    let mut settings = match args.value("settings") {
        Some(path) => {
            let bytes = read_file(path)?;
            serde_json::from_slice::<Settings>(&bytes).map_err(|e| {
                CliError::Failed(format!(
                    "{path}: line {}, column {}: {e}",
                    e.line(),
                    e.column()
                ))
            })?
        }
        None => Settings::default(),
    };
    if let Some(mode) = args.value("mode") {
        settings.mode = match mode {
            "auto" => ModeChoice::Auto,
            "2d" => ModeChoice::TwoD,
            "3d" => ModeChoice::ThreeD,
            other => {
                return Err(CliError::Usage(format!(
                    "--mode {other:?}: expected auto, 2d or 3d"
                )))
            }
        };
    }
    if let Some(method) = args.value("method") {
        settings.method = match method {
            "robust" => Method::Robust,
            "paper" => Method::Paper,
            other => {
                return Err(CliError::Usage(format!(
                    "--method {other:?}: expected robust or paper"
                )))
            }
        };
    }
    settings.validate()?;
    Ok(settings)
}

fn estimate(raw: &[String]) -> Result<(), CliError> {
    let args = Args::parse(
        raw,
        &["mode", "method", "settings", "calibration-out"],
        &["json"],
    )?;
    let path = args.one_positional("ride file")?;
    let settings = settings_from(&args)?;
    let ride = read_ride(path)?;
    let mut estimator = Estimator::new(settings)?;
    estimator.update_batch(&ride.samples);
    let estimate = estimator.estimate();
    if let Some(out) = args.value("calibration-out") {
        write_calibration(out, &estimate, &ride)?;
    }
    if args.switch("json") {
        println!("{}", estimate_json(&ride, &estimate));
    } else {
        print_summary(&ride, &estimate);
    }
    Ok(())
}

/// The `estimate --json` object: the estimator's `Estimate`, plus what was read. Read warnings come
/// first in `warnings`, then the estimator's.
fn estimate_json(ride: &read::Ride, estimate: &Estimate) -> String {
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
                "samples": ride.samples.len(),
                "duration_s": ride_duration_s(ride),
                "channels": ride.channels,
            }),
        );
    }
    value.to_string()
}

fn write_calibration(path: &str, estimate: &Estimate, ride: &read::Ride) -> Result<(), CliError> {
    let calibration = veloframe::analysis::Calibration::from_estimate(estimate, &ride.source_name)
        .map_err(|e| CliError::Failed(format!("{path}: no calibration written: {e}")))?;
    write_file(path, calibration.to_json().as_bytes())
}

fn status_word(e: &Estimate) -> &'static str {
    e.status.name()
}

fn ride_duration_s(ride: &read::Ride) -> f64 {
    match (ride.samples.first(), ride.samples.last()) {
        (Some(a), Some(b)) => b.time_s - a.time_s,
        _ => 0.0,
    }
}

fn print_summary(ride: &read::Ride, e: &Estimate) {
    println!(
        "{}: {} samples, {:.0} s ({})",
        ride.source_name,
        ride.samples.len(),
        ride_duration_s(ride),
        ride.format
    );
    println!(
        "status: {} ({} mode, {} method)",
        status_word(e),
        e.mode,
        e.method
    );
    for reason in &e.reasons {
        println!("  - {reason}");
    }
    match e.roll_pitch_yaw_deg {
        Some([roll, pitch, yaw]) => {
            print!("mounting: roll {roll:.1}°, pitch {pitch:.1}°, yaw {yaw:.1}°");
            if let Some(u) = e.orientation_uncertainty_deg {
                print!(" (± {u:.1}°)");
            }
            println!();
            if let Some(angle) = e.mounting_angle_2d_deg {
                println!("2D mounting angle about y: {angle:.2}°");
            }
            if e.turns_with_handlebar {
                println!("the sensor turns with the handlebar: the mounting is for straight-ahead steering");
            }
        }
        None => println!("mounting: not known yet"),
    }
    let mg = |v: f64| v / veloframe::STANDARD_GRAVITY_MPS2 * 1000.0;
    let b = e.acc_bias_sf_mps2;
    let known = |k: usize| if e.acc_bias_known[k] { "" } else { "?" };
    println!(
        "accelerometer bias (sensor frame): x {:.1}{} mg, y {:.1}{} mg, z {:.1}{} mg",
        mg(b[0]),
        known(0),
        mg(b[1]),
        known(1),
        mg(b[2]),
        known(2)
    );
    let g = e.gyro_bias_sf_dps;
    println!(
        "gyroscope bias (sensor frame): x {:.2}, y {:.2}, z {:.2} °/s",
        g[0], g[1], g[2]
    );
    println!(
        "events: {} braking accepted, {} rejected, {} tip-steer windows",
        e.events.braking_accepted, e.events.braking_rejected, e.events.tip_steer_windows
    );
    let when = |t: Option<f64>| t.map_or("not yet".to_string(), |t| format!("after {t:.0} s"));
    println!(
        "orientation {}, biases {}",
        when(e.time_to_orientation_s),
        when(e.time_to_bias_s)
    );
    let warnings = ride.warnings.iter().chain(&e.warnings);
    for w in warnings {
        println!("warning: {} (×{})", w.message, w.count);
    }
}

fn simulate(raw: &[String]) -> Result<(), CliError> {
    let args = Args::parse(
        raw,
        &["scenario", "variant", "seed", "duration", "out", "truth"],
        &[],
    )?;
    if !args.positional.is_empty() {
        return Err(CliError::Usage(format!(
            "unexpected argument {:?}",
            args.positional[0]
        )));
    }
    let name = args.value("scenario").ok_or_else(|| {
        CliError::Usage("--scenario NAME is required (see `veloframe scenarios`)".into())
    })?;
    let scenario = veloframe::sim::Scenario::named(name).ok_or_else(|| {
        CliError::Usage(format!(
            "unknown scenario {name:?}; known: {}",
            veloframe::sim::Scenario::names().join(", ")
        ))
    })?;
    let variant = args.value("variant").unwrap_or("baseline");
    let scenario = scenario.with_variant(variant).ok_or_else(|| {
        let known: Vec<&str> = veloframe::sim::variants().iter().map(|v| v.name).collect();
        CliError::Usage(format!(
            "unknown variant {variant:?}; known: {}",
            known.join(", ")
        ))
    })?;
    let seed: u64 = parse_number(
        args.value("seed").unwrap_or("1"),
        "--seed",
        "a whole number",
    )?;
    let duration_s: f64 = parse_number(
        args.value("duration").unwrap_or("900"),
        "--duration",
        "seconds",
    )?;
    if !(duration_s.is_finite() && duration_s > 0.0 && duration_s <= 24.0 * 3600.0) {
        return Err(CliError::Usage(format!(
            "--duration {duration_s}: expected seconds in (0, 86400]"
        )));
    }
    let out = args
        .value("out")
        .ok_or_else(|| CliError::Usage("--out RIDE.csv is required".into()))?;
    let ride = veloframe::sim::simulate(&scenario, seed, duration_s);
    let mut csv = Vec::new();
    read::write_canonical_csv(&ride.samples, &mut csv)?;
    write_file(out, &csv)?;
    if let Some(truth) = args.value("truth") {
        let json = serde_json::to_string_pretty(&ride.truth)
            .map_err(|e| CliError::Failed(format!("truth: {e}")))?;
        write_file(truth, json.as_bytes())?;
    }
    eprintln!(
        "simulated {name} ({variant}) seed {seed}: {} samples, {duration_s} s → {out}",
        ride.samples.len()
    );
    Ok(())
}

fn parse_number<T: std::str::FromStr>(
    text: &str,
    flag: &str,
    expected: &str,
) -> Result<T, CliError> {
    text.parse()
        .map_err(|_| CliError::Usage(format!("{flag} {text:?}: expected {expected}")))
}

fn apply(raw: &[String]) -> Result<(), CliError> {
    let args = Args::parse(raw, &["calibration", "out"], &[])?;
    let path = args.one_positional("ride file")?;
    let calibration_path = args
        .value("calibration")
        .ok_or_else(|| CliError::Usage("--calibration CALIBRATION.json is required".into()))?;
    let out = args
        .value("out")
        .ok_or_else(|| CliError::Usage("--out BIKE_FRAME.csv is required".into()))?;
    let text = read_file(calibration_path)?;
    let calibration = veloframe::analysis::Calibration::from_json(
        &String::from_utf8_lossy(&text),
        &file_name(calibration_path),
    )?;
    let ride = read_ride(path)?;
    let mut csv = Vec::new();
    read::write_canonical_csv(
        &veloframe::analysis::bike_frame_samples(&ride.samples, &calibration),
        &mut csv,
    )?;
    write_file(out, &csv)?;
    eprintln!("{} samples → {out} (bike frame)", ride.samples.len());
    Ok(())
}
