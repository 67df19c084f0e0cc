//! Why the estimate is not further along: each reason with a code, its sentence and, where it
//! applies, how much of what is still needed has been seen — so that a page can tell a rider what
//! to do ("2 more brakings from above 7 km/h", "pedal steadily for 1 more minute").

use super::evidence::Evidence;
use super::resolve::Solution;
use super::status::{Reason, ReasonCode, Status};
use super::{ModeChoice, Settings};
use crate::STANDARD_GRAVITY_MPS2;

/// What the reasons are built from besides the evidence and the solution.
pub(crate) struct Inputs<'a> {
    pub settings: &'a Settings,
    pub solution: &'a Solution,
    pub evidence: &'a Evidence,
    pub has_speed: bool,
    pub cadence_seen: bool,
    pub pressure_seen: bool,
    /// Mean IMU sample rate so far, Hz (`None` before a second of data).
    pub sample_rate_hz: Option<f64>,
    /// Brakings rejected when detected (before the consensus).
    pub brakings_rejected: u64,
}

/// The reasons, most fundamental first.
pub(crate) fn reasons(i: &Inputs) -> Vec<Reason> {
    let sol = i.solution;
    if let Some(r) = &sol.not_rigid {
        return vec![Reason::new(ReasonCode::MountNotRigid, r.clone())];
    }
    if sol.status == Status::Calibrated {
        return Vec::new();
    }
    let mut out = Vec::new();
    if let Some(rate) = i
        .sample_rate_hz
        .filter(|r| *r < i.settings.min_sample_rate_hz)
    {
        let need = i.settings.min_sample_rate_hz;
        out.push(Reason::counted(
            ReasonCode::SampleRateTooLow,
            format!(
                "the IMU is sampled at {rate:.1} Hz; the method needs at least {need:.0} Hz \
                 (braking windows and the pedalling sway at the cadence)"
            ),
            rate,
            need,
            "Hz",
        ));
    }
    if !i.has_speed {
        out.push(Reason::new(
            ReasonCode::NoSpeed,
            "no speed sensor: brakings and constant-speed events cannot be detected",
        ));
    }
    brakings(i, &mut out);
    pedalling(i, &mut out);
    bounds(i, &mut out);
    if let Some(n) = &sol.mode_note {
        out.push(Reason::new(ReasonCode::ModeMismatch, n.clone()));
    }
    constant_speed(i, &mut out);
    if sol.rotation.is_none() && out.is_empty() {
        out.push(Reason::new(
            ReasonCode::NotDetermined,
            "orientation not determined yet",
        ));
    }
    out
}

fn brakings(i: &Inputs, out: &mut Vec<Reason>) {
    let s = i.settings;
    let have = i.evidence.accepted_brakings;
    let need = if i.solution.rotation.is_none() {
        s.orientation_min_braking_events
    } else {
        s.calibrated_min_braking_events
    } as usize;
    if have >= need || !i.has_speed {
        return;
    }
    let rejected = i.brakings_rejected as usize + i.evidence.brakings.len() - have;
    let kmh = (s.braking_min_speed_mps * 3.6).round();
    let more = need - have;
    let message = if have == 0 && rejected > 0 {
        format!(
            "no usable braking yet ({rejected} rejected, see events): brake firmly from above \
             {kmh} km/h, riding straight"
        )
    } else if have == 0 {
        "no braking seen yet".to_string()
    } else {
        format!("only {have} usable braking(s) so far ({need} needed): {more} more from above {kmh} km/h")
    };
    out.push(Reason::counted(
        ReasonCode::MoreBrakings,
        message,
        have as f64,
        need as f64,
        "brakings",
    ));
}

fn pedalling(i: &Inputs, out: &mut Vec<Reason>) {
    let s = i.settings;
    if s.mode == ModeChoice::TwoD {
        return;
    }
    let windows = i.evidence.sway_windows;
    let need_windows = u64::from(s.calibrated_min_sway_windows);
    if i.solution.is_2d || windows >= need_windows {
        return;
    }
    let have_s = i.evidence.sway_duration_s;
    let need_s = need_windows as f64 * s.sway_window_s;
    let message = if windows == 0 && !i.cadence_seen {
        "no cadence channel, and no pedalling line found in the gyroscope yet: pedal steadily"
            .to_string()
    } else if windows == 0 {
        "no steady pedalling yet: pedal steadily, riding straight".to_string()
    } else {
        format!(
            "only {windows} pedalling windows so far ({need_windows} needed): pedal steadily for \
             {:.0} more s",
            (need_s - have_s).max(0.0)
        )
    };
    let code = if windows == 0 && !i.cadence_seen {
        ReasonCode::NoCadence
    } else {
        ReasonCode::MorePedalling
    };
    out.push(Reason::counted(code, message, have_s, need_s, "s"));
}

fn bounds(i: &Inputs, out: &mut Vec<Reason>) {
    let s = i.settings;
    let sol = i.solution;
    if let Some(b) = sol.bound_deg {
        let need = s.calibrated_max_orientation_bound_95_deg;
        if b > need {
            out.push(Reason::counted(
                ReasonCode::OrientationBound,
                format!("orientation known to ±{b:.1}° (95 %), {need:.1}° needed"),
                b,
                need,
                "deg",
            ));
        }
    }
    if let Some(b) = sol.acc_bias_bound_sf {
        let g = b.iter().fold(0.0_f64, |m, v| m.max(*v)) / STANDARD_GRAVITY_MPS2;
        let need = s.calibrated_max_acc_bias_bound_95_g;
        if g > need {
            out.push(Reason::counted(
                ReasonCode::BiasBound,
                format!("accelerometer bias known to ±{g:.3} g (95 %), {need} g needed"),
                g,
                need,
                "g",
            ));
        }
    }
}

fn constant_speed(i: &Inputs, out: &mut Vec<Reason>) {
    let s = i.settings;
    if !i.pressure_seen {
        out.push(Reason::new(
            ReasonCode::NoBarometer,
            "no barometer: x/z biases cannot be estimated",
        ));
        return;
    }
    let have = i.evidence.bias.cs_count;
    let need = s.calibrated_min_constant_speed_events;
    if have < need {
        out.push(Reason::counted(
            ReasonCode::MoreConstantSpeed,
            format!(
                "only {have} constant-speed events so far ({need} needed for the biases): ride \
                 steadily for a while"
            ),
            f64::from(have),
            f64::from(need),
            "events",
        ));
    }
}
