//! The wheel-speed loop of a velocity-driven robot (`robot.drive = "velocity"`, docs/velocity.md):
//! what a typical motor controller does with a body velocity command.
//!
//! The command `(v_c, omega_c)` becomes wheel-speed references with the robot's own geometry,
//! `w_c = ((v_c + b omega_c) / r, (v_c - b omega_c) / r)` (rad/s, right then left), and each
//! wheel has a PI on its speed error `e = w_c - w`, `w` the true wheel speed at the tick (the
//! motor controller's own encoders). Every simulation step `Ts`, in front of the dynamics
//! (SPEC S1), with `I` the integrator (N m) and `tau_max` the robot's torque limit:
//!
//! ```text
//! I_try = I + ki Ts e
//! I     = min(I_try, max(I, tau_max - kp e))    if e > 0   (integrate only into the room left
//! I     = max(I_try, min(I, -tau_max - kp e))   if e < 0    below the limit)
//! I     = clamp(I, tau_max)
//! tau   = clamp(kp e + I, tau_max)                   held over [t_k, t_k+1)
//! ```
//!
//! so the integrator never winds up under saturation: it grows only as far as brings the output
//! to the limit, stops growing while the proportional part alone saturates the output in the
//! direction the error pushes it, and is never larger than the limit itself. Without a limit it
//! is a plain PI. The integrators start at zero.
//!
//! The loop is the robot's, not the controller's: the controller is never told its gains.

use wmr_core::math::clamp_abs;
use wmr_core::Vec2;

use wmr_scenario::scenario::WheelLoopParams;
use wmr_scenario::Scenario;

/// A per-wheel speed PI with anti-windup (module docs): parameters and the two integrators.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WheelLoop {
    params: WheelLoopParams,
    /// Per-wheel torque limit, N m (`None`: no limit).
    limit: Option<f64>,
    /// The step `Ts`, s.
    dt: f64,
    /// Half track `b`, m.
    half_track: f64,
    /// Wheel radius `r`, m.
    wheel_radius: f64,
    /// The integrators `[right, left]`, N m.
    pub integral: Vec2,
}

impl WheelLoop {
    /// A loop with gains `params`, the torque limit `limit` (N m), the step `dt` (s) and the
    /// robot's half track and wheel radius (m), integrators at zero.
    pub fn new(params: WheelLoopParams, limit: Option<f64>, dt: f64, half_track: f64, wheel_radius: f64) -> Self {
        Self { params, limit, dt, half_track, wheel_radius, integral: [0.0; 2] }
    }

    /// The loop of a (resolved) scenario's robot: `[robot.wheel_loop]` (its defaults when
    /// absent), `robot.torque_limit`, the simulation step and the robot's own geometry.
    pub fn of(s: &Scenario) -> Self {
        let r = &s.robot;
        Self::new(r.wheel_loop.unwrap_or_default(), r.torque_limit, s.simulation.step, r.half_track, r.wheel_radius)
    }

    /// The per-wheel torque limit, N m (`None`: none).
    pub fn limit(&self) -> Option<f64> {
        self.limit
    }

    /// The integrators back to zero.
    pub fn reset(&mut self) {
        self.integral = [0.0; 2];
    }

    /// The wheel speeds `[right, left]` (rad/s) of the body velocity `[v m/s, omega rad/s]`.
    #[inline]
    pub fn wheel_speeds(&self, nu: Vec2) -> Vec2 {
        let (b, r) = (self.half_track, self.wheel_radius);
        [(nu[0] + b * nu[1]) / r, (nu[0] - b * nu[1]) / r]
    }

    /// One step: the wheel torques `[right, left]` (N m) to hold over the step, for the command
    /// `[v m/s, omega rad/s]` and the robot's true body velocity `measured` (same units): the
    /// wheels' speeds those of rolling without slip ([`step_wheels`](Self::step_wheels)).
    #[inline]
    pub fn step(&mut self, command: Vec2, measured: Vec2) -> Vec2 {
        self.step_wheels(command, self.wheel_speeds(measured))
    }

    /// One step from the wheels' measured speeds `w` `[right, left]` (rad/s, e.g. their
    /// encoders'): the wheel torques `[right, left]` (N m) for the command `[v m/s, omega rad/s]`.
    #[inline]
    pub fn step_wheels(&mut self, command: Vec2, w: Vec2) -> Vec2 {
        let wc = self.wheel_speeds(command);
        let (kp, ki) = (self.params.kp, self.params.ki);
        let mut tau = [0.0; 2];
        for i in 0..2 {
            let e = wc[i] - w[i];
            let old = self.integral[i];
            let trial = old + ki * self.dt * e;
            let mut integral = trial;
            if let Some(lim) = self.limit {
                // the room left below the limit in the direction the error pushes
                if e > 0.0 {
                    integral = trial.min(old.max(lim - kp * e));
                } else if e < 0.0 {
                    integral = trial.max(old.min(-lim - kp * e));
                }
                integral = clamp_abs(integral, lim);
            }
            self.integral[i] = integral;
            let u = kp * e + integral;
            tau[i] = match self.limit {
                Some(lim) => clamp_abs(u, lim),
                None => u,
            };
        }
        tau
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn wl(kp: f64, ki: f64, limit: Option<f64>) -> WheelLoop {
        WheelLoop::new(WheelLoopParams { kp, ki }, limit, 1e-3, 0.2, 0.1)
    }

    #[test]
    fn wheel_speeds_from_the_body_velocity() {
        // v = 0.5, omega = 1: (0.5 +- 0.2) / 0.1 = 7 and 3 rad/s
        let w = wl(0.5, 5.0, None).wheel_speeds([0.5, 1.0]);
        assert!((w[0] - 7.0).abs() < 1e-12 && (w[1] - 3.0).abs() < 1e-12);
    }

    #[test]
    fn a_blocked_wheel_ramps_to_the_limit_and_does_not_wind_up() {
        // the wheels held still, a step of 1 rad/s on both (v = 0.1 m/s): e = 1, so the torque is
        // kp + ki Ts (k + 1) = 0.5 + 0.005 (k + 1) at step k, until it reaches the limit 1 N m
        // (0.5 + 0.005 (k + 1) >= 1 from k = 99 on, where the rounding of the sum may put the
        // trial a hair above: the integrator fills exactly the room left, 0.5, and stops there)
        let mut l = wl(0.5, 5.0, Some(1.0));
        for k in 0..400 {
            let tau = l.step([0.1, 0.0], [0.0, 0.0]);
            let expect = (0.5f64 + 0.005 * (k + 1) as f64).min(1.0);
            assert!((tau[0] - expect).abs() < 1e-12 && (tau[1] - expect).abs() < 1e-12, "{k}: {tau:?}");
        }
        assert!((l.integral[0] - 0.5).abs() < 1e-9, "{:?}", l.integral);
        // released (the wheel now faster than asked: e = -1): out of saturation at once, where an
        // integrator that had wound up over 300 more steps (2 N m) would have held the torque at
        // the limit for 300 steps
        let tau = l.step([0.1, 0.0], [0.2, 0.0]);
        assert!((tau[0] - (-0.5 + 0.5 - 0.005)).abs() < 1e-9, "{tau:?}");
        // without a limit: a plain PI
        let mut p = wl(0.5, 5.0, None);
        for _ in 0..400 {
            p.step([0.1, 0.0], [0.0, 0.0]);
        }
        assert!((p.integral[0] - 2.0).abs() < 1e-9);
    }

    #[test]
    fn turning_splits_the_wheels() {
        // omega only: opposite errors, opposite torques
        let tau = wl(0.5, 0.0, None).step([0.0, 1.0], [0.0, 0.0]);
        assert!((tau[0] - 1.0).abs() < 1e-12 && (tau[1] + 1.0).abs() < 1e-12, "{tau:?}");
    }
}
