//! The command line's grammar (clap derive): one struct per subcommand, help text per flag.

use clap::{Args, Parser, Subcommand};
use veloframe::estimate::{Method, ModeChoice};

/// IMU mounting and bias estimation for e-bikes.
#[derive(Debug, Parser)]
#[command(
    name = "veloframe",
    version,
    args_override_self = true,
    arg_required_else_help = true,
    after_help = "RIDE is any supported ride file (canonical CSV, other CSV dialects, phyphox, \
                  Sensor Logger, FIT); several files of one phone export can be given as a .zip."
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Finds the mounting (rotation sensor → bike) and biases of one or more rides.
    Estimate(EstimateArgs),
    /// Simulates a ride with known truth and writes it as a canonical ride CSV.
    Simulate(SimulateArgs),
    /// Writes a ride in the bike frame, using a calibration file.
    Apply(ApplyArgs),
    /// Lists the simulator's scenarios.
    Scenarios,
    /// Prints a shell completion script (e.g. `veloframe completions bash > /etc/bash_completion.d/veloframe`).
    Completions {
        /// The shell to complete for.
        shell: clap_complete::Shell,
    },
}

#[derive(Debug, Args)]
#[command(
    after_help = "With one RIDE, --json prints exactly one JSON object (the contract in the \
                        README); with several, one object per line in the order given (JSON Lines), \
                        {\"file\": …, \"error\": {…}} for a file that cannot be read, exit code 1 if \
                        any failed, and a summary line on stderr."
)]
pub struct EstimateArgs {
    /// Ride files; `-` reads standard input.
    #[arg(required = true, value_name = "RIDE")]
    pub rides: Vec<String>,
    /// Print JSON (one object per ride) instead of a summary for people.
    #[arg(long)]
    pub json: bool,
    /// The mounting's kind: auto-detected, a rotation about y only (2d) or general (3d).
    #[arg(long, value_name = "auto|2d|3d", value_parser = parse_mode)]
    pub mode: Option<ModeChoice>,
    /// The estimation method: the robust one (default) or the paper's.
    #[arg(long, value_name = "robust|paper", value_parser = parse_method)]
    pub method: Option<Method>,
    /// Estimator settings as JSON (the fields of `Settings`; missing ones take their defaults, an
    /// unknown one is an error).
    #[arg(long, value_name = "SETTINGS.json")]
    pub settings: Option<String>,
    /// Write the calibration (`veloframe.calibration/1`) of the ride here (one RIDE only).
    #[arg(long, value_name = "CALIBRATION.json")]
    pub calibration_out: Option<String>,
    /// Threads to use: rides read at once with several RIDEs, parser threads with one
    /// (default: all cores).
    #[arg(long, short = 'j', value_name = "N", value_parser = parse_jobs)]
    pub jobs: Option<usize>,
}

#[derive(Debug, Args)]
pub struct SimulateArgs {
    /// Scenario name (see `veloframe scenarios`).
    #[arg(long, value_name = "NAME")]
    pub scenario: Option<String>,
    /// Physics variant of the simulator (see `veloframe::sim::variants()`; default `baseline`).
    #[arg(long, value_name = "NAME", default_value = "baseline")]
    pub variant: String,
    /// Random seed, a whole number.
    #[arg(long, value_name = "N", default_value = "1")]
    pub seed: String,
    /// Ride length, seconds, in (0, 86400].
    #[arg(long, value_name = "SECONDS", default_value = "900")]
    pub duration: String,
    /// Where to write the ride (canonical ride CSV).
    #[arg(long, value_name = "RIDE.csv")]
    pub out: Option<String>,
    /// Where to write the truth (JSON: rotation, biases...).
    #[arg(long, value_name = "TRUTH.json")]
    pub truth: Option<String>,
}

#[derive(Debug, Args)]
pub struct ApplyArgs {
    /// The ride file.
    #[arg(value_name = "RIDE")]
    pub ride: String,
    /// The calibration file (from `estimate --calibration-out` or the dashboard).
    #[arg(long, value_name = "CALIBRATION.json")]
    pub calibration: Option<String>,
    /// Where to write the bike-frame ride (canonical ride CSV).
    #[arg(long, value_name = "BIKE_FRAME.csv")]
    pub out: Option<String>,
}

fn parse_mode(text: &str) -> Result<ModeChoice, String> {
    match text {
        "auto" => Ok(ModeChoice::Auto),
        "2d" => Ok(ModeChoice::TwoD),
        "3d" => Ok(ModeChoice::ThreeD),
        other => Err(format!("--mode {other:?}: expected auto, 2d or 3d")),
    }
}

fn parse_method(text: &str) -> Result<Method, String> {
    match text {
        "robust" => Ok(Method::Robust),
        "paper" => Ok(Method::Paper),
        other => Err(format!("--method {other:?}: expected robust or paper")),
    }
}

fn parse_jobs(text: &str) -> Result<usize, String> {
    match text.parse::<usize>() {
        Ok(n) if n >= 1 => Ok(n),
        _ => Err(format!("--jobs {text:?}: expected a whole number ≥ 1")),
    }
}
