//! Per-revolution values from a CSC or Cycling Power notification, as a ride file holds them.
//!
//! A notification reports the cumulative revolutions and the time of the *last* one, about once a
//! second, so a wheel at 25 km/h brings 3 revolutions per notification and only their mean rate is
//! known. A ride file from a one-pulse-per-revolution sensor holds one value per revolution, at its
//! end: the mean rate over that revolution. The estimator works on those values (the braking
//! detector looks for 1.5 s of steady speed, then a fall between consecutive values; the forward
//! axis fit cuts the values into spans of ≥ 1 s, each value centred half its interval back).
//!
//! [`pulses`] places the span's revolutions under a rate that changes **linearly** across the span:
//! through the previous span's mean at the previous span's midpoint and this span's mean at this
//! span's midpoint (a line through two midpoint means integrates to exactly this span's count, so
//! the measured count and the last event time are kept). Each revolution's value is its own mean
//! rate (1 / its duration), as a pulse sensor's file holds it, so consecutive values differ and
//! every one is a speed update. Without a preceding span (the first one, after a stop or a
//! resynchronisation) the rate is constant: evenly spaced revolutions with the span's mean. The
//! slope is limited so that no revolution's rate falls below a tenth of the mean.
//!
//! A span longer than the decay timeout holds a rest: the first notification after a stop (or
//! after connecting to a standing wheel) counts the revolutions since the last one before the stop,
//! and spreading them over the whole span put slow revolutions (0.1–0.6 m/s) into the standstill
//! and paired the first real value after it with one of them (a bogus acceleration of several
//! m/s²). Such a span waits for the next one ([`RestartSpan`], [`pulses_from_rest`]): both spans'
//! revolutions are placed under a constant acceleration from rest through both last event times,
//! and the first revolution after rest gets no value, as in a pulse sensor's file.
//!
//! Measured (docs/live.md, "Event times on the sample clock"; seeds 1–8 of the simulated 10-minute
//! `commute_hills` ride, clean link, speeds put on the file's rows by a scratch harness): evenly
//! spaced revolutions with the span's mean — which the estimator sees as *one* update per
//! notification, at the first revolution, since it counts only changes of value — came 0.43°
//! (mean) from the file's mounting and 1.6 brakings off; the linear rate 0.32° and 1.1 brakings;
//! only the last revolution, with the span's mean, 0.41° and 1.25. Through the assembler
//! (`tests/live_matches_file.rs`, seed 7) the linear rate gives 0.52° and the file's 8 brakings.

/// One revolution: its end time (receive clock, s) and the mean rate over it (revolutions/s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pulse {
    /// End of the revolution, s.
    pub time_s: f64,
    /// Mean over the revolution, revolutions per second.
    pub revolutions_per_s: f64,
}

/// The span just before this one, ending where this one starts (for the slope of the rate).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PrecedingSpan {
    /// Its mean rate, revolutions per second.
    pub revolutions_per_s: f64,
    /// Its duration, s.
    pub duration_s: f64,
}

/// Lowest rate anywhere in the span, as a fraction of its mean (limits the slope).
const MIN_RATE_FRACTION: f64 = 0.1;

/// The `revolutions` (≥ 1) of a span of `duration_s` (> 0) that ended at `last_event_s`, under a
/// rate changing linearly from `preceding`'s mean (at its midpoint) through this span's mean (at
/// this span's midpoint), or constant without `preceding`; the last revolution ends at
/// `last_event_s`. Nothing for an empty or non-positive span.
pub fn pulses(
    revolutions: u32,
    duration_s: f64,
    last_event_s: f64,
    preceding: Option<PrecedingSpan>,
) -> Vec<Pulse> {
    if revolutions == 0 || !duration_s.is_finite() || duration_s <= 0.0 {
        return Vec::new();
    }
    let n = f64::from(revolutions);
    let mean = n / duration_s;
    let slope = preceding
        .filter(|p| {
            p.revolutions_per_s.is_finite()
                && p.revolutions_per_s > 0.0
                && p.duration_s.is_finite()
                && p.duration_s > 0.0
        })
        .map_or(0.0, |p| {
            let slope = (mean - p.revolutions_per_s) / (0.5 * (p.duration_s + duration_s));
            let limit = (1.0 - MIN_RATE_FRACTION) * mean / (0.5 * duration_s);
            slope.clamp(-limit, limit)
        });
    // rate(x) = r0 + slope·x over x ∈ [0, duration]; revolutions done by x: r0·x + slope·x²/2.
    let r0 = mean - 0.5 * slope * duration_s;
    let start_s = last_event_s - duration_s;
    let end_of = |k: f64| -> f64 {
        if slope.abs() < 1e-12 {
            k / mean
        } else {
            // The root of slope/2·x² + r0·x − k = 0 in [0, duration], written to avoid cancellation.
            2.0 * k / (r0 + (r0 * r0 + 2.0 * slope * k).max(0.0).sqrt())
        }
    };
    let mut previous_s = start_s;
    (1..=revolutions)
        .map(|k| {
            let time_s = if k == revolutions {
                last_event_s
            } else {
                start_s + end_of(f64::from(k)).clamp(0.0, duration_s)
            };
            let revolutions_per_s = 1.0 / (time_s - previous_s).max(1e-9);
            previous_s = time_s;
            Pulse {
                time_s,
                revolutions_per_s,
            }
        })
        .collect()
}

/// A span in which the wheel was at rest for a while (longer than the decay timeout): its
/// revolutions came after the wheel got going again, at times the span does not tell.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RestartSpan {
    /// Revolutions counted in it (≥ 1).
    pub revolutions: u32,
    /// Its start: the last revolution before the rest, s.
    pub start_s: f64,
    /// Its end: its last revolution, s.
    pub end_s: f64,
}

/// Where the first revolution after rest ends, in revolutions from the wheel's start: the sensor's
/// magnet passes at a random phase, on average half a revolution in. Revolution `k` (from 1) of a
/// restart ends at `k − 1 + FIRST_PULSE_REVOLUTIONS` revolutions.
const FIRST_PULSE_REVOLUTIONS: f64 = 0.5;

/// The revolutions of a [`RestartSpan`] and of the span after it (`revolutions` ending at
/// `end_s`) under a constant acceleration from rest, `R(t) = a/2·(t − t₀)²`, with revolution `k`
/// ending at `R = k − 1 + FIRST_PULSE_REVOLUTIONS` and the last revolutions of both spans at their
/// event times (so the counts and both last event times are kept and `a`, `t₀` follow). The first
/// revolution after rest carries no value: a pulse sensor's file holds none for it (its first
/// pulse only re-arms the sensor), and the time it took is not known. When the start would lie
/// before the restart span began (the wheel never stopped: the sensor was out of reach while it
/// turned), the restart's revolutions are spread evenly over it, each with its mean, and the next
/// span's follow [`pulses`].
pub fn pulses_from_rest(restart: RestartSpan, revolutions: u32, end_s: f64) -> Vec<Pulse> {
    let d = end_s - restart.end_s;
    if restart.revolutions == 0 || revolutions == 0 || !(d.is_finite() && d > 0.0) {
        return Vec::new();
    }
    let at = |k: u32| f64::from(k) - 1.0 + FIRST_PULSE_REVOLUTIONS;
    let total = restart.revolutions + revolutions;
    let n = at(restart.revolutions);
    // t_k = t₀ + x·√(R_k / R_n) with x = t_b − t₀; t_total = end_s gives x.
    let x = d / ((at(total) / n).sqrt() - 1.0);
    let start_s = restart.end_s - x;
    if !(x.is_finite() && x > 0.0 && start_s >= restart.start_s) {
        let duration_s = restart.end_s - restart.start_s;
        let mut out = pulses(restart.revolutions, duration_s, restart.end_s, None);
        let preceding = PrecedingSpan {
            revolutions_per_s: f64::from(restart.revolutions) / duration_s,
            duration_s,
        };
        out.extend(pulses(revolutions, d, end_s, Some(preceding)));
        return out;
    }
    let mut previous_s = start_s;
    (1..=total)
        .filter_map(|k| {
            let time_s = if k == restart.revolutions {
                restart.end_s
            } else if k == total {
                end_s
            } else {
                start_s + x * (at(k) / n).sqrt()
            };
            let revolutions_per_s = 1.0 / (time_s - previous_s).max(1e-9);
            previous_s = time_s;
            (k > 1).then_some(Pulse {
                time_s,
                revolutions_per_s,
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn without_a_preceding_span_revolutions_are_spread_evenly() {
        let got = pulses(4, 2.0, 10.0, None);
        assert_eq!(got.len(), 4);
        for (k, p) in got.iter().enumerate() {
            assert!((p.time_s - (8.5 + 0.5 * k as f64)).abs() < 1e-12, "{got:?}");
            assert!((p.revolutions_per_s - 2.0).abs() < 1e-9);
        }
        assert_eq!(got[3].time_s, 10.0);
    }

    #[test]
    fn a_falling_rate_spaces_the_revolutions_wider_and_keeps_count_and_last_time() {
        // Previous span: 4 rev/s over 1 s; this one: 3 revolutions in 1 s (3 rev/s). The rate
        // falls by 1 rev/s per second (midpoints 1 s apart): 3.5 rev/s at the start, 2.5 at the
        // end.
        let preceding = PrecedingSpan {
            revolutions_per_s: 4.0,
            duration_s: 1.0,
        };
        let got = pulses(3, 1.0, 10.0, Some(preceding));
        assert_eq!(got.len(), 3);
        assert_eq!(got[2].time_s, 10.0);
        // Revolution k ends where 3.5·x − x²/2 = k.
        for (k, p) in got.iter().enumerate() {
            let x = p.time_s - 9.0;
            assert!(
                (3.5 * x - 0.5 * x * x - (k + 1) as f64).abs() < 1e-9,
                "{got:?}"
            );
        }
        let rates: Vec<f64> = got.iter().map(|p| p.revolutions_per_s).collect();
        assert!(
            rates[0] > rates[1] && rates[1] > rates[2],
            "falling: {rates:?}"
        );
        assert!(rates[0] < 3.5 && rates[2] > 2.5, "{rates:?}");
    }

    #[test]
    fn a_steep_slope_is_limited_so_no_rate_goes_below_a_tenth_of_the_mean() {
        let preceding = PrecedingSpan {
            revolutions_per_s: 40.0,
            duration_s: 0.1,
        };
        let got = pulses(2, 1.0, 5.0, Some(preceding));
        assert_eq!(got.len(), 2);
        assert!(got[0].time_s > 4.0 && got[0].time_s < 5.0, "{got:?}");
        assert!(got
            .iter()
            .all(|p| p.revolutions_per_s.is_finite() && p.revolutions_per_s > 0.0));
    }

    #[test]
    fn one_revolution_is_the_measured_value_and_empty_spans_give_nothing() {
        let preceding = PrecedingSpan {
            revolutions_per_s: 1.0,
            duration_s: 1.0,
        };
        for p in [None, Some(preceding)] {
            assert_eq!(
                pulses(1, 0.5, 3.0, p),
                vec![Pulse {
                    time_s: 3.0,
                    revolutions_per_s: 2.0
                }]
            );
        }
        assert!(pulses(0, 1.0, 3.0, None).is_empty());
        assert!(pulses(2, 0.0, 3.0, None).is_empty());
        assert!(pulses(2, f64::NAN, 3.0, None).is_empty());
    }

    #[test]
    fn a_start_from_rest_follows_a_constant_acceleration_through_both_last_events() {
        // The wheel starts at t₀ = 10 s with R(t) = (t − 10)²: revolution k ends at R = k − 0.5.
        let end = |k: u32| 10.0 + (f64::from(k) - 0.5).sqrt();
        let restart = RestartSpan {
            revolutions: 2,
            start_s: 4.0,
            end_s: end(2),
        };
        let got = pulses_from_rest(restart, 3, end(5));
        // The first revolution after rest has no value; the others end where the model says.
        assert_eq!(got.len(), 4, "{got:?}");
        for (p, k) in got.iter().zip(2..) {
            assert!((p.time_s - end(k)).abs() < 1e-9, "{got:?}");
            let rate = 1.0 / (end(k) - end(k - 1));
            assert!((p.revolutions_per_s - rate).abs() < 1e-6, "{got:?}");
        }
        assert_eq!(got[0].time_s, restart.end_s);
        assert_eq!(got[3].time_s, end(5));
    }

    #[test]
    fn a_start_before_the_restart_span_falls_back_to_spread_revolutions() {
        // 10 revolutions in 3.5 s, then 1 in 1 s: the model's start would lie before 0.5 s.
        let restart = RestartSpan {
            revolutions: 10,
            start_s: 0.5,
            end_s: 4.0,
        };
        let got = pulses_from_rest(restart, 1, 5.0);
        assert_eq!(got.len(), 11, "{got:?}");
        assert!(got.iter().all(|p| p.time_s > 0.5 && p.time_s <= 5.0));
        assert!((got[0].revolutions_per_s - 10.0 / 3.5).abs() < 1e-9);
        assert_eq!(got[9].time_s, 4.0);
        assert_eq!(got[10].time_s, 5.0);
        assert!(pulses_from_rest(restart, 0, 5.0).is_empty());
        assert!(pulses_from_rest(restart, 2, 4.0).is_empty());
    }
}
