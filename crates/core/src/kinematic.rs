//! The kinematic law (SPEC S6, paper eq. 12): from the tracking error and the avoidance
//! potential to reference body velocities `(v_r, omega_r)`, with the options of the enhanced
//! law (SPEC S12, `docs/laws.md`).
//!
//! ```text
//! E        = (z - z_r) + g_V grad V          (g_V = 1 in paper mode)
//! u_d      = sigma z_r' - k1 E + u_c         (paper mode: sigma = 0, u_c = 0)
//! u_c      = -gamma s k1 g_V J grad V        (circulation; J = rotation by +90 deg, s = +-1)
//! theta_a  = atan2(-u_d)  ("reverse", paper)  or  atan2(u_d)  ("forward")
//! e_th     = wrap(theta - theta_a)
//! v_r      = u_d . (cos theta, sin theta)
//! omega_r  = -k2 e_th + theta_a',   theta_a' = (u_d x u_d') / |u_d|^2
//! u_d'     = sigma z_r'' - k1 (z' - z_r' + g_V Hess V z') + u_c',  z' = v (cos theta, sin theta)
//! u_c'     = -gamma s k1 g_V J (Hess V z')
//! ```
//!
//! `theta_a` is kept as a unit direction vector, and `e_th` computed as the angle between the
//! heading and that direction (`atan2(h x a, h . a)`), which is `wrap(theta - theta_a)` without
//! computing `theta_a` itself. When `|u_d|^2 <= 1e-12` the direction is held and
//! `theta_a' = 0`; before the first defined direction it is the measured heading.
//!
//! # Options beyond the paper (all off by default, so that the defaults are paper mode)
//!
//! * **Circulation** (`circulation_gain = gamma > 0`): the avoidance velocity `-k1 g_V grad V`
//!   (along the outward normal `n = -grad V / |grad V|`) gets a tangential companion of
//!   `gamma` times its size along `t = s J n`, so the robot goes *around* an obstacle instead
//!   of stopping where attraction and repulsion balance. The side `s` is chosen once when the
//!   robot enters a detection region (`s = sign(n x d)`, `d` the reference's direction of
//!   travel, i.e. the tangent that goes the reference's way, which is the side the robot is
//!   already on) and held while it stays inside; it is re-chosen only if the held tangent
//!   turns against the travel direction by more than 30 degrees (`s (n x d) < -|d| / 2`: the
//!   robot moved to another obstacle, e.g. the opposite wall of a corridor).
//!   Optional: a cap `v_c` on the tangential speed (`|u_c| = v_c tanh(q / v_c)`, `q` the
//!   uncapped size) and a ramp `V / (V + V_r)` that makes it start smoothly at `d_d`.
//! * **Regularised heading** (`heading_epsilon = eps > 0`, m/s): the heading reference follows
//!   `a = u_d + eps r_hat` (`r_hat` the reference heading's unit vector; `-a` when driving in
//!   reverse) instead of `u_d`, so
//!   that it blends to the reference heading when `|u_d| -> 0`, and
//!   `theta_a' = (a x a') / (|a|^2 + eps^2)`, `omega_r = -k2 rho e_th + theta_a'` with
//!   `rho = |a|^2 / (|a|^2 + eps^2)`: both stay bounded and continuous where `a` vanishes.
//!   `v_r = u_d . h` is unchanged.
//! * **Lead limit** (`lead_speed_fraction = kappa`): the along-track part `a = k1 e . d` of the
//!   attraction (`e = z - z_r`, `d = z_r' / |z_r'|`) is replaced, when positive (robot ahead),
//!   by `c tanh(a / c)` with `c = kappa |z_r'|`: `u_d += (a - c tanh(a / c)) d`, with its exact
//!   derivative in `u_d'`.
//!
//! The acceleration feed-forward ([`KinematicOutput::ff`]) is `u_d'` without the potential's
//! and the circulation's Hessian terms, projected: `v_r'_ff = u_d'_ff . h + u_d . h'`,
//! `omega_r'_ff = -k2 rho (omega - theta_a')`.

use crate::math::{clamp_abs, dot};
use crate::params::Valid;
use crate::potential::PotentialEval;
use crate::reference::RefSample;
use crate::Vec2;

/// Which way the heading reference points (SPEC S6).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize), serde(rename_all = "snake_case"))]
pub enum HeadingMode {
    /// `theta_a` along `-u_d` (= `+E` in paper mode): the literal eq. 12, drives backwards.
    #[default]
    Reverse,
    /// `theta_a` along `u_d`: drives nose first.
    Forward,
}

impl crate::params::Value for HeadingMode {
    fn number(&self) -> Option<f64> {
        None
    }
}

crate::params! {
    /// Parameters of the kinematic law (SPEC S6), the scenario's `[controller.kinematic]`.
    /// Defaults are the paper scenario's (every option beyond the paper off). The potential's
    /// gain and bound serve every kinematic law that uses the potential.
    pub struct KinematicParams {
        /// The position gain k1 of eq. 12 (paper: sqrt(2)/4).
        k1: f64 = core::f64::consts::SQRT_2 / 4.0; "1/s", Valid::POSITIVE;
        /// The heading gain k2 of eq. 12 (paper: 2).
        k2: f64 = 2.0; "1/s", Valid::POSITIVE;
        /// The weight `sigma` of the reference-velocity feed-forward (paper: 0).
        sigma: f64 = 0.0; "", Valid::between(0.0, 1.0);
        /// The gain `g_V` on the avoidance potential's gradient in `E`, so that `g_V grad V` is
        /// in m; also used by the Kanayama law (paper: 1, the gradient added to `e` unscaled).
        potential_gain: f64 = 1.0; "m^2", Valid::NON_NEGATIVE;
        /// The heading convention: `"reverse"` (`theta_a` along `+E`, the literal eq. 12, drives
        /// backwards; paper) or `"forward"` (along the desired velocity, nose first).
        heading: HeadingMode = HeadingMode::Reverse; "", Valid::ANY;
        /// The circulation gain `gamma`: the tangential avoidance speed as a multiple of the
        /// normal one, `|u_c| = gamma k1 g_V |grad V|`, side chosen on entering the detection
        /// region and held (paper: 0, none).
        circulation_gain: f64 = 0.0; "", Valid::NON_NEGATIVE;
        /// The speed `eps` of the regularised heading law (`docs/laws.md`): the heading reference
        /// blends to the reference heading when `|u_d|` falls below about `eps` (paper: 0, S6's
        /// rule: hold the direction when `|u_d|^2 <= 1e-12`).
        heading_epsilon: f64 = 0.0; "m/s", Valid::NON_NEGATIVE;
        /// The lead limit `kappa`: when the robot is ahead of its moving reference, the
        /// along-track pull-back `k1 e . d` (`d` the reference's unit direction) is replaced by
        /// `c tanh(k1 e . d / c)`, `c = kappa |z_r'|`, so that a forward-driving robot slows down
        /// and lets the reference catch up instead of turning back (for `kappa < 1` it never
        /// drives against the reference's direction). Absent: no limit (paper).
        lead_speed_fraction: Option<f64> = None; "", Valid::POSITIVE;
        /// The cap `v_c` on the circulation speed: `|u_c| = v_c tanh(gamma k1 g_V |grad V| / v_c)`.
        /// Without it the tangential speed grows without bound near `d_s`, and a robot whose
        /// heading lags the turning `u_d` can be driven inward by it. Absent: no cap.
        circulation_speed: Option<f64> = None; "m/s", Valid::POSITIVE;
        /// The ramp `V_r` of the circulation, a value of the potential: the tangential term is
        /// multiplied by `V / (V + V_r)`, so that it grows from zero quadratically in the depth
        /// instead of linearly (`grad V` has a kink at `L = d_d`; without the ramp the direction
        /// of `u_d` turns abruptly on entering the detection region). Absent: no ramp.
        circulation_ramp: Option<f64> = None; "", Valid::POSITIVE;
        /// The limit on the heading-rate feed-forward `|theta_a'|` (with `heading_epsilon > 0`):
        /// where gradients of several obstacles nearly cancel, the direction of `u_d` can turn
        /// faster than the robot can, and the unlimited feed-forward only excites it. Absent: none.
        heading_rate_limit: Option<f64> = None; "rad/s", Valid::POSITIVE;
        /// The bound `c` on the avoidance term's speed `q = k g_V |grad V|` (`k = k1`, or `Kx`
        /// for the Kanayama law), applied as `c tanh(q / c)` (`docs/laws.md`). Absent: the
        /// safeguard every law carries (untouched up to 5 m/s, never above 10 m/s; paper mode
        /// never reaches it).
        repulsion_limit: Option<f64> = None; "m/s", Valid::POSITIVE;
    }
}

impl KinematicParams {
    /// The bound on the avoidance term that [`repulsion_limit`](Self::repulsion_limit) asks for.
    pub fn repulsion_bound(&self) -> crate::safety::RepulsionBound {
        self.repulsion_limit.map_or(crate::safety::SAFEGUARD, crate::safety::RepulsionBound::tanh)
    }
}

/// State of the kinematic law: the last defined heading-reference direction and the held
/// circulation side.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KinematicState {
    /// Unit vector `(cos theta_a, sin theta_a)`.
    pub dir: Vec2,
    /// Circulation side `s`: `+1` (counter-clockwise around the obstacle), `-1` (clockwise),
    /// `0` while outside every detection region (dimensionless).
    pub side: f64,
}

impl KinematicState {
    /// Start with the heading reference along the measured heading `theta` (rad).
    pub fn new(theta: f64) -> Self {
        let (s, c) = libm::sincos(theta);
        Self { dir: [c, s], side: 0.0 }
    }
}

/// What the kinematic law produces at one tick.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct KinematicOutput {
    /// Reference forward speed `v_r`, m/s.
    pub v_r: f64,
    /// Reference turning rate `omega_r`, rad/s.
    pub omega_r: f64,
    /// Time derivative of `v_r` along the measured motion, m/s^2.
    pub v_r_dot: f64,
    /// Time derivative of `omega_r` along the measured motion, rad/s^2 (terms that need the
    /// measured acceleration are left out).
    pub omega_r_dot: f64,
    /// The acceleration feed-forward `(v_r', omega_r')` of the dynamic law, m/s^2 and rad/s^2:
    /// the derivative along the measured motion with the avoidance potential's Hessian terms
    /// (and the circulation's) left out. Those make the feed-forward a positive feedback near
    /// an obstacle (the repulsion's Jacobian has a positive eigenvalue along the surface), so
    /// they are left to the feedback.
    pub ff: Vec2,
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

/// The planar cross product `a x b = a_x b_y - a_y b_x`.
#[inline]
pub fn cross(a: Vec2, b: Vec2) -> f64 {
    a[0] * b[1] - a[1] * b[0]
}

/// `J w`: `w` turned by +90 degrees.
#[inline]
fn perp(w: Vec2) -> Vec2 {
    [-w[1], w[0]]
}

/// Choose or keep the circulation side (see the module docs). `n` is the outward normal
/// (unnormalised), `d` the travel direction, `fallback` used when `n x d` gives no answer.
#[inline]
fn update_side(state: &mut KinematicState, n: Vec2, d: Vec2, fallback: Vec2) {
    let nn = libm::sqrt(dot(n, n));
    if nn == 0.0 {
        return;
    }
    let dn = libm::sqrt(dot(d, d));
    let c = if dn > 0.0 { cross(n, d) / (nn * dn) } else { 0.0 };
    if state.side == 0.0 {
        let c = if libm::fabs(c) > 1e-9 { c } else { cross(n, fallback) };
        state.side = if c < 0.0 { -1.0 } else { 1.0 };
    } else if state.side * c < -0.5 {
        state.side = -state.side;
    }
}

/// The smooth limit on the pull-back speed: `sat(a) = c tanh(a / c)` for `a > 0`, `a`
/// otherwise, with its partial derivatives `(sat, d sat/da, d sat/dc)`. C2 at `a = 0`.
#[inline]
fn lead_sat(a: f64, c: f64) -> (f64, f64, f64) {
    if a <= 0.0 {
        return (a, 1.0, 0.0);
    }
    let th = libm::tanh(a / c);
    let d = 1.0 - th * th;
    (c * th, d, th - a / c * d)
}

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
    kinematic_law_filtered(p, state, m, sincos, r, pot, |u, u_dot| (u, u_dot))
}

/// [`kinematic_law`] with `(u_d, u_d')` passed through `filter` before the heading law (the
/// safety layer's projection, [`crate::safety::project`]). With the identity it is
/// `kinematic_law`, bit for bit.
#[inline]
pub fn kinematic_law_filtered<F: FnOnce(Vec2, Vec2) -> (Vec2, Vec2)>(
    p: &KinematicParams,
    state: &mut KinematicState,
    m: &Measurement,
    sincos: (f64, f64),
    r: &RefSample,
    pot: &PotentialEval,
    filter: F,
) -> KinematicOutput {
    let (sin, cos) = sincos;
    let h = [cos, sin];
    let zdot = [m.v * cos, m.v * sin];
    let g = p.potential_gain;
    let e = [m.x - r.pos[0] + g * pot.grad[0], m.y - r.pos[1] + g * pot.grad[1]];
    let mut u_d = [p.sigma * r.vel[0] - p.k1 * e[0], p.sigma * r.vel[1] - p.k1 * e[1]];
    let mut u_d_dot = [
        p.sigma * r.acc[0] - p.k1 * (zdot[0] - r.vel[0] + g * pot.hess_w[0]),
        p.sigma * r.acc[1] - p.k1 * (zdot[1] - r.vel[1] + g * pot.hess_w[1]),
    ];
    // u_d' without the potential's and the circulation's Hessian terms (for the feed-forward)
    let mut ff_ud =
        [p.sigma * r.acc[0] - p.k1 * (zdot[0] - r.vel[0]), p.sigma * r.acc[1] - p.k1 * (zdot[1] - r.vel[1])];
    // |z_r'|^2, only where an option needs it (it is three library calls on a chip without an
    // f64 unit)
    let v2 = || dot(r.vel, r.vel);
    if let Some(kappa) = p.lead_speed_fraction {
        let v2 = v2();
        if v2 > 1e-12 {
            let vn = libm::sqrt(v2);
            let d = [r.vel[0] / vn, r.vel[1] / vn];
            let ad = dot(r.acc, d);
            let d_dot = [(r.acc[0] - ad * d[0]) / vn, (r.acc[1] - ad * d[1]) / vn];
            let et = [m.x - r.pos[0], m.y - r.pos[1]];
            let a = p.k1 * dot(et, d);
            let a_dot = p.k1 * (dot([zdot[0] - r.vel[0], zdot[1] - r.vel[1]], d) + dot(et, d_dot));
            let c = kappa * vn;
            let c_dot = kappa * ad;
            let (sat, s_a, s_c) = lead_sat(a, c);
            let sat_dot = s_a * a_dot + s_c * c_dot;
            for i in 0..2 {
                let du = (a - sat) * d[i];
                let du_dot = (a_dot - sat_dot) * d[i] + (a - sat) * d_dot[i];
                u_d[i] += du;
                u_d_dot[i] += du_dot;
                ff_ud[i] += du_dot;
            }
        }
    }
    if p.circulation_gain != 0.0 {
        if pot.in_detection {
            // travel direction: the reference's velocity, or (static reference) where the
            // tracking law alone would go, or the heading
            let travel = if v2() > 1e-12 {
                r.vel
            } else {
                [p.sigma * r.vel[0] - p.k1 * (m.x - r.pos[0]), p.sigma * r.vel[1] - p.k1 * (m.y - r.pos[1])]
            };
            update_side(state, [-pot.grad[0], -pot.grad[1]], travel, h);
        } else {
            state.side = 0.0;
        }
        // u_c = -s f J grad V, f = gamma k1 g_V (uncapped) or c(q) / |grad V| with
        // c(q) = v_c tanh(q / v_c), q = gamma k1 g_V |grad V| (capped at v_c)
        // ramp r(V) = V / (V + V_r) so the tangential term starts quadratically at d_d
        let (ramp, ramp_dot) = match p.circulation_ramp {
            Some(vr) => {
                let den = pot.value + vr;
                (pot.value / den, vr / (den * den) * dot(pot.grad, zdot))
            }
            None => (1.0, 0.0),
        };
        let f0 = p.circulation_gain * p.k1 * g;
        let gn = libm::sqrt(dot(pot.grad, pot.grad));
        let (f, f_dot) = match p.circulation_speed {
            Some(vc) if gn > 1e-12 => {
                let gn_dot = dot(pot.grad, pot.hess_w) / gn;
                let th = libm::tanh(f0 * gn / vc);
                let c = vc * th;
                let c_dot = (1.0 - th * th) * f0 * gn_dot;
                (c / gn, c_dot / gn - c * gn_dot / (gn * gn))
            }
            _ => (f0, 0.0),
        };
        let (f, f_dot) = (f * ramp, f_dot * ramp + f * ramp_dot);
        let s = -state.side;
        let jg = perp(pot.grad);
        let jh = perp(pot.hess_w);
        for i in 0..2 {
            u_d[i] += s * f * jg[i];
            u_d_dot[i] += s * (f_dot * jg[i] + f * jh[i]);
        }
    }
    let (u_d, u_d_dot) = filter(u_d, u_d_dot);
    if p.heading_epsilon > 0.0 {
        return regularised_heading(p, state, m, h, r, u_d, u_d_dot, ff_ud);
    }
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
    let w_dot = -p.k2 * (m.omega - theta_a_dot);
    KinematicOutput {
        v_r,
        omega_r: -p.k2 * e_th + theta_a_dot,
        v_r_dot: dot(u_d_dot, h) + dot(u_d, hdot),
        // omega_r' ~ -k2 e_th' with e_th' = omega - theta_a' (theta_a'' left out)
        omega_r_dot: w_dot,
        ff: [dot(ff_ud, h) + dot(u_d, hdot), w_dot],
        e_th,
        theta_a_dot,
        u_d,
        u_d_dot,
    }
}

/// The heading law with `heading_epsilon > 0` (module docs).
#[inline]
#[allow(clippy::too_many_arguments)]
fn regularised_heading(
    p: &KinematicParams,
    state: &mut KinematicState,
    m: &Measurement,
    h: Vec2,
    r: &RefSample,
    u_d: Vec2,
    u_d_dot: Vec2,
    ff_ud: Vec2,
) -> KinematicOutput {
    let eps = p.heading_epsilon;
    let (rs, rc) = libm::sincos(r.heading);
    let v2 = dot(r.vel, r.vel);
    let w_ref = if v2 > 1e-12 { cross(r.vel, r.acc) / v2 } else { 0.0 };
    let sgn = match p.heading {
        HeadingMode::Reverse => -1.0,
        HeadingMode::Forward => 1.0,
    };
    // the heading target, in the driving direction: a = sgn (u_d + eps r_hat)
    let a = [sgn * (u_d[0] + eps * rc), sgn * (u_d[1] + eps * rs)];
    let a_dot = [sgn * (u_d_dot[0] - eps * w_ref * rs), sgn * (u_d_dot[1] + eps * w_ref * rc)];
    let n2 = dot(a, a);
    if n2 > 1e-24 {
        let n = libm::sqrt(n2);
        state.dir = [a[0] / n, a[1] / n];
    }
    let reg = n2 + eps * eps;
    let mut theta_a_dot = cross(a, a_dot) / reg;
    if let Some(lim) = p.heading_rate_limit {
        // not f64::clamp, which panics on a NaN or negative bound (no panic path in the step)
        theta_a_dot = clamp_abs(theta_a_dot, lim);
    }
    let rho = n2 / reg;
    let d = state.dir;
    let e_th = libm::atan2(h[1] * d[0] - h[0] * d[1], dot(h, d));
    let hdot = [-m.omega * h[1], m.omega * h[0]];
    let w_dot = -p.k2 * rho * (m.omega - theta_a_dot);
    KinematicOutput {
        v_r: dot(u_d, h),
        omega_r: -p.k2 * rho * e_th + theta_a_dot,
        v_r_dot: dot(u_d_dot, h) + dot(u_d, hdot),
        omega_r_dot: w_dot,
        ff: [dot(ff_ud, h) + dot(u_d, hdot), w_dot],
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
