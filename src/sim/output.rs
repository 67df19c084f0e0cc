//! A ride from physics steps to sensor rows: the IMU (directly at the output rate, or at 1 kHz
//! then anti-aliased and decimated), the wheel and crank reed switches or GPS, the barometer and
//! timestamps; and the truth.

use super::decimate::AntiAliasDecimator;
use super::gps::GpsSpeed;
use super::kinematics::transpose_times;
use super::models::{BiasModel, ImuRateModel, Models, SpeedModel};
use super::physics::{Draws, Physics, Step};
use super::rng::Rng;
use super::scenario::Scenario;
use super::sensors::{quantise_readings, Barometer, ImuErrors, PulseSensor};
use super::{RideState, SimulatedRide, Truth, DECIMATED_INTERNAL_RATE_HZ};
use crate::frame::{rows, Mode, STANDARD_GRAVITY_MPS2 as G};
use crate::Sample;

/// Output rate, step lengths and row counts of one ride.
struct Timing {
    rate_hz: f64,
    dt: f64,
    duration_s: f64,
    rows: usize,
    /// Physics steps per output row (1 unless decimated).
    factor: usize,
}

impl Timing {
    fn new(scenario: &Scenario, duration_s: f64, models: &Models) -> Self {
        let rate_hz = if scenario.sample_rate_hz.is_finite() && scenario.sample_rate_hz > 0.0 {
            scenario.sample_rate_hz
        } else {
            100.0
        };
        let duration_s = if duration_s.is_finite() && duration_s > 0.0 {
            duration_s
        } else {
            0.0
        };
        let rows = (duration_s * rate_hz).floor() as usize + usize::from(duration_s > 0.0);
        let factor = match models.imu_rate {
            ImuRateModel::Direct => 1,
            ImuRateModel::Decimated1khz => {
                ((DECIMATED_INTERNAL_RATE_HZ / rate_hz).round() as usize).max(1)
            }
        };
        Timing {
            rate_hz,
            dt: 1.0 / rate_hz,
            duration_s,
            rows,
            factor,
        }
    }

    fn internal_rate_hz(&self) -> f64 {
        self.rate_hz * self.factor as f64
    }

    /// Physics steps: output row k is step k·factor.
    fn steps(&self) -> usize {
        self.rows.saturating_sub(1) * self.factor + usize::from(self.rows > 0)
    }
}

/// The sensors of one ride and the rows they wrote.
struct Sensors<'a> {
    scenario: &'a Scenario,
    timing: &'a Timing,
    imu: ImuErrors,
    decimator: Option<AntiAliasDecimator>,
    barometer: Barometer,
    wheel: PulseSensor,
    crank: PulseSensor,
    gps: Option<GpsSpeed>,
    sensor_rng: Rng,
    noise_rng: Rng,
    circumference_m: f64,
    pending_speed: Option<f64>,
    pending_cadence: Option<f64>,
    pending_pressure: Option<f64>,
    samples: Vec<Sample>,
}

/// Simulates a ride (see [`super::simulate`]).
pub(crate) fn run(
    scenario: &Scenario,
    seed: u64,
    duration_s: f64,
    mut states: Option<&mut Vec<RideState>>,
) -> SimulatedRide {
    let models = scenario.models.resolve(seed);
    let timing = Timing::new(scenario, duration_s, &models);
    let mut sensor_rng = Rng::stream(seed, "sensor");
    let mut imu = ImuErrors::new(scenario, timing.internal_rate_hz(), &mut sensor_rng);
    if models.biases == BiasModel::Large {
        let mut rng = Rng::stream(seed, "variant_biases");
        imu.accelerometer_bias_mps2 = std::array::from_fn(|_| rng.uniform(-0.15, 0.15) * G);
    }
    let barometer = Barometer::new(&mut sensor_rng);
    let internal_dt = timing.dt / timing.factor as f64;
    let (mut physics, mut draws) = Physics::new(
        scenario,
        seed,
        &models,
        internal_dt,
        timing.duration_s,
        &mut sensor_rng,
    );
    let devices = (imu, barometer, sensor_rng);
    let mut sensors = Sensors::new(scenario, seed, &timing, &models, devices, &draws);
    sensors.pending_pressure = scenario.barometer.then(|| {
        sensors
            .barometer
            .measure(0.0, physics.start_altitude_m(), &mut sensors.sensor_rng)
    });
    if let Some(gps) = &sensors.gps {
        draws.model_draws.gps_lag_s = Some(gps.lag_s());
    }
    if timing.factor > 1 {
        draws.model_draws.internal_rate_hz = Some(timing.internal_rate_hz());
    }
    for j in 0..timing.steps() {
        let output_row = j % timing.factor == 0;
        let step = physics.step(j, output_row && states.is_some());
        sensors.record(j, &step);
        if let (Some(states), Some(state)) = (states.as_deref_mut(), step.state) {
            states.push(state);
        }
    }
    sensors.finish();
    let braking_events = physics.finish(timing.rows as f64 * timing.dt);
    let truth = sensors.truth(seed, &models, &physics, draws, braking_events);
    SimulatedRide {
        samples: sensors.samples,
        truth,
    }
}

impl<'a> Sensors<'a> {
    fn new(
        scenario: &'a Scenario,
        seed: u64,
        timing: &'a Timing,
        models: &Models,
        (imu, barometer, sensor_rng): (ImuErrors, Barometer, Rng),
        draws: &Draws,
    ) -> Self {
        let gps = (models.speed == SpeedModel::Gps1hz).then(|| {
            let mut rng = Rng::stream(seed, "variant_gps");
            let lag_s = rng.uniform(0.3, 1.5);
            GpsSpeed::new(lag_s, rng)
        });
        Sensors {
            scenario,
            timing,
            imu,
            decimator: (timing.factor > 1).then(|| AntiAliasDecimator::new(timing.factor)),
            barometer,
            wheel: PulseSensor::new(draws.circumference_m, scenario.pulse_timeout_s),
            crank: PulseSensor::new(60.0, scenario.pulse_timeout_s),
            gps,
            sensor_rng,
            circumference_m: draws.circumference_m,
            noise_rng: Rng::stream(seed, "noise"),
            pending_speed: None,
            pending_cadence: None,
            pending_pressure: None,
            samples: Vec::with_capacity(timing.rows.min(1 << 22)),
        }
    }

    /// The readings of physics step `j`.
    fn record(&mut self, j: usize, step: &Step) {
        let f_sf = transpose_times(&step.mount, &step.specific_force_bf);
        let w_sf = transpose_times(&step.mount, &step.angular_rate_bf_dps);
        let (f_sf, w_sf) = ([f_sf.x, f_sf.y, f_sf.z], [w_sf.x, w_sf.y, w_sf.z]);
        let (readings, analog) = match self.decimator {
            None => (
                Some(self.imu.measure(step.t, f_sf, w_sf, &mut self.sensor_rng)),
                None,
            ),
            Some(_) => {
                let (acc, gyro) = self
                    .imu
                    .measure_analog(step.t, f_sf, w_sf, &mut self.sensor_rng);
                (
                    None,
                    Some([acc[0], acc[1], acc[2], gyro[0], gyro[1], gyro[2]]),
                )
            }
        };
        if j % self.timing.factor == 0 {
            self.output_row(j / self.timing.factor, step, readings);
        }
        if let (Some(decimator), Some(analog)) = (self.decimator.as_mut(), analog) {
            if let Some((k, filtered)) = decimator.push(analog) {
                set_readings(&mut self.samples, k, filtered);
            }
        }
        self.after_step(j, step);
    }

    /// Writes output row `k` (IMU readings now, or later from the decimator).
    fn output_row(&mut self, k: usize, step: &Step, readings: Option<([f64; 3], [f64; 3])>) {
        let dt = self.timing.dt;
        let jitter = if self.scenario.timestamp_jitter_s > 0.0 {
            self.noise_rng
                .gaussian(self.scenario.timestamp_jitter_s)
                .clamp(-0.4 * dt, 0.4 * dt)
        } else {
            0.0
        };
        let (accelerometer, gyroscope) = readings.unwrap_or(([0.0; 3], [0.0; 3]));
        let mut sample = Sample::imu(k as f64 * dt + jitter, accelerometer, gyroscope);
        // Reports produced by the interval before this row belong to this row.
        sample.speed_mps = match self.gps.as_mut() {
            None => self.pending_speed.take(),
            Some(gps) => gps.step(k as f64 * dt, step.horizontal_speed_mps),
        };
        sample.cadence_rpm = if self.scenario.cadence_sensor {
            self.pending_cadence.take()
        } else {
            None
        };
        sample.pressure_pa = self.pending_pressure.take();
        self.samples.push(sample);
    }

    /// The pulse sensors and the barometer over the step just ridden; their reports go to the
    /// next output row.
    fn after_step(&mut self, j: usize, step: &Step) {
        let t_end = step.t + self.timing.dt / self.timing.factor as f64;
        let circumference = self.circumference_m;
        if self.gps.is_none() {
            let report = self.wheel.step(
                step.t,
                step.distance_m[0] / circumference,
                t_end,
                step.distance_m[1] / circumference,
            );
            self.pending_speed = report.or(self.pending_speed);
        }
        let cadence = self.crank.step(
            step.t,
            step.crank_rad[0] / std::f64::consts::TAU,
            t_end,
            step.crank_rad[1] / std::f64::consts::TAU,
        );
        self.pending_cadence = cadence.or(self.pending_cadence);
        let internal = self.timing.internal_rate_hz();
        let ticks =
            |row: usize| (row as f64 * self.scenario.barometer_rate_hz / internal + 1e-9).floor();
        if self.scenario.barometer && ticks(j + 1) > ticks(j) {
            let p = self
                .barometer
                .measure(t_end, step.altitude_end_m, &mut self.sensor_rng);
            self.pending_pressure = Some(p);
        }
    }

    /// Writes the decimator's last outputs.
    fn finish(&mut self) {
        if let Some(decimator) = self.decimator.as_mut() {
            for (k, filtered) in decimator.finish() {
                set_readings(&mut self.samples, k, filtered);
            }
        }
    }
}

/// Quantises decimated readings into row `k`.
fn set_readings(samples: &mut [Sample], k: usize, filtered: [f64; 6]) {
    let (acc, gyro) = quantise_readings(
        [filtered[0], filtered[1], filtered[2]],
        [filtered[3], filtered[4], filtered[5]],
    );
    if let Some(sample) = samples.get_mut(k) {
        sample.accelerometer_mps2 = acc;
        sample.gyroscope_dps = gyro;
    }
}

impl Sensors<'_> {
    /// What really happened.
    fn truth(
        &self,
        seed: u64,
        models: &Models,
        physics: &Physics,
        draws: Draws,
        braking_events: Vec<super::BrakingTruth>,
    ) -> Truth {
        let (scenario, timing) = (self.scenario, self.timing);
        let imu = &self.imu;
        let mount_motion = &physics.mount_motion;
        let lever_arm = physics.lever_arm_bf_m();
        Truth {
            scenario: scenario.name.clone(),
            seed,
            duration_s: timing.duration_s,
            mode: if scenario.planar_mount {
                Mode::TwoD
            } else {
                Mode::ThreeD
            },
            rotation_sf_to_bf: rows(&draws.mounting),
            acc_bias_sf_mps2: imu.accelerometer_bias_mps2,
            gyro_bias_sf_dps: imu.gyroscope_bias_dps,
            acc_bias_drift_sf_mps2: imu.accelerometer_bias_drift_mps2,
            gyro_bias_drift_sf_dps: imu.gyroscope_bias_drift_dps,
            bias_drift_time_constant_s: super::sensors::BIAS_DRIFT_TIME_CONSTANT_S,
            acc_scale_error: imu.accelerometer_scale_error,
            gyro_scale_error: imu.gyroscope_scale_error,
            braking_events,
            mount: scenario.mount.as_str().to_string(),
            expected_calibratable: scenario.expected_calibratable(),
            remount_time_s: mount_motion.remount_start_s(),
            rotation_after_remount_sf_to_bf: mount_motion
                .remount_start_s()
                .map(|_| rows(&mount_motion.second_mounting())),
            lever_arm_bf_m: [lever_arm.x, lever_arm.y, lever_arm.z],
            wheel_circumference_m: draws.circumference_m,
            suspension_fork: physics.has_fork(),
            start_altitude_m: physics.start_altitude_m(),
            parameters: scenario.clone(),
            variant: scenario.models.variant_name().to_string(),
            models: *models,
            model_draws: draws.model_draws,
        }
    }
}
