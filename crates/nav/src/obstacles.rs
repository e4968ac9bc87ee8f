//! The obstacles a controller is told about (`sensors.perception = "known"`), indexed for the
//! queries of the potential, the safety layer and the planners, and which of them it knows so far.
//!
//! The controller's potential is computed over the obstacles it *knows*: all of them (the
//! paper), or, with a detection range `R`, those whose surface distance from the sensing
//! position (the simulator's true position of P0, or the measured one in a binding) has been
//! at most `R` at some tick so far. Once detected an obstacle stays known (a map that is never
//! forgotten: forgetting it would switch the repulsion off behind the robot while it may still
//! be close, and nothing is gained by it), and its geometry and velocity are known exactly from
//! then on.
//!
//! A uniform grid over the static obstacles, built once, lists in each cell the obstacles
//! whose bounding circle grown by `max(d_d, d_s, footprint)` overlaps it: the potential looks
//! only at the obstacles of the robot's cell (every obstacle within its `d_d` is there), and
//! the nearest distance ([`ObstacleMap::contact`], over every obstacle, known or not) is found
//! by a ring search that stops as soon as no farther cell can hold a nearer obstacle. So a
//! world of 200 obstacles costs about what the few near ones cost. Moving obstacles are checked
//! one by one. Nothing is allocated per tick.
//!
//! The simulator judges collisions with a map of its own over the true world (the same index,
//! every obstacle), so what the controller is told and what is true are two objects.

use alloc::vec;
use alloc::vec::Vec;

use wmr_core::footprint::Body;
use wmr_core::potential::{insert_nearest, Near, MAX_NEARBY};
use wmr_core::{Obstacle, PotentialEval, PotentialField, Vec2};

/// Up to this many obstacles the world is scanned one by one instead of through the grid
/// (same obstacles in the same order, so the same sums; a scan of a few is cheaper).
const SMALL_WORLD: usize = 8;

/// Largest number of grid cells along one axis (the cell size grows to respect it).
const MAX_CELLS_PER_AXIS: usize = 512;

/// What the obstacles say about a position at one instant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Contact {
    /// Smallest surface distance `L` over all obstacles, m (`inf` without obstacles).
    pub distance: f64,
    /// Some `L < footprint`.
    pub collided: bool,
    /// Some `L <= d_s`.
    pub violated: bool,
    /// Some `L < d_d`.
    pub in_detection: bool,
}

/// A uniform grid over the static obstacles: each cell lists (in ascending index order) the
/// obstacles whose bounding circle, grown by `reach`, overlaps the cell. Every obstacle with
/// `L(z) < reach` is therefore listed in the cell of `z`.
#[derive(Clone, Debug)]
struct Grid {
    origin: Vec2,
    h: f64,
    nx: i64,
    ny: i64,
    /// `items[starts[c]..starts[c + 1]]` are the obstacles of cell `c = iy * nx + ix`.
    starts: Vec<u32>,
    items: Vec<u32>,
}

impl Grid {
    fn new(truth: &[Obstacle], statics: &[usize], reach: f64) -> Option<Self> {
        if statics.is_empty() {
            return None;
        }
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        let mut diam = 0.0;
        for &i in statics {
            let (c, r) = truth[i].shape.bounding_circle();
            let r = r + reach;
            for k in 0..2 {
                lo[k] = lo[k].min(c[k] - r);
                hi[k] = hi[k].max(c[k] + r);
            }
            diam += 2.0 * r / statics.len() as f64;
        }
        if !(lo.iter().chain(&hi).all(|v| v.is_finite()) && diam.is_finite() && diam > 0.0) {
            return None;
        }
        let span = (hi[0] - lo[0]).max(hi[1] - lo[1]);
        let h = diam.max(span / MAX_CELLS_PER_AXIS as f64);
        let nx = (libm::floor((hi[0] - lo[0]) / h) as i64 + 1).max(1);
        let ny = (libm::floor((hi[1] - lo[1]) / h) as i64 + 1).max(1);
        let mut cells: Vec<Vec<u32>> = vec![Vec::new(); (nx * ny) as usize];
        for &i in statics {
            let (c, r) = truth[i].shape.bounding_circle();
            let r = r + reach;
            let x0 = (libm::floor((c[0] - r - lo[0]) / h) as i64).clamp(0, nx - 1);
            let x1 = (libm::floor((c[0] + r - lo[0]) / h) as i64).clamp(0, nx - 1);
            let y0 = (libm::floor((c[1] - r - lo[1]) / h) as i64).clamp(0, ny - 1);
            let y1 = (libm::floor((c[1] + r - lo[1]) / h) as i64).clamp(0, ny - 1);
            for iy in y0..=y1 {
                for ix in x0..=x1 {
                    // the disc overlaps the cell if the cell's nearest point is within r
                    let px = c[0].clamp(lo[0] + ix as f64 * h, lo[0] + (ix + 1) as f64 * h);
                    let py = c[1].clamp(lo[1] + iy as f64 * h, lo[1] + (iy + 1) as f64 * h);
                    let (dx, dy) = (px - c[0], py - c[1]);
                    if dx * dx + dy * dy <= r * r * (1.0 + 1e-12) + 1e-300 {
                        cells[(iy * nx + ix) as usize].push(i as u32);
                    }
                }
            }
        }
        let mut starts = Vec::with_capacity(cells.len() + 1);
        let mut items = Vec::new();
        starts.push(0);
        for c in cells {
            items.extend(c);
            starts.push(items.len() as u32);
        }
        Some(Self { origin: lo, h, nx, ny, starts, items })
    }

    /// The (possibly outside) cell coordinates of `z`; non-finite positions map far outside.
    #[inline]
    fn cell(&self, z: Vec2) -> (i64, i64) {
        let f = |v: f64, o: f64| {
            let c = libm::floor((v - o) / self.h);
            if c.is_finite() {
                c.clamp(-1e15, 1e15) as i64
            } else {
                i64::MIN / 4
            }
        };
        (f(z[0], self.origin[0]), f(z[1], self.origin[1]))
    }

    /// The obstacles listed in cell `(ix, iy)` (none outside the grid).
    #[inline]
    fn items(&self, ix: i64, iy: i64) -> &[u32] {
        if ix < 0 || iy < 0 || ix >= self.nx || iy >= self.ny {
            return &[];
        }
        let c = (iy * self.nx + ix) as usize;
        &self.items[self.starts[c] as usize..self.starts[c + 1] as usize]
    }
}

/// The obstacles, and which of them the controller knows.
#[derive(Clone, Debug)]
pub struct ObstacleMap {
    truth: Vec<Obstacle>,
    range: Option<f64>,
    /// Per obstacle: known to the controller.
    known: Vec<bool>,
    /// Indices of the obstacles not yet known (empty without a range).
    unknown: Vec<usize>,
    /// Indices of the moving obstacles (checked one by one every tick).
    movers: Vec<usize>,
    grid: Option<Grid>,
    /// `max(d_d, d_s, footprint)` over obstacles: the grid's growth of every bounding circle.
    reach: f64,
}

impl ObstacleMap {
    /// A world of `obstacles` for a robot of footprint radius `footprint` (m), with an
    /// optional detection range (m of surface distance).
    pub fn new(obstacles: Vec<Obstacle>, range: Option<f64>, footprint: f64) -> Self {
        let n = obstacles.len();
        let reach = obstacles.iter().map(|o| o.avoidance.d_d.max(o.avoidance.d_s)).fold(footprint.max(0.0), f64::max);
        let (movers, statics): (Vec<usize>, Vec<usize>) = (0..n).partition(|&i| obstacles[i].velocity != [0.0; 2]);
        // a few obstacles are cheaper to scan than to look up
        let grid = if n > SMALL_WORLD { Grid::new(&obstacles, &statics, reach) } else { None };
        // without a grid (a small world, or degenerate numbers) every obstacle is checked one by one
        let movers = if grid.is_some() { movers } else { (0..n).collect() };
        let (known, unknown) = match range {
            None => (vec![true; n], Vec::new()),
            Some(_) => (vec![false; n], (0..n).collect()),
        };
        Self { truth: obstacles, range, known, unknown, movers, grid, reach }
    }

    /// The same world with every grid cell listing the obstacles within `range` (m of surface
    /// distance) of it, so that [`PotentialField::nearby`] finds every known obstacle nearer
    /// than `range` (the safety layer's range). A no-op when the grid already reaches that far.
    pub fn with_safety_range(mut self, range: f64) -> Self {
        if range.is_finite() && range > self.reach {
            self.reach = range;
            if self.truth.len() > SMALL_WORLD {
                let statics: Vec<usize> =
                    (0..self.truth.len()).filter(|&i| self.truth[i].velocity == [0.0; 2]).collect();
                self.grid = Grid::new(&self.truth, &statics, range);
                if self.grid.is_none() {
                    self.movers = (0..self.truth.len()).collect();
                }
            }
        }
        self
    }

    /// Every obstacle, known or not.
    pub fn truth(&self) -> &[Obstacle] {
        &self.truth
    }

    /// True if the controller knows obstacle `i` (an index into [`truth`](Self::truth)).
    pub fn is_known(&self, i: usize) -> bool {
        self.known.get(i).copied().unwrap_or(false)
    }

    /// The number of obstacles the controller knows.
    pub fn known_count(&self) -> usize {
        self.truth.len() - self.unknown.len()
    }

    /// Detect, from the position `z` at time `t`, the obstacles within the range.
    #[inline]
    pub fn sense(&mut self, z: Vec2, t: f64) {
        let Some(range) = self.range else { return };
        let mut j = 0;
        while j < self.unknown.len() {
            let i = self.unknown[j];
            let ob = &self.truth[i];
            if !ob.surely_beyond(z, t, range) && ob.distance(z, t) <= range {
                self.known[i] = true;
                self.unknown.swap_remove(j);
            } else {
                j += 1;
            }
        }
    }

    #[inline]
    fn touch(&self, i: usize, body: &Body, t: f64, footprint: f64, c: &mut Contact) {
        let ob = &self.truth[i];
        // neither nearer than the nearest so far nor close enough to set a flag
        if ob.surely_beyond(body.z, t, c.distance.max(self.reach) + body.reach) {
            return;
        }
        let l = match body.rotated {
            None => ob.distance(body.z, t),
            Some(_) => ob.distance_body(body, t),
        };
        c.distance = c.distance.min(l);
        c.collided |= l < footprint;
        c.violated |= l <= ob.avoidance.d_s;
        c.in_detection |= l < ob.avoidance.d_d;
    }

    /// The distances to every obstacle (known or not) at `z`, time `t`, for a robot of footprint radius `footprint` (m,
    /// at most the one given to [`new`](Self::new)). The nearest obstacle is found by a ring
    /// search on the grid, so far obstacles are never looked at.
    #[inline]
    pub fn contact(&self, z: Vec2, t: f64, footprint: f64) -> Contact {
        self.contact_body(&Body { z, rotated: None, reach: 0.0 }, t, footprint)
    }

    /// [`contact`](Self::contact) for a footprint placed at a pose ([`Body`]): the distances
    /// from the footprint's edge, a collision below `footprint` (m: zero for a polygon, whose
    /// distance is already from its edge).
    #[inline]
    pub fn contact_body(&self, body: &Body, t: f64, footprint: f64) -> Contact {
        let z = body.z;
        let mut c = Contact { distance: f64::INFINITY, collided: false, violated: false, in_detection: false };
        for &i in &self.movers {
            self.touch(i, body, t, footprint, &mut c);
        }
        let Some(g) = &self.grid else { return c };
        let (cx, cy) = g.cell(z);
        if cx == i64::MIN / 4 || cy == i64::MIN / 4 {
            // a non-finite position: look at everything
            for i in 0..self.truth.len() {
                self.touch(i, body, t, footprint, &mut c);
            }
            return c;
        }
        // rings of cells at Chebyshev distance k from z's cell; after ring k every obstacle
        // not yet seen has L >= k h + reach
        let gap = |v: i64, n: i64| {
            if v < 0 {
                -v
            } else if v >= n {
                v - n + 1
            } else {
                0
            }
        };
        let k0 = gap(cx, g.nx).max(gap(cy, g.ny));
        let k_max = (cx.max(g.nx - 1 - cx)).max(cy.max(g.ny - 1 - cy)).max(k0);
        let mut k = k0;
        loop {
            if k == 0 {
                for &i in g.items(cx, cy) {
                    self.touch(i as usize, body, t, footprint, &mut c);
                }
            } else {
                let (x0, x1) = ((cx - k).max(0), (cx + k).min(g.nx - 1));
                for iy in [cy - k, cy + k] {
                    if iy >= 0 && iy < g.ny {
                        for ix in x0..=x1 {
                            for &i in g.items(ix, iy) {
                                self.touch(i as usize, body, t, footprint, &mut c);
                            }
                        }
                    }
                }
                let (y0, y1) = ((cy - k + 1).max(0), (cy + k - 1).min(g.ny - 1));
                for ix in [cx - k, cx + k] {
                    if ix >= 0 && ix < g.nx {
                        for iy in y0..=y1 {
                            for &i in g.items(ix, iy) {
                                self.touch(i as usize, body, t, footprint, &mut c);
                            }
                        }
                    }
                }
            }
            if c.distance <= k as f64 * g.h + self.reach - body.reach || k >= k_max {
                break;
            }
            k += 1;
        }
        c
    }
}

impl PotentialField for ObstacleMap {
    /// The potential of the obstacles the controller knows: those listed in the grid cell of
    /// `z` (every obstacle within its `d_d` of `z` is), then the moving ones.
    #[inline]
    fn potential(&self, z: Vec2, w: Vec2, t: f64) -> PotentialEval {
        let mut acc = PotentialEval::default();
        if let Some(g) = &self.grid {
            let (cx, cy) = g.cell(z);
            for &i in g.items(cx, cy) {
                if self.known[i as usize] {
                    self.truth[i as usize].accumulate(z, w, t, &mut acc);
                }
            }
        }
        for &i in &self.movers {
            if self.known[i] {
                self.truth[i].accumulate(z, w, t, &mut acc);
            }
        }
        acc
    }

    /// The known obstacles within `range` of `z`: those of `z`'s grid cell and the moving ones
    /// (complete for `range` up to the grid's reach, see [`ObstacleMap::with_safety_range`]).
    #[inline]
    fn nearby(&self, z: Vec2, t: f64, range: f64, out: &mut [Near; MAX_NEARBY]) -> usize {
        let mut n = 0;
        let mut look = |i: usize| {
            if self.known[i] {
                if let Some(x) = self.truth[i].near(z, t, range) {
                    n = insert_nearest(out, n, x);
                }
            }
        };
        if let Some(g) = &self.grid {
            let (cx, cy) = g.cell(z);
            for &i in g.items(cx, cy) {
                look(i as usize);
            }
        }
        for &i in &self.movers {
            look(i);
        }
        n
    }

    /// The potential of the known obstacles for a footprint placed at a pose (complete when the
    /// grid's reach covers `d_d` plus the body's reach, see [`ObstacleMap::with_safety_range`]).
    #[inline]
    fn potential_body(&self, body: &Body, w: Vec2, t: f64) -> PotentialEval {
        if body.rotated.is_none() {
            return self.potential(body.z, w, t);
        }
        let mut acc = PotentialEval::default();
        if let Some(g) = &self.grid {
            let (cx, cy) = g.cell(body.z);
            for &i in g.items(cx, cy) {
                if self.known[i as usize] {
                    self.truth[i as usize].accumulate_body(body, w, t, &mut acc);
                }
            }
        }
        for &i in &self.movers {
            if self.known[i] {
                self.truth[i].accumulate_body(body, w, t, &mut acc);
            }
        }
        acc
    }

    /// The known obstacles within `range` of a footprint placed at a pose.
    #[inline]
    fn nearby_body(&self, body: &Body, t: f64, range: f64, out: &mut [Near; MAX_NEARBY]) -> usize {
        if body.rotated.is_none() {
            return self.nearby(body.z, t, range, out);
        }
        let mut n = 0;
        let mut look = |i: usize| {
            if self.known[i] {
                if let Some(x) = self.truth[i].near_body(body, t, range) {
                    n = insert_nearest(out, n, x);
                }
            }
        };
        if let Some(g) = &self.grid {
            let (cx, cy) = g.cell(body.z);
            for &i in g.items(cx, cy) {
                look(i as usize);
            }
        }
        for &i in &self.movers {
            look(i);
        }
        n
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use wmr_core::geometry::{Polygon, Segment};
    use wmr_core::{Avoidance, Shape};

    fn disc(x: f64) -> Obstacle {
        Obstacle::new(Shape::Circle { center: [x, 0.0], radius: 0.2 }, Avoidance::default())
    }

    #[test]
    fn detection_range_is_honoured_and_known_obstacles_stay_known() {
        let mut w = ObstacleMap::new(vec![disc(2.0), disc(5.0), disc(9.0)], Some(1.0), 0.25);
        assert_eq!(w.known_count(), 0);
        // surface distance from (0.5, 0) to the first disc is 1.3 > 1.0
        w.sense([0.5, 0.0], 0.0);
        assert_eq!(w.known_count(), 0);
        assert_eq!(w.potential([1.5, 0.0], [0.1, 0.0], 0.0), PotentialEval::default());
        // at (0.81, 0) it is 0.99: known
        w.sense([0.81, 0.0], 0.0);
        assert_eq!(w.known_count(), 1);
        assert!(w.is_known(0) && !w.is_known(1));
        // going back out of range: still known
        w.sense([-10.0, 0.0], 0.0);
        assert_eq!(w.known_count(), 1);
        assert_eq!(w.potential([1.5, 0.0], [0.1, 0.0], 0.0), [disc(2.0)].potential([1.5, 0.0], [0.1, 0.0], 0.0));
        // the true world still judges collisions with unknown obstacles
        let c = w.contact([5.1, 0.0], 0.0, 0.25);
        assert!(c.collided && c.violated && c.in_detection);
        assert!((c.distance - -0.1).abs() < 1e-12);
    }

    #[test]
    fn without_range_everything_is_known() {
        let w = ObstacleMap::new(vec![disc(2.0), disc(5.0)], None, 0.25);
        assert_eq!(w.known_count(), 2);
        assert!(w.is_known(1));
    }

    /// A mixed world with walls, boxes, pentagons and movers.
    fn mixed(n: usize) -> Vec<Obstacle> {
        (0..n)
            .map(|i| {
                let (x, y) = (0.9 * (i % 15) as f64 - 3.0, 1.3 * (i / 15) as f64 - 4.0);
                let shape = match i % 4 {
                    0 => Shape::Circle { center: [x, y], radius: 0.1 + 0.05 * (i % 3) as f64 },
                    1 => Shape::Polygon(Polygon::rectangle([x, y], [0.5, 0.2], i as f64).unwrap()),
                    2 => Shape::Polygon(Polygon::new(&[[x, y], [x + 0.3, y + 0.1], [x + 0.1, y + 0.4]]).unwrap()),
                    _ => Shape::Segment(Segment::new([x, y], [x + 0.2 * (i % 7) as f64, y + 0.9], 0.05)),
                };
                let mut o = Obstacle::new(shape, Avoidance { d_s: 0.2 + 0.01 * (i % 5) as f64, d_d: 0.5 });
                if i % 23 == 5 {
                    o.velocity = [0.05, -0.02];
                }
                o
            })
            .collect()
    }

    #[test]
    fn grid_matches_a_brute_force_scan() {
        for n in [1usize, 2, 10, 200] {
            let obs = mixed(n);
            let w = ObstacleMap::new(obs.clone(), None, 0.25);
            for k in 0..3000 {
                // points inside, around and far outside the world, at several times
                let z = [0.0137 * k as f64 - 15.0, 5.0 * (0.71 * k as f64).sin() + 0.002 * k as f64 - 3.0];
                let t = 0.01 * (k % 300) as f64;
                let c = w.contact(z, t, 0.25);
                let ls: Vec<f64> = obs.iter().map(|o| o.distance(z, t)).collect();
                let brute = ls.iter().copied().fold(f64::INFINITY, f64::min);
                assert_eq!(c.distance, brute, "n {n} at {z:?}");
                assert_eq!(c.collided, ls.iter().any(|&l| l < 0.25));
                assert_eq!(c.in_detection, ls.iter().any(|&l| l < 0.5));
                assert_eq!(c.violated, obs.iter().zip(&ls).any(|(o, &l)| l <= o.avoidance.d_s));
                let (got, want) = (w.potential(z, [0.1, 0.2], t), obs.as_slice().potential(z, [0.1, 0.2], t));
                assert_eq!((got.in_detection, got.violated), (want.in_detection, want.violated));
                for (a, b) in [(got.value, want.value), (got.grad[0], want.grad[0]), (got.hess_w[1], want.hess_w[1])] {
                    assert!((a - b).abs() <= 1e-12 * (1.0 + b.abs()), "n {n} at {z:?}: {a} vs {b}");
                }
            }
        }
        // a non-finite position never panics
        let w = ObstacleMap::new(mixed(20), None, 0.25);
        let _ = w.contact([f64::NAN, 0.0], 0.0, 0.25);
        let _ = w.potential([f64::INFINITY, 0.0], [0.0; 2], 0.0);
    }
}
