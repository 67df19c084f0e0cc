//! Cycling Speed and Cadence: the CSC Measurement characteristic (0x2A5B, service 0x1816) and the
//! stateful turning of cumulative revolution counters into speed and cadence.
//!
//! Payload (little-endian): `u8 flags` (bit 0 wheel data present, bit 1 crank data present), then
//! if bit 0: `u32` cumulative wheel revolutions + `u16` last wheel event time (1/1024 s), then if
//! bit 1: `u16` cumulative crank revolutions + `u16` last crank event time (1/1024 s). Nothing may
//! follow the last field.
//!
//! A sensor notifies about once a second whether or not the wheel turned. Speed is
//! `circumference × Δrevolutions / Δevent_time`, with the deltas taken modulo the counters' widths
//! (event times wrap every 64 s, crank revolutions every 65 536). [`RevolutionTracker`] holds the
//! rules, shared with the Cycling Power decoder (whose wheel event time counts 1/2048 s):
//! - first reading: nothing to compare with, so no rate ([`RevolutionEvent::First`]);
//! - same event time and count: no new revolution, no new value ([`RevolutionEvent::NoNewRevolution`]);
//! - after `decay_timeout_s` of receive time (to within 1 µs) without a new revolution the rate
//!   is reported as 0 once ([`RevolutionEvent::Stopped`]);
//! - a counter that went down (a sensor reboot) resynchronises and warns ([`RevolutionEvent::CounterReset`]);
//! - more than 60 s of receive time since the last revolution makes the event-time delta ambiguous
//!   (it may have wrapped); the tracker resynchronises ([`RevolutionEvent::Resynchronised`]);
//! - a rate above the plausible maximum is flagged, not reported ([`RevolutionEvent::Implausible`]).

use super::bytes::ByteReader;
use super::event_clock::EventClock;
use super::pulse_times::{pulses, pulses_from_rest, PrecedingSpan, Pulse, RestartSpan};
use crate::{Error, Result};
use serde::{Deserialize, Serialize};

/// Name used in error locations.
pub const CSC_MEASUREMENT_SOURCE: &str = "CSC Measurement";

/// Event-time ticks per second of CSC wheel and crank times, and of Cycling Power crank times.
pub const TICKS_PER_S_1024: f64 = 1024.0;
/// Event-time ticks per second of the Cycling Power wheel event time.
pub const TICKS_PER_S_2048: f64 = 2048.0;

/// Receive-time span (s) after which an event-time delta can no longer be trusted (the 16-bit
/// event time wraps every 64 s at 1/1024 s, every 32 s at 1/2048 s; this is the 1/1024 s bound
/// less a margin, and [`RevolutionTracker`] scales it with the tick rate).
pub const AMBIGUOUS_AFTER_S_AT_1024: f64 = 60.0;

/// Largest drift (parts per million) of a wheel or crank sensor's clock against the receive clock
/// that the event-time mapping ([`EventClock`]) follows; sensor crystals are specified at 20–50 ppm.
pub const EVENT_CLOCK_DRIFT_PPM: f64 = 200.0;

/// Receive-time intervals this close to the decay timeout count as reaching it, s. Receive times
/// are an arbitrary origin (when the page started its ride clock) plus the notification times, so
/// an interval that is exactly `decay_timeout_s` on the sensor's schedule comes out a few ulps
/// either side by that origin; without this, whether a slow crank was reported stopped changed
/// from run to run on the same stream (the live page's browser test, 0.286° or 0.325°).
const RECEIVE_TIME_TIE_S: f64 = 1e-6;

/// One decoded CSC Measurement.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct CscMeasurement {
    /// Cumulative wheel revolutions and last wheel event time (1/1024 s ticks), when flag bit 0 is set.
    pub wheel: Option<(u32, u16)>,
    /// Cumulative crank revolutions and last crank event time (1/1024 s ticks), when flag bit 1 is set.
    pub crank: Option<(u16, u16)>,
}

/// Decodes one CSC Measurement payload. Errors (never panics) on short payloads, trailing bytes or
/// reserved flag bits.
pub fn decode_csc_measurement(bytes: &[u8]) -> Result<CscMeasurement> {
    let mut reader = ByteReader::new(CSC_MEASUREMENT_SOURCE, bytes);
    let flags = reader.u8("flags")?;
    if flags & !0b11 != 0 {
        return Err(super::bytes::parse_error(
            CSC_MEASUREMENT_SOURCE,
            bytes,
            0,
            format!("flags 0x{flags:02x} set reserved bits (only bit 0 wheel and bit 1 crank are defined)"),
        ));
    }
    let wheel = if flags & 0b01 != 0 {
        let revolutions = reader.u32("cumulative wheel revolutions")?;
        let time = reader.u16("last wheel event time")?;
        Some((revolutions, time))
    } else {
        None
    };
    let crank = if flags & 0b10 != 0 {
        let revolutions = reader.u16("cumulative crank revolutions")?;
        let time = reader.u16("last crank event time")?;
        Some((revolutions, time))
    } else {
        None
    };
    reader.finish()?;
    Ok(CscMeasurement { wheel, crank })
}

/// Encodes a CSC Measurement (for tests and the browser mock): the inverse of
/// [`decode_csc_measurement`].
pub fn encode_csc_measurement(measurement: &CscMeasurement) -> Vec<u8> {
    let mut flags = 0u8;
    let mut out = vec![0u8];
    if let Some((revolutions, time)) = measurement.wheel {
        flags |= 0b01;
        out.extend_from_slice(&revolutions.to_le_bytes());
        out.extend_from_slice(&time.to_le_bytes());
    }
    if let Some((revolutions, time)) = measurement.crank {
        flags |= 0b10;
        out.extend_from_slice(&revolutions.to_le_bytes());
        out.extend_from_slice(&time.to_le_bytes());
    }
    out[0] = flags;
    out
}

/// What one reading did to a [`RevolutionTracker`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum RevolutionEvent {
    /// First reading (or first after a resync): stored, no rate yet.
    First,
    /// New revolutions since the previous reading: the rate over them.
    Rate {
        /// Revolutions per second.
        revolutions_per_s: f64,
        /// Revolutions counted since the previous reading.
        revolutions: u32,
        /// Event-time span they took, seconds.
        duration_s: f64,
    },
    /// Same count as before: nothing new.
    NoNewRevolution,
    /// No new revolution for the decay timeout: the rate is now 0 (reported once).
    Stopped,
    /// The counter went down (sensor reboot): resynchronised to the new value.
    CounterReset {
        /// Count before.
        previous: u32,
        /// Count now.
        current: u32,
    },
    /// Too long since the last revolution to trust the event-time delta: resynchronised.
    Resynchronised,
    /// The computed rate is not plausible (or the event time did not advance): flagged, not used.
    Implausible {
        /// The rate that was computed, revolutions per second (infinite when Δt = 0).
        revolutions_per_s: f64,
    },
}

#[derive(Debug, Clone, Copy, PartialEq)]
struct Reading {
    revolutions: u32,
    event_time: u16,
}

/// Turns successive (cumulative revolutions, last event time) readings into revolution rates.
/// Holds the wrap, repeat, reset, stale and decay rules described in the module docs.
#[derive(Debug, Clone, PartialEq)]
pub struct RevolutionTracker {
    ticks_per_s: f64,
    revolution_mask: u32,
    max_revolutions_per_s: f64,
    decay_timeout_s: f64,
    last: Option<Reading>,
    /// Receive time of the last reading that brought a new revolution (or the first reading).
    last_progress_receive_s: Option<f64>,
    /// Whether the last reported rate was non-zero (so a decay to 0 is still to be reported).
    moving: bool,
    /// Maps the event times onto the receive clock.
    clock: EventClock,
    /// The last reading's event time on the receive clock, s.
    last_event_receive_s: Option<f64>,
    /// The latest rate's span, and the one just before it when the two are contiguous (no stop,
    /// reset or resynchronisation between them): the slope for [`pulses`].
    latest_span: Option<PrecedingSpan>,
    preceding_span: Option<PrecedingSpan>,
    /// A span longer than the decay timeout (the wheel was at rest in it), kept until the next
    /// span tells how the wheel got going (see [`super::pulse_times::pulses_from_rest`]).
    restart: Option<RestartSpan>,
    /// The per-revolution values of the latest reading, taken by [`Self::take_pulses`].
    pulses: Vec<Pulse>,
}

impl RevolutionTracker {
    /// A tracker for a counter `revolution_bits` wide (16 or 32), event times in
    /// `ticks_per_s` ticks, rates above `max_revolutions_per_s` flagged, and a decay to 0 after
    /// `decay_timeout_s` seconds of receive time without a new revolution.
    pub fn new(
        revolution_bits: u32,
        ticks_per_s: f64,
        max_revolutions_per_s: f64,
        decay_timeout_s: f64,
    ) -> Self {
        let revolution_mask = if revolution_bits >= 32 {
            u32::MAX
        } else {
            (1u32 << revolution_bits) - 1
        };
        RevolutionTracker {
            ticks_per_s,
            revolution_mask,
            max_revolutions_per_s,
            decay_timeout_s,
            last: None,
            last_progress_receive_s: None,
            moving: false,
            clock: EventClock::new(ticks_per_s, EVENT_CLOCK_DRIFT_PPM),
            last_event_receive_s: None,
            latest_span: None,
            preceding_span: None,
            restart: None,
            pulses: Vec::new(),
        }
    }

    /// The revolutions the latest reading placed on the receive clock (see
    /// [`super::pulse_times`]): empty unless it gave a [`RevolutionEvent::Rate`], and empty for a
    /// span in which the wheel was at rest, whose revolutions come with the next span's.
    pub fn take_pulses(&mut self) -> Vec<Pulse> {
        std::mem::take(&mut self.pulses)
    }

    /// The last reading's event time mapped onto the receive clock (see [`EventClock`]), s: where
    /// the revolution that ended the last reported rate happened on the rows' timeline.
    pub fn last_event_receive_s(&self) -> Option<f64> {
        self.last_event_receive_s
    }

    /// Receive time without a new revolution after which the rate decays to 0, s.
    pub fn decay_timeout_s(&self) -> f64 {
        self.decay_timeout_s
    }

    fn half_range(&self) -> u32 {
        self.revolution_mask / 2 + 1
    }

    /// Feeds one reading received at `receive_time_s` (seconds, any monotonic clock).
    pub fn update(
        &mut self,
        revolutions: u32,
        event_time: u16,
        receive_time_s: f64,
    ) -> RevolutionEvent {
        self.pulses.clear();
        let revolutions = revolutions & self.revolution_mask;
        let current = Reading {
            revolutions,
            event_time,
        };
        let Some(previous) = self.last else {
            self.last_event_receive_s = Some(self.clock.map(event_time, receive_time_s));
            self.resync(current, receive_time_s);
            return RevolutionEvent::First;
        };
        let delta_revolutions =
            revolutions.wrapping_sub(previous.revolutions) & self.revolution_mask;
        if delta_revolutions >= self.half_range() {
            // A reboot restarts the sensor's clock too.
            self.clock.reset();
            self.last_event_receive_s = Some(self.clock.map(event_time, receive_time_s));
            self.resync(current, receive_time_s);
            return RevolutionEvent::CounterReset {
                previous: previous.revolutions,
                current: revolutions,
            };
        }
        self.last_event_receive_s = Some(self.clock.map(event_time, receive_time_s));
        if delta_revolutions == 0 {
            // No new revolution. The event time should not have moved either; if it did, keep it.
            self.last = Some(current);
            return self.check_decay(receive_time_s);
        }
        let since_progress_s = self
            .last_progress_receive_s
            .map_or(0.0, |t| receive_time_s - t);
        let ambiguous_after_s = AMBIGUOUS_AFTER_S_AT_1024 * TICKS_PER_S_1024 / self.ticks_per_s;
        if since_progress_s > ambiguous_after_s {
            self.resync(current, receive_time_s);
            return RevolutionEvent::Resynchronised;
        }
        let delta_ticks = event_time.wrapping_sub(previous.event_time);
        self.last = Some(current);
        self.last_progress_receive_s = Some(receive_time_s);
        if delta_ticks == 0 {
            self.forget_spans();
            return RevolutionEvent::Implausible {
                revolutions_per_s: f64::INFINITY,
            };
        }
        let duration_s = f64::from(delta_ticks) / self.ticks_per_s;
        let revolutions_per_s = f64::from(delta_revolutions) / duration_s;
        if revolutions_per_s > self.max_revolutions_per_s {
            self.forget_spans();
            return RevolutionEvent::Implausible { revolutions_per_s };
        }
        self.moving = true;
        self.place_pulses(delta_revolutions, duration_s);
        RevolutionEvent::Rate {
            revolutions_per_s,
            revolutions: delta_revolutions,
            duration_s,
        }
    }

    /// Reports [`RevolutionEvent::Stopped`] once when `decay_timeout_s` has passed since the last
    /// new revolution; call it with the current receive time even when no reading arrived.
    pub fn check_decay(&mut self, receive_time_s: f64) -> RevolutionEvent {
        match self.last_progress_receive_s {
            Some(t)
                if self.moving
                    && receive_time_s - t >= self.decay_timeout_s - RECEIVE_TIME_TIE_S =>
            {
                self.moving = false;
                self.forget_spans();
                RevolutionEvent::Stopped
            }
            _ => RevolutionEvent::NoNewRevolution,
        }
    }

    fn resync(&mut self, current: Reading, receive_time_s: f64) {
        self.last = Some(current);
        self.last_progress_receive_s = Some(receive_time_s);
        self.forget_spans();
    }

    fn forget_spans(&mut self) {
        self.latest_span = None;
        self.preceding_span = None;
        self.restart = None;
    }

    /// Places a rate's `revolutions` over `duration_s` ending at the last event: under the rate
    /// changing linearly from the preceding span's; when the span is longer than the decay timeout
    /// (the wheel stood still in it, e.g. the first span after a stop), not yet: the wheel's start
    /// is placed with the next span's revolutions, under a constant acceleration from rest.
    fn place_pulses(&mut self, revolutions: u32, duration_s: f64) {
        let Some(end_s) = self.last_event_receive_s else {
            return;
        };
        if duration_s > self.decay_timeout_s {
            self.latest_span = None;
            self.preceding_span = None;
            self.restart = Some(RestartSpan {
                revolutions,
                start_s: end_s - duration_s,
                end_s,
            });
            return;
        }
        let span = PrecedingSpan {
            revolutions_per_s: f64::from(revolutions) / duration_s,
            duration_s,
        };
        self.preceding_span = self.latest_span.replace(span);
        self.pulses = match self.restart.take() {
            Some(restart) => pulses_from_rest(restart, revolutions, end_s),
            None => pulses(revolutions, duration_s, end_s, self.preceding_span),
        };
    }
}

/// Settings of [`CscDecoder`] (and of the Cycling Power decoder's speed and cadence).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SpeedCadenceSettings {
    /// Wheel circumference, metres. Default 2.13 m (a 28-622 tyre, i.e. 700×28C; an e-bike 47-622
    /// tyre is about 2.25 m; published tables can be off by about 1.6 %).
    pub wheel_circumference_m: f64,
    /// Speeds above this (m/s) are flagged as implausible and not reported. Default 20 m/s (72 km/h).
    pub max_plausible_speed_mps: f64,
    /// Cadences above this (rpm) are flagged as implausible and not reported. Default 250 rpm.
    pub max_plausible_cadence_rpm: f64,
    /// Receive time (s) without a new revolution after which speed or cadence is reported as 0.
    /// Default 3 s (a wheel at 1 m/s turns every 2.1 s; a crank at 30 rpm every 2 s).
    pub decay_timeout_s: f64,
}

impl Default for SpeedCadenceSettings {
    fn default() -> Self {
        SpeedCadenceSettings {
            wheel_circumference_m: 2.13,
            max_plausible_speed_mps: 20.0,
            max_plausible_cadence_rpm: 250.0,
            decay_timeout_s: 3.0,
        }
    }
}

impl SpeedCadenceSettings {
    /// Checks every field is finite and positive.
    pub fn validate(&self) -> Result<()> {
        let fields = [
            ("wheel_circumference_m", self.wheel_circumference_m),
            ("max_plausible_speed_mps", self.max_plausible_speed_mps),
            ("max_plausible_cadence_rpm", self.max_plausible_cadence_rpm),
            ("decay_timeout_s", self.decay_timeout_s),
        ];
        for (field, value) in fields {
            if !(value.is_finite() && value > 0.0) {
                return Err(Error::InvalidSetting {
                    field,
                    value,
                    expected: "a finite number > 0",
                });
            }
        }
        Ok(())
    }
}

/// A value at a time on the receive clock.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TimedValue {
    /// Receive-clock time, s.
    pub time_s: f64,
    /// The value (m/s or rpm).
    pub value: f64,
}

/// A note about one channel of one notification, for counting and warnings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum ChannelNote {
    /// The counter went down (sensor reboot): resynchronised.
    CounterReset,
    /// Too long since the last revolution: resynchronised without a value.
    Resynchronised,
    /// An implausible value was computed and dropped (the value, m/s or rpm).
    Implausible(f64),
}

/// The output of one notification: new speed and cadence values, if any, and notes.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct SpeedCadenceUpdate {
    /// A new wheel speed, m/s (0 after the decay timeout).
    pub speed_mps: Option<f64>,
    /// Speeds (m/s) to put on the rows, each at its time on the receive clock: one per revolution
    /// at its end, as a ride file holds them (the intermediate revolutions placed under a rate
    /// changing linearly from the previous span's mean, or, for the span after one in which the
    /// wheel stood still, both under a start from rest; see [`super::pulse_times`]), and a decay
    /// to 0 at the receive time.
    /// `speed_mps` is the mean over this notification's revolutions.
    pub speed_pulses: Vec<TimedValue>,
    /// A new crank cadence, rpm (0 after the decay timeout).
    pub cadence_rpm: Option<f64>,
    /// Cadences (rpm) to put on the rows, as `speed_pulses`.
    pub cadence_pulses: Vec<TimedValue>,
    /// Notes on the wheel channel.
    pub wheel_note: Option<ChannelNote>,
    /// Notes on the crank channel.
    pub crank_note: Option<ChannelNote>,
    /// The notification carried wheel revolution data (the sensor is alive, even when stopped).
    pub wheel_data: bool,
}

/// Wheel and crank trackers together, turning revolution data into speed and cadence.
#[derive(Debug, Clone, PartialEq)]
pub struct SpeedCadence {
    settings: SpeedCadenceSettings,
    wheel: RevolutionTracker,
    crank: RevolutionTracker,
}

impl SpeedCadence {
    /// Trackers for wheel data with `wheel_ticks_per_s` event-time ticks (1024 for CSC, 2048 for
    /// Cycling Power) and crank data in 1/1024 s.
    pub fn new(settings: SpeedCadenceSettings, wheel_ticks_per_s: f64) -> Self {
        SpeedCadence {
            settings,
            wheel: RevolutionTracker::new(
                32,
                wheel_ticks_per_s,
                settings.max_plausible_speed_mps / settings.wheel_circumference_m,
                settings.decay_timeout_s,
            ),
            crank: RevolutionTracker::new(
                16,
                TICKS_PER_S_1024,
                settings.max_plausible_cadence_rpm / 60.0,
                settings.decay_timeout_s,
            ),
        }
    }

    /// Feeds the wheel and crank data of one notification (either may be absent).
    pub fn update(
        &mut self,
        wheel: Option<(u32, u16)>,
        crank: Option<(u16, u16)>,
        receive_time_s: f64,
    ) -> SpeedCadenceUpdate {
        let wheel_event = match wheel {
            Some((revolutions, time)) => self.wheel.update(revolutions, time, receive_time_s),
            None => self.wheel.check_decay(receive_time_s),
        };
        let crank_event = match crank {
            Some((revolutions, time)) => {
                self.crank
                    .update(u32::from(revolutions), time, receive_time_s)
            }
            None => self.crank.check_decay(receive_time_s),
        };
        let circumference_m = self.settings.wheel_circumference_m;
        let (speed_mps, wheel_note) = channel(wheel_event, circumference_m);
        let (cadence_rpm, crank_note) = channel(crank_event, 60.0);
        SpeedCadenceUpdate {
            speed_mps,
            speed_pulses: channel_pulses(
                wheel_event,
                &mut self.wheel,
                circumference_m,
                receive_time_s,
            ),
            cadence_rpm,
            cadence_pulses: channel_pulses(crank_event, &mut self.crank, 60.0, receive_time_s),
            wheel_note,
            crank_note,
            wheel_data: wheel.is_some(),
        }
    }

    /// Reports decays to 0 that are due at `receive_time_s`, without a notification.
    pub fn check_decay(&mut self, receive_time_s: f64) -> SpeedCadenceUpdate {
        self.update(None, None, receive_time_s)
    }
}

/// The per-revolution values (channel unit: `scale` per revolution per second) of a tracker event,
/// at their times on the receive clock (see [`super::pulse_times`]); a decay to 0 at the receive
/// time.
fn channel_pulses(
    event: RevolutionEvent,
    tracker: &mut RevolutionTracker,
    scale: f64,
    receive_time_s: f64,
) -> Vec<TimedValue> {
    match event {
        RevolutionEvent::Rate { .. } => tracker
            .take_pulses()
            .into_iter()
            .map(|p| TimedValue {
                time_s: p.time_s,
                value: p.revolutions_per_s * scale,
            })
            .collect(),
        // The wheel stopped: 0 from `decay_timeout_s` after its last revolution, as a
        // one-pulse-per-revolution sensor's file holds it (never later than now).
        RevolutionEvent::Stopped => vec![TimedValue {
            time_s: tracker.last_event_receive_s().map_or(receive_time_s, |t| {
                (t + tracker.decay_timeout_s()).min(receive_time_s)
            }),
            value: 0.0,
        }],
        _ => Vec::new(),
    }
}

/// Maps a tracker event to a value in the channel's unit (`scale` per revolution per second).
fn channel(event: RevolutionEvent, scale: f64) -> (Option<f64>, Option<ChannelNote>) {
    match event {
        RevolutionEvent::Rate {
            revolutions_per_s, ..
        } => (Some(revolutions_per_s * scale), None),
        RevolutionEvent::Stopped => (Some(0.0), None),
        RevolutionEvent::First | RevolutionEvent::NoNewRevolution => (None, None),
        RevolutionEvent::CounterReset { .. } => (None, Some(ChannelNote::CounterReset)),
        RevolutionEvent::Resynchronised => (None, Some(ChannelNote::Resynchronised)),
        RevolutionEvent::Implausible { revolutions_per_s } => (
            None,
            Some(ChannelNote::Implausible(revolutions_per_s * scale)),
        ),
    }
}

/// Stateful CSC Measurement decoder: bytes in, speed (m/s) and cadence (rpm) updates out.
#[derive(Debug, Clone, PartialEq)]
pub struct CscDecoder {
    speed_cadence: SpeedCadence,
}

impl CscDecoder {
    /// A decoder with the given settings (checked with [`SpeedCadenceSettings::validate`]).
    pub fn new(settings: SpeedCadenceSettings) -> Result<Self> {
        settings.validate()?;
        Ok(CscDecoder {
            speed_cadence: SpeedCadence::new(settings, TICKS_PER_S_1024),
        })
    }

    /// Decodes one notification received at `receive_time_s` and updates the state. Bytes that do
    /// not decode leave the state untouched and return the error.
    pub fn push(&mut self, bytes: &[u8], receive_time_s: f64) -> Result<SpeedCadenceUpdate> {
        let measurement = decode_csc_measurement(bytes)?;
        Ok(self
            .speed_cadence
            .update(measurement.wheel, measurement.crank, receive_time_s))
    }

    /// Reports decays to 0 due at `receive_time_s` when no notification arrives.
    pub fn check_decay(&mut self, receive_time_s: f64) -> SpeedCadenceUpdate {
        self.speed_cadence.check_decay(receive_time_s)
    }
}
