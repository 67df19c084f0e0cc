//! # veloframe
//!
//! Finds how an IMU is mounted on an electric bicycle — the rotation from the sensor frame to the
//! ISO 8855 bike frame — and the accelerometer biases, from ordinary riding (Schnee et al.,
//! "Auto-Correction of 3D-Orientation of IMUs on Electric Bicycles", Sensors 2020).
//!
//! One sample's path through the crate:
//!
//! ```text
//! bytes (file, BLE notification, DeviceMotionEvent)
//!   → read / live    decoders → Sample (sensor frame, units in the field names)
//!   → estimate       streaming Estimator: standstill, braking, sway, slope and bias → Estimate
//!   → analysis       what a UI shows: columns, decimation, spectrum, calibration file, bike frame
//!   → wasm / CLI     the bindings (src/wasm/ is the only code importing wasm-bindgen)
//! ```
//!
//! `sim` (cargo feature `sim`, on by default) makes rides with known truth for tests and
//! benchmarks.
//!
//! ```
//! # #[cfg(feature = "sim")] {
//! use veloframe::{sim, Estimator, Settings};
//! let ride = sim::simulate(&sim::Scenario::named("commute_hills").unwrap(), 1, 300.0);
//! let mut estimator = Estimator::new(Settings::default()).unwrap();
//! estimator.update_batch(&ride.samples);
//! let estimate = estimator.estimate();
//! assert!(estimate.rotation_sf_to_bf.is_some());
//! # }
//! ```
//!
//! This file only declares modules and re-exports; each module documents its own part.
#![deny(missing_docs)]
// No function over 120 lines (clippy.toml sets the threshold).
#![warn(clippy::too_many_lines)]
// rust-version is 1.95 (the MSRV check's compiler), so clippy now asks for `is_multiple_of`
// (stable since 1.87) in src/estimate, src/live and src/sim; allowed here until those are changed.
#![allow(clippy::manual_is_multiple_of)]

pub mod analysis;
pub mod atmosphere;
pub mod columns;
pub mod error;
pub mod estimate;
pub mod frame;
pub mod limits;
pub mod live;
pub mod read;
pub mod report;
pub mod sample;
#[cfg(feature = "sim")]
pub mod sim;
pub mod wasm;

pub use columns::SampleColumns;
pub use error::{Error, Location, Result, Warning};
pub use estimate::{Estimate, Estimator, Settings};
pub use frame::{Vec3, STANDARD_GRAVITY_MPS2};
pub use read::{read_ride, Ride};
pub use sample::Sample;
