//! Decoders for live sources — Bluetooth GATT notifications (speed and cadence, power, pressure,
//! IMUs) and the browser's phone sensors — and the [`LiveAssembler`] that merges them onto one
//! timeline of [`crate::Sample`]s.
//!
//! The browser only passes along (characteristic UUID or [`SourceKind`], the notification's
//! bytes, the receive time); every byte is decoded here so it is unit-tested natively. No byte
//! sequence panics: unusable payloads are [`crate::Error::Parse`] values whose location names the
//! characteristic, the byte offset and the payload in hex.
//!
//! | source | service | characteristic | module |
//! |---|---|---|---|
//! | Cycling Speed and Cadence | 0x1816 | CSC Measurement 0x2A5B (notify) | [`csc`] |
//! | Cycling Power | 0x1818 | CP Measurement 0x2A63 (notify) | [`cycling_power`] |
//! | Environmental Sensing | 0x181A | Pressure 0x2A6D (notify/read) | [`environmental`] |
//! | Thingy:52 motion | EF680400-… | Raw data EF680406-… (notify) | [`thingy`] |
//! | Thingy:52 environment | EF680200-… | Pressure EF680202-… (notify) | [`thingy`] |
//! | veloframe IMU profile | 7E1A0001-… | frames 7E1A0002-… (notify), format 7E1A0003-… (read) | [`veloframe_imu`] |
//!
//! Wheel and crank event times are mapped onto the rows' clock ([`event_clock`]), each revolution
//! becomes one value at its time ([`pulse_times`]), and rows are held open for them
//! ([`held_rows`]).
//!
//! `docs/live.md` says what the browser must request and subscribe to.
//!
//! ```
//! use veloframe::live::{LiveAssembler, LiveSettings, SourceKind};
//! use veloframe::live::veloframe_imu::{encode_frame, ImuFormat};
//!
//! let mut live = LiveAssembler::new(LiveSettings::default())?;
//! let format = ImuFormat { sample_interval_us: 10_000, accelerometer_lsb_per_g: 16384.0, gyroscope_lsb_per_dps: 16.4 };
//! live.push(SourceKind::VeloframeImuFormat, &format.encode(), 0.0)?;
//! // A wheel sensor's first reading: 10 revolutions, event time 0 (no speed yet).
//! let csc = SourceKind::from_characteristic_uuid("2a5b").unwrap();
//! live.push(csc, &[0x01, 10, 0, 0, 0, 0, 0], 0.5)?;
//! // One IMU frame (sequence 0, device time 0 µs, one resting sample) received at 1.0 s.
//! let frame = encode_frame(0, 0, &[[0, 0, 16384, 0, 0, 0]])?;
//! // Once a wheel sensor has delivered, rows are held open 4 s for speeds timed in the past
//! // (see `held_rows`); `flush` settles them.
//! assert_eq!(live.push(SourceKind::VeloframeImu, &frame, 1.0)?, 0);
//! assert_eq!(live.flush(), 1);
//! let rows = live.drain();
//! assert_eq!(rows[0].time_s, 1.0);
//! assert!((rows[0].accelerometer_mps2[2] - 9.80665).abs() < 1e-9);
//! assert_eq!(live.status().samples_emitted, 1);
//! # Ok::<(), veloframe::Error>(())
//! ```

pub mod assembler;
mod bytes;
pub mod csc;
pub mod cycling_power;
pub mod environmental;
pub mod event_clock;
pub mod held_rows;
pub mod pulse_times;
pub mod thingy;
pub mod veloframe_imu;

pub use assembler::{GapMarker, LiveAssembler, LiveSettings, LiveStatus, SourceStatus};

use serde::{Deserialize, Serialize};

/// The Bluetooth base UUID's tail: a 16-bit UUID `xxxx` is `0000xxxx-0000-1000-8000-00805f9b34fb`.
const BLUETOOTH_BASE_TAIL: &str = "-0000-1000-8000-00805f9b34fb";

/// A live source the assembler knows how to decode.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub enum SourceKind {
    /// CSC Measurement (0x2A5B): wheel speed and crank cadence.
    CyclingSpeedCadence,
    /// CP Measurement (0x2A63): power, and wheel speed and cadence when sent.
    CyclingPower,
    /// Environmental Sensing Pressure (0x2A6D).
    EnvironmentalPressure,
    /// Thingy:52 raw motion data (EF680406-…).
    ThingyMotionRaw,
    /// Thingy:52 pressure (EF680202-…).
    ThingyPressure,
    /// veloframe IMU profile frames (notify).
    VeloframeImu,
    /// veloframe IMU profile format (read once after connecting, before frames).
    VeloframeImuFormat,
}

impl SourceKind {
    /// Every kind, in declaration order.
    pub const ALL: [SourceKind; 7] = [
        SourceKind::CyclingSpeedCadence,
        SourceKind::CyclingPower,
        SourceKind::EnvironmentalPressure,
        SourceKind::ThingyMotionRaw,
        SourceKind::ThingyPressure,
        SourceKind::VeloframeImu,
        SourceKind::VeloframeImuFormat,
    ];

    /// The kind whose characteristic this is. Accepts the forms Web Bluetooth and people use, any
    /// case: full 128-bit (`"00002a5b-0000-1000-8000-00805f9b34fb"`), 16-bit (`"2a5b"`,
    /// `"0x2A5B"`) for the Bluetooth SIG characteristics.
    pub fn from_characteristic_uuid(uuid: &str) -> Option<SourceKind> {
        let normalised = normalise_uuid(uuid)?;
        SourceKind::ALL
            .into_iter()
            .find(|kind| kind.characteristic_uuid() == normalised)
    }

    /// The 128-bit UUID (lowercase, as Web Bluetooth reports it) of the service to request.
    pub fn service_uuid(&self) -> &'static str {
        match self {
            SourceKind::CyclingSpeedCadence => "00001816-0000-1000-8000-00805f9b34fb",
            SourceKind::CyclingPower => "00001818-0000-1000-8000-00805f9b34fb",
            SourceKind::EnvironmentalPressure => "0000181a-0000-1000-8000-00805f9b34fb",
            SourceKind::ThingyMotionRaw => "ef680400-9b35-4933-9b10-52ffa9740042",
            SourceKind::ThingyPressure => "ef680200-9b35-4933-9b10-52ffa9740042",
            SourceKind::VeloframeImu | SourceKind::VeloframeImuFormat => {
                veloframe_imu::SERVICE_UUID
            }
        }
    }

    /// The 128-bit UUID (lowercase) of the characteristic to subscribe to (or read).
    pub fn characteristic_uuid(&self) -> &'static str {
        match self {
            SourceKind::CyclingSpeedCadence => "00002a5b-0000-1000-8000-00805f9b34fb",
            SourceKind::CyclingPower => "00002a63-0000-1000-8000-00805f9b34fb",
            SourceKind::EnvironmentalPressure => "00002a6d-0000-1000-8000-00805f9b34fb",
            SourceKind::ThingyMotionRaw => "ef680406-9b35-4933-9b10-52ffa9740042",
            SourceKind::ThingyPressure => "ef680202-9b35-4933-9b10-52ffa9740042",
            SourceKind::VeloframeImu => veloframe_imu::FRAMES_CHARACTERISTIC_UUID,
            SourceKind::VeloframeImuFormat => veloframe_imu::FORMAT_CHARACTERISTIC_UUID,
        }
    }

    /// A short human-readable name, also used as the error location's source.
    pub fn label(&self) -> &'static str {
        match self {
            SourceKind::CyclingSpeedCadence => csc::CSC_MEASUREMENT_SOURCE,
            SourceKind::CyclingPower => cycling_power::CP_MEASUREMENT_SOURCE,
            SourceKind::EnvironmentalPressure => environmental::PRESSURE_SOURCE,
            SourceKind::ThingyMotionRaw => thingy::THINGY_RAW_SOURCE,
            SourceKind::ThingyPressure => thingy::THINGY_PRESSURE_SOURCE,
            SourceKind::VeloframeImu => veloframe_imu::FRAMES_SOURCE,
            SourceKind::VeloframeImuFormat => veloframe_imu::FORMAT_SOURCE,
        }
    }
}

/// Lowercase 128-bit form of a UUID given as 16-bit (`2a5b`, `0x2a5b`), 32-bit or 128-bit text.
fn normalise_uuid(uuid: &str) -> Option<String> {
    let trimmed = uuid.trim().to_ascii_lowercase();
    let text = trimmed.strip_prefix("0x").unwrap_or(&trimmed);
    let is_hex = |s: &str| !s.is_empty() && s.chars().all(|c| c.is_ascii_hexdigit());
    match text.len() {
        4 if is_hex(text) => Some(format!("0000{text}{BLUETOOTH_BASE_TAIL}")),
        8 if is_hex(text) => Some(format!("{text}{BLUETOOTH_BASE_TAIL}")),
        36 => {
            let groups: Vec<&str> = text.split('-').collect();
            let lengths_ok =
                groups.len() == 5 && groups.iter().map(|g| g.len()).eq([8, 4, 4, 4, 12]);
            (lengths_ok && groups.iter().all(|g| is_hex(g))).then(|| text.to_string())
        }
        _ => None,
    }
}
