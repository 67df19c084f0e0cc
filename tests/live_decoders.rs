//! Byte-fixture tests of the stateless GATT decoders and the stateful speed/cadence logic.

use veloframe::live::csc::{
    decode_csc_measurement, encode_csc_measurement, ChannelNote, CscDecoder, CscMeasurement,
    RevolutionEvent, RevolutionTracker, SpeedCadenceSettings,
};
use veloframe::live::cycling_power::{
    decode_cycling_power_measurement, encode_cycling_power_measurement, CyclingPowerDecoder,
    CyclingPowerFields,
};
use veloframe::live::environmental::{decode_pressure_pa, encode_pressure_pa};
use veloframe::live::thingy::{
    decode_thingy_pressure_pa, decode_thingy_raw, encode_thingy_pressure, encode_thingy_raw,
    ThingyMotionConfig,
};
use veloframe::{Error, STANDARD_GRAVITY_MPS2};

fn close(a: f64, b: f64, tolerance: f64) -> bool {
    (a - b).abs() <= tolerance
}

/// Asserts `result` is a parse error from `source` at `offset`, carrying the payload in hex.
fn assert_parse_error<T: std::fmt::Debug>(
    result: veloframe::Result<T>,
    source: &str,
    offset: usize,
) {
    match result {
        Err(Error::Parse { location, message }) => {
            assert_eq!(location.source, source, "{message}");
            assert_eq!(
                location.column.as_deref(),
                Some(format!("byte offset {offset}").as_str()),
                "{message}"
            );
            assert!(location.value.is_some());
            assert!(!message.is_empty());
        }
        other => panic!("expected a parse error from {source} at {offset}, got {other:?}"),
    }
}

// ---------- CSC Measurement ----------

#[test]
fn csc_decodes_every_flag_combination() {
    // flags 0: nothing.
    assert_eq!(
        decode_csc_measurement(&[0x00]).unwrap(),
        CscMeasurement {
            wheel: None,
            crank: None
        }
    );
    // flags 1: wheel 0x01020304 revolutions, time 0x0506.
    assert_eq!(
        decode_csc_measurement(&[0x01, 0x04, 0x03, 0x02, 0x01, 0x06, 0x05]).unwrap(),
        CscMeasurement {
            wheel: Some((0x0102_0304, 0x0506)),
            crank: None
        }
    );
    // flags 2: crank 0x0a0b revolutions, time 0x0c0d.
    assert_eq!(
        decode_csc_measurement(&[0x02, 0x0b, 0x0a, 0x0d, 0x0c]).unwrap(),
        CscMeasurement {
            wheel: None,
            crank: Some((0x0a0b, 0x0c0d))
        }
    );
    // flags 3: both, wheel first.
    assert_eq!(
        decode_csc_measurement(&[0x03, 0x10, 0, 0, 0, 0x00, 0x04, 0x20, 0x00, 0x00, 0x08]).unwrap(),
        CscMeasurement {
            wheel: Some((16, 1024)),
            crank: Some((32, 2048))
        }
    );
}

#[test]
fn csc_short_trailing_and_reserved_payloads_are_located_errors() {
    assert_parse_error(decode_csc_measurement(&[]), "CSC Measurement", 0);
    // Wheel flag but only 3 revolution bytes: the u32 at offset 1 is short.
    assert_parse_error(
        decode_csc_measurement(&[0x01, 1, 2, 3]),
        "CSC Measurement",
        1,
    );
    // Wheel complete, event time missing its second byte.
    assert_parse_error(
        decode_csc_measurement(&[0x01, 1, 2, 3, 4, 5]),
        "CSC Measurement",
        5,
    );
    // Both flags, crank time missing: the u16 at offset 9 is short.
    assert_parse_error(
        decode_csc_measurement(&[0x03, 0, 0, 0, 0, 0, 0, 0, 0, 0]),
        "CSC Measurement",
        9,
    );
    // Crank only, but wheel-sized payload: trailing bytes after offset 5.
    assert_parse_error(
        decode_csc_measurement(&[0x02, 0, 0, 0, 0, 9, 9]),
        "CSC Measurement",
        5,
    );
    // Reserved flag bit.
    assert_parse_error(decode_csc_measurement(&[0x04]), "CSC Measurement", 0);
    // The hex dump is the payload.
    match decode_csc_measurement(&[0x01, 0xab]) {
        Err(Error::Parse { location, .. }) => assert_eq!(location.value.as_deref(), Some("01 ab")),
        other => panic!("{other:?}"),
    }
}

#[test]
fn csc_encode_round_trips() {
    for m in [
        CscMeasurement {
            wheel: None,
            crank: None,
        },
        CscMeasurement {
            wheel: Some((u32::MAX, 65535)),
            crank: None,
        },
        CscMeasurement {
            wheel: None,
            crank: Some((7, 9)),
        },
        CscMeasurement {
            wheel: Some((1, 2)),
            crank: Some((3, 4)),
        },
    ] {
        assert_eq!(
            decode_csc_measurement(&encode_csc_measurement(&m)).unwrap(),
            m
        );
    }
}

fn wheel(revolutions: u32, time: u16) -> Vec<u8> {
    let mut out = vec![0x01];
    out.extend_from_slice(&revolutions.to_le_bytes());
    out.extend_from_slice(&time.to_le_bytes());
    out
}

fn crank(revolutions: u16, time: u16) -> Vec<u8> {
    let mut out = vec![0x02];
    out.extend_from_slice(&revolutions.to_le_bytes());
    out.extend_from_slice(&time.to_le_bytes());
    out
}

fn decoder() -> CscDecoder {
    CscDecoder::new(SpeedCadenceSettings::default()).unwrap()
}

#[test]
fn csc_first_notification_gives_no_value_then_speed_from_deltas() {
    let mut d = decoder();
    let first = d.push(&wheel(100, 1000), 10.0).unwrap();
    assert_eq!(first.speed_mps, None);
    assert_eq!(first.cadence_rpm, None);
    // 2 revolutions in 2048 ticks = 2 s: 2 × 2.13 m / 2 s.
    let second = d.push(&wheel(102, 3048), 11.0).unwrap();
    assert!(close(second.speed_mps.unwrap(), 2.13, 1e-12), "{second:?}");
    assert_eq!(second.cadence_rpm, None);
}

#[test]
fn csc_wheel_circumference_is_a_setting() {
    let settings = SpeedCadenceSettings {
        wheel_circumference_m: 2.25,
        ..Default::default()
    };
    let mut d = CscDecoder::new(settings).unwrap();
    d.push(&wheel(0, 0), 0.0).unwrap();
    let u = d.push(&wheel(4, 2048), 1.0).unwrap();
    assert!(close(u.speed_mps.unwrap(), 4.0 * 2.25 / 2.0, 1e-12));
    assert!(CscDecoder::new(SpeedCadenceSettings {
        wheel_circumference_m: 0.0,
        ..Default::default()
    })
    .is_err());
    assert!(CscDecoder::new(SpeedCadenceSettings {
        decay_timeout_s: f64::NAN,
        ..Default::default()
    })
    .is_err());
}

#[test]
fn csc_event_time_wrap_is_taken_modulo_65536() {
    let mut d = decoder();
    d.push(&wheel(500, 65000), 0.0).unwrap();
    // 65000 + 1024 = 66024 → 488 after the wrap: 1 revolution in 1 s.
    let u = d.push(&wheel(501, 488), 1.0).unwrap();
    assert!(close(u.speed_mps.unwrap(), 2.13, 1e-12), "{u:?}");
}

#[test]
fn csc_crank_revolution_wrap_is_taken_modulo_65536() {
    let mut d = decoder();
    d.push(&crank(65535, 60000), 0.0).unwrap();
    // 65535 → 1 is 2 revolutions; 60000 → 61024 is 1 s: 120 rpm.
    let u = d.push(&crank(1, 61024), 1.0).unwrap();
    assert!(close(u.cadence_rpm.unwrap(), 120.0, 1e-9), "{u:?}");
    assert_eq!(u.crank_note, None);
    // And both wraps at once: revolutions 65535 → 0, time 65300 → 188 (424 ticks).
    let mut d = decoder();
    d.push(&crank(65535, 65300), 0.0).unwrap();
    let u = d.push(&crank(0, 188), 0.5).unwrap();
    assert!(
        close(u.cadence_rpm.unwrap(), 60.0 * 1024.0 / 424.0, 1e-9),
        "{u:?}"
    );
}

#[test]
fn csc_repeated_event_time_gives_no_new_value_and_decays_to_zero_after_timeout() {
    let mut d = decoder();
    d.push(&wheel(10, 0), 0.0).unwrap();
    let moving = d.push(&wheel(11, 1024), 1.0).unwrap();
    assert!(moving.speed_mps.unwrap() > 0.0);
    // Same count and time: the wheel has not completed a revolution.
    for t in [2.0, 3.0, 3.9] {
        let u = d.push(&wheel(11, 1024), t).unwrap();
        assert_eq!(u.speed_mps, None, "at {t}");
    }
    // 3 s after the last new revolution (received at 1.0): speed 0, once.
    let stopped = d.push(&wheel(11, 1024), 4.0).unwrap();
    assert_eq!(stopped.speed_mps, Some(0.0));
    let after = d.push(&wheel(11, 1024), 5.0).unwrap();
    assert_eq!(after.speed_mps, None);
    // Decay also without notifications (sensor gone) via check_decay.
    let mut d = decoder();
    d.push(&crank(0, 0), 0.0).unwrap();
    d.push(&crank(1, 1024), 1.0).unwrap();
    assert_eq!(d.check_decay(2.0).cadence_rpm, None);
    assert_eq!(d.check_decay(4.5).cadence_rpm, Some(0.0));
    assert_eq!(d.check_decay(5.5).cadence_rpm, None);
}

#[test]
fn csc_counter_reset_resynchronises_with_a_note() {
    let mut d = decoder();
    d.push(&wheel(5000, 100), 0.0).unwrap();
    d.push(&wheel(5001, 1124), 1.0).unwrap();
    // Sensor rebooted: count 3.
    let reset = d.push(&wheel(3, 50), 2.0).unwrap();
    assert_eq!(reset.speed_mps, None);
    assert_eq!(reset.wheel_note, Some(ChannelNote::CounterReset));
    // Next reading is measured from the new count.
    let u = d.push(&wheel(4, 1074), 3.0).unwrap();
    assert!(close(u.speed_mps.unwrap(), 2.13, 1e-12));
    // Crank (16-bit): 1000 → 10 is a reset, not a wrap.
    let mut d = decoder();
    d.push(&crank(1000, 0), 0.0).unwrap();
    assert_eq!(
        d.push(&crank(10, 500), 1.0).unwrap().crank_note,
        Some(ChannelNote::CounterReset)
    );
}

#[test]
fn csc_implausible_speed_and_cadence_are_flagged_not_reported() {
    let mut d = decoder();
    d.push(&wheel(0, 0), 0.0).unwrap();
    // 30 revolutions in 1 s = 63.9 m/s.
    let u = d.push(&wheel(30, 1024), 1.0).unwrap();
    assert_eq!(u.speed_mps, None);
    match u.wheel_note {
        Some(ChannelNote::Implausible(v)) => assert!(close(v, 63.9, 1e-9)),
        other => panic!("{other:?}"),
    }
    // Revolutions without the event time moving: flagged too.
    let u = d.push(&wheel(31, 1024), 2.0).unwrap();
    assert!(matches!(u.wheel_note, Some(ChannelNote::Implausible(v)) if v.is_infinite()));
    // Crank: 10 revolutions in 1 s = 600 rpm.
    let mut d = decoder();
    d.push(&crank(0, 0), 0.0).unwrap();
    let u = d.push(&crank(10, 1024), 1.0).unwrap();
    assert!(matches!(u.crank_note, Some(ChannelNote::Implausible(v)) if close(v, 600.0, 1e-9)));
}

#[test]
fn csc_long_pause_resynchronises_because_event_times_may_have_wrapped() {
    let mut d = decoder();
    d.push(&wheel(0, 0), 0.0).unwrap();
    // 70 s later (event time wrapped once): the delta would be 70 − 64 = 6 s, wrong.
    let u = d.push(&wheel(1, (70 * 1024 % 65536) as u16), 70.0).unwrap();
    assert_eq!(u.speed_mps, None);
    assert_eq!(u.wheel_note, Some(ChannelNote::Resynchronised));
    let u = d.push(&wheel(2, (71 * 1024 % 65536) as u16), 71.0).unwrap();
    assert!(close(u.speed_mps.unwrap(), 2.13, 1e-12));
}

#[test]
fn revolution_tracker_reports_each_event_kind() {
    let mut t = RevolutionTracker::new(16, 1024.0, 10.0, 3.0);
    assert_eq!(t.update(0, 0, 0.0), RevolutionEvent::First);
    assert_eq!(t.update(0, 0, 0.5), RevolutionEvent::NoNewRevolution);
    assert_eq!(
        t.update(2, 512, 1.0),
        RevolutionEvent::Rate {
            revolutions_per_s: 4.0,
            revolutions: 2,
            duration_s: 0.5
        }
    );
    assert_eq!(t.update(2, 512, 4.0), RevolutionEvent::Stopped);
    assert_eq!(
        t.update(1, 600, 5.0),
        RevolutionEvent::CounterReset {
            previous: 2,
            current: 1
        }
    );
}

#[test]
fn a_stop_is_reported_at_the_timeout_whatever_the_receive_clock_s_origin() {
    // The same schedule (a revolution at 5 s, a check exactly 3 s later) on receive clocks that
    // started at many origins, as a page's ride clock does: sums that round either side of 3 s.
    let mut late = Vec::new();
    for k in 0..2000 {
        let origin_s = 2.0 + f64::from(k) * 0.000_1 + 0.000_012_3;
        let mut t = RevolutionTracker::new(16, 1024.0, 10.0, 3.0);
        t.update(0, 0, origin_s + 4.0);
        assert!(matches!(
            t.update(2, 1024, origin_s + 5.0),
            RevolutionEvent::Rate { .. }
        ));
        if t.check_decay(origin_s + 8.0) != RevolutionEvent::Stopped {
            late.push(origin_s);
        }
    }
    assert!(
        late.is_empty(),
        "{} origins missed the stop, e.g. {:?}",
        late.len(),
        &late[..late.len().min(3)]
    );
}

#[test]
fn a_span_with_the_wheel_at_rest_waits_for_the_next_one_and_starts_from_rest() {
    let mut t = RevolutionTracker::new(32, 1024.0, 10.0, 3.0);
    assert_eq!(t.update(0, 0, 0.0), RevolutionEvent::First);
    assert!(t.take_pulses().is_empty());
    // 2 revolutions ending at 8 s after standing since 0 s: not placed yet.
    assert!(matches!(
        t.update(2, 8 * 1024, 8.0),
        RevolutionEvent::Rate { revolutions: 2, .. }
    ));
    assert!(t.take_pulses().is_empty());
    // 3 more in the next second: all five under a start from rest, the first without a value.
    assert!(matches!(
        t.update(5, 9 * 1024, 9.0),
        RevolutionEvent::Rate { revolutions: 3, .. }
    ));
    let got = t.take_pulses();
    assert_eq!(got.len(), 4, "{got:?}");
    assert!((got[0].time_s - 8.0).abs() < 1e-9 && (got[3].time_s - 9.0).abs() < 1e-9);
    assert!(got
        .windows(2)
        .all(|w| w[1].revolutions_per_s > w[0].revolutions_per_s));
    assert!(
        got.iter().all(|p| p.time_s > 6.0),
        "none in the standstill: {got:?}"
    );
    // Then the usual linear rate.
    t.update(8, 10 * 1024, 10.0);
    assert_eq!(t.take_pulses().len(), 3);
}

// ---------- CP Measurement ----------

#[test]
fn cp_hand_fixtures_decode_with_shifted_offsets() {
    // flags 0x0000, power 250 W.
    let m = decode_cycling_power_measurement(&[0x00, 0x00, 0xfa, 0x00]).unwrap();
    assert_eq!(m.power_w, 250);
    assert_eq!(m.wheel, None);
    // Negative power (s16): −5 W.
    assert_eq!(
        decode_cycling_power_measurement(&[0, 0, 0xfb, 0xff])
            .unwrap()
            .power_w,
        -5
    );
    // flags 0x0035 = balance (bit0) + torque (bit2) + wheel (bit4) + crank (bit5).
    let bytes = [
        0x35, 0x00, // flags
        0x2c, 0x01, // power 300 W
        0x64, // balance 100 → 50 %
        0x40, 0x00, // torque 64/32 = 2 N·m
        0x0a, 0x00, 0x00, 0x00, 0x00, 0x08, // wheel 10 revs, time 2048
        0x05, 0x00, 0x00, 0x04, // crank 5 revs, time 1024
    ];
    let m = decode_cycling_power_measurement(&bytes).unwrap();
    assert_eq!(m.power_w, 300);
    assert_eq!(m.pedal_power_balance_percent, Some(50.0));
    assert_eq!(m.accumulated_torque_nm, Some(2.0));
    assert_eq!(m.wheel, Some((10, 2048)));
    assert_eq!(m.crank, Some((5, 1024)));
    // flags 0x0f00... bits 8-11: angles, TDS, BDS, energy after power.
    let bytes = [
        0x00, 0x0f, 0x00, 0x00, // flags 0x0f00, power 0
        0x23, 0x61, 0x45, // max angle 0x123, min angle 0x456
        0x5a, 0x00, // TDS 90
        0x0e, 0x01, // BDS 270
        0x10, 0x00, // energy 16 kJ
    ];
    let m = decode_cycling_power_measurement(&bytes).unwrap();
    assert_eq!(m.extreme_angles_deg, Some((0x123, 0x456)));
    assert_eq!(m.top_dead_spot_angle_deg, Some(90));
    assert_eq!(m.bottom_dead_spot_angle_deg, Some(270));
    assert_eq!(m.accumulated_energy_kj, Some(16));
    // flags 0x00c0: extreme force then extreme torque.
    let bytes = [
        0xc0, 0x00, 0x00, 0x00, 0xe8, 0x03, 0x9c, 0xff, 0x40, 0x00, 0xe0, 0xff,
    ];
    let m = decode_cycling_power_measurement(&bytes).unwrap();
    assert_eq!(m.extreme_force_n, Some((1000, -100)));
    assert_eq!(m.extreme_torque_nm, Some((2.0, -1.0)));
}

/// Every subset of the ten field-bearing flag bits: encode, decode, compare every field. Each
/// field has a distinct value, so a wrong offset for any field shows.
#[test]
fn cp_every_combination_of_optional_fields_round_trips() {
    for mask in 0u32..(1 << 10) {
        let on = |i: u32| mask & (1 << i) != 0;
        let fields = CyclingPowerFields {
            extra_flags: 0x0002 | 0x0008,
            power_w: 123,
            pedal_power_balance: on(0).then_some(77),
            accumulated_torque: on(1).then_some(0x1234),
            wheel: on(2).then_some((0xdead_beef, 0x4321)),
            crank: on(3).then_some((0x0bad, 0x0f0f)),
            extreme_force: on(4).then_some((-2, 3)),
            extreme_torque: on(5).then_some((64, -32)),
            extreme_angles: on(6).then_some((4095, 1)),
            top_dead_spot: on(7).then_some(11),
            bottom_dead_spot: on(8).then_some(191),
            accumulated_energy: on(9).then_some(999),
        };
        let bytes = encode_cycling_power_measurement(&fields);
        let m = decode_cycling_power_measurement(&bytes).unwrap();
        assert_eq!(m.power_w, 123);
        assert_eq!(m.flags & 0x000a, 0x000a, "flag-only bits kept");
        assert_eq!(
            m.pedal_power_balance_percent,
            fields.pedal_power_balance.map(|v| f64::from(v) / 2.0)
        );
        assert_eq!(
            m.accumulated_torque_nm,
            fields.accumulated_torque.map(|v| f64::from(v) / 32.0)
        );
        assert_eq!(m.wheel, fields.wheel);
        assert_eq!(m.crank, fields.crank);
        assert_eq!(m.extreme_force_n, fields.extreme_force);
        assert_eq!(
            m.extreme_torque_nm,
            fields
                .extreme_torque
                .map(|(a, b)| (f64::from(a) / 32.0, f64::from(b) / 32.0))
        );
        assert_eq!(m.extreme_angles_deg, fields.extreme_angles);
        assert_eq!(m.top_dead_spot_angle_deg, fields.top_dead_spot);
        assert_eq!(m.bottom_dead_spot_angle_deg, fields.bottom_dead_spot);
        assert_eq!(m.accumulated_energy_kj, fields.accumulated_energy);
        // Every truncation is an error, never a panic.
        for cut in 0..bytes.len() {
            assert!(decode_cycling_power_measurement(&bytes[..cut]).is_err());
        }
    }
}

#[test]
fn cp_bad_payloads_are_located_errors() {
    assert_parse_error(
        decode_cycling_power_measurement(&[0x00]),
        "CP Measurement",
        0,
    );
    assert_parse_error(
        decode_cycling_power_measurement(&[0x00, 0x00, 0x01]),
        "CP Measurement",
        2,
    );
    // Wheel flag, wheel data short: the u32 at offset 4.
    assert_parse_error(
        decode_cycling_power_measurement(&[0x10, 0x00, 0, 0, 1, 2]),
        "CP Measurement",
        4,
    );
    // Balance present shifts the wheel to offset 5; its time is at 9 and is short.
    assert_parse_error(
        decode_cycling_power_measurement(&[0x11, 0x00, 0, 0, 50, 1, 0, 0, 0, 7]),
        "CP Measurement",
        9,
    );
    // Reserved bits 13-15.
    assert_parse_error(
        decode_cycling_power_measurement(&[0x00, 0x20, 0, 0]),
        "CP Measurement",
        0,
    );
    // Trailing byte.
    assert_parse_error(
        decode_cycling_power_measurement(&[0x00, 0x00, 0, 0, 9]),
        "CP Measurement",
        4,
    );
}

#[test]
fn cp_wheel_event_time_is_in_1_2048_s_and_crank_in_1_1024_s() {
    let mut d = CyclingPowerDecoder::new(SpeedCadenceSettings::default()).unwrap();
    let fields = |w: (u32, u16), c: (u16, u16)| CyclingPowerFields {
        power_w: 200,
        wheel: Some(w),
        crank: Some(c),
        ..Default::default()
    };
    let first = d
        .push(
            &encode_cycling_power_measurement(&fields((0, 0), (0, 0))),
            0.0,
        )
        .unwrap();
    assert_eq!(first.speed_cadence.speed_mps, None);
    assert_eq!(first.measurement.power_w, 200);
    // 1 wheel revolution in 2048 ticks = 1 s → 2.13 m/s (not 1.065); 1 crank revolution in
    // 1024 ticks = 1 s → 60 rpm.
    let u = d
        .push(
            &encode_cycling_power_measurement(&fields((1, 2048), (1, 1024))),
            1.0,
        )
        .unwrap();
    assert!(
        close(u.speed_cadence.speed_mps.unwrap(), 2.13, 1e-12),
        "{u:?}"
    );
    assert!(
        close(u.speed_cadence.cadence_rpm.unwrap(), 60.0, 1e-12),
        "{u:?}"
    );
    // Wheel event-time wrap at 1/2048 s: 65000 → 65000 + 1024 (0.5 s) wraps to 488.
    let mut d = CyclingPowerDecoder::new(SpeedCadenceSettings::default()).unwrap();
    d.push(
        &encode_cycling_power_measurement(&CyclingPowerFields {
            wheel: Some((7, 65000)),
            ..Default::default()
        }),
        0.0,
    )
    .unwrap();
    let u = d
        .push(
            &encode_cycling_power_measurement(&CyclingPowerFields {
                wheel: Some((8, 488)),
                ..Default::default()
            }),
            0.5,
        )
        .unwrap();
    assert!(
        close(u.speed_cadence.speed_mps.unwrap(), 4.26, 1e-12),
        "{u:?}"
    );
}

// ---------- Environmental Sensing pressure ----------

#[test]
fn pressure_is_u32_tenths_of_pascal() {
    // 1 013 250 × 0.1 Pa = 101 325 Pa.
    assert_eq!(
        decode_pressure_pa(&[0x02, 0x76, 0x0f, 0x00]).unwrap(),
        101_325.0
    );
    assert_eq!(
        decode_pressure_pa(&[0x03, 0x76, 0x0f, 0x00]).unwrap(),
        101_325.1
    );
    assert_eq!(
        decode_pressure_pa(&encode_pressure_pa(95_000.4)).unwrap(),
        95_000.4
    );
    assert_parse_error(decode_pressure_pa(&[0x02, 0x76, 0x0f]), "Pressure", 0);
    assert_parse_error(
        decode_pressure_pa(&[0x02, 0x76, 0x0f, 0x00, 0x00]),
        "Pressure",
        4,
    );
}

// ---------- Thingy:52 ----------

#[test]
fn thingy_raw_scales_match_the_firmware_fixed_point_and_read_1_g_at_rest() {
    // A Thingy lying face-up: the firmware sends +1 g on an axis pointing down, so z = −1024.
    let bytes = encode_thingy_raw([0, 0, -1024], [32, -64, 16], [16, -32, 800]);
    assert_eq!(&bytes[4..6], &(-1024i16).to_le_bytes());
    let raw = decode_thingy_raw(&bytes).unwrap();
    assert_eq!(raw.accelerometer_g, [0.0, 0.0, -1.0]);
    assert_eq!(raw.gyroscope_dps, [1.0, -2.0, 0.5]);
    assert_eq!(raw.compass_ut, [1.0, -2.0, 50.0]);
    let specific_force = raw.to_specific_force_mps2(true);
    let magnitude = specific_force.iter().map(|a| a * a).sum::<f64>().sqrt();
    assert!(
        close(magnitude, STANDARD_GRAVITY_MPS2, 1e-12),
        "|a| = 1 g at rest"
    );
    assert_eq!(
        specific_force[2], STANDARD_GRAVITY_MPS2,
        "+g on the up axis as specific force"
    );
    assert_eq!(raw.to_specific_force_mps2(false)[2], -STANDARD_GRAVITY_MPS2);
    // Hand fixture: accel x = 0x0200 (0.5 g), everything else 0.
    let mut fixture = [0u8; 18];
    fixture[1] = 0x02;
    assert_eq!(
        decode_thingy_raw(&fixture).unwrap().accelerometer_g,
        [0.5, 0.0, 0.0]
    );
    assert_parse_error(decode_thingy_raw(&fixture[..17]), "Thingy Raw Data", 16);
    let mut long = fixture.to_vec();
    long.push(0);
    assert_parse_error(decode_thingy_raw(&long), "Thingy Raw Data", 18);
}

#[test]
fn thingy_configuration_encodes_the_motion_rate() {
    let config = ThingyMotionConfig::with_rate_hz(100);
    assert_eq!(
        config.encode().unwrap(),
        [0xe8, 0x03, 0xf4, 0x01, 0xf4, 0x01, 0x64, 0x00, 0x01]
    );
    assert_eq!(
        ThingyMotionConfig::decode(&config.encode().unwrap()).unwrap(),
        config
    );
    let config = ThingyMotionConfig {
        motion_processing_frequency_hz: 200,
        wake_on_motion: false,
        ..config
    };
    assert_eq!(config.encode().unwrap()[6..], [0xc8, 0x00, 0x00]);
    for hz in [0, 4, 201, 1000] {
        assert!(matches!(
            ThingyMotionConfig::with_rate_hz(hz).encode(),
            Err(Error::InvalidSetting {
                field: "motion_processing_frequency_hz",
                ..
            })
        ));
    }
    for ms in [0, 99, 5001] {
        assert!(ThingyMotionConfig {
            step_counter_interval_ms: ms,
            ..config
        }
        .encode()
        .is_err());
        assert!(ThingyMotionConfig {
            magnetometer_compensation_interval_ms: ms,
            ..config
        }
        .encode()
        .is_err());
    }
    assert!(ThingyMotionConfig {
        temperature_compensation_interval_ms: 5000,
        ..config
    }
    .encode()
    .is_ok());
    assert_parse_error(
        ThingyMotionConfig::decode(&[0; 8]),
        "Thingy Motion Configuration",
        8,
    );
}

#[test]
fn thingy_pressure_is_hpa_integer_plus_hundredths() {
    // 1013 hPa + 25/100 = 1013.25 hPa = 101 325 Pa.
    assert_eq!(
        decode_thingy_pressure_pa(&[0xf5, 0x03, 0x00, 0x00, 25]).unwrap(),
        101_325.0
    );
    assert_eq!(
        decode_thingy_pressure_pa(&encode_thingy_pressure(950, 7)).unwrap(),
        95_007.0
    );
    assert_parse_error(
        decode_thingy_pressure_pa(&[0xf5, 0x03, 0x00, 0x00, 100]),
        "Thingy Pressure",
        4,
    );
    assert_parse_error(
        decode_thingy_pressure_pa(&[0xf5, 0x03, 0x00, 0x00]),
        "Thingy Pressure",
        4,
    );
    assert_parse_error(
        decode_thingy_pressure_pa(&encode_thingy_pressure(-1, 0)),
        "Thingy Pressure",
        0,
    );
}

/// A steady wheel: one value per revolution, each the steady speed (to 1e-12); a rising rate
/// spaces the later revolutions of a notification closer, and the last ends at the event time.
#[test]
fn csc_steady_wheel_gives_a_value_per_revolution_and_a_rising_rate_closer_revolutions() {
    let mut d = decoder();
    d.push(&wheel(0, 0), 0.0).unwrap();
    for k in 1..=3u32 {
        let u = d
            .push(&wheel(3 * k, (1024 * k) as u16), f64::from(k))
            .unwrap();
        assert_eq!(u.speed_pulses.len(), 3);
        for p in &u.speed_pulses {
            assert!((p.value / (3.0 * 2.13) - 1.0).abs() < 1e-12, "{u:?}");
        }
    }
    // 4 revolutions in the next second: the rate rises from 3 to 4 rev/s between the midpoints.
    let u = d.push(&wheel(13, 4096), 4.0).unwrap();
    let times: Vec<f64> = u.speed_pulses.iter().map(|p| p.time_s).collect();
    let steps: Vec<f64> = times.windows(2).map(|w| w[1] - w[0]).collect();
    assert!(steps.windows(2).all(|w| w[1] < w[0]), "{times:?}");
    assert!(
        (times[3] - 4.0).abs() < 1e-9,
        "the last revolution ends at the event time"
    );
}
