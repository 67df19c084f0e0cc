//! The canonical CSV on several cores: the bytes are cut into chunks at line ends, parser threads
//! turn each chunk's lines into [`LineOutcome`]s, and the calling thread takes the chunks back in
//! file order ([`CanonicalRows::accept`]: line numbers, warnings, checks) and hands each sample to
//! a sink — so the result is the same as the one-thread reader's, whatever the timing.
//!
//! Memory is bounded by the chunk size times the number of chunk buffers in flight (they are
//! recycled, not reallocated), not by the file's length.

use std::collections::BTreeMap;
use std::io::Read;
use std::sync::mpsc::{sync_channel, Receiver, SyncSender};
use std::sync::{Arc, Mutex};

use super::canonical::{CanonicalLayout, CanonicalRows, LineOutcome};
use super::columns::MAX_LINE_BYTES;
use crate::{Error, Result, Sample};

/// One chunk's bytes (whole lines) and, once parsed, one outcome per line.
#[derive(Default)]
struct Chunk {
    bytes: Vec<u8>,
    /// A line too long to hold, met where this chunk starts: its length, bytes (then `bytes` is empty).
    long_line: Option<usize>,
    outcomes: Vec<LineOutcome>,
}

type Parsed = (u64, std::result::Result<Chunk, String>);

/// How the parallel reader cuts and spreads the work.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Plan {
    pub parser_threads: usize,
    pub chunk_bytes: usize,
}

impl Plan {
    fn buffers(&self) -> usize {
        2 * self.parser_threads + 2
    }
}

/// Reads the data lines after the header (`input` starts at the line after `header_line`) and
/// gives each accepted sample to `sink`, in file order.
pub(crate) fn read_rows<R: Read + Send>(
    input: R,
    rows: &mut CanonicalRows,
    header_line: u64,
    plan: Plan,
    sink: &mut dyn FnMut(&Sample),
) -> Result<()> {
    let buffers = plan.buffers();
    let (token_tx, token_rx) = sync_channel::<Chunk>(buffers);
    for _ in 0..buffers {
        // Cannot fail: the channel holds exactly `buffers` chunks and its receiver is alive.
        let _ = token_tx.send(Chunk::default());
    }
    let (work_tx, work_rx) = sync_channel::<(u64, Chunk)>(buffers);
    let (done_tx, done_rx) = sync_channel::<Parsed>(buffers);
    // Shared by the parser threads only: when they have all stopped, the reader's sends fail.
    let work_rx = Arc::new(Mutex::new(work_rx));
    let layout = rows.layout().clone();
    std::thread::scope(|scope| {
        let reader_done = done_tx.clone();
        scope.spawn(move || cut_chunks(input, plan.chunk_bytes, token_rx, work_tx, reader_done));
        for _ in 0..plan.parser_threads.max(1) {
            let (work_rx, done_tx, layout) = (Arc::clone(&work_rx), done_tx.clone(), &layout);
            scope.spawn(move || parse_chunks(&work_rx, done_tx, layout));
        }
        drop(work_rx);
        drop(done_tx);
        take_in_order(done_rx, token_tx, rows, header_line, sink)
    })
}

/// The calling thread's part: chunks back in order, each line accepted, buffers returned.
fn take_in_order(
    done_rx: Receiver<Parsed>,
    token_tx: SyncSender<Chunk>,
    rows: &mut CanonicalRows,
    header_line: u64,
    sink: &mut dyn FnMut(&Sample),
) -> Result<()> {
    let mut pending: BTreeMap<u64, std::result::Result<Chunk, String>> = BTreeMap::new();
    let mut next = 0u64;
    let mut line_number = header_line;
    for (seq, parsed) in done_rx.iter() {
        pending.insert(seq, parsed);
        while let Some(parsed) = pending.remove(&next) {
            let mut chunk = parsed.map_err(|message| Error::Io {
                path: rows.source().to_string(),
                message,
            })?;
            for outcome in chunk.outcomes.drain(..) {
                line_number += 1;
                if let Some(sample) = rows.accept(outcome, line_number) {
                    sink(&sample);
                }
            }
            next += 1;
            // The reader may have stopped (end of input): then the buffer is simply dropped.
            let _ = token_tx.send(chunk);
        }
    }
    Ok(())
}

/// Reads until `bytes` holds at least `target` bytes or the input ends (`true` at the end).
/// `read_to_end` reads into the spare capacity the recycled buffer already has, without zeroing
/// it first (a `resize` did, which cost ~4 % of the 1-hour ride's CPU time in `perf`).
fn fill<R: Read>(input: &mut R, bytes: &mut Vec<u8>, target: usize) -> std::io::Result<bool> {
    let Some(wanted) = target.checked_sub(bytes.len()).filter(|&n| n > 0) else {
        return Ok(false);
    };
    bytes.reserve(wanted);
    let got = input.by_ref().take(wanted as u64).read_to_end(bytes)?;
    Ok(got < wanted)
}

/// Reads past the end of an over-long line: its remaining length, and what follows its `\n`.
fn skip_line<R: Read>(input: &mut R, carry: &mut Vec<u8>) -> std::io::Result<usize> {
    let mut skipped = 0usize;
    let mut scratch = vec![0u8; 64 * 1024];
    loop {
        let n = match input.read(&mut scratch) {
            Ok(0) => return Ok(skipped),
            Ok(n) => n,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
            Err(e) => return Err(e),
        };
        match memchr::memchr(b'\n', &scratch[..n]) {
            Some(i) => {
                carry.extend_from_slice(&scratch[i + 1..n]);
                return Ok(skipped + i);
            }
            None => skipped += n,
        }
    }
}

/// The reader thread: fills recycled buffers with whole lines and numbers them.
fn cut_chunks<R: Read>(
    mut input: R,
    chunk_bytes: usize,
    tokens: Receiver<Chunk>,
    work: SyncSender<(u64, Chunk)>,
    done: SyncSender<Parsed>,
) {
    let mut carry: Vec<u8> = Vec::new();
    let mut seq = 0u64;
    let mut at_end = false;
    while !at_end {
        let Ok(mut chunk) = tokens.recv() else {
            return;
        };
        chunk.bytes.clear();
        chunk.bytes.append(&mut carry);
        chunk.long_line = None;
        match next_chunk(&mut input, &mut chunk, &mut carry, chunk_bytes) {
            Ok(end) => at_end = end,
            Err(e) => {
                let _ = done.send((seq, Err(e.to_string())));
                return;
            }
        }
        if chunk.bytes.is_empty() && chunk.long_line.is_none() {
            return;
        }
        if work.send((seq, chunk)).is_err() {
            return;
        }
        seq += 1;
    }
}

/// Fills one chunk: whole lines up to about `chunk_bytes`, the rest of a cut line into `carry`.
fn next_chunk<R: Read>(
    input: &mut R,
    chunk: &mut Chunk,
    carry: &mut Vec<u8>,
    chunk_bytes: usize,
) -> std::io::Result<bool> {
    let mut target = chunk_bytes.max(1);
    loop {
        if fill(input, &mut chunk.bytes, target)? {
            return Ok(true);
        }
        match memchr::memrchr(b'\n', &chunk.bytes) {
            Some(i) => {
                carry.extend_from_slice(&chunk.bytes[i + 1..]);
                chunk.bytes.truncate(i + 1);
                return Ok(false);
            }
            // The buffer starts a line and holds no line end: one line longer than the limit.
            None if chunk.bytes.len() > MAX_LINE_BYTES => {
                let seen = chunk.bytes.len();
                chunk.bytes.clear();
                chunk.long_line = Some(seen + skip_line(input, carry)?);
                return Ok(false);
            }
            None => target = chunk.bytes.len() + chunk_bytes.max(1),
        }
    }
}

/// A parser thread: one outcome per line of each chunk it takes.
fn parse_chunks(
    work: &Mutex<Receiver<(u64, Chunk)>>,
    done: SyncSender<Parsed>,
    layout: &CanonicalLayout,
) {
    loop {
        let next = match work.lock() {
            Ok(receiver) => receiver.recv(),
            Err(_) => return,
        };
        let Ok((seq, mut chunk)) = next else {
            return;
        };
        chunk.outcomes.clear();
        if let Some(n) = chunk.long_line {
            chunk.outcomes.push(LineOutcome::TooLong(n));
        } else {
            let body = chunk.bytes.strip_suffix(b"\n").unwrap_or(&chunk.bytes);
            let mut start = 0;
            for end in memchr::memchr_iter(b'\n', body) {
                chunk.outcomes.push(layout.parse_line(&body[start..end]));
                start = end + 1;
            }
            chunk.outcomes.push(layout.parse_line(&body[start..]));
        }
        if done.send((seq, Ok(chunk))).is_err() {
            return;
        }
    }
}
