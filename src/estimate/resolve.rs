//! From the evidence to the solution: the rotation (paper §3.3 and the robust method), its 95 %
//! bounds, the biases and the status. Pure functions of the evidence and the settings; the
//! estimator calls [`resolve`] after every accepted event.

use nalgebra::{Matrix2, Matrix3, Rotation3, Vector2};

use super::acceleration::{larger, FittedAxis};
use super::bias::sensor_axes_known;
use super::blocks::{jackknife_variance, MIN_BLOCKS};
use super::bound::{
    along, forward_covariance, lateral_variance, norm_quantile_95, student_factor, CHI2_1_95, Z_95,
};
use super::evidence::Evidence;
use super::remount::braking_split;
use super::solve::{
    forward_axis, lateral_axis_from_sway, lateral_axis_paper, rotation_2d, rotation_3d,
    tangent_basis, SwayPlane,
};
use super::status::Status;
use super::{Method, ModeChoice, Settings};
use crate::frame::Vec3;
use crate::STANDARD_GRAVITY_MPS2;

/// Beyond this angle the fit and the braking consensus cannot both hold for one mounting: a lag,
/// a dip or a lever arm moves either by a few degrees, not tens. The sensor moved (a remount
/// about the vertical, which gravity does not show, with too few brakings on one side to split
/// them) or the mount is not rigid; the evidence restarts. A second conflict in one ride is a
/// mount that is not rigid ([`CONFLICTS_FOR_NOT_RIGID`]).
const FIT_CONFLICT_DEG: f64 = 20.0;

/// Conflicts of the fit with the brakings in one ride that make the mount not rigid. A remount
/// explains one, after which a rigid mount's fit and brakings agree again; on the accuracy
/// benchmark (`cargo run --release --example accuracy`, 2026-12-24) one rigid ride of 1,248 had a
/// second (`motor_2d`/`white_vibration`/4001, 25° apart), and 61 of the 104 loose mounts had two
/// or more.
pub(crate) const CONFLICTS_FOR_NOT_RIGID: u32 = 2;

/// What the last solve found (cached so that snapshots and `correct` are cheap).
#[derive(Debug, Clone, Default)]
pub(crate) struct Solution {
    pub rotation: Option<Rotation3<f64>>,
    pub is_2d: bool,
    pub angle_2d_deg: Option<f64>,
    pub uncertainty_deg: Option<f64>,
    /// 95 % bounds about bike x, y, z, deg.
    pub bound_axes_deg: Option<[f64; 3]>,
    /// 95 % geodesic bound, deg.
    pub bound_deg: Option<f64>,
    /// 95 % accelerometer-bias bounds per sensor axis, m/s².
    pub acc_bias_bound_sf: Option<[f64; 3]>,
    pub not_rigid: Option<String>,
    pub mode_note: Option<String>,
    pub acc_bias_sf: Vec3,
    pub acc_bias_known_bf: [bool; 3],
    pub status: Status,
}

/// What the estimator knows besides the evidence.
pub(crate) struct Context<'a> {
    pub settings: &'a Settings,
    /// Long-run mean accelerometer, sensor frame (≈ +g up).
    pub gravity_sf: Vec3,
    pub pressure_seen: bool,
    /// The mean IMU sample rate is high enough for the method.
    pub rate_ok: bool,
    /// The status was `calibrated` after the last solve (hysteresis).
    pub was_calibrated: bool,
}

/// The outcome of a solve.
pub(crate) enum Resolved {
    Solution(Box<Solution>),
    /// The brakings from this index on point elsewhere than those before: restart with them.
    Remounted {
        keep_from: usize,
    },
    /// The speed changes' fit and the brakings give forward axes this far apart (deg): restart
    /// with nothing.
    Conflict {
        angle_deg: f64,
    },
}

/// The forward axis with its covariance (sensor frame, rad²).
struct Forward {
    x: Vec3,
    covariance: Matrix3<f64>,
    /// Independent events behind it (degrees of freedom + 1).
    brakings: usize,
}

/// Recomputes everything from the evidence.
pub(crate) fn resolve(ev: &mut Evidence, ctx: &Context) -> Resolved {
    let s = ctx.settings;
    update_consensus(ev, s);
    // The fit over every speed change (robust method), once per resolve: its jackknife is the
    // costliest step here.
    let fit = match s.method {
        Method::Robust => ev.acceleration.axis(),
        Method::Paper => None,
    };
    if ev.conflicts_again.is_none() {
        if let Some(angle_deg) = fit_conflict_deg(ev, fit.as_ref()) {
            return Resolved::Conflict { angle_deg };
        }
    }
    let mut sol = Solution::default();
    if let Some(problem) = braking_rigidity(ev, s, fit.is_some()) {
        match problem {
            Rigidity::Split(k) => return Resolved::Remounted { keep_from: k },
            Rigidity::NotRigid(reason) => sol.not_rigid = Some(reason),
        }
    }
    if ev.accepted_brakings >= s.orientation_min_braking_events as usize {
        if let Some(fwd) = forward(ev, s, fit) {
            let fwd = match s.method {
                Method::Robust => sway_yaw(ev, fwd),
                Method::Paper => fwd,
            };
            orientation(ev, ctx, &fwd, &mut sol);
        }
    }
    if sol.not_rigid.is_none() {
        sol.not_rigid = ev
            .handlebar
            .lateral_wander
            .clone()
            .or_else(|| ev.conflicts_again.clone());
    }
    if sol.not_rigid.is_some() {
        // Never a guess on a mount that is not rigid.
        sol.rotation = None;
        sol.angle_2d_deg = None;
        sol.uncertainty_deg = None;
        sol.bound_axes_deg = None;
        sol.bound_deg = None;
    }
    biases(ev, ctx, &mut sol);
    sol.status = status(ev, ctx, &sol);
    Resolved::Solution(Box::new(sol))
}

/// The braking consensus changes only with a new braking, a remount or a new speedometer lag
/// (robust method: every braking is then taken at the new lag).
fn update_consensus(ev: &mut Evidence, s: &Settings) {
    if s.method == Method::Robust {
        let lag = ev.acceleration.lag_index();
        ev.follow_lag(lag);
    }
    if !ev.forward_dirty {
        return;
    }
    let robust = s.method == Method::Robust;
    ev.forward = forward_axis(&ev.brakings, robust, s.braking_outlier_cone_deg);
    ev.forward_dirty = false;
    ev.accepted_brakings = ev
        .forward
        .as_ref()
        .map(|f| f.outlier.iter().filter(|o| !**o).count())
        .unwrap_or(0);
}

/// The angle between the fit's and the brakings' forward axes when it is beyond
/// [`FIT_CONFLICT_DEG`].
fn fit_conflict_deg(ev: &Evidence, fit: Option<&FittedAxis>) -> Option<f64> {
    let consensus = ev.forward.as_ref()?;
    let angle = fit?.x_sf.angle(&consensus.x_sf).to_degrees();
    (angle > FIT_CONFLICT_DEG).then_some(angle)
}

enum Rigidity {
    Split(usize),
    NotRigid(String),
}

/// What scattered brakings say of the mount: a remount when they split into two groups, else (only
/// without the fit, `fit_present` false) a mount that is not rigid; `None` when they agree.
fn braking_rigidity(ev: &Evidence, s: &Settings, fit_present: bool) -> Option<Rigidity> {
    let f = ev.forward.as_ref()?;
    let total = ev.brakings.len();
    let outliers = total - ev.accepted_brakings;
    let judged = total >= s.rigid_min_braking_events as usize;
    let scattered = f.spread_deg > s.rigid_max_braking_spread_deg
        || outliers as f64 > s.rigid_max_outlier_fraction * total as f64;
    if !(judged && scattered) {
        return None;
    }
    match braking_split(&ev.brakings, s.braking_outlier_cone_deg) {
        Some(k) => Some(Rigidity::Split(k)),
        // With the fit over every speed change, brakings that scatter without splitting are the
        // road's vibration in their short windows, not a loose mount: the fit is the answer and
        // their disagreement widens its bound, while a mount that moves shows in the lateral
        // wander and in the fit's conflicts with the brakings. On the accuracy benchmark
        // (`cargo run --release --example accuracy`, 2026-12-24) this verdict called 27 rigid
        // rides not rigid (white vibration, rough roads, a rack), and without it all 104 loose
        // mounts are still `not_calibratable`.
        None if fit_present => None,
        None => Some(Rigidity::NotRigid(format!(
            "mount not rigid: braking directions disagree by {:.0}°",
            f.spread_deg
        ))),
    }
}

/// The forward axis from the brakings; with the robust method replaced by the fit over every
/// speed change (`fit`) when there is one, then combined with the constant-speed slopes' axis,
/// inverse-covariance weighted. The fit's covariance is widened by its disagreement with the
/// brakings beyond their own 95 % bound ([`unexplained_disagreement`]); that widening weights
/// nothing, it only bounds.
fn forward(ev: &Evidence, s: &Settings, fit: Option<FittedAxis>) -> Option<Forward> {
    let f = ev.forward.as_ref()?;
    let (covariance, brakings) = forward_covariance(&ev.brakings, &f.outlier, &f.x_sf);
    let mut out = Forward {
        x: f.x_sf,
        covariance,
        brakings,
    };
    if s.method != Method::Robust {
        return Some(out);
    }
    // The fit over every speed change holds the brakings too, and far more: it replaces the
    // braking consensus at any angle short of a conflict (where the two differed by 2–20°, the
    // fit was the closer to the truth in every ride measured), and the consensus still guards
    // rigidity and bounds the fit through their disagreement.
    // The outlier cone cut the tails of the brakings' scatter: widen it back, for the consensus
    // as the answer and as the judge of the fit.
    out.covariance *= f.widening;
    let mut disagreement = Matrix3::zeros();
    if let Some(fit) = fit {
        // Judged for the spans as measured too: the pitch correction must not talk a
        // disagreement away.
        disagreement = larger(
            &unexplained_disagreement(&fit.x_sf, &out),
            &unexplained_disagreement(&fit.measured_x_sf, &out),
        );
        out.x = fit.x_sf;
        out.covariance = fit.covariance;
        out.brakings = fit.blocks;
    }
    combine_slopes(ev, s, &mut out);
    let project = Matrix3::identity() - out.x * out.x.transpose();
    out.covariance += project * disagreement * project;
    Some(out)
}

/// The forward axis turned about the vertical toward the sway's own lateral axis. The sway's
/// rotations (roll and steer-yaw) lie in the bike's x–z plane, so its quietest direction — taken
/// free, not ⊥ the forward axis — is bike y, and the forward axis must be ⊥ it: one scalar
/// measurement of the forward axis's yaw, `x·y_sway = 0`, with the variance of the sway normal's
/// component along x (delete-one-block jackknife of the sway matrix). Where the two agree within
/// their noise (95 %), the forward axis's yaw moves by the measurement's inverse-variance share.
fn sway_yaw(ev: &Evidence, fwd: Forward) -> Forward {
    let Some((y, noise)) = free_sway_normal(ev, &fwd.x) else {
        return fwd;
    };
    let x = fwd.x;
    // The yaw direction: the sway normal's part ⊥ the forward axis.
    let Some(u) = (y - x * x.dot(&y)).try_normalize(1e-9) else {
        return fwd;
    };
    let residual = -x.dot(&y) / u.dot(&y);
    let prior = along(&fwd.covariance, &u);
    // Two measurements that disagree beyond their noise (95 %): one of them carries an error its
    // scatter does not show (a sway off the bike's x–z plane, a forward axis pushed sideways by
    // every speed change), and which one cannot be told here. The measurement's variance then
    // grows until the disagreement is at the 95 % edge, so the move shrinks as `1/residual`
    // and stays continuous in it (a hard cut made the live replays and the file's estimate
    // differ by 0.6°, one on each side of it).
    let predicted = (prior + noise).max(residual * residual / CHI2_1_95);
    // Only the yaw moves and only its variance changes: the forward axis's covariance between
    // yaw and pitch (the fit's jackknife over a dozen blocks) is too rough to carry a yaw
    // correction into the pitch.
    let w = prior / predicted;
    let x_new = (x + u * (w * residual)).normalize();
    // Which one errs cannot be told either, so the yaw's variance grows with the disagreement:
    // by the Particle Data Group's scale factor S² = χ²/(N − 1) (here N = 2) where the two
    // differ by more than their 1σ, but to no more than the variance of the two readings taken
    // as a mixture, the sway right with probability `w` (`w(1 − w)·residual²` on top). The
    // scale alone grows without end: on sways 10–50° off the bike's x–z plane it made bounds of
    // 50–220° on rides 0.3–1° off; the mixture's widening stays below 2.2 times.
    let scale = (residual * residual / (prior + noise)).max(1.0);
    let merged = prior * (1.0 - w);
    let mixture = merged + w * (1.0 - w) * residual * residual;
    let kept = (merged * scale).min(mixture) / prior;
    let shrink = Matrix3::identity() - u * u.transpose() * (1.0 - kept.sqrt());
    let covariance = shrink * fwd.covariance * shrink;
    let project = Matrix3::identity() - x_new * x_new.transpose();
    Forward {
        x: x_new,
        covariance: project * covariance * project,
        brakings: fwd.brakings,
    }
}

/// The sway matrix's quietest direction, not held ⊥ the forward axis `x`, and the variance of its
/// component along `x` (delete-one-block jackknife); `None` with too few blocks or a degenerate
/// matrix.
fn free_sway_normal(ev: &Evidence, x: &Vec3) -> Option<(Vec3, f64)> {
    if ev.sway_blocks.len() < MIN_BLOCKS {
        return None;
    }
    let e = ev.sway_matrix.symmetric_eigen();
    let i = e.eigenvalues.imin();
    let y = e.eigenvectors.column(i).into_owned().try_normalize(1e-12)?;
    // Each block left out moves the normal by first-order perturbation, `Σ_j v_j (v_jᵀ B y) /
    // (λ_j − λ_min)` over the other eigenvectors: three dot products a block instead of one
    // eigen-decomposition a block (which made the bench's hour 30 % slower).
    let others = [(i + 1) % 3, (i + 2) % 3].map(|j| {
        let gap = e.eigenvalues[j] - e.eigenvalues[i];
        (e.eigenvectors.column(j).into_owned(), gap)
    });
    if others.iter().any(|(_, gap)| *gap <= 0.0) {
        return None;
    }
    let along_x = ev.sway_blocks.leave_one_out(&ev.sway_matrix).map(|rest| {
        let by = (ev.sway_matrix - rest) * y;
        let moved: f64 = others
            .iter()
            .map(|(v, gap)| v.dot(x) * v.dot(&by) / gap)
            .sum();
        y.dot(x) + moved
    });
    let (noise, blocks) = jackknife_variance(along_x)?;
    (blocks >= MIN_BLOCKS && noise > 0.0).then_some((y, noise))
}

/// Combines `out` with the constant-speed slopes' axis when there is one and it agrees.
fn combine_slopes(ev: &Evidence, s: &Settings, out: &mut Forward) {
    if !s.slope_forward_axis {
        return;
    }
    let Some((x_slope, u_slope_deg)) = ev
        .bias
        .forward_axis_from_slopes(s.calibrated_min_constant_speed_events)
    else {
        return;
    };
    let u_braking_deg = along_max_deg(&out.covariance, &out.x);
    let agree =
        x_slope.angle(&out.x).to_degrees() <= 3.0 * u_braking_deg.hypot(u_slope_deg).max(1.0);
    if agree {
        combine(out, x_slope, u_slope_deg.max(0.05).to_radians());
    }
}

/// The part of the fit's disagreement with the braking consensus `consensus` that the brakings'
/// own 95 % bound (Student-t for their number) does not explain, as a covariance along the
/// disagreement (tangent plane of `x_fit`, rad²). The fit holds the brakings and far more, so
/// while both measure one axis their difference stays within the brakings' scatter; what is
/// beyond is an error the fit's spans share (grade changes within speed changes, a frame pitching
/// with them, a lever arm) that the fit's own scatter cannot show, while each braking's pitch is
/// corrected.
fn unexplained_disagreement(x_fit: &Vec3, consensus: &Forward) -> Matrix3<f64> {
    let d = consensus.x - x_fit * x_fit.dot(&consensus.x);
    let Some(u) = d.try_normalize(1e-12) else {
        return Matrix3::zeros();
    };
    let t = Z_95 * student_factor(consensus.brakings.saturating_sub(1));
    let excess = d.norm_squared() - t * t * along(&consensus.covariance, &u);
    u * u.transpose() * excess.max(0.0)
}

/// Inverse-covariance combination, in the tangent plane of the braking axis, with a second
/// estimate of isotropic 1σ `sigma_rad`.
fn combine(out: &mut Forward, x_other: Vec3, sigma_rad: f64) {
    let x = out.x;
    let (u, v) = tangent_basis(&x);
    let c = &out.covariance;
    let floor = 0.05_f64.to_radians().powi(2);
    let cb = Matrix2::new(
        along(c, &u) + floor,
        u.dot(&(c * v)),
        v.dot(&(c * u)),
        along(c, &v) + floor,
    );
    let Some(cb_inv) = cb.try_inverse() else {
        return;
    };
    let cs_inv = Matrix2::identity() / (sigma_rad * sigma_rad);
    let Some(combined) = (cb_inv + cs_inv).try_inverse() else {
        return;
    };
    let d = Vector2::new(u.dot(&x_other), v.dot(&x_other));
    let shift = combined * (cs_inv * d);
    out.x = (x + u * shift[0] + v * shift[1]).normalize();
    let basis = nalgebra::Matrix3x2::from_columns(&[u, v]);
    out.covariance = basis * combined * basis.transpose();
}

/// The larger 1σ of a forward-axis covariance across the tangent plane, deg.
fn along_max_deg(c: &Matrix3<f64>, x: &Vec3) -> f64 {
    let (u, v) = tangent_basis(x);
    along(c, &u).max(along(c, &v)).sqrt().to_degrees()
}

/// The rotation (3D or 2D) and its bounds from the forward axis and the sway.
fn orientation(ev: &Evidence, ctx: &Context, fwd: &Forward, sol: &mut Solution) {
    let s = ctx.settings;
    let x = fwd.x;
    let enough_sway = ev.sway_windows >= u64::from(s.orientation_min_sway_windows);
    let lateral = if !enough_sway {
        None
    } else if s.method == Method::Robust {
        lateral_axis_from_sway(&x, &ev.sway_matrix, ev.sway_windows, &ctx.gravity_sf)
    } else {
        lateral_axis_paper(&x, &ev.paper_sway_sum).map(|y| (y, paper_lateral_spread(ev)))
    };
    let three_d = lateral
        .map(|(y, u)| (rotation_3d(&x, &y, &ctx.gravity_sf), u))
        .filter(|(r, _)| r.matrix().iter().all(|v| v.is_finite()));
    let use_2d = match s.mode {
        ModeChoice::TwoD => true,
        ModeChoice::ThreeD => false,
        ModeChoice::Auto => three_d.is_some_and(|(r, _)| {
            let y = r.matrix().row(1).transpose();
            let tol = s.mode_2d_tolerance_deg.to_radians();
            y.dot(&Vec3::y()) >= tol.cos() && x.y.abs() <= tol.sin()
        }),
    };
    let x_u = along_max_deg(&fwd.covariance, &x);
    if use_2d {
        let Some((r, theta)) = rotation_2d(&x) else {
            return;
        };
        let z = r.matrix().row(2).transpose();
        if z.dot(&ctx.gravity_sf) < 0.0 {
            sol.mode_note =
                Some("2D mode but gravity says sensor y points to the bike's right: use 3D".into());
        }
        sol.rotation = Some(r);
        sol.is_2d = true;
        sol.angle_2d_deg = Some(theta);
        sol.uncertainty_deg = Some(x_u);
        // 2D chosen by the user: sensor y is bike y by assumption; chosen by the data: the 3D
        // solution's roll and yaw scatter say how sure that is.
        let assume = s.mode == ModeChoice::TwoD;
        let roll = (!assume)
            .then(|| three_d.map(|(r3, _)| roll_sigma(ev, ctx, &r3)))
            .flatten();
        let roll = Roll {
            sway_rad: roll.unwrap_or(0.0),
            from_forward_rad2: 0.0,
        };
        bounds(sol, ev, ctx, fwd, &r, roll, assume);
    } else if let Some((r, u)) = three_d {
        sol.rotation = Some(r);
        sol.uncertainty_deg = Some(x_u.hypot(u));
        let roll = if s.method == Method::Robust {
            Roll {
                sway_rad: roll_sigma(ev, ctx, &r),
                from_forward_rad2: roll_from_forward(ev, ctx, fwd, &r),
            }
        } else {
            Roll {
                sway_rad: u.to_radians(),
                from_forward_rad2: 0.0,
            }
        };
        bounds(sol, ev, ctx, fwd, &r, roll, false);
    }
}

/// What the roll about bike x is uncertain by.
struct Roll {
    /// 1σ from the sway windows, rad.
    sway_rad: f64,
    /// Variance the forward axis's own uncertainty adds, rad² ([`roll_from_forward`]).
    from_forward_rad2: f64,
}

/// Variance (rad²) the forward axis's uncertainty adds to the roll about bike x. The lateral axis
/// is the sway's quietest direction ⊥ x, so where roll and steer-yaw move together (the sway
/// matrix's x–z term), a forward axis turned by δ turns the lateral axis about x by k·δ. The
/// gradient of the roll with the forward axis is taken from the sway matrix by finite
/// differences, and the forward axis's covariance carried through it: `gᵀ C g`.
fn roll_from_forward(ev: &Evidence, ctx: &Context, fwd: &Forward, r: &Rotation3<f64>) -> f64 {
    const STEP_RAD: f64 = 1e-4;
    let m = r.matrix();
    let (x, y, z) = (
        m.row(0).transpose(),
        m.row(1).transpose(),
        m.row(2).transpose(),
    );
    let roll_with = |x_moved: Vec3| {
        let (y_moved, _) =
            lateral_axis_from_sway(&x_moved, &ev.sway_matrix, ev.sway_windows, &ctx.gravity_sf)?;
        let y_moved = if y_moved.dot(&y) < 0.0 {
            -y_moved
        } else {
            y_moved
        };
        Some(y_moved.dot(&z).atan2(y_moved.dot(&y)))
    };
    let slopes = roll_with(x).and_then(|base| {
        let along_y = roll_with((x + y * STEP_RAD).normalize())?;
        let along_z = roll_with((x + z * STEP_RAD).normalize())?;
        Some(((along_y - base) / STEP_RAD, (along_z - base) / STEP_RAD))
    });
    let Some((dy, dz)) = slopes.filter(|(a, b)| a.is_finite() && b.is_finite()) else {
        return 0.0;
    };
    let g = y * dy + z * dz;
    along(&fwd.covariance, &g)
}

fn paper_lateral_spread(ev: &Evidence) -> f64 {
    let n = ev.sway_windows as f64;
    let resultant = (ev.paper_sway_sum.norm() / n).min(1.0);
    let spread = (2.0 * (1.0 - resultant)).sqrt().asin().to_degrees();
    spread / n.sqrt()
}

/// 1σ of the roll about bike x, rad: from the sway windows' scatter, or from the delete-one-block
/// jackknife of the lateral axis when that is larger (windows close in time share errors).
fn roll_sigma(ev: &Evidence, ctx: &Context, r: &Rotation3<f64>) -> f64 {
    let m = r.matrix();
    let (x, y) = (m.row(0).transpose(), m.row(1).transpose());
    let Some(independent) =
        lateral_variance(&x, &y, &ev.sway_matrix, &ev.sway_fourth, ev.sway_windows)
    else {
        return std::f64::consts::FRAC_PI_4;
    };
    independent.max(roll_jackknife(ev, ctx, &x, &y)).sqrt()
}

/// Jackknife variance (rad²) of the lateral axis's angle about `x`, over blocks of sway windows.
fn roll_jackknife(ev: &Evidence, ctx: &Context, x: &Vec3, y: &Vec3) -> f64 {
    if ev.sway_blocks.len() < MIN_BLOCKS {
        return 0.0;
    }
    let plane = SwayPlane::new(x, &ctx.gravity_sf);
    let y = plane.coordinates(y);
    let angles = ev
        .sway_blocks
        .leave_one_out(&ev.sway_matrix)
        .filter_map(|rest| {
            let (yb, _) = plane.lateral(&plane.project(&rest))?;
            let yb = if yb.dot(&y) < 0.0 { -yb } else { yb };
            // About x: the plane's basis (u, v) completes x to a right-handed frame.
            Some((y.x * yb.y - y.y * yb.x).atan2(y.dot(&yb)))
        });
    match jackknife_variance(angles) {
        Some((variance, n)) if n >= MIN_BLOCKS => variance,
        _ => 0.0,
    }
}

/// The 95 % bounds about bike x, y, z and the geodesic one.
fn bounds(
    sol: &mut Solution,
    ev: &Evidence,
    ctx: &Context,
    fwd: &Forward,
    r: &Rotation3<f64>,
    roll: Roll,
    assume_2d: bool,
) {
    let m = r.matrix();
    let (y, z) = (m.row(1).transpose(), m.row(2).transpose());
    let floor = ctx.settings.orientation_bound_floor_deg;
    let braking_dof = fwd.brakings.saturating_sub(1);
    // The jackknife's blocks are the independent units once there are enough of them.
    let sway_units = match ev.sway_blocks.len() {
        b if b >= MIN_BLOCKS => b,
        _ => ev.sway_windows as usize,
    };
    let sway_dof = sway_units.saturating_sub(1);
    let axis = |variance_rad2: f64, dof: usize, skip: bool| {
        if skip {
            0.0
        } else {
            variance_rad2.sqrt().to_degrees().hypot(floor) * student_factor(dof)
        }
    };
    // The forward axis's share of the roll: its own units (brakings or the fit's blocks).
    let roll_from_forward =
        roll.from_forward_rad2.sqrt().to_degrees() * student_factor(braking_dof);
    let sigma = [
        axis(roll.sway_rad * roll.sway_rad, sway_dof, assume_2d).hypot(roll_from_forward),
        axis(along(&fwd.covariance, &z), braking_dof, false),
        axis(along(&fwd.covariance, &y), braking_dof, assume_2d),
    ];
    sol.bound_axes_deg = Some(sigma.map(|s| s * Z_95));
    sol.bound_deg = Some(norm_quantile_95(sigma));
}

/// The accelerometer biases with the current rotation, and their 95 % bounds.
fn biases(ev: &Evidence, ctx: &Context, sol: &mut Solution) {
    let s = ctx.settings;
    let Some(r) = sol.rotation else {
        return;
    };
    let (b, mut known) = if s.method == Method::Robust {
        ev.bias.robust(&r, s.bias_min_constant_speed_events)
    } else {
        ev.bias.paper(s.bias_min_constant_speed_events)
    };
    if !ctx.pressure_seen {
        known[0] = false;
        known[2] = false;
    }
    sol.acc_bias_sf = b;
    sol.acc_bias_known_bf = known;
    let (Some(scatter), Some(axes)) = (ev.bias.robust_scatter_sigma(&r), sol.bound_axes_deg) else {
        return;
    };
    if !known.iter().all(|k| *k) {
        return;
    }
    // A rotation error ω (bike frame) moves the bias by ≈ ω × g: bike x by g·ω_y, y by g·ω_x.
    let g = STANDARD_GRAVITY_MPS2;
    let rot = axes.map(|a| (a / Z_95).to_radians() * g);
    let dof = ev.bias.constant_speed_events().saturating_sub(1);
    let t = student_factor(dof);
    let sigma_bf = Vec3::new(
        (scatter.x * t).hypot(rot[1]),
        (scatter.y * t).hypot(rot[0]),
        scatter.z * t,
    );
    // Per sensor axis: Σ_sf = Rᵀ diag(σ²) R.
    let rm = r.matrix();
    let bound = std::array::from_fn(|i| {
        (0..3)
            .map(|j| (rm[(j, i)] * sigma_bf[j]).powi(2))
            .sum::<f64>()
            .sqrt()
            * Z_95
    });
    sol.acc_bias_bound_sf = Some(bound);
}

/// `calibrated` needs every count, both bounds, and no contradiction; once calibrated, the bounds
/// may grow to `calibrated_release_factor` times their limits before the status drops.
fn status(ev: &Evidence, ctx: &Context, sol: &Solution) -> Status {
    let s = ctx.settings;
    if sol.not_rigid.is_some() {
        return Status::NotCalibratable;
    }
    if sol.rotation.is_none() {
        return Status::Uncalibrated;
    }
    let slack = if ctx.was_calibrated {
        s.calibrated_release_factor
    } else {
        1.0
    };
    let three_d_ok = sol.is_2d || ev.sway_windows >= u64::from(s.calibrated_min_sway_windows);
    let bound_ok = sol
        .bound_deg
        .is_some_and(|b| b <= s.calibrated_max_orientation_bound_95_deg * slack);
    let bias_ok = sol.acc_bias_bound_sf.is_some_and(|b| {
        b.iter().fold(0.0_f64, |m, v| m.max(*v))
            <= s.calibrated_max_acc_bias_bound_95_g * STANDARD_GRAVITY_MPS2 * slack
    });
    let calibrated = ctx.rate_ok
        && ev.accepted_brakings >= s.calibrated_min_braking_events as usize
        && three_d_ok
        && sol
            .uncertainty_deg
            .is_some_and(|u| u <= s.calibrated_max_orientation_uncertainty_deg)
        && bound_ok
        && bias_ok
        && sol.acc_bias_known_bf.iter().all(|k| *k)
        && ev.bias.cs_count >= s.calibrated_min_constant_speed_events
        && sol.mode_note.is_none();
    if calibrated {
        Status::Calibrated
    } else {
        Status::OrientationFound
    }
}

/// Which sensor axes' accelerometer bias is known for a solution.
pub(crate) fn acc_bias_known_sf(sol: &Solution) -> [bool; 3] {
    match &sol.rotation {
        Some(r) => sensor_axes_known(r, sol.acc_bias_known_bf),
        None => [false; 3],
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::estimate::evidence::SwayAmplitude;

    /// A consensus of `brakings` along x with an isotropic 1σ of `sigma_deg`.
    fn consensus(sigma_deg: f64, brakings: usize) -> Forward {
        let x = Vec3::x();
        let project = Matrix3::identity() - x * x.transpose();
        Forward {
            x,
            covariance: project * sigma_deg.to_radians().powi(2),
            brakings,
        }
    }

    /// The fit `deg` away from x, tilted about y.
    fn fit_tilted(deg: f64) -> Vec3 {
        let a = deg.to_radians();
        Vec3::new(a.cos(), 0.0, a.sin())
    }

    /// Sway windows over `minutes` minutes whose rotations lie in the plane ⊥ `y` (roll about
    /// `x`, steer-yaw about `y × x`), each window's plane tilted about `x` and the steer axis by
    /// a fixed sequence of `scatter_deg` (so the blocks scatter and the jackknife sees it).
    fn sway_evidence(x: &Vec3, y: &Vec3, minutes: usize, scatter_deg: f64) -> Evidence {
        let mut ev = Evidence::default();
        let steer = y.cross(x);
        for k in 0..minutes * 20 {
            let a = scatter_deg.to_radians() * (0.7 * k as f64).sin();
            let b = scatter_deg.to_radians() * (1.3 * k as f64).cos();
            let roll = x + y * a;
            let yaw = steer + y * b;
            let amplitude = SwayAmplitude {
                re: roll * 10.0 + yaw * 2.0,
                im: yaw * 4.0,
            };
            ev.add_sway(amplitude, 3.0 * k as f64, 3.0);
        }
        ev
    }

    /// A forward axis `off_deg` off about bike z with an isotropic 1σ of `sigma_deg` across it,
    /// and 15 minutes of sway that knows bike y to about 0.1°.
    fn yawed_forward(off_deg: f64, sigma_deg: f64) -> (Evidence, Forward) {
        let ev = sway_evidence(&Vec3::x(), &Vec3::y(), 15, 0.3);
        let mut fwd = consensus(sigma_deg, 10);
        let off = off_deg.to_radians();
        fwd.x = Vec3::new(off.cos(), off.sin(), 0.0);
        let project = Matrix3::identity() - fwd.x * fwd.x.transpose();
        fwd.covariance = project * sigma_deg.to_radians().powi(2) * project;
        (ev, fwd)
    }

    /// A forward axis 1° off about bike z, with a 1σ of 0.6° across, against a sway that knows
    /// bike y to about 0.1°: the yaw moves most of the way to the sway's, and its variance
    /// shrinks to about the sway's; the pitch (about y) stays.
    #[test]
    fn the_sway_plane_turns_the_forward_axis_about_the_vertical() {
        let y = Vec3::y();
        let (ev, fwd) = yawed_forward(1.0, 0.6);
        let prior = 0.6_f64.to_radians().powi(2);
        let before_z = along(&fwd.covariance, &Vec3::z());
        let out = sway_yaw(&ev, fwd);
        let yaw_deg = out.x.y.atan2(out.x.x).to_degrees();
        assert!(yaw_deg.abs() < 0.15, "{yaw_deg:.3}° left about z");
        let after = along(&out.covariance, &y);
        assert!(after < 0.1 * prior, "1σ {:.3}°", after.sqrt().to_degrees());
        assert!((along(&out.covariance, &Vec3::z()) - before_z).abs() < 1e-3 * before_z);
    }

    /// The same forward axis 3° off, sure of itself (0.1°): the two disagree far beyond their
    /// noise, and the forward axis moves by `χ²·prior/residual` only (0.013°), where the plain
    /// update would have moved it half way.
    #[test]
    fn a_sway_plane_that_disagrees_beyond_its_noise_hardly_moves_the_forward_axis() {
        let (ev, fwd) = yawed_forward(3.0, 0.1);
        let x = fwd.x;
        let out = sway_yaw(&ev, fwd);
        let moved_deg = out.x.angle(&x).to_degrees();
        assert!(
            moved_deg > 0.005 && moved_deg < 0.03,
            "moved {moved_deg:.4}°"
        );
    }

    /// The 95 % bound of the forward axis's yaw (its component along sensor y, which is bike y
    /// in [`yawed_forward`]), deg.
    fn yaw_bound_deg(covariance: &Matrix3<f64>) -> f64 {
        along(covariance, &Vec3::y()).sqrt().to_degrees() * Z_95
    }

    /// A forward axis 1° off about z and sure of itself (0.2°), against the sway's 0.1°: they
    /// disagree by 4.5σ and the result moves 0.15° towards the sway; its yaw's 95 % bound
    /// grows to the mixture's, 0.79° (with the variance merely shrunk it was 0.36°).
    #[test]
    fn a_disagreement_with_the_sway_plane_widens_the_yaw_bound() {
        let (ev, fwd) = yawed_forward(1.0, 0.2);
        let out = sway_yaw(&ev, fwd);
        let bound_deg = yaw_bound_deg(&out.covariance);
        let to_sway_deg = out.x.angle(&Vec3::x()).to_degrees();
        assert!(
            bound_deg > 0.9 * to_sway_deg && bound_deg < to_sway_deg,
            "bound {bound_deg:.3}°, to the sway {to_sway_deg:.3}°"
        );
    }

    /// The same forward axis 3° off and sure to 0.1°, so the sway is taken as the one that errs
    /// (it moves the axis 0.013°): the yaw's bound grows, but by no more than the mixture's
    /// `√(1 + χ²)` ≈ 2.2 times the fit's own.
    #[test]
    fn a_sway_plane_far_off_widens_the_yaw_bound_a_bounded_amount() {
        let (ev, fwd) = yawed_forward(3.0, 0.1);
        let before_deg = yaw_bound_deg(&fwd.covariance);
        let out = sway_yaw(&ev, fwd);
        let after_deg = yaw_bound_deg(&out.covariance);
        let ratio = after_deg / before_deg;
        assert!(
            ratio > 2.0 && ratio < 2.25,
            "{before_deg:.3}° → {after_deg:.3}°"
        );
    }

    #[test]
    fn a_disagreement_within_the_brakings_bound_adds_nothing() {
        // 10 brakings, their consensus 0.3° (1σ): its 95 % bound is 2.262 × 0.3° = 0.68°.
        let c = consensus(0.3, 10);
        assert_eq!(
            unexplained_disagreement(&fit_tilted(0.6), &c),
            Matrix3::zeros()
        );
    }

    #[test]
    fn a_disagreement_beyond_the_brakings_bound_widens_along_it_only() {
        let c = consensus(0.3, 10);
        let x_fit = fit_tilted(1.5);
        let w = unexplained_disagreement(&x_fit, &c);
        let bound_deg: f64 = 2.262 * 0.3;
        let expected = (1.5_f64.to_radians().sin()).powi(2) - bound_deg.to_radians().powi(2);
        assert!((w.trace() - expected).abs() < 1e-3 * expected, "{w}");
        // Along the tilt only: nothing across it (y here) nor along the fit's axis.
        assert!((w * Vec3::y()).norm() < 1e-15, "{w}");
        assert!((w * x_fit).norm() < 1e-12, "{w}");
    }
}
