//! Road slope from barometric altitude over wheel distance (paper eq. 13).
//!
//! Altitude from the international barometric formula (`crate::atmosphere`),
//! low-passed with a first-order filter (time constant `altitude_time_constant_s`). The slope of a
//! constant-speed event is the altitude change over the wheel distance of the same event:
//! `sin θ = Δh / Δs`. Sign convention here: θ > 0 uphill (the paper's α has the opposite sign).
//!
//! The acceleration fit's spans are shorter (1–4 s), so they take the raw readings instead
//! ([`AltitudeTrack`]): the slope of a straight line through the altitudes from a margin before
//! the span to a margin after it (centred on the accelerometer's time: no filter lag), and the
//! noise that leaves in the grade. The margin holds a few reading intervals, so a barometer that
//! reads once a second still gives each span a grade.

use std::collections::VecDeque;

pub use crate::atmosphere::altitude_from_pressure_m;
use crate::limits::is_plausible_pressure_pa;

/// Least margin of raw readings taken on each side of a span, s (a 25 Hz barometer gives 25
/// readings in it).
const MIN_SPAN_MARGIN_S: f64 = 0.5;
/// A sparser barometer (a Bluetooth sensor notifies about once a second) gets a wider margin:
/// this many reading intervals on each side, …
const MARGIN_READING_INTERVALS: f64 = 2.5;
/// … up to this margin, s.
const MAX_SPAN_MARGIN_S: f64 = 3.0;
/// How long raw readings are kept, s: the longest span (4 s), the largest speedometer lag (2 s)
/// and the widest margins on both sides, with room to spare.
const TRACK_S: f64 = 15.0;

/// The recent raw barometric altitudes, and the readings' noise.
#[derive(Debug, Clone, Default)]
pub(crate) struct AltitudeTrack {
    /// (time s, altitude m), oldest first, the last [`TRACK_S`].
    readings: VecDeque<(f64, f64)>,
    /// The last altitude pushed, m.
    last_m: Option<f64>,
    /// Σ ½(hₖ − hₖ₋₁)² over successive readings, m², and their count: the noise variance of one
    /// reading (the road's own climb between two readings counts too, which errs on the safe side).
    noise_sum_m2: f64,
    noise_pairs: f64,
}

/// The barometric grade over a stretch: its sine and the variance the barometer's noise leaves
/// in it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct StretchGrade {
    pub sine: f64,
    pub noise_variance: f64,
}

impl AltitudeTrack {
    /// Adds one reading's altitude, m.
    pub(crate) fn push(&mut self, time_s: f64, altitude_m: f64) {
        if let Some(previous) = self.last_m {
            self.noise_sum_m2 += 0.5 * (altitude_m - previous) * (altitude_m - previous);
            self.noise_pairs += 1.0;
        }
        self.last_m = Some(altitude_m);
        self.readings.push_back((time_s, altitude_m));
        while self
            .readings
            .front()
            .is_some_and(|&(t, _)| t < time_s - TRACK_S)
        {
            self.readings.pop_front();
        }
    }

    /// The readings taken on each side of a span, s: [`MIN_SPAN_MARGIN_S`], or
    /// [`MARGIN_READING_INTERVALS`] of the track's mean reading interval if that is longer, at
    /// most [`MAX_SPAN_MARGIN_S`].
    pub(crate) fn margin_s(&self) -> f64 {
        let (Some(first), Some(last)) = (self.readings.front(), self.readings.back()) else {
            return MIN_SPAN_MARGIN_S;
        };
        let intervals = (self.readings.len() - 1).max(1) as f64;
        let interval_s = (last.0 - first.0) / intervals;
        (MARGIN_READING_INTERVALS * interval_s).clamp(MIN_SPAN_MARGIN_S, MAX_SPAN_MARGIN_S)
    }

    /// The grade between `start_s` and `end_s` over `distance_m` of road: the slope of a
    /// least-squares line through the altitudes from [`Self::margin_s`] before the start to as
    /// long after the end, over the distance per second. `None` with fewer than three readings
    /// there or none beyond either end, without a noise estimate yet, or beyond `max_grade`.
    pub(crate) fn grade(
        &self,
        start_s: f64,
        end_s: f64,
        distance_m: f64,
        max_grade: f64,
    ) -> Option<StretchGrade> {
        if self.noise_pairs < 1.0 || end_s <= start_s {
            return None;
        }
        let noise_m2 = self.noise_sum_m2 / self.noise_pairs;
        let margin_s = self.margin_s();
        let r = &self.readings;
        let first = r.partition_point(|&(t, _)| t < start_s - margin_s);
        let end = r.partition_point(|&(t, _)| t <= end_s + margin_s);
        if end < first + 3 || r[first].0 > start_s || r[end - 1].0 < end_s {
            return None;
        }
        // Times about the span's middle keep the sums well conditioned.
        let middle_s = 0.5 * (start_s + end_s);
        let (mut n, mut st, mut stt, mut sh, mut sth) = (0.0, 0.0, 0.0, 0.0, 0.0);
        for &(t, h) in r.range(first..end) {
            let t = t - middle_s;
            n += 1.0;
            st += t;
            stt += t * t;
            sh += h;
            sth += t * h;
        }
        let spread_s2 = n * stt - st * st;
        if spread_s2 <= 0.0 {
            return None;
        }
        let climb_mps = (n * sth - st * sh) / spread_s2;
        let metres_per_s = distance_m / (end_s - start_s);
        let sine = grade_sine(0.0, 0.0, metres_per_s, climb_mps, max_grade)?;
        Some(StretchGrade {
            sine,
            noise_variance: noise_m2 * n / spread_s2 / (metres_per_s * metres_per_s),
        })
    }
}

/// Low-passed barometric altitude.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct AltitudeFilter {
    altitude_m: Option<f64>,
    last_time_s: f64,
}

impl AltitudeFilter {
    /// Feeds one pressure reading; returns its altitude, m, or `None` when the pressure is not
    /// plausible (ignored).
    pub(crate) fn update(
        &mut self,
        time_s: f64,
        pressure_pa: f64,
        time_constant_s: f64,
    ) -> Option<f64> {
        if !is_plausible_pressure_pa(pressure_pa) {
            return None;
        }
        let h = altitude_from_pressure_m(pressure_pa);
        match self.altitude_m {
            None => self.altitude_m = Some(h),
            Some(old) => {
                let dt = (time_s - self.last_time_s).max(0.0);
                let alpha = 1.0 - (-dt / time_constant_s).exp();
                self.altitude_m = Some(old + alpha * (h - old));
            }
        }
        self.last_time_s = time_s;
        Some(h)
    }

    /// The filtered altitude, m, once any pressure was seen.
    pub(crate) fn altitude_m(&self) -> Option<f64> {
        self.altitude_m
    }
}

/// Sine of the road grade between two (distance m, altitude m) points; `None` when the distance
/// is not positive or the grade is beyond `max_grade`.
pub(crate) fn grade_sine(
    d0_m: f64,
    h0_m: f64,
    d1_m: f64,
    h1_m: f64,
    max_grade: f64,
) -> Option<f64> {
    let ds = d1_m - d0_m;
    if ds <= 0.0 {
        return None;
    }
    let s = (h1_m - h0_m) / ds;
    (s.abs() <= max_grade).then_some(s)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn barometric_altitude_and_grade() {
        assert!(altitude_from_pressure_m(101_325.0).abs() < 1e-9);
        // Near sea level 1 Pa ≈ 8.3 cm.
        let dh = altitude_from_pressure_m(101_324.0) - altitude_from_pressure_m(101_325.0);
        assert!((dh - 0.083).abs() < 0.002, "{dh}");
        let mut f = AltitudeFilter::default();
        assert_eq!(f.update(0.0, f64::NAN, 1.0), None);
        for k in 0..1000 {
            f.update(k as f64 * 0.1, 100_000.0, 1.0);
        }
        let h = f.altitude_m().unwrap();
        assert!((h - altitude_from_pressure_m(100_000.0)).abs() < 1e-9);
        assert_eq!(grade_sine(0.0, 0.0, 50.0, 2.0, 0.25), Some(0.04));
        assert_eq!(grade_sine(0.0, 0.0, 10.0, 5.0, 0.25), None);
    }

    /// A barometer on a 4 % climb at 5 m/s with ±0.2 m of alternating noise, read every
    /// `interval_s` for 8 s: the grade of the 2-s span from 3 to 5 s.
    fn climb(interval_s: f64) -> AltitudeTrack {
        let mut track = AltitudeTrack::default();
        let mut k = 0;
        while f64::from(k) * interval_s < 8.0 {
            let t = f64::from(k) * interval_s;
            let noise = if k % 2 == 0 { 0.2 } else { -0.2 };
            track.push(t, 0.04 * 5.0 * t + noise);
            k += 1;
        }
        track
    }

    /// At 25 Hz: the line through the readings from 0.5 s before the span to 0.5 s after it, and
    /// the noise the track measured.
    #[test]
    fn a_span_grade_is_the_slope_of_the_raw_readings_around_it() {
        assert_eq!(AltitudeTrack::default().grade(0.0, 1.0, 5.0, 0.25), None);
        let track = climb(0.04);
        assert_eq!(track.margin_s(), 0.5);
        let g = track.grade(3.0, 5.0, 10.0, 0.25).expect("a grade");
        assert!((g.sine - 0.04).abs() < 0.005, "{g:?}");
        // One reading's noise ½(0.4 ± 0.008)² ≈ 0.08 m²; 75 readings over 3 s (time variance
        // 0.75 s²): the slope's variance 0.08 / (75 · 0.75) m²/s², over (5 m/s)².
        let expected = 0.08 / (75.0 * 0.75) / 25.0;
        assert!((g.noise_variance / expected - 1.0).abs() < 0.1, "{g:?}");
        // Nothing beyond the readings, over no time, or beyond the grade limit.
        assert_eq!(track.grade(3.0, 9.0, 10.0, 0.25), None);
        assert_eq!(track.grade(3.0, 3.0, 10.0, 0.25), None);
        assert_eq!(track.grade(3.0, 5.0, 0.5, 0.25), None);
    }

    /// Once a second (a Bluetooth pressure sensor): a margin of 2.5 readings on each side still
    /// gives the span a grade, with the larger noise that leaves.
    #[test]
    fn a_barometer_read_once_a_second_widens_the_margin() {
        let track = climb(1.0);
        assert!((track.margin_s() - 2.5).abs() < 1e-9);
        let g = track.grade(3.0, 5.0, 10.0, 0.25).expect("a grade");
        // Readings at 1 … 7 s; alternating noise leaves a slope error of at most 0.05 m/s.
        assert!((g.sine - 0.04).abs() < 0.011, "{g:?}");
        // Successive readings differ by 0.2 ± 0.4 m: the noise ½(4 · 0.2² + 3 · 0.6²) / 7 m²; 7
        // readings over 6 s (time variance 4 s²): that over 7 · 4 s² and (5 m/s)², 2.2 times the
        // 25-Hz line's.
        let sparse = 0.5 * (4.0 * 0.04 + 3.0 * 0.36) / 7.0 / (7.0 * 4.0) / 25.0;
        assert!((g.noise_variance / sparse - 1.0).abs() < 0.1, "{g:?}");
    }
}
