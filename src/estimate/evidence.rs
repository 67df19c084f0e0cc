//! Everything the accepted events have contributed, in one struct that resets as one (a remount
//! throws it away; a restart keeps only the brakings after the remount).

use nalgebra::{Matrix3, SMatrix, SVector};

use super::acceleration::AccelerationFit;
use super::bias::BiasState;
use super::blocks::Blocks;
use super::handlebar::HandlebarCheck;
use super::solve::{BrakingVector, ForwardAxis};
use crate::frame::Vec3;

/// One accepted sway window's cadence-frequency gyroscope amplitude (real and imaginary parts),
/// deg/s, sensor frame.
#[derive(Debug, Clone, Copy)]
pub(crate) struct SwayAmplitude {
    pub re: Vec3,
    pub im: Vec3,
}

impl SwayAmplitude {
    /// This window's contribution `Re c Re cᵀ + Im c Im cᵀ` to the sway matrix.
    pub(crate) fn matrix(&self) -> Matrix3<f64> {
        self.re * self.re.transpose() + self.im * self.im.transpose()
    }
}

/// The accepted evidence.
#[derive(Debug, Clone, Default)]
pub(crate) struct Evidence {
    /// Every braking vector that passed the checks (outliers against the consensus included,
    /// flagged by `forward`).
    pub brakings: Vec<BrakingVector>,
    /// The lag (index in `LAGS_S`) that `brakings`' vectors are taken at.
    pub braking_lag: usize,
    /// The braking consensus (recomputed only when `brakings` changed).
    pub forward: Option<ForwardAxis>,
    /// `brakings` changed since `forward` was computed.
    pub forward_dirty: bool,
    /// Brakings in the consensus (not outliers).
    pub accepted_brakings: usize,
    /// Σ over accepted sway windows of `Re c Re cᵀ + Im c Im cᵀ`.
    pub sway_matrix: Matrix3<f64>,
    /// Σ vec(M_k)·vec(M_k)ᵀ over the accepted sway windows (for the lateral axis's bound).
    pub sway_fourth: SMatrix<f64, 9, 9>,
    /// Accepted sway windows.
    pub sway_windows: u64,
    /// The sway matrix per block of time, for the jackknife of the lateral axis.
    pub sway_blocks: Blocks<Matrix3<f64>>,
    /// Seconds of accepted sway windows.
    pub sway_duration_s: f64,
    /// Paper method: Σ of the sign-aligned unit sway vectors (eq. 6, the paper's "tip-steer").
    pub paper_sway_sum: Vec3,
    /// Constant-speed and pedalling sums for the biases.
    pub bias: BiasState,
    /// The fit of the specific force on the speedometer's acceleration over every span.
    pub acceleration: AccelerationFit,
    /// Handlebar and rigidity checks.
    pub handlebar: HandlebarCheck,
    /// The fit and the brakings conflicted again after a restart: the mount is not rigid (the
    /// reason, in words).
    pub conflicts_again: Option<String>,
}

impl Evidence {
    /// An empty set, with room for a long ride's windows.
    pub(crate) fn new() -> Evidence {
        Evidence {
            brakings: Vec::with_capacity(64),
            ..Evidence::default()
        }
    }

    /// Adds an accepted sway window that started at `start_s`.
    pub(crate) fn add_sway(&mut self, amplitude: SwayAmplitude, start_s: f64, duration_s: f64) {
        let m = amplitude.matrix();
        self.sway_blocks.add(start_s, &m);
        let v = SVector::<f64, 9>::from_column_slice(m.as_slice());
        self.sway_matrix += m;
        self.sway_fourth += v * v.transpose();
        self.sway_windows += 1;
        self.sway_duration_s += duration_s;
    }

    /// Adds an accepted braking.
    pub(crate) fn add_braking(&mut self, b: BrakingVector) {
        self.brakings.push(b);
        self.forward_dirty = true;
    }

    /// Takes every braking's vector at lag `index` (where known), when the lag changed.
    pub(crate) fn follow_lag(&mut self, index: usize) {
        if index == self.braking_lag {
            return;
        }
        for b in &mut self.brakings {
            if let Some(v) = b.at_lags.get(index).copied().flatten() {
                b.deceleration_sf = v;
            }
        }
        self.braking_lag = index;
        self.forward_dirty = true;
    }

    /// Forgets everything but the brakings from index `keep_from` on (a remount); returns the
    /// brakings dropped.
    pub(crate) fn restart(&mut self, keep_from: usize) -> Vec<BrakingVector> {
        let keep_from = keep_from.min(self.brakings.len());
        let keep = self.brakings.split_off(keep_from);
        let dropped = std::mem::replace(&mut self.brakings, keep);
        let brakings = std::mem::take(&mut self.brakings);
        *self = Evidence {
            brakings,
            braking_lag: self.braking_lag,
            forward_dirty: true,
            ..Evidence::new()
        };
        dropped
    }
}
