//! Step 4 of reading a table: every column in canonical units. A stated unit is applied; a
//! missing one is inferred from the data and the inference said in a warning. (The
//! accelerometer's unit is settled later, with gravity, in [`super::merge`].)

use super::table::{
    infer_time_factor, median, quantile, AccelerationColumns, Flavour, Header, Layout, ParsedTable,
};
use super::table_rows::Rows;
use crate::error::Warnings;

/// The table in canonical units.
pub(crate) fn to_table(
    mut rows: Rows,
    header: &Header,
    layout: &Layout,
    flavour: Flavour,
    source: &str,
    warnings: &mut Warnings,
) -> ParsedTable {
    let has_imu = !rows.accelerations.is_empty() || layout.has_gyroscope();
    let time_factor = time_factor(&rows.times, header, layout, has_imu, source, warnings);
    for t in &mut rows.times {
        *t *= time_factor;
    }
    let epoch = rows.times.first().is_some_and(|t| *t > 1e8);
    let gyroscope_dps = layout.has_gyroscope().then(|| {
        let factor = gyroscope_factor(&rows.gyroscope, layout, source, warnings);
        rows.gyroscope
            .iter()
            .map(|v| v.map(|c| c * factor))
            .collect()
    });
    let speed_mps = layout.speed.map(|(_, src, unit)| {
        let factor = unit.map_or_else(|| speed_factor(&rows.speed, source, warnings), |u| u.factor);
        (src, scaled(&rows.speed, factor))
    });
    let pressure_pa = layout.pressure.map(|(_, unit)| {
        let factor = unit.map_or_else(
            || pressure_factor(&rows.pressure, source, warnings),
            |u| u.factor,
        );
        scaled(&rows.pressure, factor)
    });
    ParsedTable {
        source: source.to_string(),
        flavour,
        time_s: rows.times,
        epoch,
        lines: rows.lines,
        accelerations: layout
            .accelerations
            .iter()
            .zip(rows.accelerations)
            .map(|((kind, unit, _), values)| AccelerationColumns {
                kind: *kind,
                unit: *unit,
                values,
            })
            .collect(),
        gyroscope_dps,
        speed_mps,
        cadence_rpm: layout.cadence.map(|_| rows.cadence),
        pressure_pa,
    }
}

fn scaled(values: &[Option<f64>], factor: f64) -> Vec<Option<f64>> {
    values.iter().map(|v| v.map(|x| x * factor)).collect()
}

fn time_factor(
    times: &[f64],
    header: &Header,
    layout: &Layout,
    has_imu: bool,
    source: &str,
    warnings: &mut Warnings,
) -> f64 {
    let Some((index, meaning)) = &layout.time else {
        return 1.0;
    };
    if let Some(unit) = meaning.unit {
        return unit.factor;
    }
    let (factor, why) = infer_time_factor(times, has_imu);
    if !times.is_empty() {
        let name = &header.names[*index];
        warnings.note(
            "time_unit_inferred",
            format!("time column {name:?} states no unit: {why}"),
            source,
        );
    }
    factor
}

fn gyroscope_factor(
    values: &[[f64; 3]],
    layout: &Layout,
    source: &str,
    warnings: &mut Warnings,
) -> f64 {
    if let Some(unit) = layout.gyroscope.0 {
        return unit.factor;
    }
    let magnitudes: Vec<f64> = values
        .iter()
        .map(|v| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt())
        .collect();
    let p99 = quantile(magnitudes, 0.99).unwrap_or(0.0);
    let rad = p99 < 10.0;
    if !values.is_empty() {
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

fn speed_factor(values: &[Option<f64>], source: &str, warnings: &mut Warnings) -> f64 {
    let max = values.iter().flatten().fold(0.0f64, |m, v| m.max(*v));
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
}

fn pressure_factor(values: &[Option<f64>], source: &str, warnings: &mut Warnings) -> f64 {
    let m = median(values.iter().flatten().copied().collect()).unwrap_or(0.0);
    let (factor, name) = if (150.0..1200.0).contains(&m) {
        (100.0, "hPa")
    } else if (15.0..120.0).contains(&m) {
        (1000.0, "kPa")
    } else {
        (1.0, "Pa")
    };
    warnings.note(
        "pressure_unit_inferred",
        format!("the pressure column states no unit: its median {m} was read as {name}"),
        source,
    );
    factor
}
