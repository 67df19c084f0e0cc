//! Step 2 of reading a table: which column holds which quantity ([`Layout`]), duplicates
//! reported, program-specific units filled in, missing axes and a missing time column refused.

use super::table::{Flavour, Header, Layout};
use super::units::{
    accepted_units, recognise, unit_for, AccelerationKind, ColumnMeaning, FileContext, Quantity,
    SpeedSource,
};
use crate::error::{location, Warnings};
use crate::{Error, Result};

/// The layout of a header; `Ok(None)` when no column is one veloframe uses.
pub(crate) fn layout_of(
    header: &Header,
    context: FileContext,
    flavour: Flavour,
    source: &str,
    warnings: &mut Warnings,
) -> Result<Option<Layout>> {
    let mut layout = place_columns(header, context, source, warnings)?;
    fill_known_units(&mut layout, flavour, &header.names);
    check_axes(&layout, header, source)?;
    let has_data_columns = !layout.accelerations.is_empty()
        || layout.has_gyroscope()
        || layout.speed.is_some()
        || layout.cadence.is_some()
        || layout.pressure.is_some();
    if !has_data_columns {
        return Ok(None);
    }
    if layout.time.is_none() {
        return Err(Error::Parse {
            location: location(source, Some(header.line_number), None, Some(header.text)),
            message: "no time column: expected one named like time_s, t, time, timestamp, \"Time (s)\" or seconds_elapsed".into(),
        });
    }
    let ignored: Vec<&str> = header
        .names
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
    Ok(Some(layout))
}

/// Each recognised column in its place; a second column for a quantity is reported and unused.
fn place_columns(
    header: &Header,
    context: FileContext,
    source: &str,
    warnings: &mut Warnings,
) -> Result<Layout> {
    let mut layout = Layout {
        used: vec![false; header.names.len()],
        ..Layout::default()
    };
    for (index, name) in header.names.iter().enumerate() {
        let meaning = match recognise(name, context) {
            Ok(Some(m)) => m,
            Ok(None) => continue,
            Err((quantity, unit_text)) => {
                let expected = accepted_units(quantity);
                return Err(Error::Parse {
                    location: location(
                        source,
                        Some(header.line_number),
                        Some(name),
                        Some(&unit_text),
                    ),
                    message: format!(
                        "unit {unit_text:?} not understood: expected one of {expected}"
                    ),
                });
            }
        };
        if place(&mut layout, index, &meaning) {
            layout.used[index] = true;
        } else {
            warnings.add(
                "duplicate_column",
                || "columns ignored: another column already gives this quantity (the first one is used)".into(),
                location(source, Some(header.line_number), Some(name), None),
            );
        }
    }
    // Elapsed time found after another time column replaced it: the earlier one is unused.
    if let Some((t, _)) = &layout.time {
        for (index, name) in header.names.iter().enumerate() {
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
    Ok(layout)
}

/// Puts column `index` in its place; `false` when the quantity already has a column.
fn place(layout: &mut Layout, index: usize, meaning: &ColumnMeaning) -> bool {
    match meaning.quantity {
        Quantity::Time { elapsed } => match &layout.time {
            None => layout.time = Some((index, meaning.clone())),
            Some((_, old)) => {
                let old_elapsed = old.quantity == (Quantity::Time { elapsed: true });
                if elapsed && !old_elapsed {
                    layout.time = Some((index, meaning.clone()));
                } else {
                    return false;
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
                return false;
            }
            entry.2[axis] = Some(index);
            entry.1 = entry.1.or(meaning.unit);
        }
        Quantity::AngularRate { axis } => {
            if layout.gyroscope.1[axis].is_some() {
                return false;
            }
            layout.gyroscope.1[axis] = Some(index);
            layout.gyroscope.0 = layout.gyroscope.0.or(meaning.unit);
        }
        Quantity::Speed(src) => {
            if layout.speed.is_some() {
                return false;
            }
            layout.speed = Some((index, src, meaning.unit));
        }
        Quantity::Cadence => {
            if layout.cadence.is_some() {
                return false;
            }
            layout.cadence = Some(index);
        }
        Quantity::Pressure => {
            if layout.pressure.is_some() {
                return false;
            }
            layout.pressure = Some((index, meaning.unit));
        }
    }
    true
}

/// Units a program documents but does not write into its headers, and GPS speed.
fn fill_known_units(layout: &mut Layout, flavour: Flavour, names: &[String]) {
    // Sensor Logger documents its units (its UNITS.md): gyroscope rad/s, pressure hPa, speed
    // m/s on both platforms; the accelerometer's unit is still checked from the data (iOS's
    // uncalibrated stream is in g).
    if flavour == Flavour::SensorLogger {
        if layout.gyroscope.0.is_none() {
            layout.gyroscope.0 = unit_for(Quantity::AngularRate { axis: 0 }, "rad/s");
        }
        if let Some((_, _, u @ None)) = &mut layout.speed {
            *u = unit_for(Quantity::Speed(SpeedSource::Gps), "m/s");
        }
        if let Some((_, u @ None)) = &mut layout.pressure {
            *u = unit_for(Quantity::Pressure, "hPa");
        }
    }
    // The speed column of a file that also has latitude/longitude is GPS speed.
    if let Some((_, src, _)) = &mut layout.speed {
        if names.iter().any(|h| h.to_lowercase().starts_with("lat")) {
            *src = SpeedSource::Gps;
        }
    }
}

/// Every 3-axis quantity has all three axes, or none.
fn check_axes(layout: &Layout, header: &Header, source: &str) -> Result<()> {
    for (kind, _, axes) in &layout.accelerations {
        if let Some(missing) = axes.iter().position(|a| a.is_none()) {
            let present = axes
                .iter()
                .flatten()
                .map(|&i| header.names[i].as_str())
                .collect::<Vec<_>>();
            return Err(Error::Parse {
                location: location(
                    source,
                    Some(header.line_number),
                    Some(&present.join(",")),
                    None,
                ),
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
            location: location(source, Some(header.line_number), None, Some(header.text)),
            message: format!(
                "the gyroscope has no {} axis column: expected x, y and z",
                ["x", "y", "z"][missing]
            ),
        });
    }
    Ok(())
}
