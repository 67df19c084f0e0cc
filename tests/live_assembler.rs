//! The live assembler: merged timeline, attachments, gaps, reconnects, counts, phone sensors, and
//! no panics on arbitrary bytes.

use veloframe::live::csc::encode_csc_measurement;
use veloframe::live::csc::CscMeasurement;
use veloframe::live::environmental::encode_pressure_pa;
use veloframe::live::thingy::encode_thingy_raw;
use veloframe::live::veloframe_imu::{encode_frame, ImuFormat};
use veloframe::live::{LiveAssembler, LiveSettings, SourceKind};
use veloframe::{Error, Sample, STANDARD_GRAVITY_MPS2};

const FORMAT: ImuFormat = ImuFormat {
    sample_interval_us: 10_000,
    accelerometer_lsb_per_g: 16384.0,
    gyroscope_lsb_per_dps: 16.4,
};

/// Settings without the event-time hold: each speed, cadence and pressure goes on the first row
/// after it arrived (the hold is tested in `tests/live_event_times.rs`).
fn receive_timed() -> LiveSettings {
    LiveSettings {
        event_time_hold_s: 0.0,
        ..LiveSettings::default()
    }
}

fn assembler() -> LiveAssembler {
    let mut a = LiveAssembler::new(receive_timed()).unwrap();
    a.push(SourceKind::VeloframeImuFormat, &FORMAT.encode(), 0.0)
        .unwrap();
    a
}

/// A frame of `n` resting samples starting at sample index `first` (device time = index × 10 ms).
fn imu_frame(first: u32, n: usize) -> Vec<u8> {
    let samples = vec![[0, 0, 16384, 0, 0, 0]; n];
    encode_frame(first as u16, first * 10_000, &samples).unwrap()
}

fn wheel(revolutions: u32, time: u16) -> Vec<u8> {
    encode_csc_measurement(&CscMeasurement {
        wheel: Some((revolutions, time)),
        crank: None,
    })
}

fn source<'a>(
    status: &'a veloframe::live::LiveStatus,
    label: &str,
) -> &'a veloframe::live::SourceStatus {
    status.sources.iter().find(|s| s.source == label).unwrap()
}

#[test]
fn source_kinds_map_to_and_from_uuids() {
    assert_eq!(
        SourceKind::from_characteristic_uuid("2a5b"),
        Some(SourceKind::CyclingSpeedCadence)
    );
    assert_eq!(
        SourceKind::from_characteristic_uuid("0x2A63"),
        Some(SourceKind::CyclingPower)
    );
    assert_eq!(
        SourceKind::from_characteristic_uuid("00002A6D-0000-1000-8000-00805F9B34FB"),
        Some(SourceKind::EnvironmentalPressure)
    );
    assert_eq!(
        SourceKind::from_characteristic_uuid("EF680406-9B35-4933-9B10-52FFA9740042"),
        Some(SourceKind::ThingyMotionRaw)
    );
    assert_eq!(
        SourceKind::from_characteristic_uuid("ef680202-9b35-4933-9b10-52ffa9740042"),
        Some(SourceKind::ThingyPressure)
    );
    for kind in SourceKind::ALL {
        assert_eq!(
            SourceKind::from_characteristic_uuid(kind.characteristic_uuid()),
            Some(kind)
        );
        assert_eq!(kind.service_uuid().len(), 36);
    }
    assert_eq!(
        SourceKind::CyclingSpeedCadence.service_uuid(),
        "00001816-0000-1000-8000-00805f9b34fb"
    );
    for bad in [
        "",
        "2a5",
        "zzzz",
        "2a5b-",
        "ef680406-9b35-4933-9b10-52ffa974004",
        "0406",
    ] {
        assert_eq!(SourceKind::from_characteristic_uuid(bad), None, "{bad}");
    }
}

#[test]
fn merged_timeline_attaches_updates_to_the_next_row() {
    let mut a = assembler();
    // IMU: 10 frames of 2 samples, 100 Hz, each received 5 ms after its last sample.
    // CSC at 0.045 s (first reading) and 0.105 s (1 revolution in 1 s → 2.13 m/s);
    // pressure at 0.125 s.
    let mut rows: Vec<Sample> = Vec::new();
    for k in 0..10u32 {
        let first = 2 * k;
        let receive = f64::from(first + 1) * 0.01 + 0.005;
        if k == 2 {
            a.push(SourceKind::CyclingSpeedCadence, &wheel(10, 0), 0.045)
                .unwrap();
        }
        if k == 5 {
            a.push(SourceKind::CyclingSpeedCadence, &wheel(11, 1024), 0.105)
                .unwrap();
        }
        if k == 6 {
            a.push(
                SourceKind::EnvironmentalPressure,
                &encode_pressure_pa(101_325.0),
                0.125,
            )
            .unwrap();
        }
        let ready = a
            .push(SourceKind::VeloframeImu, &imu_frame(first, 2), receive)
            .unwrap();
        assert_eq!(ready, 2);
        a.drain_into(&mut rows);
    }
    assert_eq!(rows.len(), 20);
    // Rows at 5 ms + 10 ms × i (the first frame sets the offset to 5 ms).
    for (i, row) in rows.iter().enumerate() {
        assert!(
            (row.time_s - (0.005 + 0.01 * i as f64)).abs() < 1e-9,
            "row {i}: {}",
            row.time_s
        );
        assert_eq!(row.accelerometer_mps2[2], STANDARD_GRAVITY_MPS2);
    }
    let with_speed: Vec<usize> = rows
        .iter()
        .enumerate()
        .filter(|(_, r)| r.speed_mps.is_some())
        .map(|(i, _)| i)
        .collect();
    // The speed received at 0.105 s goes to the first row at or after it: row 10 (0.105 s).
    assert_eq!(with_speed, vec![10]);
    assert!((rows[10].speed_mps.unwrap() - 2.13).abs() < 1e-12);
    let with_pressure: Vec<usize> = rows
        .iter()
        .enumerate()
        .filter(|(_, r)| r.pressure_pa.is_some())
        .map(|(i, _)| i)
        .collect();
    assert_eq!(with_pressure, vec![12]);
    assert_eq!(rows[12].pressure_pa, Some(101_325.0));
    assert!(rows.iter().all(|r| r.cadence_rpm.is_none()));
    let status = a.status();
    assert_eq!(status.samples_emitted, 20);
    assert_eq!(status.samples_ready, 0);
    assert_eq!(status.row_source.as_deref(), Some("veloframe IMU frames"));
    let imu = source(&status, "veloframe IMU frames");
    assert_eq!((imu.received, imu.decoded, imu.rejected), (10, 10, 0));
    assert!(
        (imu.rate_hz.unwrap() - 50.0).abs() < 1e-6,
        "{:?}",
        imu.rate_hz
    );
    assert!((status.imu_sample_rate_hz.unwrap() - 100.0).abs() < 1e-6);
    assert_eq!(status.gap_count, 0);
    assert_eq!(status.clock_adjustments, 0);
}

#[test]
fn lost_frames_become_gap_markers_and_warnings() {
    let mut a = assembler();
    a.push(SourceKind::VeloframeImu, &imu_frame(0, 2), 0.015)
        .unwrap();
    // Frames for samples 2..8 lost; next frame starts at sample 8.
    a.push(SourceKind::VeloframeImu, &imu_frame(8, 2), 0.095)
        .unwrap();
    let status = a.status();
    assert_eq!(status.lost_samples, 6);
    assert_eq!(status.gap_count, 1);
    let gap = &status.gaps[0];
    assert_eq!(gap.reason, "samples_lost");
    assert_eq!(gap.missing_samples, Some(6));
    assert!(
        (gap.start_s - 0.015).abs() < 1e-9 && (gap.end_s - 0.085).abs() < 1e-9,
        "{gap:?}"
    );
    assert!(status
        .warnings
        .iter()
        .any(|w| w.code == "samples_lost" && w.count == 1));
    assert_eq!(a.drain().len(), 4);
}

#[test]
fn garbage_is_counted_and_returned_as_a_located_error() {
    let mut a = assembler();
    match a.push(SourceKind::CyclingSpeedCadence, &[0x01, 0x02], 1.0) {
        Err(Error::Parse { location, .. }) => {
            assert_eq!(location.source, "CSC Measurement");
            assert_eq!(location.column.as_deref(), Some("byte offset 1"));
            assert_eq!(location.value.as_deref(), Some("01 02"));
        }
        other => panic!("{other:?}"),
    }
    assert!(a.push(SourceKind::VeloframeImu, &[0; 7], 1.0).is_err());
    assert!(a.push(SourceKind::CyclingPower, &[], 1.0).is_err());
    assert!(a
        .push(SourceKind::EnvironmentalPressure, &[0; 4], f64::NAN)
        .is_err());
    let status = a.status();
    let csc = source(&status, "CSC Measurement");
    assert_eq!((csc.received, csc.decoded, csc.rejected), (1, 0, 1));
    assert_eq!(csc.rejected_reasons.get("parse_error"), Some(&1));
    assert_eq!(
        source(&status, "Pressure")
            .rejected_reasons
            .get("not_finite"),
        Some(&1)
    );
    let parse = status
        .warnings
        .iter()
        .find(|w| w.code == "parse_error")
        .unwrap();
    assert_eq!(parse.count, 3);
    // Status serialises for the dashboard.
    let json = serde_json::to_string(&status).unwrap();
    assert!(json.contains("\"parse_error\""));
}

#[test]
fn frames_before_the_format_and_duplicates_are_rejected_with_reasons() {
    let mut a = LiveAssembler::new(LiveSettings::default()).unwrap();
    assert_eq!(
        a.push(SourceKind::VeloframeImu, &imu_frame(0, 1), 0.01)
            .unwrap(),
        0
    );
    a.push(SourceKind::VeloframeImuFormat, &FORMAT.encode(), 0.02)
        .unwrap();
    assert_eq!(
        a.push(SourceKind::VeloframeImu, &imu_frame(1, 1), 0.03)
            .unwrap(),
        1
    );
    assert_eq!(
        a.push(SourceKind::VeloframeImu, &imu_frame(1, 1), 0.031)
            .unwrap(),
        1
    );
    let status = a.status();
    let imu = source(&status, "veloframe IMU frames");
    assert_eq!(imu.rejected_reasons.get("format_not_read"), Some(&1));
    assert_eq!(imu.rejected_reasons.get("duplicate_frame"), Some(&1));
    assert_eq!(imu.received, 3);
}

#[test]
fn speed_decays_to_zero_when_the_sensor_goes_silent_and_reconnect_keeps_state() {
    let mut a = LiveAssembler::new(receive_timed()).unwrap();
    let mut rows = Vec::new();
    // Phone rows at 50 Hz for 12 s; wheel sensor notifies once a second for t = 0..=3, then is
    // gone until t = 9 (reconnect), with counters continuing (1 revolution per second).
    for i in 0..600u32 {
        let t = f64::from(i) * 0.02;
        if i % 50 == 0 {
            let second = i / 50;
            if second <= 3 || second >= 9 {
                a.push(
                    SourceKind::CyclingSpeedCadence,
                    &wheel(second, (second * 1024) as u16),
                    t,
                )
                .unwrap();
            }
        }
        a.push_device_motion(t, [0.0, 0.0, 9.81], [0.0, 0.0, 0.0], 20.0)
            .unwrap();
        a.drain_into(&mut rows);
    }
    let speeds: Vec<(f64, f64)> = rows
        .iter()
        .filter_map(|r| r.speed_mps.map(|s| (r.time_s, s)))
        .collect();
    // t = 1, 2, 3: 2.13 m/s; t = 6 (3 s after the last revolution): 0; t = 10, 11: 2.13 again.
    // The 6 revolutions over the outage (3 s to 9 s, a span longer than the decay timeout) wait for
    // the next notification to tell whether the wheel stood still in it; it did not (a start from
    // rest would have begun before 3 s), so they are spread over the outage with their mean and,
    // receive-timed, all land on the row of t = 10 with that notification's value.
    let expect = [
        (1.0, 2.13),
        (2.0, 2.13),
        (3.0, 2.13),
        (6.0, 0.0),
        (10.0, 2.13),
        (11.0, 2.13),
    ];
    assert_eq!(speeds.len(), expect.len(), "{speeds:?}");
    for ((t, s), (te, se)) in speeds.iter().zip(expect) {
        assert!((t - te).abs() < 1e-9 && (s - se).abs() < 1e-9, "{speeds:?}");
    }
    assert_eq!(a.status().gap_count, 0);
}

#[test]
fn device_motion_maps_alpha_beta_gamma_to_x_y_z_and_reports_time_gaps() {
    let mut a = LiveAssembler::new(LiveSettings::default()).unwrap();
    a.push_device_motion(1.0, [0.1, 0.2, 9.8], [10.0, 20.0, 30.0], 16.0)
        .unwrap();
    a.push_device_motion(1.016, [0.1, 0.2, 9.8], [10.0, 20.0, 30.0], 16.0)
        .unwrap();
    // 0.5 s pause (tab in background): a gap of about 30 missing events.
    a.push_device_motion(1.516, [0.1, 0.2, 9.8], [10.0, 20.0, 30.0], 16.0)
        .unwrap();
    let rows = a.drain();
    assert_eq!(rows.len(), 3);
    assert_eq!(rows[0].gyroscope_dps, [10.0, 20.0, 30.0]);
    assert_eq!(rows[0].accelerometer_mps2, [0.1, 0.2, 9.8]);
    let status = a.status();
    assert_eq!(status.gap_count, 1);
    assert_eq!(status.gaps[0].reason, "time_gap");
    assert_eq!(status.gaps[0].missing_samples, Some(30));
    assert!(a
        .push_device_motion(2.0, [0.0; 3], [f64::NAN, 0.0, 0.0], 16.0)
        .is_err());
    assert_eq!(
        source(&a.status(), "DeviceMotionEvent")
            .rejected_reasons
            .get("not_finite"),
        Some(&1)
    );
}

#[test]
fn geolocation_speed_is_used_only_without_a_recent_wheel_speed() {
    let mut a = LiveAssembler::new(receive_timed()).unwrap();
    a.push_geolocation_speed(0.5, 4.0).unwrap();
    a.push_device_motion(0.6, [0.0, 0.0, 9.81], [0.0; 3], 20.0)
        .unwrap();
    a.push(SourceKind::CyclingSpeedCadence, &wheel(0, 0), 1.0)
        .unwrap();
    a.push(SourceKind::CyclingSpeedCadence, &wheel(1, 1024), 2.0)
        .unwrap();
    a.push_geolocation_speed(3.0, 5.0).unwrap(); // wheel speed 1 s ago: ignored
    a.push_device_motion(3.1, [0.0, 0.0, 9.81], [0.0; 3], 20.0)
        .unwrap();
    let rows = a.drain();
    assert_eq!(rows[0].speed_mps, Some(4.0));
    assert!((rows[1].speed_mps.unwrap() - 2.13).abs() < 1e-12);
    let status = a.status();
    assert_eq!(
        source(&status, "Geolocation")
            .rejected_reasons
            .get("wheel_speed_preferred"),
        Some(&1)
    );
    assert!(a.push_geolocation_speed(4.0, -1.0).is_err());
}

#[test]
fn one_imu_drives_the_rows_until_it_goes_silent() {
    let mut a = assembler();
    a.push(SourceKind::VeloframeImu, &imu_frame(0, 1), 0.01)
        .unwrap();
    // A Thingy arriving meanwhile is rejected.
    let raw = encode_thingy_raw([0, 0, -1024], [0; 3], [0; 3]);
    a.push(SourceKind::ThingyMotionRaw, &raw, 0.02).unwrap();
    a.push(SourceKind::VeloframeImu, &imu_frame(1, 1), 0.02)
        .unwrap();
    assert_eq!(a.drain().len(), 2);
    // 3 s of silence from the IMU: the Thingy takes over (negated accelerometer → +g on z).
    a.push(SourceKind::ThingyMotionRaw, &raw, 3.5).unwrap();
    let rows = a.drain();
    assert_eq!(rows.len(), 1);
    assert_eq!(rows[0].time_s, 3.5);
    assert_eq!(
        rows[0].accelerometer_mps2,
        [0.0, 0.0, STANDARD_GRAVITY_MPS2]
    );
    let status = a.status();
    assert_eq!(status.row_source.as_deref(), Some("Thingy Raw Data"));
    assert_eq!(
        source(&status, "Thingy Raw Data")
            .rejected_reasons
            .get("not_row_source"),
        Some(&1)
    );
    assert!(status
        .warnings
        .iter()
        .any(|w| w.code == "row_source_changed"));
    assert_eq!(status.gap_count, 1, "the 3.5 s hole is a time gap");
}

#[test]
fn row_times_stay_strictly_increasing() {
    let mut a = LiveAssembler::new(LiveSettings::default()).unwrap();
    a.push_device_motion(1.0, [0.0, 0.0, 9.81], [0.0; 3], 10.0)
        .unwrap();
    a.push_device_motion(1.0, [0.0, 0.0, 9.81], [0.0; 3], 10.0)
        .unwrap();
    a.push_device_motion(0.9, [0.0, 0.0, 9.81], [0.0; 3], 10.0)
        .unwrap();
    let rows = a.drain();
    assert!(
        rows.windows(2).all(|w| w[1].time_s > w[0].time_s),
        "{rows:?}"
    );
    assert_eq!(a.status().clock_adjustments, 2);
}

#[test]
fn settings_are_validated() {
    let bad = LiveSettings {
        receive_gap_s: 0.0,
        ..LiveSettings::default()
    };
    assert!(matches!(
        LiveAssembler::new(bad),
        Err(Error::InvalidSetting {
            field: "receive_gap_s",
            ..
        })
    ));
    let bad = LiveSettings {
        device_clock_drift_ppm: f64::INFINITY,
        ..LiveSettings::default()
    };
    assert!(LiveAssembler::new(bad).is_err());
}

/// SplitMix64: a small seeded generator, so the fuzz below is the same on every run.
struct SplitMix64(u64);

impl SplitMix64 {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
}

#[test]
fn arbitrary_bytes_never_panic_and_rows_stay_ordered() {
    let mut rng = SplitMix64(0x5eed_1e55);
    // Start with a valid format so random frames reach the IMU decoder's sequence and clock logic.
    let mut a = assembler();
    let mut rows = Vec::new();
    let mut errors = 0;
    let mut t = 0.0;
    for _ in 0..50_000 {
        let kind = SourceKind::ALL[(rng.next() % SourceKind::ALL.len() as u64) as usize];
        // Mostly plausible lengths, sometimes anything up to 64 bytes.
        let len = match rng.next() % 4 {
            0 => (rng.next() % 64) as usize,
            1 => 18,
            2 => 6 + 12 * (1 + (rng.next() % 3) as usize),
            _ => [1, 4, 5, 7, 11, 12][(rng.next() % 6) as usize],
        };
        let bytes: Vec<u8> = (0..len).map(|_| rng.next() as u8).collect();
        t += (rng.next() % 1000) as f64 * 1e-4;
        match a.push(kind, &bytes, t) {
            Ok(_) => {}
            Err(Error::Parse { location, .. }) => {
                assert_eq!(location.source, kind.label());
                errors += 1;
            }
            Err(other) => panic!("unexpected error kind {other:?}"),
        }
        a.drain_into(&mut rows);
    }
    assert!(errors > 1000, "random bytes should mostly fail: {errors}");
    assert!(!rows.is_empty(), "some random frames decode");
    assert!(rows.windows(2).all(|w| w[1].time_s > w[0].time_s));
    for row in &rows {
        assert!(row.time_s.is_finite());
        assert!(row
            .accelerometer_mps2
            .iter()
            .chain(&row.gyroscope_dps)
            .all(|v| v.is_finite()));
        for v in [row.speed_mps, row.cadence_rpm, row.pressure_pa]
            .into_iter()
            .flatten()
        {
            assert!(v.is_finite() && v >= 0.0, "{row:?}");
        }
    }
    let status = a.status();
    let total: u64 = status.sources.iter().map(|s| s.received).sum();
    assert_eq!(total, 50_000 + 1);
    assert!(source(&status, "veloframe IMU frames").decoded > 100);
}

#[test]
fn device_restart_is_a_gap_with_unknown_missing_samples() {
    let mut a = assembler();
    a.push(SourceKind::VeloframeImu, &imu_frame(500, 1), 5.0)
        .unwrap();
    a.push(SourceKind::VeloframeImu, &imu_frame(0, 1), 7.0)
        .unwrap();
    let rows = a.drain();
    assert_eq!(rows.len(), 2);
    assert!((rows[1].time_s - 7.0).abs() < 1e-9);
    let status = a.status();
    assert_eq!(status.gaps[0].reason, "device_restart");
    assert_eq!(status.gaps[0].missing_samples, None);
    assert!(status.warnings.iter().any(|w| w.code == "device_restart"));
}

#[test]
fn cycling_power_and_thingy_pressure_feed_the_rows() {
    use veloframe::live::cycling_power::{encode_cycling_power_measurement, CyclingPowerFields};
    use veloframe::live::thingy::encode_thingy_pressure;
    let mut a = LiveAssembler::new(receive_timed()).unwrap();
    let cp = |w: (u32, u16), c: (u16, u16)| {
        encode_cycling_power_measurement(&CyclingPowerFields {
            power_w: 180,
            pedal_power_balance: Some(100),
            wheel: Some(w),
            crank: Some(c),
            ..Default::default()
        })
    };
    a.push(SourceKind::CyclingPower, &cp((0, 0), (0, 0)), 0.0)
        .unwrap();
    // Wheel: 2 revolutions in 2048 ticks = 1 s at 1/2048 s → 4.26 m/s.
    // Crank: 3 revolutions in 2048 ticks = 2 s at 1/1024 s → 90 rpm.
    a.push(SourceKind::CyclingPower, &cp((2, 2048), (3, 2048)), 1.0)
        .unwrap();
    a.push(
        SourceKind::ThingyPressure,
        &encode_thingy_pressure(1000, 50),
        1.0,
    )
    .unwrap();
    a.push_device_motion(1.01, [0.0, 0.0, 9.81], [0.0; 3], 10.0)
        .unwrap();
    a.push_device_motion(1.02, [0.0, 0.0, 9.81], [0.0; 3], 10.0)
        .unwrap();
    let rows = a.drain();
    assert!((rows[0].speed_mps.unwrap() - 4.26).abs() < 1e-12);
    assert!((rows[0].cadence_rpm.unwrap() - 90.0).abs() < 1e-12);
    assert_eq!(rows[0].pressure_pa, Some(100_050.0));
    assert_eq!(
        (rows[1].speed_mps, rows[1].cadence_rpm, rows[1].pressure_pa),
        (None, None, None)
    );
    let status = a.status();
    assert_eq!(status.last_power_w, Some(180));
    assert_eq!(source(&status, "CP Measurement").decoded, 2);
}

#[test]
fn a_stopped_wheel_sensor_still_wins_over_geolocation() {
    let mut a = LiveAssembler::new(receive_timed()).unwrap();
    // Wheel sensor alive but the wheel is still: same count and time every second.
    for s in 0..10 {
        a.push(
            SourceKind::CyclingSpeedCadence,
            &wheel(42, 4242),
            f64::from(s),
        )
        .unwrap();
    }
    a.push_geolocation_speed(9.5, 0.4).unwrap();
    a.push_device_motion(9.6, [0.0, 0.0, 9.81], [0.0; 3], 10.0)
        .unwrap();
    assert_eq!(a.drain()[0].speed_mps, None);
    assert_eq!(
        source(&a.status(), "Geolocation")
            .rejected_reasons
            .get("wheel_speed_preferred"),
        Some(&1)
    );
}

/// The status's warnings as JSON: one entry per code in the order first seen, the message of the
/// first occurrence, every occurrence counted, the first five locations kept (the payload in hex).
#[test]
fn warnings_json_keeps_codes_in_order_counts_and_the_first_five_locations() {
    let mut a = assembler();
    for i in 0..7u8 {
        assert!(a
            .push(SourceKind::CyclingSpeedCadence, &[0x01, i], 1.0)
            .is_err());
    }
    a.push(SourceKind::VeloframeImu, &imu_frame(0, 2), 0.015)
        .unwrap();
    a.push(SourceKind::VeloframeImu, &imu_frame(8, 2), 0.095)
        .unwrap();
    let json = serde_json::to_value(a.status().warnings).unwrap();
    let location = |i: u8| {
        serde_json::json!({
            "source": "CSC Measurement",
            "line": null,
            "column": "byte offset 1",
            "value": format!("01 {i:02x}"),
        })
    };
    let expected = serde_json::json!([
        {
            "code": "parse_error",
            "message": "a notification could not be decoded",
            "count": 7,
            "first_locations": (0..5).map(location).collect::<Vec<_>>(),
        },
        {
            "code": "samples_lost",
            "message": "veloframe IMU frames were lost (sequence gap)",
            "count": 1,
            "first_locations": [{
                "source": "veloframe IMU frames",
                "line": null,
                "column": null,
                "value": hex(&imu_frame(8, 2)),
            }],
        },
    ]);
    assert_eq!(json, expected);
}

fn hex(bytes: &[u8]) -> String {
    let text: Vec<String> = bytes.iter().take(48).map(|b| format!("{b:02x}")).collect();
    text.join(" ") + if bytes.len() > 48 { " …" } else { "" }
}
