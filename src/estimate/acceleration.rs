//! The forward axis from every speed change of the ride, not only the clean brakings.
//!
//! The wheel speed is cut into spans of at least [`SPAN_S`] between speed updates; each span gives
//! the speedometer's mean acceleration `u = Δv/Δt` and the accelerometer's mean specific force `m`
//! over the same time. On a rigid mount `m = c + x_BF·u + z_BF·h + noise`, with `c` gravity plus
//! bias, and `h = √(g² + (v·ω)²) − g` the extra specific force along the leaning bike's z in a turn
//! (ω the yaw rate, about the gravity direction). A least-squares fit of `m` on `(1, u, h)` over all
//! spans gives `x_BF` as the direction of the `u` coefficient: ride-offs, pedalling surges,
//! coasting and every braking all count, weighted by how much the speed changed.
//!
//! Why this is safe where a braking's vertical part is not: a road-grade change, and the bike
//! pitching with it, move gravity in the sensor along `x_BF` itself, which changes only the length
//! of the fitted coefficient, never its direction; noise in `u` (pulse timing, GPS) does the same.
//! Spans with fast rotation (beyond [`MAX_RATE_DPS`]) are left out.

use nalgebra::Matrix3;

use super::speed::SpeedUpdate;
use crate::frame::Vec3;
use crate::STANDARD_GRAVITY_MPS2;

/// Shortest span, s (several wheel pulses, so that Δv/Δt is not one pulse pair's noise).
pub(crate) const SPAN_S: f64 = 1.0;
/// Longest span, s (a longer one is a stop or a gap).
const MAX_SPAN_S: f64 = 4.0;
/// Lowest speed at both ends of a span, m/s.
const MIN_SPEED_MPS: f64 = 1.5;
/// Largest mean angular rate over a span, deg/s.
const MAX_RATE_DPS: f64 = 25.0;
/// Fewest spans before an axis is given.
const MIN_SPANS: f64 = 30.0;
/// The fitted `u` coefficient must have about unit length (the speedometer and accelerometer
/// measure the same acceleration).
const LENGTH_RANGE: std::ops::RangeInclusive<f64> = 0.6..=1.4;
/// Least spread of `u` over the spans, m/s² (a ride at one speed has no forward evidence).
const MIN_U_STD_MPS2: f64 = 0.15;

/// A span ready for the accelerometer: `[start_s, end_s]` and its mean acceleration and speed.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Span {
    pub start_s: f64,
    pub end_s: f64,
    pub acceleration_mps2: f64,
    pub speed_mps: f64,
}

/// Cuts the speed updates into spans.
#[derive(Debug, Clone, Default)]
pub(crate) struct SpanCutter {
    start: Option<(f64, f64)>,
}

impl SpanCutter {
    /// Forgets the open span (time gap).
    pub(crate) fn restart(&mut self) {
        self.start = None;
    }

    /// Feeds one speed update; returns a span that just ended.
    pub(crate) fn on_update(&mut self, u: SpeedUpdate) -> Option<Span> {
        // The speed at a pulse is the mean over the previous revolution: centre it there.
        let valid = u.acceleration_mps2.is_finite() && u.speed_mps >= MIN_SPEED_MPS;
        if !valid {
            self.start = (u.speed_mps >= MIN_SPEED_MPS).then_some((u.time_s, u.speed_mps));
            return None;
        }
        let t = u.time_s - 0.5 * u.since_previous_s;
        let Some((t0, v0)) = self.start else {
            self.start = Some((t, u.speed_mps));
            return None;
        };
        let dt = t - t0;
        if dt < SPAN_S {
            return None;
        }
        self.start = Some((t, u.speed_mps));
        (dt <= MAX_SPAN_S).then_some(Span {
            start_s: t0,
            end_s: t,
            acceleration_mps2: (u.speed_mps - v0) / dt,
            speed_mps: 0.5 * (u.speed_mps + v0),
        })
    }
}

/// The sums of the fit of `m` on `(1, u, h)`.
#[derive(Debug, Clone, Default)]
pub(crate) struct AccelerationFit {
    /// Σ pᵀp with p = (1, u, h).
    ptp: Matrix3<f64>,
    /// Σ p mᵀ (rows: 1, u, h; columns: sensor x, y, z).
    ptm: Matrix3<f64>,
    /// Σ m mᵀ.
    mtm: Matrix3<f64>,
    pub spans: u64,
}

/// The fitted forward axis, with its covariance (sensor frame, rad²) and the spans behind it.
pub(crate) struct FittedAxis {
    pub x_sf: Vec3,
    pub covariance: Matrix3<f64>,
    pub spans: u64,
}

impl AccelerationFit {
    /// Adds one span's mean specific force `m` (sensor frame) and mean rate (deg/s, bias removed).
    pub(crate) fn add(&mut self, span: &Span, m: Vec3, rate_dps: Vec3, gravity_sf: &Vec3) {
        if rate_dps.norm() > MAX_RATE_DPS || gravity_sf.norm() == 0.0 {
            return;
        }
        let g = STANDARD_GRAVITY_MPS2;
        let yaw_rad_s = rate_dps.dot(&gravity_sf.normalize()).to_radians();
        let lateral = span.speed_mps * yaw_rad_s;
        let h = (g * g + lateral * lateral).sqrt() - g;
        let p = Vec3::new(1.0, span.acceleration_mps2, h);
        self.ptp += p * p.transpose();
        self.ptm += p * m.transpose();
        self.mtm += m * m.transpose();
        self.spans += 1;
    }

    /// The forward axis, once there are enough spans with enough spread of the acceleration.
    pub(crate) fn axis(&self) -> Option<FittedAxis> {
        let n = self.spans as f64;
        if n < MIN_SPANS {
            return None;
        }
        let mean_u = self.ptp[(0, 1)] / n;
        let var_u = self.ptp[(1, 1)] / n - mean_u * mean_u;
        if var_u < MIN_U_STD_MPS2 * MIN_U_STD_MPS2 {
            return None;
        }
        // A ride with no turning leaves h ≈ 0: regularise it so the fit stays defined.
        let ridge = Matrix3::from_diagonal(&Vec3::new(0.0, 0.0, 1e-6 * n));
        let inverse = (self.ptp + ridge).try_inverse()?;
        let beta = inverse * self.ptm;
        let slope = beta.row(1).transpose();
        let length = slope.norm();
        if !LENGTH_RANGE.contains(&length) {
            return None;
        }
        // Residual covariance: Σ (m − βᵀp)(m − βᵀp)ᵀ = mtm − βᵀ·ptm (least-squares identity).
        let residual = (self.mtm - beta.transpose() * self.ptm) / (n - 3.0).max(1.0);
        let x = slope / length;
        let project = Matrix3::identity() - x * x.transpose();
        let var_slope = inverse[(1, 1)];
        let covariance = project * residual * project * (var_slope / (length * length));
        Some(FittedAxis {
            x_sf: x,
            covariance,
            spans: self.spans,
        })
    }
}
