//! Accuracy benchmark of the estimator on simulated rides (not a timed test).
//!
//! `cargo run --release --example accuracy [-- MINUTES [SEEDS]]` simulates every scenario of
//! `veloframe::sim` in every physics variant (`sim::variants()`: other sway, vibration, fork,
//! lever-arm, bias, 1 kHz, GPS-speed, handlebar, grade and pitch models) with SEEDS seeds of its
//! own (default 15-minute rides, 8 seeds: `1000·i + 1` to `1000·i + 8` for the `i`-th scenario
//! of `Scenario::names()`, its variants sharing them), runs both methods on each ride and prints
//! one line per ride,
//! then summaries per variant and per scenario for each method: worst and median orientation
//! error, rms error about bike x / y / z, coverage (share of rides whose error is within
//! `orientation_bound_95_deg`), the worst error and remaining bias of `calibrated` rides, the share
//! of rides `calibrated`, and how many were flagged as turning with the handlebar.
//!
//! Environment: `ONLY=a,b` limits the scenarios, `VARIANTS=a,b` the variants; `SETTINGS='{json}'`
//! overrides estimator settings; `BAROMETER_HZ=1` samples every ride's barometer at that rate (a
//! Bluetooth pressure sensor notifies about once a second); `VERBOSE=1` prints every ride's
//! reasons and events; `JOBS=N` runs N rides at once (default: all cores); `DUMP=rides.csv`
//! writes one row per ride and method (errors and bounds about each axis, bias error and bound)
//! for analysis; `SIM='{"scale_error_sigma": 0}'` sets fields of every ride's
//! `veloframe::sim::Scenario` (its JSON names) to switch one effect off and measure its share of
//! the error (docs/estimator.md, "Where the error comes from").

use nalgebra::Rotation3;
use veloframe::estimate::{Estimate, Estimator, Method, Settings, Status};
use veloframe::frame::{angle_between_deg, from_rows, Vec3};
use veloframe::sim::{simulate, variants, Scenario, Truth};
use veloframe::STANDARD_GRAVITY_MPS2;

/// One ride's result for one method.
struct Outcome {
    error_deg: Option<f64>,
    /// Error rotation about bike x, y, z, deg.
    error_axes_deg: Option<[f64; 3]>,
    bound_deg: Option<f64>,
    /// 95 % bounds about bike x, y, z, deg.
    bound_axes_deg: Option<[f64; 3]>,
    remaining_bias_g: Option<f64>,
    /// The largest 95 % accelerometer-bias bound, g.
    bias_bound_g: Option<f64>,
    /// The remaining accelerometer bias in the true bike frame (x, y, z), signed, g.
    bias_error_bf_g: Option<[f64; 3]>,
    /// Sensor axes whose remaining bias is within that axis's 95 % bound (0–3).
    bias_axes_covered: Option<usize>,
    brakings: u64,
    speed_lag_s: Option<f64>,
    status: Status,
    handlebar: bool,
    time_to_orientation_s: Option<f64>,
}

/// The offset the accelerometer shows at the end of the ride while the bike stands or rolls
/// level, sensor frame, m/s²: the additive bias (start + warm-up drift) plus each axis's
/// scale-factor error on its share of gravity. At a fixed mount the two cannot be told apart from
/// the ride, and subtracting their sum is what leaves level riding unbiased; the scale-factor part
/// is up to ~0.005 g per axis here (0.5 % 1σ).
fn final_offset(truth: &Truth, sensor_to_bike: Option<Rotation3<f64>>) -> [f64; 3] {
    let w = 1.0 - (-truth.duration_s / truth.bias_drift_time_constant_s).exp();
    let gravity_sf = sensor_to_bike.map_or(Vec3::zeros(), |r| {
        r.inverse() * Vec3::new(0.0, 0.0, STANDARD_GRAVITY_MPS2)
    });
    std::array::from_fn(|i| {
        truth.acc_bias_sf_mps2[i]
            + w * truth.acc_bias_drift_sf_mps2[i]
            + truth.acc_scale_error[i] * gravity_sf[i]
    })
}

fn evaluate(est: &Estimate, truth: &Truth) -> Outcome {
    let true_rows = truth
        .rotation_after_remount_sf_to_bf
        .unwrap_or(truth.rotation_sf_to_bf);
    let true_rotation = from_rows(true_rows);
    let pair = est.rotation_sf_to_bf.and_then(from_rows).zip(true_rotation);
    let error_deg = pair.map(|(e, t)| angle_between_deg(&e, &t));
    // E = R_est·R_trueᵀ maps the true bike frame onto the estimated one: its rotation vector is
    // the error about the bike axes.
    let error_axes_deg = pair.map(|(e, t)| {
        let v = (e * t.inverse()).scaled_axis();
        [v.x, v.y, v.z].map(f64::to_degrees)
    });
    let truth_bias = final_offset(truth, true_rotation);
    let known = est.acc_bias_known.iter().all(|k| *k);
    // The remaining bias per sensor axis, m/s².
    let bias_error_sf =
        known.then(|| Vec3::from_fn(|i, _| est.acc_bias_sf_mps2[i] - truth_bias[i]));
    let remaining_bias_g = bias_error_sf.map(|e| e.amax() / STANDARD_GRAVITY_MPS2);
    let bias_error_bf_g = bias_error_sf
        .zip(true_rotation)
        .map(|(e, t)| (t * (e / STANDARD_GRAVITY_MPS2)).into());
    let bias_axes_covered = bias_error_sf
        .zip(est.acc_bias_bound_95_mps2)
        .map(|(e, b)| (0..3).filter(|&i| e[i].abs() <= b[i]).count());
    Outcome {
        error_deg,
        error_axes_deg,
        bound_deg: est.orientation_bound_95_deg,
        bound_axes_deg: est.orientation_bound_95_axes_deg,
        remaining_bias_g,
        bias_bound_g: est
            .acc_bias_bound_95_mps2
            .map(|b| b.iter().fold(0.0_f64, |m, v| m.max(*v)) / STANDARD_GRAVITY_MPS2),
        bias_error_bf_g,
        bias_axes_covered,
        brakings: est.events.braking_accepted,
        speed_lag_s: est.speed_lag_s,
        status: est.status,
        handlebar: est.turns_with_handlebar,
        time_to_orientation_s: est.time_to_orientation_s,
    }
}

fn fmt(v: Option<f64>, digits: usize, width: usize) -> String {
    match v {
        Some(x) => format!("{x:>width$.digits$}"),
        None => format!("{:>width$}", "–"),
    }
}

fn short(status: Status) -> &'static str {
    match status {
        Status::Uncalibrated => "uncal",
        Status::OrientationFound => "orient",
        Status::Calibrated => "CALIB",
        Status::NotCalibratable => "notcal",
    }
}

/// Settings for a method: the defaults, overridden by the JSON in the `SETTINGS` environment
/// variable (for experiments).
fn settings_for(method: Method) -> Settings {
    let base = match std::env::var("SETTINGS") {
        Ok(json) => serde_json::from_str::<Settings>(&json)
            .unwrap_or_else(|e| stop(&format!("SETTINGS={json}: {e}"))),
        Err(_) => Settings::default(),
    };
    Settings { method, ..base }
}

/// An estimator for `method` with `SETTINGS`; stops with the settings' error if they are invalid.
fn estimator_for(method: Method) -> Estimator {
    Estimator::new(settings_for(method))
        .unwrap_or_else(|e| stop(&format!("SETTINGS for the {method:?} method: {e}")))
}

fn run(method: Method, ride: &veloframe::sim::SimulatedRide) -> (Estimate, Outcome) {
    let mut e = estimator_for(method);
    e.update_batch(&ride.samples);
    let est = e.estimate();
    if std::env::var_os("VERBOSE").is_some() {
        eprintln!(
            "  {method:?}: bound {:?} axes {:?} reasons {:?} events {:?} mount {:?}",
            est.orientation_bound_95_deg,
            est.orientation_bound_95_axes_deg,
            est.reasons,
            est.events,
            e.mount_diagnostics(),
        );
    }
    let outcome = evaluate(&est, &ride.truth);
    (est, outcome)
}

fn cell(o: &Outcome) -> String {
    let axes = o
        .error_axes_deg
        .map(|a| format!("{:+5.2} {:+5.2} {:+5.2}", a[0], a[1], a[2]));
    format!(
        "{} [{}] ±{} {} {} {:<6}{}",
        fmt(o.error_deg, 2, 5),
        axes.unwrap_or_else(|| format!("{:^17}", "–")),
        fmt(o.bound_deg, 2, 5),
        fmt(o.remaining_bias_g, 4, 6),
        fmt(o.time_to_orientation_s, 0, 4),
        short(o.status),
        if o.handlebar { " hb" } else { "" }
    )
}

/// The rides of one scenario for one method, with whether each is rigid and calibratable.
struct Group<'a> {
    name: &'a str,
    method: Method,
    rows: Vec<&'a Outcome>,
    calibratable: bool,
    handlebar_truth: bool,
}

fn median(mut v: Vec<f64>) -> Option<f64> {
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    Some(v[v.len() / 2])
}

fn summary_line(g: &Group) -> String {
    let errors: Vec<f64> = g.rows.iter().filter_map(|o| o.error_deg).collect();
    let worst = errors
        .iter()
        .copied()
        .fold(None, |m: Option<f64>, e| Some(m.map_or(e, |m| m.max(e))));
    let rms = |k: usize| {
        let v: Vec<f64> = g
            .rows
            .iter()
            .filter_map(|o| o.error_axes_deg.map(|a| a[k]))
            .collect();
        (!v.is_empty()).then(|| (v.iter().map(|e| e * e).sum::<f64>() / v.len() as f64).sqrt())
    };
    let with_bound: Vec<&&Outcome> = g.rows.iter().filter(|o| o.error_deg.is_some()).collect();
    let covered = with_bound
        .iter()
        .filter(|o| o.bound_deg.zip(o.error_deg).is_some_and(|(b, e)| e <= b))
        .count();
    let calibrated: Vec<&&Outcome> = g
        .rows
        .iter()
        .filter(|o| o.status == Status::Calibrated)
        .collect();
    let worst_cal = calibrated
        .iter()
        .filter_map(|o| o.error_deg)
        .fold(None, |m: Option<f64>, e| Some(m.map_or(e, |m| m.max(e))));
    let worst_cal_bias = calibrated
        .iter()
        .filter_map(|o| o.remaining_bias_g)
        .fold(None, |m: Option<f64>, e| Some(m.map_or(e, |m| m.max(e))));
    let handlebar = g.rows.iter().filter(|o| o.handlebar).count();
    format!(
        "{:<16} {:<6} | {} {} | {} {} {} | {:>5} | {} {} | {:>5} | {:>5} | {}",
        g.name,
        format!("{:?}", g.method).to_lowercase(),
        fmt(worst, 2, 6),
        fmt(median(errors), 2, 6),
        fmt(rms(0), 2, 5),
        fmt(rms(1), 2, 5),
        fmt(rms(2), 2, 5),
        if with_bound.is_empty() {
            "–".to_string()
        } else {
            format!("{}/{}", covered, with_bound.len())
        },
        fmt(worst_cal, 2, 6),
        fmt(worst_cal_bias, 4, 7),
        format!("{}/{}", calibrated.len(), g.rows.len()),
        if g.handlebar_truth {
            format!("{handlebar}/{}", g.rows.len())
        } else {
            format!("{handlebar}")
        },
        if g.calibratable {
            "rigid"
        } else {
            "NOT calibratable"
        }
    )
}

/// One ride's outcome with what it was.
struct Ride {
    scenario: &'static str,
    variant: &'static str,
    seed: u64,
    calibratable: bool,
    handlebar: bool,
    robust: Outcome,
    paper: Outcome,
}

fn filter(var: &str, name: &str) -> bool {
    std::env::var(var)
        .ok()
        .is_none_or(|o| o.split(',').any(|x| x == name))
}

/// One ride to run: scenario, variant, seed.
type Job = (&'static str, &'static str, Scenario, u64);

/// Seeds of one scenario are `SEED_STRIDE·i + 1` to `SEED_STRIDE·i + SEEDS`, `i` its place in
/// `Scenario::names()`. The simulator draws the route, rider and mounting from the seed alone, so
/// with the same seeds every scenario would ride the same routes with the same mountings, and a
/// route that tilts the estimate would count once per scenario; each scenario rides its own. The
/// variants of one scenario share its seeds: they compare physics models on the same rides.
const SEED_STRIDE: u64 = 1000;

/// `SIM`: a JSON object of `Scenario` fields set on every ride (e.g. `{"max_grade": 0}`).
fn sim_overrides() -> Option<serde_json::Map<String, serde_json::Value>> {
    let text = std::env::var("SIM").ok()?;
    match serde_json::from_str(&text) {
        Ok(serde_json::Value::Object(fields)) => Some(fields),
        _ => stop(&format!(
            "SIM={text}: expected a JSON object of Scenario fields"
        )),
    }
}

/// `scenario` with the fields of `overrides` set; a name that is not a field, or a value the
/// field cannot take, stops the run with a message.
fn overridden(
    scenario: Scenario,
    overrides: &serde_json::Map<String, serde_json::Value>,
) -> Scenario {
    let mut value = serde_json::to_value(&scenario).expect("a Scenario is JSON");
    for (field, v) in overrides {
        match value.get_mut(field) {
            Some(slot) => *slot = v.clone(),
            None => stop(&format!("SIM: {field} is not a Scenario field")),
        }
    }
    let scenario: Scenario =
        serde_json::from_value(value).unwrap_or_else(|e| stop(&format!("SIM: {e}")));
    if let Err(e) = scenario.validate() {
        stop(&format!("SIM: {e}"));
    }
    scenario
}

/// Ends the run with a message about its environment (exit code 2).
fn stop(message: &str) -> ! {
    eprintln!("accuracy: {message}");
    std::process::exit(2)
}

/// `BAROMETER_HZ`: every ride's barometer at this rate instead of the scenario's.
fn barometer_rate_hz() -> Option<f64> {
    let value = std::env::var("BAROMETER_HZ").ok()?;
    match value.parse::<f64>() {
        Ok(rate_hz) if rate_hz > 0.0 => Some(rate_hz),
        _ => stop(&format!(
            "BAROMETER_HZ={value}: expected a rate in Hz above 0"
        )),
    }
}

fn jobs(seeds: u64) -> Vec<Job> {
    let mut jobs = Vec::new();
    let barometer_rate_hz = barometer_rate_hz();
    let overrides = sim_overrides();
    let names = Scenario::names().iter().copied().enumerate();
    for (index, name) in names.filter(|(_, n)| filter("ONLY", n)) {
        let first_seed = SEED_STRIDE * index as u64 + 1;
        for variant in variants().iter().filter(|v| filter("VARIANTS", v.name)) {
            // This variant only changes the handlebar phone: elsewhere it repeats the baseline.
            if variant.name == "handlebar_ahead" && name != "handlebar_phone" {
                continue;
            }
            let Some(mut scenario) =
                Scenario::named(name).and_then(|s| s.with_variant(variant.name))
            else {
                continue;
            };
            if let Some(rate_hz) = barometer_rate_hz {
                scenario.barometer_rate_hz = rate_hz;
            }
            if let Some(fields) = &overrides {
                scenario = overridden(scenario, fields);
            }
            for seed in first_seed..first_seed + seeds {
                jobs.push((name, variant.name, scenario.clone(), seed));
            }
        }
    }
    jobs
}

fn run_job(job: &Job, minutes: f64) -> Ride {
    let (name, variant, scenario, seed) = job;
    let ride = simulate(scenario, *seed, minutes * 60.0);
    let (_, robust) = run(Method::Robust, &ride);
    let (_, paper) = run(Method::Paper, &ride);
    Ride {
        scenario: name,
        variant,
        seed: *seed,
        calibratable: ride.truth.expected_calibratable,
        handlebar: ride.truth.mount == "handlebar",
        robust,
        paper,
    }
}

/// Runs every ride on `JOBS` threads (default: all cores), in the order of [`jobs`].
fn simulate_all(minutes: f64, seeds: u64) -> Vec<Ride> {
    let jobs = jobs(seeds);
    let threads = std::env::var("JOBS")
        .ok()
        .and_then(|j| j.parse().ok())
        .or_else(|| std::thread::available_parallelism().ok().map(usize::from))
        .unwrap_or(1)
        .max(1);
    let next = std::sync::atomic::AtomicUsize::new(0);
    let done = std::sync::Mutex::new(Vec::new());
    std::thread::scope(|scope| {
        for _ in 0..threads {
            scope.spawn(|| loop {
                let i = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                let Some(job) = jobs.get(i) else { break };
                let ride = run_job(job, minutes);
                done.lock().expect("no panics").push((i, ride));
            });
        }
    });
    let mut done = done.into_inner().expect("no panics");
    done.sort_by_key(|(i, _)| *i);
    let all: Vec<Ride> = done.into_iter().map(|(_, r)| r).collect();
    for r in &all {
        println!(
            "{:<16} {:<16} {:>3} | {} | {}",
            r.scenario,
            r.variant,
            r.seed,
            cell(&r.robust),
            cell(&r.paper)
        );
    }
    all
}

/// Writes one CSV row per ride and method to the file named by `DUMP`.
fn dump(all: &[Ride]) -> std::io::Result<()> {
    let Some(path) = std::env::var_os("DUMP") else {
        return Ok(());
    };
    let mut out = String::from(
        "scenario,variant,seed,rigid,method,status,error_deg,error_x_deg,error_y_deg,error_z_deg,\
         bound_deg,bound_x_deg,bound_y_deg,bound_z_deg,bias_error_g,bias_bound_g,brakings,speed_lag_s,handlebar,\
         bias_error_bf_x_g,bias_error_bf_y_g,bias_error_bf_z_g,bias_axes_covered\n",
    );
    let opt = |v: Option<f64>| v.map(|x| format!("{x:.4}")).unwrap_or_default();
    for r in all {
        for (method, o) in [("robust", &r.robust), ("paper", &r.paper)] {
            let e = o.error_axes_deg.map_or([None; 3], |a| a.map(Some));
            let b = o.bound_axes_deg.map_or([None; 3], |a| a.map(Some));
            let be = o.bias_error_bf_g.map_or([None; 3], |a| a.map(Some));
            out +=
                &format!(
                "{},{},{},{},{method},{:?},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}\n",
                r.scenario,
                r.variant,
                r.seed,
                r.calibratable && !r.handlebar,
                o.status,
                opt(o.error_deg),
                opt(e[0]),
                opt(e[1]),
                opt(e[2]),
                opt(o.bound_deg),
                opt(b[0]),
                opt(b[1]),
                opt(b[2]),
                opt(o.remaining_bias_g),
                opt(o.bias_bound_g),
                o.brakings,
                opt(o.speed_lag_s),
                o.handlebar,
                opt(be[0]),
                opt(be[1]),
                opt(be[2]),
                o.bias_axes_covered.map(|n| n.to_string()).unwrap_or_default(),
            );
        }
    }
    std::fs::write(path, out)
}

fn pick(r: &Ride, method: Method) -> &Outcome {
    if method == Method::Robust {
        &r.robust
    } else {
        &r.paper
    }
}

fn print_groups(all: &[Ride], method: Method, by_variant: bool) {
    let keys: Vec<&str> = if by_variant {
        variants().iter().map(|v| v.name).collect()
    } else {
        Scenario::names().to_vec()
    };
    for key in keys {
        let rides: Vec<&Ride> = all
            .iter()
            .filter(|r| (if by_variant { r.variant } else { r.scenario }) == key)
            .collect();
        let Some(first) = rides.first() else { continue };
        let rigid: Vec<&Outcome> = if by_variant {
            rides
                .iter()
                .filter(|r| r.calibratable && !r.handlebar)
                .map(|r| pick(r, method))
                .collect()
        } else {
            rides.iter().map(|r| pick(r, method)).collect()
        };
        let calibratable = by_variant || first.calibratable;
        let handlebar_truth = !by_variant && first.handlebar;
        let g = Group {
            name: key,
            method,
            rows: rigid,
            calibratable,
            handlebar_truth,
        };
        println!("{}", summary_line(&g));
    }
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let minutes: f64 = args.get(1).and_then(|a| a.parse().ok()).unwrap_or(15.0);
    let seeds: u64 = args.get(2).and_then(|a| a.parse().ok()).unwrap_or(8);
    println!(
        "veloframe accuracy benchmark: scenarios × variants × {seeds} seeds \
         ({SEED_STRIDE}·i + 1 to {SEED_STRIDE}·i + {seeds} for scenario i) × {minutes} min, \
         both methods"
    );
    println!("per ride: error° [about bike x y z] ±bound95 bias_g t_orient status");
    // Bad SETTINGS stop the run here, before minutes of simulating.
    for method in [Method::Robust, Method::Paper] {
        estimator_for(method);
    }
    let all = simulate_all(minutes, seeds);
    if let Err(e) = dump(&all) {
        eprintln!("DUMP: {e}");
    }
    let header = format!(
        "{:<16} {:<6} | {:>6} {:>6} | {:>5} {:>5} {:>5} | {:>5} | {:>6} {:>7} | {:>5} | {:>5} |",
        "group",
        "method",
        "worst",
        "median",
        "rms x",
        "rms y",
        "rms z",
        "cover",
        "cal w°",
        "cal b g",
        "calib",
        "hb"
    );
    for method in [Method::Robust, Method::Paper] {
        println!();
        println!("Per variant (rigid frame mounts only: no loose mount, no handlebar phone, braking seen)");
        println!("{header}");
        print_groups(&all, method, true);
        let rigid: Vec<&Outcome> = all
            .iter()
            .filter(|r| r.calibratable && !r.handlebar)
            .map(|r| {
                if method == Method::Robust {
                    &r.robust
                } else {
                    &r.paper
                }
            })
            .collect();
        let g = Group {
            name: "ALL rigid",
            method,
            rows: rigid,
            calibratable: true,
            handlebar_truth: false,
        };
        println!("{}", summary_line(&g));
        println!();
        println!("Per scenario (all variants)");
        println!("{header}");
        print_groups(&all, method, false);
        let hb: Vec<&Ride> = all.iter().filter(|r| r.handlebar).collect();
        let flagged = hb
            .iter()
            .filter(|r| {
                if method == Method::Robust {
                    r.robust.handlebar
                } else {
                    r.paper.handlebar
                }
            })
            .count();
        let false_flags = all
            .iter()
            .filter(|r| {
                !r.handlebar
                    && (if method == Method::Robust {
                        r.robust.handlebar
                    } else {
                        r.paper.handlebar
                    })
            })
            .count();
        let never = all
            .iter()
            .filter(|r| {
                !r.calibratable
                    && (if method == Method::Robust {
                        r.robust.status
                    } else {
                        r.paper.status
                    }) == Status::Calibrated
            })
            .count();
        println!(
            "handlebar phones flagged: {flagged}/{}; other rides flagged: {false_flags}/{}; loose mounts or rides without braking calibrated: {never}",
            hb.len(),
            all.len() - hb.len()
        );
    }
}
