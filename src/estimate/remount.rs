//! Remount detection: was the sensor moved on the bike during the ride?
//!
//! Two signs: the gravity direction in the sensor frame (5-s low-pass) leaves its long-run
//! direction (120-s low-pass) by more than `remount_min_angle_deg` for `remount_min_duration_s`
//! (slopes, braking and turns move it far less on a rigid mount); or the brakings from some point
//! on agree among themselves, those before too, but the two groups disagree (a remount about the
//! vertical, which gravity does not show).

use super::solve::BrakingVector;
use super::Settings;
use crate::frame::Vec3;

/// Time constant of the fast gravity-direction filter, s.
const GRAVITY_FAST_S: f64 = 5.0;
/// Time constant of the slow gravity-direction filter, s.
const GRAVITY_SLOW_S: f64 = 120.0;
/// The filters take a new block mean this often, s.
const CHECK_INTERVAL_S: f64 = 0.5;
/// Two braking groups are different mountings when their means differ by this many cones.
const SPLIT_CONES: f64 = 3.0;

/// The gravity-direction watch.
#[derive(Debug, Clone)]
pub(crate) struct RemountWatch {
    fast: Vec3,
    slow: Vec3,
    seen: bool,
    time_s: f64,
    mark_sum: Vec3,
    mark_n: f64,
    since_s: Option<f64>,
    next_check_s: f64,
}

impl Default for RemountWatch {
    fn default() -> Self {
        RemountWatch {
            fast: Vec3::zeros(),
            slow: Vec3::zeros(),
            seen: false,
            time_s: 0.0,
            mark_sum: Vec3::zeros(),
            mark_n: 0.0,
            since_s: None,
            next_check_s: f64::NEG_INFINITY,
        }
    }
}

impl RemountWatch {
    /// Looks at the running accelerometer sums (nothing per sample: every 0.5 s the filters take
    /// the block mean). Returns the angle moved, deg, when a remount is seen.
    #[inline]
    pub(crate) fn check(
        &mut self,
        t: f64,
        acc_sum: Vec3,
        n_sum: f64,
        settings: &Settings,
    ) -> Option<f64> {
        if t < self.next_check_s {
            return None;
        }
        let n = n_sum - self.mark_n;
        if n <= 0.0 {
            return None;
        }
        let mean = (acc_sum - self.mark_sum) / n;
        self.mark_sum = acc_sum;
        self.mark_n = n_sum;
        self.next_check_s = t + CHECK_INTERVAL_S;
        if !self.seen {
            self.fast = mean;
            self.slow = mean;
            self.seen = true;
            self.time_s = t;
            return None;
        }
        let dt = (t - self.time_s).clamp(0.0, 5.0);
        self.time_s = t;
        self.fast += (mean - self.fast) * (dt / GRAVITY_FAST_S).min(1.0);
        self.slow += (mean - self.slow) * (dt / GRAVITY_SLOW_S).min(1.0);
        let angle = self.fast.angle(&self.slow).to_degrees();
        if angle <= settings.remount_min_angle_deg {
            self.since_s = None;
            return None;
        }
        let since = *self.since_s.get_or_insert(t);
        (t - since >= settings.remount_min_duration_s).then_some(angle)
    }

    /// The recent gravity direction (5-s low-pass), m/s², sensor frame.
    pub(crate) fn recent_gravity(&self) -> Vec3 {
        self.fast
    }

    /// After a restart: the long-run direction and the sums start from the recent direction.
    pub(crate) fn restart_from(&mut self, acc_sum: Vec3, n_sum: f64) {
        self.mark_sum = acc_sum;
        self.mark_n = n_sum;
        self.slow = self.fast;
        self.since_s = None;
    }
}

/// The brakings from index `k` on agree among themselves, those before too, but the two groups
/// disagree: the sensor was remounted. Returns the latest such `k`.
pub(crate) fn braking_split(v: &[BrakingVector], cone_deg: f64) -> Option<usize> {
    let spread = |part: &[BrakingVector]| -> (Vec3, f64) {
        let sum: Vec3 = part.iter().map(|b| b.deceleration_sf.normalize()).sum();
        let mean = sum.normalize();
        let rms = (part
            .iter()
            .map(|b| b.deceleration_sf.angle(&mean).to_degrees().powi(2))
            .sum::<f64>()
            / part.len() as f64)
            .sqrt();
        (mean, rms)
    };
    (2..v.len().saturating_sub(1)).rev().find(|&k| {
        let (ma, sa) = spread(&v[..k]);
        let (mb, sb) = spread(&v[k..]);
        sa <= cone_deg && sb <= cone_deg && ma.angle(&mb).to_degrees() > SPLIT_CONES * cone_deg
    })
}
