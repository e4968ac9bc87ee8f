//! The reduced dynamic model of a differential-drive robot (SPEC S1, paper eq. 2-5).
//!
//! The plant answers "what is the derivative here"; [`Plant::rk4_zoh`] is the one integration
//! step of SPEC S2 (classical RK4 under a zero-order hold), shared by the simulator and the
//! firmware so that both integrate with the same function. [`Forcing`] is a disturbance term
//! that is a closed-form function of time (the paper's `tau_d` is a sum of them).

use crate::params::Valid;
use crate::Vec2;

/// Physical parameters of the robot (SPEC S1). Defaults are the paper's (section V).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RobotParams {
    /// Mass `m`, kg. Paper: 10.0.
    pub mass: f64,
    /// Moment of inertia `J` about the vertical axis through P0 (the axle midpoint), kg m^2.
    /// It contains the centre-of-mass term, so `J >= m d^2`. Paper: 0.75.
    pub inertia: f64,
    /// Distance `d` from P0 forward to the centre of mass, m. Paper: 0.17.
    pub com_offset: f64,
    /// Half track width `b` (P0 to each driving wheel), m. Paper: 0.22.
    pub half_track: f64,
    /// Wheel radius `r`, m. Paper: 0.05.
    pub wheel_radius: f64,
}

impl Default for RobotParams {
    fn default() -> Self {
        Self { mass: 10.0, inertia: 0.75, com_offset: 0.17, half_track: 0.22, wheel_radius: 0.05 }
    }
}

impl RobotParams {
    /// Wheel torques `(tau_r, tau_l)` (N m) to generalized forces `tau_bar = (force N, torque N m)`.
    #[inline]
    pub fn wheels_to_generalized(&self, wheels: Vec2) -> Vec2 {
        let r = self.wheel_radius;
        [(wheels[0] + wheels[1]) / r, self.half_track * (wheels[0] - wheels[1]) / r]
    }

    /// Generalized forces `tau_bar` to wheel torques `(tau_r, tau_l)`: the exact inverse of
    /// [`wheels_to_generalized`](Self::wheels_to_generalized).
    #[inline]
    pub fn generalized_to_wheels(&self, tau_bar: Vec2) -> Vec2 {
        let h = 0.5 * self.wheel_radius;
        let t2 = tau_bar[1] / self.half_track;
        [h * (tau_bar[0] + t2), h * (tau_bar[0] - t2)]
    }
}

crate::params! {
    /// Bounded friction of SPEC S1, the scenario's `[friction]`: `F_1 = c_v v + f_c tanh(v / s_v)`,
    /// `F_2 = c_w omega + t_c tanh(omega / s_w)`. Defaults are the paper scenario's.
    pub struct Friction {
        /// The viscous coefficient `c_v` on the forward channel (paper: 0.5).
        viscous_v: f64 = 0.5; "N s/m", Valid::NON_NEGATIVE;
        /// The Coulomb level `f_c` on the forward channel (paper: 0.3).
        coulomb_v: f64 = 0.3; "N", Valid::NON_NEGATIVE;
        /// The viscous coefficient `c_w` on the turning channel (paper: 0.05).
        viscous_omega: f64 = 0.05; "N m s", Valid::NON_NEGATIVE;
        /// The Coulomb level `t_c` on the turning channel (paper: 0.03).
        coulomb_omega: f64 = 0.03; "N m", Valid::NON_NEGATIVE;
        /// The speed scale `s_v` of the smoothed sign `tanh(v / s_v)` (paper: 0.01).
        smoothing_v: f64 = 0.01; "m/s", Valid::POSITIVE;
        /// The turning-rate scale `s_w` of `tanh(omega / s_w)` (paper: 0.01).
        smoothing_omega: f64 = 0.01; "rad/s", Valid::POSITIVE;
    }
}

impl Friction {
    /// The friction forces `(F_1 N, F_2 N m)` at velocities `(v m/s, omega rad/s)`.
    #[inline]
    pub fn force(&self, v: f64, omega: f64) -> Vec2 {
        [
            self.viscous_v * v + self.coulomb_v * libm::tanh(v / self.smoothing_v),
            self.viscous_omega * omega + self.coulomb_omega * libm::tanh(omega / self.smoothing_omega),
        ]
    }
}

/// The plant's state: pose of P0 and body velocities.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PlantState {
    /// x of P0, m.
    pub x: f64,
    /// y of P0, m.
    pub y: f64,
    /// Heading, rad (not wrapped: it is integrated continuously).
    pub theta: f64,
    /// Forward speed of P0, m/s.
    pub v: f64,
    /// Turning rate, rad/s.
    pub omega: f64,
}

impl PlantState {
    /// `self + h * d`, component-wise (for integrators).
    #[inline]
    pub fn add_scaled(&self, d: &PlantState, h: f64) -> PlantState {
        PlantState {
            x: self.x + h * d.x,
            y: self.y + h * d.y,
            theta: self.theta + h * d.theta,
            v: self.v + h * d.v,
            omega: self.omega + h * d.omega,
        }
    }

    /// True if every component is finite.
    pub fn is_finite(&self) -> bool {
        self.x.is_finite()
            && self.y.is_finite()
            && self.theta.is_finite()
            && self.v.is_finite()
            && self.omega.is_finite()
    }
}

/// A disturbance term that is a closed-form function of time (SPEC S1), in N on the forward
/// channel or N m on the turning channel. The paper's `tau_d` is a sum of them per channel.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Forcing {
    /// A constant value, N or N m.
    Constant(f64),
    /// `amplitude sin(angular_frequency t + phase)`.
    Sine {
        /// Amplitude, N or N m.
        amplitude: f64,
        /// Angular frequency, rad/s.
        angular_frequency: f64,
        /// Phase at `t = 0`, rad.
        phase: f64,
    },
}

impl Forcing {
    /// The term's value at time `t` (s).
    #[inline]
    pub fn eval(&self, t: f64) -> f64 {
        match *self {
            Forcing::Constant(c) => c,
            Forcing::Sine { amplitude, angular_frequency, phase } => {
                amplitude * libm::sin(angular_frequency * t + phase)
            }
        }
    }

    /// The sum of `terms` at time `t` (s), added in order starting from `0.0` (the order the
    /// simulator adds a channel's terms in, so the sums agree bit for bit).
    #[inline]
    pub fn sum(terms: &[Forcing], t: f64) -> f64 {
        let mut sum = 0.0;
        for term in terms {
            sum += term.eval(t);
        }
        sum
    }
}

/// A later stage of one RK4 step from `t`, whose disturbance [`Plant::rk4_zoh`] asks for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stage {
    /// `t + h/2`: stages 2 and 3 (asked once, before stage 2).
    Mid,
    /// `t + h`: stage 4 (asked before it).
    End,
}

/// The result of [`Plant::rk4_zoh`].
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Rk4Step {
    /// The state at `t + h`.
    pub state: PlantState,
    /// The forward speed at the four stages, m/s (`v`, then `v` of the stage states of
    /// `k2`, `k3`, `k4`), so a caller can integrate `s' = v` (the arc length) with the same step:
    /// `s += h / 6 (v_1 + 2 v_2 + 2 v_3 + v_4)`.
    pub stage_v: [f64; 4],
}

/// The plant: robot parameters and friction. [`derivative`](Plant::derivative) is eq. 3 and 5.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Plant {
    /// Physical parameters.
    pub robot: RobotParams,
    /// Friction model.
    pub friction: Friction,
}

impl Plant {
    /// Body accelerations `(v' m/s^2, omega' rad/s^2)` under generalized input `tau_bar` and
    /// disturbance `tau_d` (N, N m):
    /// `m v' = m d omega^2 + tau_bar_1 - F_1 - tau_d_1`,
    /// `J omega' = -m d v omega + tau_bar_2 - F_2 - tau_d_2`.
    #[inline]
    pub fn acceleration(&self, v: f64, omega: f64, tau_bar: Vec2, tau_d: Vec2) -> Vec2 {
        let p = &self.robot;
        let f = self.friction.force(v, omega);
        let md = p.mass * p.com_offset;
        [
            (md * omega * omega + tau_bar[0] - f[0] - tau_d[0]) / p.mass,
            (-md * v * omega + tau_bar[1] - f[1] - tau_d[1]) / p.inertia,
        ]
    }

    /// The state derivative at `s` (eq. 3 kinematics and eq. 5 dynamics).
    #[inline]
    pub fn derivative(&self, s: &PlantState, tau_bar: Vec2, tau_d: Vec2) -> PlantState {
        self.derivative_sincos(s, libm::sincos(s.theta), tau_bar, tau_d)
    }

    /// [`derivative`](Self::derivative) with `(sin theta, cos theta)` already known (the
    /// simulator shares them with the controller when the heading is measured exactly).
    #[inline]
    pub fn derivative_sincos(&self, s: &PlantState, sincos: (f64, f64), tau_bar: Vec2, tau_d: Vec2) -> PlantState {
        let a = self.acceleration(s.v, s.omega, tau_bar, tau_d);
        let (sin, cos) = sincos;
        PlantState { x: s.v * cos, y: s.v * sin, theta: s.omega, v: a[0], omega: a[1] }
    }

    /// One classical RK4 step of size `h` (s) from state `s` at time `t` under the wheel input
    /// held constant over `[t, t + h)` (SPEC S2 step 7: zero-order hold, the disturbance at the
    /// stage times). `sincos` is `(sin, cos)` of `s.theta`, `k1` the derivative at `s` under
    /// the same `tau_bar` (the caller has both already: the controller and the logged row use
    /// them), and `tau_d(stage)` the disturbance `(N, N m)` at `t + h/2` or `t + h`, asked for
    /// just before the stage that needs it, so that its evaluation overlaps on the CPU with the
    /// stages before it (asking for both up front made the paper loop 5 % slower on x86-64).
    ///
    /// Each later stage's heading is `theta + delta` with `|delta| = O(h omega)`: its sine and
    /// cosine come from `sincos` by the angle-addition formula, so they need no second argument
    /// reduction.
    #[inline]
    pub fn rk4_zoh(
        &self,
        s: &PlantState,
        sincos: (f64, f64),
        k1: &PlantState,
        tau_bar: Vec2,
        h: f64,
        mut tau_d: impl FnMut(Stage) -> Vec2,
    ) -> Rk4Step {
        let (s0, c0) = sincos;
        let turn = |delta: f64| {
            let (sd, cd) = libm::sincos(delta);
            (s0 * cd + c0 * sd, c0 * cd - s0 * sd)
        };
        let mid = tau_d(Stage::Mid);
        let x2 = s.add_scaled(k1, 0.5 * h);
        let k2 = self.derivative_sincos(&x2, turn(0.5 * h * k1.theta), tau_bar, mid);
        let x3 = s.add_scaled(&k2, 0.5 * h);
        let k3 = self.derivative_sincos(&x3, turn(0.5 * h * k2.theta), tau_bar, mid);
        let end = tau_d(Stage::End);
        let x4 = s.add_scaled(&k3, h);
        let k4 = self.derivative_sincos(&x4, turn(h * k3.theta), tau_bar, end);
        let w = h / 6.0;
        Rk4Step {
            state: PlantState {
                x: s.x + w * (k1.x + 2.0 * k2.x + 2.0 * k3.x + k4.x),
                y: s.y + w * (k1.y + 2.0 * k2.y + 2.0 * k3.y + k4.y),
                theta: s.theta + w * (k1.theta + 2.0 * k2.theta + 2.0 * k3.theta + k4.theta),
                v: s.v + w * (k1.v + 2.0 * k2.v + 2.0 * k3.v + k4.v),
                omega: s.omega + w * (k1.omega + 2.0 * k2.omega + 2.0 * k3.omega + k4.omega),
            },
            stage_v: [s.v, x2.v, x3.v, x4.v],
        }
    }

    /// Kinetic energy `m v^2 / 2 + J omega^2 / 2`, J.
    pub fn kinetic_energy(&self, s: &PlantState) -> f64 {
        0.5 * self.robot.mass * s.v * s.v + 0.5 * self.robot.inertia * s.omega * s.omega
    }

    /// The inertia matrix `C = diag(m, J)` of eq. 5.
    pub fn inertia_matrix(&self) -> [[f64; 2]; 2] {
        [[self.robot.mass, 0.0], [0.0, self.robot.inertia]]
    }

    /// The Coriolis matrix `B(nu) = [[0, -m d omega], [m d omega, 0]]` of eq. 5.
    pub fn coriolis_matrix(&self, omega: f64) -> [[f64; 2]; 2] {
        let k = self.robot.mass * self.robot.com_offset * omega;
        [[0.0, -k], [k, 0.0]]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn wheel_maps_are_inverse() {
        let p = RobotParams::default();
        let w = [0.7, -1.3];
        let back = p.generalized_to_wheels(p.wheels_to_generalized(w));
        assert!((back[0] - w[0]).abs() < 1e-14 && (back[1] - w[1]).abs() < 1e-14);
        // Hand value: (0.7 - 1.3) / 0.05 = -12 N; 0.22 * 2.0 / 0.05 = 8.8 N m.
        let g = p.wheels_to_generalized(w);
        assert!((g[0] + 12.0).abs() < 1e-12 && (g[1] - 8.8).abs() < 1e-12);
    }

    #[test]
    fn derivative_hand_value() {
        // v = 0, omega = 0: no Coriolis, friction zero (tanh(0) = 0); m v' = tau_1 - d_1.
        let plant = Plant::default();
        let d = plant.derivative(&PlantState { theta: 0.3, ..Default::default() }, [5.0, 1.5], [1.0, 0.0]);
        assert!((d.v - 0.4).abs() < 1e-15);
        assert!((d.omega - 2.0).abs() < 1e-15);
        assert_eq!((d.x, d.y, d.theta), (0.0, 0.0, 0.0));
    }

    proptest! {
        /// Property 2: with `C` constant, `C' - 2B` is skew symmetric (it is `-2B`).
        #[test]
        fn property2_skew(omega in -10.0f64..10.0) {
            let b = Plant::default().coriolis_matrix(omega);
            let m = [[-2.0 * b[0][0], -2.0 * b[0][1]], [-2.0 * b[1][0], -2.0 * b[1][1]]];
            // skew: zero diagonal, opposite off-diagonal entries
            prop_assert!(m[0][0] == 0.0 && m[1][1] == 0.0);
            prop_assert!((m[0][1] + m[1][0]).abs() < 1e-12);
            // and nu^T B nu = 0: the Coriolis terms do no work.
            let nu = [omega.sin(), 0.3 * omega];
            let bn = [b[0][0] * nu[0] + b[0][1] * nu[1], b[1][0] * nu[0] + b[1][1] * nu[1]];
            prop_assert!((nu[0] * bn[0] + nu[1] * bn[1]).abs() < 1e-12);
        }

        /// Power balance: d/dt KE = tau_bar . nu - F . nu - tau_d . nu.
        #[test]
        fn power_balance(v in -2.0f64..2.0, w in -3.0f64..3.0, t1 in -50.0f64..50.0, t2 in -5.0f64..5.0,
                         d1 in -2.0f64..2.0, d2 in -1.0f64..1.0, th in -3.0f64..3.0) {
            let plant = Plant::default();
            let s = PlantState { x: 0.0, y: 0.0, theta: th, v, omega: w };
            let d = plant.derivative(&s, [t1, t2], [d1, d2]);
            let dke = plant.robot.mass * v * d.v + plant.robot.inertia * w * d.omega;
            let f = plant.friction.force(v, w);
            let power = t1 * v + t2 * w - (f[0] * v + f[1] * w) - (d1 * v + d2 * w);
            prop_assert!((dke - power).abs() < 1e-9 * (1.0 + power.abs()), "dKE {dke} vs power {power}");
        }
    }
}
