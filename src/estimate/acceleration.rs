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

use std::cell::Cell;

use nalgebra::{Matrix3, Matrix4, SMatrix, SVector};

use super::blocks::{Blocks, MIN_BLOCKS};
use super::solve::tangent_basis;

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

/// The regressors of one span: `(1, u, h, u²)`.
type Regressors = SVector<f64, 4>;

/// The sums of the fit of `m` on `(1, u, h, u²)` over some spans.
#[derive(Debug, Clone, Copy, Default)]
struct Sums {
    /// Σ pᵀp with p = (1, u, h, u²).
    ptp: Matrix4<f64>,
    /// Σ p mᵀ (rows: 1, u, h, u²; columns: sensor x, y, z).
    ptm: SMatrix<f64, 4, 3>,
    /// Σ m mᵀ.
    mtm: Matrix3<f64>,
    n: f64,
}

impl Sums {
    fn push(&mut self, p: &Regressors, m: &Vec3) {
        self.ptp += p * p.transpose();
        self.ptm += p * m.transpose();
        self.mtm += m * m.transpose();
        self.n += 1.0;
    }

    /// The least-squares coefficients (rows: 1, u, h, u²) and the inverse normal matrix.
    fn solve(&self) -> Option<(SMatrix<f64, 4, 3>, Matrix4<f64>)> {
        // A ride with no turning leaves h ≈ 0: regularise it so the fit stays defined.
        let ridge = Matrix4::from_diagonal(&Regressors::new(0.0, 0.0, 1e-6, 1e-6)) * self.n;
        let inverse = (self.ptp + ridge).try_inverse()?;
        Some((inverse * self.ptm, inverse))
    }

    /// The forward axis of a fit on `(1, u, h)` only (for one sign of `u`, where `u²` would be
    /// nearly collinear with `u`), with its covariance from the residuals (tangent plane, rad²);
    /// `None` without enough spans or spread of `u`.
    fn linear_axis(&self) -> Option<(Vec3, Matrix3<f64>)> {
        let n = self.n;
        if !self.spread_enough() {
            return None;
        }
        let ptp: Matrix3<f64> = self.ptp.fixed_view::<3, 3>(0, 0).into_owned();
        let ptm: Matrix3<f64> = self.ptm.fixed_view::<3, 3>(0, 0).into_owned();
        let ridge = Matrix3::from_diagonal(&Vec3::new(0.0, 0.0, 1e-6 * n));
        let inverse = (ptp + ridge).try_inverse()?;
        let beta = inverse * ptm;
        let residual = (self.mtm - beta.transpose() * ptm) / (n - 3.0).max(1.0);
        axis_and_covariance(beta.row(1).transpose(), &residual, inverse[(1, 1)])
    }

    /// Enough spans, and enough spread of `u` among them, for a forward axis.
    fn spread_enough(&self) -> bool {
        let n = self.n;
        let mean_u = self.ptp[(0, 1)] / n;
        n >= MIN_SPANS && self.ptp[(1, 1)] / n - mean_u * mean_u >= MIN_U_STD_MPS2 * MIN_U_STD_MPS2
    }

    /// The unit forward axis of these sums (the direction of the `u` coefficient).
    fn direction(&self) -> Option<Vec3> {
        let (beta, _) = self.solve()?;
        beta.row(1).transpose().try_normalize(1e-12)
    }
}

fieldwise_sums!(Sums { ptp, ptm, mtm, n });

/// χ² 95 % quantile for one degree of freedom.
const CHI2_1_95: f64 = 3.841;

/// The fit of `m` on `(1, u, h, u²)` over every span at one speedometer lag, kept per block of
/// minute for the jackknife.
#[derive(Debug, Clone, Default)]
struct LagFit {
    total: Sums,
    blocks: Blocks<Sums>,
    /// The spans slowing down (u < 0) and speeding up (u ≥ 0), for the nonlinearity check.
    halves: [Sums; 2],
}

/// The fitted forward axis, with its covariance (sensor frame, rad²) and the independent blocks
/// behind it (degrees of freedom + 1).
#[derive(Debug, Clone, Copy)]
pub(crate) struct FittedAxis {
    pub x_sf: Vec3,
    pub covariance: Matrix3<f64>,
    pub blocks: usize,
}

impl LagFit {
    /// Adds one span's regressors `p = (1, u, h, u²)` and mean specific force `m` (sensor frame).
    fn add(&mut self, span: &Span, p: &Regressors, m: &Vec3) {
        let mut one = Sums::default();
        one.push(p, m);
        self.total = self.total + one;
        self.blocks.add(span.start_s, &one);
        let half = usize::from(p[1] >= 0.0);
        self.halves[half] = self.halves[half] + one;
    }

    /// Sum of squared residuals of the fit, (m/s²)².
    fn residual_sum(&self) -> Option<f64> {
        let (beta, _) = self.total.solve()?;
        Some((self.total.mtm - beta.transpose() * self.total.ptm).trace())
    }

    /// The forward axis, once there are enough spans with enough spread of the acceleration.
    fn axis(&self) -> Option<FittedAxis> {
        let t = &self.total;
        if !t.spread_enough() {
            return None;
        }
        let (beta, inverse) = t.solve()?;
        // Residual covariance: Σ (m − βᵀp)(m − βᵀp)ᵀ = mtm − βᵀ·ptm (least-squares identity).
        let residual = (t.mtm - beta.transpose() * t.ptm) / (t.n - 4.0).max(1.0);
        let (x, independent) =
            axis_and_covariance(beta.row(1).transpose(), &residual, inverse[(1, 1)])?;
        let (covariance, blocks) = match self.jackknife(&x) {
            // The larger of the two (by total variance): the residuals' covariance is the floor
            // that a lucky jackknife must not undercut.
            Some(jack) => (larger(&jack, &independent), self.blocks.len()),
            None => (independent, self.blocks.len().max(2)),
        };
        let covariance = covariance + self.nonlinearity(&x);
        Some(FittedAxis {
            x_sf: x,
            covariance,
            blocks,
        })
    }

    /// What the scatter cannot show: a response that is not linear in `u` (the frame pitching
    /// under braking but not when speeding up, a fork diving, the road rising as the bike slows)
    /// tilts the fitted axis by the same amount however long the ride. The axes fitted to the
    /// slowing and to the speeding-up spans alone differ by it; where the difference is more than
    /// their noise explains (95 %), the rest, halved, is added as a systematic covariance
    /// (tangent plane, rad²).
    fn nonlinearity(&self, x: &Vec3) -> Matrix3<f64> {
        let (Some((xa, ca)), Some((xb, cb))) =
            (self.halves[0].linear_axis(), self.halves[1].linear_axis())
        else {
            return Matrix3::zeros();
        };
        let xb = if xb.dot(&xa) < 0.0 { -xb } else { xb };
        let (u, v) = tangent_basis(x);
        let noise = ca + cb;
        [u, v].iter().fold(Matrix3::zeros(), |c, e| {
            let d = e.dot(&(xa - xb));
            let n = e.dot(&(noise * e));
            // Only a difference the noise does not explain (95 %, χ²₁): a clean ride adds nothing.
            let systematic = if d * d > CHI2_1_95 * n {
                (d * d - n) / 4.0
            } else {
                0.0
            };
            c + e * e.transpose() * systematic
        })
    }

    /// Delete-one-block jackknife covariance of the axis `x` (tangent plane, rad²).
    fn jackknife(&self, x: &Vec3) -> Option<Matrix3<f64>> {
        let b = self.blocks.len();
        if b < MIN_BLOCKS {
            return None;
        }
        let project = Matrix3::identity() - x * x.transpose();
        // One pass, no allocation: Σ d and Σ d dᵀ of the tangent deviations.
        let (mut sum, mut outer) = (Vec3::zeros(), Matrix3::zeros());
        for rest in self.blocks.leave_one_out(&self.total) {
            let d = rest.direction()?;
            let d = project * (if d.dot(x) < 0.0 { -d } else { d });
            sum += d;
            outer += d * d.transpose();
        }
        let mean = sum / b as f64;
        let scatter = outer - mean * sum.transpose();
        Some(scatter * ((b as f64 - 1.0) / b as f64))
    }
}

/// Speedometer lags tried, s. A wheel sensor's speed belongs to the middle of its last revolution
/// (no lag once centred); GPS speed arrives 0.3–1.5 s late, and a phone or a display may smooth it.
/// A braking seen that late points its steady window into the braking itself.
pub(crate) const LAGS_S: [f64; 9] = [0.0, 0.25, 0.5, 0.75, 1.0, 1.25, 1.5, 1.75, 2.0];

/// Least likelihood ratio (≈ χ² with one degree of freedom under "no lag") for a lag other than
/// 0: far beyond what the choice among eight lags gives by chance (p < 10⁻⁴ each).
const LAG_EVIDENCE: f64 = 20.0;

/// One span's accelerometer at one lag: mean specific force and mean rate (deg/s, bias removed),
/// sensor frame.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct LaggedMeans {
    pub specific_force_mps2: Vec3,
    pub rate_dps: Vec3,
}

/// The fit over every span at each lag of [`LAGS_S`]; the lag whose residuals are smallest is the
/// speedometer's.
#[derive(Debug, Clone, Default)]
pub(crate) struct AccelerationFit {
    fits: [LagFit; LAGS_S.len()],
    pub spans: u64,
    /// [`Self::lag_index`] since the last span (nine solves; asked for several times between
    /// spans: per resolve, per braking, per snapshot).
    lag_index: Cell<Option<usize>>,
    /// [`Self::axis`] since the last span (its jackknife solves the fit once per block; asked at
    /// every resolve, and several resolves can fall between two spans).
    axis: Cell<Option<Option<FittedAxis>>>,
}

impl AccelerationFit {
    /// Adds one span with the accelerometer at every lag (`means[k]` at `LAGS_S[k]`).
    /// Returns whether the span was taken (not one with fast rotation).
    pub(crate) fn add(
        &mut self,
        span: &Span,
        means: &[LaggedMeans; LAGS_S.len()],
        gravity_sf: &Vec3,
    ) -> bool {
        let fast = means.iter().any(|m| m.rate_dps.norm() > MAX_RATE_DPS);
        if fast || gravity_sf.norm() == 0.0 {
            return false;
        }
        let g = STANDARD_GRAVITY_MPS2;
        let up = gravity_sf.normalize();
        for (fit, m) in self.fits.iter_mut().zip(means) {
            let lateral = span.speed_mps * m.rate_dps.dot(&up).to_radians();
            let h = (g * g + lateral * lateral).sqrt() - g;
            let u = span.acceleration_mps2;
            let p = Regressors::new(1.0, u, h, u * u);
            fit.add(span, &p, &m.specific_force_mps2);
        }
        self.spans += 1;
        self.lag_index.set(None);
        self.axis.set(None);
        true
    }

    /// The index in [`LAGS_S`] of the speedometer's lag, once there are enough spans (else 0). A
    /// lag other than 0 must explain the accelerometer clearly better: its likelihood ratio
    /// against lag 0, `n·ln(RSS₀ / RSS)`, above [`LAG_EVIDENCE`] — noise alone (a rough road) must
    /// not move the windows of a wheel sensor's brakings.
    pub(crate) fn lag_index(&self) -> usize {
        if let Some(k) = self.lag_index.get() {
            return k;
        }
        let k = self.choose_lag();
        self.lag_index.set(Some(k));
        k
    }

    fn choose_lag(&self) -> usize {
        let n = self.spans as f64;
        if n < MIN_SPANS {
            return 0;
        }
        let Some(rss0) = self.fits[0].residual_sum() else {
            return 0;
        };
        let mut best = (0, rss0);
        for (k, fit) in self.fits.iter().enumerate().skip(1) {
            if let Some(rss) = fit.residual_sum() {
                if rss < best.1 {
                    best = (k, rss);
                }
            }
        }
        let ratio = n * (rss0 / best.1).ln();
        if ratio > LAG_EVIDENCE {
            best.0
        } else {
            0
        }
    }

    /// The speedometer's lag behind the accelerometer, s (0 until the fit has enough spans).
    pub(crate) fn lag_s(&self) -> f64 {
        LAGS_S[self.lag_index()]
    }

    /// The speedometer's lag, once the fit has enough spans to tell.
    pub(crate) fn found_lag_s(&self) -> Option<f64> {
        ((self.spans as f64) >= MIN_SPANS).then(|| self.lag_s())
    }

    /// The forward axis at the speedometer's lag.
    pub(crate) fn axis(&self) -> Option<FittedAxis> {
        if let Some(axis) = self.axis.get() {
            return axis;
        }
        let axis = self.fits[self.lag_index()].axis();
        self.axis.set(Some(axis));
        axis
    }
}

/// The unit forward axis from the fitted `u` coefficient `slope` (of about unit length, else
/// `None`) and its covariance in the tangent plane (rad²), from the residual covariance and the
/// coefficient's variance factor.
fn axis_and_covariance(
    slope: Vec3,
    residual: &Matrix3<f64>,
    var_slope: f64,
) -> Option<(Vec3, Matrix3<f64>)> {
    let length = slope.norm();
    if !LENGTH_RANGE.contains(&length) {
        return None;
    }
    let x = slope / length;
    let project = Matrix3::identity() - x * x.transpose();
    Some((
        x,
        project * residual * project * (var_slope / (length * length)),
    ))
}

/// The larger of two covariances, by their trace (total variance). (A per-direction maximum
/// needs an eigen decomposition: 0.5 kB more of the estimator's wasm, which is at its budget.)
fn larger(a: &Matrix3<f64>, b: &Matrix3<f64>) -> Matrix3<f64> {
    if a.trace() >= b.trace() {
        *a
    } else {
        *b
    }
}
