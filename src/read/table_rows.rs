//! Step 3 of reading a table: the data rows, as raw numbers in the file's own units. A row with
//! a bad cell, too few cells or a time not after the previous row's is dropped and reported.

use super::columns::MAX_LINE_BYTES;
use super::table::{parse_number, split_cells, Header, Layout};
use crate::error::{location, Warnings};

/// The kept rows' values, column by column, in the file's units.
#[derive(Debug, Default)]
pub(crate) struct Rows {
    pub times: Vec<f64>,
    pub lines: Vec<u64>,
    pub accelerations: Vec<Vec<[f64; 3]>>,
    pub gyroscope: Vec<[f64; 3]>,
    pub speed: Vec<Option<f64>>,
    pub cadence: Vec<Option<f64>>,
    pub pressure: Vec<Option<f64>>,
}

/// The columns a row is read from: required ones (time, IMU) and optional ones.
struct Cells<'a> {
    header: &'a Header<'a>,
    source: &'a str,
    time: usize,
    required: Vec<usize>,
    optional: Vec<usize>,
    decimal_comma: bool,
}

const BAD_NUMBER: &str =
    "rows dropped: a cell is not a number (expected a decimal number such as -0.25 or 9.81)";

impl Cells<'_> {
    /// Parses the row's cells into `numbers` (indexed by column); `false` when the row is dropped.
    fn parse(
        &self,
        line_number: u64,
        cells: &[&str],
        numbers: &mut [Option<f64>],
        warnings: &mut Warnings,
    ) -> bool {
        let names = &self.header.names;
        let at = |index: usize, value: &str| {
            location(
                self.source,
                Some(line_number),
                Some(&names[index]),
                Some(value),
            )
        };
        for &index in &self.required {
            let Some(cell) = cells.get(index) else {
                let at = at(index, &format!("{} cells", cells.len()));
                warnings.add(
                    "short_row",
                    || "rows dropped: fewer cells than the header has columns".into(),
                    at,
                );
                return false;
            };
            match parse_number(cell, self.decimal_comma) {
                Some(v) if v.is_finite() => numbers[index] = Some(v),
                Some(_) => {
                    warnings.add(
                        "not_finite",
                        || {
                            "rows dropped: a value is NaN or infinite (expected a finite number)"
                                .into()
                        },
                        at(index, cell.trim()),
                    );
                    return false;
                }
                None if cell.trim().is_empty() => {
                    warnings.add(
                        "empty_required_cell",
                        || "rows dropped: a required cell is empty (expected a number)".into(),
                        at(index, cell.trim()),
                    );
                    return false;
                }
                None => {
                    warnings.add("bad_number", || BAD_NUMBER.into(), at(index, cell.trim()));
                    return false;
                }
            }
        }
        for &index in &self.optional {
            let cell = cells.get(index).map_or("", |c| c.trim());
            if cell.is_empty() || cell == "\"\"" {
                numbers[index] = None;
                continue;
            }
            match parse_number(cell, self.decimal_comma) {
                Some(v) if v.is_finite() => numbers[index] = Some(v),
                _ => {
                    warnings.add("bad_number", || BAD_NUMBER.into(), at(index, cell));
                    return false;
                }
            }
        }
        true
    }
}

/// Reads the rows after the header.
pub(crate) fn read_rows<'a>(
    lines: impl Iterator<Item = (u64, &'a str)>,
    header: &Header,
    layout: &Layout,
    source: &str,
    warnings: &mut Warnings,
) -> Rows {
    let time = layout.time.as_ref().map_or(0, |t| t.0);
    let required: Vec<usize> = std::iter::once(time)
        .chain(
            layout
                .accelerations
                .iter()
                .flat_map(|a| a.2.iter().flatten().copied()),
        )
        .chain(layout.gyroscope.1.iter().flatten().copied())
        .collect();
    let optional: Vec<usize> = layout
        .speed
        .map(|s| s.0)
        .into_iter()
        .chain(layout.cadence)
        .chain(layout.pressure.map(|p| p.0))
        .collect();
    let width = required.iter().chain(&optional).max().map_or(0, |m| m + 1);
    let cells = Cells {
        header,
        source,
        time,
        required,
        optional,
        decimal_comma: header.delimiter != b',',
    };
    let mut rows = Rows {
        accelerations: vec![Vec::new(); layout.accelerations.len()],
        ..Rows::default()
    };
    let mut numbers = vec![None; width];
    for (line_number, line) in lines {
        if line.len() > MAX_LINE_BYTES {
            warnings.add(
                "line_too_long",
                || format!("rows dropped: line longer than {MAX_LINE_BYTES} bytes"),
                location(
                    source,
                    Some(line_number),
                    None,
                    Some(&format!("{} bytes", line.len())),
                ),
            );
            continue;
        }
        let split = split_cells(line, header.delimiter);
        if cells.parse(line_number, &split, &mut numbers, warnings)
            && in_time_order(&cells, &rows, line_number, &split, &numbers, warnings)
        {
            keep(&mut rows, layout, line_number, &numbers, time);
        }
    }
    rows
}

/// Whether the row's time is after the previous kept row's (else it is reported).
fn in_time_order(
    cells: &Cells,
    rows: &Rows,
    line_number: u64,
    split: &[&str],
    numbers: &[Option<f64>],
    warnings: &mut Warnings,
) -> bool {
    let t = numbers[cells.time].unwrap_or(f64::NAN);
    let Some(&last) = rows.times.last() else {
        return true;
    };
    if t > last {
        return true;
    }
    let (code, message) = if t == last {
        (
            "duplicate_time",
            "rows dropped: the time equals the previous row's (expected strictly increasing time)",
        )
    } else {
        ("time_backwards", "rows dropped: the time is earlier than the previous row's (expected strictly increasing time)")
    };
    warnings.add(
        code,
        || message.into(),
        location(
            cells.source,
            Some(line_number),
            Some(&cells.header.names[cells.time]),
            Some(split[cells.time].trim()),
        ),
    );
    false
}

fn keep(rows: &mut Rows, layout: &Layout, line_number: u64, numbers: &[Option<f64>], time: usize) {
    rows.times.push(numbers[time].unwrap_or(f64::NAN));
    rows.lines.push(line_number);
    let triple = |axes: &[Option<usize>; 3]| {
        [0, 1, 2].map(|i| axes[i].and_then(|c| numbers[c]).unwrap_or(f64::NAN))
    };
    for (values, (_, _, axes)) in rows.accelerations.iter_mut().zip(&layout.accelerations) {
        values.push(triple(axes));
    }
    if layout.has_gyroscope() {
        rows.gyroscope.push(triple(&layout.gyroscope.1));
    }
    if let Some((c, _, _)) = layout.speed {
        rows.speed.push(numbers[c]);
    }
    if let Some(c) = layout.cadence {
        rows.cadence.push(numbers[c]);
    }
    if let Some((c, _)) = layout.pressure {
        rows.pressure.push(numbers[c]);
    }
}
