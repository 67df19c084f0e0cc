//! Wheel and crank event times mapped onto the sample clock: the [`EventClock`] (rollovers,
//! repeats, ±100 ms jitter, dropped notifications, stops longer than a wrap) and the assembler
//! putting each revolution's speed on the row of its event time, from CSC and Cycling Power bytes.

use veloframe::live::csc::{encode_csc_measurement, CscMeasurement};
use veloframe::live::event_clock::EventClock;
use veloframe::live::veloframe_imu::{encode_frame, ImuFormat};
use veloframe::live::{LiveAssembler, LiveSettings, SourceKind};
use veloframe::Sample;

/// A deterministic uniform generator in [0, 1).
struct Lcg(u64);
impl Lcg {
    fn uniform(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

fn ticks(t_s: f64, per_s: f64) -> u16 {
    ((t_s * per_s).round() as i64).rem_euclid(65536) as u16
}

#[test]
fn event_times_are_mapped_through_rollovers_with_jitter_and_drops() {
    // A wheel turning every 0.4 s from t = 0; the sensor's clock starts 1000 s before the receive
    // clock's zero (so its 16-bit time wraps every 64 s, many times); notifications once a second
    // with 50 ms + up to 200 ms latency (±100 ms jitter); every 5th notification dropped.
    let mut clock = EventClock::new(1024.0, 200.0);
    let mut rng = Lcg(11);
    let mut worst_after_warmup: f64 = 0.0;
    for n in 1..400u32 {
        if n % 5 == 0 {
            continue;
        }
        let send_s = f64::from(n);
        let last_event_s = (send_s / 0.4).floor() * 0.4;
        let receive_s = send_s + 0.05 + 0.2 * rng.uniform();
        let mapped = clock.map(ticks(last_event_s + 1000.0, 1024.0), receive_s);
        assert!(mapped <= receive_s + 1e-9, "mapped after receipt at {n}");
        if n > 60 {
            // Against the true event time plus the smallest latency (50 ms).
            let error = mapped - (last_event_s + 0.05);
            worst_after_warmup = worst_after_warmup.max(error.abs());
        }
    }
    // Receive times would be off by 50–250 ms plus up to a revolution.
    assert!(
        worst_after_warmup < 0.04,
        "worst mapping error {worst_after_warmup} s"
    );
}

#[test]
fn repeats_map_to_the_same_time_and_a_long_stop_keeps_the_wrap_count() {
    let mut clock = EventClock::new(1024.0, 200.0);
    // Riding: events at 10.0 and 11.0 (sensor clock = receive clock − 0.1 s).
    assert_eq!(clock.map(ticks(9.9, 1024.0), 10.0), 10.0);
    let a = clock.map(ticks(10.9, 1024.0), 11.0);
    assert!((a - 11.0).abs() < 1e-3, "{a}");
    // Stopped: the same event time repeated for 150 s (more than two wraps).
    for k in 1..150 {
        let t = 11.0 + f64::from(k);
        let repeat = clock.map(ticks(10.9, 1024.0), t);
        assert!((repeat - a).abs() < 1e-9, "repeat at {t}: {repeat}");
    }
    // Rolling again: an event at 170.9 on the sensor clock (received at 171.05); the 16-bit delta
    // alone would say 160 s − 2 × 64 s = 32 s.
    let b = clock.map(ticks(170.9, 1024.0), 171.05);
    // (The offset may have grown by the 200 ppm drift allowance; a wrong wrap count is 64 s off.)
    assert!((b - 171.0).abs() < 0.04, "{b}");
}

#[test]
fn cycling_power_wheel_times_count_2048_per_second() {
    let mut clock = EventClock::new(2048.0, 200.0);
    let mut last = f64::NEG_INFINITY;
    for n in 0..100u32 {
        // Wraps every 32 s at 1/2048 s.
        let t = f64::from(n) * 0.5;
        let mapped = clock.map(ticks(t, 2048.0), t + 0.03);
        if n > 0 {
            assert!((mapped - (t + 0.03)).abs() < 1e-3, "{n}: {mapped}");
            assert!(mapped > last);
        }
        last = mapped;
    }
}

const FORMAT: ImuFormat = ImuFormat {
    sample_interval_us: 10_000,
    accelerometer_lsb_per_g: 16384.0,
    gyroscope_lsb_per_dps: 16.4,
};

/// Wheel revolution period, s (2.13 m → 4.53 m/s; not a fraction of the notification period, so
/// the time from the last revolution to a notification varies, as on a bike).
const REVOLUTION_S: f64 = 0.47;

/// 20 s of 100 Hz IMU rows (one sample per frame, received 5 ms late) and a wheel turning every
/// [`REVOLUTION_S`] from 0.2 s whose CSC notifications are sent once a second and received 80 ms
/// later.
fn ride_with_wheel(settings: LiveSettings, flush: bool) -> (Vec<Sample>, LiveAssembler) {
    let mut a = LiveAssembler::new(settings).unwrap();
    a.push(SourceKind::VeloframeImuFormat, &FORMAT.encode(), 0.0)
        .unwrap();
    let mut rows = Vec::new();
    for i in 0..2000u32 {
        let t = f64::from(i) * 0.01;
        if i % 100 == 8 && i > 100 {
            // Sent at the whole second, received now (80 ms later).
            let revolutions = ((t - 0.08 - 0.2) / REVOLUTION_S).floor() as u32 + 1;
            let last_event_s = 0.2 + f64::from(revolutions - 1) * REVOLUTION_S;
            let bytes = encode_csc_measurement(&CscMeasurement {
                wheel: Some((revolutions, ticks(last_event_s, 1024.0))),
                crank: None,
            });
            a.push(SourceKind::CyclingSpeedCadence, &bytes, t).unwrap();
        }
        let frame = encode_frame(i as u16, i * 10_000, &[[0, 0, 16384, 0, 0, 0]]).unwrap();
        a.push(SourceKind::VeloframeImu, &frame, t + 0.005).unwrap();
        rows.extend(a.drain());
    }
    if flush {
        a.flush();
        rows.extend(a.drain());
    }
    (rows, a)
}

#[test]
fn each_revolution_lands_on_the_row_of_its_event_time() {
    let (rows, a) = ride_with_wheel(LiveSettings::default(), true);
    assert_eq!(rows.len(), 2000);
    let speeds: Vec<(f64, f64)> = rows
        .iter()
        .filter_map(|r| r.speed_mps.map(|v| (r.time_s, v)))
        .collect();
    // After the first notification (no rate yet), one value per revolution, and once the clock
    // mapping has seen a notification soon after a revolution (10 s), each at its revolution's
    // time on the rows' clock plus the 80 ms latency, not at a receive time.
    assert!(speeds.len() >= 30, "{} speeds", speeds.len());
    for (k, (t, v)) in speeds.iter().enumerate() {
        assert!((v - 2.13 / REVOLUTION_S).abs() < 0.05, "speed {k}: {v}");
        if *t > 10.0 {
            let phase = (t - 0.2 - 0.08).rem_euclid(REVOLUTION_S);
            assert!(
                !(0.06..=REVOLUTION_S - 0.01).contains(&phase),
                "speed {k} at {t}: {phase} s after a revolution"
            );
        }
    }
    let status = a.status();
    assert_eq!(status.samples_held, 0);
    assert_eq!(status.late_values, 0);
}

#[test]
fn rows_are_held_until_flush_and_receive_timing_is_the_old_behaviour() {
    let (rows, a) = ride_with_wheel(LiveSettings::default(), false);
    let held = a.status().samples_held;
    assert_eq!(rows.len() + held, 2000);
    // Held: the last 4 s of rows before the last notification (the default hold).
    assert!((300..=401).contains(&held), "{held} rows held");
    // With no hold, each speed goes on the first row after its notification arrived.
    let (rows, _) = ride_with_wheel(
        LiveSettings {
            event_time_hold_s: 0.0,
            ..LiveSettings::default()
        },
        false,
    );
    assert_eq!(rows.len(), 2000);
    let times: Vec<f64> = rows
        .iter()
        .filter(|r| r.speed_mps.is_some())
        .map(|r| r.time_s)
        .collect();
    assert!(times.len() >= 15);
    for t in times {
        let phase = (t - 0.085).rem_euclid(1.0);
        assert!(phase < 0.011, "receive-timed speed at {t}");
    }
}

#[test]
fn a_bad_hold_setting_is_refused() {
    for hold in [-1.0, f64::NAN, 100.0] {
        let err = LiveAssembler::new(LiveSettings {
            event_time_hold_s: hold,
            ..LiveSettings::default()
        })
        .unwrap_err()
        .to_string();
        assert!(err.contains("event_time_hold_s"), "{err}");
    }
}
