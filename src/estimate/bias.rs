//! Accelerometer bias in the bike frame (paper §3.4, eq. 14) and gyroscope bias.
//!
//! At a constant-speed event on a road of grade angle θ (θ > 0 uphill) the bike-frame specific
//! force is `f = (dv/dt + g·sin θ, 0, g·cos θ)`; the bias (measured − true) is then
//! `b_BF = R·m_SF − f`. (The paper prints eq. 14 as `g·sin α − m` with α < 0 uphill, which has the
//! opposite overall sign to its own eq. 2; we use measured − true throughout.) The lateral bias is
//! the mean lateral specific force while pedalling (the bike is upright on average, `f_y = 0`).
//!
//! - Robust method: sums of the sensor-frame means and the expected bike-frame forces over all
//!   events are kept, and the bias is recomputed with the *current* rotation:
//!   `b_SF = mean(m_SF) − Rᵀ·mean(f)` (x, z), `b_y = y_BFᵀ·mean(m_SF, pedalling)`.
//!   Old events are thereby never frozen with an older, worse rotation.
//! - Paper method: proportional feedback at each event, `b_SF += gain·Rᵀ·residual_BF`, gain β for
//!   the bike x and z axes and η for y, only once a rotation is known.

use nalgebra::{Matrix3, Rotation3};

use super::speed::SpeedUpdate;
use super::Settings;
use crate::frame::Vec3;
use crate::STANDARD_GRAVITY_MPS2;

/// A candidate constant-speed event (between two speed updates).
#[derive(Debug, Clone, Copy)]
pub(crate) struct ConstantSpeedCandidate {
    pub start: SpeedUpdate,
    pub end: SpeedUpdate,
}

/// Finds runs of speed updates with small dv/dt.
#[derive(Debug, Clone, Default)]
pub(crate) struct ConstantSpeedDetector {
    previous: Option<SpeedUpdate>,
    start: Option<SpeedUpdate>,
    last: Option<SpeedUpdate>,
}

impl ConstantSpeedDetector {
    /// Forgets the current run (time gap).
    pub(crate) fn restart(&mut self) {
        *self = ConstantSpeedDetector::default();
    }

    /// Feeds one speed update; returns an event that just ended.
    ///
    /// A run continues while consecutive updates form valid pairs (no stop), the speed stays above
    /// `constant_speed_min_speed_mps` and within ±`constant_speed_max_speed_change_mps` of the
    /// run's first speed (single pulse pairs are too noisy for a dv/dt test; the remaining mean
    /// acceleration is accounted for in the expected force).
    pub(crate) fn on_update(
        &mut self,
        update: SpeedUpdate,
        settings: &Settings,
    ) -> Option<ConstantSpeedCandidate> {
        let previous = self.previous.replace(update);
        let band = settings.constant_speed_max_speed_change_mps;
        let in_band = self
            .start
            .map(|s| (update.speed_mps - s.speed_mps).abs() <= band)
            .unwrap_or(true);
        let steady = update.acceleration_mps2.is_finite()
            && update.speed_mps >= settings.constant_speed_min_speed_mps
            && previous.is_some()
            && in_band;
        if !steady {
            let out = self.finish(settings);
            self.start = None;
            self.last = None;
            // A speed outside the band may still start the next run.
            if update.acceleration_mps2.is_finite()
                && update.speed_mps >= settings.constant_speed_min_speed_mps
            {
                self.start = Some(update);
            }
            return out;
        }
        if self.start.is_none() {
            self.start = previous;
        }
        self.last = Some(update);
        let start = self.start?;
        if update.time_s - start.time_s >= settings.constant_speed_max_duration_s {
            let out = self.finish(settings);
            self.start = Some(update);
            self.last = None;
            return out;
        }
        None
    }

    fn finish(&self, settings: &Settings) -> Option<ConstantSpeedCandidate> {
        let (start, end) = (self.start?, self.last?);
        (end.time_s - start.time_s >= settings.constant_speed_min_duration_s
            && end.distance_m - start.distance_m >= settings.constant_speed_min_distance_m)
            .then_some(ConstantSpeedCandidate { start, end })
    }
}

/// The bike-frame specific force expected at constant speed: `(a + g sin θ, 0, g cos θ)`.
pub(crate) fn expected_specific_force(longitudinal_mps2: f64, grade_sine: f64) -> Vec3 {
    let g = STANDARD_GRAVITY_MPS2;
    let cos = (1.0 - grade_sine * grade_sine).max(0.0).sqrt();
    Vec3::new(longitudinal_mps2 + g * grade_sine, 0.0, g * cos)
}

/// Bias estimation state for both methods.
#[derive(Debug, Clone, Default)]
pub(crate) struct BiasState {
    // Robust: sums over constant-speed events with a slope.
    cs_weight: f64,
    cs_sum_m_sf: Vec3,
    cs_sum_f_bf: Vec3,
    pub cs_count: u32,
    // Robust: regression of m_SF on the expected forward force f_x (gives x_BF, bias-free).
    cs_sum_fx2: f64,
    cs_sum_m_fx: Vec3,
    cs_sum_m2: Vec3,
    // Robust: sums over pedalling windows (lateral).
    lat_weight: f64,
    lat_sum_m_sf: Vec3,
    lat_sum_mm_sf: Matrix3<f64>,
    lat_sum_w2: f64,
    pub lat_count: u32,
    // Robust: each constant-speed event (m_SF, f_BF, weight), for the bias's error bound.
    cs_events: Vec<(Vec3, Vec3, f64)>,
    // Paper: feedback state.
    paper_bias_sf: Vec3,
    pub paper_xz_updates: u32,
    pub paper_y_updates: u32,
}

impl BiasState {
    /// Records a constant-speed event (robust sums; paper feedback when a rotation is known).
    pub(crate) fn add_constant_speed(
        &mut self,
        mean_m_sf: Vec3,
        expected_f_bf: Vec3,
        weight: f64,
        rotation: Option<&Rotation3<f64>>,
        beta: f64,
    ) {
        self.cs_weight += weight;
        self.cs_sum_m_sf += mean_m_sf * weight;
        self.cs_sum_f_bf += expected_f_bf * weight;
        self.cs_count += 1;
        self.cs_sum_fx2 += expected_f_bf.x * expected_f_bf.x * weight;
        self.cs_sum_m_fx += mean_m_sf * (expected_f_bf.x * weight);
        self.cs_sum_m2 += mean_m_sf.component_mul(&mean_m_sf) * weight;
        self.cs_events.push((mean_m_sf, expected_f_bf, weight));
        if let Some(r) = rotation {
            let residual = r * (mean_m_sf - self.paper_bias_sf) - expected_f_bf;
            let correction = Vec3::new(residual.x, 0.0, residual.z) * beta;
            self.paper_bias_sf += r.inverse() * correction;
            self.paper_xz_updates += 1;
        }
    }

    /// Records a pedalling window's mean accelerometer (lateral bias).
    pub(crate) fn add_pedalling(
        &mut self,
        mean_m_sf: Vec3,
        weight: f64,
        rotation: Option<&Rotation3<f64>>,
        eta: f64,
    ) {
        self.lat_weight += weight;
        self.lat_sum_m_sf += mean_m_sf * weight;
        self.lat_sum_mm_sf += mean_m_sf * mean_m_sf.transpose() * weight;
        self.lat_sum_w2 += weight * weight;
        self.lat_count += 1;
        if let Some(r) = rotation {
            let residual = r * (mean_m_sf - self.paper_bias_sf);
            let correction = Vec3::new(0.0, residual.y, 0.0) * eta;
            self.paper_bias_sf += r.inverse() * correction;
            self.paper_y_updates += 1;
        }
    }

    /// The forward axis from the constant-speed events: `m_SF = b + g·z_BF + f_x·x_BF` (f_z varies
    /// only to second order in the grade), so the regression slope of `m_SF` on the expected
    /// forward force `f_x = dv/dt + g·sin θ` is `x_BF`, independent of the biases. Returns the unit
    /// axis and its 1σ direction uncertainty in degrees, when the grades and speed changes spread
    /// `f_x` enough and the slope has about unit length (as it must).
    pub(crate) fn forward_axis_from_slopes(&self, min_events: u32) -> Option<(Vec3, f64)> {
        if self.cs_count < min_events || self.cs_weight <= 0.0 {
            return None;
        }
        let w = self.cs_weight;
        let mean_f = self.cs_sum_f_bf.x / w;
        let var_f = self.cs_sum_fx2 / w - mean_f * mean_f;
        if var_f < 0.2 * 0.2 {
            return None;
        }
        let mean_m = self.cs_sum_m_sf / w;
        let cov = self.cs_sum_m_fx / w - mean_m * mean_f;
        let slope = cov / var_f;
        let length = slope.norm();
        if !(0.8..=1.25).contains(&length) {
            return None;
        }
        let var_m = self.cs_sum_m2 / w - mean_m.component_mul(&mean_m);
        let residual: f64 = (0..3)
            .map(|j| (var_m[j] - cov[j] * cov[j] / var_f).max(0.0))
            .sum();
        let n = f64::from(self.cs_count);
        let sigma = (residual / (n * var_f)).sqrt() / length;
        Some((slope / length, sigma.atan().to_degrees()))
    }

    /// Robust bias in the sensor frame with rotation `r`, and which bike axes (x, y, z) it covers.
    pub(crate) fn robust(&self, r: &Rotation3<f64>, min_events: u32) -> (Vec3, [bool; 3]) {
        let mut b_bf = Vec3::zeros();
        let mut known = [false; 3];
        if self.cs_count >= min_events && self.cs_weight > 0.0 {
            let b_sf = (self.cs_sum_m_sf - r.inverse() * self.cs_sum_f_bf) / self.cs_weight;
            let b = r * b_sf;
            b_bf.x = b.x;
            b_bf.z = b.z;
            b_bf.y = b.y;
            known[0] = true;
            known[2] = true;
            known[1] = true;
        }
        if self.lat_count >= 1 && self.lat_weight > 0.0 {
            b_bf.y = (r * (self.lat_sum_m_sf / self.lat_weight)).y;
            known[1] = true;
        }
        (r.inverse() * b_bf, known)
    }

    /// 1σ of the robust bias from the scatter of the events, bike frame (x, y, z), m/s², with the
    /// rotation `r`; `None` until there are two events of each kind.
    pub(crate) fn robust_scatter_sigma(&self, r: &Rotation3<f64>) -> Option<Vec3> {
        if self.cs_events.len() < 2 || self.lat_count < 2 || self.cs_weight <= 0.0 {
            return None;
        }
        let b_bf = (r * self.cs_sum_m_sf - self.cs_sum_f_bf) / self.cs_weight;
        let mut ss = Vec3::zeros();
        for (m, f, w) in &self.cs_events {
            let e = r * m - f - b_bf;
            ss += e.component_mul(&e) * (w * w);
        }
        let n = self.cs_events.len() as f64;
        let xz = ss * (n / (n - 1.0)) / (self.cs_weight * self.cs_weight);
        let y_bf = r.matrix().row(1).transpose();
        let mean = self.lat_sum_m_sf / self.lat_weight;
        let var_y = (y_bf.dot(&(self.lat_sum_mm_sf * y_bf)) / self.lat_weight
            - y_bf.dot(&mean).powi(2))
        .max(0.0);
        let k = f64::from(self.lat_count);
        let y = var_y * self.lat_sum_w2 / (self.lat_weight * self.lat_weight) * k / (k - 1.0);
        Some(Vec3::new(xz.x.sqrt(), y.sqrt(), xz.z.sqrt()))
    }

    /// Constant-speed events in the robust sums.
    pub(crate) fn constant_speed_events(&self) -> usize {
        self.cs_events.len()
    }

    /// Paper bias in the sensor frame, and which bike axes it covers.
    pub(crate) fn paper(&self, min_events: u32) -> (Vec3, [bool; 3]) {
        let xz = self.paper_xz_updates >= min_events;
        (self.paper_bias_sf, [xz, self.paper_y_updates >= 1, xz])
    }
}

/// Which sensor axes are determined when the bike axes `known_bf` are: sensor axis i is known when
/// the unknown bike axes contribute less than ~10° to it (Σ R_ji² < 0.03 over unknown j).
pub(crate) fn sensor_axes_known(r: &Rotation3<f64>, known_bf: [bool; 3]) -> [bool; 3] {
    let m = r.matrix();
    let mut out = [false; 3];
    for (i, o) in out.iter_mut().enumerate() {
        let unknown: f64 = (0..3)
            .filter(|&j| !known_bf[j])
            .map(|j| m[(j, i)] * m[(j, i)])
            .sum();
        *o = unknown < 0.03;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::frame::from_roll_pitch_yaw_deg;

    #[test]
    fn robust_bias_from_events_on_slopes() {
        let r = from_roll_pitch_yaw_deg([10.0, -40.0, 75.0]);
        let bias = Vec3::new(0.5, -1.0, 0.8);
        let mut state = BiasState::default();
        for (k, grade) in [0.0, 0.03, -0.05, 0.06, 0.01].iter().enumerate() {
            let f = expected_specific_force(0.1 * k as f64, *grade);
            let m = r.inverse() * f + bias;
            state.add_constant_speed(m, f, 1.0, Some(&r), 0.2);
            state.add_pedalling(
                r.inverse() * Vec3::new(0.0, 0.0, 9.8) + bias,
                1.0,
                Some(&r),
                0.2,
            );
        }
        let (b, known) = state.robust(&r, 3);
        assert!((b - bias).norm() < 1e-9, "{b:?}");
        assert_eq!(known, [true; 3]);
        // The paper's feedback moves toward the bias (5 events with gain 0.2: 1 − 0.8⁵ = 67 %).
        let (p, _) = state.paper(3);
        let left = (p - bias).norm() / bias.norm();
        assert!(left < 0.45 && left > 0.2, "{left}");
        assert_eq!(sensor_axes_known(&r, [false, true, false]), [false; 3]);
        let identity = Rotation3::identity();
        assert_eq!(
            sensor_axes_known(&identity, [false, true, false]),
            [false, true, false]
        );
    }

    #[test]
    fn constant_speed_run_is_cut_into_events() {
        let settings = Settings::default();
        let mut d = ConstantSpeedDetector::default();
        let mut events = Vec::new();
        let mut t = 0.0;
        let mut dist = 0.0;
        for k in 0..100 {
            let v = if k < 60 {
                5.0
            } else {
                5.0 - 0.1 * (k - 59) as f64
            };
            t += 2.1 / v;
            dist += 2.1;
            let u = SpeedUpdate {
                time_s: t,
                speed_mps: v + 0.01 * (k % 2) as f64,
                distance_m: dist,
                altitude_m: None,
                since_previous_s: 0.42,
                acceleration_mps2: if k == 0 { f64::NAN } else { 0.02 },
            };
            if let Some(e) = d.on_update(u, &settings) {
                events.push(e);
            }
        }
        // 59 intervals of 0.42 s ≈ 24.8 s: two 12 s events.
        assert_eq!(events.len(), 2, "{events:?}");
        assert!(events[0].end.time_s - events[0].start.time_s >= 12.0);
    }
}
