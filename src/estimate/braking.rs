//! Braking detection from wheel-speed updates (paper §3.1, eqs. 3–5).
//!
//! A braking is a run of consecutive speed updates whose speed falls at least
//! `braking_min_deceleration_mps2` (continuing while it falls at least half that), starting above
//! `braking_min_speed_mps` and lasting `braking_min_duration_s`, preceded by
//! `braking_steady_window_s` of steady speed. The wheel speed at a pulse is the mean over the
//! previous revolution, so the accelerometer windows are shifted back by half the pulse interval.
//! The estimator then takes `m_I` (mean accelerometer in the steady window) and `m_II` (mean during
//! the braking): `a_dec = m_II − m_I`, and checks the gyroscope.

use super::acceleration::LAGS_S;
use super::ring::Ring;
use super::speed::SpeedUpdate;
use super::status::Rejection;
use super::window::{braking_stats, BrakingStats, RecentImu};
use super::{Method, Settings};
use crate::frame::Vec3;

/// A detected braking, before the accelerometer and gyroscope checks.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct BrakingCandidate {
    /// Steady window start (m_I), s.
    pub steady_start_s: f64,
    /// Braking start = steady window end, s.
    pub start_s: f64,
    /// Braking end, s.
    pub end_s: f64,
    /// Speed-derived mean deceleration over the braking, m/s² (positive).
    pub deceleration_mps2: f64,
    /// Why the speed data alone rules it out (no steady speed before).
    pub speed_problem: Option<Rejection>,
}

/// Streaming braking detector.
#[derive(Debug, Clone)]
pub(crate) struct BrakingDetector {
    recent: Ring<SpeedUpdate>,
    active: Option<(SpeedUpdate, SpeedUpdate)>,
}

impl Default for BrakingDetector {
    fn default() -> Self {
        BrakingDetector {
            recent: Ring::new(64),
            active: None,
        }
    }
}

impl BrakingDetector {
    /// Forgets everything (time gap).
    pub(crate) fn restart(&mut self) {
        self.recent.clear();
        self.active = None;
    }

    /// Feeds one speed update; returns a braking that just ended.
    pub(crate) fn on_update(
        &mut self,
        update: SpeedUpdate,
        settings: &Settings,
    ) -> Option<BrakingCandidate> {
        let previous = self.recent.last().copied();
        self.recent.push(update);
        let deceleration = -update.acceleration_mps2;
        if let Some((start, end)) = self.active {
            if deceleration.is_finite()
                && deceleration >= 0.5 * settings.braking_min_deceleration_mps2
            {
                self.active = Some((start, update));
                return None;
            }
            self.active = None;
            return self.finish(start, end, settings);
        }
        if let Some(prev) = previous {
            if deceleration.is_finite()
                && deceleration >= settings.braking_min_deceleration_mps2
                && prev.speed_mps >= settings.braking_min_speed_mps
            {
                self.active = Some((prev, update));
            }
        }
        None
    }

    fn finish(
        &self,
        start: SpeedUpdate,
        end: SpeedUpdate,
        settings: &Settings,
    ) -> Option<BrakingCandidate> {
        let duration = end.time_s - start.time_s;
        if duration < settings.braking_min_duration_s {
            return None;
        }
        let deceleration = (start.speed_mps - end.speed_mps) / duration;
        if deceleration < settings.braking_min_deceleration_mps2 {
            return None;
        }
        // Pulse speed = mean over the previous revolution: shift back by half an interval.
        let first_interval = self
            .recent
            .iter()
            .find(|u| u.time_s > start.time_s)
            .map(|u| u.since_previous_s)
            .filter(|dt| dt.is_finite())
            .unwrap_or(0.0);
        let shift = 0.5 * first_interval;
        let window = settings.braking_steady_window_s;
        // Steady speed over (start − window, start]: every update in it must be a valid pair
        // (no stop), some update must lie at or before the window start (coverage), and the
        // speeds may spread by at most `steady_max_acceleration · window` (single pulse pairs are
        // too noisy: pulse times are quantised to the sample period).
        let band = settings.braking_steady_max_acceleration_mps2 * window;
        let (mut vmin, mut vmax) = (f64::INFINITY, f64::NEG_INFINITY);
        let mut covered = false;
        let mut problem = None;
        for u in self.recent.iter().rev() {
            if u.time_s > start.time_s {
                continue;
            }
            vmin = vmin.min(u.speed_mps);
            vmax = vmax.max(u.speed_mps);
            if u.time_s <= start.time_s - window {
                covered = true;
                break;
            }
            if !u.acceleration_mps2.is_finite() {
                problem = Some(Rejection::NoSteadySpeed);
                break;
            }
        }
        if problem.is_none() && !covered {
            problem = Some(Rejection::NoSteadySpeed);
        }
        if problem.is_none() && vmax - vmin > band {
            problem = Some(Rejection::SpeedNotSteady);
        }
        Some(BrakingCandidate {
            steady_start_s: start.time_s - shift - window,
            start_s: start.time_s - shift,
            end_s: end.time_s - shift,
            deceleration_mps2: deceleration,
            speed_problem: problem,
        })
    }
}

/// What the accelerometer and gyroscope say of a braking candidate: its deceleration vector
/// (sensor frame, m/s²) when one could be taken, and why it is rejected, if it is (a rejection key
/// without numbers, and the reason in words).
pub(crate) struct BrakingOutcome {
    pub vector: Option<Vec3>,
    pub rejection: Option<(Rejection, String)>,
}

/// `a_dec = m_II − m_I` with the robust method's pitch correction, and the checks: steady speed
/// before, no turning, no large attitude change, magnitude consistent with the wheel speed.
pub(crate) fn braking_vector(
    recent: &RecentImu,
    c: &BrakingCandidate,
    gyro_bias_dps: Vec3,
    s: &Settings,
) -> BrakingOutcome {
    let Some(st) = braking_stats(recent, c.steady_start_s, c.start_s, c.end_s, gyro_bias_dps)
    else {
        let key = Rejection::BrakingLongerThanBuffer;
        return BrakingOutcome {
            vector: None,
            rejection: Some((key, key.name().to_string())),
        };
    };
    let a = corrected_deceleration(&st, s.method);
    BrakingOutcome {
        vector: Some(a),
        rejection: braking_rejection(&st, c, a, s),
    }
}

/// The braking's deceleration vector (robust method) with its windows taken each lag of [`LAGS_S`]
/// earlier (`None` where the ring no longer holds them), so that the vector can follow the
/// speedometer's lag when the fit finds it later in the ride. `taken` is the vector already taken
/// at the lag of that index (its windows are not summed again).
pub(crate) fn vectors_at_lags(
    recent: &RecentImu,
    c: &BrakingCandidate,
    gyro_bias_dps: Vec3,
    taken: (usize, Vec3),
) -> [Option<Vec3>; LAGS_S.len()] {
    std::array::from_fn(|k| {
        if k == taken.0 {
            return Some(taken.1);
        }
        let lag = LAGS_S[k];
        let st = braking_stats(
            recent,
            c.steady_start_s - lag,
            c.start_s - lag,
            c.end_s - lag,
            gyro_bias_dps,
        )?;
        Some(corrected_deceleration(&st, Method::Robust))
    })
}

/// Robust: undo the *pitch* change between the windows, measured by the gyroscope (suspension
/// dive, road camber changes): gravity turned by −Δθ×g in the sensor frame, and the deceleration
/// is seen from the braking attitude (a_I = a_II + Δθ×a_II). Roll is not corrected: a balanced
/// bike keeps its specific force in its own x–z plane while rolling; yaw does not move gravity.
fn corrected_deceleration(st: &BrakingStats, method: Method) -> Vec3 {
    let raw = st.mean_braking_mps2 - st.mean_steady_mps2;
    let gravity_dir = st.mean_steady_mps2.normalize();
    let pitch_axis = gravity_dir.cross(&(-raw));
    if method != Method::Robust || pitch_axis.norm() <= 1e-9 {
        return raw;
    }
    let pitch_axis = pitch_axis.normalize();
    let dpitch = pitch_axis * st.attitude_change_rad.dot(&pitch_axis);
    let a_ii = raw + dpitch.cross(&st.mean_steady_mps2);
    a_ii + dpitch.cross(&a_ii)
}

fn braking_rejection(
    st: &BrakingStats,
    c: &BrakingCandidate,
    a: Vec3,
    s: &Settings,
) -> Option<(Rejection, String)> {
    let turn = st.mean_rate_dps.norm();
    let rotation_deg = st.attitude_change_rad.norm().to_degrees();
    let ratio = a.norm() / c.deceleration_mps2;
    let max_rotation_deg = if s.method == Method::Robust {
        s.braking_max_corrected_rotation_deg
    } else {
        s.braking_max_rotation_deg
    };
    if let Some(problem) = c.speed_problem {
        Some((problem, problem.name().to_string()))
    } else if turn > s.braking_max_turn_rate_dps {
        let reason = format!("turning during braking ({turn:.1} °/s)");
        Some((Rejection::TurningDuringBraking, reason))
    } else if rotation_deg > max_rotation_deg {
        let reason = format!("orientation changed by {rotation_deg:.1}° during braking");
        Some((Rejection::OrientationChanged, reason))
    } else if !(ratio <= s.braking_magnitude_ratio_max
        && ratio >= 1.0 / s.braking_magnitude_ratio_max)
    {
        let reason = format!(
            "deceleration {:.2} m/s² disagrees with wheel speed ({:.2} m/s²)",
            a.norm(),
            c.deceleration_mps2
        );
        Some((Rejection::DecelerationDisagrees, reason))
    } else {
        None
    }
}

#[cfg(test)]
mod tests {
    use super::super::speed::SpeedTracker;
    use super::*;

    fn pulses(profile: impl Fn(f64) -> f64, until_s: f64) -> Vec<SpeedUpdate> {
        // One pulse per 2.1 m wheel revolution.
        let mut tracker = SpeedTracker::default();
        let mut out = Vec::new();
        let (mut t, mut dist, mut last_pulse_t, mut next) = (0.0, 0.0, 0.0, 2.1);
        while t < until_s {
            t += 0.01;
            dist += profile(t) * 0.01;
            if dist >= next {
                next += 2.1;
                let v = 2.1 / (t - last_pulse_t);
                last_pulse_t = t;
                if let Some(u) = tracker.update(t, Some(v), None, 3.0) {
                    out.push(u);
                }
            }
        }
        out
    }

    /// The brakings a default-settings detector finds in the speed updates of `profile`.
    fn brakings(profile: impl Fn(f64) -> f64, until_s: f64) -> Vec<BrakingCandidate> {
        let settings = Settings::default();
        let mut d = BrakingDetector::default();
        pulses(profile, until_s)
            .into_iter()
            .filter_map(|u| d.on_update(u, &settings))
            .collect()
    }

    #[test]
    fn braking_step_after_steady_speed_is_found() {
        // 6 m/s steady for 10 s, then 1.5 m/s² braking down to 1.5 m/s, then steady.
        let profile = |t: f64| {
            if t < 10.0 {
                6.0
            } else {
                (6.0 - 1.5 * (t - 10.0)).max(1.5)
            }
        };
        let found = brakings(profile, 20.0);
        assert_eq!(found.len(), 1, "{found:?}");
        let b = found[0];
        assert_eq!(b.speed_problem, None);
        assert!((b.start_s - 10.0).abs() < 0.6, "{b:?}");
        // The last pulse averages over a revolution that is partly steady again: the end (and
        // the mean deceleration over the span) are smeared by up to one slow revolution.
        assert!(b.end_s > 12.8 && b.end_s < 14.5, "{b:?}");
        assert!(
            b.deceleration_mps2 > 0.9 && b.deceleration_mps2 < 1.6,
            "{b:?}"
        );
    }

    #[test]
    fn braking_right_after_accelerating_has_no_steady_window() {
        let profile = |t: f64| {
            if t < 10.0 {
                2.0 + 0.4 * t
            } else {
                (6.0 - 1.5 * (t - 10.0)).max(1.5)
            }
        };
        let found = brakings(profile, 20.0);
        assert_eq!(found.len(), 1);
        assert_eq!(found[0].speed_problem, Some(Rejection::SpeedNotSteady));
    }
}
