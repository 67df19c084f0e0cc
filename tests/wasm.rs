//! The JS boundary, run in Node by `wasm-bindgen-test-runner` (see `scripts/test.sh`).
//! Native tests cover the numbers; these cover what crosses into JavaScript.
#![cfg(target_arch = "wasm32")]

use js_sys::{Array, Float64Array, Object, Reflect, Uint8Array, JSON};
use veloframe::wasm::{self, Session};
use wasm_bindgen::{JsCast, JsValue};
use wasm_bindgen_test::*;

fn bytes(text: &str) -> Uint8Array {
    Uint8Array::from(text.as_bytes())
}

fn is_js_error(e: wasm_bindgen::JsError) -> (bool, String) {
    let v = JsValue::from(e);
    let message = v
        .dyn_ref::<js_sys::Error>()
        .map(|e| String::from(e.message()))
        .unwrap_or_default();
    (v.is_instance_of::<js_sys::Error>(), message)
}

/// One channel of a ride object's `columns` (`readRideBytes`, `simulateRide`).
fn column(ride: &JsValue, name: &str) -> Vec<f64> {
    let columns = Reflect::get(ride, &"columns".into()).unwrap();
    Float64Array::from(Reflect::get(&columns, &name.into()).unwrap()).to_vec()
}

const GOOD_CSV: &str = "time_s,acc_x_mps2,acc_y_mps2,acc_z_mps2,gyro_x_dps,gyro_y_dps,gyro_z_dps\n\
0.00,0.1,0.2,9.8,0.0,0.0,0.0\n\
0.01,0.1,0.2,9.8,0.0,0.0,0.0\n\
0.02,0.1,0.2,9.8,0.0,0.0,0.0\n";

#[wasm_bindgen_test]
fn a_malformed_file_is_a_js_error_and_the_module_still_works() {
    let err = Session::read(
        vec!["broken.csv".into()],
        vec![bytes("time_s,acc_x\nx,\u{0}\n")],
    )
    .err()
    .expect("a malformed file must not read");
    let (is_error, message) = is_js_error(err);
    assert!(is_error);
    assert!(message.contains("broken.csv"), "{message}");
    let err = Session::read(vec![], vec![bytes(GOOD_CSV)]).err().unwrap();
    assert!(is_js_error(err).0);
    let err = Session::simulate("no_such_scenario", 1, 60.0)
        .err()
        .unwrap();
    assert!(is_js_error(err).1.contains("unknown scenario"));
    // Afterwards the module still reads a good file.
    let s = Session::read(vec!["good.csv".into()], vec![bytes(GOOD_CSV)]).unwrap();
    assert_eq!(s.sample_count(), 3);
    assert!(s
        .decimated_dense(vec!["nope".into()], 0.0, 0.02, 10)
        .is_err());
    assert!(
        s.decimated_dense(vec!["bf_acc_x_mps2".into()], 0.0, 0.02, 10)
            .is_err(),
        "no bike frame before estimation"
    );
    let ride = wasm::read_ride_bytes(vec!["good.csv".into()], vec![bytes(GOOD_CSV)]).unwrap();
    assert_eq!(column(&ride, "time_s"), vec![0.0, 0.01, 0.02]);
    assert_eq!(column(&ride, "acc_z_mps2"), vec![9.8; 3]);
    let columns = Reflect::get(&ride, &"columns".into()).unwrap();
    assert!(!Reflect::has(&columns, &"speed_mps".into()).unwrap());
}

#[wasm_bindgen_test]
fn decimated_columns_are_float64_arrays_of_one_length() {
    let mut s = Session::simulate(wasm::scenario_names()[0].as_str(), 3, 120.0).unwrap();
    let n = s.sample_count();
    assert!(n > 1000, "{n}");
    let [t0, t1] = <[f64; 2]>::try_from(s.time_range()).unwrap();
    let cols: Array = s
        .decimated_dense(vec!["acc_x_mps2".into(), "gyro_z_dps".into()], t0, t1, 100)
        .unwrap();
    assert_eq!(cols.length(), 3);
    let time: Float64Array = cols.get(0).dyn_into().unwrap();
    let acc: Float64Array = cols.get(1).dyn_into().unwrap();
    assert_eq!(time.length(), acc.length());
    assert!(
        time.length() <= 2 * 101 + 2 && time.length() >= 100,
        "{}",
        time.length()
    );
    assert_eq!(time.get_index(0), t0);
    // The decimated maximum is the column's maximum.
    let ride = wasm::simulate_ride(wasm::scenario_names()[0].as_str(), 3, 120.0).unwrap();
    let full = column(&ride, "acc_x_mps2");
    assert_eq!(full.len(), n, "the same simulation as the session's");
    let max_full = full.iter().cloned().fold(f64::MIN, f64::max);
    let max_dec = acc.to_vec().into_iter().fold(f64::MIN, f64::max);
    assert_eq!(max_full, max_dec);
    assert!(s.decimated_dense(vec!["nope".into()], t0, t1, 10).is_err());
    assert!(s
        .decimated_dense(vec!["acc_x_mps2".into()], t1, t0, 10)
        .is_err());
    // Estimation in chunks reaches every sample.
    s.start(JsValue::UNDEFINED).unwrap();
    let mut done = 0;
    while done < n {
        done = s.feed(10_000).unwrap();
    }
    assert_eq!(done, n);
    s.finish();
    let estimate = s.estimate().unwrap();
    assert!(js_sys::Reflect::has(&estimate, &"status".into()).unwrap());
    let comparison = s.truth_comparison().unwrap();
    assert!(js_sys::Reflect::has(&comparison, &"truth_rotation_sf_to_bf".into()).unwrap());
    let spectrum = s.spectrum(t0 + 10.0, 6.0).unwrap();
    let f: Float64Array = js_sys::Reflect::get(&spectrum, &"frequency_hz".into())
        .unwrap()
        .dyn_into()
        .unwrap();
    assert_eq!(f.length(), 251);
    assert!(s.spectrum(t1 + 100.0, 6.0).is_err());
}

#[wasm_bindgen_test]
fn settings_round_trip_through_js_objects() {
    let defaults = wasm::default_settings().unwrap();
    let checked = wasm::check_settings(defaults.clone()).unwrap();
    assert_eq!(
        String::from(JSON::stringify(&defaults).unwrap()),
        String::from(JSON::stringify(&checked).unwrap())
    );
    // Missing fields take their defaults; a wrongly typed field is an Error value.
    let empty = wasm::check_settings(js_sys::Object::new().into());
    if let Ok(filled) = empty {
        assert_eq!(
            String::from(JSON::stringify(&filled).unwrap()),
            String::from(JSON::stringify(&defaults).unwrap())
        );
    }
    let bad = JsValue::from_str("not an object");
    assert!(is_js_error(wasm::check_settings(bad).err().unwrap()).0);
    // A misspelt field is an error that names it, not a setting silently left at its default.
    let misspelt = JSON::parse(r#"{"min_braking_mps2": 1}"#).unwrap();
    let (is_error, message) = is_js_error(wasm::check_settings(misspelt).err().unwrap());
    assert!(
        is_error && message.contains("min_braking_mps2"),
        "{message}"
    );
}

#[wasm_bindgen_test]
fn exports_are_versioned_json_and_one_csv_row_per_sample() {
    let mut s = Session::simulate("commute_hills", 11, 600.0).unwrap();
    // Before any estimation there is nothing to export: an Error value that says so.
    let (is_error, message) = is_js_error(s.calibration_json().err().unwrap());
    assert!(is_error && message.contains("start"), "{message}");
    s.start(JsValue::UNDEFINED).unwrap();
    s.feed(1000).unwrap();
    let (_, message) = is_js_error(s.calibration_json().err().unwrap());
    assert!(message.contains("not calibrated yet"), "{message}");
    s.feed(usize::MAX).unwrap();
    s.finish();
    let json: serde_json::Value = serde_json::from_str(&s.calibration_json().unwrap()).unwrap();
    assert_eq!(json["schema"], "veloframe.calibration/1");
    assert_eq!(json["rotation_sf_to_bf"].as_array().unwrap().len(), 3);
    let csv = s.bike_frame_csv().unwrap();
    assert_eq!(csv.lines().count(), s.sample_count() + 1);
    let ride = wasm::simulate_ride("commute_hills", 11, 600.0).unwrap();
    let columns = Reflect::get(&ride, &"columns".into()).unwrap();
    let calibration = JsValue::from_str(&s.calibration_json().unwrap());
    let bike = wasm::apply_calibration(calibration, columns).unwrap();
    let z = Float64Array::from(Reflect::get(&bike, &"acc_z_mps2".into()).unwrap()).to_vec();
    assert_eq!(z.len(), s.sample_count());
    // At rest-ish on average the bike-frame z axis carries gravity.
    let mean_z = z.iter().sum::<f64>() / z.len() as f64;
    assert!((mean_z - 9.8).abs() < 0.3, "{mean_z}");
    let raw = s.ride_csv().unwrap();
    let back = Session::read(vec!["ride.csv".into()], vec![bytes(&raw)]).unwrap();
    assert_eq!(back.sample_count(), s.sample_count());
}

/// `info()` and the estimate of a session, as JSON text.
fn read_and_estimated(mut s: Session) -> (String, String) {
    s.start(JsValue::UNDEFINED).unwrap();
    s.feed(usize::MAX).unwrap();
    let text = |v: JsValue| String::from(JSON::stringify(&v).unwrap());
    (text(s.info().unwrap()), text(s.estimate().unwrap()))
}

#[wasm_bindgen_test]
fn a_file_read_in_pieces_is_the_session_of_the_whole_file() {
    let raw = Session::simulate("stop_and_go", 4, 300.0)
        .unwrap()
        .ride_csv()
        .unwrap();
    let mut lines: Vec<String> = raw.lines().map(str::to_string).collect();
    let (time, rest) = lines[10].split_once(',').unwrap();
    lines[10] = format!("{time},x{}", &rest[rest.find(',').unwrap()..]);
    let text = format!("# pieces\n{}\n", lines.join("\n"));
    let whole = Session::read(vec!["ride.csv".into()], vec![bytes(&text)]).unwrap();
    let expected = read_and_estimated(whole);
    assert!(expected.0.contains("bad_number"), "{}", expected.0);
    for piece in [1000, 65_537, text.len()] {
        let mut reader = wasm::SessionReader::new("ride.csv", text.len());
        for part in text.as_bytes().chunks(piece) {
            reader.push(part);
        }
        let pieces = read_and_estimated(reader.session().unwrap());
        assert_eq!(pieces, expected, "pieces of {piece} bytes");
    }
    // A header without a required column: the whole file's error.
    let mut reader = wasm::SessionReader::new("short.csv", 0);
    let bad = format!("time_s,acc_x_mps2\n{}", "0,1\n".repeat(40_000));
    bad.as_bytes().chunks(4096).for_each(|p| reader.push(p));
    let whole = Session::read(vec!["short.csv".into()], vec![bytes(&bad)])
        .err()
        .unwrap();
    let (is_error, message) = is_js_error(reader.session().err().unwrap());
    assert!(is_error && message.contains("short.csv"), "{message}");
    assert_eq!((is_error, message), is_js_error(whole));
}

#[wasm_bindgen_test]
fn the_streaming_estimator_gives_the_sessions_estimate_and_names_bad_channels() {
    let ride = wasm::simulate_ride("commute_hills", 11, 600.0).unwrap();
    let columns = Reflect::get(&ride, &"columns".into()).unwrap();
    let mut estimator = wasm::StreamingEstimator::new(None).unwrap();
    let (_, message) = is_js_error(estimator.calibration(None).err().unwrap());
    assert!(message.contains("not calibrated yet"), "{message}");
    let seen = estimator.push(columns.clone()).unwrap();
    let mut session = Session::simulate("commute_hills", 11, 600.0).unwrap();
    session.start(JsValue::UNDEFINED).unwrap();
    session.feed(usize::MAX).unwrap();
    assert_eq!(seen, session.sample_count() as f64);
    let rotation = |e: JsValue| {
        String::from(
            JSON::stringify(&Reflect::get(&e, &"rotation_sf_to_bf".into()).unwrap()).unwrap(),
        )
    };
    let streamed = rotation(estimator.estimate().unwrap());
    assert!(streamed.starts_with("[["), "{streamed}");
    assert_eq!(streamed, rotation(session.estimate().unwrap()));
    let calibration = estimator.calibration(Some("ride".into())).unwrap();
    let schema = Reflect::get(&calibration, &"schema".into()).unwrap();
    assert_eq!(schema.as_string().unwrap(), "veloframe.calibration/1");
    // A short channel is an Error naming it, and nothing is fed.
    let short = Object::new();
    for name in [
        "time_s",
        "acc_x_mps2",
        "acc_y_mps2",
        "acc_z_mps2",
        "gyro_x_dps",
        "gyro_z_dps",
    ] {
        Reflect::set(&short, &name.into(), &Float64Array::from(&[0.0, 0.01][..])).unwrap();
    }
    Reflect::set(
        &short,
        &"gyro_y_dps".into(),
        &Float64Array::from(&[0.0][..]),
    )
    .unwrap();
    let (is_error, message) = is_js_error(estimator.push(short.into()).err().unwrap());
    assert!(
        is_error && message.contains("gyro_y_dps has 1 values"),
        "{message}"
    );
    estimator.reset().unwrap();
    let fresh = estimator.estimate().unwrap();
    assert_eq!(Reflect::get(&fresh, &"samples_seen".into()).unwrap(), 0.0);
    let bad = JsValue::from(JSON::parse(r#"{"method": "nonsense"}"#).unwrap());
    assert!(is_js_error(wasm::StreamingEstimator::new(Some(bad)).err().unwrap()).0);
}
