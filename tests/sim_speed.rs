//! Simulation speed. The hour-long ride is `#[ignore]`d in the default (debug) run; measure it with
//! `cargo test --release --test sim_speed -- --ignored --nocapture`.

use std::time::Instant;
use veloframe::sim::{simulate, Scenario};

#[test]
fn a_two_minute_ride_simulates_quickly_even_in_debug() {
    let scenario = Scenario::named("commute_hills").expect("known");
    let start = Instant::now();
    let ride = simulate(&scenario, 1, 120.0);
    let seconds = start.elapsed().as_secs_f64();
    assert_eq!(ride.samples.len(), 12_001);
    assert!(seconds < 5.0, "120 s of riding took {seconds} s");
}

#[test]
#[ignore = "timing; run in release"]
fn an_hour_long_ride_takes_a_few_seconds_in_release() {
    let scenario = Scenario::named("commute_hills").expect("known");
    let start = Instant::now();
    let ride = simulate(&scenario, 1, 3600.0);
    let seconds = start.elapsed().as_secs_f64();
    println!("3600 s ride: {} rows in {seconds:.2} s", ride.samples.len());
    assert_eq!(ride.samples.len(), 360_001);
    assert!(seconds < 5.0, "an hour of riding took {seconds} s");
}

/// Simulates an hour of `commute_hills` in a variant and prints the time (no timed assertion: the
/// figures in docs/simulator.md come from here, with the command beside them).
fn hour_in_variant(variant: &str) {
    let scenario = Scenario::named("commute_hills")
        .and_then(|s| s.with_variant(variant))
        .expect("known");
    let start = Instant::now();
    let ride = simulate(&scenario, 1, 3600.0);
    let seconds = start.elapsed().as_secs_f64();
    println!(
        "3600 s ride, {variant}: {} rows in {seconds:.2} s",
        ride.samples.len()
    );
    assert_eq!(ride.samples.len(), 360_001);
}

#[test]
#[ignore = "timing; run in release"]
fn an_hour_long_ride_in_the_1khz_variant() {
    hour_in_variant("imu_1khz");
}

#[test]
#[ignore = "timing; run in release"]
fn an_hour_long_ride_with_all_alternative_models() {
    hour_in_variant("all_alternatives");
}
