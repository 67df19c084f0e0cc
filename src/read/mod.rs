//! Decoders for ride files: the canonical ride CSV, other CSV dialects, phone-logger exports
//! (phyphox, Sensor Logger), FIT files from bike computers, and ZIPs of exports.
//!
//! Entry points: [`read_ride`] (one file, format sniffed), [`read_ride_files`] (the files of a
//! multi-file export), [`write_canonical_csv`], the streaming [`CanonicalCsvReader`] and
//! [`stream_ride`], and [`PushReader`] (a file given piece by piece).
//! Everything works on bytes in memory (no filesystem), so it runs unchanged in the browser.
//!
//! Files (one concept each): `dispatch` (whole files, format sniffed) → `canonical` /
//! `canonical_reader` / `parallel` / `stream` (the canonical CSV, streamed on one or more cores) /
//! `push` (a file given in pieces) ·
//! `dialect` → `table_layout` → `table_rows` → `table_units` (other CSVs: header → layout → rows →
//! units) → `merge` (streams onto one timeline) · `fit` · `check` (per-sample checks) · `ride` (the
//! result). Limits live in [`crate::limits`], warnings in [`crate::error::Warning`].
//!
//! Recoverable problems (a bad row, a backwards timestamp, a gap) become [`crate::Warning`]s with a
//! count and the first few locations; nothing the user gave is altered without a warning saying
//! so. Fatal problems are [`crate::Error::Parse`] with a [`crate::Location`] and what was expected.

mod canonical;
mod canonical_reader;
mod canonical_write;
mod check;
mod columns;
mod dialect;
mod dispatch;
mod fit;
mod merge;
mod number;
mod parallel;
mod push;
mod ride;
mod sniff;
mod stream;
mod table;
mod table_layout;
mod table_rows;
mod table_units;
mod units;

pub use canonical_reader::CanonicalCsvReader;
pub use canonical_write::write_canonical_csv;
pub use columns::{MAX_LINE_BYTES, OPTIONAL_COLUMNS, REQUIRED_COLUMNS};
pub use dispatch::{read_ride, read_ride_files, MAX_ZIP_UNPACKED_BYTES};
pub use push::PushReader;
pub use ride::{Channels, Ride, RideSummary};
pub use stream::{stream_ride, StreamOptions};
/// The dialect reader's cell splitting, public for `examples/dialect_split_speed.rs` only.
#[doc(hidden)]
pub use table::split_cells;
pub use units::SpeedSource;
// The limits' home is `crate::limits`; re-exported here where readers have always found them.
pub use crate::error::MAX_WARNING_LOCATIONS;
pub use crate::limits::{
    MAX_PLAUSIBLE_ACCELEROMETER_MPS2, MAX_PLAUSIBLE_CADENCE_RPM, MAX_PLAUSIBLE_GYROSCOPE_DPS,
    MAX_PLAUSIBLE_SPEED_MPS, PLAUSIBLE_PRESSURE_PA,
};
