//! A ride file given in pieces (the dashboard's worker parses a file piece by piece to show how far
//! it has got): the canonical CSV is parsed piece by piece, so only the unfinished last line of a
//! piece is held; any other format is kept and read whole at the end. Whatever the pieces, the
//! result is exactly [`super::read_ride`]'s on the whole bytes: the same samples, warnings and
//! errors.

use super::canonical::{CanonicalLayout, CanonicalRows, LineOutcome};
use super::canonical_reader::read_header;
use super::columns::MAX_LINE_BYTES;
use super::ride::finish_ride;
use super::sniff::{is_canonical_start, TEXT_HEAD_BYTES};
use super::units::SpeedSource;
use super::{read_ride, Ride};
use crate::{Result, Sample};

/// A canonical row is rarely shorter than this, bytes: room for a file's samples is made once from
/// its size (as the whole-file read does).
const MIN_ROW_BYTES: usize = 60;

/// Reads one ride file from pieces given in order ([`PushReader::push`]), then
/// [`PushReader::finish`].
///
/// ```
/// use veloframe::read::{read_ride, PushReader};
/// let csv = "time_s,acc_x_mps2,acc_y_mps2,acc_z_mps2,gyro_x_dps,gyro_y_dps,gyro_z_dps\n\
///            0,0,0,9.81,0,0,0\n0.01,0,0,9.81,0,0,0\n";
/// let mut reader = PushReader::new("ride.csv");
/// for piece in csv.as_bytes().chunks(7) {
///     reader.push(piece);
/// }
/// assert_eq!(reader.finish().unwrap(), read_ride(csv.as_bytes(), "ride.csv").unwrap());
/// ```
#[derive(Debug)]
pub struct PushReader {
    source_name: String,
    /// The file's size when known beforehand (0: unknown), bytes.
    expected_bytes: usize,
    state: State,
}

#[derive(Debug)]
enum State {
    /// Not yet known whether this is the canonical CSV: the first bytes.
    Head(Vec<u8>),
    /// Not the canonical CSV: every byte, read whole at the end.
    Whole(Vec<u8>),
    /// The canonical CSV, after its header.
    Canonical(Box<Lines>),
}

/// The canonical CSV's data lines, parsed as they complete.
#[derive(Debug)]
struct Lines {
    rows: CanonicalRows,
    line_number: u64,
    samples: Vec<Sample>,
    /// The start of a line whose end has not arrived (at most [`MAX_LINE_BYTES`] + 1 of it).
    partial: Vec<u8>,
    /// The unfinished line's length so far, bytes (beyond `partial` once it is too long to keep).
    partial_len: usize,
}

impl Lines {
    fn new(layout: CanonicalLayout, source_name: &str, header_line: u64, rows: usize) -> Lines {
        Lines {
            rows: CanonicalRows::new(layout, source_name),
            line_number: header_line,
            samples: Vec::with_capacity(rows),
            partial: Vec::new(),
            partial_len: 0,
        }
    }

    fn take(&mut self, outcome: LineOutcome) {
        self.line_number += 1;
        if let Some(sample) = self.rows.accept(outcome, self.line_number) {
            self.samples.push(sample);
        }
    }

    /// The unfinished line, its end reached: its outcome, and a fresh start.
    fn close_partial(&mut self) {
        let outcome = if self.partial_len > MAX_LINE_BYTES {
            LineOutcome::TooLong(self.partial_len)
        } else {
            self.rows.layout().parse_line(&self.partial)
        };
        self.take(outcome);
        self.partial.clear();
        self.partial_len = 0;
    }

    fn extend_partial(&mut self, bytes: &[u8]) {
        let room = (MAX_LINE_BYTES + 1).saturating_sub(self.partial.len());
        self.partial
            .extend_from_slice(&bytes[..bytes.len().min(room)]);
        self.partial_len += bytes.len();
    }

    /// Parses every line the bytes complete; keeps the unfinished last one.
    fn push(&mut self, mut bytes: &[u8]) {
        if self.partial_len > 0 {
            let Some(end) = memchr::memchr(b'\n', bytes) else {
                self.extend_partial(bytes);
                return;
            };
            self.extend_partial(&bytes[..end]);
            self.close_partial();
            bytes = &bytes[end + 1..];
        }
        let Some(last_end) = memchr::memrchr(b'\n', bytes) else {
            self.extend_partial(bytes);
            return;
        };
        let mut start = 0;
        for end in memchr::memchr_iter(b'\n', &bytes[..=last_end]) {
            let outcome = self.rows.layout().parse_line(&bytes[start..end]);
            self.take(outcome);
            start = end + 1;
        }
        self.extend_partial(&bytes[last_end + 1..]);
    }

    fn finish(mut self, source_name: &str) -> Result<Ride> {
        if self.partial_len > 0 {
            self.close_partial();
        }
        let rows = self.rows.rows_seen();
        let warnings = self.rows.finish();
        let format = "canonical_csv";
        finish_ride(
            self.samples,
            warnings,
            format,
            source_name,
            SpeedSource::Wheel,
            rows,
        )
    }
}

impl PushReader {
    /// A reader for the file named `source_name` (the name errors and warnings give).
    pub fn new(source_name: &str) -> PushReader {
        PushReader::with_expected_bytes(source_name, 0)
    }

    /// A reader for a file of about `bytes` bytes (its size, when known before it is read).
    pub fn with_expected_bytes(source_name: &str, bytes: usize) -> PushReader {
        PushReader {
            source_name: source_name.to_string(),
            expected_bytes: bytes,
            state: State::Head(Vec::new()),
        }
    }

    /// Takes the next piece of the file. Errors, if any, come from [`PushReader::finish`].
    pub fn push(&mut self, bytes: &[u8]) {
        match &mut self.state {
            State::Whole(all) => all.extend_from_slice(bytes),
            State::Canonical(lines) => lines.push(bytes),
            State::Head(head) => {
                head.extend_from_slice(bytes);
                if head.len() >= TEXT_HEAD_BYTES {
                    let head = std::mem::take(head);
                    self.state = self.decide(head);
                }
            }
        }
    }

    /// The first bytes (at least [`TEXT_HEAD_BYTES`]) tell the canonical CSV from the rest.
    fn decide(&self, head: Vec<u8>) -> State {
        if !is_canonical_start(&head) {
            return State::Whole(head);
        }
        let mut rest: &[u8] = &head;
        match read_header(&mut rest, &self.source_name) {
            Ok((layout, header_line)) => {
                let rows = self.expected_bytes / MIN_ROW_BYTES;
                let mut lines = Lines::new(layout, &self.source_name, header_line, rows);
                lines.push(rest);
                State::Canonical(Box::new(lines))
            }
            // Not met after `is_canonical_start` (the header is whole and names every required
            // column); the whole-file read gives the error, so it shall.
            Err(_) => State::Whole(head),
        }
    }

    /// The ride, after the last piece.
    pub fn finish(self) -> Result<Ride> {
        match self.state {
            State::Head(bytes) | State::Whole(bytes) => read_ride(&bytes, &self.source_name),
            State::Canonical(lines) => lines.finish(&self.source_name),
        }
    }
}
