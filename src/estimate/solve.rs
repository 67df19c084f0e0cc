//! From event vectors to the rotation (paper §3.3, eqs. 7–11) and the improved robust solution.

use nalgebra::{Matrix2, Matrix3, Rotation3, Vector2};

use super::acceleration::LAGS_S;
use super::bound::truncation_factor;
use crate::frame::{rotation_from_bike_axes, Vec3};

/// An accepted braking's deceleration vector.
#[derive(Debug, Clone, Copy)]
pub(crate) struct BrakingVector {
    /// At the speedometer lag the evidence is at (`Evidence::braking_lag`).
    pub deceleration_sf: Vec3,
    pub event_index: usize,
    /// The vector with the windows taken each lag of [`LAGS_S`] earlier (robust method; `None`
    /// where the ring no longer held them), for when the fit finds the lag later in the ride.
    pub at_lags: [Option<Vec3>; LAGS_S.len()],
}

/// Combination of the braking vectors.
#[derive(Debug, Clone)]
pub(crate) struct ForwardAxis {
    /// Unit forward axis x_BF in sensor coordinates.
    pub x_sf: Vec3,
    /// RMS angle of all vectors around their plain mean, deg.
    pub spread_deg: f64,
    /// Which vectors are outliers against the consensus (robust only).
    pub outlier: Vec<bool>,
    /// The factor the consensus's covariance is widened by for the tails the outlier cone cut
    /// ([`truncation_factor`]; robust with three or more vectors, else 1).
    pub widening: f64,
}

/// The angle between two vectors, deg (atan2 of |a×b| and a·b: exact at small angles too).
pub(crate) fn angle_deg(a: &Vec3, b: &Vec3) -> f64 {
    a.cross(b).norm().atan2(a.dot(b)).to_degrees()
}

/// Paper: plain mean of the deceleration vectors, `x = −mean/|mean|`.
/// Robust: `|a|`-weighted mean of unit vectors (= Σ|a|·a), iterated with a cone test against the
/// consensus (outliers dropped); its covariance is `bound::forward_covariance`.
pub(crate) fn forward_axis(
    vectors: &[BrakingVector],
    robust: bool,
    cone_deg: f64,
) -> Option<ForwardAxis> {
    if vectors.is_empty() {
        return None;
    }
    let plain: Vec3 = vectors.iter().map(|v| v.deceleration_sf).sum();
    if plain.norm() == 0.0 {
        return None;
    }
    let plain_dir = plain.normalize();
    let spread = (vectors
        .iter()
        .map(|v| angle_deg(&v.deceleration_sf, &plain_dir).powi(2))
        .sum::<f64>()
        / vectors.len() as f64)
        .sqrt();
    let mut outlier = vec![false; vectors.len()];
    let mut dir = plain_dir;
    if robust {
        for iteration in 0..4 {
            // First pass with a wide cone around the plain mean, then the set cone.
            let cone = if iteration == 0 {
                3.0 * cone_deg
            } else {
                cone_deg
            };
            let mut sum = Vec3::zeros();
            for v in vectors {
                let a = v.deceleration_sf;
                if angle_deg(&a, &dir) <= cone || vectors.len() < 3 {
                    sum += a * a.norm();
                }
            }
            if sum.norm() == 0.0 {
                break;
            }
            dir = sum.normalize();
        }
        for (o, v) in outlier.iter_mut().zip(vectors) {
            *o = vectors.len() >= 3 && angle_deg(&v.deceleration_sf, &dir) > cone_deg;
        }
    }
    let widening = if robust && vectors.len() >= 3 {
        let kept = vectors.iter().zip(&outlier).filter(|(_, o)| !**o);
        truncation_factor(
            kept.map(|(v, _)| angle_deg(&v.deceleration_sf, &dir)),
            cone_deg,
        )
    } else {
        1.0
    };
    Some(ForwardAxis {
        x_sf: -dir,
        spread_deg: spread,
        outlier,
        widening,
    })
}

/// Robust lateral axis: the unit vector ⊥ x minimising yᵀ·S·y, where
/// `S = Σ (Re c Re cᵀ + Im c Im cᵀ)` of the cadence-frequency gyroscope amplitudes. Returns the axis
/// (sign not yet fixed) and an uncertainty in degrees from the eigenvalue ratio.
pub(crate) fn lateral_axis_from_sway(
    x: &Vec3,
    sway: &Matrix3<f64>,
    windows: u64,
    gravity_sf: &Vec3,
) -> Option<(Vec3, f64)> {
    let plane = SwayPlane::new(x, gravity_sf);
    let (e, ratio) = plane.lateral(&plane.project(sway))?;
    let y = plane.lift(&e);
    if !y.iter().all(|c| c.is_finite()) {
        return None;
    }
    let uncertainty = ratio.sqrt().atan().to_degrees() / (windows.max(1) as f64).sqrt();
    Some((y, uncertainty))
}

/// The plane ⊥ a forward axis x, in the coordinates of [`tangent_basis`], where the sway's
/// lateral axis is sought. The roll jackknife solves it once per block of sway windows at every
/// resolve, so the basis and gravity's share are computed once.
pub(crate) struct SwayPlane {
    u: Vec3,
    v: Vec3,
    /// Unit gravity direction's components along u and v.
    gravity: Vector2<f64>,
}

impl SwayPlane {
    pub(crate) fn new(x: &Vec3, gravity_sf: &Vec3) -> SwayPlane {
        let (u, v) = tangent_basis(x);
        let g = gravity_sf.normalize();
        SwayPlane {
            u,
            v,
            gravity: Vector2::new(u.dot(&g), v.dot(&g)),
        }
    }

    /// A vector's components along u and v.
    pub(crate) fn coordinates(&self, w: &Vec3) -> Vector2<f64> {
        Vector2::new(self.u.dot(w), self.v.dot(w))
    }

    /// The vector of the plane with these components.
    pub(crate) fn lift(&self, e: &Vector2<f64>) -> Vec3 {
        (self.u * e[0] + self.v * e[1]).normalize()
    }

    /// A sway matrix projected on the plane.
    pub(crate) fn project(&self, sway: &Matrix3<f64>) -> Matrix2<f64> {
        let (u, v) = (&self.u, &self.v);
        let (su, sv) = (sway * u, sway * v);
        Matrix2::new(u.dot(&su), u.dot(&sv), v.dot(&su), v.dot(&sv))
    }

    /// The lateral axis (unit, plane coordinates, sign not fixed) of a projected sway matrix and
    /// the eigenvalue ratio λ_min/λ_max; `None` for a matrix without sway.
    pub(crate) fn lateral(&self, m: &Matrix2<f64>) -> Option<(Vector2<f64>, f64)> {
        if !m.iter().all(|v| v.is_finite()) {
            return None;
        }
        let ((lmin, lmax), (emin, emax)) = symmetric_eigen_2x2(m);
        if lmax <= 0.0 || !lmax.is_finite() {
            return None;
        }
        // The sway's least-energy direction is y when the rotations about x and z dominate;
        // pitching at the cadence (fork bob, a compliant frame) can make z the quieter one. The
        // bike's y is level on average and z holds gravity: take the eigenvector more nearly ⊥
        // gravity.
        let y = if emin.dot(&self.gravity).abs() <= emax.dot(&self.gravity).abs() {
            emin
        } else {
            emax
        };
        Some((y, lmin.max(0.0) / lmax))
    }
}

/// Eigenvalues `(min, max)` and unit eigenvectors `(for min, for max)` of a symmetric 2×2 matrix,
/// in closed form. (The roll jackknife solves one per block of sway windows at every resolve:
/// nalgebra's iterative `SymmetricEigen` made that the estimator's costliest step.) Equal
/// eigenvalues give the coordinate axes.
fn symmetric_eigen_2x2(m: &Matrix2<f64>) -> ((f64, f64), (Vector2<f64>, Vector2<f64>)) {
    let (a, b, c) = (m[(0, 0)], 0.5 * (m[(0, 1)] + m[(1, 0)]), m[(1, 1)]);
    let (mean, half_difference) = (0.5 * (a + c), 0.5 * (a - c));
    let r = (half_difference * half_difference + b * b).sqrt();
    // (A − λ_max I) v = 0 for either form; the one without cancellation.
    let v = if r == 0.0 {
        Vector2::new(1.0, 0.0)
    } else if half_difference >= 0.0 {
        Vector2::new(half_difference + r, b).normalize()
    } else {
        Vector2::new(b, r - half_difference).normalize()
    };
    ((mean - r, mean + r), (Vector2::new(-v.y, v.x), v))
}

/// Two unit vectors completing the unit vector `x` to an orthonormal basis (`x`, `u`, `v`).
pub(crate) fn tangent_basis(x: &Vec3) -> (Vec3, Vec3) {
    let helper = if x.x.abs() < 0.9 {
        Vec3::x()
    } else {
        Vec3::y()
    };
    let u = x.cross(&helper).normalize();
    (u, x.cross(&u))
}

/// Paper eq. 9: `y = ts × a_dec / |ts × a_dec|` with `a_dec = −x` (`ts`: the sway vector).
pub(crate) fn lateral_axis_paper(x: &Vec3, sway: &Vec3) -> Option<Vec3> {
    let y = sway.cross(&(-x));
    (y.norm() > 1e-9 * sway.norm().max(1e-300)).then(|| y.normalize())
}

/// Eqs. 10–11 with the sign fixed by gravity: `z = x × y`; when z points against the long-run mean
/// accelerometer (≈ +g up, biases ≪ g), y and z are both flipped, which keeps x and a proper
/// rotation.
pub(crate) fn rotation_3d(x: &Vec3, y: &Vec3, gravity_sf: &Vec3) -> Rotation3<f64> {
    // Re-orthogonalise y against x (the robust y already is; the paper's y = ts × a_dec too).
    let mut y = (y - x * x.dot(y)).normalize();
    let mut z = x.cross(&y);
    if z.dot(gravity_sf) < 0.0 {
        y = -y;
        z = -z;
    }
    rotation_from_bike_axes(*x, y, z)
}

/// 2D: rotation about y by θ, `x_BF = (cos θ, 0, sin θ)` in sensor coordinates, θ from the
/// forward axis projected onto the sensor x–z plane. Returns the rotation and θ in degrees.
pub(crate) fn rotation_2d(x: &Vec3) -> Option<(Rotation3<f64>, f64)> {
    if x.x.hypot(x.z) < 1e-9 {
        return None;
    }
    let theta = x.z.atan2(x.x);
    let xp = Vec3::new(theta.cos(), 0.0, theta.sin());
    let y = Vec3::y();
    let z = xp.cross(&y);
    Some((rotation_from_bike_axes(xp, y, z), theta.to_degrees()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::frame::{angle_between_deg, from_roll_pitch_yaw_deg};

    #[test]
    fn sway_plane_and_braking_give_the_rotation() {
        let r = from_roll_pitch_yaw_deg([25.0, -50.0, 130.0]);
        let rt = r.inverse();
        let x_sf = rt * Vec3::x();
        let braking: Vec<_> = (0..5)
            .map(|k| BrakingVector {
                deceleration_sf: rt * Vec3::new(-1.5, 0.02 * k as f64, -0.1),
                event_index: k,
                at_lags: Default::default(),
            })
            .collect();
        let fwd = forward_axis(&braking, true, 8.0).unwrap();
        // Braking vectors tilt by atan(0.1/1.5) ≈ 3.8° (pitch-dive), so x is off by that.
        assert!(angle_deg(&fwd.x_sf, &x_sf) < 4.5);
        // Sway: roll about x (large) + steer about z, 90° out of phase.
        let mut s = Matrix3::zeros();
        for k in 0..10 {
            let re = rt * Vec3::new(10.0, 0.0, 1.0 + 0.1 * k as f64);
            let im = rt * Vec3::new(0.5, 0.0, 3.0);
            s += re * re.transpose() + im * im.transpose();
        }
        let x_exact = x_sf;
        let gravity = rt * Vec3::new(0.0, 0.0, 9.81) + Vec3::new(0.5, -1.0, 0.3);
        let (y, _) = lateral_axis_from_sway(&x_exact, &s, 10, &gravity).unwrap();
        let est = rotation_3d(&x_exact, &y, &gravity);
        assert!(
            angle_between_deg(&est, &r) < 1e-6,
            "{}",
            angle_between_deg(&est, &r)
        );
        // The paper's cross product with a roll-dominated ts is ill-conditioned but, with exact
        // vectors, still right.
        let ts = rt * Vec3::new(10.0, 0.0, 1.0);
        let yp = lateral_axis_paper(&x_exact, &ts).unwrap();
        let est = rotation_3d(&x_exact, &yp, &gravity);
        assert!(angle_between_deg(&est, &r) < 1e-6);
    }

    #[test]
    fn closed_form_2x2_eigen_solves_its_matrix() {
        let cases = [
            Matrix2::new(4.0, 1.0, 1.0, 3.0),
            Matrix2::new(1.0, -2.0, -2.0, 5.0),
            Matrix2::new(2.0, 1e-9, 1e-9, 2.0),
            Matrix2::new(7.0, 0.0, 0.0, 7.0),
            Matrix2::new(1e-6, 3.0, 3.0, -1e-6),
        ];
        for m in cases {
            let ((lmin, lmax), (emin, emax)) = symmetric_eigen_2x2(&m);
            assert!(lmin <= lmax);
            let scale = m.norm();
            for (l, e) in [(lmin, emin), (lmax, emax)] {
                assert!((e.norm() - 1.0).abs() < 1e-12, "{m}");
                assert!((m * e - e * l).norm() <= 1e-12 * scale, "{m}: {l}, {e}");
            }
            assert!(emin.dot(&emax).abs() < 1e-12);
            assert!((lmin + lmax - m.trace()).abs() <= 1e-12 * scale);
        }
    }

    #[test]
    fn outlier_braking_is_rejected_and_2d_angle_defined() {
        let mut v: Vec<_> = (0..6)
            .map(|k| BrakingVector {
                deceleration_sf: Vec3::new(-1.0, 0.0, -1.0) * (1.0 + 0.1 * k as f64),
                event_index: k,
                at_lags: Default::default(),
            })
            .collect();
        v.push(BrakingVector {
            deceleration_sf: Vec3::new(-1.0, 1.0, 0.0),
            event_index: 6,
            at_lags: Default::default(),
        });
        let fwd = forward_axis(&v, true, 8.0).unwrap();
        assert_eq!(
            fwd.outlier,
            vec![false, false, false, false, false, false, true]
        );
        assert!(angle_deg(&fwd.x_sf, &Vec3::new(1.0, 0.0, 1.0)) < 1e-9);
        let (rot, theta) = rotation_2d(&fwd.x_sf).unwrap();
        assert!((theta - 45.0).abs() < 1e-9);
        let m_bf = rot * Vec3::new(1.0, 0.0, 1.0);
        assert!((m_bf - Vec3::new(2f64.sqrt(), 0.0, 0.0)).norm() < 1e-9);
    }
}
