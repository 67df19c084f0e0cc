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

use nalgebra::{Matrix4, Rotation3, Vector4};

use super::Settings;
use crate::frame::{angle_between_deg, Vec3};
use crate::STANDARD_GRAVITY_MPS2;

/// Block length, s (spans ≥ 2 pedalling cycles, so that the sway largely averages out).
pub(crate) const BLOCK_S: f64 = 2.0;
/// Fewest blocks before the lateral-wander (rigidity) test is judged.
const RIGID_MIN_BLOCKS: f64 = 30.0;
/// Fewest blocks before the handlebar test is judged.
const HANDLEBAR_MIN_BLOCKS: f64 = 20.0;
/// Lowest speed for a block, m/s.
const MIN_SPEED_MPS: f64 = 3.0;
/// The sums restart when the rotation moves by more than this, deg.
const RESTART_ROTATION_DEG: f64 = 5.0;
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
    /// Σ u uᵀ with u = (1, curvature rad/m, f_x, f_z).
    xtx: Matrix4<f64>,
    /// Σ u · f_y.
    xty: Vector4<f64>,
    /// Σ f_y².
    yty: f64,
    rotation: Option<Rotation3<f64>>,
    /// The sensor turns with the steering.
    pub turns_with_handlebar: bool,
    /// Why the mount is not rigid, once seen.
    pub lateral_wander: Option<String>,
}

/// One block's bike-frame means, handed in once the block is complete.
pub(crate) struct Block {
    pub acc_sf: Vec3,
    pub gyro_sf: Vec3,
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

    /// Adds a complete block (bias-corrected, in the sensor frame) seen with rotation `r` at
    /// `speed_mps`. Returns true when the rigidity verdict just changed.
    pub(crate) fn add_block(
        &mut self,
        block: Block,
        r: &Rotation3<f64>,
        speed_mps: Option<f64>,
        settings: &Settings,
        judge_rigidity: bool,
    ) -> bool {
        let Some(v) = speed_mps.filter(|v| *v >= MIN_SPEED_MPS) else {
            return false;
        };
        let f = r * block.acc_sf;
        let w = r * block.gyro_sf;
        let u = Vector4::new(1.0, w.z.to_radians() / v, f.x, f.z);
        if self
            .rotation
            .is_none_or(|r0| angle_between_deg(&r0, r) > RESTART_ROTATION_DEG)
        {
            let (turns, wander) = (self.turns_with_handlebar, self.lateral_wander.take());
            *self = HandlebarCheck {
                rotation: Some(*r),
                turns_with_handlebar: turns,
                lateral_wander: wander,
                ..HandlebarCheck::default()
            };
        }
        self.n += 1.0;
        self.xtx += u * u.transpose();
        self.xty += u * f.y;
        self.yty += f.y * f.y;
        if self.n >= HANDLEBAR_MIN_BLOCKS {
            self.judge_handlebar(settings);
        }
        if judge_rigidity && self.n >= RIGID_MIN_BLOCKS && self.lateral_wander.is_none() {
            let tilt_deg = self.diagnostics().lateral_wander_deg;
            if tilt_deg > settings.rigid_max_lateral_wander_deg {
                self.lateral_wander = Some(format!(
                    "mount not rigid: the sensor's tilt wanders by {tilt_deg:.1}° RMS"
                ));
                return true;
            }
        }
        false
    }

    /// The curvature gain must be large (a frame sensor has none) and significant: its t statistic
    /// against the residual scatter at least [`HANDLEBAR_MIN_T`]. (A share-of-variance test would
    /// depend on how much else moves the sensor sideways: sway, vibration, a phone ahead of the
    /// steer axis swinging with the steering.)
    fn judge_handlebar(&mut self, settings: &Settings) {
        let d = self.diagnostics();
        let mean_c = self.xtx[(0, 1)] / self.n;
        let var_c = self.xtx[(1, 1)] / self.n - mean_c * mean_c;
        if var_c * self.n * BLOCK_S < settings.handlebar_min_evidence {
            return;
        }
        self.turns_with_handlebar = d.curvature_gain_mps2_per_radpm.abs()
            >= settings.handlebar_min_gain_mps2_per_radpm
            && d.curvature_gain_t >= HANDLEBAR_MIN_T;
    }

    /// Blocks, curvature gain and the lateral wander, for diagnostics.
    pub(crate) fn diagnostics(&self) -> MountDiagnostics {
        let inverse = (self.xtx + Matrix4::identity() * 1e-9).try_inverse();
        match inverse {
            Some(inverse) if self.n > 0.0 => {
                let beta = inverse * self.xty;
                let residual_ss = (self.yty - beta.dot(&self.xty)).max(0.0);
                let residual = (residual_ss / self.n).sqrt();
                let se = (residual_ss / (self.n - 4.0).max(1.0) * inverse[(1, 1)]).sqrt();
                MountDiagnostics {
                    blocks: self.n,
                    curvature_gain_mps2_per_radpm: beta[1],
                    lateral_wander_deg: (residual / STANDARD_GRAVITY_MPS2).atan().to_degrees(),
                    curvature_gain_t: if se > 0.0 { beta[1].abs() / se } else { 0.0 },
                }
            }
            _ => MountDiagnostics {
                blocks: self.n,
                curvature_gain_mps2_per_radpm: 0.0,
                lateral_wander_deg: 0.0,
                curvature_gain_t: 0.0,
            },
        }
    }
}
