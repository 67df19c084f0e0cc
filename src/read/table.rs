//! A table read from another program's CSV file ([`ParsedTable`]), what the reading steps share
//! (the header, the column layout, cell splitting and number parsing) and the statistics the unit
//! inference uses.

use super::canonical::parse_f64;
use super::units::{AccelerationKind, ColumnMeaning, SpeedSource, Unit};

/// Which program a table looks like it came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Flavour {
    Csv,
    Phyphox,
    SensorLogger,
}

/// One accelerometer-like column triple of a table: raw values and their unit, when known.
#[derive(Debug, Clone)]
pub(crate) struct AccelerationColumns {
    pub kind: AccelerationKind,
    pub unit: Option<Unit>,
    pub values: Vec<[f64; 3]>,
}

/// One table's contents, row-aligned with `time_s` and `lines`.
#[derive(Debug, Clone)]
pub(crate) struct ParsedTable {
    pub source: String,
    pub flavour: Flavour,
    /// Time, seconds (since the Unix epoch when `epoch`).
    pub time_s: Vec<f64>,
    pub epoch: bool,
    /// 1-based line of each row in the file.
    pub lines: Vec<u64>,
    pub accelerations: Vec<AccelerationColumns>,
    /// Angular rate, °/s.
    pub gyroscope_dps: Option<Vec<[f64; 3]>>,
    /// Speed, m/s, and where it comes from.
    pub speed_mps: Option<(SpeedSource, Vec<Option<f64>>)>,
    pub cadence_rpm: Option<Vec<Option<f64>>>,
    pub pressure_pa: Option<Vec<Option<f64>>>,
}

/// Splits one line into cells on `delimiter`, keeping quoted delimiters inside their cell (and the
/// quotes: a quoted number's comma is a decimal comma, see `parse_number`).
///
/// Hand-written, not csv-core (issue 14), measured by `cargo run --release --example
/// dialect_split_speed` on a 1-hour 100 Hz ride (25–31 MB, 2-core machine at load 8–10, three
/// runs): this split 0.13–0.18 s; csv-core's `read_field` keeping each cell as it stands (what this
/// reader needs: the quotes decide the decimal comma and are shown in warnings) 0.21–0.23 s, 1.5–1.7×
/// slower; csv-core's `read_record` 0.07–0.11 s, but it unquotes the cells, which would change
/// the warnings' values in the `--json` contract. See docs/ride-files.md.
pub fn split_cells(line: &str, delimiter: u8) -> Vec<&str> {
    let bytes = line.as_bytes();
    let mut cells = Vec::new();
    let mut start = 0;
    let mut quoted = false;
    for (i, b) in bytes.iter().enumerate() {
        if *b == b'"' {
            quoted = !quoted;
        } else if *b == delimiter && !quoted {
            cells.push(&line[start..i]);
            start = i + 1;
        }
    }
    cells.push(&line[start..]);
    cells
}

pub(crate) fn unquote(cell: &str) -> String {
    let t = cell.trim();
    let t = t
        .strip_prefix('"')
        .and_then(|s| s.strip_suffix('"'))
        .unwrap_or(t);
    t.replace("\"\"", "\"").trim().to_string()
}

pub(crate) fn detect_delimiter(header: &str) -> u8 {
    let count = |d: u8| split_cells(header, d).len() - 1;
    if count(b'\t') > 0 {
        b'\t'
    } else if count(b';') > 0 {
        b';'
    } else {
        b','
    }
}

/// Parses a number cell; with `decimal_comma`, `1,25` means 1.25. A quoted cell's comma is
/// always a decimal comma (`"1,25"` in a comma-separated file: the quotes say it is one cell).
pub(crate) fn parse_number(cell: &str, decimal_comma: bool) -> Option<f64> {
    let t = cell.trim();
    let unquoted = t.strip_prefix('"').and_then(|s| s.strip_suffix('"'));
    let decimal_comma = decimal_comma || unquoted.is_some();
    let t = unquoted.unwrap_or(t).trim();
    // The canonical reader's parser (`fast-float2`, correctly rounded like std): one float parser
    // in the wasm instead of two (std's, with its tables, was 14.5 kB of the estimator module
    // gzipped; docs/package.md).
    if decimal_comma && t.contains(',') {
        parse_f64(t.replace(',', ".").as_bytes())
    } else {
        parse_f64(t.as_bytes())
    }
}

pub(crate) fn median(mut values: Vec<f64>) -> Option<f64> {
    if values.is_empty() {
        return None;
    }
    values.sort_by(f64::total_cmp);
    Some(values[values.len() / 2])
}

pub(crate) fn quantile(mut values: Vec<f64>, q: f64) -> Option<f64> {
    if values.is_empty() {
        return None;
    }
    values.sort_by(f64::total_cmp);
    let index = ((values.len() - 1) as f64 * q).round() as usize;
    values.get(index).copied()
}

/// Magnitude of the component-wise median of 3-vectors: ≈ g for an accelerometer that includes
/// gravity (gravity is the steady part), ≈ 0 for acceleration without gravity.
pub(crate) fn median_norm(values: &[[f64; 3]]) -> Option<f64> {
    let m: Vec<f64> = (0..3)
        .map(|i| median(values.iter().map(|v| v[i]).collect()))
        .collect::<Option<Vec<f64>>>()?;
    Some((m[0] * m[0] + m[1] * m[1] + m[2] * m[2]).sqrt())
}

/// Where each recognised quantity sits.
#[derive(Default)]
pub(crate) struct Layout {
    pub time: Option<(usize, ColumnMeaning)>,
    pub accelerations: Vec<(AccelerationKind, Option<Unit>, [Option<usize>; 3])>,
    pub gyroscope: (Option<Unit>, [Option<usize>; 3]),
    pub speed: Option<(usize, SpeedSource, Option<Unit>)>,
    pub cadence: Option<usize>,
    pub pressure: Option<(usize, Option<Unit>)>,
    pub used: Vec<bool>,
}

impl Layout {
    /// All three gyroscope axes have a column.
    pub fn has_gyroscope(&self) -> bool {
        self.gyroscope.1.iter().all(Option::is_some)
    }
}

/// A table's header: its line, the names (unquoted), the delimiter.
pub(crate) struct Header<'a> {
    pub line_number: u64,
    pub text: &'a str,
    pub names: Vec<String>,
    pub delimiter: u8,
}

/// The factor to seconds for a time column without a unit, and why.
pub(crate) fn infer_time_factor(times: &[f64], imu: bool) -> (f64, String) {
    let first = times.first().copied().unwrap_or(0.0).abs();
    if first > 1e8 {
        let (factor, name) = if first < 1e11 {
            (1.0, "seconds")
        } else if first < 1e14 {
            (1e-3, "milliseconds")
        } else if first < 1e17 {
            (1e-6, "microseconds")
        } else {
            (1e-9, "nanoseconds")
        };
        return (
            factor,
            format!("the first value {first:e} is a Unix epoch time in {name}"),
        );
    }
    let steps: Vec<f64> = times.windows(2).map(|w| w[1] - w[0]).collect();
    let step = median(steps).unwrap_or(0.0);
    let (factor, name) = if step < 0.5 || (!imu && step <= 5.0) {
        (1.0, "seconds")
    } else if step < 500.0 {
        (1e-3, "milliseconds")
    } else if step < 5e5 {
        (1e-6, "microseconds")
    } else {
        (1e-9, "nanoseconds")
    };
    (
        factor,
        format!("the median step {step} was read as {name} (sample rates of 1 Hz–1 kHz assumed)"),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cells_are_split_outside_quotes_and_kept_as_they_stand() {
        let cases: &[(&str, u8, &[&str])] = &[
            ("a,b,c", b',', &["a", "b", "c"]),
            ("", b',', &[""]),
            ("a,", b',', &["a", ""]),
            (",a", b',', &["", "a"]),
            ("\"1,25\",x", b',', &["\"1,25\"", "x"]),
            ("\"a\"\"b\";c", b';', &["\"a\"\"b\"", "c"]),
            (" \"t (s)\" ; 1,5 ", b';', &[" \"t (s)\" ", " 1,5 "]),
            ("a\rb\tc,d", b',', &["a\rb\tc", "d"]),
            ("\"open,to the end", b',', &["\"open,to the end"]),
            ("x\ty\t", b'\t', &["x", "y", ""]),
        ];
        for (line, delimiter, cells) in cases {
            assert_eq!(split_cells(line, *delimiter), *cells, "{line:?}");
        }
    }

    #[test]
    fn unitless_times_are_inferred_and_said() {
        assert_eq!(infer_time_factor(&[0.0, 0.01, 0.02], true).0, 1.0);
        assert_eq!(infer_time_factor(&[0.0, 10.0, 20.0], true).0, 1e-3);
        assert_eq!(infer_time_factor(&[0.0, 1e4, 2e4], true).0, 1e-6);
        assert_eq!(infer_time_factor(&[0.0, 1e7, 2e7], true).0, 1e-9);
        assert_eq!(infer_time_factor(&[1.7e18, 1.7e18 + 1e7], true).0, 1e-9);
        assert_eq!(infer_time_factor(&[1.7e12, 1.7e12 + 10.0], true).0, 1e-3);
        assert_eq!(infer_time_factor(&[0.0, 1.0, 2.0], false).0, 1.0);
    }
}
