//! Bounded repulsion and the safety layer (issue 11; `docs/laws.md`, "Safe in clutter").
//!
//! # Bounded repulsion
//!
//! The avoidance term of a kinematic law is a velocity, `q = k g_V grad V` (`k = k1` for the
//! S6 law, `Kx` for Kanayama's), and `|grad V|` grows without bound as `L -> d_s`. A
//! [`RepulsionBound`] replaces it by `f(|q|) q / |q|` with
//!
//! ```text
//! f(q) = q                                  for q <= q_lin
//! f(q) = q_lin + c tanh((q - q_lin) / c),   c = q_max - q_lin, for q > q_lin
//! ```
//!
//! which is C2 (`f' = 1`, `f'' = 0` on both sides of `q_lin`) and below `q_max`. Its
//! derivative along the motion is the Jacobian of the radial map applied to `q'`:
//! `DB q' = f'(|q|) (n . q') n + f(|q|) / |q| (q' - (n . q') n)`, `n = q / |q|`, so the law's
//! `u_d'` and `theta_a'` stay consistent with the bounded term. Below `q_lin` the potential is
//! passed on untouched (same bits): every law carries [`SAFEGUARD`] (identity up to 5 m/s, far
//! beyond anything paper mode reaches, 0.79 m/s), so a command can no longer grow without bound,
//! and paper mode is bit for bit what it was.
//!
//! # The safety layer
//!
//! At torque level the clearance `h_i = L_i - d_s - margin` has relative degree 2. The layer
//! keeps, for each of the nearest obstacles (at most [`MAX_NEARBY`], those with `L < range`),
//! the first-order barrier condition on the planar velocity
//!
//! ```text
//! (z' - c_i') . n_i >= -beta(h_i),    beta(h) = min(alpha h, sqrt(2 a_b h))  (h > 0),  alpha h (h <= 0)
//! ```
//!
//! (`n_i = grad L_i`, `c_i'` the obstacle's velocity), a braking-distance-aware barrier: the
//! square root is the speed from which the robot can still stop within `h` at deceleration
//! `a_b` (Fox, Burgard and Thrun 1997, admissible velocities), the linear part the class-K
//! function of a CBF (Ames et al. 2017/2019). `a_b` is the smaller of `brake_decel` and
//! `brake_fraction` times the deceleration the torque limit allows (`2 tau_max / (r m)`),
//! so the bound knows the actuators. The condition is enforced three times:
//!
//! 1. [`project`]: the S6 law's desired velocity `u_d` is projected (least squares) onto the
//!    half-planes, so the robot slides along the boundary instead of pushing into it;
//! 2. [`speed_interval`]: the reference speed `v_r` is clamped to the interval of speeds along
//!    the heading that satisfy every condition, and to `speed_limit`; `omega_r` to
//!    `turn_rate_limit`;
//! 3. the second-order part ([`accel_cap`]): when an obstacle sets an end of that interval the
//!    forward acceleration is capped at `K_STOP (v_end - v)` (a high-order CBF on the speed, with
//!    the end clipped at zero: it never asks for more than braking to a stop), and when wheel
//!    torques saturate [`allocate`] gives braking priority over turning, keeping
//!    `turn_reserve` of the limit for turning.
//!
//! Nothing here allocates; every loop is bounded by [`MAX_NEARBY`].

use crate::math::{clamp_abs, dot, norm};
use crate::params::Valid;
use crate::potential::{Near, PotentialEval, MAX_NEARBY};
use crate::Vec2;

/// A smooth bound on the avoidance velocity (module docs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RepulsionBound {
    /// Asymptote `q_max` of the bounded avoidance speed, m/s (`> linear`).
    pub limit: f64,
    /// Speed `q_lin` up to which the avoidance term is left untouched, m/s (`0 <= linear < limit`).
    pub linear: f64,
}

/// The bound every law carries: untouched up to 5 m/s, never above 10 m/s.
pub const SAFEGUARD: RepulsionBound = RepulsionBound { limit: 10.0, linear: 5.0 };

impl Default for RepulsionBound {
    fn default() -> Self {
        SAFEGUARD
    }
}

impl RepulsionBound {
    /// A pure `c tanh(q / c)` bound at `limit` m/s.
    pub fn tanh(limit: f64) -> Self {
        Self { limit, linear: 0.0 }
    }

    /// `f(q)` and `f'(q)` (module docs).
    #[inline]
    pub fn radial(&self, q: f64) -> (f64, f64) {
        if q <= self.linear {
            return (q, 1.0);
        }
        let c = self.limit - self.linear;
        let th = libm::tanh((q - self.linear) / c);
        (self.linear + c * th, 1.0 - th * th)
    }

    /// The potential with its gradient bounded so that `k |grad V| <= limit` (`k` in m/s per
    /// unit of `grad V`, i.e. the law's gain times `g_V`), and its Hessian product replaced by
    /// the bounded gradient's time derivative. Untouched (same bits) where `k |grad V| <= linear`.
    #[inline]
    pub fn apply(&self, pot: &PotentialEval, k: f64) -> PotentialEval {
        let gn = norm(pot.grad);
        let q = k * gn;
        // a NaN has nothing to bound either
        if q.is_nan() || q <= self.linear {
            return *pot;
        }
        let (f, fp) = self.radial(q);
        let s = f / q;
        let n = [pot.grad[0] / gn, pot.grad[1] / gn];
        let r = dot(n, pot.hess_w);
        let (g, h) = (pot.grad, pot.hess_w);
        PotentialEval {
            grad: [s * g[0], s * g[1]],
            hess_w: [s * h[0] + (fp - s) * r * n[0], s * h[1] + (fp - s) * r * n[1]],
            ..*pot
        }
    }
}

crate::params! {
    /// Parameters of the safety layer (module docs), the scenario's `[controller.safety]`.
    /// Defaults are the `enhanced` law's.
    pub struct SafetyParams {
        /// On or off: a table that is present is on unless this says otherwise.
        enabled: bool = true; "", Valid::ANY;
        /// The margin added to `d_s` in the clearance `h = L - d_s - margin`.
        margin: f64 = 0.05; "m", Valid::NON_NEGATIVE;
        /// The linear class-K gain `alpha` of the barrier.
        alpha: f64 = 2.0; "1/s", Valid::POSITIVE;
        /// The largest deceleration `a_b` the barrier counts on.
        brake_decel: f64 = 2.0; "m/s^2", Valid::POSITIVE;
        /// The share of the torque-limited deceleration `2 tau_max / (r m)` the barrier counts
        /// on (the rest is left for turning and model error).
        brake_fraction: f64 = 0.5; "", Valid::FRACTION;
        /// The largest reference speed `|v_r|`.
        speed_limit: f64 = 1.0; "m/s", Valid::POSITIVE;
        /// The largest reference turning rate `|omega_r|`.
        turn_rate_limit: f64 = 3.0; "rad/s", Valid::POSITIVE;
        /// The share of the wheel torque limit kept for turning while braking under saturation.
        turn_reserve: f64 = 0.3; "", Valid::BELOW_ONE;
        /// Obstacles with a surface distance `L < range` are looked at.
        range: f64 = 1.0; "m", Valid::POSITIVE;
    }
}

/// Gain of the second-order (acceleration) barrier, 1/s.
pub const K_STOP: f64 = 20.0;

/// One barrier condition `w . n + k omega >= rhs` on the planar velocity `w` (m/s) and the
/// turning rate `omega` (rad/s).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Barrier {
    /// Unit normal `n` (pointing away from the obstacle).
    pub n: Vec2,
    /// Right-hand side, m/s: `-beta(h) + c' . n`.
    pub rhs: f64,
    /// How turning moves the footprint's nearest point along `n`: `n . perp(lever)`, m/rad
    /// (zero for a point robot).
    pub k: f64,
}

/// The barriers of one tick.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Barriers {
    /// The conditions; the first `len` are used.
    pub items: [Barrier; MAX_NEARBY],
    /// How many.
    pub len: usize,
}

impl Barriers {
    /// The conditions in use.
    #[inline]
    pub fn as_slice(&self) -> &[Barrier] {
        &self.items[..self.len.min(MAX_NEARBY)]
    }
}

impl SafetyParams {
    /// The deceleration `a_b` the barrier counts on (m/s^2) for a robot of `mass` (kg) and
    /// `wheel_radius` (m) with an optional per-wheel torque limit (N m).
    pub fn brake(&self, mass: f64, wheel_radius: f64, torque_limit: Option<f64>) -> f64 {
        match torque_limit {
            Some(lim) => self.brake_decel.min(self.brake_fraction * 2.0 * lim / (wheel_radius * mass)),
            None => self.brake_decel,
        }
    }

    /// `beta(h)` of the module docs, m/s, for the deceleration `a_b` (m/s^2).
    #[inline]
    pub fn beta(&self, h: f64, a_b: f64) -> f64 {
        if h <= 0.0 {
            self.alpha * h
        } else {
            let lin = self.alpha * h;
            let brake = libm::sqrt(2.0 * a_b * h);
            if lin < brake {
                lin
            } else {
                brake
            }
        }
    }

    /// `beta(h)` for a robot that reacts `lag` seconds after a command (a velocity-driven robot,
    /// [`crate::velocity`]), m/s, with the deceleration `a_b` (m/s^2); `lag = 0` is
    /// [`beta`](Self::beta). Two changes (`docs/velocity.md`, "The lag in the safety layer"):
    ///
    /// * the braking part: moving on at `v` for `lag`, then braking at `a_b`, the robot needs
    ///   `v lag + v^2 / (2 a_b)` to stop, which is at most `h` for
    ///   `v <= a_b (sqrt(lag^2 + 2 h / a_b) - lag) = 2 h / (sqrt(lag^2 + 2 h / a_b) + lag)`;
    /// * the linear part: `h' = -alpha h` through a first-order lag `lag` is
    ///   `lag h'' + h' + alpha h = 0`, which does not overshoot (h stays positive) for
    ///   `alpha <= 1 / (4 lag)`; the gain is lowered to that where it is larger.
    #[inline]
    pub fn beta_with_lag(&self, h: f64, a_b: f64, lag: f64) -> f64 {
        if lag <= 0.0 {
            return self.beta(h, a_b);
        }
        let alpha = self.alpha.min(0.25 / lag);
        if h <= 0.0 {
            alpha * h
        } else {
            let lin = alpha * h;
            let brake = 2.0 * h / (libm::sqrt(lag * lag + 2.0 * h / a_b) + lag);
            if lin < brake {
                lin
            } else {
                brake
            }
        }
    }

    /// The barrier conditions of the obstacles in `near`.
    #[inline]
    pub fn barriers(&self, near: &[Near], a_b: f64) -> Barriers {
        let mut b = Barriers::default();
        for (slot, o) in b.items.iter_mut().zip(near) {
            let h = o.l - o.d_s - self.margin;
            let k = o.normal[1] * o.lever[0] - o.normal[0] * o.lever[1];
            *slot = Barrier { n: o.normal, rhs: -self.beta(h, a_b) + dot(o.velocity, o.normal), k };
            b.len += 1;
        }
        b
    }

    /// [`barriers`](Self::barriers) for a robot that reacts `lag` seconds late
    /// ([`beta_with_lag`](Self::beta_with_lag)).
    #[inline]
    pub fn barriers_with_lag(&self, near: &[Near], a_b: f64, lag: f64) -> Barriers {
        let mut b = Barriers::default();
        for o in near.iter().take(MAX_NEARBY) {
            let h = o.l - o.d_s - self.margin;
            let k = o.normal[1] * o.lever[0] - o.normal[0] * o.lever[1];
            b.items[b.len] =
                Barrier { n: o.normal, rhs: -self.beta_with_lag(h, a_b, lag) + dot(o.velocity, o.normal), k };
            b.len += 1;
        }
        b
    }
}

impl Barriers {
    /// The conditions on the planar velocity alone with the turning rate `omega` (rad/s) fixed:
    /// `w . n >= rhs - k omega` (the same conditions for a point robot, whose `k` is zero).
    #[inline]
    pub fn at_turn_rate(&self, omega: f64) -> Barriers {
        self.at_turn_rates(omega, omega)
    }

    /// The conditions on the planar velocity alone for every turning rate between `a` and `b`
    /// (rad/s): `w . n >= rhs - min(k a, k b)`, the harder end of each (the conditions are
    /// linear in the rate, so holding at both ends holds in between). A robot whose turning
    /// lags its command (velocity drive) passes through every rate from the measured one to the
    /// commanded one; its speed must not count on a turn it has not reached.
    #[inline]
    pub fn at_turn_rates(&self, a: f64, b: f64) -> Barriers {
        let mut out = *self;
        for c in &mut out.items[..self.len.min(MAX_NEARBY)] {
            if c.k != 0.0 {
                let (ka, kb) = (c.k * a, c.k * b);
                c.rhs -= if ka < kb { ka } else { kb };
            }
        }
        out
    }
}

/// The interval of turning rates (rad/s) the conditions allow at the planar velocity `zdot`
/// (m/s), within `[-limit, limit]`: `k omega >= rhs - zdot . n` for every condition that turning
/// moves. A violated condition whose corner turning barely moves (small `k`) asks for a huge
/// rate: it gets at most `limit`, as a violated speed barrier gets at most the speed limit. If
/// the conditions contradict each other the interval shrinks to the rate between them nearest
/// standstill: spinning a box faster to escape one corner swings another into what it contradicts
/// (their midpoint, once used here, had a Jackal-sized box spinning at 8 rad/s into a wall).
#[inline]
pub fn turn_interval(b: &[Barrier], zdot: Vec2, limit: f64) -> (f64, f64) {
    let (mut lo, mut hi) = (-limit, limit);
    for c in b {
        if libm::fabs(c.k) > 1e-9 {
            let w = (c.rhs - dot(zdot, c.n)) / c.k;
            if c.k > 0.0 {
                lo = lo.max(w.min(limit));
            } else {
                hi = hi.min(w.max(-limit));
            }
        }
    }
    if lo > hi {
        // every rate in [hi, lo] breaks one of the two; the one nearest zero
        let w = clamp_to(0.0, hi, lo);
        (w, w)
    } else {
        (lo, hi)
    }
}

/// Tolerance of the feasibility tests, m/s.
const FEASIBLE: f64 = 1e-12;

#[inline]
fn violation(b: &[Barrier], u: Vec2) -> f64 {
    let mut worst = 0.0;
    for c in b {
        let v = c.rhs - dot(u, c.n);
        if v > worst {
            worst = v;
        }
    }
    worst
}

/// The least-squares projection of `u` (m/s) onto `{w : w . n_i >= rhs_i}`, with the number of
/// active conditions (0, 1 or 2) and the normal of the active one (when one). Exact in the
/// plane: the minimiser lies on at most two boundary lines, so every single and pairwise
/// candidate is tried. If the set is empty, the candidate with the smallest worst violation.
#[inline]
pub fn project(b: &[Barrier], u: Vec2) -> (Vec2, usize, Vec2) {
    if violation(b, u) <= FEASIBLE {
        return (u, 0, [0.0; 2]);
    }
    let mut best = u;
    let mut best_key = (violation(b, u), f64::INFINITY);
    let mut active = (0usize, [0.0; 2]);
    let mut consider = |w: Vec2, k: usize, n: Vec2| {
        let d = [w[0] - u[0], w[1] - u[1]];
        let key = (violation(b, w).max(FEASIBLE), dot(d, d));
        if key.0 < best_key.0 || (key.0 == best_key.0 && key.1 < best_key.1) {
            best = w;
            best_key = key;
            active = (k, n);
        }
    };
    for (i, c) in b.iter().enumerate() {
        let s = c.rhs - dot(u, c.n);
        if s > 0.0 {
            consider([u[0] + s * c.n[0], u[1] + s * c.n[1]], 1, c.n);
        }
        for d in b.iter().skip(i + 1) {
            let det = c.n[0] * d.n[1] - c.n[1] * d.n[0];
            if libm::fabs(det) > 1e-9 {
                let w = [(c.rhs * d.n[1] - d.rhs * c.n[1]) / det, (c.n[0] * d.rhs - d.n[0] * c.rhs) / det];
                consider(w, 2, [0.0; 2]);
            }
        }
    }
    (best, active.0, active.1)
}

/// The interval of reference speeds the safety layer allows along the heading `h`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpeedInterval {
    /// Lowest speed, m/s.
    pub lo: f64,
    /// Highest speed, m/s.
    pub hi: f64,
    /// True if an obstacle (not the speed limit) sets `lo`.
    pub lo_obstacle: bool,
    /// True if an obstacle sets `hi`.
    pub hi_obstacle: bool,
}

/// Speeds `v` with `v (h . n_i) >= rhs_i` for every condition and `|v| <= speed_limit` (m/s).
/// A condition that asks for more than `speed_limit` (a violated barrier whose normal is nearly
/// across the heading: `rhs / (h . n)` grows without bound) asks for `speed_limit`. If the
/// conditions contradict each other (`lo > hi`: one asks to move away from an obstacle, another
/// not to move towards one), the interval shrinks to the speed between the two demands nearest
/// standstill: the robot stops rather than driving into one obstacle to get away from another
/// (the turning rate is left to resolve it).
#[inline]
pub fn speed_interval(b: &[Barrier], h: Vec2, speed_limit: f64) -> SpeedInterval {
    let mut s = SpeedInterval { lo: -speed_limit, hi: speed_limit, lo_obstacle: false, hi_obstacle: false };
    for c in b {
        let a = dot(h, c.n);
        if a > 1e-9 {
            let v = c.rhs / a;
            if v > s.lo {
                s.lo = if v < speed_limit { v } else { speed_limit };
                s.lo_obstacle = true;
            }
        } else if a < -1e-9 {
            let v = c.rhs / a;
            if v < s.hi {
                s.hi = if v > -speed_limit { v } else { -speed_limit };
                s.hi_obstacle = true;
            }
        }
    }
    if s.lo > s.hi {
        let v = clamp_to(0.0, s.hi, s.lo);
        s.lo = v;
        s.hi = v;
    }
    s
}

/// Clamp `x` to `[lo, hi]` (`lo <= hi`); no panic path, unlike `f64::clamp`.
#[inline]
pub fn clamp_to(x: f64, lo: f64, hi: f64) -> f64 {
    if x < lo {
        lo
    } else if x > hi {
        hi
    } else {
        x
    }
}

/// The forward acceleration `u_v` (m/s^2) capped by the second-order barrier: with the speed
/// `v` (m/s) and the interval `s`, `u_v <= K_STOP (max(hi, 0) - v)` when an obstacle sets `hi`
/// and `u_v >= K_STOP (min(lo, 0) - v)` when one sets `lo`.
#[inline]
pub fn accel_cap(u_v: f64, v: f64, s: &SpeedInterval) -> f64 {
    let mut u = u_v;
    if s.hi_obstacle {
        let cap = K_STOP * (if s.hi > 0.0 { s.hi } else { 0.0 } - v);
        if u > cap {
            u = cap;
        }
    }
    if s.lo_obstacle {
        let cap = K_STOP * (if s.lo < 0.0 { s.lo } else { 0.0 } - v);
        if u < cap {
            u = cap;
        }
    }
    u
}

/// Wheel torques `(tau_r, tau_l)` (N m) within `limit` from the forward part `fwd` (the same
/// torque on both wheels) and the turning part `turn` (opposite torques), braking first: the
/// forward part keeps up to `(1 - reserve) limit`, the turning part gets what is left (at
/// least `reserve limit`).
#[inline]
pub fn allocate(fwd: f64, turn: f64, limit: f64, reserve: f64) -> Vec2 {
    let f = clamp_abs(fwd, (1.0 - reserve) * limit);
    let room = limit - libm::fabs(f);
    let t = clamp_abs(turn, if room > 0.0 { room } else { 0.0 });
    [f + t, f - t]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn radial_bound_is_c1_bounded_and_identity_below_the_knee() {
        let b = SAFEGUARD;
        assert_eq!(b.radial(3.0), (3.0, 1.0));
        let (f, fp) = b.radial(5.0 + 1e-9);
        assert!((f - 5.0).abs() < 1e-8 && (fp - 1.0).abs() < 1e-12);
        assert!(b.radial(1e12).0 <= 10.0);
        let t = RepulsionBound::tanh(1.0);
        // tanh(1) = 0.7615941559557649
        assert!((t.radial(1.0).0 - 0.7615941559557649).abs() < 1e-15);
        for k in 1..1000 {
            let q = 0.01 * k as f64;
            let (f1, d1) = t.radial(q);
            let (f2, _) = t.radial(q + 1e-6);
            assert!(f1 < 1.0 && f2 > f1);
            assert!(((f2 - f1) / 1e-6 - d1).abs() < 1e-5);
        }
    }

    #[test]
    fn apply_leaves_small_repulsion_untouched_and_bounds_large() {
        let p =
            PotentialEval { value: 1.0, grad: [3.0, 4.0], hess_w: [0.5, -0.25], violated: false, in_detection: true };
        assert_eq!(SAFEGUARD.apply(&p, 0.5), p);
        let b = RepulsionBound::tanh(1.0).apply(&p, 1.0);
        // |q| = 5: |grad_b| = tanh(5)
        assert!((norm(b.grad) - libm::tanh(5.0)).abs() < 1e-14);
        assert!((b.grad[0] / b.grad[1] - 0.75).abs() < 1e-14);
    }

    /// Hand values: a corner that turning moves 1 cm per radian, 0.1 m/s inside its barrier,
    /// asks for 10 rad/s and gets the 3 rad/s limit (the midpoint of 10 and 3, 6.5 rad/s, before);
    /// two corners asking for at least 2 rad/s and at most 1 rad/s get 1 rad/s, the rate between
    /// them nearest standstill (their midpoint, 1.5, before); asking for at least 1 and at most
    /// -1 rad/s gives 0.
    #[test]
    fn turn_interval_hand_values() {
        let c = |rhs: f64, k: f64| Barrier { n: [1.0, 0.0], rhs, k };
        assert_eq!(turn_interval(&[c(0.1, 0.01)], [0.0; 2], 3.0), (3.0, 3.0));
        assert_eq!(turn_interval(&[c(0.1, -0.01)], [0.0; 2], 3.0), (-3.0, -3.0));
        // 0.2 w >= 0.4 (w >= 2) and -0.2 w >= -0.2 (w <= 1)
        assert_eq!(turn_interval(&[c(0.4, 0.2), c(-0.2, -0.2)], [0.0; 2], 3.0), (1.0, 1.0));
        // 0.2 w >= 0.2 (w >= 1) and -0.2 w >= 0.2 (w <= -1)
        assert_eq!(turn_interval(&[c(0.2, 0.2), c(0.2, -0.2)], [0.0; 2], 3.0), (0.0, 0.0));
        // the planar velocity counts: zdot . n = 0.3 leaves 0.1 for the turn, w >= 0.5
        let (lo, hi) = turn_interval(&[c(0.4, 0.2)], [0.3, 0.0], 3.0);
        assert!((lo - 0.5).abs() < 1e-12 && hi == 3.0, "{lo} {hi}");
    }

    /// A corner whose condition turning helps (`k = 0.2` m/rad, `w . n >= 0.1 - 0.2 omega`):
    /// turning at 1 rad/s leaves `w . n >= -0.1`, at 0 rad/s `w . n >= 0.1`; between the two
    /// rates (in either order) the harder, 0.1. A point robot's condition (`k = 0`) is untouched.
    #[test]
    fn at_turn_rates_hand_values() {
        let mut b = Barriers::default();
        b.items[0] = Barrier { n: [1.0, 0.0], rhs: 0.1, k: 0.2 };
        b.items[1] = Barrier { n: [0.0, 1.0], rhs: -0.3, k: 0.0 };
        b.len = 2;
        assert!((b.at_turn_rate(1.0).items[0].rhs - -0.1).abs() < 1e-15);
        for (a, c) in [(1.0, 0.0), (0.0, 1.0)] {
            let r = b.at_turn_rates(a, c);
            assert!((r.items[0].rhs - 0.1).abs() < 1e-15, "{}", r.items[0].rhs);
            assert_eq!(r.items[1].rhs, -0.3);
        }
        // both rates on the harmful side: the larger harm, -0.2 * -2
        assert!((b.at_turn_rates(-1.0, -2.0).items[0].rhs - 0.5).abs() < 1e-15);
    }

    proptest::proptest! {
        /// A planar velocity that meets the conditions of [`Barriers::at_turn_rates`] meets
        /// those at every turning rate between the two ends.
        #[test]
        fn at_turn_rates_hold_in_between(k in -0.3f64..0.3, rhs in -1.0f64..1.0, a in -3.0f64..3.0,
                                         c in -3.0f64..3.0, s in 0.0f64..1.0, v in -2.0f64..2.0) {
            let mut b = Barriers::default();
            b.items[0] = Barrier { n: [1.0, 0.0], rhs, k };
            b.len = 1;
            let both = b.at_turn_rates(a, c).items[0].rhs;
            let mid = b.at_turn_rate(a + s * (c - a)).items[0].rhs;
            if v >= both {
                proptest::prop_assert!(v >= mid - 1e-12, "{} {} {}", v, both, mid);
            }
            // and it is no harder than it must be: one of the two ends gives it exactly
            let ends = b.at_turn_rate(a).items[0].rhs.max(b.at_turn_rate(c).items[0].rhs);
            proptest::prop_assert!((both - ends).abs() < 1e-12);
        }

        /// The bounded gradient's time derivative is what `apply` puts in `hess_w`: move along
        /// `grad(t) = g0 + t hw` and difference.
        #[test]
        fn bounded_hessian_is_the_derivative(gx in -20.0f64..20.0, gy in -20.0f64..20.0,
                                            hx in -5.0f64..5.0, hy in -5.0f64..5.0, k in 0.05f64..2.0) {
            let b = RepulsionBound { limit: 2.0, linear: 0.5 };
            let at = |t: f64| PotentialEval { grad: [gx + t * hx, gy + t * hy], hess_w: [hx, hy], ..Default::default() };
            let e = 1e-6;
            let (p, m) = (b.apply(&at(e), k), b.apply(&at(-e), k));
            let c = b.apply(&at(0.0), k);
            proptest::prop_assert!(k * norm(c.grad) <= 2.0 + 1e-12);
            for i in 0..2 {
                let fd = (p.grad[i] - m.grad[i]) / (2.0 * e);
                proptest::prop_assert!((fd - c.hess_w[i]).abs() < 1e-5 * (1.0 + fd.abs()), "{} vs {}", fd, c.hess_w[i]);
            }
        }

        /// The projection is feasible when the set is non-empty, and no feasible point among
        /// many samples is nearer.
        #[test]
        fn projection_is_feasible_and_nearest(a0 in 0.0f64..6.3, a1 in 0.0f64..6.3, a2 in 0.0f64..6.3,
                                              r0 in -1.0f64..0.3, r1 in -1.0f64..0.3, r2 in -1.0f64..0.3,
                                              ux in -2.0f64..2.0, uy in -2.0f64..2.0) {
            let mk = |a: f64, r: f64| Barrier { n: [libm::cos(a), libm::sin(a)], rhs: r, k: 0.0 };
            let b = [mk(a0, r0), mk(a1, r1), mk(a2, r2)];
            let (w, _, _) = project(&b, [ux, uy]);
            let feasible_exists = (0..400).any(|k| {
                let p = [-2.0 + 0.2 * (k % 20) as f64, -2.0 + 0.2 * (k / 20) as f64];
                violation(&b, p) <= 0.0
            });
            if feasible_exists {
                proptest::prop_assert!(violation(&b, w) <= 1e-9);
                let dw = (w[0] - ux).hypot(w[1] - uy);
                for k in 0..1600 {
                    let p = [-2.0 + 0.1 * (k % 40) as f64, -2.0 + 0.1 * (k / 40) as f64];
                    if violation(&b, p) <= 0.0 {
                        proptest::prop_assert!((p[0] - ux).hypot(p[1] - uy) >= dw - 1e-9);
                    }
                }
            }
        }

        /// Conditions that contradict each other give the one speed between their demands that
        /// is nearest standstill: never a dash towards one obstacle to get away from another.
        #[test]
        fn contradicting_conditions_give_the_speed_nearest_standstill(r0 in 0.01f64..2.0, r1 in -0.5f64..2.0) {
            // behind (normal along the heading): v >= r0 ; ahead: -v >= r1, i.e. v <= -r1
            let b = [Barrier { n: [1.0, 0.0], rhs: r0, k: 0.0 }, Barrier { n: [-1.0, 0.0], rhs: r1, k: 0.0 }];
            let s = speed_interval(&b, [1.0, 0.0], 1.0);
            let (lo, hi) = (r0.min(1.0), (-r1).max(-1.0));
            if lo > hi {
                let want = if hi > 0.0 { hi } else if lo < 0.0 { lo } else { 0.0 };
                proptest::prop_assert_eq!((s.lo, s.hi), (want, want));
            } else {
                proptest::prop_assert_eq!((s.lo, s.hi), (lo, hi));
            }
        }

        /// The turning rates a footprint's corners allow stay within the turn-rate limit,
        /// however violated a barrier whose corner turning barely moves; rates inside the
        /// interval satisfy every condition when the interval came from no contradiction.
        #[test]
        fn turning_rates_stay_within_the_limit(k0 in -0.3f64..0.3, k1 in -0.3f64..0.3, r0 in -1.0f64..1.0,
                                               r1 in -1.0f64..1.0, zx in -1.0f64..1.0, f in 0.0f64..1.0) {
            let b = [Barrier { n: [1.0, 0.0], rhs: r0, k: k0 }, Barrier { n: [0.0, 1.0], rhs: r1, k: k1 }];
            let z = [zx, 0.0];
            let (lo, hi) = turn_interval(&b, z, 3.0);
            proptest::prop_assert!(-3.0 <= lo && lo <= hi && hi <= 3.0, "{} {}", lo, hi);
            let w = lo + f * (hi - lo);
            let ok = |w: f64| b.iter().all(|c| c.k.abs() <= 1e-9 || dot(z, c.n) + c.k * w >= c.rhs - 1e-9);
            // a satisfiable pair (some rate within the limit satisfies both) gives only such rates
            if (0..=600).any(|i| ok(-3.0 + 0.01 * i as f64)) {
                proptest::prop_assert!(ok(w), "{} in [{}, {}]", w, lo, hi);
            }
        }

        /// Every speed in the interval satisfies every condition along the heading.
        #[test]
        fn speeds_in_the_interval_are_safe(a0 in 0.0f64..6.3, a1 in 0.0f64..6.3, r0 in -1.0f64..0.2,
                                           r1 in -1.0f64..0.2, th in 0.0f64..6.3, f in 0.0f64..1.0) {
            let mk = |a: f64, r: f64| Barrier { n: [libm::cos(a), libm::sin(a)], rhs: r, k: 0.0 };
            let b = [mk(a0, r0), mk(a1, r1)];
            let h = [libm::cos(th), libm::sin(th)];
            let s = speed_interval(&b, h, 1.0);
            // never past the speed limit, however a violated barrier leans across the heading
            proptest::prop_assert!(s.lo <= s.hi && s.hi <= 1.0 && s.lo >= -1.0);
            if r0 <= 0.0 && r1 <= 0.0 {
                // zero is always safe then: the interval is not empty
                let v = s.lo + f * (s.hi - s.lo);
                for c in &b {
                    proptest::prop_assert!(v * dot(h, c.n) >= c.rhs - 1e-12);
                }
            }
        }

        /// Allocated torques stay within the limit and braking keeps its share.
        #[test]
        fn allocation_respects_the_limit(fwd in -5.0f64..5.0, turn in -5.0f64..5.0, lim in 0.1f64..3.0, res in 0.0f64..0.9) {
            let w = allocate(fwd, turn, lim, res);
            proptest::prop_assert!(w[0].abs() <= lim + 1e-12 && w[1].abs() <= lim + 1e-12);
            let f = 0.5 * (w[0] + w[1]);
            proptest::prop_assert!((f - clamp_abs(fwd, (1.0 - res) * lim)).abs() < 1e-12);
        }
    }

    #[test]
    fn beta_with_lag_stops_in_time() {
        let s = SafetyParams::default();
        // lag 0: the torque-drive barrier, bit for bit
        assert_eq!(s.beta_with_lag(0.3, 2.0, 0.0).to_bits(), s.beta(0.3, 2.0).to_bits());
        // h = 1 m, a_b = 2, lag 0.15 s: v = 2 (sqrt(0.0225 + 1) - 0.15) = 1.7223...; the linear part
        // alpha = min(2, 0.25 / 0.15 = 1.667) gives 1.667: the smaller
        let v = 2.0 * (libm::sqrt(0.0225 + 1.0) - 0.15);
        assert!((s.beta_with_lag(1.0, 2.0, 0.15) - 0.25 / 0.15).abs() < 1e-15);
        // far out the braking part rules: h = 4, v = 2 (sqrt(0.0225 + 4) - 0.15)
        let v4 = 2.0 * (libm::sqrt(0.0225 + 4.0) - 0.15);
        assert!((s.beta_with_lag(4.0, 2.0, 0.15) - v4).abs() < 1e-14);
        // at that speed the robot moving on for the lag, then braking, stops exactly at h
        for (h, v) in [(1.0, v), (4.0, v4)] {
            assert!((v * 0.15 + v * v / 4.0 - h).abs() < 1e-12);
        }
        assert!(s.beta_with_lag(-0.1, 2.0, 0.15) < 0.0);
    }

    #[test]
    fn beta_hand_values() {
        let s = SafetyParams::default();
        // h = 0.1, a_b = 2: min(0.2, sqrt(0.4) = 0.632) = 0.2; h = 1: min(2, 2) = 2; h = 2: min(4, 2.83)
        assert!((s.beta(0.1, 2.0) - 0.2).abs() < 1e-15);
        assert!((s.beta(2.0, 2.0) - libm::sqrt(8.0)).abs() < 1e-15);
        assert!((s.beta(-0.1, 2.0) - -0.2).abs() < 1e-15);
        // 1.5 N m, r = 0.05 m, 10 kg: 0.5 * 2 * 1.5 / 0.5 = 3 m/s^2, capped at 2
        assert_eq!(s.brake(10.0, 0.05, Some(1.5)), 2.0);
        assert!((s.brake(10.0, 0.05, Some(0.5)) - 1.0).abs() < 1e-15);
    }
}
