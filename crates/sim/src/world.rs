//! The true world: every obstacle at its true position, against which collisions, avoidance
//! violations and clearances are judged (SPEC S9), whatever the controller knows of it, and
//! which the simulated lidar sees.
//!
//! The simulator keeps it apart from the obstacles the controller is told about (the control
//! session's [`ObstacleMap`], where a detection range decides what is known): the truth is
//! consulted from the robot's true position at every tick, the controller's map from what its
//! sensors say. Both use the same index ([`ObstacleMap`]), so a world of hundreds of obstacles
//! costs about what the near ones cost.
//!
//! # Casting a fan of rays ([`World::cast`])
//!
//! A lidar's scan is hundreds of rays from one point. Testing each against every obstacle costs
//! beams x obstacles exact tests (720 x 1,000 per scan in a cluttered world); instead the
//! obstacles are visited nearest first, each one tested only against the beams it can reach,
//! and the visit stops as soon as every beam has hit something nearer than whatever is left
//! (an angular z-buffer, as a renderer fills pixels front to back):
//!
//! - **The index** ([`World::with_rays`], built once): the static obstacles are listed by the
//!   centre of their bounding circle in a uniform grid of cells about one obstacle each
//!   (`h = max(sqrt(area / n), 2 x the median bounding radius)`); obstacles larger than a cell,
//!   and every moving obstacle, are kept apart ("extras") and placed at each scan (where they
//!   are at its time, `Obstacle::shape_at`).
//! - **Rings**: the cells are visited in square rings of increasing Chebyshev distance from
//!   the sensor's cell. An obstacle listed in ring `k` or beyond has its surface at least
//!   `d_k - R` away (`d_k` the distance from the sensor to the edge of the rings before `k`, `R`
//!   the largest bounding radius in the grid). The extras, sorted by the distance of their
//!   bounding circle, are visited between the rings they fall between.
//! - **Beams an obstacle can reach**: those whose direction is within the cone from the sensor
//!   tangent to its bounding circle (half-angle bounded by `rho / sqrt(d^2 - rho^2)`, centre
//!   angle from an `atan2` good to 1.2e-5 rad, widened by 1e-4 rad), and of those only the beams
//!   whose range so far is beyond the obstacle's nearest possible point. Each such beam gets
//!   the exact cast of `wmr_core::ray`.
//! - **Stop**: the beams still open (their range so far beyond the bound of what is left) are
//!   kept in a list that shrinks as beams close; the visit ends when it is empty, or when the
//!   rings have passed the grid and the extras.
//!
//! The result is the same as testing every beam against every obstacle, bit for bit (the same
//! casts give the minimum; every skipped test is one that could not have given it, with a
//! margin of 1e-9 m for rounding): `tests/lidar.rs` compares them on random worlds. Nothing is
//! allocated per cast; the buffers are a [`FanCast`], made once per fan.

use wmr_core::footprint::Body;
use wmr_core::ray::CircleRays;
use wmr_core::{Obstacle, Shape, Vec2};
pub use wmr_nav::obstacles::Contact;
use wmr_nav::ObstacleMap;

/// Every obstacle of a run, indexed for the nearest-distance query and, with
/// [`with_rays`](Self::with_rays), for casting rays.
#[derive(Clone, Debug)]
pub struct World {
    map: ObstacleMap,
    rays: RayIndex,
}

/// Up to this many obstacles no grid is built: each is tested on its own.
const SMALL_WORLD: usize = 8;

/// Largest number of ray-grid cells along one axis (the cell grows to respect it).
const MAX_CELLS_PER_AXIS: f64 = 1024.0;

/// The rings give way to walking single beams ([`RayGrid::march`]) when fewer than this many
/// beams per ring index `k` are still open (ring `k` has `8 k` cells).
const MARCH_BELOW: usize = 8;

/// How much wider than the tangent cone the beams tested against an obstacle are, rad: more
/// than the error of [`fast_atan2`] (1.2e-5 rad) and of the beams' directions.
const ANGLE_MARGIN: f64 = 1e-4;

/// A test skipped because the beam's range so far is nearer than `lb`, the obstacle's nearest
/// possible point, is skipped only if it is nearer by this much (m per m of distance, plus
/// 1e-9 m), so that rounding in `lb` never skips a cast that gives the minimum.
#[inline]
fn slack(d: f64) -> f64 {
    1e-9 * (1.0 + d.abs())
}

/// The ray index: the grid of static obstacles and the extras.
#[derive(Clone, Debug)]
struct RayIndex {
    grid: Option<RayGrid>,
    /// Indices (into the truth) of the obstacles tested one by one at each cast: the moving
    /// ones, the static ones larger than a cell, and all of them in a small world.
    extras: Vec<u32>,
}

/// One static obstacle of the grid: its bounding circle, and the obstacle (`CIRCLE` when the
/// circle is the obstacle itself, which is then cast against without reading the truth).
#[derive(Clone, Copy, Debug)]
struct Item {
    center: Vec2,
    radius: f64,
    index: u32,
}

const CIRCLE: u32 = u32::MAX;

/// A uniform grid over the static obstacles small enough for its cells, listing each once in
/// the cell of its bounding centre (for the rings), and again in every cell its bounding circle
/// overlaps (for marching single beams). The grid covers every listed obstacle whole.
#[derive(Clone, Debug)]
struct RayGrid {
    origin: Vec2,
    h: f64,
    nx: i64,
    ny: i64,
    /// `items[starts[c]..starts[c + 1]]` are the obstacles centred in cell `c = iy * nx + ix`.
    starts: Vec<u32>,
    items: Vec<Item>,
    /// `overlaps[over_starts[c]..over_starts[c + 1]]` are those whose bounding circle (grown by
    /// [`OVERLAP_MARGIN`]) overlaps cell `c`.
    over_starts: Vec<u32>,
    overlaps: Vec<Item>,
    /// The largest bounding radius listed, m.
    reach: f64,
}

/// How much each bounding circle is grown when listed in the cells it overlaps, m: more than the
/// rounding of a beam's walk from cell to cell, so that a beam never passes a listed obstacle's
/// point unseen.
const OVERLAP_MARGIN: f64 = 1e-6;

/// CSR lists from (cell, item) pairs: `(starts, items)` with each cell's items in the order given.
fn csr(cells: usize, pairs: &[(usize, Item)]) -> (Vec<u32>, Vec<Item>) {
    let mut starts = vec![0u32; cells + 1];
    for (c, _) in pairs {
        starts[c + 1] += 1;
    }
    for k in 1..starts.len() {
        starts[k] += starts[k - 1];
    }
    let mut fill = starts.clone();
    let mut items = vec![Item { center: [0.0; 2], radius: 0.0, index: CIRCLE }; pairs.len()];
    for (c, it) in pairs {
        items[fill[*c] as usize] = *it;
        fill[*c] += 1;
    }
    (starts, items)
}

impl RayIndex {
    fn new(truth: &[Obstacle]) -> Self {
        let mut extras = Vec::new();
        let mut statics: Vec<(u32, Vec2, f64)> = Vec::new();
        for (i, o) in truth.iter().enumerate() {
            let (c, r) = o.shape.bounding_circle();
            let fine = c[0].is_finite() && c[1].is_finite() && r.is_finite() && r >= 0.0;
            if o.velocity == [0.0; 2] && fine {
                statics.push((i as u32, c, r));
            } else {
                extras.push(i as u32);
            }
        }
        let grid = if truth.len() > SMALL_WORLD { RayGrid::new(truth, &statics, &mut extras) } else { None };
        if grid.is_none() {
            extras = (0..truth.len() as u32).collect();
        }
        extras.sort_unstable();
        Self { grid, extras }
    }
}

impl RayGrid {
    /// The grid over `statics` (index, bounding centre, radius); the obstacles too large for its
    /// cells go to `extras`. `None` for degenerate numbers.
    fn new(truth: &[Obstacle], statics: &[(u32, Vec2, f64)], extras: &mut Vec<u32>) -> Option<Self> {
        let n = statics.len();
        if n == 0 {
            return None;
        }
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for (_, c, _) in statics {
            for k in 0..2 {
                lo[k] = lo[k].min(c[k]);
                hi[k] = hi[k].max(c[k]);
            }
        }
        let mut radii: Vec<f64> = statics.iter().map(|s| s.2).collect();
        radii.sort_unstable_by(f64::total_cmp);
        let median = radii[n / 2];
        let (wx, wy) = (hi[0] - lo[0], hi[1] - lo[1]);
        let span = wx.max(wy);
        let h = (wx * wy / n as f64).sqrt().max(2.0 * median).max(span / n as f64).max(span / MAX_CELLS_PER_AXIS);
        if !(h.is_finite() && h > 0.0 && span.is_finite()) {
            return None;
        }
        let mut small = Vec::with_capacity(n);
        for &(i, c, r) in statics {
            if r <= h {
                small.push((i, c, r));
            } else {
                extras.push(i);
            }
        }
        if small.is_empty() {
            return None;
        }
        let reach = small.iter().map(|s| s.2).fold(0.0, f64::max);
        // the grid holds every listed obstacle whole
        let pad = reach + 2.0 * OVERLAP_MARGIN;
        let origin = [lo[0] - pad, lo[1] - pad];
        let nx = ((wx + 2.0 * pad) / h).floor() as i64 + 1;
        let ny = ((wy + 2.0 * pad) / h).floor() as i64 + 1;
        if !(nx > 0 && ny > 0 && nx.saturating_mul(ny) <= 1 << 22) {
            return None;
        }
        let at = |v: f64, o: f64, n: i64| (((v - o) / h).floor() as i64).clamp(0, n - 1);
        let mut centred = Vec::with_capacity(small.len());
        let mut over = Vec::with_capacity(4 * small.len());
        for &(i, c, r) in &small {
            let index = if matches!(truth[i as usize].shape, Shape::Circle { .. }) { CIRCLE } else { i };
            let it = Item { center: c, radius: r, index };
            centred.push(((at(c[1], origin[1], ny) * nx + at(c[0], origin[0], nx)) as usize, it));
            let g = r + OVERLAP_MARGIN;
            for iy in at(c[1] - g, origin[1], ny)..=at(c[1] + g, origin[1], ny) {
                for ix in at(c[0] - g, origin[0], nx)..=at(c[0] + g, origin[0], nx) {
                    // the disc overlaps the cell if the cell's nearest point is within g
                    let px = c[0].clamp(origin[0] + ix as f64 * h, origin[0] + (ix + 1) as f64 * h);
                    let py = c[1].clamp(origin[1] + iy as f64 * h, origin[1] + (iy + 1) as f64 * h);
                    if (px - c[0]).powi(2) + (py - c[1]).powi(2) <= g * g {
                        over.push(((iy * nx + ix) as usize, it));
                    }
                }
            }
        }
        let cells = (nx * ny) as usize;
        let (starts, items) = csr(cells, &centred);
        let (over_starts, overlaps) = csr(cells, &over);
        Some(Self { origin, h, nx, ny, starts, items, over_starts, overlaps, reach })
    }

    /// The (possibly outside) cell coordinates of a finite `z`.
    #[inline]
    fn cell(&self, z: Vec2) -> (i64, i64) {
        let f = |v: f64, o: f64| ((v - o) / self.h).floor().clamp(-1e15, 1e15) as i64;
        (f(z[0], self.origin[0]), f(z[1], self.origin[1]))
    }

    /// The obstacles of cell `(ix, iy)`, inside the grid.
    #[inline]
    fn items(&self, ix: i64, iy: i64) -> &[Item] {
        let c = (iy * self.nx + ix) as usize;
        &self.items[self.starts[c] as usize..self.starts[c + 1] as usize]
    }

    /// The obstacles whose bounding circle overlaps cell `(ix, iy)`, inside the grid.
    #[inline]
    fn overlaps(&self, ix: i64, iy: i64) -> &[Item] {
        let c = (iy * self.nx + ix) as usize;
        &self.overlaps[self.over_starts[c] as usize..self.over_starts[c + 1] as usize]
    }

    /// Walk beam `i` of `c` from `t0` (m along it) through the cells it crosses (Amanatides and
    /// Woo), testing the obstacles overlapping each, until its range is certain: a hit before
    /// the cell's exit, the range's end, or the grid's edge.
    fn march(&self, c: &mut Caster, i: usize, t0: f64, truth: &[Obstacle]) {
        let (Some(&d), Some(&start)) = (c.dirs.get(i), c.ranges.get(i)) else { return };
        let (o, h) = (c.o, self.h);
        let lo = self.origin;
        let hi = [lo[0] + self.nx as f64 * h, lo[1] + self.ny as f64 * h];
        // the part of [t0, end] inside the grid's box
        let (mut ta, mut tb) = (t0.max(0.0), start.min(c.max));
        for k in 0..2 {
            if d[k] == 0.0 {
                if o[k] < lo[k] || o[k] > hi[k] {
                    return;
                }
            } else {
                let (u, v) = ((lo[k] - o[k]) / d[k], (hi[k] - o[k]) / d[k]);
                ta = ta.max(u.min(v));
                tb = tb.min(u.max(v));
            }
        }
        if ta.is_nan() || tb.is_nan() || ta > tb {
            return;
        }
        let cell = |k: usize, n: i64| (((o[k] + ta * d[k] - lo[k]) / h).max(0.0) as i64).min(n - 1);
        let (mut ix, mut iy) = (cell(0, self.nx), cell(1, self.ny));
        // where the beam crosses the next cell boundary in x and in y, and how far apart those are
        let cross = |k: usize, at: i64| {
            if d[k] == 0.0 {
                (f64::INFINITY, f64::INFINITY)
            } else {
                let edge = lo[k] + (at + i64::from(d[k] > 0.0)) as f64 * h;
                ((edge - o[k]) / d[k], h / d[k].abs())
            }
        };
        let ((mut tx, dtx), (mut ty, dty)) = (cross(0, ix), cross(1, iy));
        let (sx, sy) = (if d[0] > 0.0 { 1 } else { -1 }, if d[1] > 0.0 { 1 } else { -1 });
        let (mut best, max) = (start, c.max);
        let (mut cells, mut tests) = (0, 0);
        loop {
            cells += 1;
            for it in self.overlaps(ix, iy) {
                let m = if best < max { best } else { max };
                tests += 1;
                let hit = if it.index == CIRCLE {
                    wmr_core::ray::circle(o, d, it.center, it.radius, m)
                } else {
                    truth[it.index as usize].shape.ray_cast(o, d, m)
                };
                if let Some(t) = hit {
                    if t < best {
                        best = t;
                    }
                }
            }
            let exit = if tx < ty { tx } else { ty };
            if best <= exit || exit >= tb {
                break;
            }
            if tx < ty {
                ix += sx;
                tx += dtx;
                if !(0..self.nx).contains(&ix) {
                    break;
                }
            } else {
                iy += sy;
                ty += dty;
                if !(0..self.ny).contains(&iy) {
                    break;
                }
            }
        }
        c.ranges[i] = best;
        c.stats.cells += cells;
        c.stats.tests += tests;
    }

    /// The distance from `o` (in cell `(cx, cy)`) to the edge of the square of cells at
    /// Chebyshev distance below `k` from it: every point of ring `k` and beyond is at least this
    /// far, m (0 for `k = 0`).
    #[inline]
    fn inner_distance(&self, o: Vec2, (cx, cy): (i64, i64), k: i64) -> f64 {
        if k <= 0 {
            return 0.0;
        }
        let h = self.h;
        let left = self.origin[0] + (cx - k + 1) as f64 * h;
        let right = self.origin[0] + (cx + k) as f64 * h;
        let bottom = self.origin[1] + (cy - k + 1) as f64 * h;
        let top = self.origin[1] + (cy + k) as f64 * h;
        (o[0] - left).min(right - o[0]).min(o[1] - bottom).min(top - o[1]).max(0.0)
    }
}

/// The number of `values` above `floor`, four lanes at a time (the compiler makes it a few
/// vector compares per four values).
#[inline]
fn count_above(values: &[f64], floor: f64) -> usize {
    let mut lanes = [0u32; 4];
    let chunks = values.chunks_exact(4);
    let rest = chunks.remainder();
    for c in chunks {
        for k in 0..4 {
            lanes[k] += u32::from(c[k] > floor);
        }
    }
    let tail: u32 = rest.iter().map(|&v| u32::from(v > floor)).sum();
    (lanes.iter().sum::<u32>() + tail) as usize
}

/// `atan2(y, x)` (rad, in `[-pi, pi]`) within 1.2e-5 rad (the polynomial's 1e-5 plus its
/// rounded coefficients): Abramowitz and Stegun 4.4.49 on `[0, 1]`, mapped to every octant; `0`
/// at the origin. Four times cheaper than `libm::atan2`, and only used to choose which beams to
/// test (with [`ANGLE_MARGIN`]).
#[inline]
fn fast_atan2(y: f64, x: f64) -> f64 {
    use std::f64::consts::{FRAC_PI_2, PI};
    let (ax, ay) = (x.abs(), y.abs());
    let (num, den, swap) = if ay > ax { (ax, ay, true) } else { (ay, ax, false) };
    if den.is_nan() || den <= 0.0 {
        return 0.0;
    }
    let z = num / den;
    let z2 = z * z;
    let p = z * (0.9998660 + z2 * (-0.3302995 + z2 * (0.1801410 + z2 * (-0.0851330 + z2 * 0.0208351))));
    let a = if swap { FRAC_PI_2 - p } else { p };
    let a = if x < 0.0 { PI - a } else { a };
    if y < 0.0 {
        -a
    } else {
        a
    }
}

/// A fan of rays, as a lidar's beams: beam `i` at `angle_min + i * increment` (rad) in the
/// fan's frame, at most one turn.
#[derive(Clone, Debug, PartialEq)]
pub struct Fan {
    angle_min: f64,
    increment: f64,
    /// `(cos, sin)` of each beam's angle in the fan's frame.
    local: Vec<Vec2>,
}

impl Fan {
    /// `n` beams from `angle_min` (rad) every `increment` (rad, positive; the beams span at most
    /// one turn). A non-finite or non-positive increment, or a span beyond one turn, gives a fan
    /// of one beam at `angle_min` (0 if that is not finite either).
    pub fn new(angle_min: f64, increment: f64, n: usize) -> Self {
        let span = increment * n.saturating_sub(1) as f64;
        let fine = angle_min.is_finite()
            && increment.is_finite()
            && increment > 0.0
            && span <= std::f64::consts::TAU * (1.0 + 1e-12);
        let (angle_min, increment, n) = match fine {
            true => (angle_min, increment, n),
            false => (if angle_min.is_finite() { angle_min } else { 0.0 }, 1.0, n.min(1)),
        };
        let local = (0..n)
            .map(|i| {
                let (s, c) = libm::sincos(angle_min + i as f64 * increment);
                [c, s]
            })
            .collect();
        Self { angle_min, increment, local }
    }

    /// The number of beams.
    pub fn len(&self) -> usize {
        self.local.len()
    }

    /// True for a fan of no beams.
    pub fn is_empty(&self) -> bool {
        self.local.is_empty()
    }

    /// The first beam's angle in the fan's frame, rad.
    pub fn angle_min(&self) -> f64 {
        self.angle_min
    }

    /// The angle between consecutive beams, rad.
    pub fn increment(&self) -> f64 {
        self.increment
    }

    /// The unit directions of the beams in the world, with the fan's frame turned by `yaw`
    /// (rad), into `out` (as many as both have).
    pub fn directions(&self, yaw: f64, out: &mut [Vec2]) {
        let (s, c) = libm::sincos(yaw);
        for (d, l) in out.iter_mut().zip(&self.local) {
            *d = [c * l[0] - s * l[1], s * l[0] + c * l[1]];
        }
    }
}

/// What casts cost: counts summed over every [`World::cast`] made with one [`FanCast`].
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct CastStats {
    /// Casts made.
    pub casts: u64,
    /// Obstacles whose cone was computed (grid items and extras).
    pub obstacles: u64,
    /// Exact ray-shape tests.
    pub tests: u64,
    /// Grid cells visited.
    pub cells: u64,
}

/// The buffers of [`World::cast`] for one fan and one world: made once, reused by every cast.
#[derive(Clone, Debug)]
pub struct FanCast {
    dirs: Vec<Vec2>,
    ranges: Vec<f64>,
    open: Vec<u32>,
    extras: Vec<(f64, u32)>,
    stats: CastStats,
}

impl FanCast {
    /// Buffers for casting `fan` in `world`.
    pub fn new(fan: &Fan, world: &World) -> Self {
        let n = fan.len();
        Self {
            dirs: vec![[1.0, 0.0]; n],
            ranges: vec![f64::INFINITY; n],
            open: Vec::with_capacity(n),
            extras: Vec::with_capacity(world.rays.extras.len()),
            stats: CastStats::default(),
        }
    }

    /// The range of each beam at the last cast, m: the distance to the first obstacle surface
    /// along it, `inf` where there is none within the cast's `max`.
    pub fn ranges(&self) -> &[f64] {
        &self.ranges
    }

    /// The unit direction of each beam in the world at the last cast.
    pub fn directions(&self) -> &[Vec2] {
        &self.dirs
    }

    /// What the casts made so far cost.
    pub fn stats(&self) -> CastStats {
        self.stats
    }
}

/// The exact test of one obstacle against a run of beams: each beam whose range so far is
/// beyond `floor` gets the obstacle's first hit if nearer (capped at `max`). Returns the number
/// of beams tested.
trait Beams {
    fn beams(&self, ranges: &mut [f64], dirs: &[Vec2], o: Vec2, floor: f64, max: f64) -> u64;
}

/// Any shape, through `Shape::ray_cast` (a closure: origin, direction, max -> first hit).
struct Any<F: Fn(Vec2, Vec2, f64) -> Option<f64>>(F);

impl<F: Fn(Vec2, Vec2, f64) -> Option<f64>> Beams for Any<F> {
    #[inline(always)]
    fn beams(&self, ranges: &mut [f64], dirs: &[Vec2], o: Vec2, floor: f64, max: f64) -> u64 {
        let mut tests = 0;
        for (best, d) in ranges.iter_mut().zip(dirs) {
            if *best > floor {
                tests += 1;
                if let Some(t) = (self.0)(o, *d, if *best < max { *best } else { max }) {
                    if t < *best {
                        *best = t;
                    }
                }
            }
        }
        tests
    }
}

/// A circle, with what does not depend on the beam computed once per obstacle: the same
/// operations as `wmr_core::ray::circle`, so the same ranges bit for bit.
impl Beams for CircleRays {
    #[inline(always)]
    fn beams(&self, ranges: &mut [f64], dirs: &[Vec2], _o: Vec2, floor: f64, max: f64) -> u64 {
        let mut tests = 0;
        for (best, d) in ranges.iter_mut().zip(dirs) {
            if *best > floor {
                tests += 1;
                if let Some(t) = self.cast(*d, if *best < max { *best } else { max }) {
                    if t < *best {
                        *best = t;
                    }
                }
            }
        }
        tests
    }
}

/// One cast in progress: the fan's geometry in the world and the ranges so far.
struct Caster<'a> {
    o: Vec2,
    /// The world angle of beam 0, in `[0, 2 pi)`, rad.
    rel: f64,
    inv_inc: f64,
    /// The angle from the first beam to the last, rad.
    span: f64,
    max: f64,
    dirs: &'a [Vec2],
    ranges: &'a mut [f64],
    stats: &'a mut CastStats,
}

impl Caster<'_> {
    /// Test the beams that can reach an obstacle of bounding circle `(c, r)` with `cast`
    /// (origin, direction, max) -> the exact first hit.
    #[inline(always)]
    fn visit(&mut self, c: Vec2, r: f64, cast: impl Beams) {
        use std::f64::consts::{PI, TAU};
        let (dx, dy) = (c[0] - self.o[0], c[1] - self.o[1]);
        let d2 = dx * dx + dy * dy;
        // beyond the range (lb = |c - o| - r > max), without a square root; NaN too
        let reach = self.max + r + slack(self.max);
        if d2.is_nan() || d2 > reach * reach {
            return;
        }
        self.stats.obstacles += 1;
        let dist = d2.sqrt();
        let floor = dist - r - slack(dist);
        let e2 = d2 - r * r;
        if e2 > 0.0 {
            let half = r / e2.sqrt() + ANGLE_MARGIN;
            if half < PI {
                let mut a = fast_atan2(dy, dx) - self.rel;
                if a < 0.0 {
                    a += TAU;
                }
                if a < 0.0 {
                    a += TAU;
                }
                // the cone's angles from beam 0, and the same a turn up or down (a fan of up to a
                // whole turn: the windows are disjoint for a half-angle below pi)
                self.beams(a - half, a + half, floor, &cast);
                if a + half >= TAU {
                    self.beams(a - TAU - half, a - TAU + half, floor, &cast);
                }
                if a - half <= self.span - TAU {
                    self.beams(a + TAU - half, a + TAU + half, floor, &cast);
                }
                return;
            }
        }
        // the sensor is inside the bounding circle (or nearly): every beam
        let n = self.ranges.len();
        self.test(0, n, floor, &cast);
    }

    /// Test the beams at angles `[lo, hi]` from beam 0 (rad) whose range so far is beyond `floor`.
    #[inline(always)]
    fn beams(&mut self, lo: f64, hi: f64, floor: f64, cast: &impl Beams) {
        let n = self.ranges.len().min(self.dirs.len());
        let (lo, hi) = (lo * self.inv_inc, hi * self.inv_inc);
        if !(hi >= 0.0 && lo < n as f64) {
            return;
        }
        // ceil(lo) and floor(hi) by truncation, both non-negative here
        let i0 = if lo <= 0.0 {
            0
        } else {
            let t = lo as usize;
            t + usize::from((t as f64) < lo)
        };
        let i1 = (hi as usize).min(n - 1);
        self.test(i0, i1 + 1, floor, cast);
    }

    /// Test beams `i0..i1` whose range so far is beyond `floor`.
    #[inline(always)]
    fn test(&mut self, i0: usize, i1: usize, floor: f64, cast: &impl Beams) {
        let (Some(ranges), Some(dirs)) = (self.ranges.get_mut(i0..i1), self.dirs.get(i0..i1)) else { return };
        self.stats.tests += cast.beams(ranges, dirs, self.o, floor, self.max);
    }
}

impl World {
    /// The world of `obstacles`, indexed for queries from as far as `reach` (m): a point robot's
    /// footprint radius, or what a footprint polygon needs (its reach plus `d_d`).
    pub fn new(obstacles: Vec<Obstacle>, reach: f64) -> Self {
        // without the index every obstacle is an extra, tested on its own
        let rays = RayIndex { grid: None, extras: (0..obstacles.len() as u32).collect() };
        Self { map: ObstacleMap::new(obstacles, None, reach), rays }
    }

    /// The same world indexed for [`cast`](Self::cast) (module docs); without the index every
    /// obstacle is tested on its own, with the same results.
    pub fn with_rays(mut self) -> Self {
        self.rays = RayIndex::new(self.map.truth());
        self
    }

    /// Every obstacle (at `t = 0`; each moves with its constant velocity).
    pub fn obstacles(&self) -> &[Obstacle] {
        self.map.truth()
    }

    /// The true distances at `z` (m), time `t` (s), for a robot of footprint radius
    /// `footprint` (m, at most the one given to [`new`](Self::new)).
    #[inline]
    pub fn contact(&self, z: Vec2, t: f64, footprint: f64) -> Contact {
        self.map.contact(z, t, footprint)
    }

    /// The true distances from a footprint polygon placed at the robot's true pose ([`Body`]):
    /// from its edge, a collision below zero.
    #[inline]
    pub fn contact_body(&self, body: &Body, t: f64) -> Contact {
        self.map.contact_body(body, t, 0.0)
    }

    /// The first obstacle surface along the ray `origin + s dir` (m; `dir` a unit vector) at
    /// time `t` (s), if within `max` (m): every obstacle tested, the reference
    /// [`cast`](Self::cast) is checked against.
    pub fn cast_ray(&self, origin: Vec2, dir: Vec2, t: f64, max: f64) -> Option<f64> {
        let mut best: Option<f64> = None;
        for o in self.obstacles() {
            if let Some(s) = o.shape_at(t).ray_cast(origin, dir, max) {
                best = Some(best.map_or(s, |b| b.min(s)));
            }
        }
        best
    }

    /// Cast `fan` from `origin` (m) with its frame turned by `yaw` (rad), at time `t` (s), up to
    /// `max` (m), into `cast` (made for this fan and world): each beam's distance to the first
    /// obstacle surface where it is at `t`, `inf` for none within `max` ([`FanCast::ranges`]).
    /// Exactly what [`cast_ray`](Self::cast_ray) gives for each beam, through the index (module
    /// docs). A non-finite origin or yaw sees nothing. No allocation.
    pub fn cast(&self, origin: Vec2, yaw: f64, t: f64, max: f64, fan: &Fan, cast: &mut FanCast) {
        let n = fan.len().min(cast.ranges.len()).min(cast.dirs.len());
        cast.ranges.fill(f64::INFINITY);
        cast.stats.casts += 1;
        if n == 0 || !(origin[0].is_finite() && origin[1].is_finite() && yaw.is_finite() && max >= 0.0) {
            return;
        }
        fan.directions(yaw, &mut cast.dirs);
        let truth = self.map.truth();
        // the extras where they are at t, nearest first
        cast.extras.clear();
        for &i in &self.rays.extras {
            let (c, r) = truth[i as usize].shape_at(t).bounding_circle();
            let lb = (c[0] - origin[0]).hypot(c[1] - origin[1]) - r;
            if lb <= max {
                cast.extras.push((lb, i));
            }
        }
        cast.extras.sort_unstable_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        let rel = (yaw + fan.angle_min).rem_euclid(std::f64::consts::TAU);
        let FanCast { dirs, ranges, open, extras, stats } = cast;
        let mut c = Caster {
            o: origin,
            rel,
            inv_inc: 1.0 / fan.increment,
            span: fan.increment * (n - 1) as f64,
            max,
            dirs: &dirs[..n],
            ranges: &mut ranges[..n],
            stats,
        };
        let extra = |c: &mut Caster, i: u32| {
            let shape = truth[i as usize].shape_at(t);
            let (center, r) = shape.bounding_circle();
            c.visit(center, r, Any(|o, d, m| shape.ray_cast(o, d, m)));
        };
        // the number of beams whose range so far is beyond `bound` (not yet certain)
        let still_open = |c: &Caster, bound: f64| {
            let floor = bound - slack(bound);
            if c.max.is_nan() || floor.is_nan() || c.max <= floor {
                return 0;
            }
            count_above(c.ranges, floor)
        };
        let mut next = 0;
        if let Some(g) = &self.rays.grid {
            let (cx, cy) = g.cell(origin);
            let dx = (-cx).max(cx - (g.nx - 1)).max(0);
            let dy = (-cy).max(cy - (g.ny - 1)).max(0);
            let kmin = dx.max(dy);
            let kmax = cx.max(g.nx - 1 - cx).max(cy).max(g.ny - 1 - cy);
            for k in kmin..=kmax {
                let inner = g.inner_distance(origin, (cx, cy), k) - g.reach;
                let outer = g.inner_distance(origin, (cx, cy), k + 1) - g.reach;
                let pending = extras.get(next).map_or(f64::INFINITY, |e| e.0);
                let bound = inner.min(pending);
                // (nothing closes before the bound is positive: every range is at least 0)
                let open_now = if bound > 0.0 { still_open(&c, bound) } else { n };
                if open_now == 0 {
                    return;
                }
                // few beams left open for the cells of a ring: walk each of them instead, from
                // where the obstacles not yet visited can start
                if k > kmin && open_now < MARCH_BELOW * k as usize {
                    let floor = bound - slack(bound);
                    open.clear();
                    open.extend((0..n as u32).filter(|&i| c.ranges[i as usize] > floor));
                    let t0 = inner - slack(inner);
                    for &i in open.iter() {
                        g.march(&mut c, i as usize, t0, truth);
                    }
                    break;
                }
                while let Some(&(lb, i)) = extras.get(next) {
                    if lb > outer {
                        break;
                    }
                    extra(&mut c, i);
                    next += 1;
                }
                let cell = |c: &mut Caster, ix: i64, iy: i64| {
                    c.stats.cells += 1;
                    for it in g.items(ix, iy) {
                        if it.index == CIRCLE {
                            let rays = CircleRays::new(c.o, it.center, it.radius);
                            c.visit(it.center, it.radius, rays);
                        } else {
                            let s = &truth[it.index as usize].shape;
                            c.visit(it.center, it.radius, Any(|o, d, m| s.ray_cast(o, d, m)));
                        }
                    }
                };
                let (x0, x1) = ((cx - k).max(0), (cx + k).min(g.nx - 1));
                if k == 0 {
                    cell(&mut c, cx, cy);
                    continue;
                }
                for iy in [cy - k, cy + k] {
                    if (0..g.ny).contains(&iy) {
                        for ix in x0..=x1 {
                            cell(&mut c, ix, iy);
                        }
                    }
                }
                let (y0, y1) = ((cy - k + 1).max(0), (cy + k - 1).min(g.ny - 1));
                for ix in [cx - k, cx + k] {
                    if (0..g.nx).contains(&ix) {
                        for iy in y0..=y1 {
                            cell(&mut c, ix, iy);
                        }
                    }
                }
            }
        }
        // what is left: the extras beyond the grid's rings, nearest first
        while let Some(&(lb, i)) = extras.get(next) {
            if next % 8 == 0 && still_open(&c, lb) == 0 {
                return;
            }
            extra(&mut c, i);
            next += 1;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fast_atan2_is_within_its_bound() {
        let mut worst: f64 = 0.0;
        let n = 200_000;
        for k in 0..n {
            let a = -3.2 + 6.4 * k as f64 / n as f64;
            for r in [1e-3, 1.0, 37.0] {
                let (y, x) = (r * a.sin(), r * a.cos());
                worst = worst.max((fast_atan2(y, x) - libm::atan2(y, x)).abs());
            }
        }
        assert!(worst < 1.2e-5, "{worst}");
        assert!(worst > 1e-6, "the approximation is an approximation: {worst}");
        assert_eq!(fast_atan2(0.0, 0.0), 0.0);
        assert!((fast_atan2(1.0, 0.0) - std::f64::consts::FRAC_PI_2).abs() < 1.2e-5);
        assert!((fast_atan2(-1.0, -1.0) + 0.75 * std::f64::consts::PI).abs() < 1.2e-5);
    }

    #[test]
    fn fans_point_where_their_angles_say() {
        let f = Fan::new(-1.0, 0.5, 5);
        assert_eq!(f.len(), 5);
        let mut d = [[0.0; 2]; 5];
        f.directions(0.25, &mut d);
        for (i, v) in d.iter().enumerate() {
            let a = 0.25 - 1.0 + 0.5 * i as f64;
            assert!((v[0] - a.cos()).abs() < 1e-15 && (v[1] - a.sin()).abs() < 1e-15);
        }
        // bad geometry: one beam, never a panic
        assert_eq!(Fan::new(0.0, 0.0, 10).len(), 1);
        assert_eq!(Fan::new(0.0, 1.0, 10).len(), 1);
        assert_eq!(Fan::new(f64::NAN, 0.1, 10).angle_min(), 0.0);
        assert_eq!(Fan::new(0.0, 0.1, 0).len(), 0);
    }

    #[test]
    fn ring_bounds_hold_every_farther_point() {
        // a grid of cells 0.5 m from (0, 0): from (1.2, 0.7) (cell (2, 1)), the square of rings
        // below 2 spans x in [0.5, 2.0], y in [0.0, 1.5]: 0.7 from its bottom edge
        let g = RayGrid {
            origin: [0.0, 0.0],
            h: 0.5,
            nx: 10,
            ny: 10,
            starts: vec![0; 101],
            items: Vec::new(),
            over_starts: vec![0; 101],
            overlaps: Vec::new(),
            reach: 0.0,
        };
        let o = [1.2, 0.7];
        assert_eq!(g.cell(o), (2, 1));
        assert!((g.inner_distance(o, (2, 1), 2) - 0.7).abs() < 1e-12);
        assert!((g.inner_distance(o, (2, 1), 1) - 0.2).abs() < 1e-12);
        assert_eq!(g.inner_distance(o, (2, 1), 0), 0.0);
    }
}
