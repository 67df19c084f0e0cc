//! Measures the dialect reader's cell splitting (`split_cells`, hand-written) against csv-core
//! (issue 14: "the csv crate (or csv-core) where quoting matters if it keeps the measured speed"),
//! on a 1-hour 100 Hz ride (360,000 rows) in two dialects: semicolon-separated with decimal commas
//! and a quoted header, and comma-separated with every number quoted (`"1,25"`, where quoting
//! matters); then the whole `read_ride` of each file. csv-core is measured the way the reader would
//! need it (cells as they stand in the line, quotes kept) and its own way (cells unquoted).
//! `cargo run --release --example dialect_split_speed`

use std::time::Instant;
use veloframe::read::{read_ride, split_cells, write_canonical_csv};

#[path = "support/synthetic.rs"]
mod synthetic;

/// Counts cells and their bytes (quotes trimmed) as a checksum of one way of splitting.
fn checksum<'a>(cells: impl Iterator<Item = &'a str>, sum: &mut (usize, usize)) {
    for cell in cells {
        sum.0 += 1;
        sum.1 += cell.trim_matches('"').len();
    }
}

/// The reader's own `split_cells` on every line.
fn hand_written(text: &str, delimiter: u8) -> (usize, usize) {
    let mut sum = (0, 0);
    for line in text.lines() {
        checksum(split_cells(line, delimiter).into_iter(), &mut sum);
    }
    sum
}

/// csv-core as the reader would need it: each cell as it stands in the line, quotes and spaces kept
/// (the quoted-decimal-comma rule reads the quotes, warnings show the cell), one line at a time
/// (line numbers in warnings), the reader built once per table.
struct CellSplitter {
    reader: csv_core::Reader,
}

impl CellSplitter {
    /// A splitter for `delimiter` (double quotes, `""` for a quote inside a quoted cell).
    fn new(delimiter: u8) -> CellSplitter {
        CellSplitter {
            reader: csv_core::ReaderBuilder::new()
                .delimiter(delimiter)
                .terminator(csv_core::Terminator::Any(b'\n'))
                .build(),
        }
    }

    /// The cells of one line (without its line end): at least one, `""` for an empty line.
    fn split<'a>(&mut self, line: &'a str) -> Vec<&'a str> {
        use csv_core::ReadFieldResult;
        self.reader.reset();
        let bytes = line.as_bytes();
        // The unquoted text is not needed (the cells are slices of the line): a small scratch
        // buffer, refilled when a long cell fills it.
        let mut scratch = [0u8; 64];
        let mut cells = Vec::new();
        let (mut start, mut at) = (0, 0);
        loop {
            let (result, nin, _) = self.reader.read_field(&bytes[at..], &mut scratch);
            at += nin;
            match result {
                ReadFieldResult::InputEmpty | ReadFieldResult::OutputFull => {}
                ReadFieldResult::Field { record_end } => {
                    // A cell ended by a delimiter has consumed it.
                    let end = if record_end { at } else { at - 1 };
                    cells.push(&line[start..end]);
                    start = at;
                    if record_end {
                        break;
                    }
                }
                ReadFieldResult::End => break,
            }
        }
        if cells.is_empty() {
            cells.push(line);
        }
        cells
    }
}

/// [`CellSplitter`] on every line.
fn csv_core_cells(text: &str, delimiter: u8) -> (usize, usize) {
    let mut splitter = CellSplitter::new(delimiter);
    let mut sum = (0, 0);
    for line in text.lines() {
        checksum(splitter.split(line).into_iter(), &mut sum);
    }
    sum
}

/// csv-core's own way, a record per line with the cells unquoted into a buffer (what is lost: the
/// quotes, and the cells as they stand for warnings).
fn csv_core_records(text: &str, delimiter: u8) -> (usize, usize) {
    use csv_core::{ReadRecordResult, ReaderBuilder};
    let mut reader = ReaderBuilder::new().delimiter(delimiter).build();
    let (mut out, mut ends) = (vec![0u8; 4096], vec![0usize; 64]);
    let (mut cells, mut bytes) = (0, 0);
    for line in text.lines() {
        let mut input = line.as_bytes();
        let (mut nout, mut nends) = (0, 0);
        loop {
            let (result, nin, o, e) =
                reader.read_record(input, &mut out[nout..], &mut ends[nends..]);
            input = &input[nin..];
            (nout, nends) = (nout + o, nends + e);
            match result {
                ReadRecordResult::Record => break,
                ReadRecordResult::InputEmpty | ReadRecordResult::End => {}
                ReadRecordResult::OutputFull | ReadRecordResult::OutputEndsFull => {
                    panic!("buffers too small for one row")
                }
            }
        }
        (cells, bytes) = (cells + nends, bytes + nout);
        reader.reset();
    }
    (cells, bytes)
}

fn best_of<T>(runs: usize, mut f: impl FnMut() -> T) -> (f64, T) {
    let mut best = f64::INFINITY;
    let mut value = None;
    for _ in 0..runs {
        let start = Instant::now();
        let v = f();
        best = best.min(start.elapsed().as_secs_f64());
        value = Some(v);
    }
    (best, value.unwrap())
}

fn main() {
    let rows = 360_000usize;
    let samples = synthetic::phone_like_ride(rows);
    let mut canonical = Vec::with_capacity(rows * 80);
    write_canonical_csv(&samples, &mut canonical).expect("write to memory");
    let canonical = String::from_utf8(canonical).unwrap();
    let (header, body) = canonical.split_once('\n').unwrap();

    // Another program's column names (so both files take the dialect path), quoted.
    assert!(header.starts_with("time_s,acc_x_mps2"), "{header}");
    let names = [
        "t (s)",
        "ax (m/s2)",
        "ay (m/s2)",
        "az (m/s2)",
        "gx (deg/s)",
        "gy (deg/s)",
        "gz (deg/s)",
        "speed (m/s)",
        "cadence (rpm)",
        "pressure (Pa)",
    ];
    let quoted_header = |d: &str| {
        names
            .iter()
            .map(|n| format!("\"{n}\""))
            .collect::<Vec<_>>()
            .join(d)
    };
    // Semicolons, decimal commas, a quoted header.
    let semicolon = format!(
        "{}\n{}",
        quoted_header(";"),
        body.replace(',', ";").replace('.', ",")
    );
    // Commas, every non-empty number quoted with a decimal comma.
    let quoted_body: String = body
        .lines()
        .map(|line| {
            let cells: Vec<String> = line
                .split(',')
                .map(|c| {
                    if c.is_empty() {
                        String::new()
                    } else {
                        format!("\"{}\"", c.replace('.', ","))
                    }
                })
                .collect();
            cells.join(",") + "\n"
        })
        .collect();
    let quoted = format!("{}\n{}", quoted_header(","), quoted_body);

    for (name, text, delimiter) in [
        ("semicolon, decimal comma", &semicolon, b';'),
        ("comma, every number quoted", &quoted, b','),
    ] {
        let mb = text.len() as f64 / 1e6;
        println!("{name}: {rows} rows, {mb:.1} MB");
        let (hand_s, hand) = best_of(5, || hand_written(text, delimiter));
        let (cells_s, cells) = best_of(5, || csv_core_cells(text, delimiter));
        let (records_s, records) = best_of(5, || csv_core_records(text, delimiter));
        assert_eq!(hand, cells, "the same cells");
        assert_eq!(hand, records, "the same cells");
        for (what, s) in [
            ("split_cells (the reader's, hand-written)", hand_s),
            ("csv-core read_field, cells as they stand", cells_s),
            ("csv-core read_record, cells unquoted    ", records_s),
        ] {
            println!("  {what}: {s:.3} s, {:.0} MB/s", mb / s);
        }
        let (read_s, ride) = best_of(3, || read_ride(text.as_bytes(), "bench.csv").unwrap());
        assert_eq!(ride.samples.len(), rows);
        println!(
            "  read_ride (whole dialect path): {read_s:.3} s, {:.0} MB/s",
            mb / read_s
        );
    }
}
