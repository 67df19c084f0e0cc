//! Road slope from barometric altitude over wheel distance (paper eq. 13).
//!
//! Altitude from the international barometric formula (`crate::atmosphere`),
//! low-passed with a first-order filter (time constant `altitude_time_constant_s`). The slope of a
//! constant-speed event is the altitude change over the wheel distance of the same event:
//! `sin θ = Δh / Δs`. Sign convention here: θ > 0 uphill (the paper's α has the opposite sign).

pub use crate::atmosphere::altitude_from_pressure_m;
use crate::limits::is_plausible_pressure_pa;

/// Low-passed barometric altitude.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct AltitudeFilter {
    altitude_m: Option<f64>,
    last_time_s: f64,
}

impl AltitudeFilter {
    /// Feeds one pressure reading; returns false when the pressure is not plausible (ignored).
    pub(crate) fn update(&mut self, time_s: f64, pressure_pa: f64, time_constant_s: f64) -> bool {
        if !is_plausible_pressure_pa(pressure_pa) {
            return false;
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
        true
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
        assert!(!f.update(0.0, f64::NAN, 1.0));
        for k in 0..1000 {
            f.update(k as f64 * 0.1, 100_000.0, 1.0);
        }
        let h = f.altitude_m().unwrap();
        assert!((h - altitude_from_pressure_m(100_000.0)).abs() < 1e-9);
        assert_eq!(grade_sine(0.0, 0.0, 50.0, 2.0, 0.25), Some(0.04));
        assert_eq!(grade_sine(0.0, 0.0, 10.0, 5.0, 0.25), None);
    }
}
