//! Writing the canonical ride CSV: numbers in Rust's shortest round-trip `f64` formatting, so
//! write → read gives back bit-identical samples.

use std::io::Write;

use super::columns::{OPTIONAL_COLUMNS, REQUIRED_COLUMNS};
use crate::{Error, Result, Sample};

/// Writes samples as canonical ride CSV (header + one row per sample, `\n` line ends).
///
/// Every number is written with the shortest text that reads back to the same `f64`; `None`
/// optional values are empty cells. Fails with [`Error::InvalidArgument`] on a non-finite value
/// (the reader would reject it) and [`Error::Io`] when `out` fails.
pub fn write_canonical_csv<W: Write>(samples: &[Sample], out: W) -> Result<()> {
    let mut out = std::io::BufWriter::with_capacity(64 * 1024, out);
    let io = |e: std::io::Error| Error::Io {
        path: "canonical CSV output".into(),
        message: e.to_string(),
    };
    let mut header = REQUIRED_COLUMNS.join(",");
    for name in OPTIONAL_COLUMNS {
        header.push(',');
        header.push_str(name);
    }
    header.push('\n');
    out.write_all(header.as_bytes()).map_err(io)?;
    let mut row = String::with_capacity(256);
    for (index, s) in samples.iter().enumerate() {
        row.clear();
        let values = [
            Some(s.time_s),
            Some(s.accelerometer_mps2[0]),
            Some(s.accelerometer_mps2[1]),
            Some(s.accelerometer_mps2[2]),
            Some(s.gyroscope_dps[0]),
            Some(s.gyroscope_dps[1]),
            Some(s.gyroscope_dps[2]),
            s.speed_mps,
            s.cadence_rpm,
            s.pressure_pa,
        ];
        for (column, value) in values.iter().enumerate() {
            if column > 0 {
                row.push(',');
            }
            if let Some(v) = value {
                if !v.is_finite() {
                    let name = REQUIRED_COLUMNS
                        .iter()
                        .chain(OPTIONAL_COLUMNS.iter())
                        .nth(column)
                        .copied()
                        .unwrap_or("?");
                    return Err(Error::InvalidArgument(format!(
                        "write_canonical_csv: sample {index} has {name} = {v}; expected a finite number"
                    )));
                }
                use std::fmt::Write as _;
                // Writing into a String cannot fail.
                let _ = write!(row, "{v}");
            }
        }
        row.push('\n');
        out.write_all(row.as_bytes()).map_err(io)?;
    }
    out.flush().map_err(io)
}
