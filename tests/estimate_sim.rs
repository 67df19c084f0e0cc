//! The estimator on short simulated rides (veloframe::sim), asserting accuracy bounds.

use veloframe::estimate::{Estimate, Estimator, Rejection, Settings, Status};
use veloframe::frame::{angle_between_deg, from_rows, Mode};
use veloframe::sim::{simulate, Scenario, SimulatedRide};
use veloframe::STANDARD_GRAVITY_MPS2;

fn ride(name: &str, seed: u64, duration_s: f64) -> SimulatedRide {
    simulate(&Scenario::named(name).expect("scenario"), seed, duration_s)
}

/// A ride of scenario `name` in the physics variant `variant`.
fn variant_ride(name: &str, variant: &str, seed: u64, duration_s: f64) -> SimulatedRide {
    let scenario = Scenario::named(name)
        .and_then(|s| s.with_variant(variant))
        .expect("scenario and variant");
    simulate(&scenario, seed, duration_s)
}

fn estimate(ride: &SimulatedRide) -> Estimate {
    estimate_and_events(&ride.samples).0
}

/// The error against the mounting at the end of the ride (after a remount, the new one).
fn orientation_error_deg(est: &Estimate, ride: &SimulatedRide) -> f64 {
    let e = from_rows(est.rotation_sf_to_bf.expect("an orientation")).expect("rotation");
    let truth = &ride.truth;
    let rows = truth
        .rotation_after_remount_sf_to_bf
        .unwrap_or(truth.rotation_sf_to_bf);
    let t = from_rows(rows).expect("rotation");
    angle_between_deg(&e, &t)
}

#[test]
fn commute_ride_gives_orientation_and_biases() {
    let ride = ride("commute_hills", 1, 420.0);
    let est = estimate(&ride);
    let err = orientation_error_deg(&est, &ride);
    assert!(err < 2.5, "orientation error {err}°");
    assert_eq!(est.mode, Mode::ThreeD);
    assert!(matches!(
        est.status,
        Status::OrientationFound | Status::Calibrated
    ));
    assert!(est.time_to_orientation_s.unwrap() < 200.0);
    assert_eq!(est.acc_bias_known, [true; 3], "{:?}", est.reasons);
    let remaining = (0..3)
        .map(|i| (est.acc_bias_sf_mps2[i] - ride.truth.acc_bias_sf_mps2[i]).abs())
        .fold(0.0, f64::max)
        / STANDARD_GRAVITY_MPS2;
    assert!(remaining < 0.04, "remaining bias {remaining} g");
    for i in 0..3 {
        assert!(
            (est.gyro_bias_sf_dps[i] - ride.truth.gyro_bias_sf_dps[i]).abs() < 0.5,
            "{:?} vs {:?}",
            est.gyro_bias_sf_dps,
            ride.truth.gyro_bias_sf_dps
        );
    }
    assert!(!est.turns_with_handlebar);
}

#[test]
fn motor_unit_is_found_in_2d() {
    let ride = ride("motor_2d", 1, 300.0);
    let est = estimate(&ride);
    assert_eq!(est.mode, Mode::TwoD, "{:?}", est.reasons);
    let err = orientation_error_deg(&est, &ride);
    assert!(err < 1.0, "2D error {err}°");
    assert!(est.mounting_angle_2d_deg.is_some());
}

#[test]
fn loose_mount_is_not_calibrated() {
    let ride = ride("loose_mount", 1, 420.0);
    let est = estimate(&ride);
    assert_ne!(est.status, Status::Calibrated);
    assert_eq!(est.status, Status::NotCalibratable, "{:?}", est.reasons);
    assert!(est.rotation_sf_to_bf.is_none());
    assert!(
        est.reasons[0].starts_with("mount not rigid"),
        "{:?}",
        est.reasons
    );
}

#[test]
fn handlebar_phone_is_recognised() {
    let ride = ride("handlebar_phone", 1, 420.0);
    let est = estimate(&ride);
    assert!(est.turns_with_handlebar, "{:?}", est.reasons);
    let err = orientation_error_deg(&est, &ride);
    assert!(err < 3.0, "handlebar orientation error {err}°");
}

/// A remount the brakings cannot split (GPS speed, few clean brakings on either side; seed 6 of
/// the accuracy benchmark came out 171° off with a 95 % bound of 8°): the speed changes' fit and
/// the brakings then point far apart, and the estimator restarts instead of answering.
#[test]
fn remount_unseen_by_brakings_is_no_confident_answer() {
    let ride = variant_ride("remount", "gps_speed", 6, 900.0);
    let est = estimate(&ride);
    assert!(
        est.warnings.iter().any(|w| w.code == "mounting_changed"),
        "{:?}",
        est.warnings
    );
    if est.rotation_sf_to_bf.is_some() {
        let err = orientation_error_deg(&est, &ride);
        let bound = est
            .orientation_bound_95_deg
            .expect("a bound with the orientation");
        assert!(err <= bound, "error {err}° beyond the bound {bound}°");
    }
}

/// A loose mount whose speed changes' fit and brakings point 35–47° apart again and again (seed 6
/// of the accuracy benchmark, once the fit took the barometric grade): each conflict restarted the
/// evidence, too few brakings were left to judge their scatter, and the ride ended
/// `orientation_found` 28° off with a bound of 18.5°. A second conflict now leaves the mount not
/// rigid, and the brakings that then accumulate say so too.
#[test]
fn a_fit_that_conflicts_with_the_brakings_again_is_a_mount_that_is_not_rigid() {
    let ride = ride("loose_mount", 6, 900.0);
    let est = estimate(&ride);
    assert_eq!(est.status, Status::NotCalibratable, "{:?}", est.reasons);
    assert!(est.rotation_sf_to_bf.is_none());
    let restarts: u64 = est
        .warnings
        .iter()
        .filter(|w| w.code == "mounting_changed")
        .map(|w| w.count)
        .sum();
    assert_eq!(restarts, 1, "{:?}", est.warnings);
}

/// A flat ride with short ramps (the `ramps` grade model, seed 1 of the accuracy benchmark): the
/// grade changing within speed changes tilts the fit over every speed change, while the brakings,
/// pitch-corrected each, point elsewhere; it said `calibrated`, 0.89° off with a 95 % bound of
/// 0.71° and a bias 0.015 g off. The disagreement beyond the brakings' bound now widens the bound.
/// The fit's pitch correction takes this ride's grade changes for a pitch against the road and
/// moves the fit 0.06° toward the brakings: judged only for the corrected axis, the ride said
/// `calibrated` 0.95° off with a bound of 0.88°; the axis as measured is judged too.
#[test]
fn a_fit_the_brakings_contradict_is_not_a_confident_answer() {
    bounded_estimate(&variant_ride("flat", "ramps", 1, 900.0));
}

/// The estimate of a ride, checked to be within its 95 % bound.
fn bounded_estimate(ride: &SimulatedRide) -> Estimate {
    let est = estimate(ride);
    let err = orientation_error_deg(&est, ride);
    let bound = est.orientation_bound_95_deg.expect("a bound");
    assert!(err <= bound, "error {err}° beyond the bound {bound}°");
    est
}

/// Heavy white vibration (the `white_vibration` model, seed 2 of the accuracy benchmark) spreads
/// the brakings' directions so wide that the outlier cone drops half of them: their consensus is
/// 8.3° off, while the fit over every speed change is 1.8° off. The fit, 6.7° from the consensus,
/// was once set aside beyond 5° of it; it is now the answer up to the conflict angle, and its
/// disagreement with the brakings still widens the bound — judged against the brakings' scatter
/// widened back for what the cone cut (`bound::truncation_factor`), or the bound was 8.6°.
#[test]
fn brakings_scattered_by_vibration_give_way_to_the_fit() {
    let ride = variant_ride("flat", "white_vibration", 2, 900.0);
    let est = bounded_estimate(&ride);
    let outliers = est.events.rejections.get(&Rejection::BrakingOutlier);
    assert!(outliers.is_some_and(|&n| n >= 3), "{:?}", est.events);
    let err = orientation_error_deg(&est, &ride);
    assert!(err <= 3.0, "{err}° off: the scattered brakings' answer");
    let bound = est.orientation_bound_95_deg.expect("a bound");
    assert!(bound <= 5.0, "a bound of {bound}° for {err}° off");
}

/// A rigid mount on a rough road (the `rough_road` scenario, seed 9003 of the accuracy benchmark):
/// its brakings' short windows scatter so widely that more than half fall outside the outlier
/// cone, and the braking check alone called the mount "not rigid", telling the rider to fix a
/// mount that was fine. With the fit over every speed change it is the fit's answer, 0.16° off,
/// within its bound; the brakings' scatter only widens that bound.
#[test]
fn brakings_scattered_by_a_rough_road_do_not_make_a_rigid_mount_loose() {
    let ride = ride("rough_road", 9003, 900.0);
    let est = bounded_estimate(&ride);
    assert_ne!(est.status, Status::NotCalibratable, "{:?}", est.reasons);
    let outliers = est.events.rejections.get(&Rejection::BrakingOutlier);
    assert!(outliers.is_some_and(|&n| n >= 3), "{:?}", est.events);
}

/// Rider-driven sway (the `rider_sway` model, seed 7 of the old benchmark seeds) moves roll and
/// steer-yaw together, so the forward axis's own error turns the lateral axis about bike x: the
/// ride said `calibrated`, 0.72° off about x with a 95 % bound about x of 0.37°. The forward axis's
/// uncertainty is carried into the roll's bound (`resolve::roll_from_forward`), and the sway
/// plane now corrects the forward axis's yaw (`resolve::sway_yaw`): the ride is 0.03° off about x
/// with a bound of 0.54°.
#[test]
fn the_forward_axis_error_no_longer_turns_the_roll() {
    let ride = variant_ride("flat", "rider_sway", 7, 900.0);
    let est = estimate(&ride);
    let e = from_rows(est.rotation_sf_to_bf.expect("an orientation")).expect("rotation");
    let t = from_rows(ride.truth.rotation_sf_to_bf).expect("rotation");
    let about_x_deg = (e * t.inverse()).scaled_axis().x.to_degrees().abs();
    let bound_x_deg = est.orientation_bound_95_axes_deg.expect("bounds")[0];
    assert!(about_x_deg <= 0.2, "{about_x_deg}° about x");
    assert!(
        about_x_deg <= bound_x_deg,
        "{about_x_deg}° about x beyond {bound_x_deg}°"
    );
}

/// On one `no_cadence` route (seed 6007 of the benchmark) every speed change pushes the forward
/// axis sideways by about 1°, an error the fit's blocks all share; the sway plane's yaw disagrees
/// with it far beyond their noise. The ride said `calibrated`, 0.93° off with a bound of 0.77°;
/// the disagreement now widens the yaw's bound (`resolve::sway_yaw`), and the ride's is 1.33°.
#[test]
fn a_forward_axis_the_sway_contradicts_is_not_calibrated_beyond_its_bound() {
    let ride = variant_ride("no_cadence", "baseline", 6007, 900.0);
    let est = estimate(&ride);
    let err = orientation_error_deg(&est, &ride);
    let bound = est.orientation_bound_95_deg.expect("a bound");
    assert!(err <= bound, "{err}° off, beyond its bound of {bound}°");
    let bound_z = est.orientation_bound_95_axes_deg.expect("bounds")[2];
    assert!(
        bound_z <= 1.5,
        "a yaw bound of {bound_z}°: widened without end"
    );
}

/// A GPS speedometer lags: the estimator finds a lag near the drawn one (seed 2: 1.41 s drawn,
/// 1.0 s found — the fit's lags come in 0.25-s steps and a fix is itself a smoothed speed). The
/// lag is chosen again as spans arrive: a choice that stopped following the fit would stay 0.
#[test]
fn a_lagging_gps_speed_has_its_lag_found() {
    let ride = variant_ride("commute_hills", "gps_speed", 2, 900.0);
    let truth = ride.truth.model_draws.gps_lag_s.expect("a drawn lag");
    let est = estimate(&ride);
    let found = est
        .speed_lag_s
        .expect("a lag once the fit has enough spans");
    assert!(found > 0.0, "lag {found} s (truth {truth} s)");
    assert!(
        (found - truth).abs() <= 0.5,
        "lag {found} s, truth {truth} s"
    );
}

/// A barometer read once a second (a Bluetooth Environmental Sensing sensor) instead of 25 times:
/// each span's grade is a line through the readings around it (`slope::AltitudeTrack`), so the
/// speed changes' fit keeps the grade's evidence. With the mean of the readings within 0.5 s of
/// each end (one or none at 1 Hz) the 1 Hz rides were 0.33° from the 25 Hz ones on average over
/// these four and 0.68° from the truth (25 Hz: 0.45°); with the line 0.09° and 0.43° (0.38°).
#[test]
fn a_barometer_read_once_a_second_gives_nearly_the_same_mounting() {
    let (mut apart_sum, mut error_sum) = (0.0, 0.0);
    for seed in 1..=4 {
        let scenario = Scenario::named("commute_hills").expect("scenario");
        let sparse = Scenario {
            barometer_rate_hz: 1.0,
            ..scenario.clone()
        };
        let dense_ride = simulate(&scenario, seed, 600.0);
        let sparse_ride = simulate(&sparse, seed, 600.0);
        let (dense, sparse) = (estimate(&dense_ride), estimate(&sparse_ride));
        let r = |e: &Estimate| from_rows(e.rotation_sf_to_bf.expect("a mounting")).expect("R");
        apart_sum += angle_between_deg(&r(&dense), &r(&sparse));
        error_sum += orientation_error_deg(&sparse, &sparse_ride);
        eprintln!(
            "seed {seed}: 1 Hz {:.3}° from 25 Hz; errors {:.3}° / {:.3}°",
            angle_between_deg(&r(&dense), &r(&sparse)),
            orientation_error_deg(&sparse, &sparse_ride),
            orientation_error_deg(&dense, &dense_ride)
        );
    }
    let (apart, error) = (apart_sum / 4.0, error_sum / 4.0);
    assert!(
        apart <= 0.2,
        "1 Hz rides {apart:.3}° from the 25 Hz ones on average"
    );
    assert!(
        error <= 0.45,
        "1 Hz rides {error:.3}° from the truth on average"
    );
}

/// A live page stamps its rows with its own clock (seconds since the page opened, plus the ride's
/// start) and a logger may write Unix times, so the same ride can reach the estimator from any
/// origin. The answer must be the same, bit for bit: before the estimator counted whole
/// microseconds from the first sample, ties at window and span edges fell by the origin's last
/// bits and moved the mounting by up to 0.01° and its bound by 1 %.
#[test]
fn the_estimate_does_not_depend_on_when_the_clock_started() {
    for (name, seed) in [("commute_hills", 3), ("flat", 1001), ("motor_2d", 5)] {
        let ride = ride(name, seed, 600.0);
        let (a, a_events) = estimate_and_events(&ride.samples);
        for offset_s in [0.1, 1234.567, 1.7e9] {
            let mut shifted = ride.samples.clone();
            for s in &mut shifted {
                s.time_s += offset_s;
            }
            let (b, b_events) = estimate_and_events(&shifted);
            assert_eq!(a, b, "{name} {seed}, offset {offset_s} s");
            assert_eq!(a_events.len(), b_events.len());
            for (ea, eb) in a_events.iter().zip(&b_events) {
                // The events are in the caller's time: the shifted ride's are shifted.
                let apart = (eb.start_s - offset_s - ea.start_s).abs();
                assert!(
                    apart < 1e-6,
                    "{name} {seed}, offset {offset_s} s: {apart} s apart"
                );
            }
        }
    }
}

fn estimate_and_events(
    samples: &[veloframe::Sample],
) -> (Estimate, Vec<veloframe::estimate::Event>) {
    let mut e = Estimator::new(Settings::default()).expect("defaults");
    e.update_batch(samples);
    (e.estimate(), e.events().to_vec())
}
