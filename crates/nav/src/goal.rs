//! Going to a goal (`[reference] kind = "goal"`): a path planned on what the controller knows,
//! time-parametrized, handed to the control law as its reference, replanned as the world model
//! changes. The split of Nav2's `NavigateToPose`: the planner makes a path
//! ([`crate::planner`]), a separate step gives it a speed profile, the law only tracks.
//!
//! - **Plan**: every `replan` seconds (and at the first step) a path from the measured position
//!   to the goal on the controller's world (the obstacle list, or the lidar's local map, where
//!   what was never seen is free), with the grid planner's clearance costs. When there is no way
//!   (the goal is blocked as far as the robot knows), the last path is kept, or the straight line
//!   to the goal at first.
//! - **Speed profile**: on the path's corners `v <= sqrt(a / kappa)` with `kappa = 2 sin(phi / 2)
//!   / lookahead` (a turn of `phi` spread over the lookahead), everywhere `v <= speed_limit`, and a
//!   backward pass under the deceleration `a` (the one the safety layer counts on, which knows the
//!   torque limit): `v^2` falls by at most `2 a ds`; zero at the goal. The reference's own speed
//!   rises at `a` from the robot's (or, after a replan, from the reference's) up to the profile.
//! - **Reference**: a point that runs along the path at the profile's speed, never more than
//!   `lookahead` ahead of the robot's projection on the path (so a robot slowed by the safety
//!   layer is waited for) and never behind it; its velocity is the profile's along the path, its
//!   heading the path's.
//!
//! - **Backing off**: a robot that has stood for `stall_time` short of the goal (moved less
//!   than 5 cm, turned less than 0.2 rad), wedged where the safety layer lets it neither turn
//!   nor go on, is given a reference `backoff` m back along its own trail (the positions it
//!   has been at, where nothing stood), with the heading it had there, until it is within
//!   5 cm of it (or `stall_time` more has passed); then the planner replans from there, and
//!   from then on avoids the place where the robot stood wedged (a 0.3 m disc 0.15 m ahead of
//!   it: every step into it costs 20 times more, no shortcut crosses it), so that it takes
//!   another way if there is one (the last 16 such places are kept, until a new goal).
//!
//! - **Turning first**: a robot whose heading is more than `turn_first` from the way to the
//!   path's point `lookahead` ahead of it turns in place towards it (the reference waits at the
//!   robot with that heading) until it is within half of that, then drives on.
//!
//! Every buffer is allocated when the planner is built.

use alloc::vec::Vec;

use wmr_core::{Measurement, RefSample, Vec2};

use crate::math::{atan2, hypot};
use crate::planner::{Clearance, GridPlanner, PlanSettings, MAX_PATH};

/// Where to go.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Goal {
    /// The goal, m.
    pub position: Vec2,
    /// The heading to arrive with, rad (`None`: any).
    pub heading: Option<f64>,
    /// The distance from the goal at which it counts as reached, m.
    pub tolerance: f64,
    /// The largest speed along the path, m/s.
    pub speed_limit: f64,
}

/// How the goal planner plans and drives.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GoalSettings {
    /// The grid planner's settings.
    pub plan: PlanSettings,
    /// The largest number of grid cells.
    pub max_cells: usize,
    /// How far the reference may run ahead of the robot along the path, m.
    pub lookahead: f64,
    /// The replanning period, s.
    pub replan: f64,
    /// The acceleration and deceleration along the path, m/s^2.
    pub accel: f64,
    /// How long the robot may stand short of the goal before it backs off, s.
    pub stall_time: f64,
    /// How far it backs off along its own trail, m (0: never).
    pub backoff: f64,
    /// A robot whose heading is more than this from the way to the reference's carrot turns in
    /// place towards it before it drives on, rad (pi or more: never).
    pub turn_first: f64,
}

/// The number of trail points kept (5 cm apart: the last 3.2 m driven).
const TRAIL: usize = 64;
/// The spacing of the trail's points, m; and how near the back-off point counts as reached.
const TRAIL_STEP: f64 = 0.05;
/// A robot that moved less than `TRAIL_STEP` and turned less than this (rad) has stood.
const STALL_TURN: f64 = 0.2;
/// Where a robot stood wedged is avoided in the plans after its back-off: a disc of this
/// radius (m), ...
const AVOID_RADIUS: f64 = 0.3;
/// ... this far ahead of P0 (m) along its heading then (what held it is ahead of it).
const AVOID_AHEAD: f64 = 0.15;

/// The goal planner: the goal, the grid planner, the path's speed profile and the reference's
/// progress.
#[derive(Clone, Debug)]
pub struct GoalPlanner {
    goal: Goal,
    settings: GoalSettings,
    grid: GridPlanner,
    /// The profile's speed at each of the path's points, m/s.
    speed: Vec<f64>,
    /// The reference's arc length along the path, m, and its speed, m/s.
    s_ref: f64,
    v_ref: f64,
    t_prev: Option<f64>,
    next_plan: f64,
    /// The robot's last poses 5 cm apart (m, m, rad), oldest first, in a ring from `trail_head`.
    trail: [[f64; 3]; TRAIL],
    trail_len: usize,
    trail_head: usize,
    /// Where and when the robot last moved (or turned) enough not to count as standing.
    anchor: ([f64; 3], f64),
    /// Backing off: the trail pose to reach and the time to give up, s.
    backing: Option<([f64; 3], f64)>,
    /// The number of back-offs (a diagnostic).
    backoffs: u64,
    /// Turning in place towards the way before driving on.
    turning: bool,
}

impl GoalPlanner {
    /// A planner for `goal`.
    pub fn new(goal: Goal, settings: GoalSettings) -> Self {
        Self {
            goal,
            settings,
            grid: GridPlanner::new(settings.max_cells),
            speed: Vec::with_capacity(MAX_PATH),
            s_ref: 0.0,
            v_ref: 0.0,
            t_prev: None,
            next_plan: f64::NEG_INFINITY,
            trail: [[0.0; 3]; TRAIL],
            trail_len: 0,
            trail_head: 0,
            anchor: ([f64::NAN; 3], f64::NEG_INFINITY),
            backing: None,
            backoffs: 0,
            turning: false,
        }
    }

    /// The number of back-offs so far.
    pub fn backoffs(&self) -> u64 {
        self.backoffs
    }

    /// The `i`-th newest trail pose (0: the newest).
    fn trail_back(&self, i: usize) -> [f64; 3] {
        self.trail[(self.trail_head + self.trail_len - 1 - i) % TRAIL]
    }

    /// Keep the trail and watch for standing; start or end a back-off. True while backing off.
    fn watch(&mut self, t: f64, m: &Measurement) -> bool {
        let pose = [m.x, m.y, m.theta];
        let far = |a: [f64; 3], b: [f64; 3]| hypot(a[0] - b[0], a[1] - b[1]) >= TRAIL_STEP;
        if self.trail_len == 0 || far(self.trail_back(0), pose) {
            if self.trail_len == TRAIL {
                self.trail_head = (self.trail_head + 1) % TRAIL;
                self.trail_len -= 1;
            }
            self.trail[(self.trail_head + self.trail_len) % TRAIL] = pose;
            self.trail_len += 1;
        }
        // moved or turned enough (or the first step): it is not standing
        let turned = libm::fabs(wmr_core::math::wrap_angle(pose[2] - self.anchor.0[2])) >= STALL_TURN;
        if far(self.anchor.0, pose) || turned || !self.anchor.0[0].is_finite() {
            self.anchor = (pose, t);
        }
        let s = self.settings;
        if let Some((target, until)) = self.backing {
            if !far(target, pose) || t >= until {
                self.backing = None;
                // replan from here, the reference starting again at the robot
                self.grid.clear();
                self.next_plan = t;
                self.anchor = (pose, t);
                return false;
            }
            return true;
        }
        if s.backoff <= 0.0 || t - self.anchor.1 < s.stall_time || self.reached([m.x, m.y]) {
            return false;
        }
        // the trail pose `backoff` back from the robot (the oldest one if the trail is shorter)
        let mut k = 0;
        while k + 1 < self.trail_len && hypot(self.trail_back(k)[0] - m.x, self.trail_back(k)[1] - m.y) < s.backoff {
            k += 1;
        }
        self.anchor = (pose, t);
        let target = self.trail_back(k);
        if !far(target, pose) {
            return false;
        }
        // what is newer than the target is where the robot stands now: drop it, so that a
        // second back-off goes further back
        self.trail_len -= k;
        // and plan around where it stood wedged from now on, if there is another way
        let (sh, ch) = libm::sincos(m.theta);
        self.grid.avoid([m.x + AVOID_AHEAD * ch, m.y + AVOID_AHEAD * sh], AVOID_RADIUS);
        self.backing = Some((target, t + s.stall_time));
        self.backoffs += 1;
        true
    }

    /// The goal.
    pub fn goal(&self) -> &Goal {
        &self.goal
    }

    /// Go to `goal` instead, from the next [`update`](Self::update) on: the path to the old goal
    /// is forgotten and a new one planned at once, the reference starting again at the robot's
    /// projection with the robot's speed (as at the first step). No allocation.
    pub fn set_goal(&mut self, goal: Goal) {
        self.goal = goal;
        self.backing = None;
        self.turning = false;
        self.anchor = ([f64::NAN; 3], f64::NEG_INFINITY);
        self.grid.clear();
        self.grid.clear_avoid();
        self.s_ref = 0.0;
        self.v_ref = 0.0;
        self.next_plan = f64::NEG_INFINITY;
    }

    /// The range (m of surface distance) the planner's clearance queries need from the world.
    pub fn range(&self) -> f64 {
        self.settings.plan.range
    }

    /// The path followed now, m.
    pub fn path(&self) -> &[Vec2] {
        self.grid.path()
    }

    /// The number of plans made.
    pub fn plans(&self) -> u64 {
        self.grid.plans
    }

    /// The reference at time `t` (s) for the measurement `m`, replanning on `world` when due.
    pub fn update<W: Clearance + ?Sized>(&mut self, t: f64, m: &Measurement, world: &W) -> RefSample {
        let z = [m.x, m.y];
        let s = self.settings;
        if self.watch(t, m) {
            let (target, _) = self.backing.expect("backing off");
            self.t_prev = Some(t);
            return RefSample { pos: [target[0], target[1]], vel: [0.0; 2], acc: [0.0; 2], heading: target[2] };
        }
        if t >= self.next_plan {
            self.next_plan = t + s.replan;
            let lead = if self.grid.path().len() >= 2 {
                (self.s_ref - self.grid.progress(z)).clamp(0.0, s.lookahead)
            } else {
                0.0
            };
            let v0 = if self.grid.path().len() >= 2 { self.v_ref } else { libm::fabs(m.v) };
            let planned = self.grid.plan(world, z, self.goal.position, t, &s.plan);
            if !planned && self.grid.path().is_empty() {
                self.grid.straight(z, self.goal.position);
            }
            self.profile();
            self.s_ref = self.grid.progress(z) + lead;
            self.v_ref = v0;
        }
        let dt = self.t_prev.map_or(0.0, |tp| (t - tp).max(0.0));
        self.t_prev = Some(t);
        let total = self.grid.length();
        let s_robot = self.grid.progress(z);
        if let Some(heading) = self.turn_towards(z, m.theta, s_robot) {
            // the reference waits at the robot, and starts again from it at rest
            self.s_ref = s_robot;
            self.v_ref = 0.0;
            return RefSample { pos: z, vel: [0.0; 2], acc: [0.0; 2], heading };
        }
        // the reference's speed rises at `accel` up to the profile, which brakes in time
        self.v_ref = self.speed_at(self.s_ref).min(self.v_ref + s.accel * dt);
        self.s_ref = (self.s_ref + self.v_ref * dt).min(s_robot + s.lookahead).max(s_robot).min(total);
        let (pos, dir) = self.grid.at(self.s_ref);
        let v = if self.s_ref < total { self.v_ref } else { 0.0 };
        let heading = match self.goal.heading {
            Some(h) if total - self.s_ref < 1e-9 => h,
            _ => atan2(dir[1], dir[0]),
        };
        RefSample { pos, vel: [v * dir[0], v * dir[1]], acc: [0.0; 2], heading }
    }

    /// Turning first (the rotation shim of Nav2's controllers): `Some(heading)` while the robot
    /// at `z` (m) with heading `theta` (rad) is to turn in place towards the point `lookahead`
    /// along the path from its projection `s_robot` (m), the heading to it: from when the
    /// heading is more than `turn_first` off it until it is within half that. A robot facing
    /// away from its way would otherwise reverse towards it (the law drives along the desired
    /// velocity, backwards when that points behind), into what a lidar that does not see all
    /// round saw only before, if at all.
    fn turn_towards(&mut self, z: Vec2, theta: f64, s_robot: f64) -> Option<f64> {
        let limit = self.settings.turn_first;
        if limit.is_nan() || limit >= core::f64::consts::PI || self.grid.path().len() < 2 {
            self.turning = false;
            return None;
        }
        let (ahead, _) = self.grid.at((s_robot + self.settings.lookahead).min(self.grid.length()));
        let (dx, dy) = (ahead[0] - z[0], ahead[1] - z[1]);
        if hypot(dx, dy) <= self.goal.tolerance {
            self.turning = false;
            return None;
        }
        let want = atan2(dy, dx);
        let off = libm::fabs(wmr_core::math::wrap_angle(want - theta));
        self.turning = if self.turning { off > 0.5 * limit } else { off > limit };
        self.turning.then_some(want)
    }

    /// The speed profile over the path's points: the most the reference may go at each.
    fn profile(&mut self) {
        let (path, arc) = (self.grid.path(), self.grid.arc());
        let n = path.len();
        let (vmax, a, look) = (self.goal.speed_limit, self.settings.accel, self.settings.lookahead);
        self.speed.clear();
        for i in 0..n {
            let mut v = vmax;
            if i > 0 && i + 1 < n {
                let (p, q, r) = (path[i - 1], path[i], path[i + 1]);
                let d1 = [q[0] - p[0], q[1] - p[1]];
                let d2 = [r[0] - q[0], r[1] - q[1]];
                let phi = libm::fabs(atan2(d1[0] * d2[1] - d1[1] * d2[0], d1[0] * d2[0] + d1[1] * d2[1]));
                let kappa = 2.0 * libm::sin(0.5 * phi) / look;
                if kappa > 1e-9 {
                    v = v.min(libm::sqrt(a / kappa));
                }
            }
            self.speed.push(v);
        }
        if n == 0 {
            return;
        }
        // the backward pass: brake in time for every corner and for the goal (the reference's
        // own speed rises at `accel` from `v0`, `update`)
        self.speed[n - 1] = 0.0;
        for i in (0..n - 1).rev() {
            let lim = libm::sqrt(self.speed[i + 1] * self.speed[i + 1] + 2.0 * a * (arc[i + 1] - arc[i]));
            self.speed[i] = self.speed[i].min(lim);
        }
    }

    /// The profile's speed at arc length `s` (m): constant acceleration between two points.
    fn speed_at(&self, s: f64) -> f64 {
        let arc = self.grid.arc();
        let n = arc.len().min(self.speed.len());
        if n < 2 {
            return 0.0;
        }
        let i = arc.partition_point(|&x| x <= s).clamp(1, n - 1) - 1;
        let a = self.settings.accel;
        let (v0, v1) = (self.speed[i], self.speed[i + 1]);
        let from0 = v0 * v0 + 2.0 * a * (s - arc[i]).max(0.0);
        let to1 = v1 * v1 + 2.0 * a * (arc[i + 1] - s).max(0.0);
        let vmax = self.goal.speed_limit;
        libm::sqrt(from0.min(to1).min(vmax * vmax))
    }

    /// True if `z` (m) is within the goal's tolerance.
    pub fn reached(&self, z: Vec2) -> bool {
        hypot(z[0] - self.goal.position[0], z[1] - self.goal.position[1]) <= self.goal.tolerance
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::obstacles::ObstacleMap;
    use wmr_core::{Avoidance, Obstacle, Shape};

    fn settings() -> GoalSettings {
        GoalSettings {
            plan: PlanSettings {
                resolution: 0.1,
                window_margin: 2.0,
                clearance: 0.3,
                hard_clearance: 0.05,
                range: 0.9,
                inflate: 0.0,
                optimistic: false,
                footprint: wmr_core::footprint::Footprint::Point,
                body_margin: 0.0,
            },
            max_cells: 40_000,
            lookahead: 0.6,
            replan: 0.5,
            accel: 1.0,
            stall_time: 3.0,
            backoff: 0.4,
            turn_first: core::f64::consts::PI,
        }
    }

    fn goal(speed: f64) -> Goal {
        Goal { position: [6.0, 0.0], heading: None, tolerance: 0.1, speed_limit: speed }
    }

    /// A wall of touching cylinders (r = 0.075 m, 0.15 m apart) along x = 3 m from
    /// y = -0.15 `half` to 0.15 `half`, with one gap of 0.45 m between surfaces at y = 0.
    fn wall_with_gap(half: i32, avoid: Avoidance) -> Vec<Obstacle> {
        (-half..=half)
            .filter(|i| i.abs() >= 2)
            .map(|i| Obstacle::new(Shape::Circle { center: [3.0, 0.15 * i as f64], radius: 0.075 }, avoid))
            .collect()
    }

    #[test]
    fn open_field_straight_line_under_the_profile() {
        let world = ObstacleMap::new(Vec::new(), None, 0.25);
        let mut gp = GoalPlanner::new(goal(1.0), settings());
        let m = Measurement { x: 0.0, y: 0.0, theta: 0.0, v: 0.0, omega: 0.0 };
        let r = gp.update(0.0, &m, &world);
        assert_eq!(gp.path().len(), 2);
        assert_eq!((r.pos, r.vel), ([0.0, 0.0], [0.0, 0.0]));
        // the reference accelerates at 1 m/s^2 while the robot keeps up with it
        let mut x = 0.0;
        let mut last = r;
        for k in 1..=3000 {
            let t = 0.001 * k as f64;
            last = gp.update(t, &Measurement { x, ..m }, &world);
            x = last.pos[0];
        }
        // after 3 s: 1 s of acceleration to 1 m/s, then cruising: 0.5 + 2 = 2.5 m
        assert!((last.pos[0] - 2.5).abs() < 0.01, "{last:?}");
        assert!((last.vel[0] - 1.0).abs() < 1e-9);
        // at the end it stops at the goal: decelerating from 1 m/s over the last 0.5 m
        for k in 3001..=9000 {
            let t = 0.001 * k as f64;
            last = gp.update(t, &Measurement { x, ..m }, &world);
            x = last.pos[0];
        }
        assert_eq!(last.pos, [6.0, 0.0]);
        assert_eq!(last.vel, [0.0, 0.0]);
        assert!(gp.reached([5.95, 0.0]));
    }

    #[test]
    fn a_robot_that_stands_backs_off_along_its_trail_then_replans() {
        let world = ObstacleMap::new(Vec::new(), None, 0.25);
        let mut gp = GoalPlanner::new(goal(1.0), settings());
        // it drives 1 m along a slight curve (the heading it had at each point recorded), ...
        let at = |x: f64| Measurement { x, y: 0.1 * x * x, theta: libm::atan(0.2 * x), v: 0.5, omega: 0.0 };
        let mut t = 0.0;
        for k in 0..=1000 {
            t = 0.002 * k as f64;
            gp.update(t, &at(0.001 * k as f64), &world);
        }
        // ... then stands at x = 1: no back-off before 3 s
        let stand = Measurement { v: 0.0, ..at(1.0) };
        let t0 = t;
        gp.update(t, &stand, &world);
        while t < t0 + 2.999 {
            t += 0.001;
            gp.update(t, &stand, &world);
            assert_eq!(gp.backoffs(), 0, "not before 3 s: at {t}");
        }
        t += 0.002;
        let r = gp.update(t, &stand, &world);
        assert_eq!(gp.backoffs(), 1);
        // the reference: the newest trail pose at least 0.4 m back, standing, with its heading
        let back = (0..=1000).map(|k| at(0.001 * k as f64)).rev().find(|q| libm::hypot(q.x - 1.0, q.y - 0.1) >= 0.4);
        let back = back.expect("a pose 0.4 m back");
        assert!(libm::hypot(r.pos[0] - back.x, r.pos[1] - back.y) < 0.05 + 1e-9, "{r:?} vs {back:?}");
        assert!((r.heading - libm::atan(0.2 * r.pos[0])).abs() < 0.02, "{r:?}");
        assert_eq!(r.vel, [0.0; 2]);
        // where it stood is avoided from now on: 0.3 m about a point 0.15 m ahead of it
        let (sh, ch) = libm::sincos(stand.theta);
        assert_eq!(gp.grid.avoided(), &[[1.0 + 0.15 * ch, 0.1 + 0.15 * sh, 0.3]]);
        // held while the robot backs towards it; within 5 cm the planner takes over again
        let plans = gp.plans();
        let half = Measurement { v: -0.2, ..at(0.8) };
        assert_eq!(gp.update(t + 0.5, &half, &world).pos, r.pos);
        let there = Measurement { x: r.pos[0] + 0.01, y: r.pos[1], theta: r.heading, v: 0.0, omega: 0.0 };
        let next = gp.update(t + 0.501, &there, &world);
        assert_eq!(gp.plans(), plans + 1);
        // (1 ms of acceleration from rest since the last update: 1e-6 m)
        let moved = libm::hypot(next.pos[0] - there.x, next.pos[1] - there.y);
        assert!(moved <= 1.01e-6, "the reference starts again at the robot: {next:?}");
        assert_eq!(gp.backoffs(), 1);
    }

    #[test]
    fn a_place_to_avoid_is_gone_around_when_there_is_another_way_and_crossed_when_not() {
        use crate::planner::GridPlanner;
        let p = settings().plan;
        let open = ObstacleMap::new(Vec::new(), None, 0.25);
        let mut grid = GridPlanner::new(40_000);
        assert!(grid.plan(&open, [0.0, 0.0], [6.0, 0.0], 0.0, &p));
        assert_eq!(grid.path(), &[[0.0, 0.0], [6.0, 0.0]]);
        grid.avoid([3.0, 0.0], 0.3);
        assert!(grid.plan(&open, [0.0, 0.0], [6.0, 0.0], 0.0, &p));
        let near = |path: &[Vec2]| {
            path.windows(2)
                .map(|w| {
                    let (a, b) = (w[0], w[1]);
                    (0..=100)
                        .map(|k| {
                            let f = k as f64 / 100.0;
                            hypot(a[0] + f * (b[0] - a[0]) - 3.0, a[1] + f * (b[1] - a[1]))
                        })
                        .fold(f64::INFINITY, f64::min)
                })
                .fold(f64::INFINITY, f64::min)
        };
        assert!(near(grid.path()) >= 0.3 - 1e-9, "{:?}", grid.path());
        assert!(grid.length() < 6.2, "a short way around: {}", grid.length());
        // a wall across the field with one gap (0.45 m between surfaces), all of whose free
        // band lies in the place avoided: the way still goes through it
        let avoid = Avoidance { d_s: 0.05, d_d: 0.3 };
        let walled = ObstacleMap::new(wall_with_gap(30, avoid), None, 0.25).with_safety_range(1.0);
        let mut grid = GridPlanner::new(40_000);
        grid.avoid([3.0, 0.0], 0.3);
        assert!(grid.plan(&walled, [0.0, 0.0], [6.0, 0.0], 0.0, &p));
        assert!(near(grid.path()) < 0.3, "{:?}", grid.path());
        grid.clear_avoid();
        assert!(grid.avoided().is_empty());
    }

    #[test]
    fn a_robot_facing_away_from_its_way_turns_in_place_first() {
        let world = ObstacleMap::new(Vec::new(), None, 0.25);
        let mut s = settings();
        s.turn_first = core::f64::consts::FRAC_PI_2;
        let mut gp = GoalPlanner::new(goal(1.0), s);
        // facing -x, the goal 6 m along +x: the reference waits at the robot, heading +x
        let back = Measurement { x: 0.0, y: 0.0, theta: 3.0, v: 0.0, omega: 0.0 };
        for k in 0..100 {
            let r = gp.update(0.001 * k as f64, &back, &world);
            assert_eq!((r.pos, r.vel, r.heading), ([0.0, 0.0], [0.0, 0.0], 0.0));
        }
        // turned to 60 degrees off: still more than half the limit, still turning
        let m = Measurement { theta: 1.05, ..back };
        assert_eq!(gp.update(0.1, &m, &world).vel, [0.0, 0.0]);
        // within 45 degrees: it drives on, the reference running ahead from the robot
        let m = Measurement { theta: 0.7, ..back };
        let r = gp.update(0.101, &m, &world);
        assert!(r.pos[0] >= 0.0 && r.vel[0] > 0.0 && r.heading == 0.0, "{r:?}");
        // and it is not sent back to turning by 60 degrees off again (hysteresis) ...
        let m = Measurement { theta: 1.05, ..back };
        assert!(gp.update(0.102, &m, &world).vel[0] > 0.0);
        // ... only by more than the limit; with the limit at pi, never
        assert_eq!(gp.update(0.103, &back, &world).vel, [0.0, 0.0]);
        let mut never = GoalPlanner::new(goal(1.0), settings());
        never.update(0.0, &back, &world);
        assert!(never.update(0.01, &back, &world).vel[0] > 0.0);
    }

    #[test]
    fn no_back_off_at_the_goal_or_when_turned_off() {
        let world = ObstacleMap::new(Vec::new(), None, 0.25);
        let drive = |gp: &mut GoalPlanner, x_end: f64| {
            for k in 0..=1000 {
                let x = x_end * k as f64 / 1000.0;
                gp.update(0.002 * k as f64, &Measurement { x, y: 0.0, theta: 0.0, v: 0.5, omega: 0.0 }, &world);
            }
            let stand = Measurement { x: x_end, y: 0.0, theta: 0.0, v: 0.0, omega: 0.0 };
            for k in 0..10_000 {
                gp.update(2.0 + 0.001 * k as f64, &stand, &world);
            }
            gp.backoffs()
        };
        assert_eq!(drive(&mut GoalPlanner::new(goal(1.0), settings()), 5.95), 0, "at the goal");
        assert_eq!(drive(&mut GoalPlanner::new(goal(1.0), GoalSettings { backoff: 0.0, ..settings() }), 3.0), 0);
        // the same stand short of the goal backs off, again and again while it stands
        assert!(drive(&mut GoalPlanner::new(goal(1.0), settings()), 3.0) >= 2);
    }

    #[test]
    fn a_new_goal_replans_at_once() {
        let world = ObstacleMap::new(Vec::new(), None, 0.25);
        let mut gp = GoalPlanner::new(goal(1.0), settings());
        let m = Measurement { x: 0.0, y: 0.0, theta: 0.0, v: 0.0, omega: 0.0 };
        for k in 0..100 {
            gp.update(0.001 * k as f64, &m, &world);
        }
        let plans = gp.plans();
        gp.set_goal(Goal { position: [0.0, -4.0], heading: Some(1.0), ..goal(0.5) });
        assert!(gp.path().is_empty());
        let r = gp.update(0.1, &m, &world);
        assert_eq!(gp.plans(), plans + 1);
        assert_eq!(gp.path(), &[[0.0, 0.0], [0.0, -4.0]]);
        // the reference starts again at the robot (it has run 1e-6 m since, accelerating from
        // rest over the 1 ms since the last update) and heads for the new goal
        assert!(r.pos[0] == 0.0 && (-1.01e-6..=0.0).contains(&r.pos[1]), "{r:?}");
        assert!((r.heading + core::f64::consts::FRAC_PI_2).abs() < 1e-12, "{r:?}");
        assert!(!gp.reached([6.0, 0.0]) && gp.reached([0.0, -3.95]));
    }

    #[test]
    fn a_gap_a_few_centimetres_wider_than_the_robot_stays_open_when_optimistic() {
        // a wall of touching cylinders (r = 0.075 m, 0.15 m apart) across the way, with one gap
        // of 0.45 m between surfaces at y = 0; a robot of inner radius 0.165 m and d_s = 0.05 m
        // keeps a clearance of 0.01 m at the gap's middle, which no 0.1 m cell centre reaches
        let avoid = Avoidance { d_s: 0.05, d_d: 0.3 };
        let world = ObstacleMap::new(wall_with_gap(20, avoid), None, 0.25).with_safety_range(1.0);
        let m = Measurement { x: 0.0, y: 0.0, theta: 0.0, v: 0.0, omega: 0.0 };
        let plan = |optimistic: bool| {
            let mut s = settings();
            s.plan.hard_clearance = 0.005;
            s.plan.inflate = 0.165;
            s.plan.optimistic = optimistic;
            let mut gp = GoalPlanner::new(goal(1.0), s);
            gp.update(0.0, &m, &world);
            gp.path().to_vec()
        };
        // the centre test closes it: no way, the straight line into the wall
        assert_eq!(plan(false), [[0.0, 0.0], [6.0, 0.0]]);
        // the optimistic test keeps it open: the way crosses the wall through the gap
        let path = plan(true);
        assert!(path.len() >= 2 && path[path.len() - 1] == [6.0, 0.0], "{path:?}");
        let crossing = path.windows(2).find(|w| (w[0][0] - 3.0) * (w[1][0] - 3.0) <= 0.0).expect("crosses x = 3");
        let y = crossing[0][1]
            + (crossing[1][1] - crossing[0][1]) * (3.0 - crossing[0][0]) / (crossing[1][0] - crossing[0][0]);
        assert!(y.abs() < 0.1, "crosses at y = {y}: {path:?}");
    }

    #[test]
    fn a_box_footprint_is_carried_along_each_shortcut_and_turned_at_its_ends() {
        // the wall of the test above (d_s = 0.02 m), with its 0.45 m gap at y = 0, and a
        // 0.42 m x 0.33 m box: a straight way through the gap's middle keeps the same clearance
        // for the box as for its inner disc (the box's sides pass where the disc's edge does);
        // they differ where a shortcut ends or the path turns near the wall
        let avoid = Avoidance { d_s: 0.02, d_d: 0.3 };
        let world = ObstacleMap::new(wall_with_gap(40, avoid), None, 0.27).with_safety_range(1.0);
        let rect = wmr_core::geometry::Polygon::rectangle([0.0; 2], [0.42, 0.33], 0.0).unwrap();
        let footprint = wmr_core::footprint::Footprint::polygon(rect);
        let m = Measurement { x: 0.0, y: -3.0, theta: 0.0, v: 0.0, omega: 0.0 };
        let plan = |fp: wmr_core::footprint::Footprint| {
            let mut s = settings();
            s.plan.hard_clearance = 0.005;
            s.plan.inflate = 0.165;
            s.plan.optimistic = true;
            s.plan.footprint = fp;
            let mut gp = GoalPlanner::new(Goal { position: [6.0, 3.0], ..goal(1.0) }, s);
            gp.update(0.0, &m, &world);
            gp.path().to_vec()
        };
        // the smallest clearance of the box carried along the path at its segments' headings,
        // over the stretch where it is in the gap
        let worst = |path: &[Vec2]| {
            let mut worst = f64::INFINITY;
            for w in path.windows(2) {
                let d = [w[1][0] - w[0][0], w[1][1] - w[0][1]];
                let sc = libm::sincos(atan2(d[1], d[0]));
                for k in 0..=1000 {
                    let f = k as f64 / 1000.0;
                    let z = [w[0][0] + f * d[0], w[0][1] + f * d[1]];
                    if (z[0] - 3.0).abs() < 0.4 {
                        worst = worst.min(world.body_clearance(&footprint.place(z, sc), 0.0, 1.0));
                    }
                }
            }
            worst
        };
        // a segment at 45 degrees that stops short of the wall below the gap: the disc keeps
        // 0.09 m along it, the box's front corner reaches into a cylinder's d_s at its end;
        // square to the wall through the gap's middle, clear for the box (its sides keep
        // 0.225 - 0.165 - 0.02 = 0.04 m), turned a little at both ends too; and the box cannot
        // turn a right angle in place in the gap
        let mut s = settings().plan;
        (s.inflate, s.footprint) = (0.165, footprint);
        let (a, b) = ([1.65, -1.3], [2.65, -0.3]);
        assert!(GridPlanner::segment_clear(&world, a, b, 0.0, 0.08, &s));
        assert!(!GridPlanner::body_way(&world, a, b, None, None, 0.0, &s));
        let (a, b) = ([2.5, 0.0], [3.5, 0.0]);
        assert!(GridPlanner::body_way(&world, a, b, None, None, 0.0, &s));
        assert!(GridPlanner::body_way(&world, a, b, Some(0.3), Some(-0.3), 0.0, &s));
        assert!(!GridPlanner::body_way(&world, [2.8, 0.0], [3.0, 0.0], None, Some(1.6), 0.0, &s));
        // a point footprint is the disc's test alone
        s.footprint = wmr_core::footprint::Footprint::Point;
        assert!(GridPlanner::body_way(&world, [1.65, -1.3], [2.65, -0.3], None, None, 0.0, &s));
        // the planner's path with the box: clear of d_s all through the gap
        let boxed = plan(footprint);
        assert!(boxed.len() >= 2 && boxed[boxed.len() - 1] == [6.0, 3.0], "{boxed:?}");
        assert!(worst(&boxed) >= 0.0, "{} {boxed:?}", worst(&boxed));
    }

    #[test]
    fn waits_for_a_slow_robot_and_goes_around_a_wall() {
        // a wall across the way, with a way around its end
        let wall: Vec<Obstacle> = (0..12)
            .map(|i| {
                Obstacle::new(
                    Shape::Circle { center: [3.0, -1.0 + 0.15 * i as f64], radius: 0.1 },
                    Avoidance::default(),
                )
            })
            .collect();
        let world = ObstacleMap::new(wall, None, 0.25).with_safety_range(1.0);
        let mut gp = GoalPlanner::new(goal(1.0), settings());
        let m = Measurement { x: 0.0, y: 0.0, theta: 0.0, v: 0.0, omega: 0.0 };
        let mut r = gp.update(0.0, &m, &world);
        assert!(gp.path().len() >= 3, "{:?}", gp.path());
        // the robot stands still: the reference stops lookahead ahead of it
        for k in 1..5000 {
            r = gp.update(0.001 * k as f64, &m, &world);
        }
        assert!((hypot(r.pos[0], r.pos[1]) - 0.6).abs() < 0.05, "{r:?}");
    }
}
