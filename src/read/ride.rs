//! What a reader returns: a [`Ride`] (samples, warnings, format, channels), and the one place
//! that turns the samples a reader kept into a ride or the error saying why none were kept.

use serde::{Deserialize, Serialize};

use super::units::SpeedSource;
use crate::error::{location, Warnings};
use crate::{Error, Result, Sample, Warning};

/// Which optional channels a ride has.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Channels {
    /// At least one sample carries a speed reading.
    pub has_speed: bool,
    /// At least one sample carries a cadence reading.
    pub has_cadence: bool,
    /// At least one sample carries a pressure reading.
    pub has_pressure: bool,
    /// Where speed comes from: `"wheel"`, `"gps"` or `"none"`.
    pub speed_source: SpeedSource,
}

impl Channels {
    pub(crate) fn of(samples: &[Sample], speed_source: SpeedSource) -> Self {
        let mut seen = RideTally::default();
        samples.iter().for_each(|s| seen.see(s));
        seen.channels(speed_source)
    }
}

/// What a ride's summary needs, counted sample by sample (so a stream needs no sample kept).
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct RideTally {
    samples: u64,
    first_time_s: Option<f64>,
    last_time_s: f64,
    has_speed: bool,
    has_cadence: bool,
    has_pressure: bool,
}

impl RideTally {
    pub(crate) fn see(&mut self, sample: &Sample) {
        self.samples += 1;
        self.first_time_s.get_or_insert(sample.time_s);
        self.last_time_s = sample.time_s;
        self.has_speed |= sample.speed_mps.is_some();
        self.has_cadence |= sample.cadence_rpm.is_some();
        self.has_pressure |= sample.pressure_pa.is_some();
    }

    pub(crate) fn samples(&self) -> u64 {
        self.samples
    }

    /// Last minus first sample time, s (0 without samples).
    pub(crate) fn duration_s(&self) -> f64 {
        self.first_time_s
            .map_or(0.0, |first| self.last_time_s - first)
    }

    pub(crate) fn channels(&self, speed_source: SpeedSource) -> Channels {
        Channels {
            has_speed: self.has_speed,
            has_cadence: self.has_cadence,
            has_pressure: self.has_pressure,
            speed_source: if self.has_speed {
                speed_source
            } else {
                SpeedSource::None
            },
        }
    }
}

/// A ride as read, without its samples (which went to a sink as they were read): what
/// `veloframe estimate --json` reports under `input`, and the reader's warnings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RideSummary {
    /// Recoverable problems and conversions worth knowing, as in [`Ride::warnings`].
    pub warnings: Vec<Warning>,
    /// The format read, as in [`Ride::format`].
    pub format: String,
    /// The name given for the input, as in [`Ride::source_name`].
    pub source_name: String,
    /// Which optional channels exist.
    pub channels: Channels,
    /// Samples read (and given to the sink).
    pub samples: u64,
    /// Last minus first sample time, s.
    pub duration_s: f64,
}

impl RideSummary {
    /// The summary of a ride read whole.
    pub fn of(ride: &Ride) -> Self {
        let mut tally = RideTally::default();
        ride.samples.iter().for_each(|s| tally.see(s));
        RideSummary {
            warnings: ride.warnings.clone(),
            format: ride.format.clone(),
            source_name: ride.source_name.clone(),
            channels: ride.channels.clone(),
            samples: tally.samples(),
            duration_s: tally.duration_s(),
        }
    }
}

/// A decoded ride: samples in canonical units on one timeline, and what happened on the way.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Ride {
    /// The samples, strictly increasing in time.
    pub samples: Vec<Sample>,
    /// Recoverable problems and conversions worth knowing (inferred units, dropped rows...).
    pub warnings: Vec<Warning>,
    /// The format read: `"canonical_csv"`, `"csv"`, `"phyphox"`, `"sensor_logger"` or `"fit"`.
    pub format: String,
    /// The name given for the input (for a multi-file export, the accelerometer's file).
    pub source_name: String,
    /// Which optional channels exist.
    pub channels: Channels,
}

pub(crate) fn parse_error(source: &str, message: impl Into<String>) -> Error {
    Error::Parse {
        location: location(source, None, None, None),
        message: message.into(),
    }
}

/// Why a reader kept no sample: no rows at all, or every row dropped (the first reason named).
pub(crate) fn no_samples_error(source_name: &str, rows_seen: u64, warnings: &Warnings) -> Error {
    let message = if rows_seen == 0 {
        "the file has a header but no data rows: expected one row per sample after the header"
            .to_string()
    } else {
        format!(
            "no valid data rows: all {rows_seen} rows were dropped{}",
            warnings.summary()
        )
    };
    parse_error(source_name, message)
}

pub(crate) fn finish_ride(
    samples: Vec<Sample>,
    warnings: Warnings,
    format: &str,
    source_name: &str,
    speed_source: SpeedSource,
    rows_seen: u64,
) -> Result<Ride> {
    if samples.is_empty() {
        return Err(no_samples_error(source_name, rows_seen, &warnings));
    }
    Ok(Ride {
        channels: Channels::of(&samples, speed_source),
        samples,
        warnings: warnings.into_vec(),
        format: format.to_string(),
        source_name: source_name.to_string(),
    })
}
