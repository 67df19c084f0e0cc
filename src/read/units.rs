//! Column names and units of other people's CSV files: which quantity a header names, in which
//! unit, and the conversion to the canonical unit. Also the guesses made when no unit is stated.

use crate::STANDARD_GRAVITY_MPS2;

/// What an accelerometer column holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum AccelerationKind {
    /// Specific force including gravity (what an accelerometer measures).
    Total,
    /// Without gravity ("linear" or "user" acceleration).
    Linear,
    /// The gravity component alone.
    Gravity,
    /// Not said; decided from the data (median magnitude ≈ g or ≈ 0).
    Unknown,
}

/// Where a ride's speed comes from (serialised as `"wheel"`, `"gps"`, `"none"`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SpeedSource {
    /// A wheel sensor (reed switch, hall sensor, CSC), or a speed column without a GPS name.
    Wheel,
    /// A GPS (or a phone's location) speed: slower and later than a wheel sensor.
    Gps,
    /// The ride has no speed.
    None,
}

/// The quantity a column holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Quantity {
    /// Time; `true` when the name says it is elapsed time (`seconds_elapsed`).
    Time {
        elapsed: bool,
    },
    Acceleration {
        kind: AccelerationKind,
        axis: usize,
    },
    AngularRate {
        axis: usize,
    },
    Speed(SpeedSource),
    Cadence,
    Pressure,
}

/// A unit, as a factor to the canonical unit of its quantity (s, m/s², °/s, m/s, rpm, Pa).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Unit {
    pub factor: f64,
    pub name: &'static str,
}

/// A recognised column.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct ColumnMeaning {
    pub quantity: Quantity,
    /// The unit the header states, if any.
    pub unit: Option<Unit>,
}

/// Which kind of stream a file holds, from its name (Sensor Logger and phyphox name files by
/// sensor, and use bare `x,y,z` columns).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum FileContext {
    Accelerometer,
    TotalAcceleration,
    LinearAcceleration,
    Gravity,
    Gyroscope,
    Barometer,
    Location,
    Other,
}

/// The context a file name implies.
pub(crate) fn file_context(name: &str) -> FileContext {
    let base = name.rsplit(['/', '\\']).next().unwrap_or(name);
    let stem: String = base
        .rsplit_once('.')
        .map_or(base, |(s, _)| s)
        .chars()
        .filter(|c| c.is_alphanumeric())
        .collect::<String>()
        .to_lowercase();
    if stem.contains("uncalibrated") {
        FileContext::Other
    } else if stem.contains("totalacceleration") || stem.contains("accelerationwithg") {
        FileContext::TotalAcceleration
    } else if stem.contains("linear") || stem.contains("useracceleration") {
        FileContext::LinearAcceleration
    } else if stem.contains("gravity") {
        FileContext::Gravity
    } else if stem.contains("accelerometer") || stem.contains("acceleration") {
        FileContext::Accelerometer
    } else if stem.contains("gyroscope") || stem.contains("gyro") || stem.contains("rotationrate") {
        FileContext::Gyroscope
    } else if stem.contains("barometer") || stem.contains("pressure") {
        FileContext::Barometer
    } else if stem.contains("location") || stem.contains("gps") {
        FileContext::Location
    } else {
        FileContext::Other
    }
}

/// Lowercase, without spaces, superscripts spelled as digits.
fn normalise_unit(text: &str) -> String {
    text.trim()
        .to_lowercase()
        .replace('²', "2")
        .replace(['µ', 'μ'], "u")
        .replace(['^', ' ', '*', '·'], "")
}

fn time_unit(u: &str) -> Option<Unit> {
    Some(match u {
        "s" | "sec" | "secs" | "second" | "seconds" => Unit {
            factor: 1.0,
            name: "s",
        },
        "ms" | "msec" | "millis" | "milliseconds" => Unit {
            factor: 1e-3,
            name: "ms",
        },
        "us" | "usec" | "micros" | "microseconds" => Unit {
            factor: 1e-6,
            name: "µs",
        },
        "ns" | "nsec" | "nanos" | "nanoseconds" => Unit {
            factor: 1e-9,
            name: "ns",
        },
        _ => return None,
    })
}

fn acceleration_unit(u: &str) -> Option<Unit> {
    Some(match u {
        "g" | "gn" | "g0" => Unit {
            factor: STANDARD_GRAVITY_MPS2,
            name: "g",
        },
        "mg" => Unit {
            factor: STANDARD_GRAVITY_MPS2 / 1000.0,
            name: "mg",
        },
        "m/s2" | "mps2" | "ms2" | "ms-2" | "m/s/s" | "m/ss" => Unit {
            factor: 1.0,
            name: "m/s²",
        },
        _ => return None,
    })
}

fn angular_rate_unit(u: &str) -> Option<Unit> {
    Some(match u {
        "rad/s" | "rads" | "radps" | "rads-1" | "rad" => Unit {
            factor: 180.0 / std::f64::consts::PI,
            name: "rad/s",
        },
        "deg/s" | "°/s" | "dps" | "degs" | "degps" | "degs-1" | "deg" | "°" => Unit {
            factor: 1.0,
            name: "°/s",
        },
        _ => return None,
    })
}

fn speed_unit(u: &str) -> Option<Unit> {
    Some(match u {
        "m/s" | "mps" | "ms" | "ms-1" => Unit {
            factor: 1.0,
            name: "m/s",
        },
        "km/h" | "kmh" | "kph" | "kmph" => Unit {
            factor: 1.0 / 3.6,
            name: "km/h",
        },
        "mph" | "mi/h" => Unit {
            factor: 0.447_04,
            name: "mph",
        },
        _ => return None,
    })
}

fn cadence_unit(u: &str) -> Option<Unit> {
    Some(match u {
        "rpm" | "1/min" | "/min" | "min-1" => Unit {
            factor: 1.0,
            name: "rpm",
        },
        _ => return None,
    })
}

fn pressure_unit(u: &str) -> Option<Unit> {
    Some(match u {
        "pa" => Unit {
            factor: 1.0,
            name: "Pa",
        },
        "hpa" | "mbar" | "mb" => Unit {
            factor: 100.0,
            name: "hPa",
        },
        "kpa" => Unit {
            factor: 1000.0,
            name: "kPa",
        },
        "bar" => Unit {
            factor: 100_000.0,
            name: "bar",
        },
        _ => return None,
    })
}

/// Parses a unit text for a quantity.
pub(crate) fn unit_for(quantity: Quantity, text: &str) -> Option<Unit> {
    let u = normalise_unit(text);
    match quantity {
        Quantity::Time { .. } => time_unit(&u),
        Quantity::Acceleration { .. } => acceleration_unit(&u),
        Quantity::AngularRate { .. } => angular_rate_unit(&u),
        Quantity::Speed(_) => speed_unit(&u),
        Quantity::Cadence => cadence_unit(&u),
        Quantity::Pressure => pressure_unit(&u),
    }
}

/// The units accepted for a quantity, for error messages.
pub(crate) fn accepted_units(quantity: Quantity) -> &'static str {
    match quantity {
        Quantity::Time { .. } => "s, ms, us/µs, ns",
        Quantity::Acceleration { .. } => "g, mg, m/s^2",
        Quantity::AngularRate { .. } => "rad/s, deg/s",
        Quantity::Speed(_) => "m/s, km/h, mph",
        Quantity::Cadence => "rpm",
        Quantity::Pressure => "Pa, hPa/mbar, kPa",
    }
}

fn axis_of(c: char) -> Option<usize> {
    match c {
        'x' => Some(0),
        'y' => Some(1),
        'z' => Some(2),
        _ => None,
    }
}

/// Recognises a squashed (lowercase alphanumeric) name without its unit.
fn quantity_of_stem(stem: &str, context: FileContext) -> Option<Quantity> {
    match stem {
        "t" | "time" | "timestamp" | "ts" | "timestamps" => {
            return Some(Quantity::Time { elapsed: false })
        }
        "secondselapsed" | "elapsed" | "elapsedtime" | "timeelapsed" => {
            return Some(Quantity::Time { elapsed: true })
        }
        "speed" | "velocity" | "v" | "wheelspeed" => {
            return Some(Quantity::Speed(if context == FileContext::Location {
                SpeedSource::Gps
            } else {
                SpeedSource::Wheel
            }))
        }
        "gpsspeed" | "groundspeed" | "speedgps" | "gpsvelocity" => {
            return Some(Quantity::Speed(SpeedSource::Gps))
        }
        "cadence" | "rpm" | "cad" | "crankcadence" | "crank" => return Some(Quantity::Cadence),
        "pressure" | "baro" | "barometer" | "p" | "press" | "airpressure"
        | "barometricpressure" | "baropressure" => return Some(Quantity::Pressure),
        _ => {}
    }
    let mut chars = stem.chars();
    let last = chars.next_back()?;
    let axis = axis_of(last)?;
    let prefix = chars.as_str();
    let context_kind = match context {
        FileContext::TotalAcceleration => Some(AccelerationKind::Total),
        FileContext::LinearAcceleration => Some(AccelerationKind::Linear),
        FileContext::Gravity => Some(AccelerationKind::Gravity),
        FileContext::Accelerometer => Some(AccelerationKind::Unknown),
        _ => None,
    };
    let acceleration = |kind| Some(Quantity::Acceleration { kind, axis });
    match prefix {
        "" => match context {
            FileContext::Gyroscope => Some(Quantity::AngularRate { axis }),
            _ => context_kind.and_then(acceleration),
        },
        "a" | "acc" | "accel" | "accelerometer" | "acceleration" | "accl" => {
            acceleration(context_kind.unwrap_or(AccelerationKind::Unknown))
        }
        "accelerationwithg" | "totalacceleration" | "acctotal" | "totalacc" => {
            acceleration(AccelerationKind::Total)
        }
        "linearacceleration" | "linearacc" | "useracceleration" | "useracc" | "linacc" => {
            acceleration(AccelerationKind::Linear)
        }
        "gravity" | "grav" => acceleration(AccelerationKind::Gravity),
        "g" | "gyr" | "gyro" | "gyroscope" | "rotationrate" | "angularvelocity" | "w" | "omega"
        | "rot" => Some(Quantity::AngularRate { axis }),
        _ => None,
    }
}

fn squash(text: &str) -> String {
    text.chars()
        .filter(|c| c.is_alphanumeric())
        .collect::<String>()
        .to_lowercase()
}

/// A recognised column, or `Err((quantity, unit text))` when the name is recognised but its
/// stated unit is not, or `Ok(None)` when the column is not one veloframe uses.
pub(crate) fn recognise(
    header: &str,
    context: FileContext,
) -> Result<Option<ColumnMeaning>, (Quantity, String)> {
    let header = header.trim();
    // A unit in brackets: "Acceleration x (m/s^2)", "gyro_x [rad/s]".
    for (open, close) in [('(', ')'), ('[', ']')] {
        if let (Some(start), Some(end)) = (header.rfind(open), header.rfind(close)) {
            if start < end {
                let unit_text = &header[start + 1..end];
                let name = format!("{}{}", &header[..start], &header[end + 1..]);
                let Some(quantity) = quantity_of_stem(&squash(&name), context) else {
                    return Ok(None);
                };
                return match unit_for(quantity, unit_text) {
                    Some(unit) => Ok(Some(ColumnMeaning {
                        quantity,
                        unit: Some(unit),
                    })),
                    None => Err((quantity, unit_text.to_string())),
                };
            }
        }
    }
    // A unit as the last word(s): "acc_x_mps2", "time_ms", "speed km/h", "ax_g", "gx_rad_s",
    // "timestamp_s". Tried before the bare name so that a stated unit is never lost.
    if let Some(meaning) = with_unit_suffix(header, context) {
        return Ok(Some(meaning));
    }
    let squashed = squash(header);
    if let Some(quantity) = quantity_of_stem(&squashed, context) {
        let unit = match quantity {
            Quantity::Time { elapsed: true } => time_unit("s"),
            Quantity::Cadence => cadence_unit("rpm"),
            _ => None,
        };
        return Ok(Some(ColumnMeaning { quantity, unit }));
    }
    Ok(None)
}

/// A name whose last word or words are a unit: split at each `_`, space or `-` from the right,
/// the unit's own separators read as `/` (`rad_s` = rad/s, `m_s2` = m/s²).
fn with_unit_suffix(header: &str, context: FileContext) -> Option<ColumnMeaning> {
    let lower = header.to_lowercase();
    let separators = lower
        .char_indices()
        .rev()
        .filter(|(_, c)| matches!(c, '_' | ' ' | '-'))
        .map(|(i, _)| i);
    for split in separators {
        let (name, unit_text) = (&lower[..split], &lower[split + 1..]);
        let Some(quantity) = quantity_of_stem(&squash(name), context) else {
            continue;
        };
        let unit = unit_for(quantity, unit_text)
            .or_else(|| unit_for(quantity, &unit_text.replace(['_', ' ', '-'], "/")));
        if let Some(unit) = unit {
            return Some(ColumnMeaning {
                quantity,
                unit: Some(unit),
            });
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    fn q(header: &str) -> Option<(Quantity, Option<&'static str>)> {
        recognise(header, FileContext::Other)
            .unwrap()
            .map(|m| (m.quantity, m.unit.map(|u| u.name)))
    }

    #[test]
    fn usual_spellings_are_recognised_with_their_units() {
        use AccelerationKind::*;
        let acc = |axis, kind| Quantity::Acceleration { kind, axis };
        assert_eq!(q("ax"), Some((acc(0, Unknown), None)));
        assert_eq!(q("acc_y"), Some((acc(1, Unknown), None)));
        assert_eq!(q("accZ"), Some((acc(2, Unknown), None)));
        assert_eq!(q("accelerometer_x"), Some((acc(0, Unknown), None)));
        assert_eq!(
            q("Acceleration x (m/s^2)"),
            Some((acc(0, Unknown), Some("m/s²")))
        );
        assert_eq!(q("acc_x_mps2"), Some((acc(0, Unknown), Some("m/s²"))));
        assert_eq!(q("ax_g"), Some((acc(0, Unknown), Some("g"))));
        assert_eq!(
            q("Linear Acceleration z (m/s^2)"),
            Some((acc(2, Linear), Some("m/s²")))
        );
        let gyro = |axis| Quantity::AngularRate { axis };
        assert_eq!(q("gx"), Some((gyro(0), None)));
        assert_eq!(q("gyroY"), Some((gyro(1), None)));
        assert_eq!(q("Gyroscope z (rad/s)"), Some((gyro(2), Some("rad/s"))));
        assert_eq!(q("gyro_x_dps"), Some((gyro(0), Some("°/s"))));
        assert_eq!(q("gyro_x [deg/s]"), Some((gyro(0), Some("°/s"))));
        assert_eq!(q("gx_rad_s"), Some((gyro(0), Some("rad/s"))));
        assert_eq!(q("gyro_y_rad_s"), Some((gyro(1), Some("rad/s"))));
        assert_eq!(q("gyro_z_deg_s"), Some((gyro(2), Some("°/s"))));
        assert_eq!(q("acc_x_m_s2"), Some((acc(0, Unknown), Some("m/s²"))));
        let time = Quantity::Time { elapsed: false };
        assert_eq!(q("t"), Some((time, None)));
        assert_eq!(q("timestamp_ms"), Some((time, Some("ms"))));
        assert_eq!(q("timestamp_s"), Some((time, Some("s"))));
        assert_eq!(q("timestamp"), Some((time, None)));
        assert_eq!(q("Time (s)"), Some((time, Some("s"))));
        assert_eq!(q("time_us"), Some((time, Some("µs"))));
        assert_eq!(q("time (µs)"), Some((time, Some("µs"))));
        assert_eq!(
            q("seconds_elapsed"),
            Some((Quantity::Time { elapsed: true }, Some("s")))
        );
        let wheel = Quantity::Speed(SpeedSource::Wheel);
        assert_eq!(q("speed"), Some((wheel, None)));
        assert_eq!(q("velocity_kmh"), Some((wheel, Some("km/h"))));
        assert_eq!(q("speed (mph)"), Some((wheel, Some("mph"))));
        assert_eq!(q("rpm"), Some((Quantity::Cadence, Some("rpm"))));
        assert_eq!(q("baro_hPa"), Some((Quantity::Pressure, Some("hPa"))));
        assert_eq!(
            q("pressure (mbar)"),
            Some((Quantity::Pressure, Some("hPa")))
        );
        assert_eq!(q("p_kpa"), Some((Quantity::Pressure, Some("kPa"))));
        assert_eq!(q("latitude"), None);
        assert_eq!(q("Absolute acceleration (m/s^2)"), None);
    }

    #[test]
    fn bare_axes_take_their_meaning_from_the_file_name() {
        let m = recognise("x", file_context("Gyroscope.csv"))
            .unwrap()
            .unwrap();
        assert_eq!(m.quantity, Quantity::AngularRate { axis: 0 });
        let m = recognise("z", file_context("export/TotalAcceleration.csv"))
            .unwrap()
            .unwrap();
        assert_eq!(
            m.quantity,
            Quantity::Acceleration {
                kind: AccelerationKind::Total,
                axis: 2
            }
        );
        let m = recognise("speed", file_context("Location.csv"))
            .unwrap()
            .unwrap();
        assert_eq!(m.quantity, Quantity::Speed(SpeedSource::Gps));
        assert_eq!(recognise("x", FileContext::Other).unwrap(), None);
    }

    #[test]
    fn an_unknown_stated_unit_is_an_error_naming_it() {
        assert_eq!(
            recognise("Acceleration x (ft/s^2)", FileContext::Other),
            Err((
                Quantity::Acceleration {
                    kind: AccelerationKind::Unknown,
                    axis: 0
                },
                "ft/s^2".to_string()
            ))
        );
    }

    #[test]
    fn conversion_factors_are_exact_definitions() {
        let f = |q, u| unit_for(q, u).unwrap().factor;
        let speed = Quantity::Speed(SpeedSource::Wheel);
        assert_eq!(f(speed, "km/h"), 1.0 / 3.6);
        assert_eq!(f(speed, "mph"), 0.44704);
        assert_eq!(f(Quantity::Pressure, "hPa"), 100.0);
        assert_eq!(
            f(
                Quantity::Acceleration {
                    kind: AccelerationKind::Total,
                    axis: 0
                },
                "g"
            ),
            9.80665
        );
        assert!(
            (f(Quantity::AngularRate { axis: 0 }, "rad/s") - 57.295_779_513_082_32).abs() < 1e-12
        );
    }
}
