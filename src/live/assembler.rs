//! [`LiveAssembler`]: merges live sources onto one timeline of [`Sample`]s.
//!
//! - **Rows come from one IMU**: the veloframe IMU profile (device timestamps mapped onto the
//!   receive clock), a Thingy:52's raw data (receive times) or the phone's motion sensors
//!   (`devicemotion` events or Generic Sensor API readings, event times). The first IMU source to
//!   deliver drives the rows; another one is rejected (reason `not_row_source`) until the driving
//!   source has been silent for [`LiveSettings::row_source_takeover_s`].
//! - **Speed, cadence and pressure attach to the next row**: a value received at time `t` goes
//!   into the first row with `time_s ≥ t` as `Some(..)`; rows without a new value carry `None`.
//!   A newer value that arrives before the older one found a row replaces it (counted as
//!   `superseded`).
//! - **Gaps** (lost veloframe frames, a device restart, receive-timed rows further apart than
//!   [`LiveSettings::receive_gap_s`]) become [`GapMarker`]s and a `samples_lost`/`time_gap`
//!   [`Warning`].
//! - **Reconnects** do not reset anything: a source that disappears and comes back continues with
//!   its decoder state (the CSC trackers resynchronise if too much time passed; the IMU decoder
//!   counts the frames it missed).
//! - Row times are kept strictly increasing: a row not later than the previous one is moved 1 µs
//!   after it and counted in [`LiveStatus::clock_adjustments`].

use super::csc::{ChannelNote, CscDecoder, SpeedCadenceSettings, SpeedCadenceUpdate};
use super::cycling_power::CyclingPowerDecoder;
use super::held_rows::{Attached, Channel, HeldRows};
use super::veloframe_imu::VeloframeImuDecoder;
use super::{bytes, environmental, thingy, SourceKind};
use crate::error::Warnings;
use crate::{Error, Location, Result, Sample, Warning};
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, VecDeque};

/// Label of the phone's motion sensors through `devicemotion` events in the status.
pub const DEVICE_MOTION_SOURCE: &str = "DeviceMotionEvent";
/// Label of the phone's motion sensors through the Generic Sensor API (`Accelerometer` and
/// `Gyroscope`) in the status.
pub const GENERIC_SENSOR_SOURCE: &str = "Generic Sensor API";
/// Label of the phone's GNSS speed in the status.
pub const GEOLOCATION_SOURCE: &str = "Geolocation";

/// Receive times kept per source to measure its rate.
const RATE_WINDOW: usize = 64;

/// Settings of a [`LiveAssembler`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LiveSettings {
    /// Wheel circumference, plausibility limits and decay timeout for CSC and Cycling Power.
    pub speed_cadence: SpeedCadenceSettings,
    /// Negate the Thingy:52 raw accelerometer to get specific force (the firmware sends the
    /// gravity direction; see [`super::thingy`]). Default true.
    pub negate_thingy_accelerometer: bool,
    /// Largest drift of a veloframe IMU's clock against the receive clock that the clock mapping
    /// follows, parts per million. Default 200.
    pub device_clock_drift_ppm: f64,
    /// Receive-timed rows (Thingy, phone) further apart than this many seconds are reported as a
    /// gap. Default 0.25 s.
    pub receive_gap_s: f64,
    /// Phone GNSS speed is used only when no wheel revolution data (CSC or Cycling Power, moving
    /// or not) arrived within this many seconds. Default 5 s.
    pub geolocation_holdoff_s: f64,
    /// After the row-driving IMU has been silent this long (s), another IMU may take over.
    /// Default 2 s.
    pub row_source_takeover_s: f64,
    /// Most gap markers kept in the status (later ones are still counted). Default 1000.
    pub max_gap_markers: usize,
    /// Once a wheel or crank sensor (CSC, Cycling Power) has delivered, rows are held open this
    /// many seconds of receive time so that speeds and cadences land on the row of their mapped
    /// event time, as a ride file holds them (see [`super::held_rows`]); [`LiveAssembler::flush`]
    /// settles them at once. Default 4 s (a wheel at 1.5 m/s turns every 1.4 s, and a 1 Hz
    /// notification reports the last revolution). 0 attaches values at their receive time.
    #[serde(default = "default_event_time_hold_s")]
    pub event_time_hold_s: f64,
}

fn default_event_time_hold_s() -> f64 {
    4.0
}

impl Default for LiveSettings {
    fn default() -> Self {
        LiveSettings {
            speed_cadence: SpeedCadenceSettings::default(),
            negate_thingy_accelerometer: true,
            device_clock_drift_ppm: 200.0,
            receive_gap_s: 0.25,
            geolocation_holdoff_s: 5.0,
            row_source_takeover_s: 2.0,
            max_gap_markers: 1000,
            event_time_hold_s: default_event_time_hold_s(),
        }
    }
}

impl LiveSettings {
    /// Checks every number is finite and in range.
    pub fn validate(&self) -> Result<()> {
        self.speed_cadence.validate()?;
        let positive = [
            ("receive_gap_s", self.receive_gap_s),
            ("geolocation_holdoff_s", self.geolocation_holdoff_s),
            ("row_source_takeover_s", self.row_source_takeover_s),
        ];
        for (field, value) in positive {
            if !(value.is_finite() && value > 0.0) {
                return Err(Error::InvalidSetting {
                    field,
                    value,
                    expected: "a finite number > 0",
                });
            }
        }
        let hold = self.event_time_hold_s;
        if !(hold.is_finite() && (0.0..=60.0).contains(&hold)) {
            return Err(Error::InvalidSetting {
                field: "event_time_hold_s",
                value: hold,
                expected: "0 to 60 s",
            });
        }
        let ppm = self.device_clock_drift_ppm;
        if !(ppm.is_finite() && (0.0..=10_000.0).contains(&ppm)) {
            return Err(Error::InvalidSetting {
                field: "device_clock_drift_ppm",
                value: ppm,
                expected: "0 to 10000 ppm",
            });
        }
        Ok(())
    }
}

/// A stretch of the timeline with missing IMU samples.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GapMarker {
    /// The source whose samples are missing.
    pub source: String,
    /// Time of the last row before the gap, s.
    pub start_s: f64,
    /// Time of the first row after the gap, s.
    pub end_s: f64,
    /// Samples lost, when known (from sequence numbers or the nominal interval).
    pub missing_samples: Option<u64>,
    /// Why: `"samples_lost"`, `"device_restart"` or `"time_gap"`.
    pub reason: String,
}

/// Counts for one source.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct SourceStatus {
    /// The source's label ([`SourceKind::label`], `"DeviceMotionEvent"`, `"Geolocation"`).
    pub source: String,
    /// Notifications (or events) received.
    pub received: u64,
    /// Of those, how many decoded.
    pub decoded: u64,
    /// Of those received, how many were not used.
    pub rejected: u64,
    /// Rejections by reason (`parse_error`, `duplicate_frame`, `format_not_read`,
    /// `not_row_source`, `wheel_speed_preferred`, `not_finite`).
    pub rejected_reasons: BTreeMap<String, u64>,
    /// Decoded notifications with a flagged value, by flag (`implausible_speed`,
    /// `implausible_cadence`, `counter_reset`, `resynchronised`, `superseded`).
    pub flagged: BTreeMap<String, u64>,
    /// Notification rate over the last 64 receipts, Hz.
    pub rate_hz: Option<f64>,
    /// Receive time of the latest notification, s.
    pub last_receive_time_s: Option<f64>,
}

/// A snapshot of the assembler's counts (serialisable for the dashboard).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct LiveStatus {
    /// Per-source counts, sorted by label.
    pub sources: Vec<SourceStatus>,
    /// The source currently driving the rows.
    pub row_source: Option<String>,
    /// Rows emitted so far (drained or not).
    pub samples_emitted: u64,
    /// Rows waiting to be drained.
    pub samples_ready: usize,
    /// Rows held open for values timed in the past (see [`LiveSettings::event_time_hold_s`]).
    #[serde(default)]
    pub samples_held: usize,
    /// Speeds and cadences whose row had already settled (put on the oldest open row instead).
    #[serde(default)]
    pub late_values: u64,
    /// Rate of emitted rows over the last 64, Hz.
    pub imu_sample_rate_hz: Option<f64>,
    /// IMU samples known to be lost.
    pub lost_samples: u64,
    /// Gaps seen (all of them, even beyond the kept markers).
    pub gap_count: u64,
    /// The first [`LiveSettings::max_gap_markers`] gaps.
    pub gaps: Vec<GapMarker>,
    /// Rows whose time had to be moved to keep times increasing.
    pub clock_adjustments: u64,
    /// Latest instantaneous power from Cycling Power, W.
    pub last_power_w: Option<i16>,
    /// Aggregated warnings.
    pub warnings: Vec<Warning>,
}

#[derive(Debug, Clone, Default)]
struct SourceCounters {
    status: SourceStatus,
    receive_times_s: VecDeque<f64>,
}

#[derive(Debug, Clone, Copy, PartialEq)]
struct Pending {
    time_s: f64,
    value: f64,
}

/// Merges live sources into [`Sample`] rows; see the module docs for the rules.
#[derive(Debug, Clone)]
pub struct LiveAssembler {
    settings: LiveSettings,
    csc: CscDecoder,
    cycling_power: CyclingPowerDecoder,
    imu: VeloframeImuDecoder,
    counters: BTreeMap<&'static str, SourceCounters>,
    row_source: Option<&'static str>,
    last_row_time_s: Option<f64>,
    last_row_receive_s: Option<f64>,
    row_times_s: VecDeque<f64>,
    pending_speed: Option<Pending>,
    pending_cadence: Option<Pending>,
    pending_pressure: Option<Pending>,
    last_wheel_data_receive_s: Option<f64>,
    rows: HeldRows,
    latest_receive_s: Option<f64>,
    event_timed_source: bool,
    late_values: u64,
    samples_emitted: u64,
    lost_samples: u64,
    gap_count: u64,
    gaps: Vec<GapMarker>,
    clock_adjustments: u64,
    last_power_w: Option<i16>,
    warnings: Warnings,
}

impl LiveAssembler {
    /// An assembler with the given settings (validated).
    pub fn new(settings: LiveSettings) -> Result<Self> {
        settings.validate()?;
        Ok(LiveAssembler {
            settings,
            csc: CscDecoder::new(settings.speed_cadence)?,
            cycling_power: CyclingPowerDecoder::new(settings.speed_cadence)?,
            imu: VeloframeImuDecoder::new(settings.device_clock_drift_ppm),
            counters: BTreeMap::new(),
            row_source: None,
            last_row_time_s: None,
            last_row_receive_s: None,
            row_times_s: VecDeque::new(),
            pending_speed: None,
            pending_cadence: None,
            pending_pressure: None,
            last_wheel_data_receive_s: None,
            rows: HeldRows::default(),
            latest_receive_s: None,
            event_timed_source: false,
            late_values: 0,
            samples_emitted: 0,
            lost_samples: 0,
            gap_count: 0,
            gaps: Vec::new(),
            clock_adjustments: 0,
            last_power_w: None,
            warnings: Warnings::default(),
        })
    }

    /// Feeds one notification (or read value) of `kind` received at `receive_time_s` (seconds on
    /// the page's clock, e.g. `performance.now() / 1000`). Returns how many rows are ready to
    /// drain. Undecodable bytes are counted as rejected and returned as the error.
    pub fn push(&mut self, kind: SourceKind, bytes: &[u8], receive_time_s: f64) -> Result<usize> {
        let label = kind.label();
        self.receive(label, receive_time_s)?;
        self.check_decay(receive_time_s);
        let result = self.dispatch(kind, bytes, receive_time_s);
        if let Err(error) = &result {
            self.reject(label, "parse_error");
            let location = match error {
                Error::Parse { location, .. } => location.clone(),
                _ => location(label, bytes),
            };
            self.warn(
                "parse_error",
                "a notification could not be decoded",
                location,
            );
        }
        self.settle();
        result.map(|()| self.rows.ready_len())
    }

    fn dispatch(&mut self, kind: SourceKind, bytes: &[u8], t: f64) -> Result<()> {
        let label = kind.label();
        match kind {
            SourceKind::CyclingSpeedCadence => {
                let update = self.csc.push(bytes, t)?;
                self.decoded(label);
                self.event_timed_source = true;
                self.apply_speed_cadence(label, &update, t, bytes);
            }
            SourceKind::CyclingPower => {
                let update = self.cycling_power.push(bytes, t)?;
                self.decoded(label);
                self.event_timed_source = true;
                self.last_power_w = Some(update.measurement.power_w);
                self.apply_speed_cadence(label, &update.speed_cadence, t, bytes);
            }
            SourceKind::EnvironmentalPressure => {
                let pressure_pa = environmental::decode_pressure_pa(bytes)?;
                self.decoded(label);
                self.set_pending_pressure(label, pressure_pa, t);
            }
            SourceKind::ThingyPressure => {
                let pressure_pa = thingy::decode_thingy_pressure_pa(bytes)?;
                self.decoded(label);
                self.set_pending_pressure(label, pressure_pa, t);
            }
            SourceKind::ThingyMotionRaw => {
                let raw = thingy::decode_thingy_raw(bytes)?;
                self.decoded(label);
                if self.claim_rows(label, t) {
                    let accelerometer =
                        raw.to_specific_force_mps2(self.settings.negate_thingy_accelerometer);
                    self.receive_timed_row(label, t, accelerometer, raw.gyroscope_dps, None);
                }
            }
            SourceKind::VeloframeImuFormat => {
                self.imu.set_format_bytes(bytes)?;
                self.decoded(label);
            }
            SourceKind::VeloframeImu => {
                if self.imu.format().is_none() {
                    // Check the bytes first so garbage is reported as such.
                    super::veloframe_imu::decode_frame(bytes)?;
                    self.decoded(label);
                    self.reject(label, "format_not_read");
                    return Ok(());
                }
                if !self.may_drive_rows(label, t) {
                    super::veloframe_imu::decode_frame(bytes)?;
                    self.decoded(label);
                    self.reject(label, "not_row_source");
                    return Ok(());
                }
                let output = self.imu.push(bytes, t)?;
                self.decoded(label);
                if output.duplicate {
                    self.reject(label, "duplicate_frame");
                    return Ok(());
                }
                self.claim_rows(label, t);
                if output.lost_samples > 0 {
                    self.lost_samples += output.lost_samples;
                    self.warn(
                        "samples_lost",
                        "veloframe IMU frames were lost (sequence gap)",
                        location(label, bytes),
                    );
                }
                if output.device_restart {
                    self.warn(
                        "device_restart",
                        "the veloframe IMU's timestamps went backwards (device restart); clock mapping restarted",
                        location(label, bytes),
                    );
                }
                if let Some((start_s, end_s)) = output.gap {
                    let reason = if output.device_restart {
                        "device_restart"
                    } else {
                        "samples_lost"
                    };
                    // After a restart the number of samples missed is unknown.
                    let missing = (!output.device_restart).then_some(output.lost_samples);
                    self.add_gap(label, start_s, end_s, missing, reason);
                }
                for sample in output.samples {
                    self.emit_row(Sample::imu(
                        sample.time_s,
                        sample.accelerometer_mps2,
                        sample.gyroscope_dps,
                    ));
                }
                self.last_row_receive_s = Some(t);
            }
        }
        Ok(())
    }

    /// Feeds one `devicemotion` event: `time_s` its time (e.g. `event.timeStamp / 1000`),
    /// `acceleration_including_gravity_mps2` its x, y, z (device frame: x right, y up the screen,
    /// z out of the screen; a phone lying face-up at rest reads about +9.8 on z, i.e. specific
    /// force, as veloframe wants), `rotation_rate_dps` its `[alpha, beta, gamma]`, which the W3C
    /// spec defines as the rates about the device's **x, y and z** axes respectively (see
    /// `docs/live.md`), and `interval_ms` its `interval`. Returns rows ready; non-finite values
    /// (a phone without gyroscope gives null) are rejected with an error.
    pub fn push_device_motion(
        &mut self,
        time_s: f64,
        acceleration_including_gravity_mps2: [f64; 3],
        rotation_rate_dps: [f64; 3],
        interval_ms: f64,
    ) -> Result<usize> {
        self.push_phone_motion(
            DEVICE_MOTION_SOURCE,
            time_s,
            acceleration_including_gravity_mps2,
            rotation_rate_dps,
            interval_ms,
        )
    }

    /// Feeds one Generic Sensor API reading: `time_s` the `Accelerometer`'s timestamp (s, the
    /// page clock), its x, y, z (specific force, m/s², device frame as `devicemotion`'s), the
    /// latest `Gyroscope` x, y, z converted to °/s (the rates about device x, y, z, as
    /// `devicemotion`'s alpha, beta, gamma) and the time since the previous reading (ms, NaN for
    /// the first). The same rules as [`LiveAssembler::push_device_motion`], under the label
    /// [`GENERIC_SENSOR_SOURCE`].
    pub fn push_generic_sensor_motion(
        &mut self,
        time_s: f64,
        accelerometer_mps2: [f64; 3],
        gyroscope_dps: [f64; 3],
        interval_ms: f64,
    ) -> Result<usize> {
        self.push_phone_motion(
            GENERIC_SENSOR_SOURCE,
            time_s,
            accelerometer_mps2,
            gyroscope_dps,
            interval_ms,
        )
    }

    fn push_phone_motion(
        &mut self,
        label: &'static str,
        time_s: f64,
        acceleration_including_gravity_mps2: [f64; 3],
        rotation_rate_dps: [f64; 3],
        interval_ms: f64,
    ) -> Result<usize> {
        self.receive(label, time_s)?;
        self.check_decay(time_s);
        let finite = acceleration_including_gravity_mps2
            .iter()
            .chain(&rotation_rate_dps)
            .all(|v| v.is_finite());
        if !finite {
            self.reject(label, "not_finite");
            let what = if label == DEVICE_MOTION_SOURCE {
                "devicemotion"
            } else {
                label
            };
            return Err(Error::InvalidArgument(format!(
                "{what} at {time_s} s has a missing or non-finite value: acceleration \
                 {acceleration_including_gravity_mps2:?} m/s², rotation rate {rotation_rate_dps:?} °/s"
            )));
        }
        self.decoded(label);
        if self.claim_rows(label, time_s) {
            // rotationRate alpha, beta, gamma are the rates about device x, y, z.
            let interval_s =
                (interval_ms.is_finite() && interval_ms > 0.0).then(|| interval_ms / 1000.0);
            self.receive_timed_row(
                label,
                time_s,
                acceleration_including_gravity_mps2,
                rotation_rate_dps,
                interval_s,
            );
        }
        self.settle();
        Ok(self.rows.ready_len())
    }

    /// Feeds a GNSS speed (`GeolocationCoordinates.speed`, m/s) taken at `time_s`. Used only when
    /// no wheel revolution data arrived within [`LiveSettings::geolocation_holdoff_s`] (a wheel
    /// sensor that reports a stopped wheel still wins over GNSS noise).
    pub fn push_geolocation_speed(&mut self, time_s: f64, speed_mps: f64) -> Result<usize> {
        let label = GEOLOCATION_SOURCE;
        self.receive(label, time_s)?;
        self.check_decay(time_s);
        if !(speed_mps.is_finite() && speed_mps >= 0.0) {
            self.reject(label, "not_finite");
            return Err(Error::InvalidArgument(format!(
                "geolocation speed {speed_mps} m/s at {time_s} s is not a finite number ≥ 0"
            )));
        }
        self.decoded(label);
        let wheel_recent = self
            .last_wheel_data_receive_s
            .is_some_and(|t| time_s - t < self.settings.geolocation_holdoff_s);
        if wheel_recent {
            self.reject(label, "wheel_speed_preferred");
        } else {
            self.set_pending(label, Channel::Speed, speed_mps, time_s);
        }
        self.settle();
        Ok(self.rows.ready_len())
    }

    /// Takes the settled rows assembled so far (rows still held open for late values stay; see
    /// [`LiveAssembler::flush`]).
    pub fn drain(&mut self) -> Vec<Sample> {
        self.rows.drain()
    }

    /// Appends the settled rows assembled so far to `out`.
    pub fn drain_into(&mut self, out: &mut Vec<Sample>) {
        self.rows.drain_into(out);
    }

    /// Settles every row held open (the ride or the replay ended, or the sources went quiet) and
    /// returns how many; values timed before them that arrive later count as late.
    pub fn flush(&mut self) -> usize {
        self.rows.settle_all()
    }

    /// The rows still held open, oldest first: a snapshot for a recording taken mid-ride (they may
    /// still receive a speed or cadence).
    pub fn held_rows(&self) -> impl Iterator<Item = &Sample> {
        self.rows.open_rows()
    }

    fn settle(&mut self) {
        let hold_s = if self.event_timed_source {
            self.settings.event_time_hold_s
        } else {
            0.0
        };
        match self.latest_receive_s {
            Some(latest) if hold_s > 0.0 => self.rows.settle_until(latest - hold_s),
            _ => {
                self.rows.settle_all();
            }
        }
    }

    /// A snapshot of the counts, rates, gaps and warnings.
    pub fn status(&self) -> LiveStatus {
        LiveStatus {
            sources: self
                .counters
                .values()
                .map(|c| {
                    let mut status = c.status.clone();
                    status.rate_hz = rate_hz(&c.receive_times_s);
                    status
                })
                .collect(),
            row_source: self.row_source.map(str::to_string),
            samples_emitted: self.samples_emitted,
            samples_ready: self.rows.ready_len(),
            samples_held: self.rows.open_len(),
            late_values: self.late_values,
            imu_sample_rate_hz: rate_hz(&self.row_times_s),
            lost_samples: self.lost_samples,
            gap_count: self.gap_count,
            gaps: self.gaps.clone(),
            clock_adjustments: self.clock_adjustments,
            last_power_w: self.last_power_w,
            warnings: self.warnings.as_slice().to_vec(),
        }
    }

    /// The settings in use.
    pub fn settings(&self) -> &LiveSettings {
        &self.settings
    }

    // ---- internals ----

    fn counter(&mut self, label: &'static str) -> &mut SourceCounters {
        self.counters
            .entry(label)
            .or_insert_with(|| SourceCounters {
                status: SourceStatus {
                    source: label.to_string(),
                    ..SourceStatus::default()
                },
                receive_times_s: VecDeque::new(),
            })
    }

    fn receive(&mut self, label: &'static str, t: f64) -> Result<()> {
        let counter = self.counter(label);
        counter.status.received += 1;
        if !t.is_finite() {
            counter.status.rejected += 1;
            *counter
                .status
                .rejected_reasons
                .entry("not_finite".into())
                .or_insert(0) += 1;
            return Err(Error::InvalidArgument(format!(
                "{label}: receive time {t} s is not finite"
            )));
        }
        counter.status.last_receive_time_s = Some(t);
        counter.receive_times_s.push_back(t);
        if counter.receive_times_s.len() > RATE_WINDOW {
            counter.receive_times_s.pop_front();
        }
        self.latest_receive_s = Some(self.latest_receive_s.map_or(t, |l| l.max(t)));
        Ok(())
    }

    fn decoded(&mut self, label: &'static str) {
        self.counter(label).status.decoded += 1;
    }

    fn reject(&mut self, label: &'static str, reason: &str) {
        let status = &mut self.counter(label).status;
        status.rejected += 1;
        *status
            .rejected_reasons
            .entry(reason.to_string())
            .or_insert(0) += 1;
    }

    fn flag(&mut self, label: &'static str, reason: &str) {
        *self
            .counter(label)
            .status
            .flagged
            .entry(reason.to_string())
            .or_insert(0) += 1;
    }

    fn warn(&mut self, code: &str, message: &str, location: Location) {
        self.warnings.add(code, || message.to_string(), location);
    }

    fn add_gap(
        &mut self,
        label: &'static str,
        start_s: f64,
        end_s: f64,
        missing_samples: Option<u64>,
        reason: &str,
    ) {
        self.gap_count += 1;
        if self.gaps.len() < self.settings.max_gap_markers {
            self.gaps.push(GapMarker {
                source: label.to_string(),
                start_s,
                end_s,
                missing_samples,
                reason: reason.to_string(),
            });
        }
    }

    /// Whether `label` may drive rows at time `t` (it already does, nobody does, or the driving
    /// source has been silent long enough).
    fn may_drive_rows(&self, label: &'static str, t: f64) -> bool {
        match self.row_source {
            None => true,
            Some(current) if current == label => true,
            Some(_) => self
                .last_row_receive_s
                .is_none_or(|last| t - last > self.settings.row_source_takeover_s),
        }
    }

    /// Makes `label` the row source if allowed; counts a rejection otherwise.
    fn claim_rows(&mut self, label: &'static str, t: f64) -> bool {
        if !self.may_drive_rows(label, t) {
            self.reject(label, "not_row_source");
            return false;
        }
        if let Some(previous) = self.row_source {
            if previous != label {
                self.warn(
                    "row_source_changed",
                    "another IMU took over the rows after the previous one went silent",
                    Location {
                        source: label.to_string(),
                        value: Some(format!("previous {previous}")),
                        ..Location::default()
                    },
                );
            }
        }
        self.row_source = Some(label);
        true
    }

    /// A row timed by its receive (or event) time; reports a gap when rows are far apart.
    fn receive_timed_row(
        &mut self,
        label: &'static str,
        t: f64,
        accelerometer_mps2: [f64; 3],
        gyroscope_dps: [f64; 3],
        interval_s: Option<f64>,
    ) {
        if let Some(last) = self.last_row_time_s {
            let dt = t - last;
            if dt > self.settings.receive_gap_s {
                let interval = interval_s.or_else(|| rate_hz(&self.row_times_s).map(|hz| 1.0 / hz));
                let missing = interval.map(|i| ((dt / i).round() as u64).saturating_sub(1));
                self.lost_samples += missing.unwrap_or(0);
                self.add_gap(label, last, t, missing, "time_gap");
                self.warn(
                    "time_gap",
                    "IMU rows arrived further apart than receive_gap_s",
                    Location {
                        source: label.to_string(),
                        value: Some(format!("{dt:.3} s")),
                        ..Location::default()
                    },
                );
            }
        }
        self.emit_row(Sample::imu(t, accelerometer_mps2, gyroscope_dps));
        self.last_row_receive_s = Some(t);
    }

    fn emit_row(&mut self, mut row: Sample) {
        if let Some(last) = self.last_row_time_s {
            if row.time_s <= last {
                row.time_s = last + 1e-6;
                self.clock_adjustments += 1;
            }
        }
        let t = row.time_s;
        let take = |slot: &mut Option<Pending>| match *slot {
            Some(p) if p.time_s <= t => {
                *slot = None;
                Some(p.value)
            }
            _ => None,
        };
        row.speed_mps = take(&mut self.pending_speed);
        row.cadence_rpm = take(&mut self.pending_cadence);
        row.pressure_pa = take(&mut self.pending_pressure);
        self.last_row_time_s = Some(t);
        self.row_times_s.push_back(t);
        if self.row_times_s.len() > RATE_WINDOW {
            self.row_times_s.pop_front();
        }
        self.samples_emitted += 1;
        self.rows.push(row);
    }

    /// Puts a value timed `t` on its row (an open one, see [`HeldRows`]) or keeps it for the next.
    fn set_pending(&mut self, label: &'static str, channel: Channel, value: f64, t: f64) {
        match self.rows.attach(channel, value, t) {
            Attached::OnTime => return,
            Attached::Replaced => {
                self.flag(label, "superseded");
                return;
            }
            Attached::Late => {
                self.late_values += 1;
                self.flag(label, "late_value");
                return;
            }
            Attached::NotYet => {}
        }
        let slot = match channel {
            Channel::Speed => &mut self.pending_speed,
            Channel::Cadence => &mut self.pending_cadence,
            Channel::Pressure => &mut self.pending_pressure,
        };
        let superseded = slot.is_some();
        *slot = Some(Pending { time_s: t, value });
        if superseded {
            self.flag(label, "superseded");
        }
    }

    fn set_pending_pressure(&mut self, label: &'static str, pressure_pa: f64, t: f64) {
        self.set_pending(label, Channel::Pressure, pressure_pa, t);
    }

    fn apply_speed_cadence(
        &mut self,
        label: &'static str,
        update: &SpeedCadenceUpdate,
        t: f64,
        bytes: &[u8],
    ) {
        if update.wheel_data {
            self.last_wheel_data_receive_s = Some(t);
        }
        // One value per revolution at its mapped time (see `pulse_times`), not the receive time.
        for (channel, pulses) in [
            (Channel::Speed, &update.speed_pulses),
            (Channel::Cadence, &update.cadence_pulses),
        ] {
            for pulse in pulses {
                self.set_pending(label, channel, pulse.value, pulse.time_s);
            }
        }
        for (note, implausible_code) in [
            (update.wheel_note, "implausible_speed"),
            (update.crank_note, "implausible_cadence"),
        ] {
            let Some(note) = note else { continue };
            let (code, message) = match note {
                ChannelNote::CounterReset => (
                    "counter_reset",
                    "a revolution counter went down (sensor reboot); resynchronised",
                ),
                ChannelNote::Resynchronised => (
                    "resynchronised",
                    "too long since the last revolution to trust the event times; resynchronised",
                ),
                ChannelNote::Implausible(_) => (
                    implausible_code,
                    "an implausible speed or cadence was dropped",
                ),
            };
            self.flag(label, code);
            self.warn(code, message, location(label, bytes));
        }
    }

    fn check_decay(&mut self, t: f64) {
        let csc = self.csc.check_decay(t);
        let cp = self.cycling_power.check_decay(t);
        for (label, update) in [
            (SourceKind::CyclingSpeedCadence.label(), csc),
            (SourceKind::CyclingPower.label(), cp),
        ] {
            for (channel, pulses) in [
                (Channel::Speed, &update.speed_pulses),
                (Channel::Cadence, &update.cadence_pulses),
            ] {
                for pulse in pulses {
                    self.set_pending(label, channel, pulse.value, pulse.time_s);
                }
            }
        }
    }
}

fn location(label: &str, payload: &[u8]) -> Location {
    Location {
        source: label.to_string(),
        line: None,
        column: None,
        value: Some(bytes::hex(payload)),
    }
}

/// (n − 1) / span of the times, when there are at least two and they span > 0.
fn rate_hz(times_s: &VecDeque<f64>) -> Option<f64> {
    let (first, last) = (times_s.front()?, times_s.back()?);
    let span = last - first;
    (times_s.len() >= 2 && span > 0.0).then(|| (times_s.len() - 1) as f64 / span)
}
