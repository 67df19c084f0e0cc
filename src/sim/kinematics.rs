//! Rigid-body kinematics of the rear frame: angular velocity and acceleration from Euler angles,
//! and a cheap transposed rotation product.

use nalgebra::Rotation3;

use crate::frame::Vec3;

/// `Rᵀ·v`, written out (nalgebra's generic products are slow in unoptimised test builds).
pub(crate) fn transpose_times(r: &Rotation3<f64>, v: &Vec3) -> Vec3 {
    // Column-major storage: column i of R is m[3i..3i+3], and (Rᵀv)_i = column_i · v.
    let m = r.matrix().as_slice();
    Vec3::new(
        m[0] * v.x + m[1] * v.y + m[2] * v.z,
        m[3] * v.x + m[4] * v.y + m[5] * v.z,
        m[6] * v.x + m[7] * v.y + m[8] * v.z,
    )
}

/// Bike-frame angular velocity and its derivative from Euler angles (ISO, R = Rz(ψ)Ry(θ)Rx(φ)).
pub(crate) fn body_rates(
    roll: [f64; 3],
    pitch: [f64; 3],
    yaw_rate: f64,
    yaw_acceleration: f64,
) -> (Vec3, Vec3) {
    let [phi, dphi, ddphi] = roll;
    let [theta, dtheta, ddtheta] = pitch;
    let (dpsi, ddpsi) = (yaw_rate, yaw_acceleration);
    let (sf, cf) = phi.sin_cos();
    let (st, ct) = theta.sin_cos();
    let omega = Vec3::new(
        dphi - dpsi * st,
        dtheta * cf + dpsi * sf * ct,
        -dtheta * sf + dpsi * cf * ct,
    );
    let alpha = Vec3::new(
        ddphi - ddpsi * st - dpsi * ct * dtheta,
        ddtheta * cf - dtheta * sf * dphi
            + ddpsi * sf * ct
            + dpsi * (cf * dphi * ct - sf * st * dtheta),
        -ddtheta * sf - dtheta * cf * dphi
            + ddpsi * cf * ct
            + dpsi * (-sf * dphi * ct - cf * st * dtheta),
    );
    (omega, alpha)
}
