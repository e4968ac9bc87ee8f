//! Dynamic laws (SPEC S8 and the baselines of `docs/laws.md`): from the velocity error
//! `e_nu = v_r - y` to the acceleration-level input `u`, with `tau_bar = C0 u`.
//!
//! * [`eso_law`]: the paper's ESO-based law (eq. 15), optionally with acceleration feed-forward;
//! * [`pd_law`]: the PD baseline of Table I (no observer);
//! * [`ladrc_law`]: linear ADRC with Gao's bandwidth parameterisation;
//! * [`computed_torque_law`]: Fierro and Lewis's computed torque with the nominal model.

use crate::math::{plus_zero, Fal};
use crate::observer::EsoParams;
use crate::params::Valid;
use crate::plant::RobotParams;
use crate::Vec2;

crate::params! {
    /// The paper's ESO-based law (eq. 15 in the units of S7), `[controller.eso]`:
    /// `u = -x2_hat + k3 fal(e_nu, alpha, delta) [+ v_r']`. Defaults are the paper scenario's.
    pub struct EsoLawParams {
        /// The gain k3 of the dynamic law (eq. 15) on `fal(e_nu)`, per unit of `fal` (paper: 5).
        k3: f64 = 5.0; "1/s", Valid::POSITIVE;
        /// The `fal` exponent of the dynamic law (paper: 0.5).
        alpha: f64 = 0.5; "", Valid::FRACTION;
        /// The `fal` linear band of the dynamic law (paper: 0.05).
        delta: f64 = 0.05; "m/s or rad/s", Valid::POSITIVE;
        /// Add the reference acceleration `(v_r', omega_r')` (m/s^2, rad/s^2) (paper: off).
        accel_feedforward: bool = false; "", Valid::ANY;
    }
}

impl EsoLawParams {
    /// The precomputed `fal` of this law.
    pub fn fal(&self) -> Fal {
        Fal::new(self.alpha, self.delta)
    }
}

/// The ESO-based law: `u_i = -x2_hat_i + k3 fal(e_nu_i) [+ ff_i]`.
#[inline]
pub fn eso_law(p: &EsoLawParams, fal: &Fal, e_nu: Vec2, x2_hat: Vec2, ff: Vec2) -> Vec2 {
    let u = [-x2_hat[0] + p.k3 * fal.eval(e_nu[0]), -x2_hat[1] + p.k3 * fal.eval(e_nu[1])];
    if p.accel_feedforward {
        [u[0] + ff[0], u[1] + ff[1]]
    } else {
        // `u + 0.0` without the addition (a library call on a chip without an f64 unit)
        [plus_zero(u[0]), plus_zero(u[1])]
    }
}

crate::params! {
    /// PD baseline of Table I, `[controller.pd]`: `u = Kp e_nu + Kd e_nu_dot_f`, no observer.
    /// Defaults are SPEC S8's.
    pub struct PdParams {
        /// The proportional gain Kp (SPEC: 6).
        kp: f64 = 6.0; "1/s", Valid::POSITIVE;
        /// The derivative gain Kd, an acceleration per velocity-error rate (SPEC: 0.05).
        kd: f64 = 0.05; "", Valid::NON_NEGATIVE;
        /// The time constant Tf of the first-order filter on the derivative (SPEC: 0.01).
        filter_time_constant: f64 = 0.01; "s", Valid::POSITIVE;
    }
}

/// PD state: the previous error and the filtered derivative.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PdState {
    /// `e_nu[k-1]`; `None` before the first tick (then `e_nu[-1] = e_nu[0]`).
    pub e_prev: Option<Vec2>,
    /// Filtered derivative `e_nu_dot_f`, in m/s^2 and rad/s^2.
    pub d_f: Vec2,
}

/// One PD tick: update the filtered derivative, then `u = Kp e + Kd d_f` (SPEC S8).
#[inline]
pub fn pd_law(p: &PdParams, st: &mut PdState, e_nu: Vec2, dt: f64) -> Vec2 {
    let prev = st.e_prev.unwrap_or(e_nu);
    let a = dt / (p.filter_time_constant + dt);
    let mut u = [0.0; 2];
    for i in 0..2 {
        st.d_f[i] += a * ((e_nu[i] - prev[i]) / dt - st.d_f[i]);
        u[i] = p.kp * e_nu[i] + p.kd * st.d_f[i];
    }
    st.e_prev = Some(e_nu);
    u
}

crate::params! {
    /// Linear ADRC (LADRC) with Gao's bandwidth parameterisation.
    ///
    /// Source: Z. Gao, "Scaling and bandwidth-parameterization based controller tuning", Proc.
    /// American Control Conference 2003, pp. 4989-4996. Per velocity channel the plant is
    /// `nu' = x2 + u` (S7, `b0 = 1` after `tau_bar = C0 u`); the observer is S7's ESO with
    /// `alpha = 1` and both observer poles at `-w_o`, the controller a proportional law with its
    /// pole at `-w_c`, plus the reference's derivative:
    ///
    /// ```text
    /// beta01 = 2 w_o,  beta02 = w_o^2                       (linear ESO)
    /// u = -x2_hat + w_c (nu_r - x1_hat) + nu_r'
    /// ```
    ///
    /// As in Gao's LADRC, the feedback uses the observer's estimate `x1_hat`, not the measurement.
    /// The scenario's `[controller.ladrc]`.
    pub struct LadrcParams {
        /// The controller bandwidth `w_c` (the proportional gain on `nu_r - x1_hat`, 1/s)
        /// (default: 10).
        controller_bandwidth: f64 = 10.0; "rad/s", Valid::POSITIVE;
        /// The observer bandwidth `w_o`: `beta01 = 2 w_o`, `beta02 = w_o^2`, a linear ESO; the
        /// `[observer]` table is not used by this law (default: 40, 4 `w_c`).
        observer_bandwidth: f64 = 40.0; "rad/s", Valid::POSITIVE;
    }
}

impl LadrcParams {
    /// The linear ESO of this law: `beta01 = 2 w_o`, `beta02 = w_o^2`, `alpha = 1`.
    pub fn observer(&self) -> EsoParams {
        let w = self.observer_bandwidth;
        EsoParams { beta01: 2.0 * w, beta02: w * w, alpha: 1.0, delta: 1.0 }
    }
}

/// One LADRC tick: `u_i = -x2_hat_i + w_c (nu_r_i - x1_hat_i) + ff_i` (see [`LadrcParams`]).
#[inline]
pub fn ladrc_law(p: &LadrcParams, nu_r: Vec2, x1_hat: Vec2, x2_hat: Vec2, ff: Vec2) -> Vec2 {
    let w = p.controller_bandwidth;
    [-x2_hat[0] + w * (nu_r[0] - x1_hat[0]) + ff[0], -x2_hat[1] + w * (nu_r[1] - x1_hat[1]) + ff[1]]
}

crate::params! {
    /// Fierro and Lewis's computed-torque law with the controller's nominal model.
    ///
    /// Source: R. Fierro and F. L. Lewis, "Control of a nonholonomic mobile robot: backstepping
    /// kinematics into dynamics", J. Robotic Systems 14(3), 1997, pp. 149-163, and the same
    /// authors' "Control of a nonholonomic mobile robot using neural networks", IEEE Trans.
    /// Neural Networks 9(4), 1998, pp. 589-600 (eq. 5 and the computed torque of section III):
    ///
    /// ```text
    /// tau_bar = C0 (v_c' + K4 (v_c - nu)) + B0(nu) nu + F0(nu)
    /// C0 = diag(m0, J0),  B0(nu) nu = (-m0 d0 omega^2, m0 d0 v omega),  F0 = 0
    /// ```
    ///
    /// `v_c` is the kinematic law's output (Kanayama's in the `fierro-lewis` preset) and `v_c'`
    /// its derivative along the measured motion. The friction model `F0` is taken as zero: the
    /// controller is told the nominal mass, inertia and geometry but not the friction, as every
    /// other law here; the disturbance and the friction are left to the `K4` feedback (there is
    /// no observer and no neural network in this baseline).
    /// The scenario's `[controller.computed_torque]`.
    pub struct ComputedTorqueParams {
        /// The velocity gain K4 on both channels (default: 10).
        k4: f64 = 10.0; "1/s", Valid::POSITIVE;
    }
}

/// One computed-torque tick, returned at the acceleration level `u = C0^-1 tau_bar`:
/// `u = v_c' + K4 (v_c - nu) + C0^-1 B0(nu) nu` (see [`ComputedTorqueParams`]). `e_nu = v_c - nu`,
/// `nu` the measured velocities, `ff = v_c'`.
#[inline]
pub fn computed_torque_law(p: &ComputedTorqueParams, nominal: &RobotParams, e_nu: Vec2, nu: Vec2, ff: Vec2) -> Vec2 {
    let d = nominal.com_offset;
    let (v, w) = (nu[0], nu[1]);
    [ff[0] + p.k4 * e_nu[0] - d * w * w, ff[1] + p.k4 * e_nu[1] + nominal.mass * d * v * w / nominal.inertia]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pd_filter_hand_values() {
        let p = PdParams::default();
        let mut st = PdState::default();
        // k = 0: e[-1] = e[0], derivative 0.
        assert_eq!(pd_law(&p, &mut st, [1.0, 0.0], 1e-3), [6.0, 0.0]);
        // k = 1: raw derivative (1.1 - 1)/1e-3 = 100; filtered 100 * 1e-3/(0.011) = 9.0909...
        let u = pd_law(&p, &mut st, [1.1, 0.0], 1e-3);
        let df = 100.0 * 1e-3 / 0.011;
        assert!((st.d_f[0] - df).abs() < 1e-9);
        assert!((u[0] - (6.0 * 1.1 + 0.05 * df)).abs() < 1e-9);
    }

    #[test]
    fn eso_law_hand_values() {
        let p = EsoLawParams::default();
        // e = 0.25 > delta: fal = 0.5; u = -x2 + 5 * 0.5.
        let u = eso_law(&p, &p.fal(), [0.25, -0.01], [0.3, 0.0], [9.0, 9.0]);
        assert!((u[0] - 2.2).abs() < 1e-15);
        // inside the band: -0.01 / 0.05^0.5
        assert!((u[1] - 5.0 * (-0.01 / 0.05f64.sqrt())).abs() < 1e-15);
    }

    #[test]
    fn ladrc_gains_and_law_hand_values() {
        let p = LadrcParams { controller_bandwidth: 10.0, observer_bandwidth: 40.0 };
        let o = p.observer();
        assert_eq!((o.beta01, o.beta02, o.alpha), (80.0, 1600.0, 1.0));
        let u = ladrc_law(&p, [0.3, 0.1], [0.25, 0.0], [0.5, -0.2], [0.01, 0.02]);
        assert!((u[0] - (-0.5 + 10.0 * 0.05 + 0.01)).abs() < 1e-15);
        assert!((u[1] - (0.2 + 1.0 + 0.02)).abs() < 1e-15);
    }

    #[test]
    fn computed_torque_cancels_nominal_coriolis() {
        // tau_bar = C0 u must equal C0 (ff + K4 e) + B0(nu) nu.
        let n = RobotParams::default();
        let nu = [0.4, 0.5];
        let u = computed_torque_law(&ComputedTorqueParams { k4: 2.0 }, &n, [0.1, -0.1], nu, [0.0; 2]);
        let tau = [n.mass * u[0], n.inertia * u[1]];
        let b_nu = [-n.mass * n.com_offset * nu[1] * nu[1], n.mass * n.com_offset * nu[0] * nu[1]];
        assert!((tau[0] - (n.mass * 0.2 + b_nu[0])).abs() < 1e-14);
        assert!((tau[1] - (n.inertia * -0.2 + b_nu[1])).abs() < 1e-14);
    }
}
