//! Physical consistency of the simulated sensor data against the simulator's own truth.

use veloframe::frame::{angle_between_deg, from_rows, rotation_about, vec3, Vec3};
use veloframe::sim::{simulate, simulate_with_states, RideState, Scenario, SimulatedRide};
use veloframe::STANDARD_GRAVITY_MPS2 as G;

/// Readings turned back into the bike frame with the truth: offsets and scale errors removed,
/// rotated with the row's true mounting. Returns (specific force m/s², angular rate °/s).
fn readings_in_bike_frame(ride: &SimulatedRide, states: &[RideState]) -> Vec<(Vec3, Vec3)> {
    let truth = &ride.truth;
    ride.samples
        .iter()
        .zip(states)
        .map(|(sample, state)| {
            let w = 1.0 - (-state.time_s / truth.bias_drift_time_constant_s).exp();
            let acc = Vec3::from_fn(|i, _| {
                let bias = truth.acc_bias_sf_mps2[i] + w * truth.acc_bias_drift_sf_mps2[i];
                (sample.accelerometer_mps2[i] - bias) / (1.0 + truth.acc_scale_error[i])
            });
            let gyro = Vec3::from_fn(|i, _| {
                let bias = truth.gyro_bias_sf_dps[i] + w * truth.gyro_bias_drift_sf_dps[i];
                (sample.gyroscope_dps[i] - bias) / (1.0 + truth.gyro_scale_error[i])
            });
            let r = from_rows(state.rotation_sf_to_bf).expect("a rotation");
            (r * acc, r * gyro)
        })
        .collect()
}

fn moving_average(x: &[f64], half_width: usize) -> Vec<f64> {
    let mut prefix = vec![0.0];
    for v in x {
        prefix.push(prefix.last().copied().unwrap_or(0.0) + v);
    }
    (0..x.len())
        .map(|i| {
            let lo = i.saturating_sub(half_width);
            let hi = (i + half_width + 1).min(x.len());
            (prefix[hi] - prefix[lo]) / (hi - lo) as f64
        })
        .collect()
}

fn scenario(name: &str) -> Scenario {
    Scenario::named(name).expect("a library scenario")
}

#[test]
fn standstill_on_level_ground_reads_plus_g_on_bike_z() {
    let (ride, states) = simulate_with_states(&scenario("flat"), 11, 60.0);
    let bf = readings_in_bike_frame(&ride, &states);
    let mut sum = Vec3::zeros();
    let mut expected_sum = Vec3::zeros();
    let mut n = 0;
    for (i, s) in states.iter().enumerate() {
        // Stopped and settled (the first stop starts at t = 0).
        if s.speed_mps == 0.0 && s.roll_rate_rps.abs() < 1e-3 {
            sum += bf[i].0;
            let tilt = nalgebra::Rotation3::from_euler_angles(s.roll_rad, s.pitch_rad, 0.0);
            expected_sum += tilt.inverse() * Vec3::new(0.0, 0.0, G);
            n += 1;
        }
    }
    assert!(n > 100, "only {n} settled standstill rows");
    let mean = sum / n as f64;
    let expected = expected_sum / n as f64;
    assert!((mean - expected).norm() < 0.02, "{mean} vs {expected}");
    // A foot-down lean of at most 5° on a grade under 0.5 %: z carries nearly all of g.
    assert!(mean.z > G * 5.2_f64.to_radians().cos(), "{mean}");
    assert!((mean.norm() - G).abs() < 0.02, "{mean}");
}

#[test]
fn forward_specific_force_is_acceleration_plus_grade_share_of_gravity() {
    let (ride, states) = simulate_with_states(&scenario("commute_hills"), 5, 250.0);
    let bf = readings_in_bike_frame(&ride, &states);
    let measured: Vec<f64> = bf.iter().map(|(a, _)| a.x).collect();
    let model: Vec<f64> = states
        .iter()
        .map(|s| s.acceleration_mps2 + G * s.grade.atan().sin())
        .collect();
    let (m, e) = (moving_average(&measured, 50), moving_average(&model, 50));
    let rms = (m.iter().zip(&e).map(|(a, b)| (a - b).powi(2)).sum::<f64>() / m.len() as f64).sqrt();
    assert!(rms < 0.08, "rms difference {rms} m/s²");
    // Uphill at constant speed gives +x specific force.
    let uphill: Vec<f64> = (0..states.len())
        .filter(|&i| states[i].grade > 0.03 && states[i].acceleration_mps2.abs() < 0.1)
        .map(|i| m[i])
        .collect();
    assert!(uphill.len() > 200, "{} uphill rows", uphill.len());
    let mean_uphill = uphill.iter().sum::<f64>() / uphill.len() as f64;
    assert!(
        mean_uphill > 0.25,
        "uphill mean x specific force {mean_uphill}"
    );
    // Braking gives −x.
    let braking: Vec<f64> = (0..states.len())
        .filter(|&i| states[i].braking && states[i].acceleration_mps2 < -1.0)
        .map(|i| bf[i].0.x - G * states[i].grade.atan().sin())
        .collect();
    assert!(!braking.is_empty());
    assert!(braking.iter().sum::<f64>() / (braking.len() as f64) < -0.8);
}

#[test]
fn lateral_specific_force_averages_near_zero_riding_straight() {
    let (ride, states) = simulate_with_states(&scenario("flat"), 3, 250.0);
    let bf = readings_in_bike_frame(&ride, &states);
    let straight: Vec<f64> = (0..states.len())
        .filter(|&i| {
            let s = &states[i];
            s.lean_reference_rad == 0.0 && s.speed_mps > 3.0 && !s.braking
        })
        .map(|i| bf[i].0.y)
        .collect();
    assert!(straight.len() > 5000, "{} straight rows", straight.len());
    let mean = straight.iter().sum::<f64>() / straight.len() as f64;
    assert!(mean.abs() < 0.05, "mean lateral specific force {mean} m/s²");
}

#[test]
fn bends_lean_into_the_curve_with_iso_signs() {
    let (ride, states) = simulate_with_states(&scenario("flat"), 8, 300.0);
    let bf = readings_in_bike_frame(&ride, &states);
    let (mut left, mut right) = (0, 0);
    for (i, s) in states.iter().enumerate() {
        if s.lean_reference_rad.abs() > 8.0_f64.to_radians() && s.speed_mps > 3.0 {
            // ISO: leaning right (positive roll) goes with turning right (negative yaw rate).
            assert!(s.roll_rad * s.yaw_rate_rps < 0.0, "t = {}: {s:?}", s.time_s);
            // The gyroscope's yaw in the bike frame agrees in sign.
            assert!(bf[i].1.z * s.yaw_rate_rps > 0.0 || bf[i].1.z.abs() < 3.0);
            if s.yaw_rate_rps > 0.0 {
                left += 1;
            } else {
                right += 1;
            }
        }
    }
    assert!(
        left > 50 && right > 50,
        "left {left}, right {right} rows in bends"
    );
}

#[test]
fn gyroscope_content_at_the_cadence_frequency_lies_in_the_x_z_plane() {
    let (ride, states) = simulate_with_states(&scenario("flat"), 21, 200.0);
    let bf = readings_in_bike_frame(&ride, &states);
    let mut re = Vec3::zeros();
    let mut im = Vec3::zeros();
    let mut n = 0.0;
    for (i, s) in states.iter().enumerate() {
        if s.pedalling && s.lean_reference_rad == 0.0 && s.speed_mps > 2.0 {
            re += bf[i].1 * s.crank_angle_rad.cos();
            im += bf[i].1 * s.crank_angle_rad.sin();
            n += 1.0;
        }
    }
    assert!(n > 5000.0);
    let amplitude = Vec3::from_fn(|k, _| 2.0 * (re[k].powi(2) + im[k].powi(2)).sqrt() / n);
    let in_plane = (amplitude.x.powi(2) + amplitude.z.powi(2)).sqrt();
    assert!(amplitude.x > 0.3, "roll-rate sway {amplitude} °/s");
    assert!(amplitude.y < 0.15 * in_plane, "pitch content {amplitude}");
}

#[test]
fn same_seed_same_ride_other_seed_other_mounting() {
    let s = scenario("commute_hills");
    let a = simulate(&s, 99, 30.0);
    let b = simulate(&s, 99, 30.0);
    assert_eq!(a.samples, b.samples);
    assert_eq!(a.truth, b.truth);
    let c = simulate(&s, 100, 30.0);
    let (ra, rc) = (
        from_rows(a.truth.rotation_sf_to_bf).expect("rotation"),
        from_rows(c.truth.rotation_sf_to_bf).expect("rotation"),
    );
    assert!(angle_between_deg(&ra, &rc) > 1.0);
    assert_ne!(a.samples, c.samples);
    assert_eq!(a.samples.len(), 3001);
    assert!(simulate(&s, 1, f64::NAN).samples.is_empty());
}

#[test]
fn reed_switch_reports_only_at_pulses_and_zero_after_the_timeout() {
    let s = scenario("stop_and_go");
    let (ride, states) = simulate_with_states(&s, 4, 300.0);
    let circumference = ride.truth.wheel_circumference_m;
    let reports: Vec<(usize, f64)> = ride
        .samples
        .iter()
        .enumerate()
        .filter_map(|(i, r)| r.speed_mps.map(|v| (i, v)))
        .collect();
    let distance = states.last().map(|s| s.distance_m).unwrap_or(0.0);
    let nonzero = reports.iter().filter(|(_, v)| *v > 0.0).count();
    let revolutions = distance / circumference;
    assert!(
        (nonzero as f64) < revolutions + 1.0 && (nonzero as f64) > 0.9 * revolutions,
        "{nonzero} reports for {revolutions} revolutions"
    );
    // A reading is the mean speed over the last revolution.
    for pair in reports.windows(2) {
        let ((j, previous), (i, v)) = (pair[0], pair[1]);
        if v > 0.0 && previous > 0.0 {
            let mean = states[j..i].iter().map(|s| s.speed_mps).sum::<f64>() / (i - j) as f64;
            assert!((v / mean - 1.0).abs() < 0.05, "row {i}: {v} vs mean {mean}");
        }
    }
    let zeros: Vec<usize> = reports
        .iter()
        .filter(|(_, v)| *v == 0.0)
        .map(|(i, _)| *i)
        .collect();
    assert!(zeros.len() >= 3, "{} zero reports", zeros.len());
    for (k, &(i, v)) in reports.iter().enumerate() {
        if v == 0.0 {
            assert!(
                states[i].speed_mps < circumference / s.pulse_timeout_s,
                "row {i}"
            );
            if k > 0 {
                // One zero per stop: the previous report is a real speed, about a timeout earlier.
                let (j, previous) = reports[k - 1];
                assert!(previous > 0.0, "two zeros in a row at {i}");
                let gap = ride.samples[i].time_s - ride.samples[j].time_s;
                assert!(gap >= s.pulse_timeout_s - 0.02, "gap {gap}");
            }
        }
    }
    // The held speed only changes at report rows.
    assert!(reports.len() < ride.samples.len() / 10);
}

#[test]
fn commute_has_enough_usable_straight_braking_and_no_braking_has_none() {
    let (ride, _) = simulate_with_states(&scenario("commute_hills"), 2, 900.0);
    let usable = ride
        .truth
        .braking_events
        .iter()
        .filter(|b| !b.while_turning && b.mean_deceleration_mps2 >= 0.7)
        .count();
    assert!(
        (10..=30).contains(&usable),
        "{usable} usable brakings in 15 min"
    );
    assert!(ride.truth.braking_events.iter().any(|b| b.came_to_stop));
    assert!(ride.truth.expected_calibratable);

    let quiet = simulate(&scenario("no_braking"), 2, 400.0);
    assert!(!quiet.truth.expected_calibratable);
    assert!(quiet
        .truth
        .braking_events
        .iter()
        .all(|b| b.while_turning || b.mean_deceleration_mps2 < 0.5));
}

#[test]
fn handlebar_mount_turns_about_the_tilted_steer_axis() {
    let (ride, states) = simulate_with_states(&scenario("handlebar_phone"), 6, 120.0);
    let straight = from_rows(ride.truth.rotation_sf_to_bf).expect("rotation");
    let axis_up = Vec3::new(
        -(std::f64::consts::PI / 10.0).sin(),
        0.0,
        (std::f64::consts::PI / 10.0).cos(),
    );
    let mut largest_steer: f64 = 0.0;
    for s in &states {
        let now = from_rows(s.rotation_sf_to_bf).expect("rotation");
        let expected = rotation_about(axis_up, s.steer_rad) * straight;
        assert!(angle_between_deg(&now, &expected) < 1e-6);
        largest_steer = largest_steer.max(s.steer_rad.abs());
    }
    assert!(
        largest_steer > 2.0_f64.to_radians(),
        "steer {largest_steer}"
    );
    assert_eq!(ride.truth.mount, "handlebar");
}

#[test]
fn motor_mount_is_planar_and_remount_changes_half_way() {
    let motor = simulate(&scenario("motor_2d"), 9, 10.0);
    assert_eq!(motor.truth.mode, "2d");
    let r = motor.truth.rotation_sf_to_bf;
    assert!((r[1][1] - 1.0).abs() < 1e-12 && r[0][1].abs() < 1e-12 && r[1][2].abs() < 1e-12);

    let (ride, states) = simulate_with_states(&scenario("remount"), 9, 200.0);
    let t_r = ride.truth.remount_time_s.expect("remount time");
    assert!((100.0..=280.0).contains(&t_r), "remount at {t_r}");
    let first = from_rows(ride.truth.rotation_sf_to_bf).expect("rotation");
    let after = from_rows(
        ride.truth
            .rotation_after_remount_sf_to_bf
            .expect("second mounting"),
    )
    .expect("rotation");
    assert!(angle_between_deg(&first, &after) > 1.0);
    for s in &states {
        let now = from_rows(s.rotation_sf_to_bf).expect("rotation");
        if s.time_s < t_r {
            assert_eq!(s.rotation_sf_to_bf, ride.truth.rotation_sf_to_bf);
        } else if s.time_s >= t_r + veloframe::sim::REMOUNT_DURATION_S {
            assert!(angle_between_deg(&now, &after) < 1e-9);
        }
    }
    // Remounted while standing (the plan stops every 30–90 s).
    let row = states.iter().position(|s| s.time_s >= t_r).expect("a row");
    assert_eq!(states[row].speed_mps, 0.0);
}

#[test]
fn loose_mount_wanders_by_degrees() {
    let (ride, states) = simulate_with_states(&scenario("loose_mount"), 12, 200.0);
    let nominal = from_rows(ride.truth.rotation_sf_to_bf).expect("rotation");
    let largest = states
        .iter()
        .map(|s| angle_between_deg(&nominal, &from_rows(s.rotation_sf_to_bf).expect("rotation")))
        .fold(0.0, f64::max);
    assert!(largest > 2.0 && largest < 25.0, "largest wander {largest}°");
    assert!(!ride.truth.expected_calibratable);
}

#[test]
fn optional_channels_follow_the_scenario() {
    let with_all = simulate(&scenario("commute_hills"), 1, 60.0);
    let pressure_rows = with_all
        .samples
        .iter()
        .filter(|s| s.pressure_pa.is_some())
        .count();
    assert!(
        (1490..=1510).contains(&pressure_rows),
        "{pressure_rows} pressure rows in 60 s"
    );
    assert!(with_all
        .samples
        .iter()
        .any(|s| s.cadence_rpm.is_some_and(|c| c > 0.0)));
    let no_cadence = simulate(&scenario("no_cadence"), 1, 60.0);
    assert!(no_cadence.samples.iter().all(|s| s.cadence_rpm.is_none()));
    let no_barometer = simulate(&scenario("no_barometer"), 1, 60.0);
    assert!(no_barometer.samples.iter().all(|s| s.pressure_pa.is_none()));
}

#[test]
fn barometer_altitude_follows_the_road() {
    let (ride, states) = simulate_with_states(&scenario("commute_hills"), 14, 300.0);
    let mut worst: f64 = 0.0;
    for (sample, state) in ride.samples.iter().zip(&states) {
        if let Some(p) = sample.pressure_pa {
            let h = veloframe::atmosphere::altitude_from_pressure_m(p);
            worst = worst.max((h - state.altitude_m).abs());
        }
    }
    assert!(worst < 5.0, "barometric altitude off by {worst} m");
    let span = states
        .iter()
        .map(|s| s.altitude_m)
        .fold(f64::NEG_INFINITY, f64::max)
        - states
            .iter()
            .map(|s| s.altitude_m)
            .fold(f64::INFINITY, f64::min);
    assert!(span > 3.0, "altitude span {span} m");
}

#[test]
fn every_scenario_stays_upright_and_within_sensor_ranges() {
    for name in Scenario::names() {
        let (ride, states) = simulate_with_states(&scenario(name), 31, 60.0);
        let max_roll = states.iter().map(|s| s.roll_rad.abs()).fold(0.0, f64::max);
        assert!(max_roll < 30.0_f64.to_radians(), "{name}: roll {max_roll}");
        assert!(ride.samples.iter().all(|s| s
            .accelerometer_mps2
            .iter()
            .chain(&s.gyroscope_dps)
            .all(|v| v.is_finite())));
        assert!(states.iter().all(|s| s.grade.abs() <= 0.08 + 1e-12));
        assert!(
            states.iter().any(|s| s.speed_mps > 3.0),
            "{name} never rides"
        );
    }
}

#[test]
fn bias_scenarios_draw_offsets_of_the_right_size() {
    let mut largest: f64 = 0.0;
    for seed in 0..20 {
        let t = simulate(&scenario("large_biases"), seed, 1.0).truth;
        for b in t.acc_bias_sf_mps2 {
            assert!(b.abs() <= 0.15 * G + 1e-12);
            largest = largest.max(b.abs());
        }
    }
    assert!(largest > 0.1 * G, "largest offset {largest}");
    let typical = simulate(&scenario("flat"), 3, 1.0).truth;
    let norm = vec3(typical.gyro_bias_sf_dps).norm();
    assert!(norm > 0.1 && norm < 20.0, "{norm}");
}

#[test]
fn fork_dips_nose_down_under_braking() {
    let (_, states) = simulate_with_states(&scenario("suspension_fork"), 7, 200.0);
    let hard: Vec<&RideState> = states
        .iter()
        .filter(|s| s.braking && s.acceleration_mps2 < -1.5)
        .collect();
    assert!(!hard.is_empty());
    let largest = hard
        .iter()
        .map(|s| s.fork_dip_rad)
        .fold(0.0, f64::max)
        .to_degrees();
    assert!((0.8..=3.6).contains(&largest), "largest dip {largest}°");
    let (_, rigid) = simulate_with_states(&scenario("flat"), 7, 60.0);
    assert!(rigid.iter().all(|s| s.fork_dip_rad == 0.0));
}

#[test]
fn rough_road_vibrates_more_than_smooth() {
    let rms_vertical = |name: &str| {
        let (_, states) = simulate_with_states(&scenario(name), 17, 100.0);
        let cruise: Vec<f64> = states
            .iter()
            .filter(|s| s.speed_mps > 5.0)
            .map(|s| s.specific_force_bf_mps2[2] - G)
            .collect();
        (cruise.iter().map(|v| v * v).sum::<f64>() / cruise.len() as f64).sqrt()
    };
    let (smooth, rough) = (rms_vertical("flat"), rms_vertical("rough_road"));
    assert!((0.15..0.8).contains(&smooth), "smooth {smooth}");
    assert!((1.0..2.5).contains(&rough), "rough {rough}");
}

#[test]
fn specific_force_at_the_lever_arm_matches_the_second_derivative_of_the_sensor_position() {
    // Without road vibration the bike-frame specific force at the sensor must equal the twice
    // differentiated world position of the sensor point (reference point + R·r), plus gravity's
    // reaction, rotated into the bike frame: this checks a_ref, ω'×r and ω×(ω×r) and all signs.
    let mut s = scenario("rack_lever_arm");
    s.road_roughness_per_mps = 0.0;
    let (ride, states) = simulate_with_states(&s, 23, 150.0);
    let r = vec3(ride.truth.lever_arm_bf_m);
    assert!(r.norm() > 0.6 && r.x < 0.0, "lever arm {r}");
    let dt = 0.01;
    let body = |st: &RideState| {
        nalgebra::Rotation3::from_euler_angles(st.roll_rad, st.pitch_rad, st.heading_rad)
    };
    let sensor_position = |st: &RideState| vec3(st.position_m) + body(st) * r;
    let mut errors = Vec::new();
    let mut lever_terms: f64 = 0.0;
    for k in 1..states.len() - 1 {
        let (a, b, c) = (&states[k - 1], &states[k], &states[k + 1]);
        // Skip rows where the commanded acceleration steps (the plan is piecewise constant).
        if a.acceleration_mps2 != b.acceleration_mps2 || b.acceleration_mps2 != c.acceleration_mps2
        {
            continue;
        }
        let acc = (sensor_position(c) - 2.0 * sensor_position(b) + sensor_position(a)) / (dt * dt);
        let expected = body(b).inverse() * (acc + Vec3::new(0.0, 0.0, G));
        let f = vec3(b.specific_force_bf_mps2);
        errors.push((f - expected).norm());
        let reference = body(b).inverse()
            * ((vec3(c.position_m) - 2.0 * vec3(b.position_m) + vec3(a.position_m)) / (dt * dt)
                + Vec3::new(0.0, 0.0, G));
        lever_terms = lever_terms.max((expected - reference).norm());
    }
    errors.sort_by(f64::total_cmp);
    let median = errors[errors.len() / 2];
    let p99 = errors[errors.len() * 99 / 100];
    assert!(median < 0.01, "median {median} m/s²");
    assert!(p99 < 0.1, "99th percentile {p99} m/s²");
    // The lever arm matters here: its terms reach well above the tolerance.
    assert!(lever_terms > 0.15, "largest lever-arm term {lever_terms}");
}

#[test]
fn truth_round_trips_through_json_and_jitter_keeps_time_increasing() {
    let mut s = scenario("remount");
    s.timestamp_jitter_s = 0.002;
    let ride = simulate(&s, 5, 20.0);
    let json = serde_json::to_string(&ride.truth).expect("serialise");
    let back: veloframe::sim::Truth = serde_json::from_str(&json).expect("parse");
    // serde_json's default float parsing may differ in the last bit: compare with a tolerance.
    let close = |a: &[f64], b: &[f64]| a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-12);
    assert!(close(
        back.rotation_sf_to_bf.as_flattened(),
        ride.truth.rotation_sf_to_bf.as_flattened()
    ));
    assert!(close(&back.acc_bias_sf_mps2, &ride.truth.acc_bias_sf_mps2));
    assert!(close(&back.gyro_bias_sf_dps, &ride.truth.gyro_bias_sf_dps));
    assert_eq!(back.remount_time_s, ride.truth.remount_time_s);
    assert_eq!((back.mount.as_str(), back.mode.as_str()), ("remount", "3d"));
    assert_eq!(back.parameters.mount, s.mount);
    assert_eq!(back.braking_events.len(), ride.truth.braking_events.len());
    let jittered = ride
        .samples
        .iter()
        .enumerate()
        .filter(|(k, r)| (r.time_s - *k as f64 * 0.01).abs() > 1e-9)
        .count();
    assert!(jittered > ride.samples.len() / 2);
    assert!(ride.samples.windows(2).all(|w| w[1].time_s > w[0].time_s));
    assert!(ride
        .samples
        .iter()
        .enumerate()
        .all(|(k, r)| (r.time_s - k as f64 * 0.01).abs() <= 0.004 + 1e-12));
}

fn roll_rate_sway_at_cadence_dps(states: &[RideState]) -> f64 {
    let (mut c, mut s, mut n) = (0.0, 0.0, 0.0_f64);
    for st in states {
        if st.pedalling && st.lean_reference_rad == 0.0 && st.speed_mps > 2.0 {
            c += st.roll_rate_rps * st.crank_angle_rad.cos();
            s += st.roll_rate_rps * st.crank_angle_rad.sin();
            n += 1.0;
        }
    }
    2.0 * (c * c + s * s).sqrt() / n.max(1.0) * 180.0 / std::f64::consts::PI
}

#[test]
fn weak_sway_sways_less_at_the_cadence_frequency() {
    let (_, typical) = simulate_with_states(&scenario("flat"), 19, 150.0);
    let (_, weak) = simulate_with_states(&scenario("weak_sway"), 19, 150.0);
    let (a, b) = (
        roll_rate_sway_at_cadence_dps(&typical),
        roll_rate_sway_at_cadence_dps(&weak),
    );
    assert!(a > 1.0 && a < 8.0, "typical roll-rate sway {a} °/s");
    assert!(b < 0.5 * a, "weak {b} vs typical {a} °/s");
}

#[test]
fn other_sample_rates_keep_the_physics() {
    for rate in [50.0, 200.0] {
        let mut s = scenario("flat");
        s.sample_rate_hz = rate;
        let (ride, states) = simulate_with_states(&s, 2, 30.0);
        assert_eq!(ride.samples.len(), (30.0 * rate) as usize + 1);
        assert!((ride.samples[10].time_s - 10.0 / rate).abs() < 1e-12);
        let bf = readings_in_bike_frame(&ride, &states);
        // Standing at the start: gravity on bike z.
        let still: Vec<Vec3> = (0..states.len())
            .filter(|&i| states[i].speed_mps == 0.0 && states[i].time_s > 1.5)
            .map(|i| bf[i].0)
            .collect();
        assert!(!still.is_empty());
        let mean = still.iter().sum::<Vec3>() / still.len() as f64;
        assert!((mean.norm() - G).abs() < 0.03, "{rate} Hz: {mean}");
        let pressure_rows = ride
            .samples
            .iter()
            .filter(|r| r.pressure_pa.is_some())
            .count();
        assert!(
            (745..=755).contains(&pressure_rows),
            "{rate} Hz: {pressure_rows}"
        );
    }
}

#[test]
fn gyroscope_matches_the_rate_of_change_of_the_bike_orientation() {
    let mut s = scenario("commute_hills");
    s.road_roughness_per_mps = 0.0;
    let (ride, states) = simulate_with_states(&s, 29, 150.0);
    let body = |st: &RideState| {
        nalgebra::Rotation3::from_euler_angles(st.roll_rad, st.pitch_rad, st.heading_rad)
    };
    let mut errors = Vec::new();
    let mut largest_rate: f64 = 0.0;
    for k in 1..states.len() - 1 {
        // Body-frame rate from the orientation two rows apart (central difference).
        let delta = body(&states[k - 1]).inverse() * body(&states[k + 1]);
        let rate = delta.scaled_axis() / 0.02;
        let gyro = vec3(states[k].angular_rate_bf_dps).map(f64::to_radians);
        errors.push((rate - gyro).norm().to_degrees());
        largest_rate = largest_rate.max(gyro.norm().to_degrees());
    }
    errors.sort_by(f64::total_cmp);
    let (median, p99) = (errors[errors.len() / 2], errors[errors.len() * 99 / 100]);
    assert!(median < 0.05 && p99 < 0.5, "median {median}, p99 {p99} °/s");
    assert!(largest_rate > 10.0, "largest rate {largest_rate} °/s");
    // The readings, with the truth's offsets and scales removed, are these rates plus noise.
    let bf = readings_in_bike_frame(&ride, &states);
    let rms = (bf
        .iter()
        .zip(&states)
        .map(|((_, g), st)| (g - vec3(st.angular_rate_bf_dps)).norm_squared())
        .sum::<f64>()
        / states.len() as f64)
        .sqrt();
    assert!(rms < 0.15, "gyroscope noise rms {rms} °/s");
}
