//! Streams at their own rates onto one timeline: the accelerometer's. The gyroscope (and a
//! gravity stream, when acceleration comes without gravity) is interpolated linearly onto the
//! accelerometer's times; speed, cadence and pressure become "new value" events on the first
//! IMU sample at or after their own time.

use super::table::{median_norm, ParsedTable};
use super::units::{AccelerationKind, SpeedSource};
use crate::error::{location, Warnings};
use crate::{Error, Result, Sample, STANDARD_GRAVITY_MPS2};

/// A 3-axis stream in canonical units, with the line (when known) of each value.
#[derive(Debug, Clone, Default)]
pub(crate) struct Series3 {
    pub source: String,
    pub time_s: Vec<f64>,
    pub lines: Vec<Option<u64>>,
    pub values: Vec<[f64; 3]>,
}

/// Readings of one optional channel at their own times, canonical units.
#[derive(Debug, Clone, Default)]
pub(crate) struct Events {
    pub source: String,
    pub time_s: Vec<f64>,
    pub values: Vec<f64>,
}

impl Events {
    fn from_column(source: &str, time_s: &[f64], values: &[Option<f64>]) -> Self {
        let mut events = Events {
            source: source.to_string(),
            ..Events::default()
        };
        for (t, v) in time_s.iter().zip(values) {
            if let Some(v) = v {
                events.time_s.push(*t);
                events.values.push(*v);
            }
        }
        events
    }
}

/// Everything a ride is merged from.
#[derive(Debug, Clone, Default)]
pub(crate) struct Streams {
    /// Specific force including gravity, m/s².
    pub accelerometer: Option<Series3>,
    /// Angular rate, °/s.
    pub gyroscope: Option<Series3>,
    pub speed: Option<(SpeedSource, Events)>,
    pub cadence: Option<Events>,
    pub pressure: Option<Events>,
}

/// Median positive step of a time vector.
fn median_step(time_s: &[f64]) -> f64 {
    let mut steps: Vec<f64> = time_s.windows(2).map(|w| w[1] - w[0]).collect();
    if steps.is_empty() {
        return 0.0;
    }
    steps.sort_by(f64::total_cmp);
    steps[steps.len() / 2]
}

/// Resolves an acceleration triple's unit: stated, or guessed from the median magnitude.
/// Returns the factor to m/s² and whether the data includes gravity.
fn acceleration_factor(
    columns: &super::table::AccelerationColumns,
    source: &str,
    warnings: &mut Warnings,
) -> (f64, bool) {
    let m = median_norm(&columns.values).unwrap_or(0.0);
    match columns.unit {
        Some(unit) => {
            let with_gravity = match columns.kind {
                AccelerationKind::Total | AccelerationKind::Gravity => true,
                AccelerationKind::Linear => false,
                AccelerationKind::Unknown => m * unit.factor > 0.5 * STANDARD_GRAVITY_MPS2,
            };
            (unit.factor, with_gravity)
        }
        None => {
            let (factor, with_gravity, why) = if (0.5..2.0).contains(&m) {
                (
                    STANDARD_GRAVITY_MPS2,
                    true,
                    "≈ 1, so the unit is g".to_string(),
                )
            } else if (5.0..20.0).contains(&m) {
                (1.0, true, "≈ 9.8, so the unit is m/s²".to_string())
            } else if m < 0.5 && columns.kind != AccelerationKind::Total {
                (
                    1.0,
                    false,
                    "≈ 0: the data has no gravity in it (unit taken as m/s² unless a gravity stream says otherwise)"
                        .to_string(),
                )
            } else {
                (
                    1.0,
                    true,
                    "is neither ≈ 1 (g) nor ≈ 9.8 (m/s²): m/s² was ASSUMED, check the file"
                        .to_string(),
                )
            };
            warnings.note(
                "accelerometer_unit_inferred",
                format!(
                    "the accelerometer columns state no unit: the magnitude of their median {m:.4} {why}"
                ),
                source,
            );
            (factor, with_gravity)
        }
    }
}

/// Picks and converts the streams of a set of tables (one export).
pub(crate) fn streams_from_tables(
    tables: &mut [ParsedTable],
    warnings: &mut Warnings,
) -> Result<Streams> {
    align_epochs(tables, warnings)?;
    let mut streams = Streams::default();
    let (accelerometer, imu_table) = pick_accelerometer(tables, warnings)?;
    streams.accelerometer = accelerometer;
    // Gyroscope: the accelerometer's own table first.
    let gyro_table = imu_table
        .filter(|&ti| tables[ti].gyroscope_dps.is_some())
        .or_else(|| tables.iter().position(|t| t.gyroscope_dps.is_some()));
    if let Some(gi) = gyro_table {
        let t = &tables[gi];
        streams.gyroscope = Some(Series3 {
            source: t.source.clone(),
            time_s: t.time_s.clone(),
            lines: t.lines.iter().map(|l| Some(*l)).collect(),
            values: t.gyroscope_dps.clone().unwrap_or_default(),
        });
    }
    optional_streams(tables, &mut streams);
    Ok(streams)
}

/// Speed (wheel over GPS), cadence and pressure: the first table that has each.
fn optional_streams(tables: &[ParsedTable], streams: &mut Streams) {
    // Optional channels: wheel speed over GPS speed.
    let mut speed_tables: Vec<usize> = (0..tables.len())
        .filter(|&i| tables[i].speed_mps.is_some())
        .collect();
    speed_tables.sort_by_key(|&i| matches!(tables[i].speed_mps, Some((SpeedSource::Gps, _))));
    if let Some(&si) = speed_tables.first() {
        let t = &tables[si];
        if let Some((src, values)) = &t.speed_mps {
            streams.speed = Some((*src, Events::from_column(&t.source, &t.time_s, values)));
        }
    }
    if let Some(t) = tables.iter().find(|t| t.cadence_rpm.is_some()) {
        streams.cadence = t
            .cadence_rpm
            .as_ref()
            .map(|v| Events::from_column(&t.source, &t.time_s, v));
    }
    if let Some(t) = tables.iter().find(|t| t.pressure_pa.is_some()) {
        streams.pressure = t
            .pressure_pa
            .as_ref()
            .map(|v| Events::from_column(&t.source, &t.time_s, v));
    }
}

/// Time bases: Unix epoch times become seconds since the earliest one; a mix is an error.
fn align_epochs(tables: &mut [ParsedTable], warnings: &mut Warnings) -> Result<()> {
    let epoch: Vec<&str> = tables
        .iter()
        .filter(|t| t.epoch)
        .map(|t| t.source.as_str())
        .collect();
    let relative: Vec<&str> = tables
        .iter()
        .filter(|t| !t.epoch)
        .map(|t| t.source.as_str())
        .collect();
    if !epoch.is_empty() && !relative.is_empty() {
        return Err(Error::Parse {
            location: location(epoch[0], None, None, None),
            message: format!(
                "the files' clocks cannot be aligned: {} use Unix epoch time, {} elapsed time; \
                 expected one time base for all files",
                epoch.join(", "),
                relative.join(", ")
            ),
        });
    }
    if !epoch.is_empty() {
        let t0 = tables
            .iter()
            .filter_map(|t| t.time_s.first().copied())
            .fold(f64::INFINITY, f64::min);
        if t0.is_finite() {
            for table in tables.iter_mut() {
                for t in &mut table.time_s {
                    *t -= t0;
                }
            }
            let first = tables[0].source.clone();
            warnings.note(
                "epoch_time",
                format!(
                    "times are Unix epoch timestamps: converted to seconds since the first one ({t0} s after 1970-01-01)"
                ),
                &first,
            );
        }
    }

    Ok(())
}

/// The accelerometer stream (specific force with gravity) and the table it came from: data
/// that includes gravity first; else linear acceleration plus a gravity stream.
fn pick_accelerometer(
    tables: &[ParsedTable],
    warnings: &mut Warnings,
) -> Result<(Option<Series3>, Option<usize>)> {
    // Accelerometer: prefer data that includes gravity; else add a gravity stream.
    let mut with_gravity: Option<(usize, usize, f64)> = None;
    let mut linear: Option<(usize, usize, f64)> = None;
    let mut gravity: Option<(usize, usize, f64)> = None;
    let mut order: Vec<(usize, usize)> = Vec::new();
    for (ti, table) in tables.iter().enumerate() {
        for (ai, a) in table.accelerations.iter().enumerate() {
            order.push((ti, ai));
            let _ = a;
        }
    }
    // Explicit total acceleration first.
    order.sort_by_key(|&(ti, ai)| match tables[ti].accelerations[ai].kind {
        AccelerationKind::Total => 0,
        AccelerationKind::Unknown => 1,
        AccelerationKind::Linear => 2,
        AccelerationKind::Gravity => 3,
    });
    for (ti, ai) in order {
        let columns = &tables[ti].accelerations[ai];
        if columns.kind == AccelerationKind::Gravity {
            if gravity.is_none() {
                let (f, _) = acceleration_factor(columns, &tables[ti].source, warnings);
                gravity = Some((ti, ai, f));
            }
            continue;
        }
        if with_gravity.is_some() {
            continue;
        }
        let (f, g) = acceleration_factor(columns, &tables[ti].source, warnings);
        if g {
            with_gravity = Some((ti, ai, f));
        } else if linear.is_none() {
            linear = Some((ti, ai, f));
        }
    }
    let series = |ti: usize, ai: usize, factor: f64, tables: &[ParsedTable]| {
        let t = &tables[ti];
        Series3 {
            source: t.source.clone(),
            time_s: t.time_s.clone(),
            lines: t.lines.iter().map(|l| Some(*l)).collect(),
            values: t.accelerations[ai]
                .values
                .iter()
                .map(|v| v.map(|c| c * factor))
                .collect(),
        }
    };
    if let Some((ti, ai, f)) = with_gravity {
        return Ok((Some(series(ti, ai, f, tables)), Some(ti)));
    }
    if let Some((ti, ai, f)) = linear {
        let Some((gi, gai, gf)) = gravity else {
            let m = median_norm(&tables[ti].accelerations[ai].values).unwrap_or(0.0);
            return Err(Error::Parse {
                location: location(&tables[ti].source, None, None, Some(&format!("|median a| = {m:.4}"))),
                message: "the acceleration has no gravity in it (linear/user acceleration): veloframe needs \
                          the accelerometer's specific force including gravity — export \"Acceleration with g\" \
                          (phyphox), or include TotalAcceleration.csv or Gravity.csv (Sensor Logger)"
                    .into(),
            });
        };
        // A linear stream without a stated unit shares the gravity stream's unit.
        let f = if tables[ti].accelerations[ai].unit.is_none() {
            gf
        } else {
            f
        };
        let mut sum = series(ti, ai, f, tables);
        let g = series(gi, gai, gf, tables);
        let (kept, outside) = interpolate_onto(&sum.time_s, &g);
        let mut merged = Series3 {
            source: sum.source.clone(),
            ..Series3::default()
        };
        for (i, gv) in kept.iter().enumerate() {
            if let Some(gv) = gv {
                let a = sum.values[i];
                merged.time_s.push(sum.time_s[i]);
                merged.lines.push(sum.lines[i]);
                merged
                    .values
                    .push([a[0] + gv[0], a[1] + gv[1], a[2] + gv[2]]);
            }
        }
        warnings.note(
            "acceleration_summed",
            format!(
                "{} holds acceleration without gravity; {} was added to it (interpolated onto its times) \
                 to get the accelerometer's specific force",
                sum.source, g.source
            ),
            &sum.source,
        );
        report_outside(outside, &g.source, &sum.source, warnings);
        sum.values.clear();
        return Ok((Some(merged), Some(ti)));
    }
    Ok((None, None))
}

fn report_outside(outside: Outside, other: &str, timeline: &str, warnings: &mut Warnings) {
    if outside.before_or_after > 0 {
        warnings.add_many(
            "outside_overlap",
            || {
                format!(
                    "samples dropped: at these times {other} has no data (before its first or after its last reading), \
                     so it cannot be interpolated onto {timeline}"
                )
            },
            outside.before_or_after,
            outside.first.map(|t| location(timeline, None, Some("time_s"), Some(&format!("{t}")))),
        );
    }
    if outside.in_gap > 0 {
        warnings.add_many(
            "interpolation_gap",
            || format!("samples dropped: {other} has a gap there (longer than 5 typical steps), so it was not interpolated"),
            outside.in_gap,
            outside.first_gap.map(|t| location(timeline, None, Some("time_s"), Some(&format!("{t}")))),
        );
    }
}

#[derive(Debug, Default, Clone, Copy)]
struct Outside {
    before_or_after: u64,
    in_gap: u64,
    first: Option<f64>,
    first_gap: Option<f64>,
}

/// Linear interpolation of `series` at each of `times` (both increasing). `None` where the
/// series does not cover the time or has a gap around it.
fn interpolate_onto(times: &[f64], series: &Series3) -> (Vec<Option<[f64; 3]>>, Outside) {
    let n = series.time_s.len();
    let max_span = (5.0 * median_step(&series.time_s)).max(0.1);
    let mut out = Vec::with_capacity(times.len());
    let mut outside = Outside::default();
    let mut j = 0usize;
    for &t in times {
        if n == 0 || t < series.time_s[0] || t > series.time_s[n - 1] {
            outside.before_or_after += 1;
            outside.first.get_or_insert(t);
            out.push(None);
            continue;
        }
        while j + 1 < n && series.time_s[j + 1] < t {
            j += 1;
        }
        let (t0, v0) = (series.time_s[j], series.values[j]);
        if t == t0 || j + 1 >= n {
            out.push(Some(v0));
            continue;
        }
        let (t1, v1) = (series.time_s[j + 1], series.values[j + 1]);
        if t == t1 {
            out.push(Some(v1));
            continue;
        }
        if t1 - t0 > max_span {
            outside.in_gap += 1;
            outside.first_gap.get_or_insert(t);
            out.push(None);
            continue;
        }
        let w = (t - t0) / (t1 - t0);
        out.push(Some([0, 1, 2].map(|i| v0[i] + (v1[i] - v0[i]) * w)));
    }
    (out, outside)
}

/// The merged samples, the line of each (in the accelerometer's file), that file's name, and
/// the speed source (`"wheel"`, `"gps"`, `"none"`).
pub(crate) type Merged = (Vec<Sample>, Vec<Option<u64>>, String, SpeedSource);

/// Merges the streams onto the accelerometer's timeline. Returns the samples, the line of
/// each (in the accelerometer's file), and the speed source.
pub(crate) fn merge(
    streams: Streams,
    warnings: &mut Warnings,
    fallback_source: &str,
) -> Result<Merged> {
    let Some(accelerometer) = streams.accelerometer else {
        return Err(Error::Parse {
            location: location(fallback_source, None, None, None),
            message: "no accelerometer data: expected x, y, z acceleration columns (e.g. acc_x_mps2, ax, \
                      \"Acceleration x (m/s^2)\", or Sensor Logger's Accelerometer.csv/TotalAcceleration.csv)"
                .into(),
        });
    };
    let Some(gyroscope) = streams.gyroscope else {
        return Err(Error::Parse {
            location: location(&accelerometer.source, None, None, None),
            message: "no gyroscope data: expected x, y, z angular-rate columns (e.g. gyro_x_dps, gx, \
                      \"Gyroscope x (rad/s)\"); phone exports keep it in a separate Gyroscope.csv — give \
                      all the export's files or its ZIP"
                .into(),
        });
    };
    let same_timeline = gyroscope.time_s == accelerometer.time_s;
    let (gyro_values, outside) = interpolate_onto(&accelerometer.time_s, &gyroscope);
    if !same_timeline {
        let rate = |s: &Series3| {
            let step = median_step(&s.time_s);
            if step > 0.0 {
                1.0 / step
            } else {
                0.0
            }
        };
        warnings.note(
            "gyroscope_interpolated",
            format!(
                "the gyroscope ({}, ≈ {:.1} Hz) was interpolated linearly onto the accelerometer's times ({}, ≈ {:.1} Hz)",
                gyroscope.source,
                rate(&gyroscope),
                accelerometer.source,
                rate(&accelerometer)
            ),
            &gyroscope.source,
        );
    }
    report_outside(outside, &gyroscope.source, &accelerometer.source, warnings);
    let mut samples = Vec::with_capacity(accelerometer.time_s.len());
    let mut lines = Vec::with_capacity(accelerometer.time_s.len());
    for (i, g) in gyro_values.iter().enumerate() {
        if let Some(g) = g {
            samples.push(Sample::imu(
                accelerometer.time_s[i],
                accelerometer.values[i],
                *g,
            ));
            lines.push(accelerometer.lines[i]);
        }
    }
    let times: Vec<f64> = samples.iter().map(|s| s.time_s).collect();
    let tolerance = median_step(&times);
    let mut speed_source = SpeedSource::None;
    if let Some((src, events)) = &streams.speed {
        if !events.values.is_empty() {
            speed_source = match src {
                SpeedSource::Wheel | SpeedSource::None => *src,
                SpeedSource::Gps => {
                    warnings.note(
                        "gps_speed",
                        "speed comes from GPS (no wheel sensor): it updates slower (about 1 Hz) and is noisier \
                         than a wheel sensor, and lags braking and pedalling"
                            .into(),
                        &events.source,
                    );
                    SpeedSource::Gps
                }
            };
        }
        place_events(&mut samples, &times, tolerance, events, warnings, |s| {
            &mut s.speed_mps
        });
    }
    if let Some(events) = &streams.cadence {
        place_events(&mut samples, &times, tolerance, events, warnings, |s| {
            &mut s.cadence_rpm
        });
    }
    if let Some(events) = &streams.pressure {
        place_events(&mut samples, &times, tolerance, events, warnings, |s| {
            &mut s.pressure_pa
        });
    }
    Ok((samples, lines, accelerometer.source, speed_source))
}

/// Puts each event on the first sample at or after its time.
fn place_events(
    samples: &mut [Sample],
    times: &[f64],
    tolerance: f64,
    events: &Events,
    warnings: &mut Warnings,
    slot: impl Fn(&mut Sample) -> &mut Option<f64>,
) {
    let mut i = 0usize;
    let mut outside = 0u64;
    let mut first_outside = None;
    let mut overwritten = 0u64;
    let mut first_overwritten = None;
    for (&t, &v) in events.time_s.iter().zip(&events.values) {
        if times.is_empty() || t < times[0] - tolerance || t > times[times.len() - 1] {
            outside += 1;
            first_outside.get_or_insert(t);
            continue;
        }
        while i < times.len() && times[i] < t {
            i += 1;
        }
        let Some(sample) = samples.get_mut(i) else {
            continue;
        };
        let target = slot(sample);
        if target.is_some() {
            overwritten += 1;
            first_overwritten.get_or_insert(t);
        }
        *target = Some(v);
    }
    let at = |t: Option<f64>| {
        t.map(|t| location(&events.source, None, Some("time_s"), Some(&format!("{t}"))))
    };
    if outside > 0 {
        warnings.add_many(
            "event_outside_imu_time",
            || "readings dropped: they lie before the first or after the last IMU sample".into(),
            outside,
            at(first_outside),
        );
    }
    if overwritten > 0 {
        warnings.add_many(
            "events_merged",
            || "readings dropped: several fell between the same two IMU samples; the latest one was kept".into(),
            overwritten,
            at(first_overwritten),
        );
    }
}
