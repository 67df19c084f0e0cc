//! The estimator's clock: sample times to the microsecond, counted from the first sample.
//!
//! Every window, span and block edge compares times, and rows on a grid (100 Hz, or a file's
//! millisecond stamps) put many of those comparisons at an exact tie: a span of exactly 1 s, a
//! window edge on a sample. In seconds since some origin, whether such a tie falls in or out
//! depends on the origin's last bits, so the same ride stamped by another clock — a live page's
//! time since it opened, a Unix time — moved the mounting by up to 0.01° and its bound by about
//! 1 % (`tests/estimate_sim.rs::the_estimate_does_not_depend_on_when_the_clock_started`). Counted
//! in whole microseconds from the first sample, the ticks are the same whatever the origin, and
//! so is every comparison. A microsecond is far below any sample interval the estimator takes.
//!
//! What the estimator reports (event and snapshot times, times in warnings) is turned back into
//! the caller's time. For times written with at most six decimals the round trip gives back the
//! very same number.

/// Microseconds per second.
const US_PER_S: f64 = 1e6;
/// Beyond this many microseconds (2⁵³, about 285 years) whole microseconds are no longer exact
/// in an `f64`: such times are counted in plain seconds from the first sample.
const MAX_EXACT_US: f64 = 9_007_199_254_740_992.0;

/// The clock of one estimator; set by the first finite time it reads.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct Clock {
    origin: Option<Origin>,
}

/// The first sample's time.
#[derive(Debug, Clone, Copy)]
enum Origin {
    /// In whole microseconds.
    Microseconds(f64),
    /// In seconds (a time too large for whole microseconds).
    Seconds(f64),
}

impl Clock {
    /// The estimator's time of a sample time `time_s` (s): whole microseconds since the first
    /// finite time read, in seconds. A time that is not finite stays as it is (it is rejected).
    #[inline]
    pub(crate) fn internal(&mut self, time_s: f64) -> f64 {
        if !time_s.is_finite() {
            return time_s;
        }
        let us = (time_s * US_PER_S).round();
        let origin = *self.origin.get_or_insert(if us.abs() < MAX_EXACT_US {
            Origin::Microseconds(us)
        } else {
            Origin::Seconds(time_s)
        });
        match origin {
            Origin::Microseconds(o) if us.abs() < MAX_EXACT_US => (us - o) / US_PER_S,
            Origin::Microseconds(o) => time_s - o / US_PER_S,
            Origin::Seconds(o) => time_s - o,
        }
    }

    /// The caller's time (s) of an estimator time `t` (s).
    pub(crate) fn user(&self, t: f64) -> f64 {
        match self.origin {
            Some(Origin::Microseconds(o)) => {
                let us = (t * US_PER_S).round();
                if t.is_finite() && us.abs() < MAX_EXACT_US {
                    (us + o) / US_PER_S
                } else {
                    t + o / US_PER_S
                }
            }
            Some(Origin::Seconds(o)) => t + o,
            None => t,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Times with at most six decimals come back as the same numbers, and the estimator's times
    /// start at 0.
    #[test]
    fn decimal_times_round_trip_exactly() {
        let mut clock = Clock::default();
        let times = [12.34, 12.35, 18.01, 1_700_000_000.123_456, 99.999_999];
        assert_eq!(clock.internal(times[0]), 0.0);
        for t in times {
            let internal = clock.internal(t);
            assert_eq!(clock.user(internal), t, "{t}");
        }
        assert_eq!(clock.internal(12.35), 0.01);
    }

    /// The same ride stamped from another origin reads the same estimator times, bit for bit.
    #[test]
    fn the_origin_does_not_change_the_ticks() {
        for offset_s in [0.1, 1234.567, 259_200.25, 1.7e9] {
            let (mut a, mut b) = (Clock::default(), Clock::default());
            for k in 0..100_000 {
                let t = f64::from(k) * 0.01;
                assert_eq!(
                    a.internal(t),
                    b.internal(t + offset_s),
                    "k {k}, offset {offset_s}"
                );
            }
        }
    }

    /// Times beyond whole microseconds in an `f64`, and times that are not finite, pass.
    #[test]
    fn huge_and_non_finite_times_pass() {
        let mut clock = Clock::default();
        assert!(clock.internal(f64::NAN).is_nan());
        assert_eq!(clock.internal(1e300), 0.0);
        let later = clock.internal(2e300);
        assert_eq!(clock.user(later), 2e300);
        assert_eq!(clock.internal(f64::INFINITY), f64::INFINITY);
    }
}
