//! The streaming estimator: samples in one at a time, estimate out at any time.
//!
//! [`Estimator::update`] reads as the list of steps one sample goes through: check it, keep it in
//! the ring, read the slow channels, feed the speed-event detectors (braking, constant speed), the
//! standstill and sway detectors, then the mount checks. Each detector owns its file; the accepted
//! events land in one [`Evidence`]; [`resolve`](super::resolve) turns the evidence into the
//! solution after every accepted event.

use std::collections::BTreeMap;

use super::acceleration::{LaggedMeans, Span, SpanCutter, LAGS_S};
use super::bias::{expected_specific_force, ConstantSpeedDetector};
use super::braking::{braking_vector, vectors_at_lags, BrakingCandidate, BrakingDetector};
use super::clock::Clock;
use super::evidence::{Evidence, SwayAmplitude};
use super::handlebar::{MountDiagnostics, View};
use super::reasons::{reasons, Inputs};
use super::remount::RemountWatch;
use super::resolve::{
    acc_bias_known_sf, resolve, Context, Resolved, Solution, CONFLICTS_FOR_NOT_RIGID,
};
use super::slope::{grade_sine, AltitudeFilter, AltitudeTrack, StretchGrade};
use super::solve::BrakingVector;
use super::speed::{SpeedTracker, SpeedUpdate};
use super::standstill::{StandstillDetector, StandstillRun};
use super::status::{Estimate, Event, EventCounts, EventKind, Rejection, Snapshot, Status};
use super::sway::{SwayAccumulator, SwayWindow};
use super::window::{window_stats, RecentImu};
use super::{Method, Settings};
use crate::error::Warnings;
use crate::frame::{roll_pitch_yaw_deg, rows, vec3, Mode, Vec3};
use crate::{Location, Result, Sample, Warning};

use crate::limits::{
    MAX_PLAUSIBLE_ACCELEROMETER_MPS2 as MAX_ACCELEROMETER_MPS2,
    MAX_PLAUSIBLE_GYROSCOPE_DPS as MAX_GYROSCOPE_DPS,
};

/// Running gyroscope mean is used as gyroscope bias (no standstill yet) after this much data, s.
const RUNNING_GYRO_BIAS_AFTER_S: f64 = 30.0;
/// The sample rate is judged after this much data, s.
const SAMPLE_RATE_AFTER_S: f64 = 1.0;
/// The acceleration fit enters the solution every this many spans.
const RESOLVE_EVERY_SPANS: u64 = 30;
/// Once there is a rotation, the sway enters the solution every this many accepted windows (12 s
/// of pedalling at the default 3-s window): one window adds a small share of the evidence, and a
/// resolve after each one took about a tenth of the estimator's time. Every other event still
/// resolves at once.
const RESOLVE_EVERY_SWAY_WINDOWS: u64 = 4;

/// The slow channels: cadence and pressure as last seen.
#[derive(Debug, Clone)]
struct Channels {
    cadence_rpm: f64,
    cadence_time_s: f64,
    cadence_seen: bool,
    pressure_seen: bool,
}

/// Running sums over every sample (long-run gravity direction, running gyroscope bias) and the
/// standstills' gyroscope.
#[derive(Debug, Clone, Default)]
struct Sums {
    acc: Vec3,
    gyro: Vec3,
    n: f64,
    standstill_gyro: Vec3,
    standstill_weight: f64,
}

/// Every event seen, and the counts behind `Estimate::events`.
#[derive(Debug, Clone, Default)]
struct EventLog {
    events: Vec<Event>,
    rejections: BTreeMap<Rejection, u64>,
    braking_rejected_at_detection: u64,
    constant_speed_events: u64,
    standstills: u64,
}

impl EventLog {
    /// Logs an event whose times are the estimator's (`clock`); the log holds the caller's.
    fn add(&mut self, mut event: Event, rejection: Option<Rejection>, clock: &Clock) -> usize {
        if let Some(key) = rejection {
            *self.rejections.entry(key).or_insert(0) += 1;
        }
        event.start_s = clock.user(event.start_s);
        event.end_s = clock.user(event.end_s);
        self.events.push(event);
        self.events.len() - 1
    }

    fn reject(&mut self, mut event: Event, key: Rejection, reason: String, clock: &Clock) {
        event.reason = Some(reason);
        self.add(event, Some(key), clock);
    }
}

/// The streaming mounting and bias estimator. See the module docs of [`crate::estimate`].
#[derive(Debug, Clone)]
pub struct Estimator {
    settings: Settings,
    /// Sample times as the estimator counts them (whole microseconds from the first sample).
    clock: Clock,
    recent: RecentImu,
    speed: SpeedTracker,
    braking: BrakingDetector,
    constant_speed: ConstantSpeedDetector,
    spans: SpanCutter,
    sway: SwayAccumulator,
    standstill: StandstillDetector,
    altitude: AltitudeFilter,
    /// The raw barometric altitudes of the last seconds, for the spans' grades.
    altitude_track: AltitudeTrack,
    remount: RemountWatch,
    evidence: Evidence,
    log: EventLog,
    channels: Channels,
    sums: Sums,
    history: Vec<Snapshot>,
    history_interval_s: f64,
    next_history_s: f64,
    solution: Solution,
    first_time_s: Option<f64>,
    last_time_s: f64,
    samples_seen: u64,
    samples_rejected: u64,
    warnings: Warnings,
    time_to_orientation_s: Option<f64>,
    time_to_bias_s: Option<f64>,
    /// Conflicts of the fit with the brakings so far (each restarted the evidence but the last).
    conflicts: u32,
}

impl Estimator {
    /// A new estimator; fails when a setting is out of range.
    pub fn new(settings: Settings) -> Result<Estimator> {
        settings.validate()?;
        Ok(Estimator {
            clock: Clock::default(),
            recent: RecentImu::new(settings.buffer_capacity()),
            sway: SwayAccumulator::new(settings.sway_capacity()),
            history: Vec::with_capacity(settings.history_max_snapshots.min(65_536)),
            history_interval_s: settings.history_interval_s,
            speed: SpeedTracker::default(),
            braking: BrakingDetector::default(),
            constant_speed: ConstantSpeedDetector::default(),
            spans: SpanCutter::default(),
            standstill: StandstillDetector::default(),
            altitude: AltitudeFilter::default(),
            altitude_track: AltitudeTrack::default(),
            remount: RemountWatch::default(),
            evidence: Evidence::new(),
            log: EventLog {
                events: Vec::with_capacity(1024),
                ..EventLog::default()
            },
            channels: Channels {
                cadence_rpm: 0.0,
                cadence_time_s: f64::NEG_INFINITY,
                cadence_seen: false,
                pressure_seen: false,
            },
            sums: Sums::default(),
            next_history_s: f64::NEG_INFINITY,
            solution: Solution::default(),
            first_time_s: None,
            last_time_s: f64::NEG_INFINITY,
            samples_seen: 0,
            samples_rejected: 0,
            warnings: Warnings::default(),
            time_to_orientation_s: None,
            time_to_bias_s: None,
            conflicts: 0,
            settings,
        })
    }

    /// The settings in use.
    pub fn settings(&self) -> &Settings {
        &self.settings
    }

    /// Forgets everything seen (same settings).
    pub fn reset(&mut self) {
        if let Ok(fresh) = Estimator::new(self.settings.clone()) {
            *self = fresh;
        }
    }

    /// Feeds many samples in order.
    pub fn update_batch(&mut self, samples: &[Sample]) {
        for s in samples {
            self.update(s);
        }
    }

    /// Every detected event, accepted or rejected, in order of detection.
    pub fn events(&self) -> &[Event] {
        &self.log.events
    }

    /// Snapshots of the estimate over time (at most every `history_interval_s`, bounded).
    pub fn history(&self) -> &[Snapshot] {
        &self.history
    }

    /// Feeds one sample. Never panics; unusable samples are counted and skipped.
    pub fn update(&mut self, sample: &Sample) {
        self.samples_seen += 1;
        let sample = &Sample {
            time_s: self.clock.internal(sample.time_s),
            ..*sample
        };
        if !self.accept_sample(sample) {
            return;
        }
        let t = sample.time_s;
        let (acc, gyro) = (vec3(sample.accelerometer_mps2), vec3(sample.gyroscope_dps));
        self.keep(sample, acc, gyro);
        self.watch_mounting(t);
        self.read_channels(sample);
        self.detect_speed_events(t, sample.speed_mps);
        let speed_now = self.speed.current_mps(t, self.settings.speed_timeout_s);
        self.detect_standstill(sample, speed_now);
        self.detect_sway(sample, speed_now);
        if self.solution.rotation.is_some() {
            self.check_handlebar(t, acc, gyro, speed_now);
        }
        self.record(t);
    }

    /// Sample checks: finite, time increasing, within any sensor's range; a gap restarts the
    /// windows.
    #[inline]
    fn accept_sample(&mut self, sample: &Sample) -> bool {
        let t = sample.time_s;
        // One comparison per value on the common path: a NaN or an infinity fails `≤` as well.
        let within = |v: &[f64; 3], max: f64| v.iter().all(|x| x.abs() <= max);
        let usual = t.is_finite()
            && t > self.last_time_s
            && within(&sample.accelerometer_mps2, MAX_ACCELEROMETER_MPS2)
            && within(&sample.gyroscope_dps, MAX_GYROSCOPE_DPS);
        if !usual && !self.classify_unusual(sample) {
            return false;
        }
        self.first_time_s.get_or_insert(t);
        if self.last_time_s.is_finite() && t - self.last_time_s > self.settings.max_time_gap_s {
            let gap = t - self.last_time_s;
            self.time_gap(t, gap);
        }
        self.last_time_s = t;
        true
    }

    /// The checks of [`Self::accept_sample`] one by one, for a sample that failed one of them:
    /// rejects it with the first reason that applies (false), or accepts it (true).
    #[cold]
    fn classify_unusual(&mut self, sample: &Sample) -> bool {
        let t = sample.time_s;
        let values = || {
            sample
                .accelerometer_mps2
                .iter()
                .chain(sample.gyroscope_dps.iter())
        };
        if !(t.is_finite() && values().all(|v| v.is_finite())) {
            self.reject_sample(
                "bad_number",
                "sample with a value that is not a number",
                sample,
            );
            return false;
        }
        if t <= self.last_time_s {
            let message = "sample time not after the previous sample";
            self.reject_sample("time_not_increasing", message, sample);
            return false;
        }
        let out_of_range = sample
            .accelerometer_mps2
            .iter()
            .any(|v| v.abs() > MAX_ACCELEROMETER_MPS2)
            || sample
                .gyroscope_dps
                .iter()
                .any(|v| v.abs() > MAX_GYROSCOPE_DPS);
        if out_of_range {
            self.reject_sample("out_of_range", "IMU value beyond any sensor range", sample);
            return false;
        }
        true
    }

    #[inline]
    fn keep(&mut self, sample: &Sample, acc: Vec3, gyro: Vec3) {
        self.recent.push(sample.time_s, acc, gyro);
        self.sums.acc += acc;
        self.sums.gyro += gyro;
        self.sums.n += 1.0;
    }

    fn read_channels(&mut self, sample: &Sample) {
        let t = sample.time_s;
        if let Some(p) = sample.pressure_pa {
            let tau = self.settings.altitude_time_constant_s;
            if let Some(altitude_m) = self.altitude.update(t, p, tau) {
                self.altitude_track.push(t, altitude_m);
                self.channels.pressure_seen = true;
            } else {
                let message = "barometric pressure not finite or outside 20–120 kPa, ignored";
                self.warn("bad_pressure", message, t, p);
            }
        }
        if let Some(c) = sample.cadence_rpm {
            if c.is_finite() && c >= 0.0 {
                self.channels.cadence_rpm = c;
                self.channels.cadence_time_s = t;
                self.channels.cadence_seen = true;
            } else {
                self.warn(
                    "bad_cadence",
                    "cadence not finite or negative, ignored",
                    t,
                    c,
                );
            }
        }
        if let Some(v) = sample.speed_mps {
            if !(v.is_finite() && v >= 0.0) {
                self.warn("bad_speed", "speed not finite or negative, ignored", t, v);
            }
        }
    }

    fn detect_speed_events(&mut self, t: f64, speed_mps: Option<f64>) {
        let timeout = self.settings.speed_timeout_s;
        let altitude = self.altitude.altitude_m();
        let Some(update) = self.speed.update(t, speed_mps, altitude, timeout) else {
            return;
        };
        if let Some(c) = self.braking.on_update(update, &self.settings) {
            self.evaluate_braking(c);
        }
        if let Some(c) = self.constant_speed.on_update(update, &self.settings) {
            self.evaluate_constant_speed(c.start, c.end);
        }
        if let Some(span) = self.spans.on_update(update) {
            self.evaluate_span(&span);
        }
        self.fit_ready_spans();
    }

    /// Queues a speed-change span for the acceleration fit with the accelerometer at every lag.
    fn evaluate_span(&mut self, span: &Span) {
        let gyro_bias = self.gyro_bias();
        let mut means = [LaggedMeans::default(); LAGS_S.len()];
        for (m, lag) in means.iter_mut().zip(LAGS_S) {
            let Some(w) = window_stats(
                &self.recent,
                span.start_s - lag,
                span.end_s - lag,
                gyro_bias,
            ) else {
                return;
            };
            *m = LaggedMeans {
                specific_force_mps2: w.mean_accelerometer_mps2,
                rate_dps: w.mean_rate_dps,
                attitude_deg: w.mean_attitude_deg,
                rate_outer_dps2: w.mean_rate_outer_dps2,
            };
        }
        self.evidence.acceleration.queue(*span, means);
    }

    /// Fits the queued spans that the barometer has read past, with their grades; the solution
    /// follows every [`RESOLVE_EVERY_SPANS`] spans (the other events resolve at once).
    fn fit_ready_spans(&mut self) {
        let ended_by_s = self.last_time_s - self.altitude_track.margin_s();
        while let Some((span, means)) = self.evidence.acceleration.pop_ready(ended_by_s) {
            let grades = self.span_grades(&span);
            let gravity = self.gravity_sf();
            let fit = &mut self.evidence.acceleration;
            let added = fit.add(&span, &means, &gravity, &grades);
            if added && fit.spans % RESOLVE_EVERY_SPANS == 0 && self.solution.rotation.is_some() {
                self.resolve();
            }
        }
    }

    /// The barometric grade under a span's accelerometer window at each lag (the accelerometer at
    /// `t − lag` goes with the speed at `t`, and so does the altitude at `t − lag`).
    fn span_grades(&self, span: &Span) -> [Option<StretchGrade>; LAGS_S.len()] {
        let distance_m = span.speed_mps * (span.end_s - span.start_s);
        let max_grade = self.settings.max_road_grade;
        LAGS_S.map(|lag| {
            let (start_s, end_s) = (span.start_s - lag, span.end_s - lag);
            self.altitude_track
                .grade(start_s, end_s, distance_m, max_grade)
        })
    }

    /// Long-run mean accelerometer, sensor frame (≈ +g up).
    fn gravity_sf(&self) -> Vec3 {
        if self.sums.n > 0.0 {
            self.sums.acc / self.sums.n
        } else {
            Vec3::z()
        }
    }

    fn detect_standstill(&mut self, sample: &Sample, speed_now: Option<f64>) {
        let s = &self.settings;
        let still_wheel = speed_now.map(|v| v == 0.0).unwrap_or(true);
        if let Some(run) = self.standstill.push(
            sample.time_s,
            &sample.accelerometer_mps2,
            &sample.gyroscope_dps,
            still_wheel,
            s.standstill_block_s,
            s.standstill_max_gyroscope_std_dps,
            s.standstill_max_accelerometer_std_mps2,
        ) {
            self.finish_standstill(run);
        }
    }

    /// Pedalling windows (with a cadence channel: cadence above the minimum; without one, every
    /// riding window, analysed at the strongest spectral line — cadence 0 marks that).
    fn detect_sway(&mut self, sample: &Sample, speed_now: Option<f64>) {
        let s = &self.settings;
        let t = sample.time_s;
        let c = &self.channels;
        let cadence = if t - c.cadence_time_s <= s.cadence_timeout_s {
            c.cadence_rpm
        } else {
            0.0
        };
        let first = self.first_time_s.unwrap_or(t);
        let no_cadence_channel = !c.cadence_seen && t - first >= s.cadence_timeout_s;
        let fast_enough = |default| {
            speed_now
                .map(|v| v >= s.sway_min_speed_mps)
                .unwrap_or(default)
        };
        let pedalling = (cadence >= s.sway_min_cadence_rpm && fast_enough(true))
            || (no_cadence_channel && fast_enough(false));
        if !pedalling {
            self.sway.restart();
            return;
        }
        let window = s.sway_window_s;
        let acc = &sample.accelerometer_mps2;
        if let Some(w) = self
            .sway
            .push(t, acc, &sample.gyroscope_dps, cadence, window)
        {
            self.evaluate_sway(w);
        }
    }

    fn record(&mut self, t: f64) {
        if t >= self.next_history_s {
            self.record_history(t);
        }
        let first = self.first_time_s.unwrap_or(t);
        if self.solution.rotation.is_some() && self.time_to_orientation_s.is_none() {
            self.time_to_orientation_s = Some(t - first);
        }
        if self.time_to_bias_s.is_none() && self.solution.acc_bias_known_bf.iter().all(|k| *k) {
            self.time_to_bias_s = Some(t - first);
        }
    }

    /// Bike-frame accelerometer (bias removed, m/s²) and gyroscope (bias removed, deg/s) of a
    /// sample; the rotation is the identity until the orientation is known.
    pub fn correct(&self, sample: &Sample) -> ([f64; 3], [f64; 3]) {
        let acc = vec3(sample.accelerometer_mps2) - self.solution.acc_bias_sf;
        let gyro = vec3(sample.gyroscope_dps) - self.gyro_bias();
        let (a, g) = match &self.solution.rotation {
            Some(r) => (r * acc, r * gyro),
            None => (acc, gyro),
        };
        ([a.x, a.y, a.z], [g.x, g.y, g.z])
    }

    /// A snapshot of everything known now.
    pub fn estimate(&self) -> Estimate {
        let sol = &self.solution;
        let gyro_bias = self.gyro_bias();
        let details = reasons(&Inputs {
            settings: &self.settings,
            solution: sol,
            evidence: &self.evidence,
            has_speed: self.speed.has_sensor(),
            cadence_seen: self.channels.cadence_seen,
            pressure_seen: self.channels.pressure_seen,
            sample_rate_hz: self.sample_rate_hz(),
            brakings_rejected: self.log.braking_rejected_at_detection,
        });
        Estimate {
            status: sol.status,
            reasons: details.iter().map(|r| r.message.clone()).collect(),
            reason_details: details,
            mode: if sol.is_2d { Mode::TwoD } else { Mode::ThreeD },
            method: self.settings.method,
            rotation_sf_to_bf: sol.rotation.as_ref().map(rows),
            roll_pitch_yaw_deg: sol.rotation.as_ref().map(roll_pitch_yaw_deg),
            mounting_angle_2d_deg: sol.angle_2d_deg,
            orientation_uncertainty_deg: sol.uncertainty_deg,
            orientation_bound_95_deg: sol.bound_deg,
            orientation_bound_95_axes_deg: sol.bound_axes_deg,
            acc_bias_bound_95_mps2: sol.acc_bias_bound_sf,
            // On a mount found not rigid the steering signature means nothing.
            turns_with_handlebar: self.evidence.handlebar.turns_with_handlebar
                && sol.not_rigid.is_none(),
            acc_bias_sf_mps2: [sol.acc_bias_sf.x, sol.acc_bias_sf.y, sol.acc_bias_sf.z],
            gyro_bias_sf_dps: [gyro_bias.x, gyro_bias.y, gyro_bias.z],
            acc_bias_known: acc_bias_known_sf(sol),
            events: self.event_counts(),
            time_to_orientation_s: self.time_to_orientation_s,
            time_to_bias_s: self.time_to_bias_s,
            speed_lag_s: (self.settings.method == Method::Robust)
                .then(|| self.evidence.acceleration.found_lag_s())
                .flatten(),
            samples_seen: self.samples_seen,
            samples_rejected: self.samples_rejected,
            warnings: self.warnings_now(),
        }
    }

    fn warnings_now(&self) -> Vec<Warning> {
        let mut warnings = self.warnings.clone().into_vec();
        if self.sums.standstill_weight == 0.0 && self.sums.n > 0.0 {
            warnings.push(Warning {
                code: "no_standstill".into(),
                message: "no standstill yet: gyroscope bias is the running mean of the gyroscope"
                    .into(),
                count: 1,
                first_locations: Vec::new(),
            });
        }
        warnings
    }

    /// Mean IMU sample rate so far, Hz, once a second of data was seen.
    fn sample_rate_hz(&self) -> Option<f64> {
        let span = self.last_time_s - self.first_time_s?;
        (span >= SAMPLE_RATE_AFTER_S && self.sums.n > 1.0).then(|| (self.sums.n - 1.0) / span)
    }

    fn event_counts(&self) -> EventCounts {
        let mut rejections = self.log.rejections.clone();
        let accepted = self.evidence.accepted_brakings as u64;
        let outliers = self.evidence.brakings.len() as u64 - accepted;
        if outliers > 0 {
            rejections.insert(Rejection::BrakingOutlier, outliers);
        }
        EventCounts {
            braking_accepted: accepted,
            braking_rejected: self.log.braking_rejected_at_detection + outliers,
            sway_windows: self.evidence.sway_windows,
            constant_speed_events: self.log.constant_speed_events,
            standstills: self.log.standstills,
            rejections,
        }
    }

    fn gyro_bias(&self) -> Vec3 {
        let s = &self.sums;
        let span = self.last_time_s - self.first_time_s.unwrap_or(self.last_time_s);
        if s.standstill_weight > 0.0 {
            s.standstill_gyro / s.standstill_weight
        } else if s.n > 0.0 && span >= RUNNING_GYRO_BIAS_AFTER_S {
            s.gyro / s.n
        } else {
            Vec3::zeros()
        }
    }

    fn reject_sample(&mut self, code: &str, message: &str, sample: &Sample) {
        self.samples_rejected += 1;
        let value = format!(
            "t={} acc={:?} gyro={:?}",
            self.clock.user(sample.time_s),
            sample.accelerometer_mps2,
            sample.gyroscope_dps
        );
        self.push_warning(code, message, value);
    }

    fn warn(&mut self, code: &str, message: &str, time_s: f64, value: f64) {
        let t = self.clock.user(time_s);
        self.push_warning(code, message, format!("t={t} value={value}"));
    }

    fn push_warning(&mut self, code: &str, message: &str, value: String) {
        let location = Location {
            source: "estimator input".into(),
            line: Some(self.samples_seen),
            column: None,
            value: Some(value),
        };
        self.warnings.add(code, || message.to_string(), location);
    }

    fn time_gap(&mut self, t: f64, gap_s: f64) {
        let message =
            "time gap between samples longer than max_time_gap_s: event windows restarted";
        let at = self.clock.user(t);
        self.push_warning("time_gap", message, format!("t={at} gap={gap_s:.3} s"));
        self.braking.restart();
        self.constant_speed.restart();
        self.sway.restart();
        self.speed.restart();
        self.spans.restart();
        if let Some(run) = self.standstill.restart() {
            self.finish_standstill(run);
        }
        self.evidence.handlebar.restart_block();
    }

    fn evaluate_braking(&mut self, c: BrakingCandidate) {
        let gb = self.gyro_bias();
        // A late speedometer (GPS) sees the braking late: take the accelerometer where it was.
        // (The paper's method stays the paper's: no lag.)
        let lag_index = match self.settings.method {
            Method::Robust => self.evidence.acceleration.lag_index(),
            Method::Paper => 0,
        };
        let lag = LAGS_S[lag_index];
        let lagged = BrakingCandidate {
            steady_start_s: c.steady_start_s - lag,
            start_s: c.start_s - lag,
            end_s: c.end_s - lag,
            ..c
        };
        let outcome = braking_vector(&self.recent, &lagged, gb, &self.settings);
        let mut event = Event {
            kind: EventKind::Braking,
            start_s: c.start_s,
            end_s: c.end_s,
            accepted: false,
            reason: None,
            vector_sf: outcome.vector.map(|a| [a.x, a.y, a.z]),
        };
        match (outcome.rejection, outcome.vector) {
            (None, Some(a)) => {
                event.accepted = true;
                let index = self.log.add(event, None, &self.clock);
                // Only the robust method follows the lag.
                let at_lags = match self.settings.method {
                    Method::Robust => vectors_at_lags(&self.recent, &c, gb, (lag_index, a)),
                    Method::Paper => Default::default(),
                };
                self.evidence.add_braking(BrakingVector {
                    deceleration_sf: a,
                    event_index: index,
                    at_lags,
                });
                self.resolve();
            }
            (rejection, _) => {
                let (key, reason) =
                    rejection.unwrap_or((Rejection::BrakingWithoutVector, String::new()));
                self.log.braking_rejected_at_detection += 1;
                self.log.reject(event, key, reason, &self.clock);
            }
        }
    }

    fn evaluate_constant_speed(&mut self, start: SpeedUpdate, end: SpeedUpdate) {
        let s = &self.settings;
        // The low-passed altitude lags by about its time constant: take the accelerometer over
        // the same lagged span so that slope and specific force belong together.
        let lag = if self.channels.pressure_seen {
            s.altitude_time_constant_s
        } else {
            0.0
        };
        let stats = window_stats(
            &self.recent,
            start.time_s - lag,
            end.time_s - lag,
            self.gyro_bias(),
        );
        let mut event = Event {
            kind: EventKind::ConstantSpeed,
            start_s: start.time_s,
            end_s: end.time_s,
            accepted: false,
            reason: None,
            vector_sf: None,
        };
        let Some(stats) = stats else {
            let key = Rejection::ConstantSpeedLongerThanBuffer;
            self.log.reject(event, key, key.name().into(), &self.clock);
            return;
        };
        let m = stats.mean_accelerometer_mps2;
        event.vector_sf = Some([m.x, m.y, m.z]);
        let turn = stats.mean_rate_dps.norm();
        if turn > s.constant_speed_max_turn_rate_dps {
            self.log.reject(
                event,
                Rejection::Turning,
                format!("turning ({turn:.1} °/s)"),
                &self.clock,
            );
            return;
        }
        let (Some(h0), Some(h1)) = (start.altitude_m, end.altitude_m) else {
            let key = Rejection::NoBarometer;
            self.log.reject(event, key, key.name().into(), &self.clock);
            return;
        };
        let Some(grade) = grade_sine(start.distance_m, h0, end.distance_m, h1, s.max_road_grade)
        else {
            let key = Rejection::ImplausibleGrade;
            self.log.reject(event, key, key.name().into(), &self.clock);
            return;
        };
        let duration = end.time_s - start.time_s;
        let longitudinal = (end.speed_mps - start.speed_mps) / duration;
        let expected = expected_specific_force(longitudinal, grade);
        let rotation = self.solution.rotation;
        let beta = s.bias_gain_beta;
        self.evidence
            .bias
            .add_constant_speed(m, expected, duration, rotation.as_ref(), beta);
        self.log.constant_speed_events += 1;
        event.accepted = true;
        self.log.add(event, None, &self.clock);
        self.resolve();
    }

    fn evaluate_sway(&mut self, w: SwayWindow) {
        let s = &self.settings;
        let turn = (w.mean_gyroscope_dps - self.gyro_bias()).norm();
        let event = Event {
            kind: EventKind::SwayWindow,
            start_s: w.start_s,
            end_s: w.end_s,
            accepted: false,
            reason: None,
            vector_sf: None,
        };
        if turn > s.sway_max_turn_rate_dps {
            self.log.reject(
                event,
                Rejection::Turning,
                format!("turning ({turn:.1} °/s)"),
                &self.clock,
            );
            return;
        }
        if w.cadence_variation > s.sway_max_cadence_variation {
            let percent = 100.0 * w.cadence_variation;
            let reason = format!("cadence not steady (varies by {percent:.0} %)");
            self.log
                .reject(event, Rejection::CadenceNotSteady, reason, &self.clock);
            return;
        }
        let amplitude = SwayAmplitude { re: w.re, im: w.im };
        self.evidence
            .add_sway(amplitude, w.start_s, w.end_s - w.start_s);
        let axis = match s.method {
            Method::Paper => self.paper_sway_axis(w.sway_paper),
            Method::Robust => principal_axis(&amplitude),
        };
        self.log.add(
            Event {
                accepted: true,
                vector_sf: axis.map(|a| [a.x, a.y, a.z]),
                ..event
            },
            None,
            &self.clock,
        );
        let rotation = self.solution.rotation;
        let eta = self.settings.bias_gain_eta;
        self.evidence.bias.add_pedalling(
            w.mean_accelerometer_mps2,
            w.end_s - w.start_s,
            rotation.as_ref(),
            eta,
        );
        let every = RESOLVE_EVERY_SWAY_WINDOWS;
        if self.solution.rotation.is_none() || self.evidence.sway_windows % every == 0 {
            self.resolve();
        }
    }

    /// Paper eq. 6 vector (the paper's "tip-steer"), sign-aligned with the running sum.
    fn paper_sway_axis(&mut self, ts: Vec3) -> Option<Vec3> {
        if ts.norm() == 0.0 {
            return None;
        }
        let mut unit = ts.normalize();
        if unit.dot(&self.evidence.paper_sway_sum) < 0.0 {
            unit = -unit;
        }
        self.evidence.paper_sway_sum += unit;
        Some(unit)
    }

    fn finish_standstill(&mut self, run: StandstillRun) {
        if run.end_s - run.start_s < self.settings.standstill_min_duration_s {
            return;
        }
        let g = run.mean_gyroscope_dps;
        self.sums.standstill_gyro += g * run.samples;
        self.sums.standstill_weight += run.samples;
        self.log.standstills += 1;
        let event = Event {
            kind: EventKind::Standstill,
            start_s: run.start_s,
            end_s: run.end_s,
            accepted: true,
            reason: None,
            vector_sf: Some([g.x, g.y, g.z]),
        };
        self.log.add(event, None, &self.clock);
    }

    #[inline]
    fn watch_mounting(&mut self, t: f64) {
        if let Some(angle) = self
            .remount
            .check(t, self.sums.acc, self.sums.n, &self.settings)
        {
            let at = self.clock.user(t);
            self.restart_evidence(format!("t={at:.1} gravity moved by {angle:.0}°"), 0);
        }
    }

    /// A remount: the evidence restarts, keeping the brakings from `keep_from` on.
    fn restart_evidence(&mut self, note: String, keep_from: usize) {
        let message = "the sensor's orientation changed (remounted): calibration restarted";
        self.push_warning("mounting_changed", message, note);
        let dropped = self.evidence.restart(keep_from);
        let before = Rejection::BeforeRemount;
        for v in &dropped {
            if let Some(e) = self.log.events.get_mut(v.event_index) {
                e.accepted = false;
                e.reason = Some(before.name().into());
            }
        }
        *self.log.rejections.entry(before).or_insert(0) += dropped.len() as u64;
        self.log.braking_rejected_at_detection += dropped.len() as u64;
        for v in &self.evidence.brakings {
            if let Some(e) = self.log.events.get_mut(v.event_index) {
                e.accepted = true;
                e.reason = None;
            }
        }
        self.sums.acc = self.remount.recent_gravity();
        self.sums.n = 1.0;
        self.remount.restart_from(self.sums.acc, self.sums.n);
        self.solution.status = Status::Uncalibrated;
        self.braking.restart();
        self.constant_speed.restart();
        self.sway.restart();
        self.resolve();
    }

    fn check_handlebar(&mut self, t: f64, acc: Vec3, gyro: Vec3, speed: Option<f64>) {
        let Some(block) = self.evidence.handlebar.push(t, acc, gyro) else {
            return;
        };
        let Some(view) = self.mount_view() else {
            return;
        };
        // The lateral-wander test needs an accurate rotation: robust method only (the paper's
        // lateral axis can be several degrees off, which this test would take for wander).
        let judge = self.settings.method == Method::Robust;
        let changed = self
            .evidence
            .handlebar
            .add_block(block, &view, speed, &self.settings, judge);
        if changed {
            self.resolve();
        }
    }

    /// Diagnostics of the handlebar / rigidity regression.
    pub fn mount_diagnostics(&self) -> MountDiagnostics {
        match self.mount_view() {
            Some(view) => self.evidence.handlebar.diagnostics(&view),
            None => self.evidence.handlebar.diagnostics_unseen(),
        }
    }

    /// The current solution as the mount checks see it (once there is a rotation).
    fn mount_view(&self) -> Option<View> {
        Some(View {
            rotation: self.solution.rotation?,
            acc_bias_sf: self.solution.acc_bias_sf,
            gyro_bias_sf: self.gyro_bias(),
        })
    }

    fn record_history(&mut self, t: f64) {
        if self.history.len() >= self.settings.history_max_snapshots {
            // Keep every other snapshot and halve the rate: memory stays bounded.
            let mut keep = 0;
            for i in (0..self.history.len()).step_by(2) {
                self.history.swap(keep, i);
                keep += 1;
            }
            self.history.truncate(keep);
            self.history_interval_s *= 2.0;
        }
        let sol = &self.solution;
        let g = self.gyro_bias();
        self.history.push(Snapshot {
            time_s: self.clock.user(t),
            rotation_sf_to_bf: sol.rotation.as_ref().map(rows),
            roll_pitch_yaw_deg: sol.rotation.as_ref().map(roll_pitch_yaw_deg),
            acc_bias_sf_mps2: [sol.acc_bias_sf.x, sol.acc_bias_sf.y, sol.acc_bias_sf.z],
            gyro_bias_sf_dps: [g.x, g.y, g.z],
            status: sol.status,
        });
        self.next_history_s = t + self.history_interval_s;
    }

    /// Recomputes the rotation, biases and status from all accepted events.
    fn resolve(&mut self) {
        let gravity_sf = self.gravity_sf();
        let ctx = Context {
            settings: &self.settings,
            gravity_sf,
            pressure_seen: self.channels.pressure_seen,
            rate_ok: self
                .sample_rate_hz()
                .is_none_or(|r| r >= self.settings.min_sample_rate_hz),
            was_calibrated: self.solution.status == Status::Calibrated,
        };
        let dirty = self.evidence.forward_dirty;
        match resolve(&mut self.evidence, &ctx) {
            Resolved::Solution(sol) => {
                self.solution = *sol;
                if dirty {
                    self.mark_braking_outliers();
                }
            }
            Resolved::Remounted { keep_from } => {
                let t = self.evidence.brakings[keep_from].event_index;
                let start = self.log.events.get(t).map(|e| e.start_s).unwrap_or(0.0);
                let last = self.clock.user(self.last_time_s);
                let note = format!("t={last:.1} brakings since t={start:.1} point elsewhere");
                self.mark_braking_outliers();
                self.restart_evidence(note, keep_from);
            }
            Resolved::Conflict { angle_deg } => {
                self.conflicts += 1;
                if self.conflicts >= CONFLICTS_FOR_NOT_RIGID {
                    self.evidence.conflicts_again = Some(format!(
                        "mount not rigid: the speed changes and the brakings point {angle_deg:.0}° \
                         apart again after a restart"
                    ));
                    self.resolve();
                    return;
                }
                let last = self.clock.user(self.last_time_s);
                let note = format!(
                    "t={last:.1} the speed changes and the brakings point {angle_deg:.0}° apart"
                );
                self.restart_evidence(note, self.evidence.brakings.len());
            }
        }
    }

    fn mark_braking_outliers(&mut self) {
        let Some(f) = &self.evidence.forward else {
            return;
        };
        for (v, outlier) in self.evidence.brakings.iter().zip(&f.outlier) {
            if let Some(e) = self.log.events.get_mut(v.event_index) {
                e.accepted = !outlier;
                e.reason = outlier.then(|| "outlier against the consensus of brakings".into());
            }
        }
    }
}

/// Principal axis of a window's sway (power iteration from the larger part).
fn principal_axis(w: &SwayAmplitude) -> Option<Vec3> {
    let m = w.matrix();
    let mut a = if w.re.norm() >= w.im.norm() {
        w.re
    } else {
        w.im
    };
    for _ in 0..8 {
        let next = m * a;
        if next.norm() == 0.0 {
            break;
        }
        a = next.normalize();
    }
    (a.norm() > 0.0).then(|| a.normalize())
}
