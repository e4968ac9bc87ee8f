//! Dynamic laws (SPEC S8): from the velocity error `e_nu = v_r - y` to the acceleration-level
//! input `u`, with `tau_bar = C0 u`.

use crate::math::Fal;
use crate::Vec2;

/// The paper's ESO-based law (eq. 15 in the units of S7):
/// `u = -x2_hat + k3 fal(e_nu, alpha, delta) [+ v_r']`. Defaults are the paper scenario's.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EsoLawParams {
    /// Gain `k3` on `fal(e_nu)`, in 1/s (per unit of `fal`). Paper: 5.0.
    pub k3: f64,
    /// `fal` exponent (dimensionless). Paper: 0.5.
    pub alpha: f64,
    /// `fal` linear band, m/s or rad/s. Paper: 0.05.
    pub delta: f64,
    /// Add the reference acceleration `(v_r', omega_r')` (m/s^2, rad/s^2). Paper: off.
    pub accel_feedforward: bool,
}

impl Default for EsoLawParams {
    fn default() -> Self {
        Self { k3: 5.0, alpha: 0.5, delta: 0.05, accel_feedforward: false }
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
    let f = if p.accel_feedforward { ff } else { [0.0; 2] };
    [-x2_hat[0] + p.k3 * fal.eval(e_nu[0]) + f[0], -x2_hat[1] + p.k3 * fal.eval(e_nu[1]) + f[1]]
}

/// PD baseline of Table I: `u = Kp e_nu + Kd e_nu_dot_f`, no observer. Defaults are SPEC S8's.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PdParams {
    /// Proportional gain, 1/s. SPEC: 6.0.
    pub kp: f64,
    /// Derivative gain (dimensionless: acceleration per velocity-error rate). SPEC: 0.05.
    pub kd: f64,
    /// Time constant of the first-order filter on the derivative, s. SPEC: 0.01.
    pub tf: f64,
}

impl Default for PdParams {
    fn default() -> Self {
        Self { kp: 6.0, kd: 0.05, tf: 0.01 }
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
    let a = dt / (p.tf + dt);
    let mut u = [0.0; 2];
    for i in 0..2 {
        st.d_f[i] += a * ((e_nu[i] - prev[i]) / dt - st.d_f[i]);
        u[i] = p.kp * e_nu[i] + p.kd * st.d_f[i];
    }
    st.e_prev = Some(e_nu);
    u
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
}
