//! Other people's CSV files: delimiter and decimal-comma detection, quoted headers, comment
//! lines, column recognition ([`super::units`]), time units and epochs. One file becomes one
//! [`ParsedTable`]: its columns in canonical units (the accelerometer's unit may still be open,
//! see [`ParsedTable::accelerations`]).

use super::columns::MAX_LINE_BYTES;
use super::table::{detect_delimiter, split_cells, unquote, Flavour, Header, ParsedTable};
use super::table_layout;
use super::table_rows;
use super::table_units;
use super::units::file_context;
use crate::error::{location, Warnings};
use crate::{Error, Result};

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

/// The lines that are neither blank nor `#` comments, numbered from 1, without `\r`.
fn content_lines(text: &str) -> impl Iterator<Item = (u64, &str)> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    text.split('\n')
        .enumerate()
        .map(|(i, l)| (i as u64 + 1, l.strip_suffix('\r').unwrap_or(l)))
        .filter(|(_, l)| {
            let t = l.trim_start();
            !t.is_empty() && !t.starts_with('#')
        })
}

/// Step 1, the header: the first content line, its delimiter and its names.
fn read_header<'a>(
    lines: &mut impl Iterator<Item = (u64, &'a str)>,
    source: &str,
) -> Result<Header<'a>> {
    let Some((line_number, text)) = lines.next() else {
        return Err(Error::Parse {
            location: location(source, None, None, None),
            message: "no header row: the file has no lines besides blank or # comment lines".into(),
        });
    };
    if text.len() > MAX_LINE_BYTES {
        return Err(Error::Parse {
            location: location(source, Some(line_number), None, Some(text)),
            message: format!(
                "the header line is {} bytes long (limit {MAX_LINE_BYTES}): not a ride CSV header",
                text.len()
            ),
        });
    }
    let delimiter = detect_delimiter(text);
    let names = split_cells(text, delimiter)
        .into_iter()
        .map(unquote)
        .collect();
    Ok(Header {
        line_number,
        text,
        names,
        delimiter,
    })
}

/// Reads one delimited text file. `Ok(None)` when no column is one veloframe uses (the caller
/// decides whether that is fatal). Four steps: header → layout ([`super::table_layout`]) → rows
/// ([`super::table_rows`]) → units ([`super::table_units`]).
pub(crate) fn parse_table(
    text: &str,
    source: &str,
    warnings: &mut Warnings,
) -> Result<Option<ParsedTable>> {
    let context = file_context(source);
    let mut lines = content_lines(text);
    let header = read_header(&mut lines, source)?;
    let flavour = flavour_of(&header.names);
    let Some(layout) = table_layout::layout_of(&header, context, flavour, source, warnings)? else {
        return Ok(None);
    };
    let rows = table_rows::read_rows(lines, &header, &layout, source, warnings);
    Ok(Some(table_units::to_table(
        rows, &header, &layout, flavour, source, warnings,
    )))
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
}
