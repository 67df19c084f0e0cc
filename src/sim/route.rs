//! The rider's plan: stops, ride-offs, cruising, coasting, braking and bends.

pub use super::grade::GradeProfile;
use super::rng::Rng;
use super::scenario::Scenario;

/// What the rider does during one sample interval.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Command {
    /// Longitudinal acceleration along the road, m/s².
    pub acceleration_mps2: f64,
    /// Pedalling (crank turning).
    pub pedalling: bool,
    /// Braking.
    pub braking: bool,
    /// Standing with a foot down, or about to (braking to a stop at walking speed).
    pub foot_down: bool,
    /// Desired lean, rad, paper's sign (positive = lean right, for a right bend).
    pub lean_reference_rad: f64,
}

/// One braking manoeuvre as planned and as it came out.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BrakingRecord {
    /// Start, s.
    pub start_s: f64,
    /// End, s.
    pub end_s: f64,
    /// Speed at the start, m/s.
    pub start_speed_mps: f64,
    /// Speed at the end, m/s.
    pub end_speed_mps: f64,
    /// Ended at standstill.
    pub came_to_stop: bool,
    /// Planned together with a bend.
    pub planned_while_turning: bool,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Phase {
    Stopped {
        until_s: f64,
    },
    RideOff {
        target_mps: f64,
        acceleration_mps2: f64,
    },
    Cruise {
        until_s: f64,
        target_mps: f64,
    },
    Coast {
        until_s: f64,
        then_brake: bool,
        to_stop: bool,
    },
    Brake {
        started_s: f64,
        deceleration_mps2: f64,
        to_speed_mps: f64,
    },
}

#[derive(Debug, Clone, Copy)]
struct Bend {
    start_s: f64,
    duration_s: f64,
    peak_lean_rad: f64,
}

/// The rider's longitudinal and turning plan, advanced sample by sample.
#[derive(Debug, Clone)]
pub struct Planner {
    scenario: std::rc::Rc<Scenario>,
    rng: Rng,
    phase: Phase,
    bend: Option<Bend>,
    junction_turn_pending: bool,
    wander_mps: f64,
    open_braking: Option<BrakingRecord>,
    /// Braking manoeuvres so far.
    pub brakings: Vec<BrakingRecord>,
}

const G: f64 = crate::frame::STANDARD_GRAVITY_MPS2;

impl Planner {
    /// A plan that starts at a standstill.
    pub fn new(scenario: &Scenario, mut rng: Rng) -> Self {
        let until_s = rng.uniform(2.0, 5.0);
        Planner {
            scenario: std::rc::Rc::new(scenario.clone()),
            rng,
            phase: Phase::Stopped { until_s },
            bend: None,
            junction_turn_pending: false,
            wander_mps: 0.0,
            open_braking: None,
            brakings: Vec::new(),
        }
    }

    fn cruise_target(&mut self) -> f64 {
        self.rng.in_range(self.scenario.cruise_speed_mps).max(2.0)
    }

    fn start_bend(&mut self, t: f64, speed_mps: f64, lean_range_deg: [f64; 2], duration: [f64; 2]) {
        let max = self.scenario.max_turn_lean_deg.max(1.0);
        let lean_deg = self
            .rng
            .uniform(lean_range_deg[0].min(max), lean_range_deg[1].min(max));
        // A bend of a sensible radius: no tighter than 3 m.
        let radius_limit = (speed_mps * speed_mps / (3.0 * G)).atan().to_degrees();
        let lean = lean_deg.min(radius_limit.max(2.0)).to_radians() * self.rng.sign();
        self.bend = Some(Bend {
            start_s: t,
            duration_s: self.rng.in_range(duration),
            peak_lean_rad: lean,
        });
    }

    fn start_braking(&mut self, t: f64, v: f64, to_stop: bool, turning: bool) {
        let s = &self.scenario;
        let deceleration = if !s.usable_braking && !turning {
            self.rng.uniform(0.2, 0.45)
        } else if s.usable_braking && self.rng.chance(s.hard_braking_probability) {
            self.rng.uniform(4.0, 6.0)
        } else {
            self.rng.in_range(s.braking_deceleration_mps2)
        };
        let to_speed = if to_stop {
            0.0
        } else {
            v * self.rng.uniform(0.3, 0.7)
        };
        if turning {
            self.start_bend(t, v, [6.0, 15.0], [3.0, 6.0]);
        } else {
            self.bend = None;
        }
        self.phase = Phase::Brake {
            started_s: t,
            deceleration_mps2: deceleration,
            to_speed_mps: to_speed,
        };
        self.open_braking = Some(BrakingRecord {
            start_s: t,
            end_s: t,
            start_speed_mps: v,
            end_speed_mps: v,
            came_to_stop: false,
            planned_while_turning: turning,
        });
    }

    fn finish_braking(&mut self, t: f64, v: f64) {
        if let Some(mut record) = self.open_braking.take() {
            record.end_s = t;
            record.end_speed_mps = v;
            record.came_to_stop = v <= 0.0;
            self.brakings.push(record);
        }
    }

    /// The command for the interval starting at `t` (s), at speed `v` (m/s), on a slope of
    /// `slope_rad`, for a step of `dt` s.
    pub fn step(&mut self, t: f64, v: f64, slope_rad: f64, dt: f64) -> Command {
        // Slow wander of the cruising speed (Ornstein–Uhlenbeck, 10 s).
        let rho = (-dt / 10.0).exp();
        self.wander_mps = rho * self.wander_mps
            + (1.0 - rho * rho).sqrt() * self.rng.gaussian(self.scenario.speed_wander_mps);
        let resistance = 0.04 + 0.003 * v * v + G * slope_rad.sin();
        let mut command = Command {
            acceleration_mps2: 0.0,
            pedalling: false,
            braking: false,
            foot_down: false,
            lean_reference_rad: 0.0,
        };
        match self.phase {
            Phase::Stopped { until_s } => self.stopped(t, until_s, &mut command),
            Phase::RideOff {
                target_mps,
                acceleration_mps2,
            } => self.ride_off(t, v, target_mps, acceleration_mps2, &mut command),
            Phase::Cruise {
                until_s,
                target_mps,
            } => self.cruise(t, v, dt, (until_s, target_mps), &mut command),
            Phase::Coast {
                until_s,
                then_brake,
                to_stop,
            } => {
                command.acceleration_mps2 = -resistance;
                self.coast(t, v, (until_s, then_brake, to_stop), &mut command);
            }
            Phase::Brake {
                started_s,
                deceleration_mps2,
                to_speed_mps,
            } => self.brake(
                t,
                v,
                (started_s, deceleration_mps2, to_speed_mps),
                &mut command,
            ),
        }
        self.lean_for_bend(t, &mut command);
        command
    }

    fn stopped(&mut self, t: f64, until_s: f64, command: &mut Command) {
        command.foot_down = true;
        if t >= until_s {
            let target = self.cruise_target();
            self.phase = Phase::RideOff {
                target_mps: target,
                acceleration_mps2: self.rng.uniform(0.8, 1.6),
            };
            self.junction_turn_pending = self.rng.chance(0.4);
        }
    }

    fn ride_off(&mut self, t: f64, v: f64, target_mps: f64, accel: f64, command: &mut Command) {
        command.pedalling = true;
        command.acceleration_mps2 = accel.min(0.3 + (target_mps - v).max(0.0));
        if self.junction_turn_pending && v > 2.5 && self.bend.is_none() {
            self.junction_turn_pending = false;
            self.start_bend(t, v, [8.0, 16.0], [3.0, 5.0]);
        }
        if v >= 0.9 * target_mps {
            let until_s = t + self.rng.in_range(self.scenario.cruise_duration_s);
            self.phase = Phase::Cruise {
                until_s,
                target_mps,
            };
        }
    }

    fn cruise(&mut self, t: f64, v: f64, dt: f64, phase: (f64, f64), command: &mut Command) {
        let (until_s, target_mps) = phase;
        let s = std::rc::Rc::clone(&self.scenario);
        command.pedalling = true;
        let target = (target_mps + self.wander_mps).clamp(1.8, 11.5);
        command.acceleration_mps2 = ((target - v) / 3.0).clamp(-0.5, 1.0);
        if self.bend.is_none() && self.rng.chance(s.turns_per_minute / 60.0 * dt) {
            self.start_bend(t, v, [3.0, 18.0], [3.0, 8.0]);
        }
        if t < until_s || self.bend.is_some() {
            return;
        }
        let to_stop = self.rng.chance(s.stop_probability);
        let turning = self.rng.chance(s.braking_while_turning_probability);
        if !s.usable_braking {
            self.phase = Phase::Coast {
                until_s: t + 1e9,
                then_brake: true,
                to_stop: true,
            };
            if turning {
                self.start_braking(t, v, false, true);
            }
        } else if self.rng.chance(s.coast_probability) {
            self.phase = Phase::Coast {
                until_s: t + self.rng.uniform(2.0, 6.0),
                then_brake: !self.rng.chance(0.15),
                to_stop,
            };
        } else {
            self.start_braking(t, v, to_stop, turning);
        }
    }

    fn coast(&mut self, t: f64, v: f64, phase: (f64, bool, bool), command: &mut Command) {
        let (until_s, then_brake, to_stop) = phase;
        if !self.scenario.usable_braking {
            command.acceleration_mps2 = command.acceleration_mps2.min(-0.15);
        }
        if t >= until_s || v < 1.6 {
            if then_brake {
                self.start_braking(t, v, to_stop || v < 1.6, false);
            } else {
                let until_s = t + self.rng.in_range(self.scenario.cruise_duration_s);
                let target_mps = self.cruise_target();
                self.phase = Phase::Cruise {
                    until_s,
                    target_mps,
                };
            }
        }
    }

    fn brake(&mut self, t: f64, v: f64, phase: (f64, f64, f64), command: &mut Command) {
        let (started_s, deceleration_mps2, to_speed_mps) = phase;
        command.braking = true;
        let ramp = ((t - started_s) / 0.4).clamp(0.0, 1.0);
        command.acceleration_mps2 = -deceleration_mps2 * ramp;
        command.foot_down = to_speed_mps <= 0.0 && v < 1.5;
        if to_speed_mps <= 0.0 && v <= 0.0 {
            self.finish_braking(t, 0.0);
            let until_s = t + self.rng.in_range(self.scenario.stop_duration_s);
            self.phase = Phase::Stopped { until_s };
            self.bend = None;
            command.acceleration_mps2 = 0.0;
            command.braking = false;
        } else if to_speed_mps > 0.0 && v <= to_speed_mps {
            self.finish_braking(t, v);
            let until_s = t + self.rng.in_range(self.scenario.cruise_duration_s);
            let target_mps = self.cruise_target();
            self.phase = if self.scenario.usable_braking {
                Phase::Cruise {
                    until_s,
                    target_mps,
                }
            } else {
                // Without usable braking, slowing down continues by coasting.
                Phase::Coast {
                    until_s: t + 1e9,
                    then_brake: true,
                    to_stop: true,
                }
            };
        }
    }

    fn lean_for_bend(&mut self, t: f64, command: &mut Command) {
        if let Some(bend) = self.bend {
            let x = (t - bend.start_s) / bend.duration_s;
            if x >= 1.0 {
                self.bend = None;
            } else if x >= 0.0 {
                command.lean_reference_rad =
                    bend.peak_lean_rad * (std::f64::consts::PI * x).sin().powi(2);
            }
        }
    }

    /// Whether a braking manoeuvre has started and not yet ended.
    pub fn braking_in_progress(&self) -> bool {
        self.open_braking.is_some()
    }

    /// Closes a braking still open at the end of the ride.
    pub fn finish(&mut self, t: f64, v: f64) {
        self.finish_braking(t, v);
    }
}
