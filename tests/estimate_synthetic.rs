//! End-to-end checks of the estimator on a hand-made synthetic ride (independent of the simulator):
//! known mounting and biases, brakings, pedalling sway, standstills, hills with a barometer.

use veloframe::estimate::{Estimator, Method, Mode, ModeChoice, Settings, Status};
use veloframe::frame::{angle_between_deg, from_roll_pitch_yaw_deg, from_rows, Vec3};
use veloframe::{Sample, STANDARD_GRAVITY_MPS2};

/// Small deterministic PRNG (SplitMix64) with Gaussian draws.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
    fn gauss(&mut self) -> f64 {
        let (u, v) = (self.next().max(1e-12), self.next());
        (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
    }
}

struct Ride {
    samples: Vec<Sample>,
    rotation: nalgebra::Rotation3<f64>,
    acc_bias: Vec3,
}

/// A ride of `cycles` × 60 s: stand 4 s, accelerate, cruise pedalling, brake, roll slowly.
fn ride(rpy_deg: [f64; 3], acc_bias: Vec3, cycles: usize, with_brakes: bool, seed: u64) -> Ride {
    let r = from_roll_pitch_yaw_deg(rpy_deg);
    let rt = r.inverse();
    let gyro_bias = Vec3::new(1.2, -2.5, 0.8);
    let mut rng = Rng(seed);
    let g = STANDARD_GRAVITY_MPS2;
    let dt = 0.01;
    let mut samples = Vec::new();
    let (mut v, mut dist, mut next_pulse, mut last_pulse) = (0.0_f64, 0.0, 2.1, 0.0);
    let mut crank_phase = 0.0_f64;
    for k in 0..(cycles * 6000) {
        let t = k as f64 * dt + 0.002 * rng.next();
        let tc = t % 60.0;
        let (a, pedalling) = if tc < 4.0 {
            (0.0, false)
        } else if tc < 10.0 {
            (1.0, true)
        } else if tc < 40.0 {
            (0.0, true)
        } else if tc < 42.0 || !with_brakes {
            (0.0, false)
        } else if v > 2.0 {
            (-1.6, false)
        } else if tc < 56.0 {
            (0.0, false)
        } else {
            (-v.min(1.0), false)
        };
        v = (v + a * dt).max(0.0);
        let a_eff = if v == 0.0 { 0.0 } else { a };
        dist += v * dt;
        // Hills: grade varies with distance.
        let grade = 0.04 * (dist / 300.0).sin();
        let altitude = 300.0 * 0.04 * (1.0 - (dist / 300.0).cos());
        let cadence = 65.0;
        if pedalling {
            crank_phase += std::f64::consts::TAU * cadence / 60.0 * dt;
        }
        let sway = if pedalling && v > 1.0 { 1.0 } else { 0.0 };
        let omega_bf = Vec3::new(
            sway * 9.0 * crank_phase.cos(),
            0.0,
            sway * 5.0 * (crank_phase + 1.1).cos(),
        );
        let f_bf = Vec3::new(a_eff + g * grade, 0.0, g * (1.0 - grade * grade).sqrt())
            + Vec3::new(0.0, 0.0, sway * 0.3 * (2.0 * crank_phase).sin());
        let noise_a = Vec3::new(rng.gauss(), rng.gauss(), rng.gauss()) * 0.08;
        let noise_g = Vec3::new(rng.gauss(), rng.gauss(), rng.gauss()) * 0.1;
        let m = rt * f_bf + acc_bias + noise_a;
        let w = rt * omega_bf + gyro_bias + noise_g;
        let mut s = Sample::imu(t, [m.x, m.y, m.z], [w.x, w.y, w.z]);
        if dist >= next_pulse {
            next_pulse += 2.1;
            s.speed_mps = Some(2.1 / (t - last_pulse));
            last_pulse = t;
        }
        if k % 10 == 0 {
            s.cadence_rpm = Some(if pedalling { cadence } else { 0.0 });
            let p = 101_325.0 * (1.0 - altitude / 44_330.0).powf(5.255) + 2.0 * rng.gauss();
            s.pressure_pa = Some(p);
        }
        samples.push(s);
    }
    Ride {
        samples,
        rotation: r,
        acc_bias,
    }
}

fn run(ride: &Ride, settings: Settings) -> Estimator {
    let mut e = Estimator::new(settings).unwrap();
    e.update_batch(&ride.samples);
    e
}

fn max_bias_error_g(est: [f64; 3], truth: Vec3) -> f64 {
    (0..3)
        .map(|i| (est[i] - truth[i]).abs())
        .fold(0.0, f64::max)
        / STANDARD_GRAVITY_MPS2
}

#[test]
fn rigid_3d_mount_is_found_with_biases() {
    let bias = Vec3::new(0.6, -1.1, 0.9);
    let ride = ride([20.0, -35.0, 110.0], bias, 12, true, 7);
    for method in [Method::Robust, Method::Paper] {
        let e = run(
            &ride,
            Settings {
                method,
                ..Settings::default()
            },
        );
        let est = e.estimate();
        let r =
            from_rows(est.rotation_sf_to_bf.unwrap_or_else(|| {
                panic!("{method:?} {:?} {:?}", est.reasons, e.mount_diagnostics())
            }))
            .unwrap();
        let err = angle_between_deg(&r, &ride.rotation);
        assert!(
            est.events.braking_accepted >= 8,
            "{method:?} {:?}",
            est.events
        );
        assert!(est.events.standstills >= 5, "{:?}", est.events);
        assert_eq!(est.mode, Mode::ThreeD);
        if method == Method::Robust {
            assert!(err < 1.5, "robust orientation error {err}°");
            let b = max_bias_error_g(est.acc_bias_sf_mps2, ride.acc_bias);
            assert!(
                b < 0.02,
                "robust remaining bias {b} g: {:?}",
                est.acc_bias_sf_mps2
            );
            assert_eq!(est.status, Status::Calibrated, "{:?}", est.reasons);
            assert_eq!(est.acc_bias_known, [true; 3]);
            for (g, t) in est.gyro_bias_sf_dps.iter().zip([1.2, -2.5, 0.8]) {
                assert!((g - t).abs() < 0.05, "{:?}", est.gyro_bias_sf_dps);
            }
        } else {
            // The paper's eq. 6 vector is phase-dependent: with roll and steer 63° out of phase
            // (as here) its lateral axis is poor (see docs/estimator.md). Its forward axis comes
            // from the brakings alone and must be right.
            let x_est = r.matrix().row(0).transpose();
            let x_true = ride.rotation.matrix().row(0).transpose();
            let fwd_err = x_est.angle(&x_true).to_degrees();
            assert!(fwd_err < 1.5, "paper forward-axis error {fwd_err}°");
            assert!(err < 90.0, "{err}");
        }
        let t_orient = est.time_to_orientation_s.unwrap();
        assert!(t_orient > 40.0 && t_orient < 200.0, "{t_orient}");
        assert!(!est.turns_with_handlebar);
        // correct() turns a resting sample into +g on z.
        let rest = &ride.samples[100];
        let (a, _) = e.correct(rest);
        assert!((a[2] - STANDARD_GRAVITY_MPS2).abs() < 0.3, "{a:?}");
    }
}

#[test]
fn motor_unit_mount_is_detected_as_2d() {
    let ride = ride([0.0, 30.0, 0.0], Vec3::new(0.3, 0.2, -0.4), 8, true, 11);
    let e = run(&ride, Settings::default());
    let est = e.estimate();
    assert_eq!(est.mode, Mode::TwoD);
    let theta = est.mounting_angle_2d_deg.unwrap();
    assert!((theta - 30.0).abs() < 1.0, "{theta}");
    let forced = run(
        &ride,
        Settings {
            mode: ModeChoice::TwoD,
            method: Method::Paper,
            ..Settings::default()
        },
    );
    let theta = forced.estimate().mounting_angle_2d_deg.unwrap();
    assert!((theta - 30.0).abs() < 1.5, "{theta}");
}

#[test]
fn no_braking_means_no_orientation() {
    let ride = ride([10.0, 20.0, 30.0], Vec3::zeros(), 5, false, 3);
    let est = run(&ride, Settings::default()).estimate();
    assert_eq!(est.status, Status::Uncalibrated);
    assert!(est.rotation_sf_to_bf.is_none());
    assert!(
        est.reasons.iter().any(|r| r == "no braking seen yet"),
        "{:?}",
        est.reasons
    );
    assert!(est.events.sway_windows > 20);
}

#[test]
fn bad_samples_are_flagged_and_history_is_bounded() {
    let ride = ride([10.0, 20.0, 30.0], Vec3::zeros(), 2, true, 5);
    let mut e = Estimator::new(Settings {
        history_max_snapshots: 16,
        ..Settings::default()
    })
    .unwrap();
    for (k, s) in ride.samples.iter().enumerate() {
        e.update(s);
        if k == 500 {
            let mut bad = *s;
            bad.accelerometer_mps2[1] = f64::NAN;
            e.update(&bad);
            e.update(s); // same time again: not increasing
        }
    }
    let est = e.estimate();
    assert_eq!(est.samples_rejected, 2);
    assert_eq!(est.samples_seen, ride.samples.len() as u64 + 2);
    let codes: Vec<_> = est.warnings.iter().map(|w| w.code.as_str()).collect();
    assert!(codes.contains(&"bad_number") && codes.contains(&"time_not_increasing"));
    assert!(e.history().len() <= 16 && e.history().len() >= 8);
    let json = serde_json::to_string(&est).unwrap();
    assert!(json.contains("\"status\":\""));
    e.reset();
    assert_eq!(e.estimate().samples_seen, 0);
}

#[test]
fn garbage_input_never_panics() {
    let mut rng = Rng(99);
    let mut e = Estimator::new(Settings::default()).unwrap();
    let specials = [f64::NAN, f64::INFINITY, -1e300, 1e300, 0.0, -0.0, 1e-300];
    let mut t = 0.0;
    for k in 0..60_000 {
        let pick = |r: &mut Rng, scale: f64| {
            if r.next() < 0.02 {
                specials[(r.next() * specials.len() as f64) as usize % specials.len()]
            } else {
                (r.next() - 0.5) * scale
            }
        };
        t += if rng.next() < 0.01 {
            -0.5
        } else {
            0.01 * rng.next() * 3.0
        };
        let mut s = Sample::imu(
            if rng.next() < 0.005 { f64::NAN } else { t },
            [
                pick(&mut rng, 40.0),
                pick(&mut rng, 40.0),
                pick(&mut rng, 40.0) + 9.8,
            ],
            [
                pick(&mut rng, 400.0),
                pick(&mut rng, 400.0),
                pick(&mut rng, 400.0),
            ],
        );
        if k % 37 == 0 {
            s.speed_mps = Some(pick(&mut rng, 20.0));
        }
        if k % 11 == 0 {
            s.cadence_rpm = Some(pick(&mut rng, 200.0));
        }
        if k % 5 == 0 {
            s.pressure_pa = Some(100_000.0 + pick(&mut rng, 5_000.0));
        }
        e.update(&s);
        if k % 5000 == 0 {
            let est = e.estimate();
            let _ = e.correct(&s);
            assert!(est.samples_rejected <= est.samples_seen);
        }
    }
    let est = e.estimate();
    assert!(est.samples_rejected > 0);
    assert!(est.warnings.iter().any(|w| w.code == "time_not_increasing"));
}

#[test]
fn held_speed_repeated_every_row_gives_the_same_orientation() {
    let bias = Vec3::new(0.4, -0.6, 0.5);
    let pulses = ride([15.0, -30.0, 60.0], bias, 8, true, 21);
    let mut held = Ride {
        samples: pulses.samples.clone(),
        rotation: pulses.rotation,
        acc_bias: pulses.acc_bias,
    };
    // Repeat the last pulse speed on every row, as some loggers do.
    let mut last = None;
    for s in &mut held.samples {
        if s.speed_mps.is_some() {
            last = s.speed_mps;
        } else {
            s.speed_mps = last;
        }
    }
    let a = run(&pulses, Settings::default()).estimate();
    let b = run(&held, Settings::default()).estimate();
    let ra = from_rows(a.rotation_sf_to_bf.unwrap()).unwrap();
    let rb = from_rows(b.rotation_sf_to_bf.unwrap()).unwrap();
    assert!(angle_between_deg(&ra, &pulses.rotation) < 1.5);
    assert!(angle_between_deg(&rb, &pulses.rotation) < 1.5);
    assert_eq!(a.events.braking_accepted, b.events.braking_accepted);
}
