//! The kinematic law (SPEC S6, paper eq. 12): from the tracking error and the avoidance
//! potential to reference body velocities `(v_r, omega_r)`.
//!
//! ```text
//! E        = (z - z_r) + g_V grad V          (g_V = 1 in paper mode)
//! u_d      = sigma z_r' - k1 E               (paper mode: sigma = 0)
//! theta_a  = atan2(-u_d)  ("reverse", paper)  or  atan2(u_d)  ("forward")
//! e_th     = wrap(theta - theta_a)
//! v_r      = u_d . (cos theta, sin theta)
//! omega_r  = -k2 e_th + theta_a',   theta_a' = (u_d x u_d') / |u_d|^2
//! u_d'     = sigma z_r'' - k1 (z' - z_r' + g_V Hess V z'),  z' = v (cos theta, sin theta)
//! ```
//!
//! `theta_a` is kept as a unit direction vector, and `e_th` computed as the angle between the
//! heading and that direction (`atan2(h x a, h . a)`), which is `wrap(theta - theta_a)` without
//! computing `theta_a` itself. When `|u_d|^2 <= 1e-12` the direction is held and
//! `theta_a' = 0`; before the first defined direction it is the measured heading.

use crate::math::dot;
use crate::potential::PotentialEval;
use crate::reference::RefSample;
use crate::Vec2;

/// Which way the heading reference points (SPEC S6).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum HeadingMode {
    /// `theta_a` along `-u_d` (= `+E` in paper mode): the literal eq. 12, drives backwards.
    #[default]
    Reverse,
    /// `theta_a` along `u_d`: drives nose first.
    Forward,
}

/// Parameters of the kinematic law. Defaults are the paper scenario's.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KinematicParams {
    /// Position gain `k1`, 1/s. Paper: sqrt(2)/4.
    pub k1: f64,
    /// Heading gain `k2`, 1/s. Paper: 2.0.
    pub k2: f64,
    /// Weight of the reference-velocity feed-forward `sigma` (dimensionless). Paper: 0.
    pub sigma: f64,
    /// Gain `g_V` on the avoidance potential's gradient in `E`, m^2 (so `g_V grad V` is in m).
    /// Paper: 1 (the paper adds the gradient to `e` unscaled).
    pub potential_gain: f64,
    /// Heading convention.
    pub heading: HeadingMode,
}

impl Default for KinematicParams {
    fn default() -> Self {
        Self {
            k1: core::f64::consts::SQRT_2 / 4.0,
            k2: 2.0,
            sigma: 0.0,
            potential_gain: 1.0,
            heading: HeadingMode::Reverse,
        }
    }
}

/// State of the kinematic law: the last defined heading-reference direction.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KinematicState {
    /// Unit vector `(cos theta_a, sin theta_a)`.
    pub dir: Vec2,
}

impl KinematicState {
    /// Start with the heading reference along the measured heading `theta` (rad).
    pub fn new(theta: f64) -> Self {
        let (s, c) = libm::sincos(theta);
        Self { dir: [c, s] }
    }
}

/// What the kinematic law produces at one tick.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct KinematicOutput {
    /// Reference forward speed `v_r`, m/s.
    pub v_r: f64,
    /// Reference turning rate `omega_r`, rad/s.
    pub omega_r: f64,
    /// Time derivative of `v_r` along the measured motion, m/s^2 (for acceleration feed-forward).
    pub v_r_dot: f64,
    /// Heading error `e_th = wrap(theta - theta_a)`, rad.
    pub e_th: f64,
    /// `theta_a'`, rad/s.
    pub theta_a_dot: f64,
    /// Desired planar velocity `u_d`, m/s.
    pub u_d: Vec2,
    /// Its time derivative, m/s^2.
    pub u_d_dot: Vec2,
}

/// The measured quantities the laws see (SPEC S3).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Measurement {
    /// x of P0, m.
    pub x: f64,
    /// y of P0, m.
    pub y: f64,
    /// Heading, rad.
    pub theta: f64,
    /// Forward speed, m/s.
    pub v: f64,
    /// Turning rate, rad/s.
    pub omega: f64,
}

/// Squared norm of `u_d` below which its direction is taken as undefined (SPEC S6).
pub const UNDEFINED_DIRECTION: f64 = 1e-12;

/// One evaluation of the law. `pot` is the potential at the measured position with its Hessian
/// applied to the measured planar velocity `z'`; `sincos` is `(sin theta, cos theta)`.
#[inline]
pub fn kinematic_law(
    p: &KinematicParams,
    state: &mut KinematicState,
    m: &Measurement,
    sincos: (f64, f64),
    r: &RefSample,
    pot: &PotentialEval,
) -> KinematicOutput {
    let (sin, cos) = sincos;
    let h = [cos, sin];
    let zdot = [m.v * cos, m.v * sin];
    let g = p.potential_gain;
    let e = [m.x - r.pos[0] + g * pot.grad[0], m.y - r.pos[1] + g * pot.grad[1]];
    let u_d = [p.sigma * r.vel[0] - p.k1 * e[0], p.sigma * r.vel[1] - p.k1 * e[1]];
    let u_d_dot = [
        p.sigma * r.acc[0] - p.k1 * (zdot[0] - r.vel[0] + g * pot.hess_w[0]),
        p.sigma * r.acc[1] - p.k1 * (zdot[1] - r.vel[1] + g * pot.hess_w[1]),
    ];
    let n2 = dot(u_d, u_d);
    let theta_a_dot = if n2 > UNDEFINED_DIRECTION {
        let n = libm::sqrt(n2);
        let s = match p.heading {
            HeadingMode::Reverse => -1.0 / n,
            HeadingMode::Forward => 1.0 / n,
        };
        state.dir = [s * u_d[0], s * u_d[1]];
        (u_d[0] * u_d_dot[1] - u_d[1] * u_d_dot[0]) / n2
    } else {
        0.0
    };
    let a = state.dir;
    let e_th = libm::atan2(h[1] * a[0] - h[0] * a[1], dot(h, a));
    let v_r = dot(u_d, h);
    let hdot = [-m.omega * sin, m.omega * cos];
    KinematicOutput {
        v_r,
        omega_r: -p.k2 * e_th + theta_a_dot,
        v_r_dot: dot(u_d_dot, h) + dot(u_d, hdot),
        e_th,
        theta_a_dot,
        u_d,
        u_d_dot,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// First tick of the paper scenario (tests/vectors/paper-first-ticks.csv, t = 0).
    #[test]
    fn paper_first_tick() {
        let p = KinematicParams::default();
        let m = Measurement { x: 1.0, y: 1.5, theta: 1.0471975511965976, v: 0.35, omega: 0.2 };
        let mut st = KinematicState::new(m.theta);
        let r = crate::reference::Line::default().sample(0.0);
        let out = kinematic_law(&p, &mut st, &m, libm::sincos(m.theta), &r, &PotentialEval::default());
        assert!((out.v_r - -0.42392398771251855).abs() < 1e-14, "{}", out.v_r);
        assert!((out.omega_r - 1.2761846888635333).abs() < 1e-13, "{}", out.omega_r);
        // e_th is wrap(theta - atan2(-u_d_y, -u_d_x)).
        let lit = crate::math::wrap_angle(m.theta - libm::atan2(-out.u_d[1], -out.u_d[0]));
        assert!((out.e_th - lit).abs() < 1e-15);
    }

    #[test]
    fn holds_direction_when_u_d_vanishes() {
        let p = KinematicParams::default();
        let r = RefSample { pos: [1.0, 2.0], ..Default::default() };
        let m = Measurement { x: 1.0, y: 2.0, theta: 0.3, v: 0.0, omega: 0.0 };
        let mut st = KinematicState::new(0.3);
        let out = kinematic_law(&p, &mut st, &m, libm::sincos(0.3), &r, &PotentialEval::default());
        assert_eq!((out.e_th, out.theta_a_dot, out.v_r), (0.0, 0.0, 0.0));
    }

    proptest::proptest! {
        /// Forward and reverse differ by pi in theta_a: e_th differs by pi (mod 2 pi); v_r is the same.
        #[test]
        fn forward_and_reverse_differ_by_pi(x in -2.0f64..2.0, y in -2.0f64..2.0, th in -3.0f64..3.0) {
            let m = Measurement { x, y, theta: th, v: 0.1, omega: 0.0 };
            let r = RefSample::default();
            let pr = KinematicParams::default();
            let pf = KinematicParams { heading: HeadingMode::Forward, ..pr };
            let a = kinematic_law(&pr, &mut KinematicState::new(th), &m, libm::sincos(th), &r, &PotentialEval::default());
            let b = kinematic_law(&pf, &mut KinematicState::new(th), &m, libm::sincos(th), &r, &PotentialEval::default());
            proptest::prop_assume!(x * x + y * y > 1e-6);
            proptest::prop_assert!((a.v_r - b.v_r).abs() < 1e-12);
            let d = crate::math::wrap_angle(a.e_th - b.e_th).abs();
            proptest::prop_assert!((d - core::f64::consts::PI).abs() < 1e-9);
        }
    }
}
