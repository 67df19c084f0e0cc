//! How far off the estimate may be: 95 % bounds computed from the data.
//!
//! Each bike axis's rotation error gets a 1σ from the scatter of the events that determine it (a
//! sandwich covariance of the residuals, so that it holds whatever the events' noise), inflated by
//! the Student-t factor for the number of events, with a floor added in quadrature for what the
//! scatter cannot show (errors all events share). The geodesic bound is the 95 % quantile of the
//! norm of the three, by the Patnaik two-moment χ² approximation (Wilson–Hilferty quantile):
//! within 0.5 % of the exact value for equal σ.
//!
//! - About bike y (the forward axis tilting up or down) and about bike z (turning left or right):
//!   from the brakings' tangent residuals around the consensus (widened back for the tails the
//!   outlier cone cut, [`truncation_factor`], when the consensus is the answer), combined with the
//!   constant-speed regression's axis when it is used; for the fit over every speed change, its
//!   jackknife, widened by its disagreement with the brakings beyond their 95 % bound
//!   (`resolve.rs`).
//! - About bike x (the lateral axis rolling): from the sway windows' off-diagonal terms in the
//!   eigenbasis of the sway matrix, `σ² = Σ (e_maxᵀ S_k e_min)² / (λ_max − λ_min)²`, plus the
//!   forward axis's covariance carried through the roll's gradient (`resolve.rs`).

use nalgebra::{Matrix3, SMatrix, SVector};

use super::solve::BrakingVector;
use crate::frame::Vec3;

/// Standard normal 97.5 % quantile (two-sided 95 %).
pub(crate) const Z_95: f64 = 1.959_964;
/// The 95 % point of the χ² distribution with one degree of freedom (= `Z_95²`).
pub(crate) const CHI2_1_95: f64 = Z_95 * Z_95;
/// Per-braking direction scatter assumed while only one braking is known, deg.
const SINGLE_BRAKING_DEG: f64 = 3.0;

/// Student-t 97.5 % quantile for `dof` degrees of freedom, divided by the normal one: the factor
/// by which a 1σ from that many residuals is widened for a 95 % bound.
pub(crate) fn student_factor(dof: usize) -> f64 {
    // t(0.975, ν) for ν = 1..=30, then the series 1.96 + 2.37/ν (error < 0.3 % beyond 30).
    const T: [f64; 30] = [
        12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201, 2.179, 2.160,
        2.145, 2.131, 2.120, 2.110, 2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064, 2.060, 2.056,
        2.052, 2.048, 2.045, 2.042,
    ];
    let t = match dof {
        0 => T[0] * 2.0,
        d if d <= 30 => T[d - 1],
        d => Z_95 + 2.37 / d as f64,
    };
    t / Z_95
}

/// The 95 % quantile of `|e|` for a Gaussian `e` with independent components of these standard
/// deviations.
pub(crate) fn norm_quantile_95(sigma: [f64; 3]) -> f64 {
    let s2: f64 = sigma.iter().map(|s| s * s).sum();
    let s4: f64 = sigma.iter().map(|s| s.powi(4)).sum();
    if s2 <= 0.0 || s4 <= 0.0 {
        return 0.0;
    }
    let c = s4 / s2;
    let nu = s2 * s2 / s4;
    let h = 2.0 / (9.0 * nu);
    let q = nu * (1.0 - h + 1.644_854 * h.sqrt()).powi(3);
    (c * q).sqrt()
}

/// Covariance of the robust forward axis (`x = −Σ|a|·a / |Σ|a|·a|`) in sensor coordinates, rad²,
/// from the tangent residuals of the brakings in the consensus; and how many there were.
pub(crate) fn forward_covariance(
    brakings: &[BrakingVector],
    outlier: &[bool],
    x: &Vec3,
) -> (Matrix3<f64>, usize) {
    let project = Matrix3::identity() - x * x.transpose();
    let mut sum = Vec3::zeros();
    let mut scatter = Matrix3::zeros();
    let mut n = 0usize;
    for (b, _) in brakings.iter().zip(outlier).filter(|(_, o)| !**o) {
        let a = b.deceleration_sf * b.deceleration_sf.norm();
        sum += a;
        let t = project * a;
        scatter += t * t.transpose();
        n += 1;
    }
    let norm2 = sum.norm_squared();
    if n < 2 || norm2 <= 0.0 {
        let s = SINGLE_BRAKING_DEG.to_radians().powi(2) / n.max(1) as f64;
        return (project * s, n);
    }
    let scale = n as f64 / (n as f64 - 1.0) / norm2;
    (scatter * scale, n)
}

/// Largest widening [`truncation_factor`] gives (the brakings inside the cone then look spread
/// evenly over it: their scatter says nothing more).
const MAX_TRUNCATION_FACTOR: f64 = 100.0;

/// By how much the variance of brakings' directions kept inside the outlier cone understates the
/// variance of all of them: the outlier test drops the tails of the scatter along with real
/// outliers, so the scatter of what is left is too small wherever the brakings' noise is not small
/// against the cone (heavy vibration). For directions spread as a circular normal of σ per axis
/// about the consensus and cut at `cone_deg` (c), the mean squared angle inside the cone is
/// `2σ² − c²·q/(1 − q)`, `q = exp(−c²/2σ²)`; σ is solved from the observed mean (`angles_deg`:
/// each kept braking's angle to the consensus) and the factor is `2σ²` over that mean (≥ 1; 1 for
/// a scatter small against the cone, where nothing is cut).
pub(crate) fn truncation_factor(angles_deg: impl Iterator<Item = f64>, cone_deg: f64) -> f64 {
    let (sum, n) = angles_deg.fold((0.0, 0usize), |(s, n), a| (s + a * a, n + 1));
    if n == 0 || sum <= 0.0 || cone_deg <= 0.0 {
        return 1.0;
    }
    let c2 = cone_deg * cone_deg;
    let mean = sum / n as f64;
    let inside = |sigma2: f64| {
        let q = (-c2 / (2.0 * sigma2)).exp();
        2.0 * sigma2 - c2 * q / (1.0 - q)
    };
    // `inside` rises from 0 to c²/2 as σ² grows; bisection on σ² between the untruncated answer
    // (mean/2, which `inside` can only fall short of) and the widest one kept.
    let (mut lo, mut hi) = (mean / 2.0, mean / 2.0 * MAX_TRUNCATION_FACTOR);
    if inside(hi) <= mean {
        return MAX_TRUNCATION_FACTOR;
    }
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if inside(mid) < mean {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    (2.0 * hi / mean).max(1.0)
}

/// Variance (rad²) of the lateral axis's angle about the forward axis `x`, from the sway sums:
/// `sway` = Σ M_k and `fourth` = Σ vec(M_k)·vec(M_k)ᵀ over `n` windows (M_k = Re Reᵀ + Im Imᵀ).
pub(crate) fn lateral_variance(
    x: &Vec3,
    y: &Vec3,
    sway: &Matrix3<f64>,
    fourth: &SMatrix<f64, 9, 9>,
    n: u64,
) -> Option<f64> {
    let z = x.cross(y);
    // y is the quieter eigenvector, or (pitching at the cadence) the louder one: the gap counts.
    let gap = (z.dot(&(sway * z)) - y.dot(&(sway * y))).abs();
    if n < 2 || gap <= 0.0 {
        return None;
    }
    // z ᵀ M y = vec(M) · vec(z yᵀ) (column-major), so Σ (zᵀ M_k y)² = kᵀ·fourth·k.
    let k = SVector::<f64, 9>::from_iterator((0..3).flat_map(|c| (0..3).map(move |r| z[r] * y[c])));
    let n = n as f64;
    let mean_off = z.dot(&(sway * y)) / n;
    let ss = (k.dot(&(fourth * k)) - n * mean_off * mean_off).max(0.0);
    Some(ss * n / (n - 1.0) / (gap * gap))
}

/// Projects a sensor-frame covariance onto a unit direction.
pub(crate) fn along(c: &Matrix3<f64>, d: &Vec3) -> f64 {
    d.dot(&(c * d)).max(0.0)
}

#[cfg(test)]
mod tests {
    use super::{truncation_factor, MAX_TRUNCATION_FACTOR};

    /// Angles (deg) of directions spread as a circular normal of `sigma_deg` per axis (Box–Muller
    /// on a xorshift generator), the ones beyond `cone_deg` dropped.
    fn kept_angles(sigma_deg: f64, cone_deg: f64, n: usize) -> Vec<f64> {
        let mut state = 0x9E37_79B9_7F4A_7C15_u64;
        let mut uniform = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            ((state >> 11) as f64 + 0.5) / (1u64 << 53) as f64
        };
        (0..n)
            .map(|_| {
                let (u1, u2) = (uniform(), uniform());
                let r = (-2.0 * u1.ln()).sqrt() * sigma_deg;
                let (a, b) = (
                    r * (std::f64::consts::TAU * u2).cos(),
                    r * (std::f64::consts::TAU * u2).sin(),
                );
                a.hypot(b)
            })
            .filter(|&angle| angle <= cone_deg)
            .collect()
    }

    #[test]
    fn the_scatter_cut_by_the_cone_is_widened_back_to_the_whole_ones() {
        for (sigma, cone) in [(2.0, 8.0), (5.0, 8.0), (8.0, 8.0), (12.0, 8.0)] {
            let kept = kept_angles(sigma, cone, 400_000);
            let mean = kept.iter().map(|a| a * a).sum::<f64>() / kept.len() as f64;
            let factor = truncation_factor(kept.iter().copied(), cone);
            let sigma2 = factor * mean / 2.0;
            assert!(
                (sigma2 / (sigma * sigma) - 1.0).abs() < 0.03,
                "σ {sigma}: {sigma2:.2}"
            );
        }
        // Nothing cut: no widening; directions even over the cone: the widest.
        assert!((truncation_factor([0.1, -0.2, 0.15].into_iter(), 8.0) - 1.0).abs() < 1e-9);
        let even = (0..1000).map(|k| 8.0 * (f64::from(k) / 1000.0).sqrt());
        assert_eq!(truncation_factor(even, 8.0), MAX_TRUNCATION_FACTOR);
    }
}
