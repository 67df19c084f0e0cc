//! Plausible ranges of what a bicycle's sensors report: the one home of each limit.
//!
//! A reading outside these is not physical on a bicycle (a wrong unit or a corrupt row); the
//! reader drops or clears it with a warning. Other modules should use these constants rather than
//! their own copies.

/// Largest plausible accelerometer reading, m/s² (≈ 200 g; high-g sensors reach that, bikes don't).
pub const MAX_PLAUSIBLE_ACCELEROMETER_MPS2: f64 = 2000.0;
/// Largest plausible gyroscope reading, °/s (the widest MEMS ranges are ±4000 °/s).
pub const MAX_PLAUSIBLE_GYROSCOPE_DPS: f64 = 10_000.0;
/// Largest plausible bicycle speed, m/s (180 km/h).
pub const MAX_PLAUSIBLE_SPEED_MPS: f64 = 50.0;
/// Largest plausible crank cadence, rpm.
pub const MAX_PLAUSIBLE_CADENCE_RPM: f64 = 300.0;
/// Plausible barometric pressure range, Pa: about 11.8 km altitude (ISA) to well below sea level.
pub const PLAUSIBLE_PRESSURE_PA: (f64, f64) = (20_000.0, 120_000.0);
/// Whether a pressure reading, Pa, is finite and in [`PLAUSIBLE_PRESSURE_PA`].
pub fn is_plausible_pressure_pa(pressure_pa: f64) -> bool {
    (PLAUSIBLE_PRESSURE_PA.0..=PLAUSIBLE_PRESSURE_PA.1).contains(&pressure_pa)
}

/// A time step longer than this many typical steps is reported as a gap (`time_gap`) by the reader.
pub const TIME_GAP_TYPICAL_STEPS: f64 = 5.0;
/// A time step shorter than this, s, is never reported as a gap by the reader, whatever the rate.
pub const MIN_TIME_GAP_S: f64 = 0.1;
