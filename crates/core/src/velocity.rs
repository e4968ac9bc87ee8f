//! The velocity output (issue 24): for a robot that takes a body velocity command `(v, omega)`
//! (`/cmd_vel`) and closes a wheel-speed loop in its own motor controller.
//!
//! The controller then runs at the command rate `1 / h` and sends the kinematic law's
//! `nu_r = (v_r, omega_r)` (with the safety layer and the planners, as under torque drive)
//! instead of torques. The robot's velocity loop is unknown to it; per channel it is modelled as
//! a first-order lag with a lumped unknown `d` (everything the lag does not describe: the wheel
//! loop's own dynamics, friction, disturbances, a wrong mass):
//!
//! ```text
//! nu' = (u - nu) / T_v + d          (u the command, held over [t_k, t_k + h))
//! ```
//!
//! **Observer** (the ESO's idea at the velocity level). With `d` constant over a period, the
//! exact discretisation of the model under the held command is
//! `nu[k+1] = a nu[k] + (1 - a) (u[k] + T_v d[k])`, `a = exp(-h / T_v)`. A current observer
//! predicts with the command applied during the last period, then corrects with the measured
//! velocity `y[k]`:
//!
//! ```text
//! x1_bar = a x1[k-1] + (1 - a) (u[k-1] + T_v x2[k-1])      x2_bar = x2[k-1]
//! x1[k]  = x1_bar + l1 (y[k] - x1_bar)                      x2[k]  = x2_bar + l2 (y[k] - x1_bar)
//! l1 = 1 - p^2 / a,   l2 = (1 - p)^2 / ((1 - a) T_v),       p = exp(-w_o h)
//! ```
//!
//! Its error `(nu - x1, d - x2)` evolves by `[[(1 - l1) a, (1 - l1)(1 - a) T_v], [-l2 a,
//! 1 - l2 (1 - a) T_v]]`, whose determinant `(1 - l1) a` and trace `(1 - l1) a + 1 - l2 (1 - a)
//! T_v` are `p^2` and `2 p` with these gains: both eigenvalues are at `p = exp(-w_o h)`, the
//! discrete image of a double pole at `-w_o`, for every period `h` (stable by construction; no
//! Euler step that overshoots at a low command rate).
//!
//! **Correction**. To make the measured velocity follow `nu_r` with the error dynamics
//! `e' = -e / T_v` (`e = nu_r - nu`), the model asks for `u = nu + T_v (nu_r' + (nu_r - nu) /
//! T_v - d)`, in which `nu` cancels: `u = nu_r + T_v (nu_r' - d)`, the brief's law, with the
//! estimate `x2` for `d`. Holding `u` over the period delays it by `h / 2` on average, so the
//! command sent at `t_k` is
//!
//! ```text
//! u[k] = nu_r[k] + (T_v + h / 2) nu_r'[k] - T_v x2[k]
//! ```
//!
//! with `nu_r'` the kinematic law's acceleration feed-forward ([`KinematicOutput::ff`]: without
//! the potential's Hessian, and zero on a channel the safety layer clamped). A wrong `T_v` is a
//! model error like any other: `d` takes it up (with a perfect estimate the loop is
//! `e' = -e / T_v` whatever the robot's true lag). The baseline, [`Correction::Plain`], sends
//! `nu_r[k]` as is. Either command is then clamped to the speeds and turning rates the safety
//! layer allows, and the observer is fed the command actually sent.
//!
//! **The lag in the safety layer**: [`crate::safety::SafetyParams::beta_with_lag`], with the
//! lag [`VelocityParams::reaction_time`] `T_v + h`.
//!
//! [`KinematicOutput::ff`]: crate::kinematic::KinematicOutput::ff

use crate::observer::EsoState;
use crate::params::Valid;
use crate::Vec2;

/// How the kinematic law's reference velocities become the command sent to the robot.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize), serde(rename_all = "snake_case"))]
pub enum Correction {
    /// Corrected by the velocity observer (module docs): `nu_r + (T_v + h/2) nu_r' - T_v d_hat`.
    #[default]
    Observer,
    /// Sent as is: `nu_r` (the baseline; no observer).
    Plain,
}

impl crate::params::Value for Correction {
    fn number(&self) -> Option<f64> {
        None
    }
}

crate::params! {
    /// The velocity output (module docs), the scenario's `[controller.velocity]`, used with
    /// `robot.drive = "velocity"`.
    pub struct VelocityParams {
        /// How the kinematic law's `(v_r, omega_r)` becomes the command: `"observer"` (corrected
        /// for the robot's velocity lag and the disturbance the velocity observer estimates) or
        /// `"plain"` (sent as is, the baseline).
        correction: Correction = Correction::Observer; "", Valid::ANY;
        /// The time constant `T_v` of the first-order model of the robot's forward-speed response
        /// to its command (the time to 63 % of a step); what the model leaves out, the observer
        /// estimates.
        time_constant: f64 = 0.1; "s", Valid::POSITIVE;
        /// The time constant of the turning-rate response (absent: `time_constant`).
        turn_time_constant: Option<f64> = None; "s", Valid::POSITIVE;
        /// The velocity observer's bandwidth `w_o`: both poles of its error at `exp(-w_o h)`.
        observer_bandwidth: f64 = 4.0; "rad/s", Valid::POSITIVE;
    }
}

impl VelocityParams {
    /// `[T_v forward, T_v turning]`, s.
    #[inline]
    pub fn time_constants(&self) -> Vec2 {
        [self.time_constant, self.turn_time_constant.unwrap_or(self.time_constant)]
    }

    /// The time the robot takes to react to a command, as the safety layer counts it, s: the
    /// slower channel's `T_v` plus one command period `h` (s; a barrier that becomes active just
    /// after a command instant is acted on at the next).
    #[inline]
    pub fn reaction_time(&self, h: f64) -> f64 {
        let t = self.time_constants();
        (if t[0] > t[1] { t[0] } else { t[1] }) + h
    }
}

/// The velocity observer (module docs): gains for one period and the estimates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VelocityObserver {
    /// `[T_v forward, T_v turning]`, s.
    t_v: Vec2,
    /// The period the gains below are for, s (0 before the first step).
    h: f64,
    /// `exp(-h / T_v)` per channel.
    a: Vec2,
    /// Gain `l1` per channel (dimensionless).
    l1: Vec2,
    /// Gain `l2` per channel, 1/s.
    l2: Vec2,
    /// `w_o`, rad/s.
    w_o: f64,
    /// The estimates: `x1` = `(v m/s, omega rad/s)`, `x2` = `d` `(m/s^2, rad/s^2)`.
    pub state: EsoState,
    /// The command sent over the last period `(v m/s, omega rad/s)`.
    pub u_prev: Vec2,
}

impl VelocityObserver {
    /// An observer started at the first measured velocity `y0` (m/s, rad/s), `d_hat = 0`, as if
    /// the robot had been sent `y0` (so the first update changes nothing).
    pub fn new(p: &VelocityParams, y0: Vec2) -> Self {
        Self {
            t_v: p.time_constants(),
            h: 0.0,
            a: [0.0; 2],
            l1: [0.0; 2],
            l2: [0.0; 2],
            w_o: p.observer_bandwidth,
            state: EsoState { x1: y0, x2: [0.0; 2] },
            u_prev: y0,
        }
    }

    /// The gains for period `h` (s): `(a, l1, l2)` per channel (module docs).
    pub fn gains(t_v: Vec2, w_o: f64, h: f64) -> (Vec2, Vec2, Vec2) {
        let p = libm::exp(-w_o * h);
        let (mut a, mut l1, mut l2) = ([0.0; 2], [0.0; 2], [0.0; 2]);
        for i in 0..2 {
            a[i] = libm::exp(-h / t_v[i]);
            l1[i] = 1.0 - p * p / a[i];
            l2[i] = (1.0 - p) * (1.0 - p) / ((1.0 - a[i]) * t_v[i]);
        }
        (a, l1, l2)
    }

    /// One update to `t_k` with the measured velocity `y` (m/s, rad/s), the period since the
    /// last update `h` (s) and the command sent over it ([`u_prev`](Self::u_prev)).
    #[inline]
    pub fn step(&mut self, y: Vec2, h: f64) {
        if h != self.h {
            (self.a, self.l1, self.l2) = Self::gains(self.t_v, self.w_o, h);
            self.h = h;
        }
        let s = &mut self.state;
        for (i, &y) in y.iter().enumerate() {
            let a = self.a[i];
            let x1 = a * s.x1[i] + (1.0 - a) * (self.u_prev[i] + self.t_v[i] * s.x2[i]);
            let r = y - x1;
            s.x1[i] = x1 + self.l1[i] * r;
            s.x2[i] += self.l2[i] * r;
        }
    }

    /// The corrected command `nu_r + (T_v + h/2) nu_r' - T_v x2` (m/s, rad/s) for the reference
    /// velocities `nu_r` (m/s, rad/s), their rates `nu_r_dot` (m/s^2, rad/s^2) and the period `h` (s).
    #[inline]
    pub fn command(&self, nu_r: Vec2, nu_r_dot: Vec2, h: f64) -> Vec2 {
        let mut u = [0.0; 2];
        for i in 0..2 {
            u[i] = nu_r[i] + (self.t_v[i] + 0.5 * h) * nu_r_dot[i] - self.t_v[i] * self.state.x2[i];
        }
        u
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The exact discretisation of `nu' = (u + T d - nu) / T` over `h` with `u`, `d` held.
    fn plant(nu: f64, u: f64, d: f64, t: f64, h: f64) -> f64 {
        let a = libm::exp(-h / t);
        a * nu + (1.0 - a) * (u + t * d)
    }

    #[test]
    fn error_poles_are_at_exp_minus_w_o_h() {
        for (t, w, h) in [(0.1, 4.0, 0.05), (0.3, 10.0, 0.02), (0.05, 1.0, 0.1)] {
            let (a, l1, l2) = VelocityObserver::gains([t, t], w, h);
            let m = [
                [(1.0 - l1[0]) * a[0], (1.0 - l1[0]) * (1.0 - a[0]) * t],
                [-l2[0] * a[0], 1.0 - l2[0] * (1.0 - a[0]) * t],
            ];
            let p = libm::exp(-w * h);
            let det = m[0][0] * m[1][1] - m[0][1] * m[1][0];
            assert!((det - p * p).abs() < 1e-12, "{det} {p}");
            assert!((m[0][0] + m[1][1] - 2.0 * p).abs() < 1e-12);
        }
    }

    #[test]
    fn observer_converges_on_a_first_order_plant() {
        // the plant is the model, with a constant d = 0.7 m/s^2 and a command that moves: the
        // estimates converge like (1 + k) p^k, p = exp(-4 * 0.05) = 0.819
        let p = VelocityParams::default();
        let (t, h, d) = (p.time_constant, 0.05, 0.7);
        let mut o = VelocityObserver::new(&p, [0.2, 0.0]);
        let mut nu = 0.2;
        for k in 0..200 {
            o.step([nu, 0.0], h);
            if k == 10 {
                assert!((o.state.x2[0] - d).abs() > 0.1, "not converged this early");
            }
            let u = 0.3 + 0.1 * libm::sin(0.3 * k as f64 * h);
            o.u_prev = [u, 0.0];
            nu = plant(nu, u, d, t, h);
        }
        // 200 periods: (1 + 200) 0.819^200 ~ 1e-15 of the initial error
        assert!((o.state.x2[0] - d).abs() < 1e-9, "{:?}", o.state);
        assert!(o.state.x2[1].abs() < 1e-12);
    }

    #[test]
    fn corrected_command_tracks_a_ramp_through_the_lag() {
        // nu_r(t) = 0.1 + 0.5 t through a lag T = 0.1 s with d = -0.4: the plain command lags by
        // about (T + h/2) 0.5 m/s^2 minus what d adds; the corrected one ends within the ramp's
        // hold ripple
        let p = VelocityParams::default();
        let (t, h, d) = (p.time_constant, 0.05, -0.4);
        let run = |corrected: bool| {
            let mut o = VelocityObserver::new(&p, [0.1, 0.0]);
            let mut nu = 0.1;
            let mut err = 0.0;
            for k in 0..200 {
                let tk = k as f64 * h;
                o.step([nu, 0.0], h);
                let nu_r = [0.1 + 0.5 * tk, 0.0];
                let u = if corrected { o.command(nu_r, [0.5, 0.0], h) } else { nu_r };
                o.u_prev = u;
                err = nu_r[0] - nu;
                nu = plant(nu, u[0], d, t, h);
            }
            err
        };
        let (plain, corr) = (run(false), run(true));
        // plain: steady error of a first-order lag under a ramp and a constant d, sampled at the
        // command instants: T 0.5 - T d + (hold) ~ 0.05 + 0.04 = 0.09 (plus the hold's part)
        assert!(plain > 0.08, "{plain}");
        // corrected: the remaining error is the hold's ripple at the sampling instant, O(h^2)
        assert!(corr.abs() < 2e-3, "{corr}");
    }
}
