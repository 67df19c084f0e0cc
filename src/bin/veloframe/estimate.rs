//! `veloframe estimate RIDE...`: each ride streamed into an estimator as it is read; one ride
//! prints one object (or a summary), several print JSON Lines in the order given, `--jobs` at once.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::mpsc;
use std::time::Instant;

use veloframe::estimate::{Estimate, Estimator, Settings};
use veloframe::read::{stream_ride, RideSummary, StreamOptions};
use veloframe::{report, Error};

use crate::args::EstimateArgs;
use crate::files::{file_name, open_file, read_file, write_file};
use crate::output::{emit, CliError};

fn settings_from(args: &EstimateArgs) -> Result<Settings, CliError> {
    let mut settings = match &args.settings {
        Some(path) => {
            let bytes = read_file(path)?;
            serde_json::from_slice::<Settings>(&bytes).map_err(|e| {
                CliError::Failed(format!(
                    "{path}: line {}, column {}: {e}",
                    e.line(),
                    e.column()
                ))
            })?
        }
        None => Settings::default(),
    };
    if let Some(mode) = args.mode {
        settings.mode = mode;
    }
    if let Some(method) = args.method {
        settings.method = method;
    }
    settings.validate()?;
    Ok(settings)
}

/// Reads one ride (a path, or `-` for stdin) into a fresh estimator.
fn estimate_ride(
    path: &str,
    settings: &Settings,
    options: &StreamOptions,
) -> Result<(RideSummary, Estimate), Error> {
    let mut estimator = Estimator::new(settings.clone())?;
    let read = |sink: &mut dyn FnMut(&veloframe::Sample)| {
        if path == "-" {
            stream_ride(std::io::stdin(), "stdin", options, sink)
        } else {
            stream_ride(open_file(path)?, &file_name(path), options, sink)
        }
    };
    if options.threads <= 1 {
        let summary = read(&mut |sample| estimator.update(sample))?;
        return Ok((summary, estimator.estimate()));
    }
    let summary = estimate_beside(&mut estimator, read)?;
    Ok((summary, estimator.estimate()))
}

/// Samples handed to the estimator's thread at a time.
const BATCH_SAMPLES: usize = 4096;

/// Runs `read` on this thread and the estimator on another, the samples passed in batches (in
/// order: the estimate is the one-thread estimate), so that the reader's own work (its checks, the
/// line order) and the estimator's share the cores with the parser threads.
fn estimate_beside<R>(estimator: &mut Estimator, read: R) -> Result<RideSummary, Error>
where
    R: FnOnce(&mut dyn FnMut(&veloframe::Sample)) -> Result<RideSummary, Error>,
{
    let (full_tx, full_rx) = mpsc::sync_channel::<Vec<veloframe::Sample>>(4);
    let (empty_tx, empty_rx) = mpsc::channel::<Vec<veloframe::Sample>>();
    std::thread::scope(|scope| {
        scope.spawn(move || {
            for batch in full_rx {
                estimator.update_batch(&batch);
                let _ = empty_tx.send(batch);
            }
        });
        let mut batch = Vec::with_capacity(BATCH_SAMPLES);
        let summary = read(&mut |sample| {
            batch.push(*sample);
            if batch.len() == BATCH_SAMPLES {
                let mut next = empty_rx
                    .try_recv()
                    .unwrap_or_else(|_| Vec::with_capacity(BATCH_SAMPLES));
                next.clear();
                let _ = full_tx.send(std::mem::replace(&mut batch, next));
            }
        });
        let _ = full_tx.send(batch);
        drop(full_tx);
        summary
    })
}

/// [`estimate_ride`], with a panic (a bug) turned into that ride's error so the batch goes on.
fn estimate_guarded(
    path: &str,
    settings: &Settings,
    options: &StreamOptions,
) -> Result<(RideSummary, Estimate), Error> {
    let run = std::panic::AssertUnwindSafe(|| estimate_ride(path, settings, options));
    std::panic::catch_unwind(run).unwrap_or_else(|_| {
        Err(Error::InvalidArgument(format!(
            "{path}: veloframe stopped on an internal error (a bug: please report it with this file)"
        )))
    })
}

fn all_cores() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

pub fn run(args: &EstimateArgs) -> Result<(), CliError> {
    let settings = settings_from(args)?;
    let jobs = args.jobs.unwrap_or_else(all_cores);
    match args.rides.as_slice() {
        [path] => single(path, args, &settings, jobs),
        rides if args.calibration_out.is_some() => Err(CliError::Usage(format!(
            "--calibration-out takes one RIDE, got {}",
            rides.len()
        ))),
        rides => batch(rides, args.json, &settings, jobs),
    }
}

fn single(
    path: &str,
    args: &EstimateArgs,
    settings: &Settings,
    jobs: usize,
) -> Result<(), CliError> {
    let options = StreamOptions {
        threads: jobs,
        ..StreamOptions::default()
    };
    let (ride, estimate) = estimate_ride(path, settings, &options)?;
    if let Some(out) = &args.calibration_out {
        let calibration =
            veloframe::analysis::Calibration::from_estimate(&estimate, &ride.source_name)
                .map_err(|e| CliError::Failed(format!("{out}: no calibration written: {e}")))?;
        write_file(out, calibration.to_json().as_bytes())?;
    }
    if args.json {
        emit(&(report::estimate_json(&ride, &estimate) + "\n"))
    } else {
        emit(&summary_text(&ride, &estimate))
    }
}

/// Several rides, `jobs` at a time (each read on one thread), printed in the order given.
fn batch(rides: &[String], json: bool, settings: &Settings, jobs: usize) -> Result<(), CliError> {
    let started = Instant::now();
    let options = StreamOptions {
        threads: 1,
        ..StreamOptions::default()
    };
    let next = AtomicUsize::new(0);
    let stop = AtomicBool::new(false);
    let (tx, rx) = mpsc::channel::<(usize, Result<String, String>)>();
    let mut failed = 0usize;
    let printed = std::thread::scope(|scope| {
        for _ in 0..jobs.min(rides.len()) {
            let tx = tx.clone();
            let (next, stop, options) = (&next, &stop, &options);
            scope.spawn(move || loop {
                let index = next.fetch_add(1, Ordering::Relaxed);
                if index >= rides.len() || stop.load(Ordering::Relaxed) {
                    return;
                }
                let path = &rides[index];
                let line = match estimate_guarded(path, settings, options) {
                    Ok((ride, estimate)) if json => {
                        Ok(report::estimate_json(&ride, &estimate) + "\n")
                    }
                    Ok((ride, estimate)) => Ok(summary_text(&ride, &estimate) + "\n"),
                    Err(e) if json => Err(report::error_json(path, &e) + "\n"),
                    Err(e) => Err(format!("veloframe: {e}\n")),
                };
                if tx.send((index, line)).is_err() {
                    return;
                }
            });
        }
        drop(tx);
        let result = print_in_order(rx, json, &mut failed);
        if result.is_err() {
            stop.store(true, Ordering::Relaxed);
        }
        result
    });
    printed?;
    eprintln!(
        "veloframe: {} rides: {} estimated, {failed} failed ({:.2} s, {jobs} jobs)",
        rides.len(),
        rides.len() - failed,
        started.elapsed().as_secs_f64()
    );
    if failed > 0 {
        Err(CliError::SomeFailed)
    } else {
        Ok(())
    }
}

/// Prints results as soon as every earlier one is printed. Errors go to stdout as JSON lines
/// with `--json`, else to stderr.
fn print_in_order(
    rx: mpsc::Receiver<(usize, Result<String, String>)>,
    json: bool,
    failed: &mut usize,
) -> Result<(), CliError> {
    let mut pending = BTreeMap::new();
    let mut next = 0usize;
    for (index, line) in rx {
        pending.insert(index, line);
        while let Some(line) = pending.remove(&next) {
            next += 1;
            match line {
                Ok(text) => emit(&text)?,
                Err(text) => {
                    *failed += 1;
                    if json {
                        emit(&text)?;
                    } else {
                        eprint!("{text}");
                    }
                }
            }
        }
    }
    Ok(())
}

/// The summary for people: status, mounting, biases, events, warnings.
fn summary_text(ride: &RideSummary, e: &Estimate) -> String {
    let mut out = String::new();
    // Writing into a String cannot fail.
    let _ = write_summary(&mut out, ride, e);
    out
}

fn write_summary(out: &mut String, ride: &RideSummary, e: &Estimate) -> std::fmt::Result {
    writeln!(
        out,
        "{}: {} samples, {:.0} s ({})",
        ride.source_name, ride.samples, ride.duration_s, ride.format
    )?;
    writeln!(
        out,
        "status: {} ({} mode, {} method)",
        e.status.name(),
        e.mode,
        e.method
    )?;
    for reason in &e.reasons {
        writeln!(out, "  - {reason}")?;
    }
    write_mounting(out, e)?;
    let mg = |v: f64| v / veloframe::STANDARD_GRAVITY_MPS2 * 1000.0;
    let b = e.acc_bias_sf_mps2;
    let known = |k: usize| if e.acc_bias_known[k] { "" } else { "?" };
    writeln!(
        out,
        "accelerometer bias (sensor frame): x {:.1}{} mg, y {:.1}{} mg, z {:.1}{} mg",
        mg(b[0]),
        known(0),
        mg(b[1]),
        known(1),
        mg(b[2]),
        known(2)
    )?;
    let g = e.gyro_bias_sf_dps;
    writeln!(
        out,
        "gyroscope bias (sensor frame): x {:.2}, y {:.2}, z {:.2} °/s",
        g[0], g[1], g[2]
    )?;
    writeln!(
        out,
        "events: {} braking accepted, {} rejected, {} sway windows",
        e.events.braking_accepted, e.events.braking_rejected, e.events.sway_windows
    )?;
    let when = |t: Option<f64>| t.map_or("not yet".to_string(), |t| format!("after {t:.0} s"));
    writeln!(
        out,
        "orientation {}, biases {}",
        when(e.time_to_orientation_s),
        when(e.time_to_bias_s)
    )?;
    for w in ride.warnings.iter().chain(&e.warnings) {
        writeln!(out, "warning: {} (×{})", w.message, w.count)?;
    }
    Ok(())
}

fn write_mounting(out: &mut String, e: &Estimate) -> std::fmt::Result {
    let Some([roll, pitch, yaw]) = e.roll_pitch_yaw_deg else {
        return writeln!(out, "mounting: not known yet");
    };
    write!(
        out,
        "mounting: roll {roll:.1}°, pitch {pitch:.1}°, yaw {yaw:.1}°"
    )?;
    if let Some(u) = e.orientation_uncertainty_deg {
        write!(out, " (± {u:.1}°)")?;
    }
    writeln!(out)?;
    if let Some(angle) = e.mounting_angle_2d_deg {
        writeln!(out, "2D mounting angle about y: {angle:.2}°")?;
    }
    if e.turns_with_handlebar {
        writeln!(
            out,
            "the sensor turns with the handlebar: the mounting is for straight-ahead steering"
        )?;
    }
    Ok(())
}
