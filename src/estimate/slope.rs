//! Road slope from barometric altitude over wheel distance (paper eq. 13).
//!
//! Altitude from the international barometric formula (`crate::atmosphere`),
//! low-passed with a first-order filter (time constant `altitude_time_constant_s`). The slope of a
//! constant-speed event is the altitude change over the wheel distance of the same event:
//! `sin θ = Δh / Δs`. Sign convention here: θ > 0 uphill (the paper's α has the opposite sign).
//!
//! The acceleration fit's spans are shorter (1–4 s), so they take the raw readings instead
//! ([`AltitudeTrack`]): the mean altitude within [`SPAN_END_HALF_WINDOW_S`] of each end of the
//! span, a window centred on the accelerometer's time (no filter lag), and the noise that leaves
//! in the grade.

use std::collections::VecDeque;

pub use crate::atmosphere::altitude_from_pressure_m;
use crate::limits::is_plausible_pressure_pa;

/// Half-width of the window of raw readings averaged at each end of a span, s (a 25 Hz
/// barometer gives 25 readings; a span of 1 s has windows that just touch).
pub(crate) const SPAN_END_HALF_WINDOW_S: f64 = 0.5;
/// How long raw readings are kept, s: the longest span (4 s), the largest speedometer lag (2 s)
/// and the wait for the readings after a span's end, with room to spare.
const TRACK_S: f64 = 12.0;

/// The recent raw barometric altitudes, and the readings' noise.
#[derive(Debug, Clone, Default)]
pub(crate) struct AltitudeTrack {
    /// (time s, Σ altitude m of the readings before this one since the track began), oldest
    /// first, the last [`TRACK_S`]: a window's mean is one difference.
    readings: VecDeque<(f64, f64)>,
    /// Σ of every altitude pushed, m.
    total_m: f64,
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
        self.readings.push_back((time_s, self.total_m));
        self.total_m += altitude_m;
        while self
            .readings
            .front()
            .is_some_and(|&(t, _)| t < time_s - TRACK_S)
        {
            self.readings.pop_front();
        }
    }

    /// The mean altitude of the readings within `half_width_s` of `time_s`, and how many.
    fn mean_around(&self, time_s: f64, half_width_s: f64) -> Option<(f64, f64)> {
        let r = &self.readings;
        let first = r.partition_point(|&(t, _)| t < time_s - half_width_s);
        let end = r.partition_point(|&(t, _)| t <= time_s + half_width_s);
        if end <= first {
            return None;
        }
        let after = r.get(end).map_or(self.total_m, |&(_, before)| before);
        let n = (end - first) as f64;
        Some(((after - r[first].1) / n, n))
    }

    /// The grade between `start_s` and `end_s` over `distance_m` of road: the mean altitudes
    /// around both ends. `None` without readings at either end, without a noise estimate yet, or
    /// beyond `max_grade`.
    pub(crate) fn grade(
        &self,
        start_s: f64,
        end_s: f64,
        distance_m: f64,
        max_grade: f64,
    ) -> Option<StretchGrade> {
        if self.noise_pairs < 1.0 {
            return None;
        }
        let noise_m2 = self.noise_sum_m2 / self.noise_pairs;
        let (h0, n0) = self.mean_around(start_s, SPAN_END_HALF_WINDOW_S)?;
        let (h1, n1) = self.mean_around(end_s, SPAN_END_HALF_WINDOW_S)?;
        let sine = grade_sine(0.0, h0, distance_m, h1, max_grade)?;
        Some(StretchGrade {
            sine,
            noise_variance: noise_m2 * (1.0 / n0 + 1.0 / n1) / (distance_m * distance_m),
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

    /// A 25 Hz barometer on a 4 % climb at 5 m/s with ±0.2 m of alternating noise: the grade of a
    /// 2-s span from the raw readings around its ends, with the noise the track measured.
    #[test]
    fn a_span_grade_comes_from_the_raw_readings_around_its_ends() {
        let mut track = AltitudeTrack::default();
        assert_eq!(track.grade(0.0, 1.0, 5.0, 0.25), None);
        for k in 0..200 {
            let t = f64::from(k) * 0.04;
            let noise = if k % 2 == 0 { 0.2 } else { -0.2 };
            let h = 0.04 * 5.0 * t + noise;
            track.push(t, h);
        }
        let g = track.grade(3.0, 5.0, 10.0, 0.25).expect("a grade");
        assert!((g.sine - 0.04).abs() < 0.01, "{g:?}");
        // One reading's noise: ½(0.4 + 0.04·5·0.04)² ≈ 0.08 m²; 25 or 26 readings per end.
        let expected = 0.08 * (2.0 / 25.0) / 100.0;
        assert!((g.noise_variance / expected - 1.0).abs() < 0.1, "{g:?}");
        // Nothing around a time the track has not seen, or beyond the grade limit.
        assert_eq!(track.grade(3.0, 9.0, 10.0, 0.25), None);
        assert_eq!(track.grade(3.0, 5.0, 0.5, 0.25), None);
    }
}
