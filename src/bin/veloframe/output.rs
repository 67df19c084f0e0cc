//! What the command line says and how it ends: errors with their exit codes, and stdout writes
//! that turn a closed pipe into a quiet end instead of a panic.

use std::io::Write;

use veloframe::Error;

/// Why a command stopped.
pub enum CliError {
    /// The command line is wrong (exit code 2).
    Usage(String),
    /// The command failed (exit code 1).
    Failed(String),
    /// Batch mode: some rides could not be read; their error lines are already printed (exit 1).
    SomeFailed,
    /// Whoever read stdout stopped reading (`| head`): end quietly.
    BrokenPipe,
}

impl From<Error> for CliError {
    fn from(e: Error) -> Self {
        CliError::Failed(e.to_string())
    }
}

/// Writes `text` to stdout and flushes it.
pub fn emit(text: &str) -> Result<(), CliError> {
    let mut out = std::io::stdout().lock();
    out.write_all(text.as_bytes())
        .and_then(|()| out.flush())
        .map_err(|e| {
            if e.kind() == std::io::ErrorKind::BrokenPipe {
                CliError::BrokenPipe
            } else {
                CliError::Failed(format!("stdout: {e}"))
            }
        })
}
