//! The canonical ride CSV's column names and the line-length limit every text reader shares.

/// Required columns of the canonical ride CSV, in the order the writer emits them.
pub const REQUIRED_COLUMNS: [&str; 7] = [
    "time_s",
    "acc_x_mps2",
    "acc_y_mps2",
    "acc_z_mps2",
    "gyro_x_dps",
    "gyro_y_dps",
    "gyro_z_dps",
];

/// Optional columns of the canonical ride CSV (empty cell = no new value in that row).
pub const OPTIONAL_COLUMNS: [&str; 3] = ["speed_mps", "cadence_rpm", "pressure_pa"];

/// Longest line accepted, bytes. Longer lines are skipped (and reported), so a corrupt file
/// cannot make the reader hold an unbounded line in memory.
pub const MAX_LINE_BYTES: usize = 64 * 1024;
