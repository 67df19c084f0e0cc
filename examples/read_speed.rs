//! Measures canonical ride CSV speed: a 1-hour 100 Hz ride (360,000 rows), written then read.
//! `cargo run --release --example read_speed`

use std::time::Instant;
use veloframe::read::{read_ride, write_canonical_csv, CanonicalCsvReader, PushReader};

#[path = "support/synthetic.rs"]
mod synthetic;

/// The pieces the dashboard's worker parses a file in (`PARSE_PIECE_BYTES` in www/worker.js).
const PIECE_BYTES: usize = 4 << 20;

fn main() {
    let rows = 360_000usize;
    let samples = synthetic::phone_like_ride(rows);
    let start = Instant::now();
    let mut bytes = Vec::with_capacity(rows * 80);
    write_canonical_csv(&samples, &mut bytes).expect("write to memory");
    let write_s = start.elapsed().as_secs_f64();
    let mb = bytes.len() as f64 / 1e6;
    println!("canonical CSV: {rows} rows, {mb:.1} MB");
    println!(
        "write_canonical_csv: {:.3} s, {:.0} MB/s",
        write_s,
        mb / write_s
    );

    let mut best_read = f64::INFINITY;
    let mut best_stream = f64::INFINITY;
    let mut best_pieces = f64::INFINITY;
    for _ in 0..3 {
        let start = Instant::now();
        let ride = read_ride(&bytes, "bench.csv").expect("valid file");
        best_read = best_read.min(start.elapsed().as_secs_f64());
        assert_eq!(ride.samples, samples);
        let start = Instant::now();
        let reader = CanonicalCsvReader::new(bytes.as_slice(), "bench.csv").expect("header");
        let n = reader.filter(Result::is_ok).count();
        best_stream = best_stream.min(start.elapsed().as_secs_f64());
        assert_eq!(n, rows);
        let start = Instant::now();
        let mut reader = PushReader::with_expected_bytes("bench.csv", bytes.len());
        bytes
            .chunks(PIECE_BYTES)
            .for_each(|piece| reader.push(piece));
        let ride = reader.finish().expect("valid file");
        best_pieces = best_pieces.min(start.elapsed().as_secs_f64());
        assert_eq!(ride.samples, samples);
    }
    println!(
        "read_ride (best of 3): {:.3} s, {:.0} MB/s, {:.1} M rows/s",
        best_read,
        mb / best_read,
        rows as f64 / best_read / 1e6
    );
    println!(
        "CanonicalCsvReader streaming (best of 3): {:.3} s, {:.0} MB/s",
        best_stream,
        mb / best_stream
    );

    println!(
        "PushReader, {} MiB pieces (the dashboard's read; best of 3): {:.3} s, {:.0} MB/s",
        PIECE_BYTES >> 20,
        best_pieces,
        mb / best_pieces
    );

    // The dialect path (delimiter, units, column names), on the same data tab-separated.
    let tabs: Vec<u8> = bytes
        .iter()
        .map(|&b| if b == b',' { b'\t' } else { b })
        .collect();
    let start = Instant::now();
    let ride = read_ride(&tabs, "bench.tsv").expect("valid file");
    let dialect_s = start.elapsed().as_secs_f64();
    assert_eq!(ride.format, "csv");
    assert_eq!(ride.samples.len(), rows);
    println!(
        "read_ride, tab-separated (dialect path): {:.3} s, {:.0} MB/s",
        dialect_s,
        mb / dialect_s
    );
}
