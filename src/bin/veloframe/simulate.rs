//! `veloframe simulate` and `veloframe apply`: rides written as canonical ride CSV.

use veloframe::read;

use crate::args::{ApplyArgs, SimulateArgs};
use crate::files::{file_name, read_file, write_file};
use crate::output::CliError;

fn parse_number<T: std::str::FromStr>(
    text: &str,
    flag: &str,
    expected: &str,
) -> Result<T, CliError> {
    text.parse()
        .map_err(|_| CliError::Usage(format!("{flag} {text:?}: expected {expected}")))
}

pub fn simulate(args: &SimulateArgs) -> Result<(), CliError> {
    let name = args.scenario.as_deref().ok_or_else(|| {
        CliError::Usage("--scenario NAME is required (see `veloframe scenarios`)".into())
    })?;
    let scenario = veloframe::sim::Scenario::named(name).ok_or_else(|| {
        CliError::Usage(format!(
            "unknown scenario {name:?}; known: {}",
            veloframe::sim::Scenario::names().join(", ")
        ))
    })?;
    let variant = args.variant.as_str();
    let scenario = scenario.with_variant(variant).ok_or_else(|| {
        let known: Vec<&str> = veloframe::sim::variants().iter().map(|v| v.name).collect();
        CliError::Usage(format!(
            "unknown variant {variant:?}; known: {}",
            known.join(", ")
        ))
    })?;
    let seed: u64 = parse_number(&args.seed, "--seed", "a whole number")?;
    let duration_s: f64 = parse_number(&args.duration, "--duration", "seconds")?;
    if !(duration_s.is_finite() && duration_s > 0.0 && duration_s <= 24.0 * 3600.0) {
        return Err(CliError::Usage(format!(
            "--duration {duration_s}: expected seconds in (0, 86400]"
        )));
    }
    let out = args
        .out
        .as_deref()
        .ok_or_else(|| CliError::Usage("--out RIDE.csv is required".into()))?;
    let ride = veloframe::sim::simulate(&scenario, seed, duration_s);
    let mut csv = Vec::new();
    read::write_canonical_csv(&ride.samples, &mut csv)?;
    write_file(out, &csv)?;
    if let Some(truth) = &args.truth {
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

pub fn apply(args: &ApplyArgs) -> Result<(), CliError> {
    let calibration_path = args
        .calibration
        .as_deref()
        .ok_or_else(|| CliError::Usage("--calibration CALIBRATION.json is required".into()))?;
    let out = args
        .out
        .as_deref()
        .ok_or_else(|| CliError::Usage("--out BIKE_FRAME.csv is required".into()))?;
    let text = read_file(calibration_path)?;
    let calibration = veloframe::analysis::Calibration::from_json(
        &String::from_utf8_lossy(&text),
        &file_name(calibration_path),
    )?;
    let ride = read::read_ride(&read_file(&args.ride)?, &file_name(&args.ride))?;
    let mut csv = Vec::new();
    read::write_canonical_csv(
        &veloframe::analysis::bike_frame_samples(&ride.samples, &calibration),
        &mut csv,
    )?;
    write_file(out, &csv)?;
    eprintln!("{} samples → {out} (bike frame)", ride.samples.len());
    Ok(())
}
