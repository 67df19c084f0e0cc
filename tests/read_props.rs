//! Property tests: arbitrary and mutated inputs never panic and give consistent results;
//! write → read round-trips exactly. More cases: `PROPTEST_CASES=20000 cargo test --release
//! --test read_props`.
#![cfg(not(target_arch = "wasm32"))]

mod read_support;

use proptest::prelude::*;
use veloframe::read::{
    read_ride, read_ride_files, write_canonical_csv, Ride, MAX_WARNING_LOCATIONS,
};
use veloframe::Sample;

/// What every successful read must satisfy.
fn check_ride(ride: &Ride) {
    assert!(!ride.samples.is_empty());
    for pair in ride.samples.windows(2) {
        assert!(
            pair[0].time_s < pair[1].time_s,
            "time not increasing: {pair:?}"
        );
    }
    for s in &ride.samples {
        assert!(s.time_s.is_finite());
        assert!(s
            .accelerometer_mps2
            .iter()
            .chain(&s.gyroscope_dps)
            .all(|v| v.is_finite()));
        assert!(s
            .speed_mps
            .is_none_or(|v| (0.0..=veloframe::read::MAX_PLAUSIBLE_SPEED_MPS).contains(&v)));
        assert!(s
            .cadence_rpm
            .is_none_or(|v| (0.0..=veloframe::read::MAX_PLAUSIBLE_CADENCE_RPM).contains(&v)));
        assert!(s.pressure_pa.is_none_or(|v| v.is_finite()));
    }
    for w in &ride.warnings {
        assert!(w.first_locations.len() <= MAX_WARNING_LOCATIONS, "{w:?}");
        assert!(
            w.count >= w.first_locations.len() as u64 || w.code == "saturated",
            "{w:?}"
        );
        assert!(w.count >= 1, "{w:?}");
        assert!(!w.message.is_empty());
    }
    assert_eq!(
        ride.channels.has_speed,
        ride.samples.iter().any(|s| s.speed_mps.is_some())
    );
    assert_eq!(
        ride.channels.has_pressure,
        ride.samples.iter().any(|s| s.pressure_pa.is_some())
    );
    // Typed: one of the three sources (the JSON spells them "wheel", "gps", "none").
    let json = serde_json::to_value(ride.channels.speed_source).unwrap();
    assert!(["wheel", "gps", "none"].contains(&json.as_str().unwrap()));
    assert!(
        ["canonical_csv", "csv", "phyphox", "sensor_logger", "fit"].contains(&ride.format.as_str())
    );
}

fn read_checked(bytes: &[u8]) {
    match read_ride(bytes, "fuzz") {
        Ok(ride) => check_ride(&ride),
        Err(e) => assert!(!e.to_string().is_empty()),
    }
}

/// Small valid inputs of each format to mutate.
fn seeds() -> Vec<Vec<u8>> {
    let truth = read_support::truth();
    let few = &truth[..30];
    vec![
        read_support::canonical_csv(few),
        read_support::semicolon_g_dps_ms(few),
        read_support::unitless_epoch_ns(few),
        read_support::fit_file(few, true),
        read_support::fit_file(&truth[..20], false),
        read_support::zip_of(&read_support::sensor_logger_files(&truth[..15])),
    ]
}

#[derive(Debug, Clone)]
enum Mutation {
    Flip(usize, u8),
    Insert(usize, Vec<u8>),
    Delete(usize, usize),
    Truncate(usize),
    Duplicate(usize, usize),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        (any::<usize>(), any::<u8>()).prop_map(|(i, b)| Mutation::Flip(i, b)),
        (
            any::<usize>(),
            prop::collection::vec(
                prop::sample::select(b",;\t\n\r.-+eE0123456789\"# naNIf\x00\xff".to_vec()),
                1..8
            )
        )
            .prop_map(|(i, b)| Mutation::Insert(i, b)),
        (any::<usize>(), 1usize..40).prop_map(|(i, n)| Mutation::Delete(i, n)),
        any::<usize>().prop_map(Mutation::Truncate),
        (any::<usize>(), 1usize..200).prop_map(|(i, n)| Mutation::Duplicate(i, n)),
    ]
}

fn apply(mut bytes: Vec<u8>, mutations: &[Mutation]) -> Vec<u8> {
    for m in mutations {
        let n = bytes.len().max(1);
        match m {
            Mutation::Flip(i, b) => {
                if !bytes.is_empty() {
                    bytes[i % n] ^= b | 1;
                }
            }
            Mutation::Insert(i, ins) => {
                let at = i % (bytes.len() + 1);
                bytes.splice(at..at, ins.iter().copied());
            }
            Mutation::Delete(i, len) => {
                let at = i % n;
                let end = (at + len).min(bytes.len());
                if at < end {
                    bytes.drain(at..end);
                }
            }
            Mutation::Truncate(i) => bytes.truncate(i % n),
            Mutation::Duplicate(i, len) => {
                let at = i % n;
                let end = (at + len).min(bytes.len());
                if at < end {
                    let piece: Vec<u8> = bytes[at..end].to_vec();
                    bytes.splice(end..end, piece);
                }
            }
        }
    }
    bytes
}

fn sample() -> impl Strategy<Value = (f64, Sample)> {
    (
        0.0005f64..0.05,
        prop::array::uniform3(-1500.0f64..1500.0),
        prop::array::uniform3(-5000.0f64..5000.0),
        prop::option::of(0.0f64..49.0),
        prop::option::of(0.0f64..250.0),
        prop::option::of(20_000.0f64..110_000.0),
    )
        .prop_map(|(dt, a, g, v, c, p)| {
            (
                dt,
                Sample {
                    time_s: 0.0,
                    accelerometer_mps2: a,
                    gyroscope_dps: g,
                    speed_mps: v,
                    cadence_rpm: c,
                    pressure_pa: p,
                },
            )
        })
}

proptest! {
    #![proptest_config(ProptestConfig { failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn arbitrary_bytes_never_panic(bytes in prop::collection::vec(any::<u8>(), 0..600)) {
        read_checked(&bytes);
    }

    #[test]
    fn arbitrary_rows_under_a_canonical_header_never_panic(
        rows in prop::collection::vec(prop::collection::vec(prop::sample::select(b"0123456789.,-e+naNinf \"\r\n".to_vec()), 0..60), 0..30)
    ) {
        let mut bytes = b"time_s,acc_x_mps2,acc_y_mps2,acc_z_mps2,gyro_x_dps,gyro_y_dps,gyro_z_dps,speed_mps\n".to_vec();
        for r in rows {
            bytes.extend(r);
            bytes.push(b'\n');
        }
        read_checked(&bytes);
    }

    #[test]
    fn mutated_valid_files_never_panic(seed in 0usize..6, mutations in prop::collection::vec(mutation(), 1..6)) {
        let seeds = seeds();
        let bytes = apply(seeds[seed % seeds.len()].clone(), &mutations);
        read_checked(&bytes);
    }

    #[test]
    fn mutated_multi_file_exports_never_panic(which in 0usize..5, mutations in prop::collection::vec(mutation(), 1..4)) {
        let truth = read_support::truth();
        let mut files = read_support::sensor_logger_files(&truth[..20]);
        let i = which % files.len();
        files[i].1 = apply(files[i].1.clone(), &mutations);
        let list: Vec<(&str, &[u8])> = files.iter().map(|(n, d)| (n.as_str(), d.as_slice())).collect();
        if let Ok(ride) = read_ride_files(&list) {
            check_ride(&ride);
        }
    }

    #[test]
    fn write_then_read_is_exact(steps in prop::collection::vec(sample(), 1..60)) {
        let mut t = 0.0;
        let samples: Vec<Sample> = steps.into_iter().map(|(dt, mut s)| { t += dt; s.time_s = t; s }).collect();
        let mut bytes = Vec::new();
        write_canonical_csv(&samples, &mut bytes).unwrap();
        let ride = read_ride(&bytes, "rt.csv").unwrap();
        prop_assert_eq!(&ride.samples, &samples);
        prop_assert!(ride.warnings.is_empty(), "{:?}", ride.warnings);
        prop_assert_eq!(ride.format.as_str(), "canonical_csv");
    }
}
