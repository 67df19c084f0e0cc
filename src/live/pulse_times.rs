//! Per-revolution values from a CSC or Cycling Power notification, as a ride file holds them.
//!
//! A notification reports the cumulative revolutions and the time of the *last* one, about once a
//! second, so a wheel at 25 km/h brings 3 revolutions per notification and only their mean rate is
//! known. A ride file from a one-pulse-per-revolution sensor holds one value per revolution, at its
//! end. The estimator's braking detector works on those values (it looks for 1.5 s of steady speed,
//! then a fall between consecutive values), so one mean per second, stamped when it was received,
//! delays a braking's start and widens its steady window.
//!
//! [`pulses`] spreads the span's revolutions evenly between the previous reading's event time and
//! this one's, each with the span's mean rate: the last time and the mean are measured, the
//! intermediate times are not. (Measured on the simulated 10-minute ride of
//! `tests/live_matches_file.rs`: evenly spaced revolutions came 0.37° from the file's mounting with
//! the file's 8 brakings; a rate changing linearly across the span (slope from the previous span)
//! 0.47° and 7 brakings; a monotone cubic through the cumulative count 1.0° and 6 — both overshoot
//! at a braking's onset and fail the detector's steady-speed check.)

/// One revolution: its end time (receive clock, s) and the mean rate over it (revolutions/s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pulse {
    /// End of the revolution, s.
    pub time_s: f64,
    /// Mean over the revolution, revolutions per second.
    pub revolutions_per_s: f64,
}

/// The `revolutions` (≥ 1) of a span of `duration_s` (> 0) that ended at `last_event_s`, evenly
/// spaced; nothing for an empty or non-positive span.
pub fn pulses(revolutions: u32, duration_s: f64, last_event_s: f64) -> Vec<Pulse> {
    if revolutions == 0 || !duration_s.is_finite() || duration_s <= 0.0 {
        return Vec::new();
    }
    let step_s = duration_s / f64::from(revolutions);
    let start_s = last_event_s - duration_s;
    (1..=revolutions)
        .map(|k| Pulse {
            time_s: if k == revolutions {
                last_event_s
            } else {
                start_s + f64::from(k) * step_s
            },
            revolutions_per_s: 1.0 / step_s,
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn revolutions_are_spread_evenly_and_the_last_one_ends_at_the_event_time() {
        let got = pulses(4, 2.0, 10.0);
        assert_eq!(got.len(), 4);
        for (k, p) in got.iter().enumerate() {
            assert!((p.time_s - (8.5 + 0.5 * k as f64)).abs() < 1e-12, "{got:?}");
            assert!((p.revolutions_per_s - 2.0).abs() < 1e-12);
        }
        assert_eq!(got[3].time_s, 10.0);
    }

    #[test]
    fn one_revolution_is_the_measured_value_and_empty_spans_give_nothing() {
        assert_eq!(
            pulses(1, 0.5, 3.0),
            vec![Pulse {
                time_s: 3.0,
                revolutions_per_s: 2.0
            }]
        );
        assert!(pulses(0, 1.0, 3.0).is_empty());
        assert!(pulses(2, 0.0, 3.0).is_empty());
        assert!(pulses(2, f64::NAN, 3.0).is_empty());
    }
}
