//! The per-sample checks every format shares: finite values, plausible
//! magnitudes, time order, gaps, and sensor clipping (saturation).

use super::columns::REQUIRED_COLUMNS;
use crate::error::{location, Warnings, MAX_WARNING_LOCATIONS};
use crate::limits::{
    is_plausible_pressure_pa, MAX_PLAUSIBLE_ACCELEROMETER_MPS2, MAX_PLAUSIBLE_CADENCE_RPM,
    MAX_PLAUSIBLE_GYROSCOPE_DPS, MAX_PLAUSIBLE_SPEED_MPS, MIN_TIME_GAP_S, PLAUSIBLE_PRESSURE_PA,
    TIME_GAP_TYPICAL_STEPS,
};
use crate::{Location, Sample, STANDARD_GRAVITY_MPS2};

/// Names of the six IMU channels (canonical column names), for locations: the required canonical
/// columns after `time_s`.
pub(crate) const IMU_COLUMNS: [&str; 6] = {
    let c = REQUIRED_COLUMNS;
    [c[1], c[2], c[3], c[4], c[5], c[6]]
};

/// Tracks one IMU axis for clipping: the largest magnitude seen and where it recurred.
#[derive(Debug, Default, Clone)]
struct ClipTrack {
    max_abs: f64,
    count: u64,
    lines: Vec<(Option<u64>, f64)>,
}

impl ClipTrack {
    fn see(&mut self, value: f64, line: Option<u64>) {
        let a = value.abs();
        if a > self.max_abs {
            self.max_abs = a;
            self.count = 0;
            self.lines.clear();
        }
        if a == self.max_abs && a > 0.0 {
            self.count += 1;
            if self.lines.len() < MAX_WARNING_LOCATIONS {
                self.lines.push((line, value));
            }
        }
    }
}

/// Whether `value` sits (within 1 %) on a usual MEMS full-scale range.
fn is_full_scale(value: f64, accelerometer: bool) -> bool {
    let ranges: &[f64] = if accelerometer {
        &[2.0, 4.0, 8.0, 16.0, 24.0, 32.0, 64.0, 100.0, 200.0]
    } else {
        &[125.0, 245.0, 250.0, 500.0, 1000.0, 2000.0, 4000.0]
    };
    ranges.iter().any(|r| {
        let full = if accelerometer {
            r * STANDARD_GRAVITY_MPS2
        } else {
            *r
        };
        (value - full).abs() <= 0.01 * full
    })
}

/// Samples reaching a full-scale value this many times are reported as clipped.
const CLIP_MIN_REPEATS: u64 = 3;

/// Positive time steps used to learn the typical sample interval before gaps are judged.
const GAP_LEARNING_STEPS: usize = 16;

/// The first value that is NaN or infinite, and its column. The usual sample is settled by the
/// one plain test (the search behind it measured ~3 % of a 1-hour ride's reading time).
#[inline]
fn first_non_finite(sample: &Sample, imu: &[f64; 6]) -> Option<(&'static str, f64)> {
    let optional = [sample.speed_mps, sample.cadence_rpm, sample.pressure_pa];
    if sample.time_s.is_finite()
        && imu.iter().all(|v| v.is_finite())
        && optional.iter().all(|v| v.is_none_or(f64::is_finite))
    {
        return None;
    }
    let names = ["speed_mps", "cadence_rpm", "pressure_pa"];
    std::iter::once(("time_s", sample.time_s))
        .chain(IMU_COLUMNS.iter().copied().zip(*imu))
        .chain(
            names
                .into_iter()
                .zip(optional)
                .filter_map(|(n, v)| v.map(|v| (n, v))),
        )
        .find(|(_, v)| !v.is_finite())
}

/// The checks run on every sample, in file order. Rejected samples are counted and located.
#[derive(Debug, Clone)]
pub(crate) struct SampleChecker {
    source: String,
    last_time_s: Option<f64>,
    learning: Vec<(f64, f64, Option<u64>)>,
    gap_threshold_s: Option<f64>,
    clip: [ClipTrack; 6],
}

impl SampleChecker {
    pub(crate) fn new(source: &str) -> Self {
        SampleChecker {
            source: source.to_string(),
            last_time_s: None,
            learning: Vec::new(),
            gap_threshold_s: None,
            clip: Default::default(),
        }
    }

    fn at(&self, line: Option<u64>, column: &str, value: f64) -> Location {
        location(&self.source, line, Some(column), Some(&format!("{value}")))
    }

    /// Checks (and for optional channels, possibly clears) one sample. Returns `false` when the
    /// sample must be dropped; the reason is recorded in `warnings`.
    pub(crate) fn check(
        &mut self,
        sample: &mut Sample,
        line: Option<u64>,
        warnings: &mut Warnings,
    ) -> bool {
        // Not-a-number and infinities anywhere: the row is dropped.
        let imu = [
            sample.accelerometer_mps2[0],
            sample.accelerometer_mps2[1],
            sample.accelerometer_mps2[2],
            sample.gyroscope_dps[0],
            sample.gyroscope_dps[1],
            sample.gyroscope_dps[2],
        ];
        // The usual sample passes both tests below in one: a magnitude within its limit is also
        // finite (NaN compares false), and the optional values need only be finite here.
        let usual = sample.time_s.is_finite()
            & imu[..3].iter().fold(true, |ok, v| {
                ok & (v.abs() <= MAX_PLAUSIBLE_ACCELEROMETER_MPS2)
            })
            & imu[3..]
                .iter()
                .fold(true, |ok, v| ok & (v.abs() <= MAX_PLAUSIBLE_GYROSCOPE_DPS))
            & [sample.speed_mps, sample.cadence_rpm, sample.pressure_pa]
                .iter()
                .fold(true, |ok, v| ok & v.is_none_or(f64::is_finite));
        if !usual && self.reject_odd(&imu, sample, line, warnings) {
            return false;
        }
        self.clear_implausible_optional(sample, line, warnings);
        self.check_order(sample, line, warnings, &imu)
    }

    /// Whether a sample that failed the quick test is dropped: a value not finite or an IMU value
    /// not plausible (with its warning); false when it passes after all.
    #[cold]
    fn reject_odd(
        &self,
        imu: &[f64; 6],
        sample: &Sample,
        line: Option<u64>,
        warnings: &mut Warnings,
    ) -> bool {
        if let Some((column, value)) = first_non_finite(sample, imu) {
            warnings.add(
                "not_finite",
                || "rows dropped: a value is NaN or infinite (expected a finite number)".into(),
                self.at(line, column, value),
            );
            return true;
        }
        // Absurd IMU magnitudes: the row is dropped.
        for (i, value) in imu.iter().enumerate() {
            let limit = if i < 3 {
                MAX_PLAUSIBLE_ACCELEROMETER_MPS2
            } else {
                MAX_PLAUSIBLE_GYROSCOPE_DPS
            };
            if value.abs() > limit {
                warnings.add(
                    "absurd_imu_value",
                    || {
                        format!(
                            "rows dropped: an accelerometer reading beyond ±{MAX_PLAUSIBLE_ACCELEROMETER_MPS2} m/s² \
                             or a gyroscope reading beyond ±{MAX_PLAUSIBLE_GYROSCOPE_DPS} °/s is not physical \
                             (a wrong unit or a corrupt row?)"
                        )
                    },
                    self.at(line, IMU_COLUMNS[i], *value),
                );
                return true;
            }
        }
        false
    }

    /// Time order, gaps and clipping of a sample that passed the value checks.
    fn check_order(
        &mut self,
        sample: &Sample,
        line: Option<u64>,
        warnings: &mut Warnings,
        imu: &[f64; 6],
    ) -> bool {
        // Time order.
        let t = sample.time_s;
        if let Some(last) = self.last_time_s {
            if t == last {
                warnings.add(
                    "duplicate_time",
                    || "rows dropped: the time equals the previous row's (expected strictly increasing time_s)".into(),
                    self.at(line, "time_s", t),
                );
                return false;
            }
            if t < last {
                warnings.add(
                    "time_backwards",
                    || "rows dropped: the time is earlier than the previous row's (expected strictly increasing time_s)".into(),
                    self.at(line, "time_s", t),
                );
                return false;
            }
            self.see_step(t - last, t, line, warnings);
        }
        self.last_time_s = Some(t);
        for (i, value) in imu.iter().enumerate() {
            self.clip[i].see(*value, line);
        }
        true
    }

    /// Absurd optional values: that value is removed (and reported), the IMU row kept.
    fn clear_implausible_optional(
        &self,
        sample: &mut Sample,
        line: Option<u64>,
        warnings: &mut Warnings,
    ) {
        let mut clear = |column: &str, value: f64, ok: bool, slot: &mut Option<f64>| {
            if !ok {
                warnings.add(
                    "absurd_optional_value",
                    || {
                        format!(
                            "values removed (the IMU part of the row was kept): speed outside 0..{MAX_PLAUSIBLE_SPEED_MPS} m/s, \
                             cadence outside 0..{MAX_PLAUSIBLE_CADENCE_RPM} rpm or pressure outside {}..{} Pa",
                            PLAUSIBLE_PRESSURE_PA.0, PLAUSIBLE_PRESSURE_PA.1
                        )
                    },
                    location(&self.source, line, Some(column), Some(&format!("{value}"))),
                );
                *slot = None;
            }
        };
        if let Some(v) = sample.speed_mps {
            clear(
                "speed_mps",
                v,
                (0.0..=MAX_PLAUSIBLE_SPEED_MPS).contains(&v),
                &mut sample.speed_mps,
            );
        }
        if let Some(v) = sample.cadence_rpm {
            clear(
                "cadence_rpm",
                v,
                (0.0..=MAX_PLAUSIBLE_CADENCE_RPM).contains(&v),
                &mut sample.cadence_rpm,
            );
        }
        if let Some(v) = sample.pressure_pa {
            clear(
                "pressure_pa",
                v,
                is_plausible_pressure_pa(v),
                &mut sample.pressure_pa,
            );
        }
    }

    fn see_step(&mut self, dt: f64, t: f64, line: Option<u64>, warnings: &mut Warnings) {
        match self.gap_threshold_s {
            Some(threshold) => {
                if dt > threshold {
                    self.report_gap(dt, t, line, threshold, warnings);
                }
            }
            None => {
                self.learning.push((dt, t, line));
                if self.learning.len() >= GAP_LEARNING_STEPS {
                    self.settle_gap_threshold(warnings);
                }
            }
        }
    }

    fn settle_gap_threshold(&mut self, warnings: &mut Warnings) {
        if self.learning.is_empty() {
            return;
        }
        let mut steps: Vec<f64> = self.learning.iter().map(|s| s.0).collect();
        steps.sort_by(f64::total_cmp);
        let median = steps[steps.len() / 2];
        let threshold = (TIME_GAP_TYPICAL_STEPS * median).max(MIN_TIME_GAP_S);
        self.gap_threshold_s = Some(threshold);
        for (dt, t, line) in std::mem::take(&mut self.learning) {
            if dt > threshold {
                self.report_gap(dt, t, line, threshold, warnings);
            }
        }
    }

    fn report_gap(
        &self,
        dt: f64,
        t: f64,
        line: Option<u64>,
        threshold: f64,
        warnings: &mut Warnings,
    ) {
        warnings.add(
            "time_gap",
            || {
                format!(
                    "time gaps longer than {threshold:.3} s (5 × the typical step, at least 0.1 s): \
                     samples are missing before these rows (rows kept)"
                )
            },
            location(
                &self.source,
                line,
                Some("time_s"),
                Some(&format!("{t} (gap {dt:.3} s)")),
            ),
        );
    }

    /// Reports what only the whole input shows (clipping), and gaps still pending.
    pub(crate) fn finish(&mut self, warnings: &mut Warnings) {
        if self.gap_threshold_s.is_none() {
            self.settle_gap_threshold(warnings);
        }
        for (i, track) in self.clip.iter().enumerate() {
            if track.count >= CLIP_MIN_REPEATS && is_full_scale(track.max_abs, i < 3) {
                let mut first = true;
                for (line, value) in &track.lines {
                    let count = if first { track.count } else { 0 };
                    first = false;
                    warnings.add_many(
                        "saturated",
                        || {
                            "samples sit repeatedly at a usual full-scale value (e.g. ±16 g, ±2000 °/s): \
                             the sensor probably clipped; these samples were kept but understate the motion"
                                .into()
                        },
                        count,
                        Some(self.at(*line, IMU_COLUMNS[i], *value)),
                    );
                }
            }
        }
    }
}
