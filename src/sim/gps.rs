//! GPS speed ([`super::models::SpeedModel::Gps1hz`]): speed over ground (the horizontal part of the
//! velocity) once a second, lagging the true speed, with Doppler noise.

use std::collections::VecDeque;

use super::rng::Rng;

/// Time between fixes, s.
pub const GPS_PERIOD_S: f64 = 1.0;
/// Speed noise (1σ), m/s.
pub const GPS_SPEED_NOISE_MPS: f64 = 0.1;

/// A 1 Hz GPS receiver's speed output.
#[derive(Debug, Clone)]
pub struct GpsSpeed {
    lag_s: f64,
    next_fix_s: f64,
    /// (time s, horizontal speed m/s) reaching back at least `lag_s`.
    history: VecDeque<(f64, f64)>,
    rng: Rng,
}

impl GpsSpeed {
    /// A receiver lagging `lag_s`, whose first fix comes within the first second.
    pub fn new(lag_s: f64, mut rng: Rng) -> Self {
        let next_fix_s = rng.uniform(0.0, GPS_PERIOD_S);
        GpsSpeed {
            lag_s,
            next_fix_s,
            history: VecDeque::new(),
            rng,
        }
    }

    /// The lag, s.
    pub fn lag_s(&self) -> f64 {
        self.lag_s
    }

    /// Records the true horizontal speed at row time `t` and returns a fix when one is due: the
    /// speed at `t − lag` (linearly interpolated; 0 before the ride) plus noise, never negative.
    pub fn step(&mut self, t: f64, horizontal_speed_mps: f64) -> Option<f64> {
        self.history.push_back((t, horizontal_speed_mps));
        let lagged = t - self.lag_s;
        while self.history.len() > 2 && self.history[1].0 <= lagged {
            self.history.pop_front();
        }
        if t < self.next_fix_s {
            return None;
        }
        self.next_fix_s += GPS_PERIOD_S;
        let truth = self.speed_at(lagged);
        Some((truth + self.rng.gaussian(GPS_SPEED_NOISE_MPS)).max(0.0))
    }

    fn speed_at(&self, t: f64) -> f64 {
        let (t0, v0) = self.history[0];
        if t < t0 {
            return 0.0;
        }
        match self.history.get(1) {
            Some(&(t1, v1)) if t1 > t0 => v0 + (v1 - v0) * ((t - t0) / (t1 - t0)).min(1.0),
            _ => v0,
        }
    }
}
