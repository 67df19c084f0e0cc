//! Frames and rotations.
//!
//! The bike frame (BF) follows ISO 8855: x forward, y to the left, z up. At rest on level ground the
//! accelerometer reads `+g` on z. A mounting is the rotation `R` that maps sensor-frame vectors to
//! bike-frame vectors: `m_BF = R · m_SF`. Rows of `R` are the bike axes written in sensor coordinates.

use nalgebra::{Matrix3, Rotation3, Unit, Vector3};
use serde::{Deserialize, Serialize};

/// The shape of a mounting: a rotation about the bike's y axis only (`"2d"`, a sensor in the motor
/// unit) or any rotation (`"3d"`). The estimate's `mode` and the simulator truth's `mode`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
pub enum Mode {
    /// `R = R_y(θ)`: sensor y is bike y.
    #[serde(rename = "2d")]
    TwoD,
    /// A general rotation.
    #[default]
    #[serde(rename = "3d")]
    ThreeD,
}

impl Mode {
    /// `"2d"` or `"3d"`, as serialised.
    pub fn name(&self) -> &'static str {
        match self {
            Mode::TwoD => "2d",
            Mode::ThreeD => "3d",
        }
    }
}

impl std::fmt::Display for Mode {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Standard gravity, m/s² (the value the sensors' `g` unit is defined by).
pub const STANDARD_GRAVITY_MPS2: f64 = 9.806_65;

/// A 3-vector of `f64`.
pub type Vec3 = Vector3<f64>;

/// Converts `[x, y, z]` into a [`Vec3`].
pub fn vec3(v: [f64; 3]) -> Vec3 {
    Vec3::new(v[0], v[1], v[2])
}

/// The rotation whose rows are the given bike axes expressed in sensor coordinates.
///
/// The three axes must be orthonormal and right-handed (`z = x × y`); this is not checked here.
pub fn rotation_from_bike_axes(x_bf: Vec3, y_bf: Vec3, z_bf: Vec3) -> Rotation3<f64> {
    Rotation3::from_matrix_unchecked(Matrix3::from_rows(&[
        x_bf.transpose(),
        y_bf.transpose(),
        z_bf.transpose(),
    ]))
}

/// The smallest rotation that turns direction `from` onto direction `to`.
///
/// Returns `None` when either vector is zero or the two are exactly opposite (any axis would do).
pub fn rotation_between(from: Vec3, to: Vec3) -> Option<Rotation3<f64>> {
    Rotation3::rotation_between(&from, &to)
}

/// Rotation about an axis (need not be unit length) by `angle_rad`, right-handed.
pub fn rotation_about(axis: Vec3, angle_rad: f64) -> Rotation3<f64> {
    Rotation3::from_axis_angle(&Unit::new_normalize(axis), angle_rad)
}

/// Geodesic distance between two rotations, degrees: the angle of `a⁻¹·b`.
///
/// Computed with `atan2` of the rotation's sine and cosine, so it stays exact near zero (where an
/// `acos` of the trace loses half the digits or turns NaN).
pub fn angle_between_deg(a: &Rotation3<f64>, b: &Rotation3<f64>) -> f64 {
    let m = (a.inverse() * b).into_inner();
    let cos = (m.trace() - 1.0) / 2.0;
    let sin = Vec3::new(
        m[(2, 1)] - m[(1, 2)],
        m[(0, 2)] - m[(2, 0)],
        m[(1, 0)] - m[(0, 1)],
    )
    .norm()
        / 2.0;
    sin.atan2(cos).to_degrees()
}

/// Mounting as roll, pitch, yaw in degrees (intrinsic z-y'-x'' Tait-Bryan angles of the
/// sensor-to-bike rotation): `R = Rz(yaw)·Ry(pitch)·Rx(roll)`.
pub fn roll_pitch_yaw_deg(r: &Rotation3<f64>) -> [f64; 3] {
    let (roll, pitch, yaw) = r.euler_angles();
    [roll.to_degrees(), pitch.to_degrees(), yaw.to_degrees()]
}

/// The rotation built from roll, pitch, yaw in degrees; the inverse of [`roll_pitch_yaw_deg`].
pub fn from_roll_pitch_yaw_deg(rpy: [f64; 3]) -> Rotation3<f64> {
    Rotation3::from_euler_angles(
        rpy[0].to_radians(),
        rpy[1].to_radians(),
        rpy[2].to_radians(),
    )
}

/// Rows of a rotation matrix, row-major, as the JSON contracts write them.
pub fn rows(r: &Rotation3<f64>) -> [[f64; 3]; 3] {
    let m = r.matrix();
    [
        [m[(0, 0)], m[(0, 1)], m[(0, 2)]],
        [m[(1, 0)], m[(1, 1)], m[(1, 2)]],
        [m[(2, 0)], m[(2, 1)], m[(2, 2)]],
    ]
}

/// A rotation from row-major rows, re-orthonormalised (nearest rotation, so that a matrix read back
/// from JSON with rounded digits is still a proper rotation). `None` when the rows are not close to
/// a proper rotation (determinant far from +1).
pub fn from_rows(rows: [[f64; 3]; 3]) -> Option<Rotation3<f64>> {
    let m = Matrix3::from_fn(|i, j| rows[i][j]);
    if !m.iter().all(|v| v.is_finite()) || (m.determinant() - 1.0).abs() > 0.05 {
        return None;
    }
    Some(nearest_rotation(&m))
}

/// The proper rotation nearest to `m` in the Frobenius norm (polar decomposition by SVD).
pub fn nearest_rotation(m: &Matrix3<f64>) -> Rotation3<f64> {
    let svd = m.svd(true, true);
    let (u, v_t) = (svd.u.unwrap(), svd.v_t.unwrap());
    let d = (u * v_t).determinant().signum();
    let correction = Matrix3::from_diagonal(&Vec3::new(1.0, 1.0, d));
    Rotation3::from_matrix_unchecked(u * correction * v_t)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rotation_between_gravity_directions_maps_sensor_down_to_bike_up() {
        // A sensor lying on its side: gravity reaction shows on sensor +x.
        let r = rotation_between(Vec3::x(), Vec3::z()).unwrap();
        let m_bf = r * Vec3::new(9.81, 0.0, 0.0);
        assert!((m_bf - Vec3::new(0.0, 0.0, 9.81)).norm() < 1e-12);
        assert!((r.angle().to_degrees() - 90.0).abs() < 1e-12);
    }

    #[test]
    fn roll_pitch_yaw_round_trip() {
        let rpy = [10.0, -35.0, 120.0];
        let r = from_roll_pitch_yaw_deg(rpy);
        let back = roll_pitch_yaw_deg(&r);
        for k in 0..3 {
            assert!((back[k] - rpy[k]).abs() < 1e-9, "{back:?}");
        }
    }

    #[test]
    fn bike_axes_rows_and_geodesic_angle() {
        let r = rotation_from_bike_axes(Vec3::y(), Vec3::z(), Vec3::x());
        assert!((r.matrix().determinant() - 1.0).abs() < 1e-12);
        assert!((r * Vec3::y() - Vec3::x()).norm() < 1e-12);
        let back = from_rows(rows(&r)).unwrap();
        assert!(angle_between_deg(&r, &back) < 1e-9);
        let tilted = rotation_about(Vec3::z(), 2.0_f64.to_radians()) * r;
        assert!((angle_between_deg(&r, &tilted) - 2.0).abs() < 1e-9);
        assert!(from_rows([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, -1.0]]).is_none());
    }
}
