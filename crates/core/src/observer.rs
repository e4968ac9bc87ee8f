//! Extended state observer (SPEC S7, paper eq. 9-10), at the acceleration level.
//!
//! Per velocity channel `i` (forward speed, turning rate) the plant is written
//! `nu_i' = x2_i + u_i` with `u = C0^-1 tau_bar` and `x2` the lumped unknown (Coriolis,
//! friction, disturbance, model error). The observer is Euler-discretised at the control period:
//!
//! ```text
//! r1      = x1_hat - y
//! x1_hat += Ts ( x2_hat - beta01 r1 + u_prev )
//! x2_hat += Ts ( -beta02 fal(r1, alpha, delta) )
//! ```
//!
//! With `alpha = 1` this is the linear ESO of LADRC (`beta01 = 2 w_o`, `beta02 = w_o^2`).

use crate::math::Fal;
use crate::params::Valid;
use crate::Vec2;

crate::params! {
    /// Observer gains (SPEC S7), the scenario's `[observer]` table. Defaults are the paper
    /// scenario's.
    pub struct EsoParams {
        /// The observer gain beta01 on the output error in the velocity estimate (paper: 50).
        beta01: f64 = 50.0; "1/s", Valid::POSITIVE;
        /// The observer gain beta02 of the extended state (lumped disturbance) update (paper:
        /// 135), in 1/s^2 for `alpha = 1` (units of `x2` per second per `fal` unit in general).
        beta02: f64 = 135.0; "", Valid::POSITIVE;
        /// The `fal` exponent of the observer (SPEC: 0.5).
        alpha: f64 = 0.5; "", Valid::FRACTION;
        /// The `fal` linear band of the observer, in the unit of the velocity error (SPEC: 0.01).
        delta: f64 = 0.01; "m/s or rad/s", Valid::POSITIVE;
    }
}

/// Observer state: estimates for the two channels `[v, omega]`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct EsoState {
    /// `x1_hat`: estimated velocities `(m/s, rad/s)`.
    pub x1: Vec2,
    /// `x2_hat`: estimated lumped accelerations `(m/s^2, rad/s^2)`.
    pub x2: Vec2,
}

/// The ESO: parameters, precomputed `fal`, and state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Eso {
    /// Gains.
    pub params: EsoParams,
    fal: Fal,
    /// Current estimates.
    pub state: EsoState,
}

impl Eso {
    /// A new observer started at `x1_hat = y0`, `x2_hat = 0` (SPEC S7).
    pub fn new(params: EsoParams, y0: Vec2) -> Self {
        Self { params, fal: Fal::new(params.alpha, params.delta), state: EsoState { x1: y0, x2: [0.0; 2] } }
    }

    /// One update from `t_k-1` to `t_k`: `y` is the measured velocity at `t_k`, `u_prev` the
    /// input `C0^-1 tau_bar` applied during `[t_k-1, t_k)`, `dt` the period (s).
    #[inline]
    pub fn step(&mut self, y: Vec2, u_prev: Vec2, dt: f64) {
        let p = &self.params;
        for i in 0..2 {
            let r1 = self.state.x1[i] - y[i];
            self.state.x1[i] += dt * (self.state.x2[i] - p.beta01 * r1 + u_prev[i]);
            self.state.x2[i] += dt * (-p.beta02 * self.fal.eval(r1));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A first-order plant `nu' = f + u` with a constant unknown `f`: the ESO's `x2_hat`
    /// converges to `f` and `x1_hat` to `nu`.
    #[test]
    fn converges_to_constant_disturbance() {
        for &alpha in &[0.5, 1.0] {
            let f = [-0.8, 0.35];
            let dt = 1e-3;
            let mut nu = [0.2, -0.1];
            let mut eso = Eso::new(EsoParams { alpha, ..Default::default() }, nu);
            let mut u_prev = [0.0; 2];
            for k in 0..20_000 {
                eso.step(nu, u_prev, dt);
                let u = [(k as f64 * 1e-3).sin(), 0.5];
                // exact integration of nu' = f + u over one period under a held input
                for i in 0..2 {
                    nu[i] += dt * (f[i] + u[i]);
                }
                u_prev = u;
            }
            for i in 0..2 {
                assert!((eso.state.x2[i] - f[i]).abs() < 1e-3, "alpha {alpha}: x2 {:?} vs {f:?}", eso.state.x2);
            }
        }
    }

    #[test]
    fn first_update_is_hand_value() {
        // r1 = 0.35 - 0.34551091026820685; x1 += 1e-3 (0 - 50 r1 + u); x2 += 1e-3 (-135 fal(r1)).
        let mut eso = Eso::new(EsoParams::default(), [0.35, 0.2]);
        eso.step([0.35, 0.2], [0.0; 2], 1e-3); // k = 0: no change
        assert_eq!(eso.state.x1, [0.35, 0.2]);
        let r1: f64 = 0.35 - 0.34551091026820685;
        let u = -4.0;
        eso.step([0.34551091026820685, 0.2], [u, 0.0], 1e-3);
        assert!((eso.state.x1[0] - (0.35 + 1e-3 * (-50.0 * r1 + u))).abs() < 1e-15);
        // r1 = 0.0045 < delta = 0.01: linear band, fal = r1 / 0.01^0.5.
        assert!((eso.state.x2[0] - (-1e-3 * 135.0 * r1 / 0.1)).abs() < 1e-15);
    }
}
