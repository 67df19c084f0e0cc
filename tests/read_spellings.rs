//! Column spellings and quoting the readers must get right: `gx_rad_s` / `gyro_x_rad_s`, a time
//! column `timestamp_s` whose unit is its suffix, and quoted cells holding a comma.

use veloframe::read::read_ride;

fn codes(ride: &veloframe::Ride) -> Vec<&str> {
    ride.warnings.iter().map(|w| w.code.as_str()).collect()
}

#[test]
fn rad_s_suffixes_and_a_timestamp_s_column_take_their_units_from_the_names() {
    for header in [
        "timestamp_s,ax_g,ay_g,az_g,gx_rad_s,gy_rad_s,gz_rad_s",
        "timestamp_s,acc_x_g,acc_y_g,acc_z_g,gyro_x_rad_s,gyro_y_rad_s,gyro_z_rad_s",
    ] {
        let mut text = format!("{header}\n");
        for k in 0..200 {
            // 0.5 rad/s about x: 28.6 °/s; in s, so 100 Hz.
            text.push_str(&format!("{},0,0,1,0.5,0,0\n", f64::from(k) * 0.01));
        }
        let ride = read_ride(text.as_bytes(), "ride.csv").unwrap();
        assert_eq!(ride.samples.len(), 200, "{header}");
        assert_eq!(ride.samples[1].time_s, 0.01, "{header}");
        let rate = ride.samples[0].gyroscope_dps[0];
        assert!(
            (rate - 0.5f64.to_degrees()).abs() < 1e-9,
            "{header}: {rate}"
        );
        let found = codes(&ride);
        assert!(
            !found.contains(&"time_unit_inferred"),
            "{header}: {found:?}"
        );
        assert!(
            !found.contains(&"gyroscope_unit_inferred"),
            "{header}: {found:?}"
        );
        assert!(!found.contains(&"ignored_columns"), "{header}: {found:?}");
    }
}

#[test]
fn a_quoted_cell_with_a_comma_is_one_cell() {
    // The canonical CSV with a quoted note before the numbers: the note must not shift them.
    let mut canonical = String::from(
        "time_s,note,acc_x_mps2,acc_y_mps2,acc_z_mps2,gyro_x_dps,gyro_y_dps,gyro_z_dps,speed_mps\n",
    );
    for k in 0..100 {
        let note = if k % 2 == 0 {
            "\"left, then right\""
        } else {
            "plain"
        };
        canonical.push_str(&format!(
            "{},{note},1,2,9.81,4,5,6,7\n",
            f64::from(k) * 0.01
        ));
    }
    let ride = read_ride(canonical.as_bytes(), "ride.csv").unwrap();
    assert_eq!(ride.format, "canonical_csv");
    assert_eq!(ride.samples.len(), 100, "{:?}", ride.warnings);
    assert!(ride.warnings.is_empty(), "{:?}", ride.warnings);
    assert_eq!(ride.samples[0].accelerometer_mps2, [1.0, 2.0, 9.81]);
    assert_eq!(ride.samples[0].speed_mps, Some(7.0));

    // Another dialect, comma-separated, with quoted decimal-comma numbers: "1,2" is 1.2.
    let mut dialect = String::from("time,ax,ay,az,gx,gy,gz,note\n");
    for k in 0..100 {
        dialect.push_str(&format!(
            "{},\"1,2\",0,\"9,81\",0,0,0,\"a, b\"\n",
            f64::from(k) * 0.01
        ));
    }
    let ride = read_ride(dialect.as_bytes(), "phone.csv").unwrap();
    assert_eq!(ride.samples.len(), 100, "{:?}", ride.warnings);
    assert!(!codes(&ride).contains(&"bad_number"), "{:?}", ride.warnings);
    let a = ride.samples[0].accelerometer_mps2;
    assert!(
        (a[0] - 1.2).abs() < 1e-12 && (a[2] - 9.81).abs() < 1e-12,
        "{a:?}"
    );
}
