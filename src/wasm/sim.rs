//! The simulator at the boundary (cargo feature `sim`): scenario names and simulated rides.

use wasm_bindgen::prelude::*;

use crate::read::SpeedSource;
use crate::sim::{Scenario, SimulatedRide};
use crate::Error;

use super::{ride::ride_to_js, set_key, to_js};

/// Longest ride the page may ask for, seconds.
const MAX_DURATION_S: f64 = 4.0 * 3600.0;

/// Names of the simulator's scenarios (for the demo ride picker).
#[wasm_bindgen(js_name = scenarioNames)]
pub fn scenario_names() -> Vec<String> {
    Scenario::names().iter().map(|s| s.to_string()).collect()
}

/// Simulates `duration_s` of the named scenario; returns the ride and the name to show for it.
pub(crate) fn simulate(
    scenario: &str,
    seed: u64,
    duration_s: f64,
) -> crate::Result<(SimulatedRide, String)> {
    let s = Scenario::named(scenario).ok_or_else(|| {
        Error::InvalidArgument(format!(
            "unknown scenario {scenario:?}; known: {}",
            Scenario::names().join(", ")
        ))
    })?;
    if !(duration_s.is_finite() && duration_s > 0.0 && duration_s <= MAX_DURATION_S) {
        return Err(Error::InvalidArgument(format!(
            "simulate: duration {duration_s} s; expected more than 0 and at most 4 hours"
        )));
    }
    let name = format!(
        "simulated {scenario} (seed {seed}, {:.0} min)",
        duration_s / 60.0
    );
    Ok((crate::sim::simulate(&s, seed, duration_s), name))
}

/// A simulated ride as `readRideBytes` returns a read one, plus its `truth` (rotation, biases,
/// events as ridden).
#[wasm_bindgen(js_name = simulateRide, unchecked_return_type = "RideData & { truth: Record<string, unknown> }")]
pub fn simulate_ride(scenario: &str, seed: u64, duration_s: f64) -> Result<JsValue, JsError> {
    let (ride, name) = simulate(scenario, seed, duration_s)?;
    let samples = ride.samples;
    let has = |get: fn(&crate::Sample) -> Option<f64>| samples.iter().any(|s| get(s).is_some());
    // `read::Channels::of` does this for read rides but is private to `read`.
    let channels = crate::read::Channels {
        has_speed: has(|s| s.speed_mps),
        has_cadence: has(|s| s.cadence_rpm),
        has_pressure: has(|s| s.pressure_pa),
        speed_source: if has(|s| s.speed_mps) {
            SpeedSource::Wheel
        } else {
            SpeedSource::None
        },
    };
    let read = crate::read::Ride {
        samples,
        warnings: Vec::new(),
        format: "simulation".to_string(),
        source_name: name,
        channels,
    };
    let object = ride_to_js(&read)?;
    set_key(&object, "truth", &to_js(&ride.truth)?)?;
    Ok(object)
}
