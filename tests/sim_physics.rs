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
    assert_eq!(motor.truth.mode, veloframe::frame::Mode::TwoD);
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
    assert_eq!((back.mount.as_str(), back.mode.name()), ("remount", "3d"));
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

// ---- Physics variants (veloframe::sim::models) ----

use veloframe::sim::models::{Models, VibrationModel};
use veloframe::sim::variants;

fn with_variant(name: &str, variant: &str) -> Scenario {
    scenario(name)
        .with_variant(variant)
        .expect("a known variant")
}

#[test]
fn variants_are_listed_selectable_recorded_and_the_baseline_is_todays_ride() {
    let names: Vec<&str> = variants().iter().map(|v| v.name).collect();
    assert_eq!(names.first(), Some(&"baseline"));
    assert_eq!(names.last(), Some(&"drawn"));
    let mut unique = names.clone();
    unique.sort_unstable();
    unique.dedup();
    assert_eq!(unique.len(), names.len());
    for v in variants() {
        assert!(!v.description.is_empty());
        let ride = simulate(&with_variant("flat", v.name), 3, 2.0);
        assert_eq!(ride.truth.variant, v.name);
    }
    assert!(scenario("flat").with_variant("no_such_variant").is_none());
    // The baseline variant is the scenario's default: the same ride, bit for bit.
    let plain = simulate(&scenario("commute_hills"), 4, 30.0);
    let baseline = simulate(&with_variant("commute_hills", "baseline"), 4, 30.0);
    assert_eq!(plain.samples, baseline.samples);
    assert_eq!(plain.truth.variant, "baseline");
    // Drawn models: deterministic per seed, different across seeds, recorded resolved.
    let drawn = with_variant("flat", "drawn");
    let sets: Vec<Models> = (0..12)
        .map(|seed| simulate(&drawn, seed, 1.0).truth.models)
        .collect();
    assert_eq!(sets[5], simulate(&drawn, 5, 1.0).truth.models);
    assert!(sets.iter().any(|m| *m != sets[0]));
    assert!(sets
        .iter()
        .any(|m| m.vibration == VibrationModel::BandLimited));
    // An explicit model set that matches no named variant is "custom".
    let custom = Models {
        vibration: VibrationModel::White,
        ..Models::all_alternatives()
    };
    let ride = simulate(&scenario("flat").with_models(custom), 1, 1.0);
    assert_eq!(
        (ride.truth.variant.as_str(), ride.truth.models),
        ("custom", custom)
    );
}

/// `a·cos(d) + g·sin(γ − d)`: the forward specific force of a frame pitched `d` beyond the road
/// slope γ, accelerating at `a` along the road (`a + g·sin γ` for a frame that follows the road).
fn forward_force_model(s: &RideState) -> f64 {
    let gamma = s.grade.atan();
    let extra = s.pitch_rad + gamma;
    s.acceleration_mps2 * extra.cos() + G * (gamma - extra).sin()
}

#[test]
fn every_variant_reads_plus_g_at_standstill_and_forward_force_is_dv_dt_plus_grade() {
    for v in variants() {
        let duration = if v.name == "imu_1khz" || v.name == "all_alternatives" {
            150.0
        } else {
            250.0
        };
        let (ride, states) =
            simulate_with_states(&with_variant("commute_hills", v.name), 5, duration);
        let bf = readings_in_bike_frame(&ride, &states);
        // Standstill (the start): gravity's reaction on the tilted bike's z.
        let (mut sum, mut expected, mut n) = (Vec3::zeros(), Vec3::zeros(), 0);
        for (i, s) in states.iter().enumerate() {
            if s.speed_mps == 0.0 && s.roll_rate_rps.abs() < 1e-3 && s.time_s > 1.5 {
                sum += bf[i].0;
                let tilt = nalgebra::Rotation3::from_euler_angles(s.roll_rad, s.pitch_rad, 0.0);
                expected += tilt.inverse() * Vec3::new(0.0, 0.0, G);
                n += 1;
            }
        }
        assert!(n > 50, "{}: {n} standstill rows", v.name);
        let (mean, model) = (sum / n as f64, expected / n as f64);
        assert!(
            (mean - model).norm() < 0.03,
            "{}: {mean} vs {model}",
            v.name
        );
        assert!(mean.z > 0.95 * G, "{}: {mean}", v.name);
        // Riding: forward specific force against the speed's rate of change and the grade.
        let measured: Vec<f64> = bf.iter().map(|(a, _)| a.x).collect();
        let modelled: Vec<f64> = states.iter().map(forward_force_model).collect();
        let half = 50;
        let (m, e) = (
            moving_average(&measured, half),
            moving_average(&modelled, half),
        );
        let rms =
            (m.iter().zip(&e).map(|(a, b)| (a - b).powi(2)).sum::<f64>() / m.len() as f64).sqrt();
        // Allowance for the forward share (0.4) of the variants' vibration, averaged over the window.
        let vibration = ride.truth.model_draws.vibration_rms_mps2.unwrap_or(0.0);
        let allowed = 0.08 + 3.0 * 0.4 * vibration / ((2 * half + 1) as f64).sqrt();
        assert!(
            rms < allowed,
            "{}: rms difference {rms} m/s² (allowed {allowed})",
            v.name
        );
    }
}

/// The vibration alone: the specific force of a variant minus that of the same ride without
/// vibration (the vibration does not feed back into the motion, and draws from its own stream).
fn vibration_only(variant: &str, seed: u64, duration_s: f64) -> (Vec<Vec3>, Vec<f64>, f64) {
    let mut smooth = scenario("flat");
    smooth.road_roughness_per_mps = 0.0;
    let (_, quiet) = simulate_with_states(&smooth, seed, duration_s);
    let (ride, rough) = simulate_with_states(
        &smooth.with_variant(variant).expect("known"),
        seed,
        duration_s,
    );
    let diff = quiet
        .iter()
        .zip(&rough)
        .map(|(a, b)| vec3(b.specific_force_bf_mps2) - vec3(a.specific_force_bf_mps2))
        .collect();
    let speeds = quiet.iter().map(|s| s.speed_mps).collect();
    let rms = ride
        .truth
        .model_draws
        .vibration_rms_mps2
        .expect("drawn rms");
    (diff, speeds, rms)
}

/// Mean periodogram power per bin in [f0, f1] Hz over blocks of 512 rows at 100 Hz.
fn band_power(x: &[f64], f0: f64, f1: f64) -> f64 {
    let n = 512;
    let (mut total, mut bins) = (0.0, 0.0_f64);
    for block in x.chunks_exact(n) {
        for k in 1..n / 2 {
            let f = k as f64 * 100.0 / n as f64;
            if f < f0 || f > f1 {
                continue;
            }
            let (mut re, mut im) = (0.0, 0.0);
            for (i, v) in block.iter().enumerate() {
                let w = std::f64::consts::TAU * (k * i) as f64 / n as f64;
                re += v * w.cos();
                im -= v * w.sin();
            }
            total += re * re + im * im;
            bins += 1.0;
        }
    }
    total / bins.max(1.0)
}

#[test]
fn band_limited_and_white_vibration_have_the_drawn_rms_and_their_spectra() {
    for (variant, seed) in [("band_vibration", 3), ("white_vibration", 3)] {
        let (diff, speeds, rms) = vibration_only(variant, seed, 200.0);
        assert!((0.5..=3.0).contains(&rms), "{variant}: drawn rms {rms}");
        let fast: Vec<&Vec3> = diff
            .iter()
            .zip(&speeds)
            .filter(|(_, v)| **v >= 5.0)
            .map(|(d, _)| d)
            .collect();
        assert!(fast.len() > 3000, "{variant}: {} fast rows", fast.len());
        let axis_rms =
            |i: usize| (fast.iter().map(|d| d[i] * d[i]).sum::<f64>() / fast.len() as f64).sqrt();
        for (i, share) in [(0, 0.4), (1, 0.3), (2, 1.0)] {
            let got = axis_rms(i);
            assert!(
                (got / (share * rms) - 1.0).abs() < 0.1,
                "{variant} axis {i}: rms {got} vs {}",
                share * rms
            );
        }
        // Standing still: no vibration.
        assert!(diff
            .iter()
            .zip(&speeds)
            .filter(|(_, v)| **v == 0.0)
            .all(|(d, _)| d.norm() == 0.0));
        let z: Vec<f64> = diff
            .iter()
            .zip(&speeds)
            .filter(|(_, v)| **v >= 5.0)
            .map(|(d, _)| d.z)
            .collect();
        let draws = simulate(
            &scenario("flat").with_variant(variant).expect("known"),
            seed,
            1.0,
        )
        .truth
        .model_draws;
        let centre = draws.vibration_centre_hz.unwrap_or(20.0);
        let far = if centre * 2.5 <= 45.0 {
            centre * 2.5
        } else {
            centre / 2.5
        };
        let ratio =
            band_power(&z, centre / 1.15, centre * 1.15) / band_power(&z, far / 1.15, far * 1.15);
        if variant == "band_vibration" {
            assert!((8.0..=30.0).contains(&centre), "centre {centre} Hz");
            assert!(
                ratio > 4.0,
                "band-limited: power at {centre:.1} Hz / at {far:.1} Hz = {ratio}"
            );
        } else {
            assert!(draws.vibration_centre_hz.is_none());
            assert!((0.6..1.6).contains(&ratio), "white: power ratio {ratio}");
        }
    }
}

#[test]
fn the_decimator_passes_the_band_and_stops_what_would_alias() {
    use veloframe::sim::decimate::AntiAliasDecimator;
    // Tones at 1 kHz decimated to 100 Hz: 10 Hz passes; 70 and 130 Hz, which would alias to 30 Hz,
    // are stopped.
    let amplitude_out = |f_hz: f64| {
        let mut d = AntiAliasDecimator::new(10);
        let mut out: Vec<f64> = (0..20_000)
            .filter_map(|j| {
                let x = (std::f64::consts::TAU * f_hz * j as f64 / 1000.0).sin();
                d.push([x; 6]).map(|(_, y)| y[0])
            })
            .collect();
        out.extend(d.finish().into_iter().map(|(_, y)| y[0]));
        assert_eq!(out.len(), 2000);
        // Away from the ends: the amplitude from the rms.
        let inner = &out[100..1900];
        (2.0 * inner.iter().map(|v| v * v).sum::<f64>() / inner.len() as f64).sqrt()
    };
    assert!(
        (amplitude_out(10.0) - 1.0).abs() < 2e-3,
        "10 Hz: {}",
        amplitude_out(10.0)
    );
    assert!(
        (amplitude_out(30.0) - 1.0).abs() < 2e-2,
        "30 Hz: {}",
        amplitude_out(30.0)
    );
    for f in [60.0, 70.0, 130.0, 230.0] {
        assert!(amplitude_out(f) < 1e-3, "{f} Hz leaks {}", amplitude_out(f));
    }
}

#[test]
fn the_1khz_variant_band_limits_the_sensor_noise_instead_of_aliasing_it() {
    // Standing still, the noise of the 1 kHz sensor decimated to 100 Hz has the 100 Hz sensor's
    // level (noise density × √(band)); taking every tenth sample unfiltered would give √10 × more.
    let noise_std = |variant: &str| {
        let (ride, states) = simulate_with_states(&with_variant("flat", variant), 8, 6.0);
        let bf = readings_in_bike_frame(&ride, &states);
        // Standing still, 0.2 s away from moving (the filter is 0.1 s wide each side).
        let errors: Vec<Vec3> = (20..states.len().saturating_sub(20))
            .filter(|&k| states[k - 20..=k + 20].iter().all(|s| s.speed_mps == 0.0))
            .map(|k| bf[k].0 - vec3(states[k].specific_force_bf_mps2))
            .collect();
        assert!(errors.len() > 150, "{variant}: {} still rows", errors.len());
        (errors.iter().map(|e| e.norm_squared()).sum::<f64>() / (3 * errors.len()) as f64).sqrt()
    };
    let direct = noise_std("baseline");
    let decimated = noise_std("imu_1khz");
    assert!(
        decimated / direct > 0.7 && decimated / direct < 1.4,
        "{decimated} vs {direct} m/s²"
    );
    let aliased = direct * 10.0_f64.sqrt();
    assert!(decimated < 0.5 * aliased);
    let ride = simulate(&with_variant("flat", "imu_1khz"), 8, 2.0);
    assert_eq!(ride.samples.len(), 201);
    assert_eq!(ride.truth.model_draws.internal_rate_hz, Some(1000.0));
    assert!((ride.samples[37].time_s - 0.37).abs() < 1e-12);
}

#[test]
fn gps_speed_comes_once_a_second_and_lags_the_true_speed() {
    let (ride, states) =
        simulate_with_states(&with_variant("commute_hills", "gps_speed"), 6, 400.0);
    let lag = ride.truth.model_draws.gps_lag_s.expect("a drawn lag");
    assert!((0.3..=1.5).contains(&lag));
    let fixes: Vec<(usize, f64)> = ride
        .samples
        .iter()
        .enumerate()
        .filter_map(|(k, r)| r.speed_mps.map(|v| (k, v)))
        .collect();
    assert!((399..=401).contains(&fixes.len()), "{} fixes", fixes.len());
    assert!(fixes
        .windows(2)
        .all(|w| (w[1].0 - w[0].0).abs_diff(100) <= 1));
    // The lag that best explains the fixes is the drawn one.
    let horizontal = |k: usize| states[k].speed_mps * states[k].grade.atan().cos();
    let misfit = |lag_rows: usize| {
        let errors: Vec<f64> = fixes
            .iter()
            .filter(|(k, _)| *k >= 200)
            .map(|&(k, v)| v - horizontal(k - lag_rows))
            .collect();
        (errors.iter().map(|e| e * e).sum::<f64>() / errors.len() as f64).sqrt()
    };
    let best = (0..200)
        .min_by(|&a, &b| misfit(a).total_cmp(&misfit(b)))
        .expect("lags");
    assert!(
        (best as f64 * 0.01 - lag).abs() <= 0.06,
        "best lag {best} rows, drawn {lag} s"
    );
    assert!(misfit(best) < 0.15, "misfit {} m/s", misfit(best));
    assert!(misfit(0) > misfit(best) + 0.01, "no lag fits as well");
}

#[test]
fn a_handlebar_sensor_ahead_of_the_steer_axis_swings_about_it() {
    use veloframe::sim::mount::steer_axis_up;
    let mut s = with_variant("handlebar_phone", "handlebar_ahead");
    s.road_roughness_per_mps = 0.0;
    let (ride, states) = simulate_with_states(&s, 6, 150.0);
    let axis_point = vec3(s.lever_arm_m.expect("fixed"));
    let offset = vec3(ride.truth.model_draws.handlebar_offset_bf_m.expect("drawn"));
    let ahead = offset.dot(&Vec3::new(STEER_TILT.cos(), 0.0, STEER_TILT.sin()));
    assert!(
        (0.05..=0.2).contains(&ahead) && offset.y.abs() <= 0.05,
        "{offset}"
    );
    assert!((vec3(ride.truth.lever_arm_bf_m) - (axis_point + offset)).norm() < 1e-12);
    let mut largest_move: f64 = 0.0;
    for st in &states {
        let expected = axis_point + rotation_about(steer_axis_up(), st.steer_rad) * offset;
        let r = vec3(st.lever_arm_bf_m);
        assert!((r - expected).norm() < 1e-12, "{r} vs {expected}");
        largest_move = largest_move.max((r - axis_point - offset).norm());
    }
    assert!(
        largest_move > 0.005,
        "the sensor moved at most {largest_move} m"
    );
    // Its specific force is the twice differentiated world position of the moving sensor point.
    let body = |st: &RideState| {
        nalgebra::Rotation3::from_euler_angles(st.roll_rad, st.pitch_rad, st.heading_rad)
    };
    let position = |st: &RideState| vec3(st.position_m) + body(st) * vec3(st.lever_arm_bf_m);
    let mut errors = Vec::new();
    for k in 1..states.len() - 1 {
        let (a, b, c) = (&states[k - 1], &states[k], &states[k + 1]);
        if a.acceleration_mps2 != b.acceleration_mps2 || b.acceleration_mps2 != c.acceleration_mps2
        {
            continue;
        }
        let acc = (position(c) - 2.0 * position(b) + position(a)) / 1e-4;
        let expected = body(b).inverse() * (acc + Vec3::new(0.0, 0.0, G));
        errors.push((vec3(b.specific_force_bf_mps2) - expected).norm());
    }
    errors.sort_by(f64::total_cmp);
    let (median, p99) = (errors[errors.len() / 2], errors[errors.len() * 99 / 100]);
    assert!(
        median < 0.01 && p99 < 0.1,
        "median {median}, p99 {p99} m/s²"
    );
}

const STEER_TILT: f64 = veloframe::sim::STEER_AXIS_TILT_RAD;

/// Complex amplitude of `x` at the crank angle (pedalling rows riding straight above 2 m/s).
fn at_cadence(states: &[RideState], x: impl Fn(&RideState) -> f64) -> (f64, f64) {
    let (mut c, mut s, mut n) = (0.0, 0.0, 0.0);
    for st in states
        .iter()
        .filter(|st| st.pedalling && st.lean_reference_rad == 0.0 && st.speed_mps > 2.0)
    {
        c += x(st) * st.crank_angle_rad.cos();
        s += x(st) * st.crank_angle_rad.sin();
        n += 1.0;
    }
    (2.0 * c / n, 2.0 * s / n)
}

#[test]
fn rider_driven_sway_has_the_drawn_roll_yaw_and_lag() {
    for seed in [2, 9, 14] {
        let (ride, states) = simulate_with_states(&with_variant("flat", "rider_sway"), seed, 300.0);
        let d = ride.truth.model_draws;
        let (roll_deg, yaw_dps, lag_deg) = (
            d.sway_roll_amplitude_deg.expect("roll"),
            d.sway_yaw_rate_amplitude_dps.expect("yaw"),
            d.sway_steer_lag_deg.expect("lag"),
        );
        assert!(
            (0.4..=1.5).contains(&roll_deg)
                && (2.0..=8.0).contains(&yaw_dps)
                && (30.0..=120.0).contains(&lag_deg)
        );
        // x·cos + y·sin projection of A·sin(θ + φ) gives (A sin φ, A cos φ).
        let (rc, rs) = at_cadence(&states, |s| s.roll_rad);
        let (sc, ss) = at_cadence(&states, |s| -s.steer_rad);
        let (yc, ys) = at_cadence(&states, |s| s.yaw_rate_rps);
        let roll = rc.hypot(rs).to_degrees();
        let yaw = yc.hypot(ys).to_degrees();
        assert!(
            roll > 0.8 * roll_deg && roll < 1.05 * roll_deg,
            "seed {seed}: roll {roll}° vs {roll_deg}°"
        );
        assert!(
            yaw > 0.75 * yaw_dps && yaw < 1.15 * yaw_dps,
            "seed {seed}: yaw {yaw} vs {yaw_dps} °/s"
        );
        let lag = (rc.atan2(rs) - sc.atan2(ss)).to_degrees().rem_euclid(360.0);
        assert!(
            (lag - lag_deg).abs() < 3.0,
            "seed {seed}: lag {lag}° vs {lag_deg}°"
        );
    }
}

#[test]
fn model_draws_stay_in_their_ranges() {
    let (mut longest, mut largest_bias): (f64, f64) = (0.0, 0.0);
    for seed in 0..30 {
        let arm = simulate(&with_variant("commute_hills", "lever_arm_1m"), seed, 0.5)
            .truth
            .lever_arm_bf_m;
        let r = vec3(arm);
        assert!(
            r.norm() <= 1.0 + 1e-12 && r.z >= 0.05 && r.norm() >= 0.05,
            "{r}"
        );
        longest = longest.max(r.norm());
        let bias = simulate(&with_variant("commute_hills", "large_biases"), seed, 0.5)
            .truth
            .acc_bias_sf_mps2;
        for b in bias {
            assert!(b.abs() <= 0.15 * G);
            largest_bias = largest_bias.max(b.abs());
        }
    }
    assert!(longest > 0.8, "longest lever arm {longest} m");
    assert!(
        largest_bias > 0.13 * G,
        "largest offset {largest_bias} m/s²"
    );
    // A fixed lever arm (motor unit) is kept.
    let motor = simulate(&with_variant("motor_2d", "lever_arm_1m"), 1, 0.5).truth;
    assert_eq!(motor.lever_arm_bf_m, [0.45, 0.0, 0.3]);
}

#[test]
fn ramps_hold_constant_grades_and_compliant_pitch_noses_down_under_braking() {
    let (_, states) = simulate_with_states(&with_variant("commute_hills", "ramps"), 4, 300.0);
    let constant = states
        .windows(2)
        .filter(|w| w[0].grade == w[1].grade && w[0].speed_mps > 0.0)
        .count();
    let moving = states.iter().filter(|s| s.speed_mps > 0.0).count();
    assert!(
        constant as f64 > 0.5 * moving as f64,
        "{constant} of {moving} rows on a constant grade"
    );
    assert!(states.iter().all(|s| s.grade.abs() <= 0.08));
    let (ride, states) = simulate_with_states(&with_variant("flat", "compliant_pitch"), 4, 400.0);
    let k = ride
        .truth
        .model_draws
        .compliance_pitch_deg_per_mps2
        .expect("drawn")
        .to_radians();
    let extra = |s: &RideState| s.pitch_rad + s.grade.atan() - s.fork_dip_rad;
    // Regress the extra pitch on the deceleration where it has been steady for 0.6 s (the
    // compliance spring settles in ~0.4 s); the road's unevenness averages out.
    let steady: Vec<(f64, f64)> = states
        .windows(60)
        .filter(|w| {
            let a = w[59].acceleration_mps2;
            a.abs() > 0.3 && w.iter().all(|s| (s.acceleration_mps2 - a).abs() < 0.05)
        })
        .map(|w| (extra(&w[59]), -w[59].acceleration_mps2))
        .collect();
    assert!(steady.len() > 500, "{} steady rows", steady.len());
    let (sum_xy, sum_xx) = steady
        .iter()
        .fold((0.0, 0.0), |a, b| (a.0 + b.0 * b.1, a.1 + b.1 * b.1));
    let per_mps2 = sum_xy / sum_xx;
    assert!(
        (per_mps2 / k - 1.0).abs() < 0.3,
        "{per_mps2} vs {k} rad per m/s²"
    );
    let fork = simulate_with_states(&with_variant("flat", "fork_dip"), 7, 200.0);
    assert!(fork.0.truth.suspension_fork);
    assert!(fork.1.iter().any(|s| s.fork_dip_rad > 0.5_f64.to_radians()));
}
