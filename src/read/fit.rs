//! FIT files from bike computers (Garmin/ANT FIT protocol), decoded directly from bytes.
//!
//! Read: `record` (20: speed, cadence, altitude), `accelerometer_data` (165) and
//! `gyroscope_data` (164) with their per-sample time offsets, `three_d_sensor_calibration` (167,
//! applied to raw counts when no calibrated values are present), `barometer_data` (209) and
//! `device_info` (23, to tell a wheel-speed sensor from GPS speed). Compressed-timestamp headers
//! and developer fields are handled; everything else is skipped. A small hand-written decoder
//! rather than a crate: it needs none of a full profile, and applying the 3-axis calibration is
//! left to the application by the FIT SDK anyway.

use super::check::SampleChecker;
use super::merge::{self, Events, Series3, Streams};
use super::ride::{finish_ride, parse_error, Ride};
use super::units::SpeedSource;
use crate::atmosphere::pressure_from_altitude_pa;
use crate::error::{location, Warnings};
use crate::{Error, Result, STANDARD_GRAVITY_MPS2};

const RECORD: u16 = 20;
const DEVICE_INFO: u16 = 23;
const GYROSCOPE_DATA: u16 = 164;
const ACCELEROMETER_DATA: u16 = 165;
const THREE_D_SENSOR_CALIBRATION: u16 = 167;
const BAROMETER_DATA: u16 = 209;

/// FIT timestamps count seconds from 1989-12-31T00:00:00Z.
const FIT_EPOCH_UNIX_S: f64 = 631_065_600.0;

/// Whether bytes start with a FIT file header.
pub(crate) fn looks_like_fit(bytes: &[u8]) -> bool {
    bytes.len() >= 12 && (bytes[0] == 12 || bytes[0] == 14) && &bytes[8..12] == b".FIT"
}

/// The FIT CRC-16 (as in the FIT SDK).
pub(crate) fn fit_crc(bytes: &[u8]) -> u16 {
    const TABLE: [u16; 16] = [
        0x0000, 0xCC01, 0xD801, 0x1400, 0xF001, 0x3C00, 0x2800, 0xE401, 0xA001, 0x6C00, 0x7800,
        0xB401, 0x5000, 0x9C01, 0x8801, 0x4400,
    ];
    let mut crc = 0u16;
    for &byte in bytes {
        let mut tmp = TABLE[(crc & 0xF) as usize];
        crc = (crc >> 4) & 0x0FFF;
        crc = crc ^ tmp ^ TABLE[(byte & 0xF) as usize];
        tmp = TABLE[(crc & 0xF) as usize];
        crc = (crc >> 4) & 0x0FFF;
        crc = crc ^ tmp ^ TABLE[((byte >> 4) & 0xF) as usize];
    }
    crc
}

#[derive(Debug, Clone, Copy)]
struct FieldDefinition {
    number: u8,
    size: u8,
    base_type: u8,
}

#[derive(Debug, Clone)]
struct Definition {
    global: u16,
    big_endian: bool,
    fields: Vec<FieldDefinition>,
    developer_bytes: usize,
}

/// A decoded field: its elements, `None` for the type's "invalid" value.
type Values = Vec<Option<f64>>;

/// Decodes one field's bytes by base type.
fn decode_field(bytes: &[u8], base_type: u8, big_endian: bool) -> Values {
    let (width, signed, float, zero_invalid) = match base_type & 0x1F {
        0x00 | 0x02 | 0x0D => (1, false, false, false),
        0x01 => (1, true, false, false),
        0x0A => (1, false, false, true),
        0x03 => (2, true, false, false),
        0x04 => (2, false, false, false),
        0x0B => (2, false, false, true),
        0x05 => (4, true, false, false),
        0x06 => (4, false, false, false),
        0x0C => (4, false, false, true),
        0x08 => (4, false, true, false),
        0x09 => (8, false, true, false),
        0x0E => (8, true, false, false),
        0x0F => (8, false, false, false),
        0x10 => (8, false, false, true),
        _ => return Vec::new(), // strings and unknown types are not needed
    };
    bytes
        .chunks_exact(width)
        .map(|chunk| {
            let mut raw = [0u8; 8];
            if big_endian {
                for (i, b) in chunk.iter().rev().enumerate() {
                    raw[i] = *b;
                }
            } else {
                raw[..width].copy_from_slice(chunk);
            }
            let unsigned = u64::from_le_bytes(raw);
            let all_ones = if width == 8 {
                u64::MAX
            } else {
                (1u64 << (8 * width)) - 1
            };
            if float {
                let v = if width == 4 {
                    f32::from_bits(unsigned as u32) as f64
                } else {
                    f64::from_bits(unsigned)
                };
                return (unsigned != all_ones && v.is_finite()).then_some(v);
            }
            if signed {
                let shift = 64 - 8 * width as u32;
                let value = ((unsigned << shift) as i64) >> shift;
                let invalid = (all_ones >> 1) as i64;
                (value != invalid).then_some(value as f64)
            } else if zero_invalid {
                (unsigned != 0).then_some(unsigned as f64)
            } else {
                (unsigned != all_ones).then_some(unsigned as f64)
            }
        })
        .collect()
}

/// One data message: field number → elements.
struct Message<'a> {
    fields: Vec<(u8, Values)>,
    _marker: std::marker::PhantomData<&'a ()>,
}

impl Message<'_> {
    fn get(&self, number: u8) -> Option<&Values> {
        self.fields
            .iter()
            .find(|(n, _)| *n == number)
            .map(|(_, v)| v)
    }
    fn scalar(&self, number: u8) -> Option<f64> {
        self.get(number).and_then(|v| v.first().copied().flatten())
    }
}

/// A three-axis calibration (FIT `three_d_sensor_calibration`).
#[derive(Debug, Clone)]
struct Calibration {
    factor: f64,
    divisor: f64,
    level_shift: f64,
    offset: [f64; 3],
    orientation: [[f64; 3]; 3],
}

impl Calibration {
    fn from_message(m: &Message) -> Option<(u8, Calibration)> {
        let sensor = m.scalar(0)? as u8;
        let factor = m.scalar(1)?;
        let divisor = m.scalar(2).unwrap_or(1.0);
        if divisor == 0.0 {
            return None;
        }
        let level_shift = m.scalar(3).unwrap_or(0.0);
        let offset = m.get(4).map_or([0.0; 3], |v| {
            [0, 1, 2].map(|i| v.get(i).copied().flatten().unwrap_or(0.0))
        });
        let orientation = m
            .get(5)
            .filter(|v| v.len() == 9)
            .map_or([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]], |v| {
                [0, 1, 2].map(|r| [0, 1, 2].map(|c| v[r * 3 + c].unwrap_or(0.0) / 65535.0))
            });
        Some((
            sensor,
            Calibration {
                factor,
                divisor,
                level_shift,
                offset,
                orientation,
            },
        ))
    }

    /// Raw counts → calibrated unit (g for accelerometers, °/s for gyroscopes).
    fn apply(&self, raw: [f64; 3]) -> [f64; 3] {
        let c = [0, 1, 2]
            .map(|i| (raw[i] - self.level_shift - self.offset[i]) * self.factor / self.divisor);
        [0, 1, 2].map(|r| (0..3).map(|k| self.orientation[r][k] * c[k]).sum::<f64>())
    }
}

/// What a FIT file held, before merging.
#[derive(Default)]
struct Decoded {
    accelerometer: Series3,
    gyroscope: Series3,
    speed: Events,
    cadence: Events,
    altitude: Events,
    pressure: Events,
    wheel_sensor: bool,
    raw_without_calibration: u64,
    /// Earliest IMU/record time, seconds after `base`.
    first_timestamp: Option<f64>,
    /// The first timestamp in the file: times are kept relative to it, so that f64 keeps
    /// sub-microsecond resolution.
    base: Option<u32>,
}

/// Per-sample times of a high-rate message: timestamp + timestamp_ms + sample_time_offset[i].
fn sample_times(m: &Message, timestamp: f64, n: usize) -> Vec<f64> {
    let base = timestamp + m.scalar(0).unwrap_or(0.0) / 1000.0;
    let offsets = m.get(1);
    (0..n)
        .map(|i| {
            let offset = offsets
                .and_then(|o| o.get(i).copied().flatten())
                .unwrap_or(0.0);
            base + offset / 1000.0
        })
        .collect()
}

fn triple_arrays(m: &Message, fields: [u8; 3]) -> Option<Vec<[f64; 3]>> {
    let [x, y, z] = fields.map(|f| m.get(f));
    let (x, y, z) = (x?, y?, z?);
    let n = x.len().min(y.len()).min(z.len());
    let mut out = Vec::with_capacity(n);
    for i in 0..n {
        if let (Some(a), Some(b), Some(c)) = (x[i], y[i], z[i]) {
            out.push([a, b, c]);
        } else {
            out.push([f64::NAN; 3]);
        }
    }
    Some(out)
}

/// Reads a FIT file into a ride.
pub(crate) fn read_fit(bytes: &[u8], source: &str) -> Result<Ride> {
    let mut warnings = Warnings::default();
    let decoded = decode(bytes, source, &mut warnings)?;
    let Decoded {
        mut accelerometer,
        mut gyroscope,
        mut speed,
        mut cadence,
        altitude,
        mut pressure,
        wheel_sensor,
        raw_without_calibration,
        first_timestamp,
        base,
    } = decoded;
    if raw_without_calibration > 0 {
        warnings.add_many(
            "fit_uncalibrated",
            || "IMU samples dropped: raw counts without calibrated values and no three_d_sensor_calibration message to convert them".into(),
            raw_without_calibration,
            Some(location(source, None, None, None)),
        );
    }
    if accelerometer.time_s.is_empty() || gyroscope.time_s.is_empty() {
        let missing = match (accelerometer.time_s.is_empty(), gyroscope.time_s.is_empty()) {
            (true, true) => "accelerometer_data (165) and gyroscope_data (164) messages",
            (true, false) => "accelerometer_data (165) messages",
            _ => "gyroscope_data (164) messages",
        };
        return Err(parse_error(
            source,
            format!(
                "the FIT file has no {missing}: veloframe needs the IMU, which most bike computers do not record \
                 (a Garmin Edge with an accelerometer-logging data field, or a phone logger, does)"
            ),
        ));
    }
    // Times relative to the first timestamp in the file (not silently: said in a note).
    let t0 = first_timestamp.unwrap_or(0.0);
    for t in accelerometer
        .time_s
        .iter_mut()
        .chain(gyroscope.time_s.iter_mut())
        .chain(speed.time_s.iter_mut())
        .chain(cadence.time_s.iter_mut())
        .chain(pressure.time_s.iter_mut())
    {
        *t -= t0;
    }
    warnings.note(
        "epoch_time",
        format!(
            "FIT timestamps converted to seconds since the first one ({} s after 1970-01-01)",
            t0 + f64::from(base.unwrap_or(0)) + FIT_EPOCH_UNIX_S
        ),
        source,
    );
    if pressure.time_s.is_empty() && !altitude.time_s.is_empty() {
        // Standard atmosphere (ISA), the crate's one barometric formula.
        pressure.source = source.to_string();
        for (t, h) in altitude.time_s.iter().zip(&altitude.values) {
            pressure.time_s.push(t - t0);
            pressure.values.push(pressure_from_altitude_pa(*h));
        }
        warnings.note(
            "pressure_from_altitude",
            "pressure was derived from the FIT altitude with the standard atmosphere (the file has no barometer_data); \
             its changes are right, its absolute level is not"
                .into(),
            source,
        );
    }
    // The samples' times within a message can repeat an earlier message's; keep order strict.
    sort_series(&mut accelerometer);
    sort_series(&mut gyroscope);
    let streams = Streams {
        accelerometer: Some(accelerometer),
        gyroscope: Some(gyroscope),
        speed: (!speed.time_s.is_empty()).then_some({
            (
                if wheel_sensor {
                    SpeedSource::Wheel
                } else {
                    SpeedSource::Gps
                },
                speed,
            )
        }),
        cadence: (!cadence.time_s.is_empty()).then_some(cadence),
        pressure: (!pressure.time_s.is_empty()).then_some(pressure),
    };
    let (merged, lines, _, speed_source) = merge::merge(streams, &mut warnings, source)?;
    let rows = merged.len() as u64;
    let mut checker = SampleChecker::new(source);
    let mut samples = Vec::with_capacity(merged.len());
    for (mut sample, line) in merged.into_iter().zip(lines) {
        if checker.check(&mut sample, line, &mut warnings) {
            samples.push(sample);
        }
    }
    checker.finish(&mut warnings);
    finish_ride(samples, warnings, "fit", source, speed_source, rows)
}

fn sort_series(series: &mut Series3) {
    if series.time_s.windows(2).all(|w| w[0] <= w[1]) {
        return;
    }
    let mut order: Vec<usize> = (0..series.time_s.len()).collect();
    order.sort_by(|&a, &b| series.time_s[a].total_cmp(&series.time_s[b]));
    series.time_s = order.iter().map(|&i| series.time_s[i]).collect();
    series.values = order.iter().map(|&i| series.values[i]).collect();
    series.lines = order.iter().map(|&i| series.lines[i]).collect();
}

/// Where the data records end, and whether the file is cut short (its CRC checked when not).
fn data_end(bytes: &[u8], source: &str, warnings: &mut Warnings) -> Result<(usize, bool)> {
    let header_size = bytes[0] as usize;
    let data_size = u32::from_le_bytes([bytes[4], bytes[5], bytes[6], bytes[7]]) as usize;
    if bytes.len() < header_size {
        return Err(parse_error(source, "the FIT header is cut short"));
    }
    let at = |offset: usize| location(source, None, Some("byte offset"), Some(&offset.to_string()));
    let end = header_size.saturating_add(data_size);
    if end > bytes.len() {
        warnings.add(
            "fit_truncated",
            || "the FIT file is shorter than its header says (cut off?): read what is there".into(),
            at(bytes.len()),
        );
        return Ok((bytes.len(), true));
    }
    if end + 2 <= bytes.len() {
        let stored = u16::from_le_bytes([bytes[end], bytes[end + 1]]);
        let computed = fit_crc(&bytes[..end]);
        if stored != computed {
            warnings.add(
                "fit_crc_mismatch",
                || "the FIT file's checksum does not match (corrupted?): read anyway, values may be wrong".into(),
                at(end),
            );
        }
    }
    Ok((end, false))
}

/// A definition message's body from `pos` (after the record header): the definition and where
/// the next record starts; `None` when it runs past `end`.
fn read_definition(
    bytes: &[u8],
    mut pos: usize,
    end: usize,
    header: u8,
) -> Option<(Definition, usize)> {
    if pos + 5 > end {
        return None;
    }
    let big_endian = bytes[pos + 1] == 1;
    let global = if big_endian {
        u16::from_be_bytes([bytes[pos + 2], bytes[pos + 3]])
    } else {
        u16::from_le_bytes([bytes[pos + 2], bytes[pos + 3]])
    };
    let count = bytes[pos + 4] as usize;
    pos += 5;
    if pos + 3 * count > end {
        return None;
    }
    let fields = (0..count)
        .map(|i| FieldDefinition {
            number: bytes[pos + 3 * i],
            size: bytes[pos + 3 * i + 1],
            base_type: bytes[pos + 3 * i + 2],
        })
        .collect();
    pos += 3 * count;
    let mut developer_bytes = 0usize;
    if header & 0x20 != 0 {
        if pos >= end {
            return None;
        }
        let dev_count = bytes[pos] as usize;
        pos += 1;
        if pos + 3 * dev_count > end {
            return None;
        }
        developer_bytes = (0..dev_count)
            .map(|i| bytes[pos + 3 * i + 1] as usize)
            .sum();
        pos += 3 * dev_count;
    }
    let definition = Definition {
        global,
        big_endian,
        fields,
        developer_bytes,
    };
    Some((definition, pos))
}

/// A data message's fields from `pos`, and its size in bytes; `None` when it runs past `end`.
fn read_message<'a>(
    bytes: &[u8],
    pos: usize,
    end: usize,
    definition: &Definition,
) -> Option<(Message<'a>, usize)> {
    let size: usize = definition
        .fields
        .iter()
        .map(|f| f.size as usize)
        .sum::<usize>()
        + definition.developer_bytes;
    if pos + size > end {
        return None;
    }
    let mut message = Message {
        fields: Vec::with_capacity(definition.fields.len()),
        _marker: std::marker::PhantomData,
    };
    let mut field_pos = pos;
    for f in &definition.fields {
        let data = &bytes[field_pos..field_pos + f.size as usize];
        field_pos += f.size as usize;
        message.fields.push((
            f.number,
            decode_field(data, f.base_type, definition.big_endian),
        ));
    }
    Some((message, size))
}

/// A message's timestamp: field 253, or a compressed 5-bit offset from the last one.
fn timestamp_of(
    message: &Message,
    compressed_offset: Option<u32>,
    last: &mut Option<u32>,
) -> Option<u32> {
    match compressed_offset {
        Some(offset) => last.map(|previous| {
            let mut t = (previous & !0x1F) | offset;
            if offset < (previous & 0x1F) {
                t = t.wrapping_add(0x20);
            }
            *last = Some(t);
            t
        }),
        None => message.scalar(253).map(|t| {
            let t = t as u32;
            *last = Some(t);
            t
        }),
    }
}

fn decode(bytes: &[u8], source: &str, warnings: &mut Warnings) -> Result<Decoded> {
    let (end, truncated) = data_end(bytes, source, warnings)?;
    let mut definitions: [Option<Definition>; 16] = Default::default();
    let mut calibrations: [Option<Calibration>; 2] = [None, None];
    let mut decoded = Decoded::default();
    decoded.accelerometer.source = source.to_string();
    decoded.gyroscope.source = source.to_string();
    decoded.speed.source = source.to_string();
    decoded.cadence.source = source.to_string();
    decoded.pressure.source = source.to_string();
    let mut last_timestamp: Option<u32> = None;
    let mut pos = bytes[0] as usize;
    let at = |pos: usize| location(source, None, Some("byte offset"), Some(&pos.to_string()));
    // A record cut by the end of a truncated file ends the reading (what came before is kept,
    // the fit_truncated warning says so); inside a complete file it is corruption: an error.
    macro_rules! cut_short {
        ($at:expr) => {{
            if truncated {
                break;
            }
            return Err(Error::Parse {
                location: at($at),
                message:
                    "the FIT record is cut short: expected its fields before the end of the data"
                        .into(),
            });
        }};
    }
    while pos < end {
        let header = bytes[pos];
        let record_start = pos;
        pos += 1;
        let (local, compressed_offset) = if header & 0x80 != 0 {
            ((header >> 5) & 0x03, Some((header & 0x1F) as u32))
        } else {
            (header & 0x0F, None)
        };
        if compressed_offset.is_none() && header & 0x40 != 0 {
            let Some((definition, next)) = read_definition(bytes, pos, end, header) else {
                cut_short!(record_start);
            };
            definitions[local as usize] = Some(definition);
            pos = next;
            continue;
        }
        let Some(definition) = definitions[local as usize].as_ref() else {
            return Err(Error::Parse {
                location: at(record_start),
                message: format!(
                    "FIT data message for local type {local} before its definition: the file is corrupt"
                ),
            });
        };
        let Some((message, size)) = read_message(bytes, pos, end, definition) else {
            cut_short!(record_start);
        };
        pos += size;
        let timestamp = timestamp_of(&message, compressed_offset, &mut last_timestamp).map(|t| {
            let base = *decoded.base.get_or_insert(t);
            (i64::from(t) - i64::from(base)) as f64
        });
        decoded.take(definition.global, &message, timestamp, &mut calibrations);
    }
    Ok(decoded)
}

impl Decoded {
    /// Takes what a data message of global type `global` holds.
    fn take(
        &mut self,
        global: u16,
        message: &Message,
        timestamp: Option<f64>,
        calibrations: &mut [Option<Calibration>; 2],
    ) {
        if let Some(t) = timestamp {
            if matches!(
                global,
                RECORD | ACCELEROMETER_DATA | GYROSCOPE_DATA | BAROMETER_DATA
            ) {
                self.first_timestamp = Some(self.first_timestamp.map_or(t, |f: f64| f.min(t)));
            }
        }
        match (global, timestamp) {
            (RECORD, Some(t)) => self.take_record(message, t),
            (DEVICE_INFO, _) => {
                // ANT+ device types 121 (bike speed and cadence) and 123 (bike speed).
                if matches!(message.scalar(1), Some(t) if t == 121.0 || t == 123.0) {
                    self.wheel_sensor = true;
                }
            }
            (THREE_D_SENSOR_CALIBRATION, _) => {
                if let Some((sensor, calibration)) = Calibration::from_message(message) {
                    if let Some(slot) = calibrations.get_mut(sensor as usize) {
                        *slot = Some(calibration);
                    }
                }
            }
            (ACCELEROMETER_DATA | GYROSCOPE_DATA, Some(t)) => {
                self.take_imu(global == ACCELEROMETER_DATA, message, t, calibrations);
            }
            (BAROMETER_DATA, Some(t)) => {
                let Some(values) = message.get(2) else {
                    return;
                };
                let times = sample_times(message, t, values.len());
                for (time, v) in times.into_iter().zip(values) {
                    if let Some(v) = v {
                        self.pressure.time_s.push(time);
                        self.pressure.values.push(*v);
                    }
                }
            }
            _ => {}
        }
    }

    fn take_record(&mut self, message: &Message, t: f64) {
        let speed = message.scalar(73).or(message.scalar(6)).map(|v| v / 1000.0);
        if let Some(v) = speed {
            self.speed.time_s.push(t);
            self.speed.values.push(v);
        }
        if let Some(c) = message.scalar(4) {
            self.cadence.time_s.push(t);
            self.cadence.values.push(c);
        }
        let altitude = message
            .scalar(78)
            .or(message.scalar(2))
            .map(|v| v / 5.0 - 500.0);
        if let Some(h) = altitude {
            self.altitude.time_s.push(t);
            self.altitude.values.push(h);
        }
    }

    fn take_imu(
        &mut self,
        accelerometer: bool,
        message: &Message,
        t: f64,
        calibrations: &[Option<Calibration>; 2],
    ) {
        let values = match triple_arrays(message, [5, 6, 7]) {
            Some(v) => v,
            None => match (
                triple_arrays(message, [2, 3, 4]),
                &calibrations[usize::from(!accelerometer)],
            ) {
                (Some(raw), Some(cal)) => raw.into_iter().map(|r| cal.apply(r)).collect(),
                (Some(raw), None) => {
                    self.raw_without_calibration += raw.len() as u64;
                    return;
                }
                _ => return,
            },
        };
        let times = sample_times(message, t, values.len());
        let (series, factor) = if accelerometer {
            (&mut self.accelerometer, STANDARD_GRAVITY_MPS2)
        } else {
            (&mut self.gyroscope, 1.0)
        };
        for (time, v) in times.into_iter().zip(values) {
            series.time_s.push(time);
            series.values.push(v.map(|c| c * factor));
            series.lines.push(None);
        }
    }
}
