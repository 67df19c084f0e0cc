//! The `veloframe` command line: `estimate`, `simulate`, `apply`, `scenarios`, `completions`.
//!
//! `veloframe estimate RIDE --json` prints exactly one JSON object on stdout (a contract other tools
//! rely on); several RIDEs print JSON Lines. Errors go to stderr with a non-zero exit code; a closed
//! stdout (`| head`) ends the program quietly.
#![warn(clippy::too_many_lines)]

mod args;
mod estimate;
mod files;
mod output;
mod simulate;

use std::process::ExitCode;

use clap::{CommandFactory, Parser};

use args::{Cli, Command};
use output::CliError;

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            // Printing help or the error itself cannot usefully fail.
            let _ = e.print();
            return ExitCode::from(code);
        }
    };
    match run(cli.command) {
        Ok(()) | Err(CliError::BrokenPipe) => ExitCode::SUCCESS,
        Err(CliError::Usage(message)) => {
            eprintln!("veloframe: {message}\n\n(see `veloframe --help`)");
            ExitCode::from(2)
        }
        Err(CliError::Failed(message)) => {
            eprintln!("veloframe: {message}");
            ExitCode::from(1)
        }
        Err(CliError::SomeFailed) => ExitCode::from(1),
    }
}

fn run(command: Command) -> Result<(), CliError> {
    match command {
        Command::Estimate(args) => estimate::run(&args),
        Command::Simulate(args) => simulate::simulate(&args),
        Command::Apply(args) => simulate::apply(&args),
        Command::Scenarios => {
            let names = veloframe::sim::Scenario::names();
            output::emit(&(names.join("\n") + "\n"))
        }
        Command::Completions { shell } => {
            let mut script = Vec::new();
            clap_complete::generate(shell, &mut Cli::command(), "veloframe", &mut script);
            output::emit(&String::from_utf8_lossy(&script))
        }
    }
}
