//! Each supported format read back against the generator's ground truth (tests/read_support).
#![allow(clippy::needless_range_loop)]

mod read_support;

use read_support::*;
use veloframe::read::{
    read_ride, read_ride_files, write_canonical_csv, CanonicalCsvReader, SpeedSource,
};
use veloframe::{Sample, Warning};

fn codes(warnings: &[Warning]) -> Vec<&str> {
    warnings.iter().map(|w| w.code.as_str()).collect()
}

fn assert_close(got: f64, want: f64, tolerance: f64, what: &str) {
    assert!(
        (got - want).abs() <= tolerance,
        "{what}: got {got}, want {want} (±{tolerance})"
    );
}

fn assert_imu_close(got: &Sample, want: &Sample, acc_tol: f64, gyro_tol: f64) {
    for i in 0..3 {
        assert_close(
            got.accelerometer_mps2[i],
            want.accelerometer_mps2[i],
            acc_tol,
            &format!("acc[{i}] at {}", want.time_s),
        );
        assert_close(
            got.gyroscope_dps[i],
            want.gyroscope_dps[i],
            gyro_tol,
            &format!("gyro[{i}] at {}", want.time_s),
        );
    }
}

#[test]
fn canonical_fixture_reads_back_bit_identical() {
    let ride = read_ride(&fixture("canonical.csv"), "canonical.csv").unwrap();
    assert_eq!(ride.format, "canonical_csv");
    assert_eq!(ride.samples, truth());
    assert!(ride.warnings.is_empty(), "{:?}", ride.warnings);
    assert!(ride.channels.has_speed && ride.channels.has_cadence && ride.channels.has_pressure);
    assert_eq!(ride.channels.speed_source, SpeedSource::Wheel);
    assert_eq!(
        ride.samples
            .iter()
            .filter(|s| s.speed_mps.is_some())
            .count(),
        10
    );
    assert_eq!(
        ride.samples
            .iter()
            .filter(|s| s.pressure_pa.is_some())
            .count(),
        250
    );
}

#[test]
fn canonical_round_trip_keeps_awkward_floats_exactly() {
    let samples = vec![
        Sample {
            time_s: 0.1 + 0.2,
            accelerometer_mps2: [1e-300, -0.0, 1999.9999999999998],
            gyroscope_dps: [5e-324, -9999.999999999998, 1.0 / 3.0],
            speed_mps: Some(0.0),
            cadence_rpm: None,
            pressure_pa: Some(101325.000000001),
        },
        Sample {
            time_s: 1e9 + 0.5,
            accelerometer_mps2: [f64::MIN_POSITIVE, 2.5, -9.80665],
            gyroscope_dps: [0.0; 3],
            speed_mps: None,
            cadence_rpm: Some(90.25),
            pressure_pa: None,
        },
    ];
    let mut out = Vec::new();
    write_canonical_csv(&samples, &mut out).unwrap();
    let mut reader = CanonicalCsvReader::new(out.as_slice(), "mem").unwrap();
    let back: Vec<Sample> = reader.by_ref().map(Result::unwrap).collect();
    for (a, b) in back.iter().zip(&samples) {
        assert_eq!(a.time_s.to_bits(), b.time_s.to_bits());
        for i in 0..3 {
            assert_eq!(
                a.accelerometer_mps2[i].to_bits(),
                b.accelerometer_mps2[i].to_bits()
            );
            assert_eq!(a.gyroscope_dps[i].to_bits(), b.gyroscope_dps[i].to_bits());
        }
        assert_eq!(
            (a.speed_mps, a.cadence_rpm, a.pressure_pa),
            (b.speed_mps, b.cadence_rpm, b.pressure_pa)
        );
    }
    assert_eq!(back.len(), 2);
    let warnings = reader.finish();
    assert!(warnings.is_empty(), "{warnings:?}");
}

#[test]
fn canonical_columns_in_any_order_with_extras_and_empty_optionals() {
    let csv = "# comment\r\nnote,gyro_z_dps,acc_z_mps2,time_s,cadence_rpm,acc_x_mps2,gyro_x_dps,acc_y_mps2,gyro_y_dps\r\n\
               a,3,9.81,0.5,,1,1.5,2,2.5\r\nb,3,9.81,0.51,88,1,1.5,2,2.5\r\n";
    let ride = read_ride(csv.as_bytes(), "ordered.csv").unwrap();
    assert_eq!(ride.format, "canonical_csv");
    assert_eq!(
        ride.samples[0],
        Sample::imu(0.5, [1.0, 2.0, 9.81], [1.5, 2.5, 3.0])
    );
    assert_eq!(ride.samples[1].cadence_rpm, Some(88.0));
    assert!(!ride.channels.has_speed && ride.channels.has_cadence);
    assert_eq!(ride.channels.speed_source, SpeedSource::None);
}

#[test]
fn writer_rejects_non_finite_values() {
    let s = [Sample::imu(0.0, [f64::NAN, 0.0, 0.0], [0.0; 3])];
    let e = write_canonical_csv(&s, Vec::new()).unwrap_err().to_string();
    assert!(e.contains("sample 0 has acc_x_mps2 = NaN"), "{e}");
}

#[test]
fn semicolon_decimal_comma_g_dps_ms_kmh_hpa_are_converted() {
    let ride = read_ride(&fixture("semicolon_g_dps_ms.csv"), "semicolon_g_dps_ms.csv").unwrap();
    assert_eq!(ride.format, "csv");
    let truth = truth();
    assert_eq!(ride.samples.len(), 300);
    for (got, want) in ride.samples.iter().zip(&truth) {
        assert_close(got.time_s, want.time_s, 1e-12, "time");
        assert_imu_close(got, want, 1e-12, 1e-12);
        assert_eq!(got.speed_mps.is_some(), want.speed_mps.is_some());
        if let (Some(a), Some(b)) = (got.speed_mps, want.speed_mps) {
            assert_close(a, b, 1e-12, "speed");
        }
        if let (Some(a), Some(b)) = (got.pressure_pa, want.pressure_pa) {
            assert_close(a, b, 1e-8, "pressure");
        }
        assert_eq!(got.cadence_rpm, None);
    }
    // Only the unused temperature column is mentioned: every unit was stated.
    assert_eq!(codes(&ride.warnings), ["ignored_columns"]);
    assert!(ride.warnings[0].message.contains("temperature (C)"));
}

#[test]
fn unitless_epoch_nanoseconds_g_and_rad_s_are_inferred_and_said() {
    let ride = read_ride(&fixture("unitless_epoch_ns.csv"), "unitless_epoch_ns.csv").unwrap();
    assert_eq!(ride.format, "csv");
    let c = codes(&ride.warnings);
    for expected in [
        "time_unit_inferred",
        "gyroscope_unit_inferred",
        "epoch_time",
        "accelerometer_unit_inferred",
    ] {
        assert!(c.contains(&expected), "{c:?}");
    }
    let find = |code: &str| {
        ride.warnings
            .iter()
            .find(|w| w.code == code)
            .unwrap()
            .message
            .clone()
    };
    assert!(find("time_unit_inferred").contains("nanoseconds"));
    assert!(find("gyroscope_unit_inferred").contains("rad/s"));
    assert!(find("accelerometer_unit_inferred").contains("unit is g"));
    let truth = truth();
    assert_eq!(ride.samples.len(), 300);
    for (got, want) in ride.samples.iter().zip(&truth) {
        // ns epoch times in f64 are good to ≈ 0.25 µs.
        assert_close(got.time_s, want.time_s, 1e-6, "time");
        assert_imu_close(got, want, 1e-12, 1e-12);
    }
}

#[test]
fn phyphox_zip_merges_gyroscope_pressure_and_gps_speed_onto_the_accelerometer() {
    let ride = read_ride(&fixture("phyphox.zip"), "phyphox.zip").unwrap();
    assert_eq!(ride.format, "phyphox");
    let truth = truth();
    // The gyroscope starts 3 ms after the accelerometer: the first sample has no gyroscope.
    assert_eq!(ride.samples.len(), truth.len() - 1);
    let c = codes(&ride.warnings);
    for expected in [
        "gyroscope_interpolated",
        "outside_overlap",
        "gps_speed",
        "file_skipped",
    ] {
        assert!(c.contains(&expected), "{c:?}");
    }
    let outside = ride
        .warnings
        .iter()
        .find(|w| w.code == "outside_overlap")
        .unwrap();
    assert_eq!(outside.count, 1);
    assert_eq!(ride.channels.speed_source, SpeedSource::Gps);
    assert!(ride.channels.has_pressure && !ride.channels.has_cadence);
    for (got, want) in ride.samples.iter().zip(&truth[1..]) {
        assert_close(got.time_s, want.time_s, 1e-12, "time");
        let (_, smooth_gyro) = imu_at(want.time_s);
        for i in 0..3 {
            assert_close(
                got.accelerometer_mps2[i],
                want.accelerometer_mps2[i],
                1e-8,
                "acc",
            );
            // Interpolated between the gyroscope's own samples of the smooth motion.
            assert_close(got.gyroscope_dps[i], smooth_gyro[i], 2e-3, "gyro");
        }
    }
    // GPS speed at t + 2 ms lands on the next IMU sample, t + 10 ms.
    let with_speed: Vec<&Sample> = ride
        .samples
        .iter()
        .filter(|s| s.speed_mps.is_some())
        .collect();
    assert_eq!(with_speed.len(), 10);
    assert_close(with_speed[1].time_s, 1.01, 1e-12, "speed event time");
    assert_close(
        with_speed[1].speed_mps.unwrap(),
        round(speed_mps(1.0), 6),
        1e-8,
        "speed",
    );
    let pressure: Vec<&Sample> = ride
        .samples
        .iter()
        .filter(|s| s.pressure_pa.is_some())
        .collect();
    assert_eq!(pressure.len(), 250);
    assert_close(
        pressure[0].pressure_pa.unwrap(),
        round(pressure_pa(0.0), 2),
        1e-6,
        "pressure",
    );
}

#[test]
fn phyphox_files_given_as_a_list_read_like_the_zip() {
    let names = [
        "Accelerometer.csv",
        "Gyroscope.csv",
        "Pressure.csv",
        "Location.csv",
    ];
    let data: Vec<Vec<u8>> = names
        .iter()
        .map(|n| fixture(&format!("phyphox/{n}")))
        .collect();
    let files: Vec<(&str, &[u8])> = names
        .iter()
        .copied()
        .zip(data.iter().map(Vec::as_slice))
        .collect();
    let ride = read_ride_files(&files).unwrap();
    assert_eq!(ride.format, "phyphox");
    assert_eq!(ride.samples.len(), 199);
    assert_eq!(ride.source_name, "Accelerometer.csv");
    let zipped = read_ride(&fixture("phyphox.zip"), "phyphox.zip").unwrap();
    assert_eq!(ride.samples[..], zipped.samples[..199]);
}

#[test]
fn sensor_logger_zip_adds_gravity_to_the_gravity_free_accelerometer() {
    let ride = read_ride(&fixture("sensor_logger.zip"), "sensor_logger.zip").unwrap();
    assert_eq!(ride.format, "sensor_logger");
    let truth = truth();
    assert_eq!(ride.samples.len(), truth.len());
    let c = codes(&ride.warnings);
    for expected in ["acceleration_summed", "gps_speed", "file_skipped"] {
        assert!(c.contains(&expected), "{c:?}");
    }
    // seconds_elapsed is used, so no epoch conversion; the gravity-free data is recognised as such.
    assert!(!c.contains(&"epoch_time"), "{c:?}");
    // Sensor Logger's documented units need no guessing.
    for guessed in [
        "gyroscope_unit_inferred",
        "pressure_unit_inferred",
        "speed_unit_inferred",
    ] {
        assert!(!c.contains(&guessed), "{c:?}");
    }
    assert!(ride
        .warnings
        .iter()
        .any(|w| w.code == "accelerometer_unit_inferred" && w.message.contains("no gravity")));
    for (got, want) in ride.samples.iter().zip(&truth) {
        assert_eq!(got.time_s, want.time_s);
        assert_imu_close(got, want, 1e-12, 1e-12);
        assert_eq!(got.speed_mps, want.speed_mps);
        if let (Some(a), Some(b)) = (got.pressure_pa, want.pressure_pa) {
            assert_close(a, b, 1e-8, "pressure");
        }
    }
    assert_eq!(ride.channels.speed_source, SpeedSource::Gps);
}

#[test]
fn sensor_logger_accelerometer_without_gravity_alone_is_refused_clearly() {
    let acc = fixture("sensor_logger/Accelerometer.csv");
    let gyro = fixture("sensor_logger/Gyroscope.csv");
    let e = read_ride_files(&[("Accelerometer.csv", &acc), ("Gyroscope.csv", &gyro)])
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("no gravity") && e.contains("TotalAcceleration.csv"),
        "{e}"
    );
    let e = read_ride(&acc, "Accelerometer.csv")
        .unwrap_err()
        .to_string();
    assert!(e.contains("no gravity"), "{e}");
}

#[test]
fn sensor_logger_files_with_total_acceleration_in_g_are_preferred() {
    // iOS-style: TotalAcceleration.csv in g without a stated unit, beside a gravity-free file.
    let truth = &truth()[..100];
    let mut total = String::from("time,seconds_elapsed,z,y,x\n");
    for s in truth {
        let a = s.accelerometer_mps2.map(|c| c / G);
        total.push_str(&format!(
            "{},{},{},{},{}\n",
            1_765_584_000_000_000_000u64 + (s.time_s * 1e9) as u64,
            s.time_s,
            a[2],
            a[1],
            a[0]
        ));
    }
    let files = sensor_logger_files(truth);
    let mut list: Vec<(&str, &[u8])> = files
        .iter()
        .map(|(n, d)| (n.as_str(), d.as_slice()))
        .collect();
    list.push(("TotalAcceleration.csv", total.as_bytes()));
    let ride = read_ride_files(&list).unwrap();
    assert!(!codes(&ride.warnings).contains(&"acceleration_summed"));
    assert!(ride
        .warnings
        .iter()
        .any(|w| w.code == "accelerometer_unit_inferred" && w.message.contains("unit is g")));
    for (got, want) in ride.samples.iter().zip(truth) {
        assert_imu_close(got, want, 1e-12, 1e-12);
    }
}

#[test]
fn fit_with_calibrated_imu_values_and_wheel_speed() {
    let ride = read_ride(&fixture("bike_computer.fit"), "bike_computer.fit").unwrap();
    assert_eq!(ride.format, "fit");
    let truth = truth();
    assert_eq!(ride.samples.len(), truth.len());
    assert_eq!(ride.channels.speed_source, SpeedSource::Wheel);
    assert!(ride.channels.has_speed && ride.channels.has_cadence && ride.channels.has_pressure);
    let c = codes(&ride.warnings);
    assert!(
        c.contains(&"pressure_from_altitude") && c.contains(&"epoch_time"),
        "{c:?}"
    );
    assert!(!c.contains(&"fit_crc_mismatch"));
    for (got, want) in ride.samples.iter().zip(&truth) {
        assert_close(got.time_s, want.time_s, 1e-9, "time");
        // float32 in the file.
        assert_imu_close(got, want, 1e-5, 1e-5);
        if let Some(v) = want.speed_mps {
            assert_close(got.speed_mps.unwrap(), v, 0.0005, "speed (mm/s resolution)");
            assert_eq!(got.cadence_rpm, Some(want.cadence_rpm.unwrap().round()));
            // altitude in 0.2 m steps ≈ 2.4 Pa.
            assert_close(
                got.pressure_pa.unwrap(),
                want.pressure_pa.unwrap(),
                1.5,
                "pressure",
            );
        }
    }
}

#[test]
fn fit_with_raw_counts_applies_the_three_axis_calibration() {
    let ride = read_ride(&fixture("bike_computer_raw.fit"), "bike_computer_raw.fit").unwrap();
    let truth = truth();
    assert_eq!(ride.samples.len(), 300);
    for (got, want) in ride.samples.iter().zip(&truth) {
        // 1/2048 g and 1/16 °/s per count, rounded.
        assert_imu_close(got, want, 0.5 * G / 2048.0 + 1e-9, 0.5 / 16.0 + 1e-9);
    }
}

#[test]
fn fit_with_a_broken_checksum_is_read_with_a_warning() {
    let mut bytes = fixture("bike_computer_raw.fit");
    let n = bytes.len();
    bytes[n - 1] ^= 0xFF;
    let ride = read_ride(&bytes, "bad_crc.fit").unwrap();
    assert!(codes(&ride.warnings).contains(&"fit_crc_mismatch"));
}

#[test]
fn fit_without_imu_messages_is_refused_with_the_reason() {
    let mut w = FitWriter::new();
    w.message(0, 20, &[u32f(253, FIT_START), u16f(6, 5000)]);
    let e = read_ride(&w.finish(), "edge.fit").unwrap_err().to_string();
    assert!(
        e.contains("no accelerometer_data (165) and gyroscope_data (164) messages"),
        "{e}"
    );
}

#[test]
fn sensor_logger_ios_metadata_warns_about_the_sign_convention() {
    let mut files = sensor_logger_files(&truth()[..50]);
    files.push((
        "Metadata.csv".into(),
        b"version,device name,recording time,platform\n1.40,iPhone 15,2025-12-13_00-00-00,ios\n"
            .to_vec(),
    ));
    let list: Vec<(&str, &[u8])> = files
        .iter()
        .map(|(n, d)| (n.as_str(), d.as_slice()))
        .collect();
    let ride = read_ride_files(&list).unwrap();
    assert!(
        codes(&ride.warnings).contains(&"sensor_logger_ios_frame"),
        "{:?}",
        codes(&ride.warnings)
    );
    let android = read_ride(&fixture("sensor_logger.zip"), "sl.zip").unwrap();
    assert!(!codes(&android.warnings).contains(&"sensor_logger_ios_frame"));
}

#[test]
fn phyphox_semicolon_decimal_comma_export_reads_like_the_comma_one() {
    let comma = phyphox_files(&truth()[..100]);
    let semicolon: Vec<(String, Vec<u8>)> = comma
        .iter()
        .map(|(n, d)| {
            let text = String::from_utf8(d.clone())
                .unwrap()
                .replace(',', ";")
                .replace('.', ",");
            (n.clone(), text.into_bytes())
        })
        .collect();
    let list = |files: &[(String, Vec<u8>)]| read_ride(&zip_of(files), "export.zip").unwrap();
    let (a, b) = (list(&comma), list(&semicolon));
    assert_eq!(b.format, "phyphox");
    assert_eq!(a.samples, b.samples);
    assert_eq!(a.samples.len(), 99);
}

#[test]
fn a_tab_separated_canonical_file_reads_exactly_through_the_dialect_path() {
    let truth = truth();
    let tabs = String::from_utf8(canonical_csv(&truth[..200]))
        .unwrap()
        .replace(',', "\t");
    let ride = read_ride(tabs.as_bytes(), "tabs.tsv").unwrap();
    assert_eq!(ride.format, "csv");
    assert_eq!(ride.samples, truth[..200]);
    assert!(ride.warnings.is_empty(), "{:?}", ride.warnings);
    assert_eq!(ride.channels.speed_source, SpeedSource::Wheel);
}
