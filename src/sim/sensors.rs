//! Sensor models: a BMI160-like IMU, one-pulse-per-revolution wheel and crank sensors, and a
//! BMP280-like barometer.

use super::rng::Rng;
use super::scenario::Scenario;
use crate::frame::STANDARD_GRAVITY_MPS2 as G;

/// Accelerometer noise density, (m/s²)/√Hz (BMI160: 180 µg/√Hz).
pub const ACCELEROMETER_NOISE_DENSITY: f64 = 180e-6 * G;
/// Gyroscope noise density, (°/s)/√Hz (BMI160: 0.007 °/s/√Hz).
pub const GYROSCOPE_NOISE_DENSITY: f64 = 0.007;
/// Accelerometer range ±16 g, m/s².
pub const ACCELEROMETER_RANGE_MPS2: f64 = 16.0 * G;
/// Accelerometer resolution at ±16 g (2048 LSB/g), m/s².
pub const ACCELEROMETER_LSB_MPS2: f64 = G / 2048.0;
/// Gyroscope range ±2000 °/s.
pub const GYROSCOPE_RANGE_DPS: f64 = 2000.0;
/// Gyroscope resolution at ±2000 °/s (16.4 LSB per °/s), °/s.
pub const GYROSCOPE_LSB_DPS: f64 = 1.0 / 16.4;
/// Time constant of the offsets' temperature drift, s.
pub const BIAS_DRIFT_TIME_CONSTANT_S: f64 = 900.0;

/// The IMU's error model, drawn once per ride.
#[derive(Debug, Clone)]
pub struct ImuErrors {
    /// Accelerometer offsets at the start, sensor frame, m/s².
    pub accelerometer_bias_mps2: [f64; 3],
    /// Gyroscope offsets at the start, sensor frame, °/s.
    pub gyroscope_bias_dps: [f64; 3],
    /// Asymptotic change of the accelerometer offsets by warm-up, m/s²
    /// (offset(t) = start + drift·(1 − e^(−t/τ)), τ = [`BIAS_DRIFT_TIME_CONSTANT_S`]).
    pub accelerometer_bias_drift_mps2: [f64; 3],
    /// Asymptotic change of the gyroscope offsets by warm-up, °/s.
    pub gyroscope_bias_drift_dps: [f64; 3],
    /// Accelerometer scale-factor errors (fractions).
    pub accelerometer_scale_error: [f64; 3],
    /// Gyroscope scale-factor errors (fractions).
    pub gyroscope_scale_error: [f64; 3],
    accelerometer_noise_mps2: f64,
    gyroscope_noise_dps: f64,
}

fn quantise(x: f64, lsb: f64, range: f64) -> f64 {
    ((x / lsb).round() * lsb).clamp(-range, range)
}

impl ImuErrors {
    /// Draws the errors for a scenario whose IMU samples internally at `internal_rate_hz` (the
    /// white noise fills that rate's bandwidth; the scenario's output rate unless decimated).
    pub fn new(scenario: &Scenario, internal_rate_hz: f64, rng: &mut Rng) -> Self {
        let limit = scenario.accelerometer_bias_limit_mps2.abs();
        let mut draw3 = |sigma: f64| {
            [
                rng.gaussian(sigma),
                rng.gaussian(sigma),
                rng.gaussian(sigma),
            ]
        };
        let accelerometer_bias_mps2 =
            draw3(scenario.accelerometer_bias_sigma_mps2).map(|b| b.clamp(-limit, limit));
        let gyroscope_bias_dps = draw3(scenario.gyroscope_bias_sigma_dps);
        let accelerometer_bias_drift_mps2 = draw3(0.005 * G);
        let gyroscope_bias_drift_dps = draw3(0.3);
        let accelerometer_scale_error = draw3(scenario.scale_error_sigma);
        let gyroscope_scale_error = draw3(scenario.scale_error_sigma);
        let bandwidth_hz = internal_rate_hz.max(1.0) / 2.0;
        ImuErrors {
            accelerometer_bias_mps2,
            gyroscope_bias_dps,
            accelerometer_bias_drift_mps2,
            gyroscope_bias_drift_dps,
            accelerometer_scale_error,
            gyroscope_scale_error,
            accelerometer_noise_mps2: ACCELEROMETER_NOISE_DENSITY * bandwidth_hz.sqrt(),
            gyroscope_noise_dps: GYROSCOPE_NOISE_DENSITY * bandwidth_hz.sqrt(),
        }
    }

    /// Accelerometer offsets at time `t` (s), m/s².
    pub fn accelerometer_bias_at(&self, t: f64) -> [f64; 3] {
        let w = 1.0 - (-t / BIAS_DRIFT_TIME_CONSTANT_S).exp();
        std::array::from_fn(|i| {
            self.accelerometer_bias_mps2[i] + w * self.accelerometer_bias_drift_mps2[i]
        })
    }

    /// Gyroscope offsets at time `t` (s), °/s.
    pub fn gyroscope_bias_at(&self, t: f64) -> [f64; 3] {
        let w = 1.0 - (-t / BIAS_DRIFT_TIME_CONSTANT_S).exp();
        std::array::from_fn(|i| self.gyroscope_bias_dps[i] + w * self.gyroscope_bias_drift_dps[i])
    }

    /// The readings for true specific force (m/s²) and angular rate (°/s) in the sensor frame.
    pub fn measure(
        &self,
        t: f64,
        specific_force_mps2: [f64; 3],
        angular_rate_dps: [f64; 3],
        rng: &mut Rng,
    ) -> ([f64; 3], [f64; 3]) {
        let (acc, gyro) = self.measure_analog(t, specific_force_mps2, angular_rate_dps, rng);
        quantise_readings(acc, gyro)
    }

    /// The readings before quantisation (offsets, scale errors and noise applied): what a
    /// sensor's internal filter sees before its output register.
    pub fn measure_analog(
        &self,
        t: f64,
        specific_force_mps2: [f64; 3],
        angular_rate_dps: [f64; 3],
        rng: &mut Rng,
    ) -> ([f64; 3], [f64; 3]) {
        let ba = self.accelerometer_bias_at(t);
        let bg = self.gyroscope_bias_at(t);
        let acc = std::array::from_fn(|i| {
            (1.0 + self.accelerometer_scale_error[i]) * specific_force_mps2[i]
                + ba[i]
                + rng.gaussian(self.accelerometer_noise_mps2)
        });
        let gyro = std::array::from_fn(|i| {
            (1.0 + self.gyroscope_scale_error[i]) * angular_rate_dps[i]
                + bg[i]
                + rng.gaussian(self.gyroscope_noise_dps)
        });
        (acc, gyro)
    }
}

/// The output register: 16-bit quantisation at ±16 g and ±2000 °/s, clipped to the ranges.
pub fn quantise_readings(acc_mps2: [f64; 3], gyro_dps: [f64; 3]) -> ([f64; 3], [f64; 3]) {
    (
        acc_mps2.map(|x| quantise(x, ACCELEROMETER_LSB_MPS2, ACCELEROMETER_RANGE_MPS2)),
        gyro_dps.map(|x| quantise(x, GYROSCOPE_LSB_DPS, GYROSCOPE_RANGE_DPS)),
    )
}

/// A one-pulse-per-revolution sensor (reed switch on the wheel, or on the crank).
///
/// A reading is `units_per_revolution / Δt` between the last two pulses, reported on the first row
/// at or after a pulse; after `timeout_s` without a pulse it reports a single 0.
#[derive(Debug, Clone)]
pub struct PulseSensor {
    units_per_revolution: f64,
    timeout_s: f64,
    last_pulse_s: Option<f64>,
    quiet_since_s: f64,
    zero_reported: bool,
}

impl PulseSensor {
    /// `units_per_revolution`: wheel circumference in m (speed in m/s), or 60 (cadence in rpm).
    pub fn new(units_per_revolution: f64, timeout_s: f64) -> Self {
        PulseSensor {
            units_per_revolution,
            timeout_s,
            last_pulse_s: None,
            quiet_since_s: 0.0,
            zero_reported: false,
        }
    }

    /// Advances from (`t0`, `revolutions0`) to (`t1`, `revolutions1`) and returns the value this
    /// row reports, if any.
    pub fn step(&mut self, t0: f64, revolutions0: f64, t1: f64, revolutions1: f64) -> Option<f64> {
        let mut out = None;
        if revolutions1 > revolutions0 && revolutions1.floor() > revolutions0.floor() {
            // The (last) integer crossing in this interval, at a linearly interpolated time.
            let k = revolutions1.floor();
            let pulse_s = t0 + (k - revolutions0) / (revolutions1 - revolutions0) * (t1 - t0);
            if let Some(last) = self.last_pulse_s {
                let dt = pulse_s - last;
                if dt > 0.0 && dt < self.timeout_s && !self.zero_reported {
                    out = Some(self.units_per_revolution / dt);
                }
            }
            // After a timeout the first pulse only re-arms the sensor.
            self.zero_reported = false;
            self.last_pulse_s = Some(pulse_s);
            self.quiet_since_s = pulse_s;
        } else if !self.zero_reported && t1 - self.quiet_since_s >= self.timeout_s {
            self.zero_reported = true;
            out = Some(0.0);
        }
        out
    }
}

/// A BMP280-like barometer: noise of a few pascal and a slow weather drift.
#[derive(Debug, Clone)]
pub struct Barometer {
    noise_pa: f64,
    drift_amplitude_pa: f64,
    drift_period_s: f64,
    drift_phase_rad: f64,
    trend_pa_per_s: f64,
}

impl Barometer {
    /// Draws the weather for a ride.
    pub fn new(rng: &mut Rng) -> Self {
        Barometer {
            noise_pa: 2.5,
            drift_amplitude_pa: rng.uniform(5.0, 25.0),
            drift_period_s: rng.uniform(3600.0, 4.0 * 3600.0),
            drift_phase_rad: rng.uniform(0.0, std::f64::consts::TAU),
            trend_pa_per_s: rng.gaussian(30.0) / 3600.0,
        }
    }

    /// The weather's pressure change since the start at `t` (s), Pa.
    pub fn weather_offset_pa(&self, t: f64) -> f64 {
        let w = std::f64::consts::TAU / self.drift_period_s;
        self.drift_amplitude_pa
            * ((w * t + self.drift_phase_rad).sin() - self.drift_phase_rad.sin())
            + self.trend_pa_per_s * t
    }

    /// A reading at altitude `altitude_m` and time `t`, Pa.
    pub fn measure(&self, t: f64, altitude_m: f64, rng: &mut Rng) -> f64 {
        crate::atmosphere::pressure_from_altitude_pa(altitude_m)
            + self.weather_offset_pa(t)
            + rng.gaussian(self.noise_pa)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pulse_sensor_reports_at_pulses_and_zero_after_timeout() {
        let mut wheel = PulseSensor::new(2.2, 3.0);
        // 0.5 rev per 0.1 s step: a pulse every other step, 2.2 m / 0.2 s = 11 m/s.
        let mut got = Vec::new();
        for k in 0..10 {
            let t0 = k as f64 * 0.1;
            got.push(wheel.step(t0, 0.25 + k as f64 * 0.5, t0 + 0.1, 0.75 + k as f64 * 0.5));
        }
        let values: Vec<f64> = got.iter().flatten().copied().collect();
        assert_eq!(values.len(), 4, "{got:?}"); // the first pulse has no predecessor in time
        assert!(values.iter().all(|v| (v - 11.0).abs() < 1e-9), "{values:?}");
        // Standing still: one zero after the timeout, then nothing.
        let mut zeros = 0;
        for k in 10..60 {
            let t0 = k as f64 * 0.1;
            if let Some(v) = wheel.step(t0, 5.25, t0 + 0.1, 5.25) {
                assert_eq!(v, 0.0);
                zeros += 1;
            }
        }
        assert_eq!(zeros, 1);
    }
}
