//! A block of samples as one array per canonical ride CSV column ([`SampleColumns`]): the shape
//! the JavaScript API takes (`Estimator.push`) and gives back (`readRide`, `applyCalibration`),
//! typed arrays per channel instead of one object per sample.
//!
//! Entry `i` of every channel belongs to sample `i`. The optional channels (`speed_mps`,
//! `cadence_rpm`, `pressure_pa`) hold NaN where a row carries no new value, as an empty cell in
//! the CSV. (For plotting, [`crate::analysis::Columns`] keeps the optional channels sparse.)

use crate::read::{OPTIONAL_COLUMNS, REQUIRED_COLUMNS};
use crate::{Error, Result, Sample};

/// Number of channels: the canonical ride CSV columns.
const CHANNELS: usize = REQUIRED_COLUMNS.len() + OPTIONAL_COLUMNS.len();

/// Samples as columns, in the canonical CSV column order ([`SampleColumns::names`]).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SampleColumns {
    /// One entry per channel, `None` for an optional channel that is absent.
    channels: [Option<Vec<f64>>; CHANNELS],
}

impl SampleColumns {
    /// The channel names in order: `time_s`, `acc_x_mps2` … `gyro_z_dps` (required), then
    /// `speed_mps`, `cadence_rpm`, `pressure_pa` (optional).
    pub fn names() -> [&'static str; CHANNELS] {
        std::array::from_fn(|i| {
            REQUIRED_COLUMNS
                .get(i)
                .copied()
                .unwrap_or_else(|| OPTIONAL_COLUMNS[i - REQUIRED_COLUMNS.len()])
        })
    }

    /// Whether the named channel must be present.
    pub fn is_required(name: &str) -> bool {
        REQUIRED_COLUMNS.contains(&name)
    }

    /// Splits samples into columns. An optional channel is present when any sample carries it.
    pub fn from_samples(samples: &[Sample]) -> SampleColumns {
        let optional: [fn(&Sample) -> Option<f64>; 3] =
            [|s| s.speed_mps, |s| s.cadence_rpm, |s| s.pressure_pa];
        let mut channels: [Option<Vec<f64>>; CHANNELS] = Default::default();
        channels[0] = Some(samples.iter().map(|s| s.time_s).collect());
        for k in 0..3 {
            channels[1 + k] = Some(samples.iter().map(|s| s.accelerometer_mps2[k]).collect());
            channels[4 + k] = Some(samples.iter().map(|s| s.gyroscope_dps[k]).collect());
        }
        for (k, get) in optional.iter().enumerate() {
            if samples.iter().any(|s| get(s).is_some()) {
                channels[REQUIRED_COLUMNS.len() + k] =
                    Some(samples.iter().map(|s| get(s).unwrap_or(f64::NAN)).collect());
            }
        }
        SampleColumns { channels }
    }

    /// Sets a channel by name; an unknown name is an error naming it and the known ones.
    pub fn set(&mut self, name: &str, values: Vec<f64>) -> Result<()> {
        let i = Self::index(name)?;
        self.channels[i] = Some(values);
        Ok(())
    }

    /// A channel by name, `None` when absent or unknown.
    pub fn get(&self, name: &str) -> Option<&[f64]> {
        let i = Self::index(name).ok()?;
        self.channels[i].as_deref()
    }

    fn index(name: &str) -> Result<usize> {
        Self::names()
            .iter()
            .position(|n| *n == name)
            .ok_or_else(|| {
                Error::InvalidArgument(format!(
                    "unknown channel {name:?}; the channels are {}",
                    Self::names().join(", ")
                ))
            })
    }

    /// The samples, one per entry. Fails, naming the channel, when a required channel is missing
    /// or a channel's length differs from `time_s`'s. Non-finite IMU values are passed on: the
    /// estimator counts and skips such samples, as it does for a file.
    pub fn to_samples(&self) -> Result<Vec<Sample>> {
        let names = Self::names();
        let mut channels: [&[f64]; CHANNELS] = [&[]; CHANNELS];
        let n = self.channels[0].as_ref().map_or(0, Vec::len);
        for (i, name) in names.iter().enumerate() {
            match &self.channels[i] {
                Some(values) if values.len() == n => channels[i] = values,
                Some(values) => {
                    return Err(Error::InvalidArgument(format!(
                        "channel {name} has {} values but time_s has {n}; every channel needs \
                         one value per sample",
                        values.len()
                    )))
                }
                None if Self::is_required(name) => {
                    return Err(Error::InvalidArgument(format!(
                        "channel {name} is missing; required: {}",
                        REQUIRED_COLUMNS.join(", ")
                    )))
                }
                None => {}
            }
        }
        let optional = |c: &[f64], j: usize| c.get(j).copied().filter(|v| !v.is_nan());
        Ok((0..n)
            .map(|j| Sample {
                time_s: channels[0][j],
                accelerometer_mps2: [channels[1][j], channels[2][j], channels[3][j]],
                gyroscope_dps: [channels[4][j], channels[5][j], channels[6][j]],
                speed_mps: optional(channels[7], j),
                cadence_rpm: optional(channels[8], j),
                pressure_pa: optional(channels[9], j),
            })
            .collect())
    }

    /// The present channels in order, with their names.
    pub fn present(&self) -> impl Iterator<Item = (&'static str, &[f64])> {
        Self::names()
            .into_iter()
            .zip(self.channels.iter())
            .filter_map(|(name, values)| values.as_deref().map(|v| (name, v)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn two_samples() -> Vec<Sample> {
        let mut a = Sample::imu(0.0, [0.1, 0.2, 9.8], [1.0, 2.0, 3.0]);
        a.speed_mps = Some(4.0);
        let b = Sample::imu(0.01, [0.0, 0.0, 9.7], [0.0, 0.0, 0.5]);
        vec![a, b]
    }

    #[test]
    fn samples_survive_the_round_trip_through_columns() {
        let samples = two_samples();
        let columns = SampleColumns::from_samples(&samples);
        assert_eq!(columns.get("speed_mps").map(|s| s[0]), Some(4.0));
        assert!(columns.get("speed_mps").unwrap()[1].is_nan());
        assert_eq!(
            columns.get("cadence_rpm"),
            None,
            "absent channel stays absent"
        );
        assert_eq!(columns.to_samples().unwrap(), samples);
        let names: Vec<&str> = columns.present().map(|(n, _)| n).collect();
        assert_eq!(names.len(), 8);
        assert_eq!(names[7], "speed_mps");
    }

    #[test]
    fn a_short_channel_and_a_missing_one_are_errors_naming_them() {
        let mut columns = SampleColumns::from_samples(&two_samples());
        columns.set("gyro_y_dps", vec![1.0]).unwrap();
        let e = columns.to_samples().unwrap_err().to_string();
        assert!(
            e.contains("gyro_y_dps has 1 values but time_s has 2"),
            "{e}"
        );
        let mut only_time = SampleColumns::default();
        only_time.set("time_s", vec![0.0]).unwrap();
        let e = only_time.to_samples().unwrap_err().to_string();
        assert!(e.contains("acc_x_mps2 is missing"), "{e}");
        let e = only_time.set("acc_x", vec![]).unwrap_err().to_string();
        assert!(e.contains("unknown channel \"acc_x\""), "{e}");
    }
}
