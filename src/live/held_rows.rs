//! [`HeldRows`]: assembled rows kept open for a few seconds so that a value timed in the past — a
//! wheel speed or cadence at its mapped event time (see [`super::event_clock`]) — lands on the row
//! a ride file would hold it in, before the rows go to the recording and the estimator.
//!
//! A row is *open* until the receive clock has moved `hold_s` past it, then *settled* (ready to
//! drain). A value at time `t` goes to the first open row with `time_s ≥ t`; when that row was
//! already settled it goes to the oldest open row and is counted late; when no row is that late yet
//! it waits (the assembler's pending slot) for the next row.

use crate::Sample;
use std::collections::VecDeque;

/// Which optional channel of a row.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Channel {
    /// `speed_mps`.
    Speed,
    /// `cadence_rpm`.
    Cadence,
    /// `pressure_pa`.
    Pressure,
}

impl Channel {
    /// The row's slot for this channel.
    pub fn slot(self, row: &mut Sample) -> &mut Option<f64> {
        match self {
            Channel::Speed => &mut row.speed_mps,
            Channel::Cadence => &mut row.cadence_rpm,
            Channel::Pressure => &mut row.pressure_pa,
        }
    }
}

/// Where [`HeldRows::attach`] put a value.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Attached {
    /// On the open row it belongs to.
    OnTime,
    /// On the row it belongs to, replacing a value already there.
    Replaced,
    /// Its row was already settled: on the oldest open row instead.
    Late,
    /// No row at or after its time yet: the caller keeps it for the next row.
    NotYet,
}

/// Open and settled rows; see the module docs.
#[derive(Debug, Clone, Default)]
pub struct HeldRows {
    open: VecDeque<Sample>,
    ready: Vec<Sample>,
    last_settled_time_s: Option<f64>,
}

impl HeldRows {
    /// Adds a new (latest) row, open.
    pub fn push(&mut self, row: Sample) {
        self.open.push_back(row);
    }

    /// Puts `value` on the row it belongs to at time `t`; see [`Attached`].
    pub fn attach(&mut self, channel: Channel, value: f64, t: f64) -> Attached {
        let index = self.open.partition_point(|row| row.time_s < t);
        let Some(row) = self.open.get_mut(index) else {
            return Attached::NotYet;
        };
        let late = index == 0 && self.last_settled_time_s.is_some_and(|s| s >= t);
        let slot = channel.slot(row);
        let replaced = slot.is_some();
        *slot = Some(value);
        match (late, replaced) {
            (true, _) => Attached::Late,
            (false, true) => Attached::Replaced,
            (false, false) => Attached::OnTime,
        }
    }

    /// Settles the open rows with `time_s ≤ until_s`.
    pub fn settle_until(&mut self, until_s: f64) {
        while self.open.front().is_some_and(|row| row.time_s <= until_s) {
            self.settle_front();
        }
    }

    /// Settles every open row.
    pub fn settle_all(&mut self) -> usize {
        let n = self.open.len();
        while !self.open.is_empty() {
            self.settle_front();
        }
        n
    }

    fn settle_front(&mut self) {
        if let Some(row) = self.open.pop_front() {
            self.last_settled_time_s = Some(row.time_s);
            self.ready.push(row);
        }
    }

    /// Settled rows not drained yet.
    pub fn ready_len(&self) -> usize {
        self.ready.len()
    }

    /// Rows still open.
    pub fn open_len(&self) -> usize {
        self.open.len()
    }

    /// The open rows, oldest first (a snapshot: they may still receive values).
    pub fn open_rows(&self) -> impl Iterator<Item = &Sample> {
        self.open.iter()
    }

    /// Takes the settled rows.
    pub fn drain(&mut self) -> Vec<Sample> {
        std::mem::take(&mut self.ready)
    }

    /// Appends the settled rows to `out`.
    pub fn drain_into(&mut self, out: &mut Vec<Sample>) {
        out.append(&mut self.ready);
    }
}
