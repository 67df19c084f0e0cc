//! Reading whole files: one ride file with its format sniffed ([`read_ride`]), or the files of a
//! phone export merged onto one timeline ([`read_ride_files`]); ZIPs expanded on the way.

use super::canonical_reader::CanonicalCsvReader;
use super::check::SampleChecker;
use super::columns::REQUIRED_COLUMNS;
use super::dialect;
use super::fit;
use super::merge;
use super::ride::{finish_ride, parse_error, Ride};
use super::sniff::{binary_reason, first_content_line, is_zip, UNKNOWN_FORMAT};
use super::table::{split_cells, Flavour, ParsedTable};
use super::units::SpeedSource;
use crate::error::{location, Warnings};
use crate::{Error, Result};

/// Largest uncompressed size accepted for a ZIP's files together, bytes (a guard against
/// decompression bombs; a 1-hour 100 Hz phone export is ≈ 100 MB).
pub const MAX_ZIP_UNPACKED_BYTES: u64 = 512 * 1024 * 1024;

/// Reads one ride file, sniffing its format: FIT, ZIP (a phone export), the canonical ride CSV
/// (read streaming), or another CSV dialect (delimiter, units and column names recognised).
pub fn read_ride(bytes: &[u8], source_name: &str) -> Result<Ride> {
    if bytes.iter().all(|b| b.is_ascii_whitespace()) {
        return Err(parse_error(
            source_name,
            format!("the file is empty: {UNKNOWN_FORMAT}"),
        ));
    }
    if fit::looks_like_fit(bytes) {
        return fit::read_fit(bytes, source_name);
    }
    if is_zip(bytes) {
        return read_zip(bytes, source_name);
    }
    if let Some(reason) = binary_reason(bytes) {
        return Err(parse_error(
            source_name,
            format!("not a text file ({reason}) and not a FIT file or ZIP: {UNKNOWN_FORMAT}"),
        ));
    }
    if first_content_line(bytes).is_some_and(super::canonical::is_canonical_header) {
        return read_canonical(bytes, source_name);
    }
    read_tables(&[(source_name, bytes)], source_name)
}

fn read_canonical(bytes: &[u8], source_name: &str) -> Result<Ride> {
    let mut reader = CanonicalCsvReader::new(bytes, source_name)?;
    let mut samples = Vec::with_capacity(bytes.len() / 60);
    for sample in reader.by_ref() {
        samples.push(sample?);
    }
    let rows = reader.rows_seen();
    let warnings = reader.take_warnings();
    finish_ride(
        samples,
        warnings,
        "canonical_csv",
        source_name,
        SpeedSource::Wheel,
        rows,
    )
}

/// Expands a ZIP into its files (directories skipped).
fn unzip(bytes: &[u8], source_name: &str) -> Result<Vec<(String, Vec<u8>)>> {
    use std::io::Read;
    let zip_error = |e: zip::result::ZipError| {
        parse_error(
            source_name,
            format!("the ZIP archive cannot be read ({e}): expected a ZIP of a phone export"),
        )
    };
    let mut archive = zip::ZipArchive::new(std::io::Cursor::new(bytes)).map_err(zip_error)?;
    let mut files = Vec::new();
    let mut budget = MAX_ZIP_UNPACKED_BYTES;
    for index in 0..archive.len() {
        let mut entry = archive.by_index(index).map_err(zip_error)?;
        if entry.is_dir() {
            continue;
        }
        let name = format!("{source_name}/{}", entry.name());
        if entry.size() > budget {
            return Err(parse_error(
                &name,
                format!(
                    "the ZIP's files unpack to more than the {MAX_ZIP_UNPACKED_BYTES} bytes accepted (this one: {} bytes)",
                    entry.size()
                ),
            ));
        }
        // The declared size is not trusted for the allocation (a corrupt header could claim 512 MiB).
        let mut data = Vec::with_capacity(entry.size().min(1 << 20) as usize);
        (&mut entry)
            .take(budget + 1)
            .read_to_end(&mut data)
            .map_err(|e| parse_error(&name, format!("the ZIP entry cannot be unpacked: {e}")))?;
        if data.len() as u64 > budget {
            return Err(parse_error(
                &name,
                format!(
                    "the ZIP's files unpack to more than the {MAX_ZIP_UNPACKED_BYTES} bytes accepted"
                ),
            ));
        }
        budget -= data.len() as u64;
        files.push((name, data));
    }
    Ok(files)
}

fn read_zip(bytes: &[u8], source_name: &str) -> Result<Ride> {
    let files = unzip(bytes, source_name)?;
    let borrowed: Vec<(&str, &[u8])> = files
        .iter()
        .map(|(n, d)| (n.as_str(), d.as_slice()))
        .collect();
    read_ride_files(&borrowed).map(|mut ride| {
        if ride.source_name.is_empty() {
            ride.source_name = source_name.to_string();
        }
        ride
    })
}

/// Reads the files of a multi-file export (e.g. Sensor Logger's Accelerometer.csv,
/// Gyroscope.csv, Barometer.csv, Location.csv, or phyphox's per-sensor CSVs) as one ride:
/// streams at different rates are merged onto the accelerometer's timeline. ZIPs in the list
/// are expanded; files veloframe cannot use (metadata, media) are skipped with a warning.
/// A single file is read as by [`read_ride`].
pub fn read_ride_files(files: &[(&str, &[u8])]) -> Result<Ride> {
    match files {
        [] => Err(Error::InvalidArgument(
            "read_ride_files: no files given; expected at least one ride file".into(),
        )),
        [(name, bytes)] if !is_zip(bytes) => read_ride(bytes, name),
        _ => {
            let mut unzipped: Vec<Vec<(String, Vec<u8>)>> = Vec::new();
            for (name, bytes) in files {
                if is_zip(bytes) {
                    unzipped.push(unzip(bytes, name)?);
                }
            }
            let mut expanded: Vec<(&str, &[u8])> = Vec::new();
            let mut archives = unzipped.iter();
            for (name, bytes) in files {
                if is_zip(bytes) {
                    if let Some(entries) = archives.next() {
                        expanded.extend(entries.iter().map(|(n, d)| (n.as_str(), d.as_slice())));
                    }
                } else {
                    expanded.push((name, bytes));
                }
            }
            let label = files[0].0;
            if let [(name, bytes)] = expanded.as_slice() {
                return read_ride(bytes, name);
            }
            read_tables(&expanded, label)
        }
    }
}

/// The generic path: each file a table, merged onto one timeline.
fn read_tables(files: &[(&str, &[u8])], label: &str) -> Result<Ride> {
    let mut warnings = Warnings::default();
    let mut tables: Vec<ParsedTable> = Vec::new();
    let single = files.len() == 1;
    let mut fits = Vec::new();
    let mut rows_seen = 0u64;
    for (name, bytes) in files {
        let skip = |warnings: &mut Warnings, why: &str| {
            warnings.add(
                "file_skipped",
                || "files skipped: they hold nothing veloframe reads".into(),
                location(name, None, None, Some(why)),
            );
        };
        if fit::looks_like_fit(bytes) {
            fits.push(name);
            continue;
        }
        if let Some(reason) = binary_reason(bytes) {
            if single {
                return Err(parse_error(
                    name,
                    format!("not a text file ({reason}): {UNKNOWN_FORMAT}"),
                ));
            }
            skip(&mut warnings, &format!("binary: {reason}"));
            continue;
        }
        let base = name.rsplit('/').next().unwrap_or(name).to_lowercase();
        if base == "metadata.csv" && sensor_logger_platform(bytes).as_deref() == Some("ios") {
            warnings.note(
                "sensor_logger_ios_frame",
                "Sensor Logger on iOS reports acceleration (and gravity) with the opposite sign to Android unless \
                 \"Standardise Units & Frames\" was on; the values were read as they are (specific force, +g up at rest): \
                 if the setting was off, the accelerometer's sign is flipped"
                    .into(),
                name,
            );
        }
        if !single && (base.starts_with('.') || base.ends_with(".json") || name.contains("/meta/"))
        {
            skip(&mut warnings, "metadata");
            continue;
        }
        let text = String::from_utf8_lossy(bytes);
        match dialect::parse_table(&text, name, &mut warnings) {
            Ok(Some(table)) => {
                rows_seen += table.time_s.len() as u64;
                tables.push(table)
            }
            Ok(None) if !single => skip(&mut warnings, "no column veloframe uses"),
            Ok(None) => {
                let header = first_content_line(bytes)
                    .map(|l| String::from_utf8_lossy(l).into_owned())
                    .unwrap_or_default();
                return Err(Error::Parse {
                    location: location(name, None, None, Some(&header)),
                    message: format!(
                        "no column veloframe knows: the header needs time, accelerometer x/y/z and gyroscope x/y/z \
                         columns, e.g. {}",
                        REQUIRED_COLUMNS.join(",")
                    ),
                });
            }
            Err(e) if !single && is_unusable_metadata(&e) => skip(&mut warnings, "no usable table"),
            Err(e) => return Err(e),
        }
    }
    if !fits.is_empty() {
        return Err(parse_error(
            fits[0],
            "a FIT file cannot be combined with other files: give it alone to read_ride",
        ));
    }
    if tables.is_empty() {
        return Err(parse_error(
            label,
            format!(
                "none of the {} files holds ride data: {UNKNOWN_FORMAT}",
                files.len()
            ),
        ));
    }
    merged_ride(tables, warnings, label, rows_seen)
}

/// The tables of one export merged onto one timeline and checked sample by sample.
fn merged_ride(
    mut tables: Vec<ParsedTable>,
    mut warnings: Warnings,
    label: &str,
    rows_seen: u64,
) -> Result<Ride> {
    let format = if tables.iter().any(|t| t.flavour == Flavour::SensorLogger) {
        "sensor_logger"
    } else if tables.iter().any(|t| t.flavour == Flavour::Phyphox) {
        "phyphox"
    } else {
        "csv"
    };
    let imu_rows: u64 = tables
        .iter()
        .filter(|t| !t.accelerations.is_empty() || t.gyroscope_dps.is_some())
        .map(|t| t.time_s.len() as u64)
        .sum();
    if imu_rows == 0 {
        return Err(parse_error(
            label,
            "no valid IMU data rows: expected one row per sample after the header".to_string()
                + &warnings.summary(),
        ));
    }
    let streams = merge::streams_from_tables(&mut tables, &mut warnings)?;
    let (merged, lines, imu_source, speed_source) = merge::merge(streams, &mut warnings, label)?;
    let mut checker = SampleChecker::new(&imu_source);
    let mut samples = Vec::with_capacity(merged.len());
    for (mut sample, line) in merged.into_iter().zip(lines) {
        if checker.check(&mut sample, line, &mut warnings) {
            samples.push(sample);
        }
    }
    checker.finish(&mut warnings);
    finish_ride(
        samples,
        warnings,
        format,
        &imu_source,
        speed_source,
        rows_seen,
    )
}

/// The `platform` cell of a Sensor Logger Metadata.csv, lowercase.
fn sensor_logger_platform(bytes: &[u8]) -> Option<String> {
    let text = std::str::from_utf8(bytes).ok()?;
    let mut lines = text.lines();
    let header = split_cells(lines.next()?, b',');
    let index = header
        .iter()
        .position(|h| h.trim().trim_matches('"').eq_ignore_ascii_case("platform"))?;
    let row = split_cells(lines.next()?, b',');
    Some(row.get(index)?.trim().trim_matches('"').to_lowercase())
}

/// Errors from files in an export that are not data tables (a metadata file without a header).
fn is_unusable_metadata(error: &Error) -> bool {
    matches!(error, Error::Parse { message, .. } if message.starts_with("no header row"))
}
