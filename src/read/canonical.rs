//! The canonical ride CSV: the one format every part of veloframe writes and reads exactly.
//!
//! A header row, then one row per sample, comma-separated, columns in any order, extra columns
//! ignored. Required: [`REQUIRED_COLUMNS`]; optional: [`super::OPTIONAL_COLUMNS`], where an empty
//! cell means "no new value in this row".
//!
//! Reading is two steps so that the first can run on several cores: [`CanonicalLayout::parse_line`]
//! turns one line into a [`LineOutcome`] (pure, no state), and [`CanonicalRows::accept`] takes the
//! outcomes in file order (line numbers, warnings, the per-sample checks). The sequential
//! [`super::CanonicalCsvReader`] and the parallel reader ([`super::parallel`]) share both.

use super::check::SampleChecker;
use super::columns::{MAX_LINE_BYTES, REQUIRED_COLUMNS};
use crate::error::{location, Warnings};
use crate::{Error, Result, Sample, Warning};

/// Where each canonical quantity sits among a file's columns.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Slot {
    Time,
    Accelerometer(usize),
    Gyroscope(usize),
    Speed,
    Cadence,
    Pressure,
    Ignored,
}

fn slot_of(name: &str) -> Slot {
    match name {
        "time_s" => Slot::Time,
        "acc_x_mps2" => Slot::Accelerometer(0),
        "acc_y_mps2" => Slot::Accelerometer(1),
        "acc_z_mps2" => Slot::Accelerometer(2),
        "gyro_x_dps" => Slot::Gyroscope(0),
        "gyro_y_dps" => Slot::Gyroscope(1),
        "gyro_z_dps" => Slot::Gyroscope(2),
        "speed_mps" => Slot::Speed,
        "cadence_rpm" => Slot::Cadence,
        "pressure_pa" => Slot::Pressure,
        _ => Slot::Ignored,
    }
}

/// Splits a header line into trimmed, unquoted names.
fn header_names(line: &[u8]) -> Vec<String> {
    split_row(line)
        .map(|c| {
            String::from_utf8_lossy(c)
                .trim()
                .trim_matches('"')
                .trim()
                .to_string()
        })
        .collect()
}

/// Whether a header line (comma-separated) names every required canonical column.
pub(crate) fn is_canonical_header(line: &[u8]) -> bool {
    let names = header_names(line);
    REQUIRED_COLUMNS
        .iter()
        .all(|r| names.iter().any(|n| n == r))
}

/// Removes a UTF-8 byte-order mark (on the first line) and a trailing `\r`.
pub(crate) fn clean_line(mut line: &[u8], first: bool) -> &[u8] {
    if first {
        line = line.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(line);
    }
    line.strip_suffix(b"\r").unwrap_or(line)
}

/// Blank and `#` comment lines carry no row.
pub(crate) fn is_skippable(line: &[u8]) -> bool {
    let trimmed = line.trim_ascii_start();
    trimmed.is_empty() || trimmed[0] == b'#'
}

/// Parses a decimal number from bytes (surrounding spaces allowed). `inf`/`nan` parse (the
/// checker rejects them with a precise warning). `fast-float2` is correctly rounded like std and
/// about twice as fast (`cargo run --release --example read_speed`).
#[inline]
pub(crate) fn parse_f64(cell: &[u8]) -> Option<f64> {
    fast_float2::parse::<f64, _>(cell.trim_ascii()).ok()
}

/// The cells of one row: split on commas, except inside double quotes (`"a,b"` is one cell,
/// quotes kept). Rows without a quote take the plain split, so numbers-only rows stay fast.
fn split_row(line: &[u8]) -> impl Iterator<Item = &[u8]> {
    let quoted = memchr::memchr(b'"', line).is_some();
    let mut rest = Some(line);
    std::iter::from_fn(move || {
        let current = rest?;
        let end = if quoted {
            quoted_comma(current)
        } else {
            memchr::memchr(b',', current)
        };
        match end {
            Some(i) => {
                rest = Some(&current[i + 1..]);
                Some(&current[..i])
            }
            None => {
                rest = None;
                Some(current)
            }
        }
    })
}

/// The first comma outside double quotes.
fn quoted_comma(bytes: &[u8]) -> Option<usize> {
    let mut inside = false;
    for (i, b) in bytes.iter().enumerate() {
        match b {
            b'"' => inside = !inside,
            b',' if !inside => return Some(i),
            _ => {}
        }
    }
    None
}

/// Puts a cell's value where its column says.
#[inline]
fn store(sample: &mut Sample, slot: Slot, value: f64) {
    match slot {
        Slot::Time => sample.time_s = value,
        Slot::Accelerometer(i) => sample.accelerometer_mps2[i] = value,
        Slot::Gyroscope(i) => sample.gyroscope_dps[i] = value,
        Slot::Speed => sample.speed_mps = Some(value),
        Slot::Cadence => sample.cadence_rpm = Some(value),
        Slot::Pressure => sample.pressure_pa = Some(value),
        Slot::Ignored => {}
    }
}

/// What one line of a canonical CSV holds, before the checks that need the lines before it.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum LineOutcome {
    /// A blank or `#` comment line: not a row.
    Skip,
    /// A line longer than [`MAX_LINE_BYTES`] (its length, bytes): a dropped row.
    TooLong(usize),
    /// A parsed row, not yet checked.
    Row(Sample),
    /// A required cell empty or a cell not a number: the column index and the cell's text.
    BadCell { column: usize, text: String },
    /// Fewer cells than the required columns need.
    Short { cells: usize },
}

/// A canonical header's columns: which quantity each one holds.
#[derive(Debug, Clone)]
pub(crate) struct CanonicalLayout {
    slots: Vec<Slot>,
    names: Vec<String>,
    required_width: usize,
}

impl CanonicalLayout {
    /// The layout of a header line (cleaned), or the error naming the missing columns.
    pub(crate) fn from_header(line: &[u8], source: &str, line_number: u64) -> Result<Self> {
        let names = header_names(line);
        let missing: Vec<&str> = REQUIRED_COLUMNS
            .iter()
            .copied()
            .filter(|r| !names.iter().any(|n| n == r))
            .collect();
        if !missing.is_empty() {
            return Err(Error::Parse {
                location: location(source, Some(line_number), None, Some(&names.join(","))),
                message: format!(
                    "missing required column(s) {}: the canonical ride CSV needs {}",
                    missing.join(", "),
                    REQUIRED_COLUMNS.join(", ")
                ),
            });
        }
        let mut slots: Vec<Slot> = names.iter().map(|n| slot_of(n)).collect();
        // A repeated name: the first column wins, later ones are ignored.
        for i in 0..slots.len() {
            if slots[i] != Slot::Ignored && slots[..i].contains(&slots[i]) {
                slots[i] = Slot::Ignored;
            }
        }
        let required_width = slots
            .iter()
            .rposition(|s| matches!(s, Slot::Time | Slot::Accelerometer(_) | Slot::Gyroscope(_)))
            .map_or(0, |i| i + 1);
        Ok(CanonicalLayout {
            slots,
            names,
            required_width,
        })
    }

    /// Parses one data line (without its `\n`). Pure: the same line always gives the same outcome.
    pub(crate) fn parse_line(&self, raw: &[u8]) -> LineOutcome {
        if raw.len() > MAX_LINE_BYTES {
            return LineOutcome::TooLong(raw.len());
        }
        let line = clean_line(raw, false);
        if is_skippable(line) {
            return LineOutcome::Skip;
        }
        match self.parse_plain(line) {
            Some(sample) => LineOutcome::Row(sample),
            None => self.parse_cells(line),
        }
    }

    /// The usual row in one pass, numbers parsed where they start (no search for the commas
    /// first): every cell a number ending at a comma or the line's end, an empty optional cell,
    /// or an ignored cell without quotes. `None` for anything else (spaces, quotes, a bad or empty
    /// required cell, too few cells), which [`CanonicalLayout::parse_cells`] then reads: the
    /// outcome is the same either way (a property test checks it). Hand-written because it
    /// measured faster than splitting first: the cells are short, so a `memchr` call per cell
    /// cost more than the number it found (1-hour ride: see docs/batch.md).
    #[inline]
    fn parse_plain(&self, line: &[u8]) -> Option<Sample> {
        let mut sample = Sample::default();
        let mut rest = line;
        for (index, &slot) in self.slots.iter().enumerate() {
            let end = match slot {
                Slot::Ignored => rest
                    .iter()
                    .position(|&b| b == b',' || b == b'"')
                    .unwrap_or(rest.len()),
                Slot::Speed | Slot::Cadence | Slot::Pressure
                    if rest.first().is_none_or(|&b| b == b',') =>
                {
                    0
                }
                _ => {
                    let (value, length) = super::number::parse_prefix(rest)?;
                    store(&mut sample, slot, value);
                    length
                }
            };
            match rest.get(end) {
                None => return (index + 1 >= self.required_width).then_some(sample),
                Some(b',') => rest = &rest[end + 1..],
                Some(_) => return None,
            }
        }
        Some(sample)
    }

    /// Any row, cell by cell: the cells split first (quotes respected), then each one parsed.
    fn parse_cells(&self, line: &[u8]) -> LineOutcome {
        let mut sample = Sample::default();
        let mut cells = 0usize;
        for (index, cell) in split_row(line).enumerate() {
            cells = index + 1;
            let Some(slot) = self.slots.get(index).copied() else {
                break;
            };
            if slot == Slot::Ignored {
                continue;
            }
            let optional = matches!(slot, Slot::Speed | Slot::Cadence | Slot::Pressure);
            if optional && cell.trim_ascii().is_empty() {
                continue;
            }
            let Some(value) = parse_f64(cell) else {
                return LineOutcome::BadCell {
                    column: index,
                    text: String::from_utf8_lossy(cell).into_owned(),
                };
            };
            store(&mut sample, slot, value);
        }
        if cells < self.required_width {
            return LineOutcome::Short { cells };
        }
        LineOutcome::Row(sample)
    }
}

/// The sequential half of reading: takes line outcomes in file order, records warnings and runs
/// the per-sample checks. Memory stays constant whatever the number of rows.
#[derive(Debug, Clone)]
pub(crate) struct CanonicalRows {
    layout: CanonicalLayout,
    source: String,
    checker: SampleChecker,
    warnings: Warnings,
    rows_seen: u64,
    samples_accepted: u64,
}

impl CanonicalRows {
    pub(crate) fn new(layout: CanonicalLayout, source: &str) -> Self {
        CanonicalRows {
            layout,
            source: source.to_string(),
            checker: SampleChecker::new(source),
            warnings: Warnings::default(),
            rows_seen: 0,
            samples_accepted: 0,
        }
    }

    pub(crate) fn layout(&self) -> &CanonicalLayout {
        &self.layout
    }

    /// The input's name, for locations.
    pub(crate) fn source(&self) -> &str {
        &self.source
    }

    /// Data rows seen so far (accepted or not; blank and comment lines excluded).
    pub(crate) fn rows_seen(&self) -> u64 {
        self.rows_seen
    }

    /// Samples accepted so far.
    pub(crate) fn samples_accepted(&self) -> u64 {
        self.samples_accepted
    }

    /// Takes the outcome of line `line_number`; the sample when the row is accepted.
    pub(crate) fn accept(&mut self, outcome: LineOutcome, line_number: u64) -> Option<Sample> {
        let source = &self.source;
        let names = &self.layout.names;
        match outcome {
            LineOutcome::Skip => return None,
            LineOutcome::TooLong(n) => self.warnings.add(
                "line_too_long",
                || format!("rows dropped: line longer than {MAX_LINE_BYTES} bytes"),
                location(source, Some(line_number), None, Some(&format!("{n} bytes"))),
            ),
            LineOutcome::BadCell { column, text } => {
                let empty = text.trim().is_empty();
                let (code, message) = if empty {
                    (
                        "empty_required_cell",
                        "rows dropped: a required cell is empty (expected a number)",
                    )
                } else {
                    ("bad_number", "rows dropped: a cell is not a number (expected a decimal number such as -0.25 or 9.81)")
                };
                let at = location(source, Some(line_number), Some(&names[column]), Some(&text));
                self.warnings.add(code, || message.into(), at);
            }
            LineOutcome::Short { cells } => {
                let slots = &self.layout.slots;
                let missing = (cells..self.layout.required_width)
                    .find(|&i| slots[i] != Slot::Ignored)
                    .map_or_else(|| "?".to_string(), |i| names[i].clone());
                let message = || {
                    format!(
                        "rows dropped: fewer cells than the header's {} columns",
                        names.len()
                    )
                };
                let value = format!("{cells} cells");
                let at = location(source, Some(line_number), Some(&missing), Some(&value));
                self.warnings.add("short_row", message, at);
            }
            LineOutcome::Row(mut sample) => {
                self.rows_seen += 1;
                if !self
                    .checker
                    .check(&mut sample, Some(line_number), &mut self.warnings)
                {
                    return None;
                }
                self.samples_accepted += 1;
                return Some(sample);
            }
        }
        self.rows_seen += 1;
        None
    }

    /// Ends reading: what only the whole input shows (clipping, pending gaps) is added, and the
    /// warnings are handed over.
    pub(crate) fn finish(&mut self) -> Warnings {
        self.checker.finish(&mut self.warnings);
        std::mem::take(&mut self.warnings)
    }

    /// [`CanonicalRows::finish`] as the public warning list.
    pub(crate) fn finish_into_vec(&mut self) -> Vec<Warning> {
        self.finish().into_vec()
    }
}

#[cfg(test)]
mod tests {
    use super::parse_f64;

    #[test]
    fn the_fast_number_parser_agrees_with_std() {
        let cases = [
            "0",
            "-0",
            "1",
            "+5",
            ".5",
            "5.",
            "-3.340311",
            "9.80665",
            "1e-400",
            "1e400",
            "2.2250738585072014e-308",
            "4.9e-324",
            "1.7976931348623157e308",
            "0.30000000000000004",
            "123456789012345678901234567890",
            "1_000",
            "0x10",
            "1.2.3",
            "",
            "-",
            "e5",
            "1e",
            "NaN",
            "inf",
            "-infinity",
            " 7 ",
            "\t8.5",
            "1,5",
            "12abc",
            "٣",
        ];
        for text in cases {
            let std = text.trim().parse::<f64>().ok();
            let fast = parse_f64(text.as_bytes());
            match (std, fast) {
                (Some(a), Some(b)) if a.is_nan() => assert!(b.is_nan(), "{text:?}"),
                (a, b) => assert_eq!(a.map(f64::to_bits), b.map(f64::to_bits), "{text:?}"),
            }
        }
    }

    /// Cells the one-pass reading must either read as the general one does or leave to it; the
    /// first `NUMBERS` are numbers, so most rows drawn are numbers with one odd cell or none.
    const CELLS: [&str; 23] = [
        "0",
        "-0",
        "1.5",
        "-8.968679418945312",
        "99856.64203235062",
        "1e5",
        "nan",
        "inf",
        "infinity",
        "",
        "1e",
        "+",
        "-",
        " 3",
        "3 ",
        "\"4\"",
        "\"a,b\"",
        "x",
        "5x",
        "#",
        "\r",
        "1.2.3",
        "\"",
    ];
    const NUMBERS: usize = 9;

    fn layout(header: &str) -> super::CanonicalLayout {
        super::CanonicalLayout::from_header(header.as_bytes(), "t.csv", 1).expect("header")
    }

    #[test]
    fn a_plain_row_takes_the_one_pass_reading() {
        let layout = layout(
            "time_s,acc_x_mps2,acc_y_mps2,acc_z_mps2,gyro_x_dps,gyro_y_dps,gyro_z_dps,speed_mps",
        );
        let sample = layout
            .parse_plain(b"0.01,1,-2.5,9.81,0,0,1e-3,")
            .expect("plain");
        assert_eq!(sample.accelerometer_mps2, [1.0, -2.5, 9.81]);
        assert_eq!(sample.speed_mps, None);
        assert!(layout.parse_plain(b"0.01,1,\"2\",9.81,0,0,0").is_none());
    }

    const HEADERS: [&str; 2] = [
        "time_s,acc_x_mps2,acc_y_mps2,acc_z_mps2,gyro_x_dps,gyro_y_dps,gyro_z_dps,speed_mps,pressure_pa",
        "note,time_s,acc_x_mps2,acc_y_mps2,acc_z_mps2,speed_mps,gyro_x_dps,gyro_y_dps,gyro_z_dps,cadence_rpm",
    ];

    /// The one-pass reading of `line`, when it takes it, is the general reading's.
    fn agrees(layout: &super::CanonicalLayout, line: &str) -> Result<(), String> {
        let Some(sample) = layout.parse_plain(line.as_bytes()) else {
            return Ok(());
        };
        let general = format!("{:?}", layout.parse_cells(line.as_bytes()));
        let plain = format!("{:?}", super::LineOutcome::Row(sample));
        if general == plain {
            Ok(())
        } else {
            Err(format!("{line:?}: general {general}, one pass {plain}"))
        }
    }

    #[test]
    fn each_cell_in_each_column_is_read_alike_both_ways() {
        for header in HEADERS {
            let layout = layout(header);
            for width in 1..=12 {
                for column in 0..width {
                    for cell in CELLS {
                        let mut cells = vec!["1.5"; width];
                        cells[column] = cell;
                        agrees(&layout, &cells.join(",")).unwrap();
                    }
                }
            }
        }
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig {
            cases: 4096,
            failure_persistence: None,
            ..proptest::prelude::ProptestConfig::default()
        })]
        #[test]
        fn the_one_pass_reading_agrees_with_the_general_one(
            picks in proptest::collection::vec(
                proptest::prop_oneof![8 => 0..NUMBERS, 1 => 0..CELLS.len()],
                0..14,
            ),
            extra in proptest::bool::ANY,
        ) {
            let layout = layout(HEADERS[usize::from(extra)]);
            let line = picks.iter().map(|&i| CELLS[i]).collect::<Vec<_>>().join(",");
            proptest::prop_assert!(agrees(&layout, &line).is_ok(), "{:?}", agrees(&layout, &line));
        }
    }
}
