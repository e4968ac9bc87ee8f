//! The controller's own model of the world when it sees only scans (`sensors.perception =
//! "lidar"`): the points the lidar hit, kept for a while, in a grid that rolls with the robot.
//!
//! Why points and not an occupancy grid with costs: the laws here (the S5 potential, the safety
//! layer's barriers, the planners' clearance) need *distances* to surfaces with a normal, and a
//! hit point is a sample of the surface, exact to the lidar's noise. Kept as points (one per
//! cell, the newest), a wall is a row of them `cell` apart; the nearest of them is within
//! `cell / 2` along the wall of the true nearest surface point, which costs at most
//! `cell^2 / (8 L)` of distance at range `L` (0.3 mm at 1 m for 5 cm cells).
//!
//! - **Marking**: every return (a finite range in `[range_min, range_max]`) becomes a point in
//!   the world frame through the robot's measured pose and the sensor's mount; it replaces what
//!   its cell held.
//! - **Clearing** (Nav2's obstacle layer clears along rays; here the test runs the other way
//!   round, which costs per stored point instead of per cell crossed): a stored point in the
//!   scan's field of view is removed when the three beams around its bearing all reach past it
//!   (by `clear_margin`) or see nothing within `range_max`: the lidar looked through where it
//!   was. That is how what moved away is forgotten. Beams that returned nothing useful (NaN, too
//!   near) never clear.
//! - **Memory**: a point not seen again is forgotten `persistence` seconds after its last hit
//!   (behind the robot, out of the field of view, it is kept that long: useful while the robot
//!   turns or backs up).
//! - **The grid rolls**: cells are addressed by their global index modulo the grid's size, and
//!   each remembers its global index, so moving never copies anything; a point farther than
//!   half the window from the robot is dropped.
//!
//! Every buffer is allocated in [`LocalMap::new`]; nothing allocates per scan or per query.

use alloc::vec;
use alloc::vec::Vec;

use wmr_core::footprint::Body;
use wmr_core::params::Valid;
use wmr_core::potential::{Near, MAX_NEARBY};
use wmr_core::{Avoidance, Obstacle, PotentialEval, PotentialField, Shape, Vec2};

use crate::planner::{Clearance, PlanSettings};
use crate::scan::{Reading, Scan};
use crate::tracks::{Track, TrackParams, Tracker, MAX_CLUSTERS};

wmr_core::params! {
    /// The local map's parameters, the scenario's `[controller.local_map]` (used with
    /// `sensors.perception = "lidar"`).
    pub struct LocalMapParams {
        /// The size of a cell: points are thinned to one per cell.
        cell: f64 = 0.05; "m", Valid::POSITIVE;
        /// The side of the square window kept around the robot.
        window: f64 = 12.0; "m", Valid::POSITIVE;
        /// How long a point is kept after its last hit. Inside the field of view a point is
        /// hit again at every scan or cleared by the beams that look through it, so this is the
        /// memory of what the lidar cannot see now (behind the robot, or hidden behind something
        /// nearer): long, since a robot working its way through a narrow place for minutes
        /// backs and turns into what it saw minutes ago (the window bounds the memory in
        /// space). What moves is forgotten after `mover_persistence`.
        persistence: f64 = 600.0; "s", Valid::POSITIVE;
        /// The radius of the disc each point stands for: the lidar's noise (about 2 sigma of a
        /// 1 cm lidar) and the gaps between beams (the true surface between two hits can be
        /// nearer than either: under 1 mm for 720 beams over 270 degrees at 2 m).
        point_radius: f64 = 0.02; "m", Valid::NON_NEGATIVE;
        /// How far past a point the beams must reach to clear it.
        clear_margin: f64 = 0.1; "m", Valid::NON_NEGATIVE;
        /// The number of directions around the robot in which the nearest point is handed to
        /// the potential (and, beyond `guard`, to the safety layer).
        sectors: usize = 32; "", Valid::between(4.0, 256.0);
        /// The farthest points handed to the controller, beyond the detection radius.
        reach: f64 = 1.5; "m", Valid::POSITIVE;
        /// Every point this near P0 at a scan is handed to the safety layer, not only the
        /// nearest per sector: one point per sector leaves gaps between the selected discs that
        /// a footprint's corner slips through (11 degree sectors are 6 cm wide at 0.3 m, wider
        /// than the 4 cm of a point's radius and d_s). The footprint's outer radius, what it
        /// may move between two scans and the margins: 0.5 m for the Jackal-sized box at 20 Hz.
        guard: f64 = 0.5; "m", Valid::NON_NEGATIVE;
        /// The largest number of those points (the nearest to P0 when more are within `guard`).
        guard_points: usize = 64; "", Valid::between(0.0, 4096.0);
        /// The largest number of beams of a scan.
        max_beams: usize = 2048; "", Valid::between(1.0, 100_000.0);
        /// How long the returns of something moving (a tracked cluster faster than
        /// `min_speed`) are kept: short, so that a walker leaves no trail.
        mover_persistence: f64 = 0.3; "s", Valid::POSITIVE;
        /// Below this speed a tracked cluster counts as static.
        min_speed: f64 = 0.25; "m/s", Valid::NON_NEGATIVE;
        /// The largest backward reference speed when the lidar does not see all round
        /// (`fov_deg < 360`): behind the robot the map holds only what it saw before, so the
        /// safety layer's barriers there are no better than the memory.
        reverse_speed: f64 = 0.2; "m/s", Valid::NON_NEGATIVE;
    }
}

/// The most beams on either side of a point's bearing that must see through it to clear it.
const MAX_CLEAR_BEAMS: usize = 32;

/// One cell: its global index and its point (or none), with the velocity of the moving thing it
/// came from (zero for a static return).
#[derive(Clone, Copy, Debug, PartialEq)]
struct Cell {
    key: (i32, i32),
    point: Vec2,
    seen: f64,
    /// When the cell got a point, s (it has held one since).
    since: f64,
    velocity: Vec2,
}

const EMPTY: Cell = Cell {
    key: (i32::MIN, i32::MIN),
    point: [0.0; 2],
    seen: f64::NEG_INFINITY,
    since: f64::NEG_INFINITY,
    velocity: [0.0; 2],
};

/// The points near the robot, selected at the last scan: what the controller's potential and
/// safety layer see until the next scan.
#[derive(Clone, Debug)]
pub struct LocalMap {
    params: LocalMapParams,
    avoidance: Avoidance,
    n: usize,
    cells: Vec<Cell>,
    /// Indices of occupied cells (a cell is listed once, while it holds a point).
    occupied: Vec<u32>,
    /// The selected points: the nearest per sector around the robot (the potential's).
    near: Vec<Obstacle>,
    /// The safety layer's points: every point within `guard` of the robot (at most
    /// `guard_points`), and the sector points beyond.
    guarded: Vec<Obstacle>,
    /// Scratch of `select`: (distance squared, point, velocity) of the points within `guard`.
    within: Vec<(f64, Vec2, Vec2)>,
    scans: u64,
    tracker: Tracker,
    /// The current scan's hit points in the world frame (`None`: no return).
    hits: Vec<Option<Vec2>>,
}

impl LocalMap {
    /// An empty map; `avoidance` gives every point its `d_s`, `d_d`.
    pub fn new(params: LocalMapParams, avoidance: Avoidance) -> Self {
        let n = (libm::ceil(params.window / params.cell) as usize).clamp(8, 4096);
        Self {
            params,
            avoidance,
            n,
            cells: vec![EMPTY; n * n],
            occupied: Vec::with_capacity(n * n),
            near: Vec::with_capacity(params.sectors.max(1)),
            guarded: Vec::with_capacity(params.sectors.max(1) + params.guard_points),
            within: Vec::with_capacity(params.guard_points),
            scans: 0,
            tracker: Tracker::new(TrackParams { min_speed: params.min_speed, ..TrackParams::default() }),
            hits: Vec::with_capacity(params.max_beams),
        }
    }

    /// The parameters.
    pub fn params(&self) -> &LocalMapParams {
        &self.params
    }

    /// The number of points stored.
    pub fn points(&self) -> usize {
        self.occupied.len()
    }

    /// The scans folded in so far.
    pub fn scans(&self) -> u64 {
        self.scans
    }

    /// The clusters followed from scan to scan (people, carts, posts), with their velocities.
    pub fn tracks(&self) -> impl Iterator<Item = &Track> {
        self.tracker.tracks()
    }

    /// The points the controller sees now (the nearest per sector at the last scan).
    pub fn nearby_points(&self) -> &[Obstacle] {
        &self.near
    }

    /// Every stored point and its last hit time (s), in no particular order.
    pub fn stored(&self) -> impl Iterator<Item = (Vec2, f64)> + '_ {
        self.occupied.iter().map(|&i| {
            let c = &self.cells[i as usize];
            (c.point, c.seen)
        })
    }

    fn slot(&self, key: (i32, i32)) -> usize {
        let n = self.n as i64;
        let (x, y) = ((key.0 as i64).rem_euclid(n), (key.1 as i64).rem_euclid(n));
        (y * n + x) as usize
    }

    fn key(&self, p: Vec2) -> (i32, i32) {
        let h = self.params.cell;
        let f = |v: f64| libm::floor(v / h).clamp(-1e9, 1e9) as i32;
        (f(p[0]), f(p[1]))
    }

    /// Fold a (checked) scan in, taken with the robot at `pose = [x, y, theta]` (m, m, rad).
    pub fn integrate(&mut self, scan: &Scan<'_>, pose: [f64; 3]) {
        self.scans += 1;
        let (s, c) = libm::sincos(pose[2]);
        let [mx, my, myaw] = scan.mount;
        let origin = [pose[0] + c * mx - s * my, pose[1] + s * mx + c * my];
        let yaw = pose[2] + myaw;
        let n = scan.ranges.len();
        // clearing: stored points the scan looked through
        let half_window = 0.5 * self.params.window;
        let mut i = 0;
        while i < self.occupied.len() {
            let slot = self.occupied[i] as usize;
            let cell = self.cells[slot];
            let d = [cell.point[0] - origin[0], cell.point[1] - origin[1]];
            let far = libm::fabs(cell.point[0] - pose[0]).max(libm::fabs(cell.point[1] - pose[1])) > half_window;
            let keep = if cell.velocity == [0.0; 2] { self.params.persistence } else { self.params.mover_persistence };
            let old = scan.time - cell.seen > keep;
            let mut seen_through = false;
            if !far && !old {
                let r = libm::hypot(d[0], d[1]);
                let bearing = wmr_core::math::wrap_angle(libm::atan2(d[1], d[0]) - yaw);
                let k = libm::round((bearing - scan.angle_min) / scan.angle_increment);
                if k >= 0.0 && (k as usize) < n && r > scan.range_min {
                    // every beam across the point's disc (at least the nearest and its two
                    // neighbours) must pass it: a point at a silhouette, where beams graze the
                    // surface a few millimetres beside it, stays
                    let k = k as usize;
                    let half = libm::asin((self.params.point_radius / r).min(1.0)) / libm::fabs(scan.angle_increment);
                    let w = (libm::ceil(half) as usize).clamp(1, MAX_CLEAR_BEAMS);
                    let lo = k.saturating_sub(w);
                    let hi = (k + w).min(n - 1);
                    seen_through = (lo..=hi).all(|j| match scan.reading(j) {
                        Reading::Hit(h) => h > r + self.params.clear_margin,
                        Reading::Free => r < scan.range_max,
                        Reading::TooNear | Reading::Unknown => false,
                    });
                }
            }
            if far || old || seen_through {
                self.cells[slot] = EMPTY;
                self.occupied.swap_remove(i);
            } else {
                i += 1;
            }
        }
        // the scan's hit points, and the moving things among them
        self.hits.clear();
        for j in 0..n {
            self.hits.push(match scan.reading(j) {
                Reading::Hit(r) => {
                    let (sa, ca) = libm::sincos(yaw + scan.angle(j));
                    Some([origin[0] + r * ca, origin[1] + r * sa])
                }
                _ => None,
            });
        }
        self.tracker.update(scan.time, origin, self.hits.iter().copied());
        // a moving cluster most of whose returns fall in cells that held a point before its
        // track began is a static thing whose visible part changed (a cylinder among others as
        // the robot turns slides its centroid): it stays static, so that it is kept out of view
        // the velocity each cluster's returns carry: its track's if it moves and has not settled
        let mut velocity_of = [[0.0f64; 2]; MAX_CLUSTERS];
        for (ci, c) in self.tracker.clusters().iter().enumerate() {
            let Some(track) = self.tracker.moving_track_of_cluster(ci) else { continue };
            let (mut old, mut all) = (0usize, 0usize);
            for j in c.beams.0 as usize..(c.beams.1 as usize).min(n) {
                if let Some(p) = self.hits[j] {
                    let key = self.key(p);
                    let cell = &self.cells[self.slot(key)];
                    all += 1;
                    old += usize::from(cell.key == key && cell.since < track.born);
                }
            }
            if 2 * old < all {
                velocity_of[ci] = track.velocity;
            }
        }
        // marking
        for j in 0..n {
            if let Some(p) = self.hits[j] {
                let velocity = self.tracker.cluster_of(j).map_or([0.0; 2], |ci| velocity_of[ci]);
                let key = self.key(p);
                let slot = self.slot(key);
                let cell = &mut self.cells[slot];
                if cell.key != key {
                    if cell.key == EMPTY.key {
                        self.occupied.push(slot as u32);
                    }
                    cell.key = key;
                    cell.since = scan.time;
                }
                cell.point = p;
                cell.seen = scan.time;
                cell.velocity = velocity;
            }
        }
        self.select([pose[0], pose[1]], scan.time);
    }

    /// The nearest point per sector within `reach + d_d` of `z` (the potential's points), and
    /// the safety layer's: every point within `guard` of `z` (the nearest `guard_points` of
    /// them) and the sector points beyond; a moving one with its velocity, placed so that at
    /// `t` (s) it is where it was seen.
    fn select(&mut self, z: Vec2, t: f64) {
        let sectors = self.params.sectors.max(1);
        self.near.clear();
        self.guarded.clear();
        self.within.clear();
        // (distance squared, point) per sector, in a fixed-capacity scratch of `near`
        let limit = self.params.reach + self.avoidance.d_d;
        let guard2 = self.params.guard * self.params.guard;
        let cap = self.params.guard_points;
        let mut best = [(f64::INFINITY, [0.0f64; 2], [0.0f64; 2]); 256];
        let best = &mut best[..sectors.min(256)];
        // the farthest of `within` once it is full: (its index, its distance squared)
        let mut farthest = (0, f64::INFINITY);
        for &slot in &self.occupied {
            let cell = self.cells[slot as usize];
            let p = cell.point;
            let d = [p[0] - z[0], p[1] - z[1]];
            let d2 = d[0] * d[0] + d[1] * d[1];
            if d2 > limit * limit {
                continue;
            }
            if d2 < guard2 && cap > 0 {
                if self.within.len() < cap {
                    self.within.push((d2, p, cell.velocity));
                    if self.within.len() == cap {
                        farthest = farthest_of(&self.within);
                    }
                } else if d2 < farthest.1 {
                    self.within[farthest.0] = (d2, p, cell.velocity);
                    farthest = farthest_of(&self.within);
                }
            }
            let a = libm::atan2(d[1], d[0]) + core::f64::consts::PI;
            let k = ((a / core::f64::consts::TAU * best.len() as f64) as usize).min(best.len() - 1);
            if d2 < best[k].0 {
                best[k] = (d2, p, cell.velocity);
            }
        }
        // a sector point is among the guarded ones when it is nearer than the farthest kept
        // (or within `guard` while not all of those were kept); one at the same distance may
        // be listed twice, which repeats a constraint and changes none
        let kept = if self.within.len() < cap { guard2 } else { farthest.1 };
        let point = |p: Vec2, v: Vec2| {
            // the obstacle's shape is at t = 0: back from where it was seen at t
            let centre = [p[0] - v[0] * t, p[1] - v[1] * t];
            let shape = Shape::Circle { center: centre, radius: self.params.point_radius };
            Obstacle { velocity: v, ..Obstacle::new(shape, self.avoidance) }
        };
        for &(d2, p, v) in best.iter() {
            if d2.is_finite() {
                self.near.push(point(p, v));
                if d2 >= kept {
                    self.guarded.push(point(p, v));
                }
            }
        }
        for &(_, p, v) in &self.within {
            self.guarded.push(point(p, v));
        }
    }
}

/// The index and distance squared of the farthest entry of `within`.
fn farthest_of(within: &[(f64, Vec2, Vec2)]) -> (usize, f64) {
    let mut far = (0, f64::NEG_INFINITY);
    for (i, w) in within.iter().enumerate() {
        if w.0 > far.1 {
            far = (i, w.0);
        }
    }
    far
}

impl LocalMap {
    /// The point's clearance `L - d_s` from `z` (m) for a point robot.
    #[inline]
    fn point_clearance(&self, p: Vec2, z: Vec2) -> f64 {
        libm::hypot(p[0] - z[0], p[1] - z[1]) - self.params.point_radius - self.avoidance.d_s
    }
}

/// The planners see every stored point (the controller's potential and safety layer only the
/// nearest per sector, [`LocalMap::nearby_points`]).
impl Clearance for LocalMap {
    fn clearance(&self, z: Vec2, _t: f64, range: f64) -> f64 {
        // the cells within `range` plus a point's radius and d_s of z
        let r = range + self.params.point_radius + self.avoidance.d_s;
        let (lo, hi) = (self.key([z[0] - r, z[1] - r]), self.key([z[0] + r, z[1] + r]));
        // a window that wraps around the grid would visit cells twice: look at every point then
        let span = (hi.0 as i64 - lo.0 as i64 + 1).max(hi.1 as i64 - lo.1 as i64 + 1);
        let mut best = range;
        if span >= self.n as i64 {
            for &slot in &self.occupied {
                best = best.min(self.point_clearance(self.cells[slot as usize].point, z));
            }
            return best;
        }
        // the window's cells in rings of growing Chebyshev distance from z's own cell, until no
        // farther ring can hold a point nearer than the best so far: the same minimum as the
        // whole window's (a point lies in the cell of its key, so one in ring k >= 1 is at least
        // (k - 1) cells from z; 1 nm spares the floors' rounding), at a fraction of the cells
        let (cx, cy) = self.key(z);
        let (cx, cy) = (cx as i64, cy as i64);
        let (x0, x1, y0, y1) = (lo.0 as i64, hi.0 as i64, lo.1 as i64, hi.1 as i64);
        let rings = (cx - x0).max(x1 - cx).max(cy - y0).max(y1 - cy);
        let off = self.params.point_radius + self.avoidance.d_s;
        let h = self.params.cell;
        let visit = |x: i64, y: i64, best: &mut f64| {
            if x >= x0 && x <= x1 && y >= y0 && y <= y1 {
                let key = (x as i32, y as i32);
                let c = &self.cells[self.slot(key)];
                if c.key == key {
                    // a point surely farther than the best so far needs no hypot (the square
                    // against the square, 1e-9 relative spares the roundings: the same minimum)
                    let (dx, dy) = (c.point[0] - z[0], c.point[1] - z[1]);
                    let lim = *best + off;
                    if lim > 0.0 && dx * dx + dy * dy > lim * lim * (1.0 + 1e-9) {
                        return;
                    }
                    *best = best.min(self.point_clearance(c.point, z));
                }
            }
        };
        for k in 0..=rings {
            if k >= 1 && (k - 1) as f64 * h - 1e-9 - off >= best {
                break;
            }
            if k == 0 {
                visit(cx, cy, &mut best);
                continue;
            }
            for x in cx - k..=cx + k {
                visit(x, cy - k, &mut best);
                visit(x, cy + k, &mut best);
            }
            for y in cy - k + 1..=cy + k - 1 {
                visit(cx - k, y, &mut best);
                visit(cx + k, y, &mut best);
            }
        }
        best
    }

    /// The exact distance from the placed footprint's edge to every stored point within reach
    /// (the cells of the square about P0 that holds the footprint grown by `range`, a point's
    /// radius and `d_s`; found first by the disc about P0 that holds the footprint, so that a
    /// pose far from every point costs one ring search).
    fn body_clearance(&self, body: &Body, t: f64, range: f64) -> f64 {
        let Some(poly) = body.rotated else { return self.clearance(body.z, t, range) };
        let z = body.z;
        // the disc of radius `reach` holds the footprint: nothing within `range` of it, or
        // nothing within range of the footprint either
        if self.clearance(z, t, range + body.reach) >= range + body.reach {
            return range;
        }
        let off = self.params.point_radius + self.avoidance.d_s;
        let r = range + body.reach + off;
        let (lo, hi) = (self.key([z[0] - r, z[1] - r]), self.key([z[0] + r, z[1] + r]));
        let shape = Shape::Polygon(poly);
        let mut best = range;
        let span = (hi.0 as i64 - lo.0 as i64 + 1).max(hi.1 as i64 - lo.1 as i64 + 1);
        if span >= self.n as i64 {
            for &slot in &self.occupied {
                let p = self.cells[slot as usize].point;
                best = best.min(shape.distance([p[0] - z[0], p[1] - z[1]]) - off);
            }
            return best;
        }
        for y in lo.1..=hi.1 {
            for x in lo.0..=hi.0 {
                let c = &self.cells[self.slot((x, y))];
                if c.key == (x, y) {
                    let (dx, dy) = (c.point[0] - z[0], c.point[1] - z[1]);
                    // beyond the disc that holds the footprint grown by the best so far
                    let lim = best + off + body.reach;
                    if dx * dx + dy * dy > lim * lim {
                        continue;
                    }
                    best = best.min(shape.distance([dx, dy]) - off);
                }
            }
        }
        best
    }

    /// A distance transform of the stored points over the grid: each cell keeps the nearest
    /// point found among its own and its neighbours' (the 8-neighbour "dead reckoning"
    /// transform: a forward and a backward pass), in time linear in the cells. Every point first
    /// seeds the cells within the planner's clearance of it, so that where cells are blocked and
    /// costs rise the clearance is exact; farther (where one nearest point per cell does not
    /// always travel) it is within a few per cent, and never below the truth (a candidate is
    /// always a real point).
    fn clearance_grid(
        &self,
        origin: Vec2,
        h: f64,
        nx: usize,
        ny: usize,
        _t: f64,
        s: &PlanSettings,
        clear: &mut [f32],
        blocked: &mut [bool],
        scratch: &mut [u32],
    ) {
        let n = nx * ny;
        // the nearest point found so far per cell, as an index into `occupied`
        // (cells are addressed by column and row here: no integer division per distance)
        let centre = |ix: usize, iy: usize| [origin[0] + (ix as f64 + 0.5) * h, origin[1] + (iy as f64 + 0.5) * h];
        let cand = &mut scratch[..n];
        cand.fill(u32::MAX);
        let reach = s.range + self.params.point_radius + self.avoidance.d_s + s.inflate;
        let dist2 = |ix: usize, iy: usize, i: u32| {
            let p = self.cells[self.occupied[i as usize] as usize].point;
            let c = centre(ix, iy);
            (p[0] - c[0]) * (p[0] - c[0]) + (p[1] - c[1]) * (p[1] - c[1])
        };
        // seed: each point into every cell within `stamp` of it (clamped to the box), where the
        // costs and the blocking are decided; the passes below carry them farther
        let stamp = s.clearance + s.inflate + self.params.point_radius + self.avoidance.d_s + h;
        let reach = reach.max(stamp);
        let rs = libm::ceil(stamp / h) as i64;
        for (i, &slot) in self.occupied.iter().enumerate() {
            let p = self.cells[slot as usize].point;
            let fx = (p[0] - origin[0]) / h;
            let fy = (p[1] - origin[1]) / h;
            let rx = reach / h;
            if fx < -rx || fy < -rx || fx > nx as f64 + rx || fy > ny as f64 + rx {
                continue;
            }
            let (cx, cy) = (libm::floor(fx) as i64, libm::floor(fy) as i64);
            let (x0, x1) = ((cx - rs).max(0), (cx + rs).min(nx as i64 - 1));
            let (y0, y1) = ((cy - rs).max(0), (cy + rs).min(ny as i64 - 1));
            for ky in y0..=y1 {
                for kx in x0..=x1 {
                    let (kx, ky) = (kx as usize, ky as usize);
                    let k = ky * nx + kx;
                    if cand[k] == u32::MAX || dist2(kx, ky, i as u32) < dist2(kx, ky, cand[k]) {
                        cand[k] = i as u32;
                    }
                }
            }
            // a point outside the box still seeds the border cell nearest it
            if x0 > x1 || y0 > y1 {
                let (kx, ky) = (cx.clamp(0, nx as i64 - 1) as usize, cy.clamp(0, ny as i64 - 1) as usize);
                let k = ky * nx + kx;
                if cand[k] == u32::MAX || dist2(kx, ky, i as u32) < dist2(kx, ky, cand[k]) {
                    cand[k] = i as u32;
                }
            }
        }
        let relax = |cand: &mut [u32], ix: usize, iy: usize, j: usize| {
            let k = iy * nx + ix;
            let c = cand[j];
            if c != u32::MAX && (cand[k] == u32::MAX || dist2(ix, iy, c) < dist2(ix, iy, cand[k])) {
                cand[k] = c;
            }
        };
        for iy in 0..ny {
            for ix in 0..nx {
                let k = iy * nx + ix;
                if ix > 0 {
                    relax(cand, ix, iy, k - 1);
                }
                if iy > 0 {
                    relax(cand, ix, iy, k - nx);
                    if ix > 0 {
                        relax(cand, ix, iy, k - nx - 1);
                    }
                    if ix + 1 < nx {
                        relax(cand, ix, iy, k - nx + 1);
                    }
                }
            }
        }
        for iy in (0..ny).rev() {
            for ix in (0..nx).rev() {
                let k = iy * nx + ix;
                if ix + 1 < nx {
                    relax(cand, ix, iy, k + 1);
                }
                if iy + 1 < ny {
                    relax(cand, ix, iy, k + nx);
                    if ix + 1 < nx {
                        relax(cand, ix, iy, k + nx + 1);
                    }
                    if ix > 0 {
                        relax(cand, ix, iy, k + nx - 1);
                    }
                }
            }
        }
        for k in 0..n {
            let mut c = s.range;
            if cand[k] != u32::MAX {
                c = c.min(libm::sqrt(dist2(k % nx, k / nx, cand[k])) - self.params.point_radius - self.avoidance.d_s);
            }
            if s.inflate > 0.0 {
                c -= s.inflate;
            }
            clear[k] = c as f32;
            blocked[k] = c < s.hard_clearance;
        }
    }
}

impl PotentialField for LocalMap {
    #[inline]
    fn potential(&self, z: Vec2, w: Vec2, t: f64) -> PotentialEval {
        self.near.as_slice().potential(z, w, t)
    }

    fn nearby(&self, z: Vec2, t: f64, range: f64, out: &mut [Near; MAX_NEARBY]) -> usize {
        self.guarded.as_slice().nearby(z, t, range, out)
    }

    #[inline]
    fn potential_body(&self, body: &Body, w: Vec2, t: f64) -> PotentialEval {
        self.near.as_slice().potential_body(body, w, t)
    }

    fn nearby_body(&self, body: &Body, t: f64, range: f64, out: &mut [Near; MAX_NEARBY]) -> usize {
        self.guarded.as_slice().nearby_body(body, t, range, out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A scan from `origin` (m, heading 0, the sensor at P0) against discs `(c, r)`: exact
    /// ranges, +inf where nothing is within `range_max`.
    fn cast(origin: Vec2, discs: &[(Vec2, f64)], beams: usize, out: &mut Vec<f32>) {
        out.clear();
        for i in 0..beams {
            let a = -2.356 + 4.712 * i as f64 / (beams - 1) as f64;
            let d = [libm::cos(a), libm::sin(a)];
            let mut best = f64::INFINITY;
            for &(c, r) in discs {
                let f = [origin[0] - c[0], origin[1] - c[1]];
                let b = f[0] * d[0] + f[1] * d[1];
                let q = f[0] * f[0] + f[1] * f[1] - r * r;
                let disc = b * b - q;
                if disc >= 0.0 {
                    let t = -b - libm::sqrt(disc);
                    if t > 0.0 && t < best {
                        best = t;
                    }
                }
            }
            out.push(if best <= 30.0 { best as f32 } else { f32::INFINITY });
        }
    }

    fn scan(ranges: &[f32], time: f64) -> Scan<'_> {
        Scan {
            time,
            angle_min: -2.356,
            angle_increment: 4.712 / (ranges.len() - 1) as f64,
            range_min: 0.1,
            range_max: 30.0,
            mount: [0.0; 3],
            ranges,
        }
    }

    #[test]
    fn marks_hits_clears_what_moved_and_forgets_old_points() {
        let mut map = LocalMap::new(LocalMapParams::default(), Avoidance { d_s: 0.05, d_d: 0.4 });
        let mut r = Vec::new();
        // a post 1 m ahead and one 2 m to the left
        let posts = [([1.0, 0.0], 0.1), ([0.0, 2.0], 0.1)];
        cast([0.0, 0.0], &posts, 720, &mut r);
        map.integrate(&scan(&r, 0.0), [0.0, 0.0, 0.0]);
        assert!(map.points() > 5, "{}", map.points());
        // every stored point lies on a post's surface
        for (p, _) in map.stored() {
            let on = posts.iter().any(|(c, rad)| (libm::hypot(p[0] - c[0], p[1] - c[1]) - rad).abs() < 1e-6);
            assert!(on, "{p:?}");
        }
        // the nearest point is handed to the controller: clearance from (0.5, 0) is 0.4 - d_s - r_p
        let c = map.clearance([0.5, 0.0], 0.0, 2.0);
        assert!((c - (0.4 - 0.05 - 0.02)).abs() < 2e-3, "{c}");
        assert!(!map.nearby_points().is_empty());
        // the first post moves away: the next scan sees through where it was and clears it
        cast([0.0, 0.0], &posts[1..], 720, &mut r);
        map.integrate(&scan(&r, 0.1), [0.0, 0.0, 0.0]);
        assert!(map.stored().all(|(p, _)| libm::hypot(p[0], p[1] - 2.0) < 0.2), "the moved post's points are gone");
        // the robot turns its back (nothing seen): the other post is kept until persistence runs out
        let empty = vec![f32::NAN; 720];
        map.integrate(&scan(&empty, 1.0), [0.0, 0.0, 0.0]);
        assert!(map.points() > 0);
        map.integrate(&scan(&empty, 600.0), [0.0, 0.0, 0.0]);
        assert!(map.points() > 0, "kept for the 600 s of persistence");
        map.integrate(&scan(&empty, 600.2), [0.0, 0.0, 0.0]);
        assert_eq!(map.points(), 0);
    }

    /// A post seen once through 1 cm of noise, then from elsewhere: the beams that graze its
    /// silhouette pass a few millimetres beside the points stored on its edge (some just outside
    /// the surface) and hit far beyond. Those points are the post's, and stay: a point is
    /// cleared only when every beam across its disc passes it.
    #[test]
    fn beams_grazing_a_silhouette_do_not_clear_the_points_on_it() {
        let post = [([1.0, 0.0], 0.075), ([6.0, 0.0], 1.0)];
        let mut r = Vec::new();
        let on_post = |p: Vec2| (libm::hypot(p[0] - 1.0, p[1]) - 0.075).abs() < 0.0101;
        let mut cleared = 0;
        for k in 0..40 {
            // from (0, 0), then from a pose up to 0.6 m to the side and 0.5 m nearer
            let mut map = LocalMap::new(LocalMapParams::default(), Avoidance { d_s: 0.02, d_d: 0.3 });
            cast([0.0, 0.0], &post, 720, &mut r);
            // the lidar's noise, up to 1 cm either way (a point may lie just outside the surface)
            for (i, x) in r.iter_mut().enumerate() {
                *x += 0.01 * ((i * 7919 % 13) as f32 / 6.0 - 1.0);
            }
            map.integrate(&scan(&r, 0.0), [0.0, 0.0, 0.0]);
            let first: Vec<(i32, i32)> = map.stored().filter(|&(p, _)| on_post(p)).map(|(p, _)| map.key(p)).collect();
            assert!(first.len() >= 3, "{first:?}");
            let at = [0.5 * (k % 5) as f64 / 4.0, 0.6 * (k / 5) as f64 / 7.0 - 0.3];
            cast(at, &post, 720, &mut r);
            map.integrate(&scan(&r, 0.05), [at[0], at[1], 0.0]);
            let kept: Vec<(i32, i32)> = map.stored().filter(|&(p, _)| on_post(p)).map(|(p, _)| map.key(p)).collect();
            cleared += first.iter().filter(|key| !kept.contains(key)).count();
        }
        assert_eq!(cleared, 0, "cells on the post's surface emptied");
    }

    /// The brute force of the safety layer's nearest obstacle: the least `L - d_s` from the
    /// footprint placed at `body` over every stored point's disc.
    fn nearest_stored(map: &LocalMap, body: &Body) -> f64 {
        let shape = |p: Vec2| Shape::Circle { center: p, radius: map.params.point_radius };
        map.stored()
            .map(|(p, _)| body.distance_to(&shape(p), [0.0; 2]).l - map.avoidance.d_s)
            .fold(f64::INFINITY, f64::min)
    }

    /// A box beside a post: the sectors hand the potential one point of the post each, 6 cm
    /// apart at 0.3 m, and the box's corner comes nearer the post between them than to either
    /// (here the sectors' nearest keeps 1.9 cm more than the truth, which is at `d_s`): the
    /// safety layer sees every point near the robot, so it sees the nearest one.
    #[test]
    fn the_safety_layer_sees_the_point_nearest_the_corner_not_only_the_sectors() {
        use wmr_core::footprint::Footprint;
        use wmr_core::geometry::Polygon;
        let fp = Footprint::polygon(Polygon::rectangle([0.0, 0.0], [0.42, 0.33], 0.0).unwrap());
        let mut map = LocalMap::new(LocalMapParams::default(), Avoidance { d_s: 0.02, d_d: 0.3 });
        let mut r = Vec::new();
        // a post above the front left corner (0.21, 0.165), a point's radius and d_s from it
        let posts = [([0.2, 0.28], 0.075)];
        cast([0.0, 0.0], &posts, 720, &mut r);
        map.integrate(&scan(&r, 0.0), [0.0, 0.0, 0.0]);
        let body = fp.place([0.0, 0.0], (0.0, 1.0));
        let mut near = [Near::default(); MAX_NEARBY];
        let n = map.nearby_body(&body, 0.0, 1.0, &mut near);
        assert!(n > 0);
        let truth = nearest_stored(&map, &body);
        assert_eq!((near[0].l - near[0].d_s).to_bits(), truth.to_bits());
        // the potential's sector points alone would miss it
        let sectors = map.nearby_points().nearby_body(&body, 0.0, 1.0, &mut near);
        assert!(sectors > 0 && near[0].l - near[0].d_s > truth + 1e-3, "{} vs {truth}", near[0].l - near[0].d_s);
    }

    proptest::proptest! {
        /// The ring search of [`Clearance::clearance`] gives the same bits as the minimum over
        /// every stored point (capped at `range`), wherever `z` is, on a cell's edge or not.
        #[test]
        fn clearance_is_the_nearest_point_bit_for_bit(
            seed in proptest::collection::vec((0.3f64..4.0, -2.0f64..2.0, 0.03f64..0.3), 1..12),
            zx in -1.0f64..4.5, zy in -2.5f64..2.5, on_edge in proptest::bool::ANY, range in 0.05f64..2.5,
        ) {
            let mut map = LocalMap::new(LocalMapParams::default(), Avoidance { d_s: 0.05, d_d: 0.4 });
            let mut r = Vec::new();
            let posts: Vec<(Vec2, f64)> = seed.iter().map(|&(x, y, rad)| ([x, y], rad)).collect();
            cast([0.0, 0.0], &posts, 720, &mut r);
            map.integrate(&scan(&r, 0.0), [0.0, 0.0, 0.0]);
            let h = map.params.cell;
            let z = if on_edge { [libm::round(zx / h) * h, libm::round(zy / h) * h] } else { [zx, zy] };
            let brute = map.stored().map(|(p, _)| map.point_clearance(p, z)).fold(range, f64::min);
            let rings = map.clearance(z, 0.0, range);
            proptest::prop_assert_eq!(rings.to_bits(), brute.to_bits(), "{} vs {}", rings, brute);
        }

        /// Wherever the box stands and whatever it faces, when a point is nearer its edge than
        /// `guard` less its outer radius (so within `guard` of P0), the safety layer's nearest
        /// is the nearest stored point, bit for bit.
        #[test]
        fn the_safety_layer_sees_the_nearest_stored_point(
            seed in proptest::collection::vec((0.2f64..1.2, -1.0f64..1.0, 0.03f64..0.2), 1..8),
            heading in -3.2f64..3.2,
        ) {
            use wmr_core::footprint::Footprint;
            use wmr_core::geometry::Polygon;
            let fp = Footprint::polygon(Polygon::rectangle([0.0, 0.0], [0.42, 0.33], 0.0).unwrap());
            let mut map = LocalMap::new(LocalMapParams::default(), Avoidance { d_s: 0.02, d_d: 0.3 });
            let mut r = Vec::new();
            let posts: Vec<(Vec2, f64)> = seed.iter().map(|&(x, y, rad)| ([x, y], rad)).collect();
            cast([0.0, 0.0], &posts, 720, &mut r);
            map.integrate(&scan(&r, 0.0), [0.0, 0.0, 0.0]);
            proptest::prop_assume!(map.stored().filter(|(p, _)| libm::hypot(p[0], p[1]) < map.params.guard).count() <= map.params.guard_points);
            let body = fp.place([0.0, 0.0], libm::sincos(heading));
            let truth = nearest_stored(&map, &body);
            proptest::prop_assume!(truth + map.avoidance.d_s + map.params.point_radius < map.params.guard - fp.outer_radius());
            let mut near = [Near::default(); MAX_NEARBY];
            let n = map.nearby_body(&body, 0.0, 1.0, &mut near);
            proptest::prop_assert!(n > 0);
            proptest::prop_assert_eq!((near[0].l - near[0].d_s).to_bits(), truth.to_bits());
        }
    }

    #[test]
    fn the_planner_grid_is_the_distance_to_the_nearest_point() {
        let mut map = LocalMap::new(LocalMapParams::default(), Avoidance { d_s: 0.05, d_d: 0.4 });
        let mut r = Vec::new();
        let posts: Vec<(Vec2, f64)> =
            (0..8).map(|i| ([1.0 + 0.3 * i as f64, 0.5 * (i % 3) as f64 - 0.5], 0.08)).collect();
        cast([0.0, 0.0], &posts, 720, &mut r);
        map.integrate(&scan(&r, 0.0), [0.0, 0.0, 0.0]);
        let s = PlanSettings {
            resolution: 0.1,
            window_margin: 1.0,
            clearance: 0.4,
            hard_clearance: 0.05,
            range: 1.5,
            inflate: 0.0,
            optimistic: false,
            footprint: wmr_core::footprint::Footprint::Point,
            body_margin: 0.0,
        };
        let (nx, ny) = (40, 30);
        let (mut clear, mut blocked, mut scratch) = (vec![0.0f32; nx * ny], vec![false; nx * ny], vec![0u32; nx * ny]);
        map.clearance_grid([-0.5, -1.5], 0.1, nx, ny, 0.0, &s, &mut clear, &mut blocked, &mut scratch);
        let mut worst: f64 = 0.0;
        for k in 0..nx * ny {
            let z = [-0.5 + ((k % nx) as f64 + 0.5) * 0.1, -1.5 + ((k / nx) as f64 + 0.5) * 0.1];
            let exact = map.clearance(z, 0.0, 1.5);
            // never nearer than the truth (a candidate is a real point), within 2 % beyond it
            assert!(
                clear[k] as f64 >= exact - 1e-6 && (clear[k] as f64 - exact) <= 0.02 * (exact + 0.1),
                "cell {k} at {z:?}: {} vs {exact}",
                clear[k]
            );
            worst = worst.max(clear[k] as f64 - exact);
            assert_eq!(blocked[k], (clear[k] as f64) < 0.05);
        }
        // near the points, where blocking is decided, it is exact
        for (k, c) in clear.iter().enumerate() {
            let z = [-0.5 + ((k % nx) as f64 + 0.5) * 0.1, -1.5 + ((k / nx) as f64 + 0.5) * 0.1];
            let exact = map.clearance(z, 0.0, 1.5);
            if exact < s.clearance {
                assert!((*c as f64 - exact).abs() < 1e-6, "cell {k}: {c} vs {exact}");
            }
        }
        assert!(worst < 0.03, "{worst}");
    }
}
