//! The streaming mounting and bias estimator (Schnee et al. 2020, and the improved default method).
//!
//! Samples go in one at a time ([`Estimator::update`]); the estimate ([`Estimator::estimate`])
//! improves online. The hot path does not allocate: raw samples live in a preallocated ring buffer
//! and event windows are analysed when they end.
//!
//! - [`speed`](self) — reed-switch speed updates, distance, timeouts.
//! - acceleration — the forward axis fitted over every speed change of the ride.
//! - braking — deceleration vectors `a_dec = m_II − m_I` (eqs. 3–5).
//! - sway — the sway plane at the cadence frequency (eq. 6; the paper's "tip-steer").
//! - standstill — gyroscope bias.
//! - slope, bias — road grade from the barometer (eq. 13) and accelerometer biases (eq. 14).
//! - solve — rotation from the event vectors (eqs. 7–11); resolve — from all the evidence to the
//!   solution and its status; bound — the 95 % bounds from the data.
//! - evidence — everything the accepted events contributed, reset as one on a remount.
//! - handlebar, remount — the mount checks (handlebar phone, loose mount, remount).
//! - reasons — why the estimate is not further along, with codes and counts.
//!
//! See `docs/estimator.md` for the method, the decisions where the paper is ambiguous, and the
//! accuracy figures.

/// `Add` and `Sub` field by field for a struct of sums (the acceleration fit's and the recent
/// samples' running and per-block sums): `fieldwise_sums!(Sums { a, b, n });`.
macro_rules! fieldwise_sums {
    ($t:ident { $($field:ident),+ $(,)? }) => {
        impl std::ops::Add for $t {
            type Output = $t;
            fn add(self, o: $t) -> $t {
                $t { $($field: self.$field + o.$field),+ }
            }
        }

        impl std::ops::Sub for $t {
            type Output = $t;
            fn sub(self, o: $t) -> $t {
                $t { $($field: self.$field - o.$field),+ }
            }
        }
    };
}

mod acceleration;
mod bias;
mod blocks;
mod bound;
mod braking;
mod clock;
mod estimator;
mod evidence;
mod handlebar;
mod reasons;
mod remount;
mod resolve;
mod ring;
mod settings;
mod slope;
mod solve;
mod speed;
mod standstill;
mod status;
mod sway;
mod window;

pub use crate::frame::Mode;
pub use estimator::Estimator;
pub use handlebar::MountDiagnostics;
pub use settings::{Method, ModeChoice, Settings};
pub use slope::altitude_from_pressure_m;
pub use status::{
    Estimate, Event, EventCounts, EventKind, Reason, ReasonCode, Rejection, Snapshot, Status,
};
