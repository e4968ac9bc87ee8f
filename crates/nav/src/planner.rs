//! Planning on a grid of clearances, shared by the detour planner ([`crate::detour`]) and the
//! goal planner ([`crate::goal`]).
//!
//! A grid of `resolution` m cells over the box around the start and the goal (grown by
//! `window_margin`, at most the planner's capacity of cells: the cell grows to respect it)
//! holds each cell's clearance `c = min_i (L_i - d_s,i)` from the world the controller knows
//! ([`Clearance`]); cells with `c < hard_clearance` are blocked; A* (8 neighbours, no corner
//! cutting, cost = length times `1 + 4 (1 - c / clearance)` where `c < clearance`) finds the
//! cheapest path; string pulling shortens it, each shortcut kept only where it keeps
//! `clearance` (never tighter than the grid path's own clearance).
//!
//! With a footprint polygon the planner plans for the largest disc about P0 inside it
//! (`inflate`, its inner radius, is taken off every clearance): optimistic about the corners,
//! which the controller's safety layer watches with the exact polygon. Given the polygon too
//! (`PlanSettings::footprint`), string pulling keeps a shortcut only where the polygon fits
//! along it at its heading and turns onto and off it ([`GridPlanner::body_way`]).
//!
//! Every buffer is allocated when the planner is built; planning allocates nothing.

use alloc::collections::BinaryHeap;
use alloc::vec;
use alloc::vec::Vec;
use core::cmp::Reverse;

use wmr_core::footprint::{Body, Footprint};
use wmr_core::potential::{Near, MAX_NEARBY};
use wmr_core::{PotentialField, Vec2};

use crate::math::{atan2, hypot};

/// What a planner asks of the world it plans in: clearances anywhere, not only near the robot.
pub trait Clearance: PotentialField {
    /// The clearance `min_i (L_i - d_s,i)` at the point `z` (m) at time `t` (s) over
    /// everything the controller knows, capped at `range` (m).
    fn clearance(&self, z: Vec2, t: f64, range: f64) -> f64 {
        let mut near = [Near::default(); MAX_NEARBY];
        let n = self.nearby(z, t, range, &mut near);
        nearest_clearance(&near[..n], range)
    }

    /// The clearance `min_i (L_i - d_s,i)` of the footprint placed as `body` (distances from
    /// its edge) over everything the controller knows at time `t` (s), capped at `range` (m).
    fn body_clearance(&self, body: &Body, t: f64, range: f64) -> f64 {
        let mut near = [Near::default(); MAX_NEARBY];
        let n = self.nearby_body(body, t, range, &mut near);
        nearest_clearance(&near[..n], range)
    }

    /// The clearances (capped at `s.range`, `s.inflate` taken off) at the centres of the
    /// `nx x ny` cells of side `h` (m) from `origin` (m, the lower left corner), row by row into
    /// `clear`, and whether each is below `s.hard_clearance` into `blocked` (all three at least
    /// `nx ny` long; `scratch` is a buffer the implementation may use as it likes).
    #[allow(clippy::too_many_arguments)]
    fn clearance_grid(
        &self,
        origin: Vec2,
        h: f64,
        nx: usize,
        ny: usize,
        t: f64,
        s: &PlanSettings,
        clear: &mut [f32],
        blocked: &mut [bool],
        scratch: &mut [u32],
    ) {
        let _ = scratch;
        for iy in 0..ny {
            for ix in 0..nx {
                let z = [origin[0] + (ix as f64 + 0.5) * h, origin[1] + (iy as f64 + 0.5) * h];
                let c = GridPlanner::clearance(self, z, t, s);
                let k = iy * nx + ix;
                clear[k] = c as f32;
                blocked[k] = c < s.hard_clearance;
            }
        }
    }
}

/// The clearance `L - d_s` of the first of `near` (sorted nearest first), capped at `range`;
/// `range` when there is none.
fn nearest_clearance(near: &[Near], range: f64) -> f64 {
    near.first().map_or(range, |x| (x.l - x.d_s).min(range))
}

impl Clearance for crate::obstacles::ObstacleMap {}

/// How a plan is made.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlanSettings {
    /// Grid cell size, m.
    pub resolution: f64,
    /// Growth of the planning box around start and goal, m.
    pub window_margin: f64,
    /// Clearance a way must keep to count as clear, m.
    pub clearance: f64,
    /// Clearance below which a cell is blocked, m.
    pub hard_clearance: f64,
    /// The range of the clearance queries, m.
    pub range: f64,
    /// Taken off every clearance: the footprint's inner radius (0 for a point robot), m.
    pub inflate: f64,
    /// The footprint whose heading the path must respect ([`Footprint::Point`]: none). With a
    /// polygon, a shortcut of the string pulling is kept only where the polygon, carried along
    /// it at the shortcut's heading, keeps a clearance of at least `body_margin` from its edge,
    /// and where it can turn in place at the shortcut's ends: from the way it came, and to the
    /// way the grid path goes on. A robot that drives forward along such a path enters a
    /// narrow passage aligned with it, not at the angle of a shortcut cut across its mouth.
    pub footprint: Footprint,
    /// The clearance `L - d_s` the placed footprint must keep along a shortcut, m.
    pub body_margin: f64,
    /// Block a cell only when none of its points can keep `hard_clearance`: its centre's
    /// clearance below `hard_clearance - h / sqrt 2` (a clearance changes by at most the
    /// distance moved). A gap a few centimetres wider than the robot then stays open at any
    /// grid offset; the controller's safety layer holds the exact clearance along the way.
    pub optimistic: bool,
}

/// Largest number of points of a (string-pulled) path.
pub const MAX_PATH: usize = 4096;

/// Largest number of places to avoid ([`GridPlanner::avoid`]); the oldest is dropped.
pub const MAX_AVOID: usize = 16;

/// The way the grid path goes on from a shortcut's end, for the footprint's turn there: the
/// direction to the grid cell this many cells further along.
const BODY_LOOK: usize = 4;

/// The smallest step of the footprint's turn check, rad (where its clearance is tight).
const MIN_TURN_STEP: f64 = 0.05;

/// How much more a step into a place to avoid costs than the same step elsewhere.
const AVOID_COST: f64 = 20.0;

/// The grid planner's buffers and its last path.
///
/// Its search is bounded by its buffers' capacities, so [`Clone`] keeps them (a derived clone
/// would give the heap and the cell chain the capacity of their contents, often none, and the
/// clone would plan no path).
#[derive(Debug)]
pub struct GridPlanner {
    blocked: Vec<bool>,
    clear: Vec<f32>,
    g: Vec<f64>,
    parent: Vec<u32>,
    stamp: Vec<u32>,
    closed: Vec<u32>,
    generation: u32,
    heap: BinaryHeap<Reverse<(u64, u32)>>,
    cells: Vec<u32>,
    /// The last path (points, m) and its cumulative lengths (m).
    path: Vec<Vec2>,
    arc: Vec<f64>,
    /// Places to avoid: discs (centre x, y and radius, m), oldest first.
    avoid: Vec<[f64; 3]>,
    /// Number of plans made (a diagnostic).
    pub plans: u64,
}

impl Clone for GridPlanner {
    fn clone(&self) -> Self {
        fn with_room<T: Clone>(v: &Vec<T>) -> Vec<T> {
            let mut c = Vec::with_capacity(v.capacity());
            c.extend_from_slice(v);
            c
        }
        let mut heap = BinaryHeap::with_capacity(self.heap.capacity());
        heap.extend(self.heap.iter().copied());
        Self {
            blocked: self.blocked.clone(),
            clear: self.clear.clone(),
            g: self.g.clone(),
            parent: self.parent.clone(),
            stamp: self.stamp.clone(),
            closed: self.closed.clone(),
            generation: self.generation,
            heap,
            cells: with_room(&self.cells),
            path: with_room(&self.path),
            arc: with_room(&self.arc),
            avoid: with_room(&self.avoid),
            plans: self.plans,
        }
    }
}

impl GridPlanner {
    /// A planner of at most `max_cells` cells (at least 16).
    pub fn new(max_cells: usize) -> Self {
        let n = max_cells.max(16);
        Self {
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
            avoid: Vec::with_capacity(MAX_AVOID),
            plans: 0,
        }
    }

    /// Avoid the disc of radius `r` about `c` (m) in the plans from now on: a step into it
    /// costs [`AVOID_COST`] times more, and no shortcut crosses it (the way may still go
    /// through it when there is no other). At most [`MAX_AVOID`] places; the oldest is dropped.
    pub fn avoid(&mut self, c: Vec2, r: f64) {
        if self.avoid.len() == MAX_AVOID {
            self.avoid.remove(0);
        }
        self.avoid.push([c[0], c[1], r]);
    }

    /// The places avoided (centre x, y and radius, m), oldest first.
    pub fn avoided(&self) -> &[[f64; 3]] {
        &self.avoid
    }

    /// Forget the places to avoid.
    pub fn clear_avoid(&mut self) {
        self.avoid.clear();
    }

    /// True if `q` (m) is in a place to avoid.
    fn in_avoided(&self, q: Vec2) -> bool {
        self.avoid.iter().any(|a| hypot(q[0] - a[0], q[1] - a[1]) < a[2])
    }

    /// True if the segment `a -> b` (m) passes through a place to avoid.
    fn crosses_avoided(&self, a: Vec2, b: Vec2) -> bool {
        let d = [b[0] - a[0], b[1] - a[1]];
        let l2 = d[0] * d[0] + d[1] * d[1];
        self.avoid.iter().any(|z| {
            let f = if l2 > 0.0 { (((z[0] - a[0]) * d[0] + (z[1] - a[1]) * d[1]) / l2).clamp(0.0, 1.0) } else { 0.0 };
            hypot(a[0] + f * d[0] - z[0], a[1] + f * d[1] - z[1]) < z[2]
        })
    }

    /// The last path's points, m (empty before a plan, or after [`clear`](Self::clear)).
    pub fn path(&self) -> &[Vec2] {
        &self.path
    }

    /// The cumulative lengths of the last path's points, m.
    pub fn arc(&self) -> &[f64] {
        &self.arc
    }

    /// Forget the path.
    pub fn clear(&mut self) {
        self.path.clear();
        self.arc.clear();
    }

    /// Make the path the straight line from `a` to `b` (m).
    pub fn straight(&mut self, a: Vec2, b: Vec2) {
        self.clear();
        self.path.extend_from_slice(&[a, b]);
        self.arc.extend_from_slice(&[0.0, hypot(b[0] - a[0], b[1] - a[1])]);
    }

    /// The clearance at `z` (m) with `s.inflate` taken off.
    #[inline]
    pub fn clearance<W: Clearance + ?Sized>(world: &W, z: Vec2, t: f64, s: &PlanSettings) -> f64 {
        let c = world.clearance(z, t, s.range);
        if s.inflate > 0.0 {
            c - s.inflate
        } else {
            c
        }
    }

    /// True if the segment `a -> b` keeps clearance `need` all along (sphere tracing).
    pub fn segment_clear<W: Clearance + ?Sized>(
        world: &W,
        a: Vec2,
        b: Vec2,
        t: f64,
        need: f64,
        s: &PlanSettings,
    ) -> bool {
        let d = [b[0] - a[0], b[1] - a[1]];
        let len = hypot(d[0], d[1]);
        if !len.is_finite() {
            return false;
        }
        let min_step = 0.25 * s.resolution;
        let mut at = 0.0;
        loop {
            let f = if len > 0.0 { (at / len).min(1.0) } else { 1.0 };
            let p = [a[0] + f * d[0], a[1] + f * d[1]];
            let c = Self::clearance(world, p, t, s);
            if c < need {
                return false;
            }
            if at >= len {
                return true;
            }
            at = (at + (c - need).max(min_step)).min(len);
        }
    }

    /// Plan from `z` to `goal` (m); false if there is no way (the path is then cleared).
    pub fn plan<W: Clearance + ?Sized>(&mut self, world: &W, z: Vec2, goal: Vec2, t: f64, p: &PlanSettings) -> bool {
        self.plans += 1;
        let found = self.search(world, z, goal, t, p);
        if !found {
            self.clear();
        }
        found
    }

    fn search<W: Clearance + ?Sized>(&mut self, world: &W, z: Vec2, goal: Vec2, t: f64, p: &PlanSettings) -> bool {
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
        let mut grid_settings = *p;
        if p.optimistic {
            grid_settings.hard_clearance -= h * core::f64::consts::FRAC_1_SQRT_2;
        }
        // the parents' buffer is free until the search: the clearance's scratch
        world.clearance_grid(lo, h, nx, ny, t, &grid_settings, &mut self.clear, &mut self.blocked, &mut self.parent);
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
                let mut pen = if c < p.clearance { 1.0 + 4.0 * (1.0 - c / p.clearance) } else { 1.0 };
                if !self.avoid.is_empty() && self.in_avoided(centre(jx as usize, jy as usize)) {
                    pen *= AVOID_COST;
                }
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
        // clearance where that is lower: never tighter than the grid path), and where the
        // footprint, if any, fits along it at its heading and turns onto and off it (`body_way`;
        // where no shortcut does, the longest clear one for the disc, as for a point robot)
        self.path.clear();
        self.path.push(z);
        let n = self.cells.len();
        let pt = |c: u32| centre(c as usize % nx, c as usize / nx);
        let mut i = n - 1; // the start cell (cells run target..start)
        let mut anchor = z;
        // the heading the path arrives at the anchor with (none at the start)
        let mut heading_in: Option<f64> = None;
        // the way the grid path goes on from its cell `j`: towards the cell BODY_LOOK further
        let onward = |cells: &[u32], j: usize| {
            (j > 0).then(|| {
                let (a, b) = (pt(cells[j]), pt(cells[j.saturating_sub(BODY_LOOK)]));
                atan2(b[1] - a[1], b[0] - a[0])
            })
        };
        while i > 0 && self.path.len() < MAX_PATH - 1 {
            let mut best = None;
            // the longest shortcut clear for the disc, should none respect the footprint
            let mut disc_best = None;
            let mut j = 0;
            // look from the far end down: the first clear shortcut is the longest
            while j + 1 < i {
                let c = self.cells[j];
                let need = p.clearance.min(self.min_clear_between(j, i));
                let avoided = !self.avoid.is_empty() && self.crosses_avoided(anchor, pt(c));
                if !avoided && Self::segment_clear(world, anchor, pt(c), t, need, p) {
                    disc_best = disc_best.or(Some(j));
                    if Self::body_way(world, anchor, pt(c), heading_in, onward(&self.cells, j), t, p) {
                        best = Some(j);
                        break;
                    }
                }
                // coarse search: skip ahead in strides on long paths
                j += 1 + (i - j) / 16;
            }
            let best = best.or(disc_best).unwrap_or(i - 1);
            let next = pt(self.cells[best]);
            heading_in = Some(atan2(next[1] - anchor[1], next[0] - anchor[0]));
            anchor = next;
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

    /// True if the footprint `s.footprint`, carried from `a` to `b` (m) at the heading of
    /// `a -> b`, keeps the clearance `s.body_margin` all along, and can turn in place at `a`
    /// from the heading `from` and at `b` to `to` (rad; `None`: no turn there). Always true for
    /// a point footprint. Sphere tracing: carried at a fixed heading, the footprint's clearance
    /// changes by at most the distance moved; turned by `dh` about P0, by at most `reach |dh|`.
    #[allow(clippy::too_many_arguments)]
    pub fn body_way<W: Clearance + ?Sized>(
        world: &W,
        a: Vec2,
        b: Vec2,
        from: Option<f64>,
        to: Option<f64>,
        t: f64,
        s: &PlanSettings,
    ) -> bool {
        if s.footprint == Footprint::Point {
            return true;
        }
        let reach = s.footprint.outer_radius();
        let d = [b[0] - a[0], b[1] - a[1]];
        let len = hypot(d[0], d[1]);
        if !len.is_finite() {
            return false;
        }
        if len < 1e-9 {
            return true;
        }
        let need = s.body_margin;
        let clear = |z: Vec2, h: f64| world.body_clearance(&s.footprint.place(z, libm::sincos(h)), t, s.range);
        let turn = |z: Vec2, h0: f64, h1: f64| {
            let dh = wmr_core::math::wrap_angle(h1 - h0);
            if !dh.is_finite() {
                return false;
            }
            let mut at = 0.0;
            loop {
                let h = h0 + dh.signum() * at;
                let c = clear(z, h);
                if c < need {
                    return false;
                }
                if at >= libm::fabs(dh) {
                    return true;
                }
                at = (at + ((c - need) / reach.max(1e-9)).max(MIN_TURN_STEP)).min(libm::fabs(dh));
            }
        };
        let heading = atan2(d[1], d[0]);
        if let Some(h0) = from {
            if !turn(a, h0, heading) {
                return false;
            }
        }
        let min_step = 0.25 * s.resolution;
        let mut at = 0.0;
        loop {
            let f = (at / len).min(1.0);
            let c = clear([a[0] + f * d[0], a[1] + f * d[1]], heading);
            if c < need {
                return false;
            }
            if at >= len {
                break;
            }
            at = (at + (c - need).max(min_step)).min(len);
        }
        match to {
            Some(h1) => turn(b, heading, h1),
            None => true,
        }
    }

    /// The smallest clearance of the grid path's cells `cells[j..=i]`, m.
    fn min_clear_between(&self, j: usize, i: usize) -> f64 {
        self.cells[j..=i].iter().map(|&c| self.clear[c as usize] as f64).fold(f64::INFINITY, f64::min)
    }

    /// The arc length (m) of the point of the path nearest `z`.
    pub fn progress(&self, z: Vec2) -> f64 {
        let (mut best, mut best_s) = (f64::INFINITY, 0.0);
        for i in 0..self.path.len().saturating_sub(1) {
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
        best_s
    }

    /// The point at arc length `s` (m) and the unit direction of its segment.
    pub fn at(&self, s: f64) -> (Vec2, Vec2) {
        let n = self.path.len();
        if n < 2 {
            return (self.path.first().copied().unwrap_or([0.0; 2]), [1.0, 0.0]);
        }
        let i = self.arc.partition_point(|&a| a <= s).clamp(1, n - 1) - 1;
        let (a, b) = (self.path[i], self.path[i + 1]);
        let seg = self.arc[i + 1] - self.arc[i];
        let f = if seg > 0.0 { ((s - self.arc[i]) / seg).clamp(0.0, 1.0) } else { 1.0 };
        let pos = [a[0] + f * (b[0] - a[0]), a[1] + f * (b[1] - a[1])];
        let dir = if seg > 0.0 { [(b[0] - a[0]) / seg, (b[1] - a[1]) / seg] } else { [1.0, 0.0] };
        (pos, dir)
    }

    /// The path's length, m.
    pub fn length(&self) -> f64 {
        self.arc.last().copied().unwrap_or(0.0)
    }
}
