//! The road's grade along the route ([`super::models::GradeModel`]): the baseline's smooth sum of
//! sinusoids ([`GradeProfile`]), or constant grades joined by vertical curves ([`RampProfile`]).

use super::rng::Rng;
use super::scenario::Scenario;

/// Road grade along the route: a smooth sum of three sinusoids in distance, squashed by `tanh`
/// so it never exceeds the scenario's largest grade.
#[derive(Debug, Clone)]
pub struct GradeProfile {
    max_grade: f64,
    components: Vec<(f64, f64, f64)>, // (weight, wavenumber rad/m, phase rad)
}

const GRADE_GAIN: f64 = 1.6;

impl GradeProfile {
    /// A seeded profile for the scenario.
    pub fn new(scenario: &Scenario, rng: &mut Rng) -> Self {
        let mut components: Vec<(f64, f64, f64)> = (0..3)
            .map(|_| {
                let wavelength = rng.in_range(scenario.grade_wavelength_m).max(1.0);
                (
                    rng.uniform(0.3, 1.0),
                    std::f64::consts::TAU / wavelength,
                    rng.uniform(0.0, std::f64::consts::TAU),
                )
            })
            .collect();
        let total: f64 = components.iter().map(|c| c.0).sum();
        for c in &mut components {
            c.0 /= total;
        }
        GradeProfile {
            max_grade: scenario.max_grade.abs(),
            components,
        }
    }

    fn inner(&self, distance_m: f64) -> (f64, f64) {
        let mut u = 0.0;
        let mut du = 0.0;
        for &(w, k, p) in &self.components {
            u += w * (k * distance_m + p).sin();
            du += w * k * (k * distance_m + p).cos();
        }
        (GRADE_GAIN * u, GRADE_GAIN * du)
    }

    /// Grade (rise over run, fraction; positive = uphill) at `distance_m`.
    pub fn grade(&self, distance_m: f64) -> f64 {
        self.max_grade * self.inner(distance_m).0.tanh()
    }

    /// Road slope angle γ = atan(grade), rad, and its first and second derivatives along the
    /// distance (rad/m, rad/m²).
    pub fn slope_angle_with_derivatives(&self, distance_m: f64) -> [f64; 3] {
        let slope_rate = |s: f64| {
            let (u, du) = self.inner(s);
            let sech2 = 1.0 - u.tanh().powi(2);
            let grade = self.max_grade * u.tanh();
            self.max_grade * sech2 * du / (1.0 + grade * grade)
        };
        let h = 0.5;
        let second = (slope_rate(distance_m + h) - slope_rate(distance_m - h)) / (2.0 * h);
        [
            self.grade(distance_m).atan(),
            slope_rate(distance_m),
            second,
        ]
    }
}

/// Constant grades over 60–400 m (drawn uniformly within ±`max_grade`), each reached from the one
/// before over a vertical curve of 10–40 m in which the grade follows a smoothstep (so the grade's
/// rate of change is continuous).
#[derive(Debug, Clone)]
pub struct RampProfile {
    /// (start m, grade before, grade after, transition length m), by start.
    segments: Vec<(f64, f64, f64, f64)>,
}

impl RampProfile {
    /// A seeded profile long enough for `length_m` of riding.
    pub fn new(scenario: &Scenario, length_m: f64, rng: &mut Rng) -> Self {
        let max = scenario.max_grade.abs();
        let mut segments = Vec::new();
        let mut start = 0.0;
        let mut grade = rng.uniform(-max, max);
        segments.push((0.0, grade, grade, 1.0));
        while start <= length_m {
            start += rng.uniform(60.0, 400.0);
            let next = rng.uniform(-max, max);
            segments.push((start, grade, next, rng.uniform(10.0, 40.0)));
            grade = next;
        }
        RampProfile { segments }
    }

    /// Grade and its first two derivatives along the distance.
    fn grade_with_derivatives(&self, s: f64) -> [f64; 3] {
        let i = self
            .segments
            .partition_point(|seg| seg.0 <= s)
            .saturating_sub(1);
        let (start, before, after, length) = self.segments[i];
        let u = ((s - start) / length).clamp(0.0, 1.0);
        if u >= 1.0 {
            return [after, 0.0, 0.0];
        }
        let change = after - before;
        [
            before + change * u * u * (3.0 - 2.0 * u),
            change * 6.0 * u * (1.0 - u) / length,
            change * 6.0 * (1.0 - 2.0 * u) / (length * length),
        ]
    }
}

/// The road of one ride.
#[derive(Debug, Clone)]
pub enum Grade {
    /// The baseline's sinusoids.
    Sinusoids(GradeProfile),
    /// Constant grades and vertical curves.
    Ramps(RampProfile),
}

impl Grade {
    /// Grade (rise over run, fraction; positive = uphill) at `distance_m`.
    pub fn grade(&self, distance_m: f64) -> f64 {
        match self {
            Grade::Sinusoids(profile) => profile.grade(distance_m),
            Grade::Ramps(profile) => profile.grade_with_derivatives(distance_m)[0],
        }
    }

    /// Road slope angle γ = atan(grade), rad, and its first and second derivatives along the
    /// distance (rad/m, rad/m²).
    pub fn slope_angle_with_derivatives(&self, distance_m: f64) -> [f64; 3] {
        match self {
            Grade::Sinusoids(profile) => profile.slope_angle_with_derivatives(distance_m),
            Grade::Ramps(profile) => {
                let [g, d1, d2] = profile.grade_with_derivatives(distance_m);
                let q = 1.0 + g * g;
                [g.atan(), d1 / q, d2 / q - 2.0 * g * d1 * d1 / (q * q)]
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grade_stays_within_the_limit_and_derivatives_agree() {
        let scenario = Scenario::default();
        let profile = GradeProfile::new(&scenario, &mut Rng::new(3));
        let mut largest: f64 = 0.0;
        for i in 0..5000 {
            let s = i as f64 * 2.0;
            let g = profile.grade(s);
            largest = largest.max(g.abs());
            assert!(g.abs() <= scenario.max_grade);
            let [_, d1, _] = profile.slope_angle_with_derivatives(s);
            let numeric = (profile.grade(s + 0.01).atan() - profile.grade(s - 0.01).atan()) / 0.02;
            assert!((d1 - numeric).abs() < 1e-6, "{d1} vs {numeric}");
        }
        assert!(
            largest > 0.6 * scenario.max_grade,
            "largest grade {largest}"
        );
    }

    #[test]
    fn ramps_stay_within_the_limit_and_their_derivatives_agree() {
        let scenario = Scenario::default();
        let road = Grade::Ramps(RampProfile::new(&scenario, 10_000.0, &mut Rng::new(5)));
        let (mut changes, mut previous) = (0, road.grade(0.0));
        for i in 0..20_000 {
            let s = i as f64 * 0.5;
            let g = road.grade(s);
            assert!(g.abs() <= scenario.max_grade);
            if (g - previous).abs() > 1e-9 {
                changes += 1;
            }
            previous = g;
            let [_, d1, d2] = road.slope_angle_with_derivatives(s);
            let slope = |x: f64| road.grade(x).atan();
            let numeric1 = (slope(s + 0.01) - slope(s - 0.01)) / 0.02;
            assert!((d1 - numeric1).abs() < 1e-5, "{s}: {d1} vs {numeric1}");
            let rate = |x: f64| road.slope_angle_with_derivatives(x)[1];
            let numeric2 = (rate(s + 0.001) - rate(s - 0.001)) / 0.002;
            let curvature = |x: f64| road.slope_angle_with_derivatives(x)[2];
            // (γ'' jumps where a vertical curve starts or ends: skip those points.)
            if (curvature(s + 0.001) - curvature(s - 0.001)).abs() > 1e-6 {
                continue;
            }
            assert!((d2 - numeric2).abs() < 1e-4, "{s}: {d2} vs {numeric2}");
        }
        // Mostly constant: the grade moves on well under half of the route.
        assert!(changes > 100 && changes < 8000, "{changes} moving samples");
    }
}
