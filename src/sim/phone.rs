//! A handlebar sensor ahead of the steer axis ([`super::models::HandlebarModel::AheadOfSteerAxis`]):
//! steering turns it about the axis and swings it around the axis, so it translates as well as
//! rotates in the bike frame.
//!
//! Position `r(δ) = p + R(u, δ)·d`: `p` a point of the steer axis, `u` the axis (upward), `d` the
//! offset from the axis at straight-ahead steering. Relative to the rear frame the sensor moves
//! with `ṙ = δ'·u×(R d)` and `r̈ = δ''·u×(R d) + δ'²·u×(u×(R d))`; its specific force gains
//! `r̈ + 2ω×ṙ` over a rigid mount at `r`.

use super::mount::{steer_axis_up, STEER_AXIS_TILT_RAD};
use super::rng::Rng;
use crate::frame::{rotation_about, Vec3};

/// Where a handlebar sensor sits relative to the steer axis.
#[derive(Debug, Clone, Copy)]
pub(crate) struct HandlebarOffset {
    axis_point_bf_m: Vec3,
    offset_bf_m: Vec3,
}

/// The sensor's position relative to the reference point and its motion relative to the rear
/// frame, bike frame.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Swing {
    pub position_m: Vec3,
    pub velocity_mps: Vec3,
    pub acceleration_mps2: Vec3,
}

impl HandlebarOffset {
    /// A sensor on the axis at `axis_point_bf_m`, or offset from it ahead by 0.05–0.2 m
    /// (perpendicular to the axis) and up to ±0.05 m sideways (drawn).
    pub fn draw(axis_point_bf_m: Vec3, ahead: bool, rng: &mut Rng) -> Self {
        let offset_bf_m = if ahead {
            let forward = Vec3::new(STEER_AXIS_TILT_RAD.cos(), 0.0, STEER_AXIS_TILT_RAD.sin());
            forward * rng.uniform(0.05, 0.2) + Vec3::new(0.0, rng.uniform(-0.05, 0.05), 0.0)
        } else {
            Vec3::zeros()
        };
        HandlebarOffset {
            axis_point_bf_m,
            offset_bf_m,
        }
    }

    /// The offset from the axis at straight-ahead steering, bike frame, m.
    pub fn offset_bf_m(&self) -> Vec3 {
        self.offset_bf_m
    }

    /// Position and relative motion for ISO steer angle, rate, acceleration (about the upward
    /// axis).
    pub fn swing(&self, steer: [f64; 3]) -> Swing {
        let u = steer_axis_up();
        let d = rotation_about(u, steer[0]) * self.offset_bf_m;
        let tangent = u.cross(&d);
        Swing {
            position_m: self.axis_point_bf_m + d,
            velocity_mps: tangent * steer[1],
            acceleration_mps2: tangent * steer[2] + u.cross(&tangent) * (steer[1] * steer[1]),
        }
    }
}
