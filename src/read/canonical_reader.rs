//! The streaming canonical CSV reader on one thread: one line in memory at a time.

use std::io::BufRead;

use super::canonical::{clean_line, is_skippable, CanonicalLayout, CanonicalRows, LineOutcome};
use super::columns::MAX_LINE_BYTES;
use crate::error::{location, Warnings};
use crate::{Error, Result, Sample, Warning};

/// Streaming reader of the canonical ride CSV: memory stays proportional to one line.
///
/// Yields each accepted [`Sample`]; rows with problems are skipped and counted as warnings
/// (see [`CanonicalCsvReader::finish`]). An `Err` item is fatal (an I/O error); iteration ends
/// after it.
///
/// ```
/// use veloframe::read::CanonicalCsvReader;
/// let csv = "time_s,acc_x_mps2,acc_y_mps2,acc_z_mps2,gyro_x_dps,gyro_y_dps,gyro_z_dps,speed_mps\n\
///            0,0,0,9.81,0,0,0,5.5\n0.01,0,0,9.81,0,0,0,\n";
/// let mut reader = CanonicalCsvReader::new(csv.as_bytes(), "ride.csv").unwrap();
/// let samples: Vec<_> = reader.by_ref().collect::<Result<_, _>>().unwrap();
/// assert_eq!(samples.len(), 2);
/// assert_eq!(samples[0].speed_mps, Some(5.5));
/// assert_eq!(samples[1].speed_mps, None);
/// assert!(reader.finish().is_empty());
/// ```
pub struct CanonicalCsvReader<R: BufRead> {
    input: R,
    source: String,
    rows: CanonicalRows,
    line_number: u64,
    line: Vec<u8>,
    done: bool,
}

/// Outcome of reading one line with a length limit.
enum LineRead {
    Line,
    TooLong(usize),
    End,
}

fn read_line_limited<R: BufRead>(input: &mut R, line: &mut Vec<u8>) -> std::io::Result<LineRead> {
    line.clear();
    let mut total = 0usize;
    let mut any = false;
    loop {
        let buffer = match input.fill_buf() {
            Ok(b) => b,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
            Err(e) => return Err(e),
        };
        if buffer.is_empty() {
            return Ok(if !any {
                LineRead::End
            } else if total > MAX_LINE_BYTES {
                LineRead::TooLong(total)
            } else {
                LineRead::Line
            });
        }
        any = true;
        let (chunk, found) = match memchr::memchr(b'\n', buffer) {
            Some(i) => (&buffer[..i], Some(i + 1)),
            None => (buffer, None),
        };
        if total + chunk.len() <= MAX_LINE_BYTES {
            line.extend_from_slice(chunk);
        }
        total += chunk.len();
        let used = found.unwrap_or(buffer.len());
        input.consume(used);
        if found.is_some() {
            return Ok(if total > MAX_LINE_BYTES {
                LineRead::TooLong(total)
            } else {
                LineRead::Line
            });
        }
    }
}

/// Reads up to and including the header (skipping blank and `#` comment lines and a byte-order
/// mark): the layout and the header's line number. `input` is left at the first data line.
pub(crate) fn read_header<R: BufRead>(
    input: &mut R,
    source_name: &str,
) -> Result<(CanonicalLayout, u64)> {
    let mut line = Vec::new();
    let mut line_number = 0u64;
    let parse_error = |line: Option<u64>, message: String| Error::Parse {
        location: location(source_name, line, None, None),
        message,
    };
    loop {
        let read = read_line_limited(input, &mut line).map_err(|e| Error::Io {
            path: source_name.into(),
            message: e.to_string(),
        })?;
        line_number += 1;
        match read {
            LineRead::End => {
                return Err(parse_error(
                    None,
                    "no header row: expected a line naming the columns, e.g. time_s,acc_x_mps2,…"
                        .into(),
                ))
            }
            LineRead::TooLong(n) => {
                return Err(parse_error(
                    Some(line_number),
                    format!(
                        "the header line is {n} bytes long (limit {MAX_LINE_BYTES}): not a ride CSV header"
                    ),
                ))
            }
            LineRead::Line => {}
        }
        let cleaned = clean_line(&line, line_number == 1);
        if !is_skippable(cleaned) {
            let layout = CanonicalLayout::from_header(cleaned, source_name, line_number)?;
            return Ok((layout, line_number));
        }
    }
}

impl<R: BufRead> CanonicalCsvReader<R> {
    /// Reads the header (skipping blank and `#` comment lines and a byte-order mark) and checks
    /// that every required column is there. Fails with [`Error::Parse`] when there is no header
    /// or a required column is missing, naming the missing and the found columns.
    pub fn new(mut input: R, source_name: &str) -> Result<Self> {
        let (layout, line_number) = read_header(&mut input, source_name)?;
        Ok(CanonicalCsvReader {
            input,
            source: source_name.to_string(),
            rows: CanonicalRows::new(layout, source_name),
            line_number,
            line: Vec::new(),
            done: false,
        })
    }

    /// Data rows read so far (accepted or not; blank and comment lines excluded).
    pub fn rows_seen(&self) -> u64 {
        self.rows.rows_seen()
    }

    /// Samples yielded so far.
    pub fn samples_accepted(&self) -> u64 {
        self.rows.samples_accepted()
    }

    /// Ends reading and returns the warnings: counts and first locations of skipped rows, gaps,
    /// clipping. Call after the iterator is exhausted (rows not yet read are not examined).
    pub fn finish(mut self) -> Vec<Warning> {
        self.rows.finish_into_vec()
    }

    pub(crate) fn take_warnings(&mut self) -> Warnings {
        self.rows.finish()
    }
}

impl<R: BufRead> CanonicalCsvReader<R> {
    /// The next line parsed where it lies, when the input's buffer holds it whole (most lines):
    /// no copy. `Ok(None)` leaves the line (cut by the buffer's end, or the last one) to
    /// [`read_line_limited`].
    #[inline]
    fn line_in_buffer(&mut self) -> std::io::Result<Option<LineOutcome>> {
        let buffer = match self.input.fill_buf() {
            Ok(b) => b,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => return Ok(None),
            Err(e) => return Err(e),
        };
        let Some(end) = memchr::memchr(b'\n', buffer) else {
            return Ok(None);
        };
        let outcome = self.rows.layout().parse_line(&buffer[..end]);
        self.input.consume(end + 1);
        Ok(Some(outcome))
    }

    /// Ends iteration on an I/O error: the item to yield.
    fn fail(&mut self, e: std::io::Error) -> Option<Result<Sample>> {
        self.done = true;
        Some(Err(Error::Io {
            path: self.source.clone(),
            message: e.to_string(),
        }))
    }
}

impl<R: BufRead> Iterator for CanonicalCsvReader<R> {
    type Item = Result<Sample>;

    fn next(&mut self) -> Option<Result<Sample>> {
        while !self.done {
            let outcome = match self.line_in_buffer() {
                Ok(Some(outcome)) => outcome,
                Ok(None) => match read_line_limited(&mut self.input, &mut self.line) {
                    Ok(LineRead::End) => {
                        self.done = true;
                        return None;
                    }
                    Ok(LineRead::TooLong(n)) => LineOutcome::TooLong(n),
                    Ok(LineRead::Line) => self.rows.layout().parse_line(&self.line),
                    Err(e) => return self.fail(e),
                },
                Err(e) => return self.fail(e),
            };
            self.line_number += 1;
            if let Some(sample) = self.rows.accept(outcome, self.line_number) {
                return Some(Ok(sample));
            }
        }
        None
    }
}
