//! The bike and rider, advanced one physics step at a time: the plan, the balanced lateral
//! dynamics, pitch, kinematics of the rear frame and the error-free specific force and angular
//! rate at the sensor.

use nalgebra::Rotation3;

use super::bicycle::{BenchmarkMatrices, BenchmarkParameters};
use super::grade::{Grade, GradeProfile, RampProfile};
use super::kinematics::{body_rates, transpose_times};
use super::lateral::{walking_derivative, Lateral, LateralInputs, LateralModel};
use super::models::{ForkModel, GradeModel, HandlebarModel, LeverArmModel, ModelDraws, Models};
use super::models::{PitchModel, SwayModel, VibrationModel};
use super::mount::MountMotion;
use super::phone::HandlebarOffset;
use super::pitch::{Pitch, PitchDrive, PitchNow};
use super::rider::{GainSchedule, RiderController};
use super::rider_draws::{preferred_cadence_rpm, RiderDraws};
use super::rng::Rng;
use super::route::{Command, Planner};
use super::scenario::{Mount, Scenario};
use super::sway::RiderSway;
use super::vibration::Vibration;
use super::{BALANCE_SPEED_MPS, MAX_STEP_S, WALK_SPEED_MPS};
use crate::frame::{rotation_about, Vec3, STANDARD_GRAVITY_MPS2 as G};

/// Fastest speed the plan reaches, m/s (also bounds the road's length).
const TOP_SPEED_MPS: f64 = 13.0;

/// What one physics step produced: the state at its start and the sensor's true motion.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Step {
    /// Time at the start, s.
    pub t: f64,
    /// Error-free specific force at the sensor, bike frame, m/s².
    pub specific_force_bf: Vec3,
    /// Error-free angular rate of the sensor, bike frame, °/s.
    pub angular_rate_bf_dps: Vec3,
    /// The mounting now.
    pub mount: Rotation3<f64>,
    /// Distance at the start and the end of the step, m.
    pub distance_m: [f64; 2],
    /// Crank angle at the start and the end, rad.
    pub crank_rad: [f64; 2],
    /// Altitude at the end, m.
    pub altitude_end_m: f64,
    /// Horizontal speed at the start, m/s.
    pub horizontal_speed_mps: f64,
    /// The true state at the start (filled when asked for).
    pub state: Option<super::RideState>,
}

/// Per-ride constants of the bicycle and the rider.
struct Bike {
    bicycle: BenchmarkMatrices,
    lateral_model: LateralModel,
    gain_schedule: GainSchedule,
    rider: RiderDraws,
    sway: Option<RiderSway>,
    lever_arm: Vec3,
    handlebar: Option<HandlebarOffset>,
    start_altitude_m: f64,
    circumference_m: f64,
}

/// The moving state.
struct Motion {
    speed: f64,
    distance: f64,
    position: Vec3,
    lateral: Lateral,
    balancing: bool,
    foot_lean: f64,
    heading: f64,
    crank: f64,
    pedal_level: f64,
    rider_noise_nm: f64,
    was_stopped: bool,
}

/// The bike, rider and road of one ride.
pub(crate) struct Physics {
    bike: Bike,
    motion: Motion,
    grade: Grade,
    planner: Planner,
    pitch: Pitch,
    vibration: Vibration,
    vibration_rng: Rng,
    plan_rng: Rng,
    rider_rng: Rng,
    /// How the sensor's orientation moves.
    pub mount_motion: MountMotion,
    dt: f64,
    n_sub: usize,
    cos_l: f64,
    /// Per braking record of the planner: (heading at the start, Σ|yaw rate|, rows) while open.
    open_braking: Option<(f64, f64, usize)>,
    /// (|heading change|, mean |yaw rate|), aligned one to one with the planner's brakings.
    braking_turns: Vec<(f64, f64)>,
}

/// What the ride draws before it starts, beyond the physics (for the truth).
pub(crate) struct Draws {
    pub mounting: Rotation3<f64>,
    pub circumference_m: f64,
    pub model_draws: ModelDraws,
}

/// A uniformly distributed random rotation (unit quaternion from four Gaussians).
fn random_rotation(rng: &mut Rng) -> Rotation3<f64> {
    loop {
        let q = nalgebra::Quaternion::new(rng.normal(), rng.normal(), rng.normal(), rng.normal());
        if q.norm() > 1e-6 {
            return nalgebra::UnitQuaternion::from_quaternion(q).to_rotation_matrix();
        }
    }
}

fn draw_mounting(scenario: &Scenario, rng: &mut Rng) -> Rotation3<f64> {
    if scenario.planar_mount {
        rotation_about(
            Vec3::y(),
            rng.uniform(-std::f64::consts::PI, std::f64::consts::PI),
        )
    } else {
        random_rotation(rng)
    }
}

/// A lever arm anywhere within 1 m, above the ground: length 0.2–1 m, direction uniform over the
/// upper half-sphere, z at least 0.05 m.
fn lever_arm_anywhere(rng: &mut Rng) -> Vec3 {
    let direction = loop {
        let v = Vec3::new(rng.normal(), rng.normal(), rng.normal());
        if v.norm() > 1e-6 {
            break v.normalize();
        }
    };
    let mut arm = direction * rng.uniform(0.2, 1.0);
    arm.z = arm.z.abs().max(0.05);
    if arm.norm() > 1.0 {
        arm /= arm.norm();
    }
    arm
}

impl Physics {
    /// Draws the ride's bike, rider, road and plan, and starts it at a standstill. `sensor_rng`
    /// gives the start altitude (after the IMU and barometer have drawn from it).
    pub fn new(
        scenario: &Scenario,
        seed: u64,
        models: &Models,
        dt: f64,
        duration_s: f64,
        sensor_rng: &mut Rng,
    ) -> (Self, Draws) {
        let mut model_draws = ModelDraws::default();
        let mut mount_rng = Rng::stream(seed, "mount");
        let mounting = draw_mounting(scenario, &mut mount_rng);
        let mounting_after = draw_mounting(scenario, &mut mount_rng);
        let mut lever_arm = Vec3::from(scenario.draw_lever_arm(&mut mount_rng));
        let circumference_m = mount_rng.in_range(scenario.wheel_circumference_m).max(0.5);
        if models.lever_arm == LeverArmModel::Anywhere && scenario.lever_arm_m.is_none() {
            lever_arm = lever_arm_anywhere(&mut Rng::stream(seed, "variant_lever_arm"));
        }
        let start_altitude_m = sensor_rng.uniform(0.0, 500.0);
        let mount_motion = MountMotion::new(
            scenario,
            mounting,
            mounting_after,
            duration_s,
            Rng::stream(seed, "loose"),
        );
        let mut rider_rng = Rng::stream(seed, "rider");
        let bike = Bike::new(
            scenario,
            seed,
            models,
            (lever_arm, &mut rider_rng),
            &mut model_draws,
        );
        let bike = Bike {
            start_altitude_m,
            circumference_m,
            ..bike
        };
        let mut road_rng = Rng::stream(seed, "road");
        let grade = match models.grade {
            GradeModel::Sinusoids => Grade::Sinusoids(GradeProfile::new(scenario, &mut road_rng)),
            GradeModel::Ramps => Grade::Ramps(RampProfile::new(
                scenario,
                TOP_SPEED_MPS * duration_s + 500.0,
                &mut Rng::stream(seed, "variant_grade"),
            )),
        };
        let rate_hz = 1.0 / dt;
        let (vibration, vibration_rng) =
            vibration_model(scenario, seed, models, rate_hz, road_rng, &mut model_draws);
        let pitch = Pitch::new(
            bike.rider.fork_dip_per_mps2,
            bike.rider.fork_bob_rad,
            bike.bicycle.wheelbase_m,
        );
        let pitch = if models.pitch == PitchModel::Compliant {
            let (pitch, per_mps2) = pitch.with_compliance(&mut Rng::stream(seed, "variant_pitch"));
            model_draws.compliance_pitch_deg_per_mps2 = Some(per_mps2.to_degrees());
            pitch
        } else {
            pitch
        };
        let mut plan_rng = Rng::stream(seed, "plan");
        let motion = Motion::start(&mut plan_rng);
        let n_sub = ((dt / MAX_STEP_S).ceil() as usize).max(1);
        let cos_l = bike.bicycle.steer_axis_tilt_rad.cos();
        let physics = Physics {
            bike,
            motion,
            grade,
            planner: Planner::new(scenario, Rng::stream(seed, "planner")),
            pitch,
            vibration,
            vibration_rng,
            plan_rng,
            rider_rng,
            mount_motion,
            dt,
            n_sub,
            cos_l,
            open_braking: None,
            braking_turns: Vec::new(),
        };
        let draws = Draws {
            mounting,
            circumference_m,
            model_draws,
        };
        (physics, draws)
    }
}

fn vibration_model(
    scenario: &Scenario,
    seed: u64,
    models: &Models,
    rate_hz: f64,
    road_rng: Rng,
    draws: &mut ModelDraws,
) -> (Vibration, Rng) {
    let mut rng = Rng::stream(seed, "variant_vibration");
    let rms_mps2 = rng.uniform(0.5, 3.0);
    match models.vibration {
        VibrationModel::SpeedProportional => (
            Vibration::SpeedProportional {
                roughness_per_mps: scenario.road_roughness_per_mps,
            },
            road_rng,
        ),
        VibrationModel::White => {
            draws.vibration_rms_mps2 = Some(rms_mps2);
            (Vibration::White { rms_mps2 }, rng)
        }
        VibrationModel::BandLimited => {
            let centre_hz = rng.uniform(8.0, 30.0);
            let q = rng.uniform(1.0, 3.0);
            draws.vibration_rms_mps2 = Some(rms_mps2);
            draws.vibration_centre_hz = Some(centre_hz);
            draws.vibration_q = Some(q);
            let model = Vibration::band_limited(rms_mps2, centre_hz, q, rate_hz);
            (model, rng)
        }
    }
}

impl Bike {
    fn new(
        scenario: &Scenario,
        seed: u64,
        models: &Models,
        (lever_arm, rider_rng): (Vec3, &mut Rng),
        draws: &mut ModelDraws,
    ) -> Self {
        let bicycle = BenchmarkParameters {
            gravity_mps2: G,
            ..BenchmarkParameters::benchmark()
        }
        .matrices();
        let lateral_model = LateralModel::new(&bicycle);
        let gain_schedule =
            RiderController::new(bicycle).schedule(BALANCE_SPEED_MPS, TOP_SPEED_MPS, 0.05);
        let model_fork = match models.fork {
            ForkModel::Scenario => None,
            ForkModel::Dip => Some(true),
            ForkModel::Rigid => Some(false),
        };
        let rider = RiderDraws::draw(
            scenario.sway_scale,
            scenario.suspension_fork,
            model_fork,
            rider_rng,
            &mut Rng::stream(seed, "variant_fork"),
        );
        let sway = (models.sway == SwayModel::RiderDriven).then(|| {
            let sway = RiderSway::draw(&mut Rng::stream(seed, "variant_sway"));
            draws.sway_roll_amplitude_deg = Some(sway.roll_amplitude_rad.to_degrees());
            draws.sway_yaw_rate_amplitude_dps = Some(sway.yaw_rate_amplitude_rps.to_degrees());
            draws.sway_steer_lag_deg = Some(sway.steer_lag_rad.to_degrees());
            sway
        });
        let handlebar = (scenario.mount == Mount::Handlebar
            && models.handlebar == HandlebarModel::AheadOfSteerAxis)
            .then(|| {
                let mut rng = Rng::stream(seed, "variant_handlebar");
                let offset = HandlebarOffset::draw(lever_arm, true, &mut rng);
                let d = offset.offset_bf_m();
                draws.handlebar_offset_bf_m = Some([d.x, d.y, d.z]);
                offset
            });
        Bike {
            bicycle,
            lateral_model,
            gain_schedule,
            rider,
            sway,
            lever_arm,
            handlebar,
            start_altitude_m: 0.0,
            circumference_m: 1.0,
        }
    }
}

impl Motion {
    fn start(plan_rng: &mut Rng) -> Self {
        let foot_lean = plan_rng.sign() * plan_rng.uniform(1.0, 5.0_f64).to_radians();
        let heading = plan_rng.uniform(-std::f64::consts::PI, std::f64::consts::PI);
        let crank = plan_rng.uniform(0.0, std::f64::consts::TAU);
        Motion {
            speed: 0.0,
            distance: 0.0,
            position: Vec3::zeros(),
            lateral: [0.0; 4],
            balancing: false,
            foot_lean,
            heading,
            crank,
            pedal_level: 0.0,
            rider_noise_nm: 0.0,
            was_stopped: true,
        }
    }
}

/// The rider's inputs during one step.
struct Effort {
    command: Command,
    accel: f64,
    cadence_rpm: f64,
    crank_rate: f64,
    level_rate: f64,
}

/// The lateral motion at an instant, paper's axes: roll, steer, their rates and accelerations.
#[derive(Clone, Copy)]
struct LateralNow {
    phi: [f64; 3],
    delta: [f64; 3],
}

/// The rear frame's motion at an instant.
struct FrameNow {
    lateral: LateralNow,
    pitch: [f64; 3],
    pitch_now: PitchNow,
    gamma: f64,
    yaw_rate: f64,
    specific_force_ref: Vec3,
    omega: Vec3,
    alpha: Vec3,
}

impl Physics {
    /// The rider's plan and effort for the step starting at `t` on a slope of `slope` rad.
    fn effort(&mut self, t: f64, slope: f64) -> Effort {
        let dt = self.dt;
        let m = &mut self.motion;
        let brakings_before = self.planner.brakings.len();
        let command = self.planner.step(t, m.speed, slope, dt);
        let mut accel = command.acceleration_mps2;
        if m.speed <= 0.0 && accel < 0.0 {
            accel = 0.0;
        }
        // Braking bookkeeping for "while turning".
        if self.planner.brakings.len() > brakings_before {
            let (start, sum, rows) = self.open_braking.take().unwrap_or((m.heading, 0.0, 0));
            self.braking_turns
                .push(turn_measure(m.heading, start, sum, rows));
        }
        if self.planner.braking_in_progress() && self.open_braking.is_none() {
            self.open_braking = Some((m.heading, 0.0, 0));
        }
        // Cadence.
        let pedal_target = if command.pedalling { 1.0 } else { 0.0 };
        m.pedal_level += (pedal_target - m.pedal_level) * (dt / 0.5).min(1.0);
        let level_rate = (pedal_target - m.pedal_level) / 0.5;
        let cadence_rpm = if command.pedalling {
            preferred_cadence_rpm(m.speed.max(1.0), self.bike.rider.cadence_offset_rpm)
        } else {
            0.0
        };
        let crank_rate = cadence_rpm / 60.0 * std::f64::consts::TAU;
        // Balance mode with hysteresis.
        if m.balancing && m.speed < WALK_SPEED_MPS {
            m.balancing = false;
        } else if !m.balancing && m.speed >= BALANCE_SPEED_MPS {
            m.balancing = true;
        }
        if m.speed <= 0.0 && !m.was_stopped {
            m.foot_lean = self.plan_rng.sign() * self.plan_rng.uniform(1.0, 5.0_f64).to_radians();
        }
        m.was_stopped = m.speed <= 0.0;
        // Rider's steering noise (Ornstein–Uhlenbeck, 0.5 s).
        let rho = (-dt / 0.5).exp();
        m.rider_noise_nm =
            rho * m.rider_noise_nm + (1.0 - rho * rho).sqrt() * self.rider_rng.gaussian(0.03);
        Effort {
            command,
            accel,
            cadence_rpm,
            crank_rate,
            level_rate,
        }
    }

    /// The lateral dynamics' inputs for the step.
    fn lateral_inputs(&self, effort: &Effort) -> LateralInputs {
        let m = &self.motion;
        let rider = &self.bike.rider;
        let speed = m.speed;
        // Pedalling sway grows at low speed, the steering part much more (Kooijman et al.).
        let speed_factor = (3.0 / speed.max(BALANCE_SPEED_MPS)).min(2.0) + 0.3;
        let steer_factor = (1.4 * (6.0 / speed.max(BALANCE_SPEED_MPS)).powf(1.6)).min(8.0);
        let law = self.bike.gain_schedule.law_at(speed.max(BALANCE_SPEED_MPS));
        let mean_speed = (speed + 0.5 * effort.accel * self.dt).max(0.0);
        // The rider-driven sway replaces the pedalling torques.
        let torque_level = if self.bike.sway.is_some() {
            0.0
        } else {
            m.pedal_level
        };
        LateralInputs {
            law,
            lean_reference_rad: effort.command.lean_reference_rad,
            crank0_rad: m.crank,
            crank_rate_rps: effort.crank_rate,
            pedal_roll_nm: torque_level * rider.pedal_roll_base_nm * speed_factor,
            pedal_steer_nm: torque_level * rider.pedal_steer_base_nm * steer_factor,
            pedal_roll_phase: rider.pedal_roll_phase,
            pedal_steer_phase: rider.pedal_steer_phase,
            noise_steer_nm: m.rider_noise_nm,
            ..LateralInputs::new(&self.bike.lateral_model, mean_speed)
        }
    }

    fn walking_target(&self, command: &Command) -> f64 {
        if command.foot_down || self.motion.speed <= 0.0 {
            self.motion.foot_lean
        } else {
            0.0
        }
    }

    /// Roll and steer now (dynamics plus the rider-driven sway), for crank angle `crank`.
    fn lateral_now(&self, lateral: &Lateral, rate: &Lateral, crank: f64, e: &Effort) -> LateralNow {
        let mut now = LateralNow {
            phi: [lateral[0], lateral[2], rate[2]],
            delta: [lateral[1], lateral[3], rate[3]],
        };
        if let Some(sway) = &self.bike.sway {
            let b = &self.bike.bicycle;
            let geometry = (b.wheelbase_m, b.trail_m, b.steer_axis_tilt_rad);
            let amplitude = sway.steer_amplitude_rad(self.motion.speed, e.crank_rate, geometry);
            let level = self.motion.pedal_level;
            let (roll, steer) = sway.at(crank, e.crank_rate, level, e.level_rate, amplitude);
            for i in 0..3 {
                now.phi[i] += roll[i];
                now.delta[i] += steer[i];
            }
        }
        now
    }

    /// The rear frame's motion at the start of the step, on a road of slope angle `slope` (rad,
    /// and its derivatives along the distance).
    fn frame_now(&mut self, effort: &Effort, inputs: &LateralInputs, slope: [f64; 3]) -> FrameNow {
        let m = &self.motion;
        let (speed, accel) = (m.speed, effort.accel);
        let [slope, slope_rate_per_m, slope_acc_per_m2] = slope;
        let lateral_rate = if m.balancing {
            inputs.derivative(0.0, &m.lateral)
        } else {
            walking_derivative(&m.lateral, self.walking_target(&effort.command))
        };
        let pitch_now = self.pitch.now(PitchDrive {
            braking: effort.command.braking,
            accel_mps2: accel,
            crank_rad: m.crank,
            crank_rate_rps: effort.crank_rate,
            level: m.pedal_level,
            distance_m: m.distance,
            speed_mps: speed,
        });
        let gamma = slope;
        let gamma_rate = slope_rate_per_m * speed;
        let gamma_acc = slope_acc_per_m2 * speed * speed + slope_rate_per_m * accel;
        let pitch = pitch_now.pitch([gamma, gamma_rate, gamma_acc]);
        let lateral = self.lateral_now(&m.lateral, &lateral_rate, m.crank, effort);
        let [phi, dphi, ddphi] = lateral.phi;
        let [delta, ddelta, dddelta] = lateral.delta;
        // Heading (ISO: turning right is negative).
        let bicycle = &self.bike.bicycle;
        let yaw_rate = -bicycle.yaw_rate_rps(speed, delta, ddelta);
        let yaw_acc = -(accel * delta + speed * ddelta + bicycle.trail_m * dddelta) * self.cos_l
            / bicycle.wheelbase_m;
        if let Some((_, sum, rows)) = self.open_braking.as_mut() {
            *sum += yaw_rate.abs();
            *rows += 1;
        }
        // Kinematics of the rear frame.
        let heading = m.heading;
        let body = Rotation3::from_euler_angles(phi, pitch[0], heading);
        let (sp, cp) = heading.sin_cos();
        let (sg, cg) = gamma.sin_cos();
        let accel_world = Vec3::new(cp * cg, sp * cg, sg) * accel
            + Vec3::new(-sp * cg, cp * cg, 0.0) * (speed * yaw_rate)
            + Vec3::new(-cp * sg, -sp * sg, cg) * (speed * gamma_rate);
        let specific_force_ref = transpose_times(&body, &(accel_world + Vec3::new(0.0, 0.0, G)));
        let (omega, alpha) = body_rates([phi, dphi, ddphi], pitch, yaw_rate, yaw_acc);
        FrameNow {
            lateral,
            pitch,
            pitch_now,
            gamma,
            yaw_rate,
            specific_force_ref,
            omega,
            alpha,
        }
    }

    /// The sensor's mounting, position and error-free readings (bike frame) at the step's start.
    fn sensor_now(&mut self, t: f64, frame: &FrameNow) -> (Rotation3<f64>, Vec3, Vec3, Vec3) {
        let m = &self.motion;
        let [delta, ddelta, dddelta] = frame.lateral.delta;
        // The sensor's mounting now (ISO steer = −paper steer).
        let (mount_now, extra_rate) = self.mount_motion.step(t, self.dt, m.speed, -delta, -ddelta);
        // Road vibration.
        let circumference = self.bike.circumference_m;
        let wheel_phase = m.distance / circumference * std::f64::consts::TAU;
        let (vibration, vibration_rate_dps) =
            self.vibration
                .sample(m.speed, wheel_phase, &mut self.vibration_rng);
        let (omega, alpha) = (frame.omega, frame.alpha);
        let (specific_force_bf, lever_arm) = match &self.bike.handlebar {
            None => {
                let r = self.bike.lever_arm;
                let f = frame.specific_force_ref
                    + alpha.cross(&r)
                    + omega.cross(&omega.cross(&r))
                    + vibration;
                (f, r)
            }
            Some(offset) => {
                let swing = offset.swing([-delta, -ddelta, -dddelta]);
                let r = swing.position_m;
                let f = frame.specific_force_ref
                    + alpha.cross(&r)
                    + omega.cross(&omega.cross(&r))
                    + swing.acceleration_mps2
                    + 2.0 * omega.cross(&swing.velocity_mps)
                    + vibration;
                (f, r)
            }
        };
        let angular_rate_bf_dps = (omega + extra_rate).map(f64::to_degrees) + vibration_rate_dps;
        (mount_now, specific_force_bf, angular_rate_bf_dps, lever_arm)
    }
}

impl Physics {
    /// One step from `t = j·dt`: the state and the sensor's true motion at `t`, then the bike
    /// advanced to `t + dt`. `want_state` fills [`Step::state`].
    pub fn step(&mut self, j: usize, want_state: bool) -> Step {
        let t = j as f64 * self.dt;
        let slope = self
            .grade
            .slope_angle_with_derivatives(self.motion.distance);
        let effort = self.effort(t, slope[0]);
        let inputs = self.lateral_inputs(&effort);
        let frame = self.frame_now(&effort, &inputs, slope);
        let (mount, specific_force_bf, angular_rate_bf_dps, lever_arm) = self.sensor_now(t, &frame);
        let before = self.snapshot(t, &effort, &frame);
        let state = want_state.then(|| {
            let rows = |v: Vec3| [v.x, v.y, v.z];
            super::RideState {
                specific_force_bf_mps2: rows(specific_force_bf),
                angular_rate_bf_dps: rows(angular_rate_bf_dps),
                rotation_sf_to_bf: crate::frame::rows(&mount),
                lever_arm_bf_m: rows(lever_arm),
                ..before
            }
        });
        let crank_before = self.motion.crank;
        let distance_before = self.motion.distance;
        let horizontal_speed_mps = self.motion.speed * frame.gamma.cos();
        self.advance(&effort, &inputs, &frame);
        Step {
            t,
            specific_force_bf,
            angular_rate_bf_dps,
            mount,
            distance_m: [distance_before, self.motion.distance],
            crank_rad: [crank_before, self.motion.crank],
            altitude_end_m: self.bike.start_altitude_m + self.motion.position.z,
            horizontal_speed_mps,
            state,
        }
    }

    /// The state at the step's start, without the sensor's readings.
    fn snapshot(&self, t: f64, effort: &Effort, frame: &FrameNow) -> super::RideState {
        let m = &self.motion;
        super::RideState {
            time_s: t,
            speed_mps: m.speed,
            acceleration_mps2: effort.accel,
            distance_m: m.distance,
            grade: frame.gamma.tan(),
            altitude_m: self.bike.start_altitude_m + m.position.z,
            position_m: [m.position.x, m.position.y, m.position.z],
            lean_reference_rad: effort.command.lean_reference_rad,
            roll_rad: frame.lateral.phi[0],
            roll_rate_rps: frame.lateral.phi[1],
            steer_rad: -frame.lateral.delta[0],
            heading_rad: m.heading,
            yaw_rate_rps: frame.yaw_rate,
            pitch_rad: frame.pitch[0],
            fork_dip_rad: frame.pitch_now.fork_dip_rad,
            pedalling: effort.command.pedalling,
            braking: effort.command.braking,
            cadence_rpm: effort.cadence_rpm,
            crank_angle_rad: m.crank,
            specific_force_bf_mps2: [0.0; 3],
            angular_rate_bf_dps: [0.0; 3],
            rotation_sf_to_bf: [[0.0; 3]; 3],
            lever_arm_bf_m: [0.0; 3],
        }
    }

    /// Advances the bike from `t` to `t + dt`.
    fn advance(&mut self, effort: &Effort, inputs: &LateralInputs, frame: &FrameNow) {
        let (dt, n_sub) = (self.dt, self.n_sub);
        let h = dt / n_sub as f64;
        let walking_target = self.walking_target(&effort.command);
        let m = &mut self.motion;
        if m.balancing {
            for j in 0..n_sub {
                m.lateral = inputs.rk4(j as f64 * h, h, &m.lateral);
            }
        } else {
            for _ in 0..n_sub {
                let d = walking_derivative(&m.lateral, walking_target);
                m.lateral = std::array::from_fn(|i| m.lateral[i] + h * d[i]);
            }
        }
        self.pitch.advance(&frame.pitch_now, n_sub, h);
        let (speed, accel) = (m.speed, effort.accel);
        let new_speed = (speed + accel * dt).clamp(0.0, TOP_SPEED_MPS);
        m.distance += 0.5 * (speed + new_speed) * dt;
        let crank_after = m.crank + effort.crank_rate * dt;
        let steer_after = if self.bike.sway.is_some() {
            let now = self.lateral_now(&self.motion.lateral, &[0.0; 4], crank_after, effort);
            (now.delta[0], now.delta[1])
        } else {
            (self.motion.lateral[1], self.motion.lateral[3])
        };
        let yaw_after = self
            .bike
            .bicycle
            .yaw_rate_rps(new_speed, steer_after.0, steer_after.1);
        let m = &mut self.motion;
        let (sp, cp) = m.heading.sin_cos();
        let (sg, cg) = frame.gamma.sin_cos();
        m.heading += dt * 0.5 * (frame.yaw_rate - yaw_after);
        m.heading = (m.heading + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU)
            - std::f64::consts::PI;
        let new_gamma = self.grade.grade(m.distance).atan();
        let velocity_before = Vec3::new(cp * cg, sp * cg, sg) * speed;
        let velocity_after = Vec3::new(
            m.heading.cos() * new_gamma.cos(),
            m.heading.sin() * new_gamma.cos(),
            new_gamma.sin(),
        ) * new_speed;
        m.position += (velocity_before + velocity_after) * (0.5 * dt);
        m.speed = new_speed;
        m.crank = crank_after;
    }

    /// The ride's end: closes an open braking and returns the braking events as ridden.
    pub fn finish(&mut self, end_t: f64) -> Vec<super::BrakingTruth> {
        self.planner.finish(end_t, self.motion.speed);
        if let Some((start, sum, rows)) = self.open_braking.take() {
            self.braking_turns
                .push(turn_measure(self.motion.heading, start, sum, rows));
        }
        let turns = &self.braking_turns;
        self.planner
            .brakings
            .iter()
            .enumerate()
            .filter(|(_, b)| b.end_s > b.start_s)
            .map(|(i, b)| {
                let (heading_change, mean_yaw_rate) = turns.get(i).copied().unwrap_or((0.0, 0.0));
                super::BrakingTruth {
                    start_s: b.start_s,
                    end_s: b.end_s,
                    mean_deceleration_mps2: (b.start_speed_mps - b.end_speed_mps)
                        / (b.end_s - b.start_s),
                    start_speed_mps: b.start_speed_mps,
                    came_to_stop: b.came_to_stop,
                    while_turning: b.planned_while_turning
                        || heading_change > 15.0_f64.to_radians()
                        || mean_yaw_rate > 5.0_f64.to_radians(),
                }
            })
            .collect()
    }

    /// The lever arm at straight-ahead steering, bike frame, m.
    pub fn lever_arm_bf_m(&self) -> Vec3 {
        match &self.bike.handlebar {
            Some(offset) => offset.swing([0.0; 3]).position_m,
            None => self.bike.lever_arm,
        }
    }

    /// Whether the bike has a suspension fork (the scenario's, or the model set's).
    pub fn has_fork(&self) -> bool {
        self.bike.rider.fork_dip_per_mps2 > 0.0
    }

    /// The altitude at the start, m.
    pub fn start_altitude_m(&self) -> f64 {
        self.bike.start_altitude_m
    }
}

/// (|heading change|, mean |yaw rate|) of a braking manoeuvre, rad and rad/s.
fn turn_measure(heading: f64, heading_start: f64, yaw_sum: f64, rows: usize) -> (f64, f64) {
    let change = (heading - heading_start + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU)
        - std::f64::consts::PI;
    (change.abs(), yaw_sum / rows.max(1) as f64)
}
