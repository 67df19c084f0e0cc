//! Mount checks on the bike-frame lateral specific force: does the sensor turn with the steering
//! (a phone on the handlebar), and does its tilt wander against the bike (a loose mount)?
//!
//! Every [`BLOCK_S`] while riding with a known rotation, the bike-frame lateral specific force
//! `f_y` is regressed on `(1, curvature = yaw rate / speed, f_x, f_z)`. A balanced bicycle keeps
//! its specific force in its own x–z plane, so on the frame `f_y` stays near zero whatever the
//! curvature. A sensor that turns with the handlebar sees its lateral axis swing with the steer
//! angle, which grows with the curvature (steer ≈ wheelbase · curvature): the curvature
//! coefficient is the handlebar signature. `f_x` and `f_z` absorb the leakage of a slightly wrong
//! rotation; the residual is the sensor's tilt wandering against the bike.
//!
//! The blocks are kept as sensor-frame sums (every regressor is linear in a block's raw means, its
//! inverse speed and the biases), and the regression is formed with the rotation and biases of the
//! latest solution whenever it is judged: every block is seen with the best rotation known, and the
//! verdict does not depend on how often, or when, the solution was refreshed.

use nalgebra::{Matrix4, Rotation3, SMatrix, SVector, Vector4};

use super::Settings;
use crate::frame::Vec3;
use crate::STANDARD_GRAVITY_MPS2;

/// Block length, s (spans ≥ 2 pedalling cycles, so that the sway largely averages out).
pub(crate) const BLOCK_S: f64 = 2.0;
/// Fewest blocks before the lateral-wander (rigidity) test is judged.
const RIGID_MIN_BLOCKS: f64 = 30.0;
/// Fewest blocks before the handlebar test is judged.
const HANDLEBAR_MIN_BLOCKS: f64 = 20.0;
/// Lowest speed for a block, m/s.
const MIN_SPEED_MPS: f64 = 3.0;
/// Least t statistic of the curvature gain on a handlebar sensor.
const HANDLEBAR_MIN_T: f64 = 4.0;

/// What the regression shows, for diagnostics.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MountDiagnostics {
    /// Blocks in the regression.
    pub blocks: f64,
    /// Curvature gain, m/s² per rad/m.
    pub curvature_gain_mps2_per_radpm: f64,
    /// Lateral tilt not explained by turning, deg RMS.
    pub lateral_wander_deg: f64,
    /// t statistic of the curvature gain.
    pub curvature_gain_t: f64,
}

/// The handlebar and rigidity checks.
#[derive(Debug, Clone, Default)]
pub(crate) struct HandlebarCheck {
    block_n: f64,
    block_start_s: f64,
    block_acc: Vec3,
    block_gyro: Vec3,
    n: f64,
    /// Σ s sᵀ over the blocks, s = [`raw_regressors`] (sensor frame, biases not removed).
    sums: SMatrix<f64, 8, 8>,
    /// The sensor turns with the steering.
    pub turns_with_handlebar: bool,
    /// Why the mount is not rigid, once seen.
    pub lateral_wander: Option<String>,
}

/// One block's raw means (sensor frame, biases not removed), handed in once the block is complete.
pub(crate) struct Block {
    pub acc_sf: Vec3,
    pub gyro_sf: Vec3,
}

/// What a solution says the regression is seen with: the rotation and the biases.
pub(crate) struct View {
    pub rotation: Rotation3<f64>,
    pub acc_bias_sf: Vec3,
    /// deg/s.
    pub gyro_bias_sf: Vec3,
}

/// `(Σ u uᵀ, Σ u f_y, Σ f_y²)` with u = (1, curvature rad/m, f_x, f_z).
type Regression = (Matrix4<f64>, Vector4<f64>, f64);

/// A block's raw quantities `s = (1, 1/v, ω/v, a)` (ω deg/s, a m/s², sensor frame): the
/// regressors and `f_y` are linear in them for any rotation and biases ([`View::map`]).
fn raw_regressors(block: &Block, speed_mps: f64) -> SVector<f64, 8> {
    let inv_v = 1.0 / speed_mps;
    let (g, a) = (block.gyro_sf * inv_v, block.acc_sf);
    SVector::<f64, 8>::from_column_slice(&[1.0, inv_v, g.x, g.y, g.z, a.x, a.y, a.z])
}

impl View {
    /// The rows taking `s` to `(1, curvature rad/m, f_x, f_z, f_y)`, bike frame, biases removed.
    fn map(&self) -> SMatrix<f64, 5, 8> {
        let m = self.rotation.matrix();
        let (x, y, z) = (m.row(0), m.row(1), m.row(2));
        let mut out = SMatrix::<f64, 5, 8>::zeros();
        out[(0, 0)] = 1.0;
        let rad = std::f64::consts::PI / 180.0;
        out[(1, 1)] = -z.dot(&self.gyro_bias_sf.transpose()) * rad;
        for (row, axis) in [(2, x), (3, z), (4, y)] {
            out[(row, 0)] = -axis.dot(&self.acc_bias_sf.transpose());
        }
        for j in 0..3 {
            out[(1, 2 + j)] = z[j] * rad;
            out[(2, 5 + j)] = x[j];
            out[(3, 5 + j)] = z[j];
            out[(4, 5 + j)] = y[j];
        }
        out
    }
}

impl HandlebarCheck {
    /// Ends the current block (time gap).
    pub(crate) fn restart_block(&mut self) {
        self.block_n = 0.0;
    }

    /// Adds one raw sample; returns the block's means when a block is complete.
    #[inline]
    pub(crate) fn push(&mut self, t: f64, acc: Vec3, gyro: Vec3) -> Option<Block> {
        if self.block_n == 0.0 {
            self.block_start_s = t;
            self.block_acc = Vec3::zeros();
            self.block_gyro = Vec3::zeros();
        }
        self.block_n += 1.0;
        self.block_acc += acc;
        self.block_gyro += gyro;
        if t - self.block_start_s < BLOCK_S {
            return None;
        }
        let n = self.block_n;
        self.block_n = 0.0;
        Some(Block {
            acc_sf: self.block_acc / n,
            gyro_sf: self.block_gyro / n,
        })
    }

    /// Adds a complete block (raw means, sensor frame) seen at `speed_mps`, and judges both
    /// checks with the latest solution's `view`. Returns true when the rigidity verdict just
    /// changed.
    pub(crate) fn add_block(
        &mut self,
        block: Block,
        view: &View,
        speed_mps: Option<f64>,
        settings: &Settings,
        judge_rigidity: bool,
    ) -> bool {
        let Some(v) = speed_mps.filter(|v| *v >= MIN_SPEED_MPS) else {
            return false;
        };
        let s = raw_regressors(&block, v);
        self.n += 1.0;
        self.sums += s * s.transpose();
        if self.n < HANDLEBAR_MIN_BLOCKS.min(RIGID_MIN_BLOCKS) {
            return false;
        }
        let regression = self.regression(view);
        let d = self.diagnostics_of(&regression);
        if self.n >= HANDLEBAR_MIN_BLOCKS {
            self.judge_handlebar(&regression.0, &d, settings);
        }
        if judge_rigidity && self.n >= RIGID_MIN_BLOCKS && self.lateral_wander.is_none() {
            let tilt_deg = d.lateral_wander_deg;
            if tilt_deg > settings.rigid_max_lateral_wander_deg {
                self.lateral_wander = Some(format!(
                    "mount not rigid: the sensor's tilt wanders by {tilt_deg:.1}° RMS"
                ));
                return true;
            }
        }
        false
    }

    /// The regression's sums seen with `view`.
    fn regression(&self, view: &View) -> Regression {
        let m = view.map();
        let full = m * self.sums * m.transpose();
        let xtx: Matrix4<f64> = full.fixed_view::<4, 4>(0, 0).into_owned();
        let xty: Vector4<f64> = full.fixed_view::<4, 1>(0, 4).into_owned();
        (xtx, xty, full[(4, 4)])
    }

    /// The curvature gain must be large (a frame sensor has none) and significant: its t statistic
    /// against the residual scatter at least [`HANDLEBAR_MIN_T`]. (A share-of-variance test would
    /// depend on how much else moves the sensor sideways: sway, vibration, a phone ahead of the
    /// steer axis swinging with the steering.)
    fn judge_handlebar(&mut self, xtx: &Matrix4<f64>, d: &MountDiagnostics, settings: &Settings) {
        let mean_c = xtx[(0, 1)] / self.n;
        let var_c = xtx[(1, 1)] / self.n - mean_c * mean_c;
        if var_c * self.n * BLOCK_S < settings.handlebar_min_evidence {
            return;
        }
        self.turns_with_handlebar = d.curvature_gain_mps2_per_radpm.abs()
            >= settings.handlebar_min_gain_mps2_per_radpm
            && d.curvature_gain_t >= HANDLEBAR_MIN_T;
    }

    /// Blocks, curvature gain and the lateral wander seen with `view`, for diagnostics.
    pub(crate) fn diagnostics(&self, view: &View) -> MountDiagnostics {
        self.diagnostics_of(&self.regression(view))
    }

    fn diagnostics_of(&self, regression: &Regression) -> MountDiagnostics {
        let (xtx, xty, yty) = regression;
        let inverse = (xtx + Matrix4::identity() * 1e-9).try_inverse();
        match inverse {
            Some(inverse) if self.n > 0.0 => {
                let beta = inverse * xty;
                let residual_ss = (yty - beta.dot(xty)).max(0.0);
                let residual = (residual_ss / self.n).sqrt();
                let se = (residual_ss / (self.n - 4.0).max(1.0) * inverse[(1, 1)]).sqrt();
                MountDiagnostics {
                    blocks: self.n,
                    curvature_gain_mps2_per_radpm: beta[1],
                    lateral_wander_deg: (residual / STANDARD_GRAVITY_MPS2).atan().to_degrees(),
                    curvature_gain_t: if se > 0.0 { beta[1].abs() / se } else { 0.0 },
                }
            }
            _ => self.diagnostics_unseen(),
        }
    }

    /// The diagnostics before there is a regression to show (no rotation, or no blocks).
    pub(crate) fn diagnostics_unseen(&self) -> MountDiagnostics {
        MountDiagnostics {
            blocks: self.n,
            curvature_gain_mps2_per_radpm: 0.0,
            lateral_wander_deg: 0.0,
            curvature_gain_t: 0.0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Raw blocks of a rigid frame mount with rotation `r` and biases: a lateral force of zero,
    /// speed changes, turns.
    fn blocks(r: &Rotation3<f64>, acc_bias: Vec3, gyro_bias: Vec3) -> Vec<(Block, f64)> {
        (0..40)
            .map(|k| {
                let k = f64::from(k);
                let f_bf = Vec3::new(0.4 * (0.9 * k).sin(), 0.0, 9.81 + 0.2 * (0.5 * k).cos());
                let w_bf = Vec3::new(0.0, 0.0, 6.0 * (0.7 * k).sin());
                let block = Block {
                    acc_sf: r.inverse() * f_bf + acc_bias,
                    gyro_sf: r.inverse() * w_bf + gyro_bias,
                };
                (block, 4.0 + k % 3.0)
            })
            .collect()
    }

    #[test]
    fn every_block_is_judged_with_the_latest_rotation_whatever_it_was_seen_with() {
        let truth = Rotation3::from_euler_angles(0.3, -0.2, 1.1);
        let (acc_bias, gyro_bias) = (Vec3::new(0.2, -0.1, 0.3), Vec3::new(1.0, -2.0, 0.5));
        let latest = View {
            rotation: truth,
            acc_bias_sf: acc_bias,
            gyro_bias_sf: gyro_bias,
        };
        // An early solution 4° off about x, before any bias was known.
        let early_rotation = Rotation3::from_euler_angles(4.0_f64.to_radians(), 0.0, 0.0) * truth;
        let early = View {
            rotation: early_rotation,
            acc_bias_sf: Vec3::zeros(),
            gyro_bias_sf: Vec3::zeros(),
        };
        let settings = Settings::default();
        let (mut seen_early, mut seen_late) =
            (HandlebarCheck::default(), HandlebarCheck::default());
        // One check sees the first half of the ride with the early solution and the rest with the
        // latest; the other sees all of it with the latest. Blocks projected with the rotation of
        // their time would mix two views, which no f_z term absorbs (a lateral wander of a
        // rigid mount); kept raw, both checks hold the same sums.
        for (k, (block, v)) in blocks(&truth, acc_bias, gyro_bias).into_iter().enumerate() {
            let copy = Block {
                acc_sf: block.acc_sf,
                gyro_sf: block.gyro_sf,
            };
            let view = if k < 20 { &early } else { &latest };
            seen_early.add_block(block, view, Some(v), &settings, true);
            seen_late.add_block(copy, &latest, Some(v), &settings, true);
        }
        assert!(seen_early.lateral_wander.is_none() && seen_late.lateral_wander.is_none());
        let (a, b) = (
            seen_early.diagnostics(&latest),
            seen_late.diagnostics(&latest),
        );
        assert_eq!(a.blocks, 40.0);
        assert!(
            (a.lateral_wander_deg - b.lateral_wander_deg).abs() < 1e-9,
            "{a:?} {b:?}"
        );
        assert!((a.curvature_gain_mps2_per_radpm - b.curvature_gain_mps2_per_radpm).abs() < 1e-9);
        // A rigid frame mount seen with its own rotation and biases: no wander, no curvature gain.
        assert!(b.lateral_wander_deg < 1e-6, "{b:?}");
        assert!(b.curvature_gain_mps2_per_radpm.abs() < 1e-6, "{b:?}");
    }
}
