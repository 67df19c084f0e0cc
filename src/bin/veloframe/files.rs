//! Files in and out, with errors that name the path.

use std::path::Path;

use veloframe::Error;

use crate::output::CliError;

fn io_error(path: &str, e: &std::io::Error) -> Error {
    Error::Io {
        path: path.to_string(),
        message: e.to_string(),
    }
}

pub fn read_file(path: &str) -> Result<Vec<u8>, CliError> {
    std::fs::read(path).map_err(|e| io_error(path, &e).into())
}

pub fn open_file(path: &str) -> Result<std::fs::File, Error> {
    std::fs::File::open(path).map_err(|e| io_error(path, &e))
}

pub fn write_file(path: &str, bytes: &[u8]) -> Result<(), CliError> {
    std::fs::write(path, bytes).map_err(|e| io_error(path, &e).into())
}

/// The name a ride is known by in the output: the file's name without its folder.
pub fn file_name(path: &str) -> String {
    Path::new(path)
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| path.to_string())
}
