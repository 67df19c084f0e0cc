//! Other people's CSV files: delimiter and decimal-comma detection, quoted headers, comment
//! lines, column recognition ([`super::units`]), time units and epochs. One file becomes one
//! [`ParsedTable`]: its columns in canonical units (the accelerometer's unit may still be open,
//! see [`ParsedTable::accelerations`]).

use super::columns::MAX_LINE_BYTES;
use super::units::{
    accepted_units, file_context, recognise, AccelerationKind, ColumnMeaning, Quantity,
    SpeedSource, Unit,
};
use crate::error::{location, Warnings};
use crate::{Error, Result};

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

/// Splits one line into cells on `delimiter`, keeping quoted delimiters inside their cell.
pub(crate) fn split_cells(line: &str, delimiter: u8) -> Vec<&str> {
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

fn unquote(cell: &str) -> String {
    let t = cell.trim();
    let t = t
        .strip_prefix('"')
        .and_then(|s| s.strip_suffix('"'))
        .unwrap_or(t);
    t.replace("\"\"", "\"").trim().to_string()
}

fn detect_delimiter(header: &str) -> u8 {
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
fn parse_number(cell: &str, decimal_comma: bool) -> Option<f64> {
    let t = cell.trim();
    let unquoted = t.strip_prefix('"').and_then(|s| s.strip_suffix('"'));
    let decimal_comma = decimal_comma || unquoted.is_some();
    let t = unquoted.unwrap_or(t).trim();
    if decimal_comma && t.contains(',') {
        t.replace(',', ".").parse().ok()
    } else {
        t.parse().ok()
    }
}

fn median(mut values: Vec<f64>) -> Option<f64> {
    if values.is_empty() {
        return None;
    }
    values.sort_by(f64::total_cmp);
    Some(values[values.len() / 2])
}

fn quantile(mut values: Vec<f64>, q: f64) -> Option<f64> {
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
struct Layout {
    time: Option<(usize, ColumnMeaning)>,
    accelerations: Vec<(AccelerationKind, Option<Unit>, [Option<usize>; 3])>,
    gyroscope: (Option<Unit>, [Option<usize>; 3]),
    speed: Option<(usize, SpeedSource, Option<Unit>)>,
    cadence: Option<usize>,
    pressure: Option<(usize, Option<Unit>)>,
    used: Vec<bool>,
}

fn flavour_of(headers: &[String]) -> Flavour {
    if headers.iter().any(|h| h == "seconds_elapsed") {
        Flavour::SensorLogger
    } else if headers.iter().any(|h| h == "Time (s)")
        && headers.iter().any(|h| {
            h.ends_with("(m/s^2)")
                || h.ends_with("(rad/s)")
                || h == "Pressure (hPa)"
                || h == "Velocity (m/s)"
        })
    {
        Flavour::Phyphox
    } else {
        Flavour::Csv
    }
}

/// Reads one delimited text file. `Ok(None)` when no column is one veloframe uses (the caller
/// decides whether that is fatal).
pub(crate) fn parse_table(
    text: &str,
    source: &str,
    warnings: &mut Warnings,
) -> Result<Option<ParsedTable>> {
    let context = file_context(source);
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let mut lines = text
        .split('\n')
        .enumerate()
        .map(|(i, l)| (i as u64 + 1, l.strip_suffix('\r').unwrap_or(l)))
        .filter(|(_, l)| {
            let t = l.trim_start();
            !t.is_empty() && !t.starts_with('#')
        });
    let Some((header_line, header)) = lines.next() else {
        return Err(Error::Parse {
            location: location(source, None, None, None),
            message: "no header row: the file has no lines besides blank or # comment lines".into(),
        });
    };
    if header.len() > MAX_LINE_BYTES {
        return Err(Error::Parse {
            location: location(source, Some(header_line), None, Some(header)),
            message: format!(
                "the header line is {} bytes long (limit {MAX_LINE_BYTES}): not a ride CSV header",
                header.len()
            ),
        });
    }
    let delimiter = detect_delimiter(header);
    let decimal_comma = delimiter != b',';
    let headers: Vec<String> = split_cells(header, delimiter)
        .into_iter()
        .map(unquote)
        .collect();
    let flavour = flavour_of(&headers);

    let mut layout = Layout {
        used: vec![false; headers.len()],
        ..Layout::default()
    };
    for (index, name) in headers.iter().enumerate() {
        let meaning = match recognise(name, context) {
            Ok(Some(m)) => m,
            Ok(None) => continue,
            Err((quantity, unit_text)) => {
                let expected = accepted_units(quantity);
                return Err(Error::Parse {
                    location: location(source, Some(header_line), Some(name), Some(&unit_text)),
                    message: format!(
                        "unit {unit_text:?} not understood: expected one of {expected}"
                    ),
                });
            }
        };
        let mut duplicate = false;
        match meaning.quantity {
            Quantity::Time { elapsed } => match &layout.time {
                None => layout.time = Some((index, meaning.clone())),
                Some((_, old)) => {
                    let old_elapsed = old.quantity == (Quantity::Time { elapsed: true });
                    if elapsed && !old_elapsed {
                        layout.time = Some((index, meaning.clone()));
                    } else {
                        duplicate = true;
                    }
                }
            },
            Quantity::Acceleration { kind, axis } => {
                let entry = match layout.accelerations.iter_mut().find(|e| e.0 == kind) {
                    Some(e) => e,
                    None => {
                        layout.accelerations.push((kind, meaning.unit, [None; 3]));
                        layout.accelerations.last_mut().expect("just pushed")
                    }
                };
                if entry.2[axis].is_some() {
                    duplicate = true;
                } else {
                    entry.2[axis] = Some(index);
                    entry.1 = entry.1.or(meaning.unit);
                }
            }
            Quantity::AngularRate { axis } => {
                if layout.gyroscope.1[axis].is_some() {
                    duplicate = true;
                } else {
                    layout.gyroscope.1[axis] = Some(index);
                    layout.gyroscope.0 = layout.gyroscope.0.or(meaning.unit);
                }
            }
            Quantity::Speed(src) => {
                if layout.speed.is_some() {
                    duplicate = true;
                } else {
                    layout.speed = Some((index, src, meaning.unit));
                }
            }
            Quantity::Cadence => {
                if layout.cadence.is_some() {
                    duplicate = true;
                } else {
                    layout.cadence = Some(index);
                }
            }
            Quantity::Pressure => {
                if layout.pressure.is_some() {
                    duplicate = true;
                } else {
                    layout.pressure = Some((index, meaning.unit));
                }
            }
        }
        if duplicate {
            warnings.add(
                "duplicate_column",
                || "columns ignored: another column already gives this quantity (the first one is used)".into(),
                location(source, Some(header_line), Some(name), None),
            );
        } else {
            layout.used[index] = true;
        }
    }
    // Elapsed time found after another time column replaced it: the earlier one is unused.
    if let Some((t, _)) = &layout.time {
        for (index, name) in headers.iter().enumerate() {
            if index != *t
                && matches!(
                    recognise(name, context),
                    Ok(Some(ColumnMeaning {
                        quantity: Quantity::Time { .. },
                        ..
                    }))
                )
            {
                layout.used[index] = false;
            }
        }
    }
    // Sensor Logger documents its units (its UNITS.md): gyroscope rad/s, pressure hPa, speed
    // m/s on both platforms; the accelerometer's unit is still checked from the data (iOS's
    // uncalibrated stream is in g).
    if flavour == Flavour::SensorLogger {
        let unit = |q: Quantity, text: &str| super::units::unit_for(q, text);
        if layout.gyroscope.0.is_none() {
            layout.gyroscope.0 = unit(Quantity::AngularRate { axis: 0 }, "rad/s");
        }
        if let Some((_, _, u @ None)) = &mut layout.speed {
            *u = unit(Quantity::Speed(SpeedSource::Gps), "m/s");
        }
        if let Some((_, u @ None)) = &mut layout.pressure {
            *u = unit(Quantity::Pressure, "hPa");
        }
    }
    // The speed column of a file that also has latitude/longitude is GPS speed.
    if let Some((_, src, _)) = &mut layout.speed {
        if headers.iter().any(|h| h.to_lowercase().starts_with("lat")) {
            *src = SpeedSource::Gps;
        }
    }
    for (kind, _, axes) in &layout.accelerations {
        if let Some(missing) = axes.iter().position(|a| a.is_none()) {
            let present = axes
                .iter()
                .flatten()
                .map(|&i| headers[i].as_str())
                .collect::<Vec<_>>();
            return Err(Error::Parse {
                location: location(source, Some(header_line), Some(&present.join(",")), None),
                message: format!(
                    "the {} has no {} axis column: expected x, y and z",
                    match kind {
                        AccelerationKind::Linear => "linear acceleration",
                        AccelerationKind::Gravity => "gravity",
                        _ => "accelerometer",
                    },
                    ["x", "y", "z"][missing]
                ),
            });
        }
    }
    let gyro_present = layout.gyroscope.1.iter().filter(|a| a.is_some()).count();
    if gyro_present > 0 && gyro_present < 3 {
        let missing = layout
            .gyroscope
            .1
            .iter()
            .position(|a| a.is_none())
            .unwrap_or(0);
        return Err(Error::Parse {
            location: location(source, Some(header_line), None, Some(header)),
            message: format!(
                "the gyroscope has no {} axis column: expected x, y and z",
                ["x", "y", "z"][missing]
            ),
        });
    }
    let has_data_columns = !layout.accelerations.is_empty()
        || gyro_present == 3
        || layout.speed.is_some()
        || layout.cadence.is_some()
        || layout.pressure.is_some();
    if !has_data_columns {
        return Ok(None);
    }
    let Some((time_index, time_meaning)) = layout.time.clone() else {
        return Err(Error::Parse {
            location: location(source, Some(header_line), None, Some(header)),
            message: "no time column: expected one named like time_s, t, time, timestamp, \"Time (s)\" or seconds_elapsed".into(),
        });
    };
    let ignored: Vec<&str> = headers
        .iter()
        .zip(&layout.used)
        .filter(|(h, used)| !**used && !h.is_empty())
        .map(|(h, _)| h.as_str())
        .collect();
    if !ignored.is_empty() {
        warnings.note(
            "ignored_columns",
            format!(
                "columns not used by veloframe were ignored: {}",
                ignored.join(", ")
            ),
            source,
        );
    }

    // Rows.
    let required: Vec<usize> = std::iter::once(time_index)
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
    let mut times = Vec::new();
    let mut row_lines = Vec::new();
    let mut acc_values: Vec<Vec<[f64; 3]>> = vec![Vec::new(); layout.accelerations.len()];
    let mut gyro_values: Vec<[f64; 3]> = Vec::new();
    let mut speed_values = Vec::new();
    let mut cadence_values = Vec::new();
    let mut pressure_values = Vec::new();
    let mut last_time: Option<f64> = None;
    let mut numbers = vec![None; width];
    'rows: for (line_number, line) in lines {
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
        let cells = split_cells(line, delimiter);
        for &index in &required {
            let Some(cell) = cells.get(index) else {
                warnings.add(
                    "short_row",
                    || "rows dropped: fewer cells than the header has columns".into(),
                    location(
                        source,
                        Some(line_number),
                        Some(&headers[index]),
                        Some(&format!("{} cells", cells.len())),
                    ),
                );
                continue 'rows;
            };
            match parse_number(cell, decimal_comma) {
                Some(v) if v.is_finite() => numbers[index] = Some(v),
                Some(_) => {
                    warnings.add(
                        "not_finite",
                        || {
                            "rows dropped: a value is NaN or infinite (expected a finite number)"
                                .into()
                        },
                        location(
                            source,
                            Some(line_number),
                            Some(&headers[index]),
                            Some(cell.trim()),
                        ),
                    );
                    continue 'rows;
                }
                None => {
                    let empty = cell.trim().is_empty();
                    warnings.add(
                        if empty { "empty_required_cell" } else { "bad_number" },
                        || {
                            if empty {
                                "rows dropped: a required cell is empty (expected a number)".into()
                            } else {
                                "rows dropped: a cell is not a number (expected a decimal number such as -0.25 or 9.81)".into()
                            }
                        },
                        location(source, Some(line_number), Some(&headers[index]), Some(cell.trim())),
                    );
                    continue 'rows;
                }
            }
        }
        for &index in &optional {
            let cell = cells.get(index).map_or("", |c| c.trim());
            if cell.is_empty() || cell == "\"\"" {
                numbers[index] = None;
                continue;
            }
            match parse_number(cell, decimal_comma) {
                Some(v) if v.is_finite() => numbers[index] = Some(v),
                _ => {
                    warnings.add(
                        "bad_number",
                        || "rows dropped: a cell is not a number (expected a decimal number such as -0.25 or 9.81)".into(),
                        location(source, Some(line_number), Some(&headers[index]), Some(cell)),
                    );
                    continue 'rows;
                }
            }
        }
        let t = numbers[time_index].unwrap_or(f64::NAN);
        if let Some(last) = last_time {
            if t <= last {
                let (code, message) = if t == last {
                    ("duplicate_time", "rows dropped: the time equals the previous row's (expected strictly increasing time)")
                } else {
                    ("time_backwards", "rows dropped: the time is earlier than the previous row's (expected strictly increasing time)")
                };
                warnings.add(
                    code,
                    || message.into(),
                    location(
                        source,
                        Some(line_number),
                        Some(&headers[time_index]),
                        Some(cells[time_index].trim()),
                    ),
                );
                continue;
            }
        }
        last_time = Some(t);
        times.push(t);
        row_lines.push(line_number);
        let triple = |axes: &[Option<usize>; 3]| {
            [0, 1, 2].map(|i| axes[i].and_then(|c| numbers[c]).unwrap_or(f64::NAN))
        };
        for (values, (_, _, axes)) in acc_values.iter_mut().zip(&layout.accelerations) {
            values.push(triple(axes));
        }
        if gyro_present == 3 {
            gyro_values.push(triple(&layout.gyroscope.1));
        }
        if let Some((c, _, _)) = layout.speed {
            speed_values.push(numbers[c]);
        }
        if let Some(c) = layout.cadence {
            cadence_values.push(numbers[c]);
        }
        if let Some((c, _)) = layout.pressure {
            pressure_values.push(numbers[c]);
        }
    }

    // Time unit and epoch.
    let time_name = &headers[time_index];
    let time_factor = match time_meaning.unit {
        Some(unit) => unit.factor,
        None => {
            let (factor, why) =
                infer_time_factor(&times, !acc_values.is_empty() || gyro_present == 3);
            if !times.is_empty() {
                warnings.note(
                    "time_unit_inferred",
                    format!("time column {time_name:?} states no unit: {why}"),
                    source,
                );
            }
            factor
        }
    };
    for t in &mut times {
        *t *= time_factor;
    }
    let epoch = times.first().is_some_and(|t| *t > 1e8);

    let gyroscope_dps = if gyro_present == 3 {
        let factor = match layout.gyroscope.0 {
            Some(unit) => unit.factor,
            None => {
                let magnitudes: Vec<f64> = gyro_values
                    .iter()
                    .map(|v| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt())
                    .collect();
                let p99 = quantile(magnitudes, 0.99).unwrap_or(0.0);
                let rad = p99 < 10.0;
                if !gyro_values.is_empty() {
                    warnings.note(
                        "gyroscope_unit_inferred",
                        format!(
                            "the gyroscope columns state no unit: 99 % of angular-rate magnitudes are below {p99:.3}, \
                             so they were read as {} (riding rarely exceeds 10 rad/s; in °/s it usually does)",
                            if rad { "rad/s" } else { "°/s" }
                        ),
                        source,
                    );
                }
                if rad {
                    180.0 / std::f64::consts::PI
                } else {
                    1.0
                }
            }
        };
        Some(gyro_values.iter().map(|v| v.map(|c| c * factor)).collect())
    } else {
        None
    };
    let speed_mps = layout.speed.map(|(_, src, unit)| {
        let factor = unit.map_or_else(
            || {
                let max = speed_values.iter().flatten().fold(0.0f64, |m, v| m.max(*v));
                let kmh = max > 25.0;
                warnings.note(
                    "speed_unit_inferred",
                    format!(
                        "the speed column states no unit: its largest value {max} was read as {}",
                        if kmh {
                            "km/h (above 25 it is unlikely to be m/s on a bicycle)"
                        } else {
                            "m/s"
                        }
                    ),
                    source,
                );
                if kmh {
                    1.0 / 3.6
                } else {
                    1.0
                }
            },
            |u| u.factor,
        );
        (
            src,
            speed_values.iter().map(|v| v.map(|s| s * factor)).collect(),
        )
    });
    let pressure_pa = layout.pressure.map(|(_, unit)| {
        let factor = unit.map_or_else(
            || {
                let m = median(pressure_values.iter().flatten().copied().collect()).unwrap_or(0.0);
                let (factor, name) = if (150.0..1200.0).contains(&m) {
                    (100.0, "hPa")
                } else if (15.0..120.0).contains(&m) {
                    (1000.0, "kPa")
                } else {
                    (1.0, "Pa")
                };
                warnings.note(
                    "pressure_unit_inferred",
                    format!(
                        "the pressure column states no unit: its median {m} was read as {name}"
                    ),
                    source,
                );
                factor
            },
            |u| u.factor,
        );
        pressure_values
            .iter()
            .map(|v| v.map(|p| p * factor))
            .collect()
    });
    Ok(Some(ParsedTable {
        source: source.to_string(),
        flavour,
        time_s: times,
        epoch,
        lines: row_lines,
        accelerations: layout
            .accelerations
            .iter()
            .zip(acc_values)
            .map(|((kind, unit, _), values)| AccelerationColumns {
                kind: *kind,
                unit: *unit,
                values,
            })
            .collect(),
        gyroscope_dps,
        speed_mps,
        cadence_rpm: layout.cadence.map(|_| cadence_values),
        pressure_pa,
    }))
}

/// The factor to seconds for a time column without a unit, and why.
fn infer_time_factor(times: &[f64], imu: bool) -> (f64, String) {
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
    fn semicolon_decimal_comma_quoted_header_bom_crlf_and_comments() {
        let text = "\u{feff}# exported by a logger\r\n\"t (ms)\";\"ax (g)\";\"ay (g)\";\"az (g)\";\"gx (dps)\";\"gy (dps)\";\"gz (dps)\"\r\n\
                    0;0,01;0;1;0,5;0;0\r\n10;0;0;1,0;0;0;-1\r\n";
        let mut w = Warnings::default();
        let t = parse_table(text, "x.csv", &mut w).unwrap().unwrap();
        assert_eq!(t.time_s, vec![0.0, 0.01]);
        assert_eq!(t.lines, vec![3, 4]);
        assert_eq!(t.accelerations[0].values[0], [0.01, 0.0, 1.0]);
        assert_eq!(t.accelerations[0].unit.unwrap().name, "g");
        assert_eq!(t.gyroscope_dps.as_ref().unwrap()[1], [0.0, 0.0, -1.0]);
        assert!(w.into_vec().is_empty());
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
