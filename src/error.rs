//! The crate's one error type (every variant says what went wrong and where), and the one
//! accumulator of [`Warning`]s (`Warnings`: a count and the first few locations per code).

use std::fmt;

/// Where in an input something was found: the source (file name, or a label such as `"upload"`),
/// and as much of line, column and value as is known.
#[derive(Debug, Clone, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
pub struct Location {
    /// File name or other label of the input.
    pub source: String,
    /// 1-based line number, when the input is text.
    pub line: Option<u64>,
    /// Column name (for tabular input) or 1-based column number as text.
    pub column: Option<String>,
    /// The offending value, verbatim (truncated to a readable length).
    pub value: Option<String>,
}

impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.source)?;
        if let Some(line) = self.line {
            write!(f, ", line {line}")?;
        }
        if let Some(column) = &self.column {
            write!(f, ", column {column}")?;
        }
        if let Some(value) = &self.value {
            write!(f, ", value {value:?}")?;
        }
        Ok(())
    }
}

/// Everything that can fail in veloframe.
#[derive(Debug, Clone, PartialEq)]
pub enum Error {
    /// An input could not be read: the location says where, the message what was expected.
    Parse {
        /// Where the problem is.
        location: Location,
        /// What was wrong and what was expected instead.
        message: String,
    },
    /// A file could not be opened, read or written.
    Io {
        /// The path involved.
        path: String,
        /// The operating system's message.
        message: String,
    },
    /// A setting is out of its valid range.
    InvalidSetting {
        /// Name of the settings field.
        field: &'static str,
        /// The value given.
        value: f64,
        /// The valid range or rule.
        expected: &'static str,
    },
    /// An argument given to a function is unusable (wrong length, not finite...).
    InvalidArgument(String),
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::Parse { location, message } => write!(f, "{location}: {message}"),
            Error::Io { path, message } => write!(f, "{path}: {message}"),
            Error::InvalidSetting {
                field,
                value,
                expected,
            } => write!(f, "setting {field} = {value}: expected {expected}"),
            Error::InvalidArgument(message) => write!(f, "{message}"),
        }
    }
}

impl std::error::Error for Error {}

/// `Ok` when `ok` holds and `value` is finite, else [`Error::InvalidSetting`] naming the field:
/// the one range check every settings-like struct (`estimate::Settings`, `sim::Scenario`) uses.
pub(crate) fn check_setting(
    field: &'static str,
    value: f64,
    ok: bool,
    expected: &'static str,
) -> Result<()> {
    if ok && value.is_finite() {
        Ok(())
    } else {
        Err(Error::InvalidSetting {
            field,
            value,
            expected,
        })
    }
}

/// Shorthand for results whose error is [`Error`].
pub type Result<T> = std::result::Result<T, Error>;

/// A recoverable problem found in an input or during estimation. Warnings are data: the rest of the
/// input is still processed, and a UI or script can show or count them.
#[derive(Debug, Clone, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
pub struct Warning {
    /// Stable snake_case identifier of the kind of problem (`"bad_number"`, `"time_gap"`...).
    pub code: String,
    /// What happened, in words, for people.
    pub message: String,
    /// How many times it happened.
    pub count: u64,
    /// The first few places it happened (at most a handful, not all `count`).
    pub first_locations: Vec<Location>,
}

/// At most this many locations are kept per warning kind.
pub const MAX_WARNING_LOCATIONS: usize = 5;

/// Longest value text kept in a [`Location`].
const MAX_VALUE_CHARS: usize = 80;

/// Builds a location, truncating the value to a readable length.
pub(crate) fn location(
    source: &str,
    line: Option<u64>,
    column: Option<&str>,
    value: Option<&str>,
) -> Location {
    Location {
        source: source.to_string(),
        line,
        column: column.map(str::to_string),
        value: value.map(|v| {
            if v.chars().count() > MAX_VALUE_CHARS {
                let mut short: String = v.chars().take(MAX_VALUE_CHARS).collect();
                short.push('…');
                short
            } else {
                v.to_string()
            }
        }),
    }
}

/// Collects warnings by code: a count and the first few locations of each kind.
#[derive(Debug, Default, Clone)]
pub(crate) struct Warnings {
    list: Vec<Warning>,
}

impl Warnings {
    /// Records one occurrence. The message is taken from the first occurrence of `code`.
    pub(crate) fn add(&mut self, code: &str, message: impl FnOnce() -> String, at: Location) {
        self.add_many(code, message, 1, Some(at));
    }

    /// Records `count` occurrences at once, with an optional location.
    pub(crate) fn add_many(
        &mut self,
        code: &str,
        message: impl FnOnce() -> String,
        count: u64,
        at: Option<Location>,
    ) {
        let index = match self.list.iter().position(|w| w.code == code) {
            Some(i) => i,
            None => {
                self.list.push(Warning {
                    code: code.to_string(),
                    message: message(),
                    count: 0,
                    first_locations: Vec::new(),
                });
                self.list.len() - 1
            }
        };
        let warning = &mut self.list[index];
        warning.count += count;
        if let Some(at) = at {
            if warning.first_locations.len() < MAX_WARNING_LOCATIONS {
                warning.first_locations.push(at);
            }
        }
    }

    /// A one-off note about the whole input (a unit inferred, a conversion made).
    pub(crate) fn note(&mut self, code: &str, message: String, source: &str) {
        self.add_many(
            code,
            || message,
            1,
            Some(location(source, None, None, None)),
        );
    }

    /// The first warning recorded, for error messages that explain why nothing was left.
    pub(crate) fn summary(&self) -> String {
        match self.list.iter().find(|w| !w.first_locations.is_empty()) {
            Some(w) => format!(
                "; first problem: {} ({}× {}, e.g. at {})",
                w.message, w.count, w.code, w.first_locations[0]
            ),
            None => String::new(),
        }
    }

    /// All warnings so far, in the order their kinds were first seen.
    pub(crate) fn as_slice(&self) -> &[Warning] {
        &self.list
    }

    /// All warnings, in the order their kinds were first seen.
    pub(crate) fn into_vec(self) -> Vec<Warning> {
        self.list
    }
}
