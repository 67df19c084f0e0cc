//! Pitch of the rear frame beyond the road's slope: the suspension fork (dip under braking, bob
//! with pedalling) and, in the compliant model ([`super::models::PitchModel::Compliant`]), tyre
//! and frame compliance under deceleration and road unevenness under the two wheels.

use super::rng::Rng;

/// The fork's spring: natural frequency, rad/s, and damping ratio.
const FORK_SPRING: (f64, f64) = (12.0, 0.6);
/// The compliance spring (tyres, frame, rider): natural frequency, rad/s (2.4 Hz), damping ratio.
const COMPLIANCE_SPRING: (f64, f64) = (15.0, 0.7);
/// The fork dips at most this far, rad.
const MAX_FORK_DIP_RAD: f64 = 3.5 * std::f64::consts::PI / 180.0;

/// Angle, rate and acceleration, rad, rad/s, rad/s².
pub(crate) type Motion = [f64; 3];

/// A damped spring pulled toward a target: [angle, rate].
#[derive(Debug, Clone, Copy, Default)]
struct Spring {
    state: [f64; 2],
}

impl Spring {
    fn acceleration(&self, (omega, zeta): (f64, f64), target: f64) -> f64 {
        omega * omega * (target - self.state[0]) - 2.0 * zeta * omega * self.state[1]
    }

    /// Semi-implicit Euler over `steps` steps of `h` s.
    fn advance(&mut self, spring: (f64, f64), target: f64, steps: usize, h: f64) {
        for _ in 0..steps {
            let acc = self.acceleration(spring, target);
            self.state[1] += h * acc;
            self.state[0] += h * self.state[1];
        }
    }
}

/// Road unevenness as a height profile along the distance: a sum of sinusoids.
#[derive(Debug, Clone)]
struct Unevenness {
    /// (amplitude m, wavenumber rad/m, phase rad).
    components: Vec<(f64, f64, f64)>,
}

impl Unevenness {
    fn draw(rng: &mut Rng) -> Self {
        let n = 1 + (rng.uniform01() * 3.0) as usize;
        let total = rng.uniform(0.002, 0.006);
        let components = (0..n)
            .map(|_| {
                let wavelength = rng.uniform(3.0, 15.0);
                (
                    total / n as f64,
                    std::f64::consts::TAU / wavelength,
                    rng.uniform(0.0, std::f64::consts::TAU),
                )
            })
            .collect();
        Unevenness { components }
    }

    /// Height and its first two derivatives along the distance.
    fn at(&self, s: f64) -> [f64; 3] {
        self.components.iter().fold([0.0; 3], |acc, &(a, k, p)| {
            let (sn, cs) = (k * s + p).sin_cos();
            [
                acc[0] + a * sn,
                acc[1] + a * k * cs,
                acc[2] - a * k * k * sn,
            ]
        })
    }
}

/// The pitch state of one ride.
#[derive(Debug, Clone)]
pub(crate) struct Pitch {
    fork_dip_per_mps2: f64,
    fork_bob_rad: f64,
    fork: Spring,
    compliance: Option<(f64, Spring)>,
    unevenness: Option<Unevenness>,
    wheelbase_m: f64,
}

/// The pitch contributions at one instant (nose-down positive).
#[derive(Debug, Clone, Copy)]
pub(crate) struct PitchNow {
    /// Fork dip plus bob, rad.
    pub fork_dip_rad: f64,
    /// The dip's and the bob's rates, rad/s.
    rates: [f64; 2],
    /// The dip's and the bob's accelerations, rad/s².
    accelerations: [f64; 2],
    /// Compliance and unevenness (`None` in the road-following model).
    pub extra: Option<Motion>,
    fork_target_rad: f64,
    compliance_target_rad: f64,
}

impl Pitch {
    /// A road-following frame with a fork of the given stiffness (0 = rigid fork).
    pub fn new(fork_dip_per_mps2: f64, fork_bob_rad: f64, wheelbase_m: f64) -> Self {
        Pitch {
            fork_dip_per_mps2,
            fork_bob_rad,
            fork: Spring::default(),
            compliance: None,
            unevenness: None,
            wheelbase_m,
        }
    }

    /// Adds the compliant model, drawn from `rng`; returns the compliance, rad per m/s².
    pub fn with_compliance(mut self, rng: &mut Rng) -> (Self, f64) {
        let per_mps2 = rng.uniform(0.1, 0.4_f64).to_radians();
        self.compliance = Some((per_mps2, Spring::default()));
        self.unevenness = Some(Unevenness::draw(rng));
        (self, per_mps2)
    }

    /// The pitch at an instant: braking (`braking`) at `accel_mps2`, crank at `crank_rad` turning
    /// at `crank_rate_rps`, pedalling level `level`, at `distance_m` and `speed_mps`.
    pub fn now(&self, drive: PitchDrive) -> PitchNow {
        let PitchDrive {
            braking,
            accel_mps2: accel,
            crank_rad: crank,
            crank_rate_rps: crank_rate,
            level,
            distance_m,
            speed_mps,
        } = drive;
        let bob_phase = 2.0 * crank;
        let bob = level * self.fork_bob_rad * bob_phase.sin();
        let bob_rate = level * self.fork_bob_rad * 2.0 * crank_rate * bob_phase.cos();
        let bob_acc = -level * self.fork_bob_rad * 4.0 * crank_rate * crank_rate * bob_phase.sin();
        let fork_target_rad = if braking {
            (self.fork_dip_per_mps2 * (-accel).max(0.0)).min(MAX_FORK_DIP_RAD)
        } else {
            0.0
        };
        let dip_acc = self.fork.acceleration(FORK_SPRING, fork_target_rad);
        let [dip, dip_rate] = self.fork.state;
        let compliance_target_rad = self.compliance.map_or(0.0, |(k, _)| -k * accel);
        let extra = self.compliance.map(|(_, spring)| {
            let acc = spring.acceleration(COMPLIANCE_SPRING, compliance_target_rad);
            let [c, c_rate] = spring.state;
            let [b, b_rate, b_acc] = self.unevenness_pitch(distance_m, speed_mps, accel);
            [c + b, c_rate + b_rate, acc + b_acc]
        });
        PitchNow {
            fork_dip_rad: dip + bob,
            rates: [dip_rate, bob_rate],
            accelerations: [dip_acc, bob_acc],
            extra,
            fork_target_rad,
            compliance_target_rad,
        }
    }

    /// Nose-down pitch from the height difference under the wheels, `(h(s) − h(s + w)) / w`.
    fn unevenness_pitch(&self, s: f64, v: f64, a: f64) -> Motion {
        let Some(road) = &self.unevenness else {
            return [0.0; 3];
        };
        let (rear, front) = (road.at(s), road.at(s + self.wheelbase_m));
        let w = self.wheelbase_m;
        [
            (rear[0] - front[0]) / w,
            v * (rear[1] - front[1]) / w,
            (v * v * (rear[2] - front[2]) + a * (rear[1] - front[1])) / w,
        ]
    }

    /// Advances the springs toward the targets of `now` over `steps` steps of `h` s.
    pub fn advance(&mut self, now: &PitchNow, steps: usize, h: f64) {
        self.fork
            .advance(FORK_SPRING, now.fork_target_rad, steps, h);
        if let Some((_, spring)) = self.compliance.as_mut() {
            spring.advance(COMPLIANCE_SPRING, now.compliance_target_rad, steps, h);
        }
    }
}

impl PitchNow {
    /// The frame's pitch (nose-down positive) on a road of slope `gamma` (angle, rate,
    /// acceleration): `−γ + fork + extra`.
    pub fn pitch(&self, gamma: Motion) -> Motion {
        let mut pitch = [
            -gamma[0] + self.fork_dip_rad,
            -gamma[1] + self.rates[0] + self.rates[1],
            -gamma[2] + self.accelerations[0] + self.accelerations[1],
        ];
        if let Some(extra) = self.extra {
            for (p, e) in pitch.iter_mut().zip(extra) {
                *p += e;
            }
        }
        pitch
    }
}

/// What drives the pitch at an instant.
#[derive(Debug, Clone, Copy)]
pub(crate) struct PitchDrive {
    pub braking: bool,
    pub accel_mps2: f64,
    pub crank_rad: f64,
    pub crank_rate_rps: f64,
    pub level: f64,
    pub distance_m: f64,
    pub speed_mps: f64,
}
