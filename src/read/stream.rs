//! Reading a ride from a byte stream without holding it: the canonical CSV streams (on several
//! cores, see [`super::parallel`]); every other format is read whole by [`super::read_ride`].
//! Either way each sample goes to a sink in order, and the result is the same as
//! [`super::read_ride`]'s, sample for sample and warning for warning.

use std::io::{BufReader, Read};

use super::canonical::CanonicalRows;
use super::canonical_reader::{read_header, CanonicalCsvReader};
use super::dispatch::read_ride;
use super::parallel::{self, Plan};
use super::ride::{no_samples_error, RideSummary, RideTally};
use super::sniff::{is_canonical_start, TEXT_HEAD_BYTES};
use super::units::SpeedSource;
use crate::{Error, Result, Sample};

/// How [`stream_ride`] reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct StreamOptions {
    /// Threads parsing the canonical CSV; 1 reads on the calling thread alone.
    pub threads: usize,
    /// Bytes per chunk handed to a parsing thread (whole lines; about 256 KiB is a good size).
    pub chunk_bytes: usize,
}

impl Default for StreamOptions {
    /// All cores, 256 KiB chunks.
    fn default() -> Self {
        StreamOptions {
            threads: std::thread::available_parallelism().map_or(1, |n| n.get()),
            chunk_bytes: 256 * 1024,
        }
    }
}

/// Reads a ride from `input`, giving each sample to `sink` in order as it is read, and returns
/// what was read. The canonical CSV is never held whole: memory does not grow with its length.
/// Other formats (CSV dialects, FIT, ZIP exports) are read whole first. Samples, warnings and
/// errors are exactly those of [`super::read_ride`] on the same bytes.
pub fn stream_ride<R: Read + Send>(
    mut input: R,
    source_name: &str,
    options: &StreamOptions,
    sink: &mut dyn FnMut(&Sample),
) -> Result<RideSummary> {
    let io = |e: std::io::Error| Error::Io {
        path: source_name.to_string(),
        message: e.to_string(),
    };
    let mut head = Vec::with_capacity(TEXT_HEAD_BYTES);
    (&mut input)
        .take(TEXT_HEAD_BYTES as u64)
        .read_to_end(&mut head)
        .map_err(io)?;
    if head.len() < TEXT_HEAD_BYTES || !is_canonical_start(&head) {
        input.read_to_end(&mut head).map_err(io)?;
        let ride = read_ride(&head, source_name)?;
        ride.samples.iter().for_each(&mut *sink);
        return Ok(RideSummary::of(&ride));
    }
    let whole = std::io::Cursor::new(head).chain(input);
    stream_canonical(whole, source_name, options, sink)
}

fn stream_canonical<R: Read + Send>(
    input: R,
    source_name: &str,
    options: &StreamOptions,
    sink: &mut dyn FnMut(&Sample),
) -> Result<RideSummary> {
    let mut tally = RideTally::default();
    let mut counted = |sample: &Sample| {
        tally.see(sample);
        sink(sample);
    };
    let buffered = BufReader::with_capacity(64 * 1024, input);
    let (rows_seen, warnings) = if options.threads <= 1 {
        let mut reader = CanonicalCsvReader::new(buffered, source_name)?;
        for sample in reader.by_ref() {
            counted(&sample?);
        }
        (reader.rows_seen(), reader.take_warnings())
    } else {
        let mut buffered = buffered;
        let (layout, header_line) = read_header(&mut buffered, source_name)?;
        let mut rows = CanonicalRows::new(layout, source_name);
        let plan = Plan {
            parser_threads: options.threads,
            chunk_bytes: options.chunk_bytes,
        };
        parallel::read_rows(buffered, &mut rows, header_line, plan, &mut counted)?;
        (rows.rows_seen(), rows.finish())
    };
    if tally.samples() == 0 {
        return Err(no_samples_error(source_name, rows_seen, &warnings));
    }
    Ok(RideSummary {
        warnings: warnings.into_vec(),
        format: "canonical_csv".to_string(),
        source_name: source_name.to_string(),
        channels: tally.channels(SpeedSource::Wheel),
        samples: tally.samples(),
        duration_s: tally.duration_s(),
    })
}
