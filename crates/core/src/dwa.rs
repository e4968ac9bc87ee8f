//! The dynamic window approach as a kinematic law (issue 11, item 4; `docs/laws.md`).
//!
//! Source: D. Fox, W. Burgard, S. Thrun, "The dynamic window approach to collision avoidance",
//! IEEE Robotics & Automation Magazine 4(1), 1997; the critics as Nav2's DWB planner scores
//! trajectories (goal distance, obstacle cost, speed).
//!
//! Every `period` seconds the law samples reference velocities `(v, omega)` in the *dynamic
//! window*, the velocities reachable within `window` seconds from the measured ones under the
//! accelerations the torque limit allows (`a_v = 2 tau_max / (r m)`, `a_w = 2 b tau_max / (r I)`,
//! or `accel` and `angular_accel` without a limit), on a `n_v x n_w` grid, then on a finer
//! `5 x 5` grid around the best sample. Each sample is rolled out as a circular arc over
//! `horizon` seconds in steps of `rollout_step`; it is *admissible* (Fox et al.) if the robot
//! can stop before the first point of the arc whose clearance `L - d_s` falls below `margin`:
//! `|v| <= sqrt(2 a_b dist)`, `dist` the arc length to that point. The admissible sample with
//! the lowest cost
//!
//! ```text
//! cost = w_goal |z(T) - g| + w_heading |wrap(theta(T) - theta_ref)| + w_clear max(0, 1 - c_min / c_ref)
//!        + w_speed (v_max - v) / v_max,      g = z_r + z_r' T
//! ```
//!
//! (`c_min` the arc's smallest clearance) is held as `(v_r, omega_r)` until the next sample
//! time, with zero derivatives; the ESO inner loop tracks it. If no sample is admissible the
//! law brakes: `(v_r, omega_r) = (0, 0)`.
//!
//! The rollout is fixed-step and allocation-free; its cost is about
//! `(n_v n_w + 25) horizon / rollout_step` nearby-obstacle queries per `period`.

use crate::footprint::Footprint;
use crate::kinematic::{KinematicOutput, Measurement};
use crate::math::{dot, wrap_angle};
use crate::params::Valid;
use crate::potential::PotentialField;
use crate::potential::{Near, MAX_NEARBY};
use crate::reference::RefSample;

crate::params! {
    /// Parameters of the DWA law, the scenario's `[controller.dwa]`. Defaults are the `dwa`
    /// preset's.
    pub struct DwaParams {
        /// The time between two choices.
        period: f64 = 0.05; "s", Valid::POSITIVE;
        /// The dynamic window: the time over which reachable velocities are counted.
        window: f64 = 0.25; "s", Valid::POSITIVE;
        /// The rollout horizon.
        horizon: f64 = 1.5; "s", Valid::POSITIVE;
        /// The rollout step.
        rollout_step: f64 = 0.1; "s", Valid::POSITIVE;
        /// The largest forward speed.
        max_speed: f64 = 1.0; "m/s", Valid::POSITIVE;
        /// The largest turning rate.
        max_turn_rate: f64 = 3.0; "rad/s", Valid::POSITIVE;
        /// The forward acceleration of the window without a torque limit.
        accel: f64 = 2.0; "m/s^2", Valid::POSITIVE;
        /// The angular acceleration of the window without a torque limit.
        angular_accel: f64 = 6.0; "rad/s^2", Valid::POSITIVE;
        /// The braking deceleration counted on by the admissibility test.
        brake_decel: f64 = 1.0; "m/s^2", Valid::POSITIVE;
        /// The clearance `L - d_s` below which an arc counts as hitting.
        margin: f64 = 0.05; "m", Valid::POSITIVE;
        /// The clearance at which the obstacle critic vanishes.
        clear_ref: f64 = 0.3; "m", Valid::POSITIVE;
        /// The number of samples of `v` in the window.
        n_v: usize = 9; "", Valid::between(1.0, 101.0);
        /// The number of samples of `omega` in the window.
        n_w: usize = 15; "", Valid::between(1.0, 101.0);
        /// The weight of the goal distance.
        w_goal: f64 = 4.0; "1/m", Valid::POSITIVE;
        /// The weight of the heading difference at the arc's end.
        w_heading: f64 = 0.2; "1/rad", Valid::POSITIVE;
        /// The weight of the obstacle critic.
        w_clear: f64 = 1.0; "", Valid::POSITIVE;
        /// The weight of the speed critic.
        w_speed: f64 = 0.1; "", Valid::POSITIVE;
    }
}

/// State of the DWA law: the held choice and when to choose again.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct DwaState {
    /// The held `(v_r, omega_r)`, m/s and rad/s.
    pub choice: [f64; 2],
    /// Time of the next choice, s.
    pub next: f64,
    /// True once a choice has been made.
    pub started: bool,
}

/// The accelerations `(a_v, a_w)` of the dynamic window, m/s^2 and rad/s^2.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DwaLimits {
    /// Forward acceleration, m/s^2.
    pub a_v: f64,
    /// Angular acceleration, rad/s^2.
    pub a_w: f64,
}

/// Clearance `min (L - d_s)` of the footprint placed at `z` with heading `theta` (rad) over the
/// known obstacles within `range`, m (`range` if none).
#[inline]
fn clearance<W: PotentialField + ?Sized>(
    world: &W,
    fp: &Footprint,
    z: [f64; 2],
    theta: f64,
    t: f64,
    range: f64,
) -> f64 {
    let mut near = [Near::default(); MAX_NEARBY];
    let n = match fp {
        Footprint::Point => world.nearby(z, t, range, &mut near),
        #[cfg(feature = "footprint")]
        _ => world.nearby_body(&fp.place(z, libm::sincos(theta)), t, range, &mut near),
    };
    if n == 0 {
        range
    } else {
        let c = near[0].l - near[0].d_s;
        if c < range {
            c
        } else {
            range
        }
    }
}

/// Roll `(v, w)` out from the measurement; returns `(cost, admissible)`. Not inlined: it is
/// called from two loops, and its cost is in the obstacle queries, not in the call.
#[inline(never)]
#[allow(clippy::too_many_arguments)]
fn rollout<W: PotentialField + ?Sized>(
    p: &DwaParams,
    fp: &Footprint,
    m: &Measurement,
    r: &RefSample,
    world: &W,
    t: f64,
    v: f64,
    w: f64,
    range: f64,
) -> (f64, bool) {
    let (mut x, mut y, mut th) = (m.x, m.y, m.theta);
    let steps = (p.horizon / p.rollout_step) as usize;
    let h = p.rollout_step;
    let mut c_min = range;
    let mut dist = 0.0;
    let mut hit = false;
    for _ in 0..steps.max(1) {
        // exact arc over one step
        let (s0, c0) = libm::sincos(th);
        if libm::fabs(w) > 1e-9 {
            let th1 = th + w * h;
            let (s1, c1) = libm::sincos(th1);
            x += v / w * (s1 - s0);
            y -= v / w * (c1 - c0);
            th = th1;
        } else {
            x += v * h * c0;
            y += v * h * s0;
        }
        let c = clearance(world, fp, [x, y], th, t, range);
        if c < c_min {
            c_min = c;
        }
        if !hit {
            if c < p.margin {
                hit = true;
            } else {
                dist += libm::fabs(v) * h;
            }
        }
    }
    let admissible = !hit || v * v <= 2.0 * p.brake_decel * dist;
    let tt = p.horizon;
    let g = [r.pos[0] + r.vel[0] * tt, r.pos[1] + r.vel[1] * tt];
    let d = [x - g[0], y - g[1]];
    let goal = libm::sqrt(dot(d, d));
    let heading = libm::fabs(wrap_angle(th - r.heading));
    let clear = if c_min < p.clear_ref { 1.0 - c_min / p.clear_ref } else { 0.0 };
    let speed = (p.max_speed - libm::fabs(v)) / p.max_speed;
    (p.w_goal * goal + p.w_heading * heading + p.w_clear * clear + p.w_speed * speed, admissible)
}

/// One evaluation of the law at time `t` (s): a new choice every `period`, held in between.
#[inline(never)]
#[allow(clippy::too_many_arguments)]
pub fn dwa_law<W: PotentialField + ?Sized>(
    p: &DwaParams,
    fp: &Footprint,
    lim: &DwaLimits,
    st: &mut DwaState,
    m: &Measurement,
    r: &RefSample,
    world: &W,
    t: f64,
) -> KinematicOutput {
    if !st.started || t >= st.next {
        st.started = true;
        st.next = t + p.period;
        let range = p.clear_ref + 0.5;
        let (dv, dw) = (lim.a_v * p.window, lim.a_w * p.window);
        let lo_v = clamp(m.v - dv, -p.max_speed, p.max_speed);
        let hi_v = clamp(m.v + dv, -p.max_speed, p.max_speed);
        let lo_w = clamp(m.omega - dw, -p.max_turn_rate, p.max_turn_rate);
        let hi_w = clamp(m.omega + dw, -p.max_turn_rate, p.max_turn_rate);
        let mut best = (f64::INFINITY, [0.0, 0.0]);
        let grid = |n: usize, lo: f64, hi: f64, i: usize| {
            if n <= 1 {
                0.5 * (lo + hi)
            } else {
                lo + (hi - lo) * i as f64 / (n - 1) as f64
            }
        };
        for i in 0..p.n_v.max(1) {
            let v = grid(p.n_v, lo_v, hi_v, i);
            for j in 0..p.n_w.max(1) {
                let w = grid(p.n_w, lo_w, hi_w, j);
                let (c, ok) = rollout(p, fp, m, r, world, t, v, w, range);
                if ok && c < best.0 {
                    best = (c, [v, w]);
                }
            }
        }
        if best.0.is_finite() {
            // refine around the best sample, within the window
            let sv = (hi_v - lo_v) / (p.n_v.max(2) - 1) as f64;
            let sw = (hi_w - lo_w) / (p.n_w.max(2) - 1) as f64;
            let centre = best.1;
            for i in 0..5 {
                let v = clamp(centre[0] + sv * (i as f64 - 2.0) / 2.5, lo_v, hi_v);
                for j in 0..5 {
                    let w = clamp(centre[1] + sw * (j as f64 - 2.0) / 2.5, lo_w, hi_w);
                    let (c, ok) = rollout(p, fp, m, r, world, t, v, w, range);
                    if ok && c < best.0 {
                        best = (c, [v, w]);
                    }
                }
            }
            st.choice = best.1;
        } else {
            st.choice = [0.0, 0.0];
        }
    }
    KinematicOutput {
        v_r: st.choice[0],
        omega_r: st.choice[1],
        e_th: wrap_angle(m.theta - r.heading),
        ..Default::default()
    }
}

#[inline]
fn clamp(x: f64, lo: f64, hi: f64) -> f64 {
    crate::safety::clamp_to(x, lo, hi)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Shape;
    use crate::potential::{Avoidance, NoObstacles, Obstacle};

    fn lim() -> DwaLimits {
        DwaLimits { a_v: 2.0, a_w: 6.0 }
    }

    #[test]
    fn without_obstacles_it_heads_for_the_reference() {
        let m = Measurement { x: 0.0, y: 0.0, theta: 0.0, v: 0.2, omega: 0.0 };
        let r = RefSample { pos: [1.0, 0.0], vel: [0.2, 0.0], acc: [0.0; 2], heading: 0.0 };
        let mut st = DwaState::default();
        let out = dwa_law(&DwaParams::default(), &Footprint::Point, &lim(), &mut st, &m, &r, &NoObstacles, 0.0);
        // the window is [0.2 - 0.5, 0.2 + 0.5]: the fastest straight sample is best
        assert!((out.v_r - 0.7).abs() < 1e-12, "{out:?}");
        assert!(out.omega_r.abs() < 1e-12);
        // held until the next period
        let again = dwa_law(
            &DwaParams::default(),
            &Footprint::Point,
            &lim(),
            &mut st,
            &m,
            &RefSample::default(),
            &NoObstacles,
            0.01,
        );
        assert_eq!(again.v_r, out.v_r);
    }

    #[test]
    fn a_wall_ahead_is_not_admissible_at_speed() {
        let wall = [Obstacle::new(Shape::Circle { center: [0.9, 0.0], radius: 0.3 }, Avoidance::default())];
        let m = Measurement { x: 0.0, y: 0.0, theta: 0.0, v: 0.8, omega: 0.0 };
        let r = RefSample { pos: [3.0, 0.0], vel: [0.0; 2], acc: [0.0; 2], heading: 0.0 };
        let p = DwaParams { n_w: 1, ..Default::default() };
        // straight ahead only: the obstacle's d_s region starts 0.3 m ahead; nothing fast is admissible
        let out = dwa_law(&p, &Footprint::Point, &lim(), &mut DwaState::default(), &m, &r, wall.as_slice(), 0.0);
        assert!(out.v_r * out.v_r <= 2.0 * p.brake_decel * 0.3 + 1e-9, "{out:?}");
    }
}
