//! Speed changes no result: the streaming, parallel canonical reader (and `veloframe estimate`,
//! which uses it) gives exactly what a sequential whole-file read gives — the same samples, the
//! same warnings, the same errors and byte-identical `--json` — on several rides, with chunk
//! sizes that cut lines everywhere; and so does a file given piece by piece (`PushReader`, the
//! dashboard's read), on those rides and every fixture.

use std::process::Command;

use veloframe::read::{
    read_ride, stream_ride, write_canonical_csv, PushReader, RideSummary, StreamOptions,
};
use veloframe::{report, sim, Estimator, Sample, Settings};

fn simulated_csv(scenario: &str, seed: u64, duration_s: f64) -> Vec<u8> {
    let ride = sim::simulate(&sim::Scenario::named(scenario).unwrap(), seed, duration_s);
    let mut csv = Vec::new();
    write_canonical_csv(&ride.samples, &mut csv).unwrap();
    csv
}

/// A ride with every recoverable problem the reader reports: a bad number, an empty required
/// cell, a short row, a duplicate and a backwards time, a gap, an over-long line, a comment,
/// CRLF line ends, a quoted extra cell with a comma, and no final line end.
fn troubled_csv() -> Vec<u8> {
    let text = String::from_utf8(simulated_csv("stop_and_go", 2, 200.0)).unwrap();
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    lines[100] = lines[100].replacen(',', ",zero,", 1);
    lines[200] = "# a comment".into();
    lines[300] = lines[300].split(',').take(3).collect::<Vec<_>>().join(",");
    lines[400] = lines[399].clone();
    lines[500] = lines[450].clone();
    lines[600] = format!("0.5,{}", "7".repeat(70_000));
    let cut = lines[1000].split_once(',').unwrap().1.to_string();
    lines[1000] = format!(",{cut}");
    lines.drain(5000..5100);
    lines[0].insert_str(0, "note,");
    for (i, line) in lines.iter_mut().enumerate().skip(1) {
        if !line.starts_with('#') {
            line.insert_str(
                0,
                if i % 7 == 0 {
                    "\"left, then right\","
                } else {
                    ","
                },
            );
        }
        if i % 3 == 0 {
            line.push('\r');
        }
    }
    let mut out = lines.join("\n");
    out.push_str("\n\n");
    out.push_str(&lines[lines.len() - 1].replace("\r", ""));
    out.into_bytes()
}

fn streamed(bytes: &[u8], options: &StreamOptions) -> (Vec<Sample>, RideSummary) {
    let mut samples = Vec::new();
    let summary = stream_ride(bytes, "ride.csv", options, &mut |s| samples.push(*s)).unwrap();
    (samples, summary)
}

fn rides() -> Vec<(&'static str, Vec<u8>)> {
    vec![
        ("commute_hills", simulated_csv("commute_hills", 3, 400.0)),
        ("motor_2d", simulated_csv("motor_2d", 1, 300.0)),
        ("no_barometer", simulated_csv("no_barometer", 4, 300.0)),
        ("troubled", troubled_csv()),
    ]
}

#[test]
fn streaming_on_several_threads_reads_what_a_whole_file_read_reads() {
    for (name, bytes) in rides() {
        let whole = read_ride(&bytes, "ride.csv").unwrap();
        for (threads, chunk_bytes) in [(1, 256 * 1024), (2, 256 * 1024), (2, 1000), (3, 65_537)] {
            let options = StreamOptions {
                threads,
                chunk_bytes,
            };
            let (samples, summary) = streamed(&bytes, &options);
            assert!(samples == whole.samples, "{name}: samples, {options:?}");
            assert_eq!(summary, RideSummary::of(&whole), "{name}: {options:?}");
        }
        if name == "troubled" {
            let codes: Vec<&str> = whole.warnings.iter().map(|w| w.code.as_str()).collect();
            for code in [
                "bad_number",
                "empty_required_cell",
                "short_row",
                "duplicate_time",
                "time_backwards",
                "time_gap",
                "line_too_long",
            ] {
                assert!(codes.contains(&code), "{code} in {codes:?}");
            }
        }
    }
}

#[test]
fn a_stream_fails_as_a_whole_file_read_fails() {
    let mut bad =
        String::from("time_s,acc_x_mps2,acc_y_mps2,acc_z_mps2,gyro_x_dps,gyro_y_dps,gyro_z_dps\n");
    for k in 0..5000 {
        bad.push_str(&format!("{k},x,0,9.81,0,0,0\n"));
    }
    let header_only = "time_s,acc_x_mps2,acc_y_mps2,acc_z_mps2,gyro_x_dps,gyro_y_dps,gyro_z_dps\n"
        .to_string()
        + &"#\n".repeat(40_000);
    for bytes in [bad.into_bytes(), header_only.into_bytes()] {
        let whole = read_ride(&bytes, "ride.csv").unwrap_err();
        for threads in [1, 2] {
            let options = StreamOptions {
                threads,
                chunk_bytes: 4096,
            };
            let streamed = stream_ride(bytes.as_slice(), "ride.csv", &options, &mut |_| {});
            assert_eq!(streamed.unwrap_err(), whole);
        }
    }
}

/// The `--json` of a sequential whole-file read, in process.
fn sequential_json(bytes: &[u8], name: &str) -> String {
    let ride = read_ride(bytes, name).unwrap();
    let mut estimator = Estimator::new(Settings::default()).unwrap();
    estimator.update_batch(&ride.samples);
    report::estimate_json(&RideSummary::of(&ride), &estimator.estimate())
}

#[test]
fn estimate_json_from_the_parallel_stream_is_byte_identical_to_a_sequential_read() {
    let dir = std::env::temp_dir().join(format!("veloframe-stream-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for (name, bytes) in rides() {
        let path = dir.join(format!("{name}.csv"));
        std::fs::write(&path, &bytes).unwrap();
        let expected = sequential_json(&bytes, &format!("{name}.csv"));
        for jobs in ["1", "2"] {
            let out = Command::new(env!("CARGO_BIN_EXE_veloframe"))
                .args(["estimate", path.to_str().unwrap(), "--json", "--jobs", jobs])
                .output()
                .unwrap();
            assert!(
                out.status.success(),
                "{}",
                String::from_utf8_lossy(&out.stderr)
            );
            let stdout = String::from_utf8(out.stdout).unwrap();
            assert_eq!(stdout, expected.clone() + "\n", "{name}, --jobs {jobs}");
        }
    }
}

/// Gives `bytes`, then fails: a disk or pipe error in the middle of a ride.
struct FailingAfter<'a> {
    bytes: &'a [u8],
}

impl std::io::Read for FailingAfter<'_> {
    fn read(&mut self, out: &mut [u8]) -> std::io::Result<usize> {
        if self.bytes.is_empty() {
            return Err(std::io::Error::other("the disk went away"));
        }
        let n = out.len().min(self.bytes.len()).min(4096);
        out[..n].copy_from_slice(&self.bytes[..n]);
        self.bytes = &self.bytes[n..];
        Ok(n)
    }
}

#[test]
fn a_read_error_in_the_middle_is_an_io_error_naming_the_file() {
    let bytes = simulated_csv("flat", 1, 60.0);
    for threads in [1, 2] {
        let options = StreamOptions {
            threads,
            chunk_bytes: 16 * 1024,
        };
        let input = FailingAfter {
            bytes: &bytes[..bytes.len() / 2],
        };
        let error = stream_ride(input, "ride.csv", &options, &mut |_| {}).unwrap_err();
        assert_eq!(
            error,
            veloframe::Error::Io {
                path: "ride.csv".into(),
                message: "the disk went away".into()
            },
            "{threads} threads"
        );
    }
}

/// The ride read from pieces of `piece` bytes (the last one shorter).
fn pushed(bytes: &[u8], name: &str, piece: usize) -> veloframe::Result<veloframe::read::Ride> {
    let mut reader = PushReader::with_expected_bytes(name, bytes.len());
    for part in bytes.chunks(piece) {
        reader.push(part);
    }
    reader.finish()
}

#[test]
fn a_file_given_in_pieces_reads_what_the_whole_file_reads() {
    let mut files: Vec<(String, Vec<u8>)> = rides()
        .into_iter()
        .map(|(name, bytes)| (format!("{name}.csv"), bytes))
        .collect();
    let data = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data");
    for entry in std::fs::read_dir(&data).unwrap() {
        let path = entry.unwrap().path();
        if path.is_file() && path.extension().is_some_and(|e| e != "md") {
            let name = path.file_name().unwrap().to_string_lossy().into_owned();
            files.push((name, std::fs::read(&path).unwrap()));
        }
    }
    assert!(files.len() >= 10, "{} files", files.len());
    for (name, bytes) in &files {
        let whole = read_ride(bytes, name);
        for piece in [1, 3, 1000, 65_535, 65_537, 1 << 20, bytes.len().max(1)] {
            if piece == 1 && bytes.len() > 300_000 {
                continue;
            }
            assert!(
                pushed(bytes, name, piece) == whole,
                "{name}, pieces of {piece} bytes"
            );
        }
    }
}

#[test]
fn a_file_given_in_pieces_fails_as_the_whole_file_fails() {
    let header = "time_s,acc_x_mps2,acc_y_mps2,acc_z_mps2,gyro_x_dps,gyro_y_dps,gyro_z_dps\n";
    let cases = [
        format!("{header}{}", "1,x,0,9.81,0,0,0\n".repeat(5000)),
        format!("{header}{}", "#\n".repeat(40_000)),
        format!(
            "time_s,acc_x_mps2,acc_y_mps2\n{}",
            "0,0,9.81\n".repeat(10_000)
        ),
        String::new(),
        " \n\n".into(),
    ];
    for text in cases {
        let whole = read_ride(text.as_bytes(), "ride.csv").unwrap_err();
        for piece in [1, 4096, 70_000] {
            let error = pushed(text.as_bytes(), "ride.csv", piece).unwrap_err();
            let start = &text[..text.len().min(40)];
            assert_eq!(error, whole, "pieces of {piece}: {start}");
        }
    }
}
