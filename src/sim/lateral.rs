//! The lateral model: the benchmark bicycle's roll and steer (paper's axes), driven by the rider's
//! steer torque, pedalling torques and steering noise, integrated with RK4; and the kinematic
//! settling used below balance speed (walking, standing with a foot down).

use super::bicycle::BenchmarkMatrices;
use super::rider::SteerLaw;

/// Lateral state (paper's axes): roll, steer, roll rate, steer rate.
pub(crate) type Lateral = [f64; 4];

pub(crate) struct LateralInputs {
    /// M⁻¹(g K0 + v² K2) and M⁻¹ v C1 at the interval's mean speed, and M⁻¹ (plain arrays, so the
    /// inner loop is cheap even in debug builds).
    pub(crate) stiffness: [[f64; 2]; 2],
    pub(crate) damping: [[f64; 2]; 2],
    pub(crate) mass_inverse: [[f64; 2]; 2],
    pub(crate) law: Option<SteerLaw>,
    pub(crate) lean_reference_rad: f64,
    /// Crank angle at the start and its rate.
    pub(crate) crank0_rad: f64,
    pub(crate) crank_rate_rps: f64,
    /// Pedalling torque amplitudes (roll, steer), N·m, phases, rad.
    pub(crate) pedal_roll_nm: f64,
    pub(crate) pedal_steer_nm: f64,
    pub(crate) pedal_roll_phase: f64,
    pub(crate) pedal_steer_phase: f64,
    /// Rider's random steer torque (held over the interval), N·m.
    pub(crate) noise_steer_nm: f64,
}

/// M⁻¹ g K0, M⁻¹ K2, M⁻¹ C1 and M⁻¹ as plain arrays, computed once per ride.
pub(crate) struct LateralModel {
    gravity_stiffness: [[f64; 2]; 2],
    speed_stiffness: [[f64; 2]; 2],
    damping: [[f64; 2]; 2],
    mass_inverse: [[f64; 2]; 2],
}

impl LateralModel {
    pub(crate) fn new(bicycle: &BenchmarkMatrices) -> Self {
        let mi = bicycle.mass_inverse();
        LateralModel {
            gravity_stiffness: array2(&(mi * bicycle.stiffness_k0 * bicycle.gravity_mps2)),
            speed_stiffness: array2(&(mi * bicycle.stiffness_k2)),
            damping: array2(&(mi * bicycle.damping_c1)),
            mass_inverse: array2(&mi),
        }
    }
}

fn array2(m: &nalgebra::Matrix2<f64>) -> [[f64; 2]; 2] {
    [[m[(0, 0)], m[(0, 1)]], [m[(1, 0)], m[(1, 1)]]]
}

impl LateralInputs {
    pub(crate) fn new(model: &LateralModel, speed_mps: f64) -> Self {
        let v = speed_mps;
        let stiffness = std::array::from_fn(|i| {
            std::array::from_fn(|j| {
                model.gravity_stiffness[i][j] + v * v * model.speed_stiffness[i][j]
            })
        });
        let damping = std::array::from_fn(|i| std::array::from_fn(|j| v * model.damping[i][j]));
        LateralInputs {
            stiffness,
            damping,
            mass_inverse: model.mass_inverse,
            law: None,
            lean_reference_rad: 0.0,
            crank0_rad: 0.0,
            crank_rate_rps: 0.0,
            pedal_roll_nm: 0.0,
            pedal_steer_nm: 0.0,
            pedal_roll_phase: 0.0,
            pedal_steer_phase: 0.0,
            noise_steer_nm: 0.0,
        }
    }

    pub(crate) fn derivative(&self, tau: f64, x: &Lateral) -> Lateral {
        let crank = self.crank0_rad + self.crank_rate_rps * tau;
        let control = self
            .law
            .map(|law| law.steer_torque_nm(*x, self.lean_reference_rad))
            .unwrap_or(0.0);
        let t_roll = self.pedal_roll_nm * (crank + self.pedal_roll_phase).sin();
        let t_steer = control
            + self.pedal_steer_nm * (crank + self.pedal_steer_phase).sin()
            + self.noise_steer_nm;
        let (k, c, mi) = (&self.stiffness, &self.damping, &self.mass_inverse);
        let acc_roll = mi[0][0] * t_roll + mi[0][1] * t_steer
            - c[0][0] * x[2]
            - c[0][1] * x[3]
            - k[0][0] * x[0]
            - k[0][1] * x[1];
        let acc_steer = mi[1][0] * t_roll + mi[1][1] * t_steer
            - c[1][0] * x[2]
            - c[1][1] * x[3]
            - k[1][0] * x[0]
            - k[1][1] * x[1];
        [x[2], x[3], acc_roll, acc_steer]
    }

    pub(crate) fn rk4(&self, tau: f64, h: f64, x: &Lateral) -> Lateral {
        let add = |a: &Lateral, b: &Lateral, s: f64| -> Lateral {
            std::array::from_fn(|i| a[i] + s * b[i])
        };
        let k1 = self.derivative(tau, x);
        let k2 = self.derivative(tau + h / 2.0, &add(x, &k1, h / 2.0));
        let k3 = self.derivative(tau + h / 2.0, &add(x, &k2, h / 2.0));
        let k4 = self.derivative(tau + h, &add(x, &k3, h));
        std::array::from_fn(|i| x[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]))
    }
}

/// Below balance speed: roll settles to `roll_target` (a foot-down lean, or upright) and steer to
/// straight, as a critically damped second-order system.
pub(crate) fn walking_derivative(x: &Lateral, roll_target: f64) -> Lateral {
    // Second-order settling of roll to the target and of steer to straight (ω = 3 rad/s, ζ = 1).
    let w = 3.0;
    [
        x[2],
        x[3],
        w * w * (roll_target - x[0]) - 2.0 * w * x[2],
        w * w * (0.0 - x[1]) - 2.0 * w * x[3],
    ]
}
