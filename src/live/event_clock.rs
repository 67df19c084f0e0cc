//! [`EventClock`]: maps a sensor's 16-bit wrapping event time (CSC and Cycling Power "last wheel /
//! crank event time", 1/1024 s or 1/2048 s) onto the receive clock, the clock the IMU rows are on.
//!
//! A wheel sensor notifies about once a second with the time of the *last* revolution, on its own
//! clock. Stamping the speed with the receive time smears and delays decelerations by up to a
//! notification period; mapping the event time onto the receive clock puts each value where a
//! ride file from a one-pulse-per-revolution sensor would hold it.
//!
//! The mapping is `receive = event + offset`. Every notification whose event time advanced gives
//! a candidate `receive − event`: the transmission latency plus the time from the last revolution
//! to the notification, both ≥ 0. The offset follows the **smallest** candidate (the notification
//! sent right after a revolution with the least latency): it drops at once to a smaller candidate
//! and may grow by at most `drift_ppm` of the elapsed receive time, so a sensor clock slower than
//! the receive clock is followed and a late, jittered notification (±100 ms is common) never moves
//! it. A mapped time is therefore never later than the notification's receive time.
//!
//! Event times wrap (every 64 s at 1/1024 s, 32 s at 1/2048 s). Deltas are taken modulo 2¹⁶; when
//! more than half a wrap of receive time passed since the previous reading (a long stop, dropped
//! notifications), the number of wraps is chosen so the mapped time is the latest one not after the
//! receive time. Repeated notifications (same event time) map to the same time.

use serde::{Deserialize, Serialize};

/// One wrap of a 16-bit event-time counter, ticks.
const WRAP_TICKS: i64 = 1 << 16;

/// Maps one sensor's wrapping event times onto the receive clock; see the module docs.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct EventClock {
    ticks_per_s: f64,
    drift_ppm: f64,
    state: Option<ClockState>,
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
struct ClockState {
    /// The last event time, unwrapped, ticks.
    extended_ticks: i64,
    /// The last raw event time.
    raw: u16,
    /// `receive − event`, s.
    offset_s: f64,
    /// Receive time of the last reading, s.
    receive_s: f64,
    /// Receive time of the last reading whose event time advanced, s.
    progress_receive_s: f64,
}

impl EventClock {
    /// A clock for event times counting `ticks_per_s` (1024 or 2048) whose offset may grow by
    /// `drift_ppm` parts per million of elapsed time (a slow sensor clock).
    pub fn new(ticks_per_s: f64, drift_ppm: f64) -> Self {
        EventClock {
            ticks_per_s,
            drift_ppm: if drift_ppm.is_finite() {
                drift_ppm.max(0.0)
            } else {
                0.0
            },
            state: None,
        }
    }

    /// Forgets the mapping (a sensor reboot restarts its clock).
    pub fn reset(&mut self) {
        self.state = None;
    }

    /// The current `receive − event` offset, s, once a reading was seen.
    pub fn offset_s(&self) -> Option<f64> {
        self.state.map(|s| s.offset_s)
    }

    /// Feeds the event time `raw` of a notification received at `receive_s` and returns the event's
    /// time on the receive clock (never later than `receive_s`).
    pub fn map(&mut self, raw: u16, receive_s: f64) -> f64 {
        let Some(previous) = self.state else {
            self.state = Some(ClockState {
                extended_ticks: i64::from(raw),
                raw,
                offset_s: receive_s - f64::from(raw) / self.ticks_per_s,
                receive_s,
                progress_receive_s: receive_s,
            });
            return receive_s;
        };
        let delta = i64::from(raw.wrapping_sub(previous.raw));
        let mut extended_ticks = previous.extended_ticks + delta;
        let elapsed_s = (receive_s - previous.receive_s).max(0.0);
        let half_wrap_s = WRAP_TICKS as f64 / 2.0 / self.ticks_per_s;
        if delta != 0 && receive_s - previous.progress_receive_s > half_wrap_s {
            // Whole wraps may have passed unseen: the latest candidate not after the receive time.
            let predicted_ticks = (receive_s - previous.offset_s) * self.ticks_per_s;
            let wraps = ((predicted_ticks - extended_ticks as f64) / WRAP_TICKS as f64).floor();
            extended_ticks += (wraps.max(0.0) as i64) * WRAP_TICKS;
        }
        let event_s = extended_ticks as f64 / self.ticks_per_s;
        let candidate_s = receive_s - event_s;
        let grown_s = previous.offset_s + elapsed_s * self.drift_ppm * 1e-6;
        let repeat = delta == 0;
        // A repeat says nothing new about the latency.
        let offset_s = if repeat {
            previous.offset_s
        } else {
            candidate_s.min(grown_s)
        };
        self.state = Some(ClockState {
            extended_ticks,
            raw,
            offset_s,
            receive_s,
            progress_receive_s: if repeat {
                previous.progress_receive_s
            } else {
                receive_s
            },
        });
        event_s + offset_s
    }
}
