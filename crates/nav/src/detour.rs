//! The detour planner (issue 11, item 3, "getting unstuck"; `docs/laws.md`).
//!
//! A potential field has local minima: between obstacles whose gap is narrower than `2 d_s`,
//! in concave pockets, behind a wall across the reference. The safety layer keeps the robot
//! out of the avoidance regions, so in such places it stops at a barrier and waits for ever.
//! The planner watches for that and, when the straight way to the reference is blocked, plans
//! a way around on a grid of the known obstacles and lets the controller follow it:
//!
//! 1. every `check` seconds, the segment from the measured position to the reference point is
//!    traced (sphere tracing on the clearance `c(z) = min_i (L_i - d_s,i)`): it is clear if
//!    `c >= clearance` all along;
//! 2. when it is blocked, the goal is the first point of the reference, from now to `horizon`
//!    seconds ahead (every 0.25 s), whose clearance is at least `clearance`; a grid of
//!    `resolution` m cells over the box around the robot and the goal (grown by
//!    `window_margin`, at most `max_cells` cells) marks cells with `c < hard_clearance` as
//!    blocked, and A* (8 neighbours, cost = length times `1 + 4 (1 - c / clearance)` where
//!    `c < clearance`) finds the cheapest path; the path is shortened by string pulling, each
//!    shortcut kept only where it is clear by `clearance` (never tighter than the grid path);
//! 3. the controller is handed a carrot, the point `lookahead` m further along the path than
//!    the robot's projection, moving along it at `speed` (zero at the end), in guided mode
//!    ([`wmr_core::Controller::set_guided`]); it replans every `replan` seconds;
//! 4. once the way to the reference has been clear for `release` seconds, normal tracking
//!    resumes.
//!
//! Every buffer is allocated when the planner is built: planning allocates nothing, so the
//! tick loop stays allocation-free. The planner sees only the obstacles the controller knows,
//! from the measured position (it is part of the controller, not of the simulator).

use alloc::collections::BinaryHeap;
use alloc::vec;
use alloc::vec::Vec;
use core::cmp::Reverse;

use wmr_core::potential::{Near, MAX_NEARBY};
use wmr_core::{PotentialField, RefSample, Vec2};

use wmr_core::params::Valid;

use crate::math::{atan2, hypot};
use crate::reference::Reference;

wmr_core::params! {
    /// The planner's parameters, the scenario's `[controller.detour]`. Defaults are the
    /// `enhanced` law's.
    pub struct DetourParams {
        /// On or off: a table that is present is on unless this says otherwise.
        enabled: bool = true; "", Valid::ANY;
        /// The grid cell size.
        resolution: f64 = 0.1; "m", Valid::POSITIVE;
        /// The growth of the planning box around the robot and the goal.
        window_margin: f64 = 3.0; "m", Valid::POSITIVE;
        /// The largest number of grid cells (the cell size grows to respect it).
        max_cells: usize = 40_000; "", Valid::between(16.0, 1_000_000.0);
        /// The clearance `L - d_s` a way must keep to count as clear.
        clearance: f64 = 0.4; "m", Valid::POSITIVE;
        /// The clearance below which a grid cell is blocked.
        hard_clearance: f64 = 0.05; "m", Valid::POSITIVE;
        /// The distance of the followed point (the carrot) ahead of the robot along the path.
        lookahead: f64 = 0.6; "m", Valid::POSITIVE;
        /// The speed of the carrot along the path.
        speed: f64 = 0.6; "m/s", Valid::POSITIVE;
        /// The replanning period while on a detour.
        replan: f64 = 0.5; "s", Valid::POSITIVE;
        /// The period of the line-of-sight check.
        check: f64 = 0.1; "s", Valid::POSITIVE;
        /// How long the way to the reference must stay clear before tracking resumes.
        release: f64 = 0.5; "s", Valid::POSITIVE;
        /// How far ahead on the reference a goal is looked for.
        horizon: f64 = 30.0; "s", Valid::POSITIVE;
    }
}

/// Largest number of points of a (string-pulled) path.
const MAX_PATH: usize = 4096;

/// The detour planner: parameters, preallocated buffers, and its state.
#[derive(Clone, Debug)]
pub struct Navigator {
    params: DetourParams,
    /// Largest `d_s` over obstacles plus the clearance and a cell: the range of the clearance query, m.
    range: f64,
    // grid buffers (capacity max_cells)
    blocked: Vec<bool>,
    clear: Vec<f32>,
    g: Vec<f64>,
    parent: Vec<u32>,
    stamp: Vec<u32>,
    closed: Vec<u32>,
    generation: u32,
    heap: BinaryHeap<Reverse<(u64, u32)>>,
    cells: Vec<u32>,
    /// The current path (points, m) and its cumulative lengths (m).
    path: Vec<Vec2>,
    arc: Vec<f64>,
    guided: bool,
    next_check: f64,
    next_plan: f64,
    clear_since: Option<f64>,
    /// Number of plans made (a diagnostic).
    pub plans: u64,
}

/// What the planner tells the controller at one tick.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Guidance {
    /// The carrot, as a reference sample.
    pub sample: RefSample,
    /// Unit vector across the path at the carrot.
    pub across: Vec2,
}

impl Navigator {
    /// A planner for a world whose largest avoidance radius is `max_d_s` (m).
    pub fn new(params: DetourParams, max_d_s: f64) -> Self {
        let n = params.max_cells.max(16);
        Self {
            params,
            range: max_d_s + params.clearance + 2.0 * params.resolution,
            blocked: vec![false; n],
            clear: vec![0.0; n],
            g: vec![0.0; n],
            parent: vec![0; n],
            stamp: vec![0; n],
            closed: vec![0; n],
            generation: 0,
            heap: BinaryHeap::with_capacity(8 * n),
            cells: Vec::with_capacity(n),
            path: Vec::with_capacity(MAX_PATH),
            arc: Vec::with_capacity(MAX_PATH),
            guided: false,
            next_check: 0.0,
            next_plan: 0.0,
            clear_since: None,
            plans: 0,
        }
    }

    /// The range (m of surface distance) the planner's clearance queries need from the world.
    pub fn range(&self) -> f64 {
        self.range
    }

    /// True while a detour is being followed.
    pub fn guided(&self) -> bool {
        self.guided
    }

    /// The current path (empty when not guided), m.
    pub fn path(&self) -> &[Vec2] {
        if self.guided {
            &self.path
        } else {
            &[]
        }
    }

    /// Clearance `min_i (L_i - d_s,i)` at `z` over the known obstacles, capped at the range, m.
    #[inline]
    fn clearance<W: PotentialField + ?Sized>(&self, world: &W, z: Vec2, t: f64) -> f64 {
        let mut near = [Near::default(); MAX_NEARBY];
        let n = world.nearby(z, t, self.range, &mut near);
        if n == 0 {
            self.range
        } else {
            (near[0].l - near[0].d_s).min(self.range)
        }
    }

    /// True if the segment `a -> b` keeps clearance `need` all along (sphere tracing).
    fn segment_clear<W: PotentialField + ?Sized>(&self, world: &W, a: Vec2, b: Vec2, t: f64, need: f64) -> bool {
        let d = [b[0] - a[0], b[1] - a[1]];
        let len = hypot(d[0], d[1]);
        if !len.is_finite() {
            return false;
        }
        let min_step = 0.25 * self.params.resolution;
        let mut s = 0.0;
        loop {
            let f = if len > 0.0 { (s / len).min(1.0) } else { 1.0 };
            let p = [a[0] + f * d[0], a[1] + f * d[1]];
            let c = self.clearance(world, p, t);
            if c < need {
                return false;
            }
            if s >= len {
                return true;
            }
            s = (s + (c - need).max(min_step)).min(len);
        }
    }

    /// The carrot's guidance, or `None` for normal tracking, at time `t` (s) for the measured
    /// position `z` (m); `reference` is the true reference the robot tracks.
    pub fn update<W: PotentialField + ?Sized>(
        &mut self,
        t: f64,
        z: Vec2,
        reference: &Reference,
        world: &W,
    ) -> Option<Guidance> {
        let p = self.params;
        if t >= self.next_check {
            self.next_check = t + p.check;
            let r = reference.sample(t).pos;
            let los = self.segment_clear(world, z, r, t, p.clearance);
            if !self.guided {
                if !los {
                    self.guided = true;
                    self.next_plan = t;
                    self.clear_since = None;
                }
            } else if los {
                let since = *self.clear_since.get_or_insert(t);
                if t - since >= p.release {
                    self.guided = false;
                }
            } else {
                self.clear_since = None;
            }
        }
        if !self.guided {
            return None;
        }
        if t >= self.next_plan {
            self.next_plan = t + p.replan;
            if !self.plan(t, z, reference, world) {
                // no way found: keep tracking the reference (the safety layer keeps it safe)
                self.path.clear();
                self.arc.clear();
            }
        }
        if self.path.len() < 2 {
            return None;
        }
        Some(self.carrot(z))
    }

    /// The carrot `lookahead` m beyond the robot's projection on the path.
    fn carrot(&self, z: Vec2) -> Guidance {
        let (mut best, mut best_s) = (f64::INFINITY, 0.0);
        for i in 0..self.path.len() - 1 {
            let (a, b) = (self.path[i], self.path[i + 1]);
            let d = [b[0] - a[0], b[1] - a[1]];
            let l2 = d[0] * d[0] + d[1] * d[1];
            let f = if l2 > 0.0 { (((z[0] - a[0]) * d[0] + (z[1] - a[1]) * d[1]) / l2).clamp(0.0, 1.0) } else { 0.0 };
            let q = [a[0] + f * d[0] - z[0], a[1] + f * d[1] - z[1]];
            let dist = q[0] * q[0] + q[1] * q[1];
            if dist < best {
                best = dist;
                best_s = self.arc[i] + f * libm::sqrt(l2);
            }
        }
        let total = *self.arc.last().unwrap_or(&0.0);
        let s = (best_s + self.params.lookahead).min(total);
        let i = self.arc.partition_point(|&a| a <= s).clamp(1, self.path.len() - 1) - 1;
        let (a, b) = (self.path[i], self.path[i + 1]);
        let seg = self.arc[i + 1] - self.arc[i];
        let f = if seg > 0.0 { ((s - self.arc[i]) / seg).clamp(0.0, 1.0) } else { 1.0 };
        let pos = [a[0] + f * (b[0] - a[0]), a[1] + f * (b[1] - a[1])];
        let dir = if seg > 0.0 { [(b[0] - a[0]) / seg, (b[1] - a[1]) / seg] } else { [1.0, 0.0] };
        let speed = if s < total { self.params.speed } else { 0.0 };
        Guidance {
            sample: RefSample {
                pos,
                vel: [speed * dir[0], speed * dir[1]],
                acc: [0.0; 2],
                heading: atan2(dir[1], dir[0]),
            },
            across: [-dir[1], dir[0]],
        }
    }

    /// Plan from `z` to the first clear reference point; false if there is none or no path.
    fn plan<W: PotentialField + ?Sized>(&mut self, t: f64, z: Vec2, reference: &Reference, world: &W) -> bool {
        let p = self.params;
        self.plans += 1;
        let steps = libm::ceil(p.horizon / 0.25) as usize;
        let goal = (0..=steps)
            .map(|k| reference.sample(t + 0.25 * k as f64).pos)
            .find(|&g| self.clearance(world, g, t) >= p.clearance);
        let Some(goal) = goal else { return false };
        // the planning box
        let m = p.window_margin;
        let lo = [z[0].min(goal[0]) - m, z[1].min(goal[1]) - m];
        let hi = [z[0].max(goal[0]) + m, z[1].max(goal[1]) + m];
        if !(lo.iter().chain(&hi).all(|v| v.is_finite())) {
            return false;
        }
        let cap = self.blocked.len() as f64;
        let mut h = p.resolution;
        let area = (hi[0] - lo[0]) * (hi[1] - lo[1]);
        if area / (h * h) > cap {
            h = libm::sqrt(area / cap) * 1.01;
        }
        let nx = (libm::ceil((hi[0] - lo[0]) / h) as usize).max(1);
        let ny = (libm::ceil((hi[1] - lo[1]) / h) as usize).max(1);
        if nx * ny > self.blocked.len() {
            return false;
        }
        let centre = |ix: usize, iy: usize| [lo[0] + (ix as f64 + 0.5) * h, lo[1] + (iy as f64 + 0.5) * h];
        for iy in 0..ny {
            for ix in 0..nx {
                let c = self.clearance(world, centre(ix, iy), t);
                let k = iy * nx + ix;
                self.clear[k] = c as f32;
                self.blocked[k] = c < p.hard_clearance;
            }
        }
        let cell = |q: Vec2| {
            let ix = (((q[0] - lo[0]) / h) as usize).min(nx - 1);
            let iy = (((q[1] - lo[1]) / h) as usize).min(ny - 1);
            iy * nx + ix
        };
        let (start, target) = (cell(z), cell(goal));
        // the robot's own cell is never blocked (it may sit at the barrier)
        self.blocked[start] = false;
        if self.blocked[target] {
            return false;
        }
        // A* with lazily deleted heap entries; keys are f64 bits of non-negative costs (ordered)
        self.generation = self.generation.wrapping_add(1);
        if self.generation == 0 {
            self.stamp.iter_mut().for_each(|s| *s = 0);
            self.closed.iter_mut().for_each(|s| *s = 0);
            self.generation = 1;
        }
        let gen = self.generation;
        self.heap.clear();
        let (tx, ty) = ((target % nx) as f64, (target / nx) as f64);
        let heur = |k: usize| hypot((k % nx) as f64 - tx, (k / nx) as f64 - ty) * h;
        self.g[start] = 0.0;
        self.stamp[start] = gen;
        self.parent[start] = start as u32;
        self.heap.push(Reverse((heur(start).to_bits(), start as u32)));
        let mut found = false;
        while let Some(Reverse((_, k))) = self.heap.pop() {
            let k = k as usize;
            if self.closed[k] == gen {
                continue;
            }
            self.closed[k] = gen;
            if k == target {
                found = true;
                break;
            }
            let (kx, ky) = ((k % nx) as i64, (k / nx) as i64);
            for (dx, dy) in [(1, 0), (-1, 0), (0, 1), (0, -1), (1, 1), (1, -1), (-1, 1), (-1, -1)] {
                let (jx, jy) = (kx + dx, ky + dy);
                if jx < 0 || jy < 0 || jx >= nx as i64 || jy >= ny as i64 {
                    continue;
                }
                let j = jy as usize * nx + jx as usize;
                if self.blocked[j] || self.closed[j] == gen {
                    continue;
                }
                // no corner cutting between two blocked cells
                if dx != 0
                    && dy != 0
                    && (self.blocked[ky as usize * nx + jx as usize] || self.blocked[jy as usize * nx + kx as usize])
                {
                    continue;
                }
                let c = self.clear[j] as f64;
                let pen = if c < p.clearance { 1.0 + 4.0 * (1.0 - c / p.clearance) } else { 1.0 };
                let step = if dx != 0 && dy != 0 { core::f64::consts::SQRT_2 } else { 1.0 } * h * pen;
                let ng = self.g[k] + step;
                if self.stamp[j] != gen || ng < self.g[j] {
                    self.stamp[j] = gen;
                    self.g[j] = ng;
                    self.parent[j] = k as u32;
                    if self.heap.len() == self.heap.capacity() {
                        return false;
                    }
                    self.heap.push(Reverse(((ng + heur(j)).to_bits(), j as u32)));
                }
            }
        }
        if !found {
            return false;
        }
        // the cell chain, target back to start
        self.cells.clear();
        let mut k = target;
        while k != start && self.cells.len() < self.cells.capacity() {
            self.cells.push(k as u32);
            k = self.parent[k] as usize;
        }
        self.cells.push(start as u32);
        // string pulling: from each anchor, the farthest later cell reachable in a clear straight
        // line (a shortcut is kept only where it keeps `clearance`, or the grid path's own
        // clearance where that is lower: never tighter than the grid path)
        self.path.clear();
        self.path.push(z);
        let n = self.cells.len();
        let pt = |c: u32| centre(c as usize % nx, c as usize / nx);
        let mut i = n - 1; // the start cell (cells run target..start)
        let mut anchor = z;
        while i > 0 && self.path.len() < MAX_PATH - 1 {
            let mut best = i - 1;
            let mut j = 0;
            // look from the far end down: the first clear shortcut is the longest
            while j + 1 < i {
                let c = self.cells[j];
                let need = p.clearance.min(self.min_clear_between(j, i));
                if self.segment_clear(world, anchor, pt(c), t, need) {
                    best = j;
                    break;
                }
                // coarse search: skip ahead in strides on long paths
                j += 1 + (i - j) / 16;
            }
            anchor = pt(self.cells[best]);
            self.path.push(anchor);
            i = best;
        }
        // end exactly at the goal
        if let Some(last) = self.path.last_mut() {
            *last = goal;
        }
        self.arc.clear();
        let mut s = 0.0;
        self.arc.push(0.0);
        for w in self.path.windows(2) {
            s += hypot(w[1][0] - w[0][0], w[1][1] - w[0][1]);
            self.arc.push(s);
        }
        true
    }

    /// The smallest clearance of the grid path's cells `cells[j..=i]`, m.
    fn min_clear_between(&self, j: usize, i: usize) -> f64 {
        self.cells[j..=i].iter().map(|&c| self.clear[c as usize] as f64).fold(f64::INFINITY, f64::min)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::obstacles::ObstacleMap;
    use wmr_core::reference::Line;
    use wmr_core::{Avoidance, Obstacle, Shape};

    fn wall_world() -> ObstacleMap {
        // a wall of discs across the line y = x between (3, 1) and (1, 3), with no gap
        let obs: Vec<Obstacle> = (0..9)
            .map(|i| {
                let f = i as f64 / 8.0;
                Obstacle::new(
                    Shape::Circle { center: [3.0 - 2.0 * f, 1.0 + 2.0 * f], radius: 0.15 },
                    Avoidance::default(),
                )
            })
            .collect();
        ObstacleMap::new(obs, None, 0.25).with_safety_range(1.0)
    }

    #[test]
    fn plans_around_a_wall_with_clearance() {
        let world = wall_world();
        let reference = Reference::Line(Line::default());
        let mut nav = Navigator::new(DetourParams::default(), 0.3);
        // the time at which the paper's line reference is beyond the wall
        let t = (0..2000).map(|k| 0.1 * k as f64).find(|&t| reference.sample(t).pos[0] > 3.2).unwrap();
        let z = [1.2, 1.2];
        assert!(!nav.segment_clear(&world, z, reference.sample(t).pos, t, 0.4));
        assert!(nav.segment_clear(&world, [0.0, 0.0], [0.5, 0.5], t, 0.4));
        assert!(nav.plan(t, z, &reference, &world));
        let path = nav.path.clone();
        assert!(path.len() >= 3, "{path:?}");
        // every segment of the pulled path keeps the hard clearance, and goes around the wall's end
        for w in path.windows(2) {
            assert!(nav.segment_clear(&world, w[0], w[1], t, 0.05), "{w:?}");
        }
        let goal = *path.last().unwrap();
        assert!(nav.clearance(&world, goal, t) >= 0.4);
        assert!(goal[0] > 2.0 && goal[1] > 2.0, "{goal:?}");
        // the carrot is on the path, ahead of the robot, moving at the planner's speed
        nav.guided = true;
        let g = nav.carrot(z);
        let d = (g.sample.pos[0] - z[0]).hypot(g.sample.pos[1] - z[1]);
        assert!((d - 0.6).abs() < 1e-9, "{d}");
        assert!((g.sample.vel[0].hypot(g.sample.vel[1]) - 0.6).abs() < 1e-12);
        assert!((g.across[0] * g.sample.vel[0] + g.across[1] * g.sample.vel[1]).abs() < 1e-12);
    }
}
