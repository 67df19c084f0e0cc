//! The forward axis from every speed change of the ride, not only the clean brakings.
//!
//! The wheel speed is cut into spans of at least [`SPAN_S`] between speed updates; each span gives
//! the speedometer's mean acceleration `u = Δv/Δt` and the accelerometer's mean specific force `m`
//! over the same time. On a rigid mount `m = c + x_BF·u + z_BF·h + noise`, with `c` gravity plus
//! bias, and `h = √(g² + v²·⟨ω²⟩) − g` the extra specific force along the leaning bike's z in a
//! turn (ω the yaw rate, about the gravity direction; ⟨ω²⟩ its mean square over the span, so that
//! the steering's swing while pedalling counts as well as a turn: its mean rate is 0, but each
//! swing leans the force above g, on pedalling spans only, which would tilt the axis about y; on
//! our simulator it takes out more of that tilt than the measured excess explains, see
//! docs/estimator.md). A least-squares fit of `m` on `(1, u, h)` over all
//! spans gives `x_BF` as the direction of the `u` coefficient: ride-offs, pedalling surges,
//! coasting and every braking all count, weighted by how much the speed changed.
//!
//! With a barometer, the road's grade θ adds `g·sin θ` along `x_BF` as well: the regressor is the
//! forward force `u + g·sin θ̃`, with `sin θ̂` from a line through the raw barometric altitudes
//! around the span ([`super::slope::AltitudeTrack`]) drawn toward the ride's mean grade by the
//! share of the grades' spread that is the barometer's noise rather than the road's
//! ([`GradeShare`]). On a flat road the fit is the one on `u`; on hills the climbs and descents
//! count as forward evidence too.
//! A span waits in a queue until the barometer has read past its end.
//!
//! Why this is safe where a braking's vertical part is not: a road-grade change, and the bike
//! pitching with it, move gravity in the sensor along `x_BF` itself, which changes only the length
//! of the fitted coefficient, never its direction; noise in `u` (pulse timing, GPS) does the same.
//! Spans with fast rotation (beyond [`MAX_RATE_DPS`]) are left out.

use std::cell::Cell;
use std::collections::VecDeque;
use std::f64::consts::PI;

use nalgebra::{Matrix3, Matrix4, SMatrix, SVector};

use super::blocks::{Blocks, MIN_BLOCKS};
use super::slope::StretchGrade;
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
    /// The spans slowing down (u < 0) and speeding up (u ≥ 0), for the nonlinearity check: as
    /// measured, before the pitch is turned back ([`PitchReference`]). That correction assumes
    /// the gyroscope's pitch since the reference is the frame's against the road; where the
    /// halves disagreed before it, the bound keeps that disagreement.
    halves: [Sums; 2],
}

/// The fitted forward axis, with its covariance (sensor frame, rad²) and the independent blocks
/// behind it (degrees of freedom + 1).
#[derive(Debug, Clone, Copy)]
pub(crate) struct FittedAxis {
    pub x_sf: Vec3,
    pub covariance: Matrix3<f64>,
    pub blocks: usize,
    /// The axis of the spans as measured, before the pitch correction (same sign as `x_sf`).
    pub measured_x_sf: Vec3,
}

impl LagFit {
    /// Adds one span's regressors `p = (1, u + g·sin θ̃, h, u²)` and mean specific force, pitch
    /// turned back (`m`) and as measured (`measured`), sensor frame; `speeding_up` = `u ≥ 0`.
    fn add(&mut self, span: &Span, p: &Regressors, m: &Vec3, measured: &Vec3, speeding_up: bool) {
        let mut one = Sums::default();
        one.push(p, m);
        self.total = self.total + one;
        self.blocks.add(span.start_s, &one);
        let mut as_measured = Sums::default();
        as_measured.push(p, measured);
        let half = usize::from(speeding_up);
        self.halves[half] = self.halves[half] + as_measured;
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
        // The pitch correction takes the gyroscope's pitch since the last steady span for the
        // frame's against the road: right for a fork's dip, wrong for a change of the road's
        // grade (the frame pitches with the road, the deceleration with it). Half the angle it
        // moved the axis by is taken as its 1σ, along that move; the brakings judge both axes
        // (`resolve::forward`).
        let measured_x_sf = self.measured_axis(&x);
        let moved = measured_x_sf - x * x.dot(&measured_x_sf);
        let covariance = covariance + self.nonlinearity(&x) + moved * moved.transpose() / 4.0;
        Some(FittedAxis {
            x_sf: x,
            covariance,
            blocks,
            measured_x_sf,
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

    /// The axis of the spans as measured (the halves together), on the side of `x`; `x` itself
    /// when it cannot be solved.
    fn measured_axis(&self, x: &Vec3) -> Vec3 {
        let measured = self.halves[0] + self.halves[1];
        match measured.direction() {
            Some(d) if d.dot(x) < 0.0 => -d,
            Some(d) => d,
            None => *x,
        }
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

/// One span's accelerometer at one lag: mean specific force, mean rate (deg/s, bias removed) and
/// mean attitude (deg, from the ride's start, bias removed), sensor frame.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct LaggedMeans {
    pub specific_force_mps2: Vec3,
    pub rate_dps: Vec3,
    pub attitude_deg: Vec3,
    /// Mean of rate·rateᵀ (bias removed), deg²/s².
    pub rate_outer_dps2: Matrix3<f64>,
}

/// A span whose speed changes by at most this, m/s², is steady: the attitude the spans after it
/// are pitched from (a fork's dip at that rate is below 0.2°).
const STEADY_MPS2: f64 = 0.2;
/// A steady span serves as the reference for the spans that start at most this long after it, s:
/// longer than a braking, short enough that the gyroscope's bias error and the road's change of
/// grade add little.
const REFERENCE_MAX_AGE_S: f64 = 8.0;
/// Most heading change since the reference for the pitch to be turned back, rad (2°).
const MAX_TURN_RAD: f64 = 2.0 * PI / 180.0;

/// The frame's pitch since the last steady span, as the gyroscope measured it: turned back out of
/// a span's specific force, it removes a pitch that follows the speed changes (a fork diving
/// under braking, a frame squatting), which would tilt the fitted axis up or down — the fit's
/// regressors cannot tell such a pitch (braking only, or lagging) from the axis itself.
#[derive(Debug, Clone, Copy, Default)]
struct PitchReference {
    /// The last steady span's end and its mean attitude, deg.
    steady: Option<(f64, Vec3)>,
}

impl PitchReference {
    /// The specific force `m` of a span seen from the reference attitude: the span's rotation
    /// since the reference about the pitch axis (horizontal, ⊥ the span's acceleration `m` minus
    /// gravity `gravity_sf`, as for a braking) turned back out of that acceleration. Turns and
    /// roll do not move the specific force off the bike's axes; gravity's part only moves along
    /// the forward axis, which changes the fit's length, not its direction. Then records the span
    /// as the reference if it is steady.
    fn correct(&mut self, span: &Span, m: &LaggedMeans, gravity_sf: &Vec3, up: &Vec3) -> Vec3 {
        let f = m.specific_force_mps2;
        let motion = f - gravity_sf;
        let recent = self
            .steady
            .filter(|(end_s, _)| span.start_s - end_s <= REFERENCE_MAX_AGE_S);
        let axis = up.cross(&motion).try_normalize(1e-9);
        let corrected = match (recent, axis) {
            (Some((_, reference_deg)), Some(axis)) => {
                let turn = (m.attitude_deg - reference_deg).map(f64::to_radians);
                // Summed body rates are an attitude only while the bike goes straight: in a
                // leaning turn the yaw shows on the bike's y axis as a pitch that is not one.
                if up.dot(&turn).abs() <= MAX_TURN_RAD {
                    f + (axis * axis.dot(&turn)).cross(&motion)
                } else {
                    f
                }
            }
            _ => f,
        };
        if span.acceleration_mps2.abs() <= STEADY_MPS2 {
            self.steady = Some((span.end_s, m.attitude_deg));
        }
        corrected
    }
}

/// A span's grade as the fit takes it: the barometric grade drawn toward the mean of the spans so
/// far, `θ̃ = θ̄ + w·(θ̂ − θ̄)` with `w = S / (S + σ²)`: `σ²` the span's own barometric noise, `S`
/// the spread of the grades over the spans less their mean noise (the road's share of the
/// spread). Any `w` leaves the fitted axis's direction unbiased (the grade's force lies along
/// `x_BF`, like `u`'s); this one weighs the grade's signal against the noise it brings, so a flat
/// road or a noisy barometer leaves the fit on `u`, and it is the estimate whose error does not
/// follow it, which gravity's `cos θ` part needs ([`AccelerationFit::add`]).
#[derive(Debug, Clone, Copy, Default)]
struct GradeShare {
    n: f64,
    sum: f64,
    sum_sq: f64,
    noise_sum: f64,
}

impl GradeShare {
    /// Counts one span's barometric grade; returns the sine of the grade the fit takes for it.
    fn estimate(&mut self, grade: &StretchGrade) -> f64 {
        self.n += 1.0;
        self.sum += grade.sine;
        self.sum_sq += grade.sine * grade.sine;
        self.noise_sum += grade.noise_variance;
        let mean = self.sum / self.n;
        let spread = self.sum_sq / self.n - mean * mean;
        let road = (spread - self.noise_sum / self.n).max(0.0);
        let w = if road > 0.0 {
            road / (road + grade.noise_variance)
        } else {
            0.0
        };
        mean + w * (grade.sine - mean)
    }
}

/// A span that waits for the barometer to read past its end, with its accelerometer at each lag.
type PendingSpan = (Span, [LaggedMeans; LAGS_S.len()]);

/// The fit over every span at each lag of [`LAGS_S`]; the lag whose residuals are smallest is the
/// speedometer's.
#[derive(Debug, Clone, Default)]
pub(crate) struct AccelerationFit {
    fits: [LagFit; LAGS_S.len()],
    pitch: [PitchReference; LAGS_S.len()],
    grade_share: [GradeShare; LAGS_S.len()],
    /// Spans cut but not yet fitted, oldest first.
    pending: VecDeque<PendingSpan>,
    pub spans: u64,
    /// [`Self::lag_index`] since the last span (nine solves; asked for several times between
    /// spans: per resolve, per braking, per snapshot).
    lag_index: Cell<Option<usize>>,
    /// [`Self::axis`] since the last span (its jackknife solves the fit once per block; asked at
    /// every resolve, and several resolves can fall between two spans).
    axis: Cell<Option<Option<FittedAxis>>>,
}

impl AccelerationFit {
    /// Queues a span with its accelerometer at every lag (`means[k]` at `LAGS_S[k]`) until
    /// [`Self::pop_ready`] gives it back.
    pub(crate) fn queue(&mut self, span: Span, means: [LaggedMeans; LAGS_S.len()]) {
        self.pending.push_back((span, means));
    }

    /// The oldest queued span, if it ended at or before `ended_by_s`.
    pub(crate) fn pop_ready(&mut self, ended_by_s: f64) -> Option<PendingSpan> {
        if self.pending.front()?.0.end_s <= ended_by_s {
            self.pending.pop_front()
        } else {
            None
        }
    }

    /// Adds one span with the accelerometer at every lag (`means[k]` at `LAGS_S[k]`) and the
    /// barometric grade under the accelerometer's window at that lag (`None` without one).
    /// Returns whether the span was taken (not one with fast rotation).
    pub(crate) fn add(
        &mut self,
        span: &Span,
        means: &[LaggedMeans; LAGS_S.len()],
        gravity_sf: &Vec3,
        grades: &[Option<StretchGrade>; LAGS_S.len()],
    ) -> bool {
        let fast = means.iter().any(|m| m.rate_dps.norm() > MAX_RATE_DPS);
        if fast || gravity_sf.norm() == 0.0 {
            return false;
        }
        let g = STANDARD_GRAVITY_MPS2;
        let up = gravity_sf.normalize();
        let lags = self
            .fits
            .iter_mut()
            .zip(&mut self.pitch)
            .zip(&mut self.grade_share);
        for (((fit, pitch), share), (m, grade)) in lags.zip(means.iter().zip(grades)) {
            let rate_up_sq = up.dot(&(m.rate_outer_dps2 * up)) * (PI / 180.0).powi(2);
            let lateral_sq = span.speed_mps * span.speed_mps * rate_up_sq;
            let h = (g * g + lateral_sq).sqrt() - g;
            let u = span.acceleration_mps2;
            let sine = grade.map_or(0.0, |grade| share.estimate(&grade));
            let p = Regressors::new(1.0, u + g * sine, h, u * u);
            // Gravity on the grade is g·(sin θ·x + cos θ·z): the fit's constant holds g·z, the
            // regressor the sin θ; the rest, g·(cos θ − 1) along z (≈ up), is taken out, else it
            // would tilt the axis by the ride's mean grade.
            let level = up * (g * ((1.0 - sine * sine).sqrt() - 1.0));
            let f = pitch.correct(span, m, gravity_sf, &up) - level;
            fit.add(span, &p, &f, &(m.specific_force_mps2 - level), u >= 0.0);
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
pub(crate) fn larger(a: &Matrix3<f64>, b: &Matrix3<f64>) -> Matrix3<f64> {
    if a.trace() >= b.trace() {
        *a
    } else {
        *b
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Rotation3;

    const G: f64 = STANDARD_GRAVITY_MPS2;

    fn span(start_s: f64, acceleration_mps2: f64) -> Span {
        Span {
            start_s,
            end_s: start_s + 2.0,
            acceleration_mps2,
            speed_mps: 6.0,
        }
    }

    /// A sensor mounted with `mount` (bike → sensor), the frame pitched nose-down by `pitch_deg`
    /// and turned by `heading_deg` since the reference, decelerating at `decel_mps2`: the span's
    /// means as the sensor sees them.
    fn seen(
        mount: &Rotation3<f64>,
        pitch_deg: f64,
        heading_deg: f64,
        decel_mps2: f64,
    ) -> LaggedMeans {
        let turn_bf = Vec3::new(0.0, pitch_deg.to_radians(), heading_deg.to_radians());
        let frame = Rotation3::from_scaled_axis(turn_bf);
        // World (road) → bike now: the bike rotated by `frame` since the reference.
        let force_world = Vec3::new(-decel_mps2, 0.0, G);
        LaggedMeans {
            specific_force_mps2: mount * (frame.inverse() * force_world),
            rate_dps: Vec3::zeros(),
            attitude_deg: (mount * turn_bf).map(f64::to_degrees),
            rate_outer_dps2: Matrix3::zeros(),
        }
    }

    /// The angle (deg) between the span's acceleration (specific force minus gravity) and the
    /// sensor's forward axis.
    fn tilt_deg(f: &Vec3, mount: &Rotation3<f64>) -> f64 {
        let gravity_sf = mount * Vec3::new(0.0, 0.0, G);
        let x_sf = mount * Vec3::x();
        (-(f - gravity_sf)).angle(&x_sf).to_degrees()
    }

    #[test]
    fn a_fork_dip_since_the_steady_span_is_turned_back_out_of_a_braking_span() {
        let mount = Rotation3::from_euler_angles(0.4, -0.7, 2.1);
        let gravity_sf = mount * Vec3::new(0.0, 0.0, G);
        let up = gravity_sf.normalize();
        let mut reference = PitchReference::default();
        let steady = seen(&mount, 0.0, 0.0, 0.0);
        reference.correct(&span(0.0, 0.05), &steady, &gravity_sf, &up);
        // Braking at 1.5 m/s², the fork dipped by 1.2°: the measured acceleration points 1.2° off
        // the forward axis (the deceleration seen from the pitched frame); turned back, it is
        // along it to second order (gravity's g·θ²/2 off the vertical: 0.07° here).
        let braking = seen(&mount, 1.2, 0.0, 1.5);
        let raw = tilt_deg(&braking.specific_force_mps2, &mount);
        let corrected = reference.correct(&span(2.0, -1.5), &braking, &gravity_sf, &up);
        assert!(raw > 1.0, "raw tilt {raw:.3}°");
        assert!(
            tilt_deg(&corrected, &mount) < 0.1,
            "{:.3}°",
            tilt_deg(&corrected, &mount)
        );
        // The braking span is not steady: a later span still refers to the first one.
        let later = seen(&mount, 1.0, 0.0, 1.0);
        let corrected = reference.correct(&span(4.0, -1.0), &later, &gravity_sf, &up);
        assert!(tilt_deg(&later.specific_force_mps2, &mount) > 0.9);
        assert!(tilt_deg(&corrected, &mount) < 0.1);
    }

    #[test]
    fn no_pitch_is_turned_back_in_a_turn_or_long_after_the_reference() {
        let mount = Rotation3::from_euler_angles(-0.2, 0.3, -1.0);
        let gravity_sf = mount * Vec3::new(0.0, 0.0, G);
        let up = gravity_sf.normalize();
        let mut reference = PitchReference::default();
        // No steady span yet: as measured.
        let braking = seen(&mount, 1.2, 0.0, 1.5);
        let f = reference.correct(&span(0.0, -1.5), &braking, &gravity_sf, &up);
        assert_eq!(f, braking.specific_force_mps2);
        reference.correct(
            &span(2.0, 0.1),
            &seen(&mount, 0.0, 0.0, 0.0),
            &gravity_sf,
            &up,
        );
        // Turned by 5° since the reference: summed body rates are no attitude there.
        let turning = seen(&mount, 1.2, 5.0, 1.5);
        let f = reference.correct(&span(4.0, -1.5), &turning, &gravity_sf, &up);
        assert_eq!(f, turning.specific_force_mps2);
        // The reference ended at 4 s; a span starting beyond 4 + REFERENCE_MAX_AGE_S: as measured.
        let f = reference.correct(
            &span(4.0 + REFERENCE_MAX_AGE_S + 0.5, -1.5),
            &braking,
            &gravity_sf,
            &up,
        );
        assert_eq!(f, braking.specific_force_mps2);
    }

    /// Pedalling steers the bike to and fro (a yaw rate at the cadence whose mean over a span is
    /// 0), and each swing leans the specific force along bike z a little above g; braking spans,
    /// without pedalling, have none of it. A turn regressor from the span's mean rate sees nothing
    /// and leaves that excess, which follows the sign of `u`, to tilt the fitted axis about y
    /// (0.6° here); from the mean square rate it explains the excess.
    #[test]
    fn the_steering_swing_of_pedalling_does_not_tilt_the_fitted_axis() {
        let mount = Rotation3::from_euler_angles(0.3, -1.1, 0.6);
        let gravity_sf = mount * Vec3::new(0.0, 0.0, G);
        let swing_dps = 6.0_f64;
        let swing = Matrix3::from_diagonal(&Vec3::new(0.0, 0.0, swing_dps * swing_dps));
        let mut fit = AccelerationFit::default();
        for k in 0..400 {
            let u = 1.2 * (0.37 * f64::from(k)).sin() - 0.2;
            let pedalling = u > -0.1;
            let s = Span {
                start_s: 2.0 * f64::from(k),
                end_s: 2.0 * f64::from(k) + 2.0,
                acceleration_mps2: u,
                speed_mps: 6.0,
            };
            let rate_sq = if pedalling {
                swing_dps.to_radians().powi(2)
            } else {
                0.0
            };
            let excess = (G * G + 36.0 * rate_sq).sqrt() - G;
            let m = LaggedMeans {
                specific_force_mps2: mount * Vec3::new(u, 0.0, G + excess),
                rate_dps: Vec3::zeros(),
                attitude_deg: Vec3::zeros(),
                rate_outer_dps2: if pedalling {
                    mount.matrix() * swing * mount.matrix().transpose()
                } else {
                    Matrix3::zeros()
                },
            };
            assert!(fit.add(&s, &[m; LAGS_S.len()], &gravity_sf, &[None; LAGS_S.len()]));
        }
        let axis = fit.axis().expect("an axis");
        let tilt = axis.x_sf.angle(&(mount * Vec3::x())).to_degrees();
        assert!(tilt < 0.05, "{tilt:.3}° off");
    }

    /// A hilly ride: the grade (mean 3 %, spread 4 %) moves gravity in the sensor, and the rider
    /// speeds up a little less than the road tilts. The spans' specific force as the sensor sees
    /// it, with the barometric grade of each span (noise variance `noise`, and that much noise
    /// added to the grade itself, by a fixed sequence).
    fn hilly_fit(mount: &Rotation3<f64>, noise: f64, with_grade: bool) -> AccelerationFit {
        let gravity_sf = mount * Vec3::new(0.0, 0.0, G);
        let mut fit = AccelerationFit::default();
        for k in 0..600 {
            let x = f64::from(k);
            let sine = 0.03 + 0.04 * (0.05 * x).sin();
            let u = 0.25 * (0.71 * x).sin() - 0.02 * (0.05 * x).cos();
            let s = Span {
                start_s: 2.0 * x,
                end_s: 2.0 * x + 2.0,
                acceleration_mps2: u,
                speed_mps: 6.0,
            };
            let cosine = (1.0 - sine * sine).sqrt();
            let m = LaggedMeans {
                specific_force_mps2: mount * Vec3::new(u + G * sine, 0.0, G * cosine),
                rate_dps: Vec3::zeros(),
                attitude_deg: Vec3::zeros(),
                rate_outer_dps2: Matrix3::zeros(),
            };
            let measured = sine + noise.sqrt() * (1.9 * x).sin() * std::f64::consts::SQRT_2;
            let grade = with_grade.then_some(StretchGrade {
                sine: measured,
                noise_variance: noise,
            });
            assert!(fit.add(&s, &[m; LAGS_S.len()], &gravity_sf, &[grade; LAGS_S.len()]));
        }
        fit
    }

    /// With the barometric grade as forward force, the climbs count as evidence and gravity's
    /// `cos θ` part is taken out; left in the residuals, the mean grade (1.7°) tilts the axis by
    /// most of itself (1.2° here), and with the noisy grade drawn toward 0 rather than toward the
    /// mean, by 0.16°.
    #[test]
    fn the_grade_counts_as_forward_force_without_tilting_the_axis() {
        let mount = Rotation3::from_euler_angles(0.2, 0.9, -0.4);
        let truth = mount * Vec3::x();
        let tilt = |fit: &AccelerationFit| {
            let axis = fit.axis().expect("an axis");
            axis.x_sf.angle(&truth).to_degrees()
        };
        let exact = hilly_fit(&mount, 0.0, true);
        assert!(tilt(&exact) < 0.01, "{:.3}° off", tilt(&exact));
        let noisy = hilly_fit(&mount, 0.01f64.powi(2), true);
        assert!(tilt(&noisy) < 0.05, "{:.3}° off", tilt(&noisy));
        // Without a barometer the fit is the one on `u` alone, and this ride's still holds.
        let without = hilly_fit(&mount, 0.0, false);
        assert!(tilt(&without) < 0.05, "{:.3}° off", tilt(&without));
    }

    /// The grade follows the road's share of the grades' spread: a flat road's barometric grades
    /// are noise alone and give their mean; a hilly road's count nearly whole.
    #[test]
    fn the_grade_is_drawn_to_the_mean_by_the_noise_share_of_its_spread() {
        let noise = StretchGrade {
            sine: 0.0,
            noise_variance: 0.02f64.powi(2),
        };
        let (mut flat, mut hilly) = (GradeShare::default(), GradeShare::default());
        let (mut last_flat, mut last_hilly, mut measured, mut sum) = (0.0, 0.0, 0.0, 0.0);
        for k in 0..401 {
            let wobble = if k % 2 == 0 { 0.02 } else { -0.02 };
            let x = f64::from(k);
            measured = 0.01 + 0.06 * (0.05 * x).sin() + wobble;
            sum += measured;
            last_flat = flat.estimate(&StretchGrade {
                sine: 0.01 + wobble,
                ..noise
            });
            last_hilly = hilly.estimate(&StretchGrade {
                sine: measured,
                ..noise
            });
        }
        assert!((last_flat - 0.01).abs() < 0.001, "{last_flat}");
        // The road's spread 0.06²/2, the noise 0.02²: w ≈ 0.0018 / (0.0018 + 0.0004) ≈ 0.82.
        let mean = sum / 401.0;
        let w = (last_hilly - mean) / (measured - mean);
        assert!(w > 0.75 && w < 0.88, "{w}");
    }
}
