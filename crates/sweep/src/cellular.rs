//! Narrow worlds from a cellular automaton (`[random_obstacles] kind = "cellular"`), in the
//! manner of the BARN navigation benchmark (Perille et al. 2020).
//!
//! The world is a lattice of [`CELL`] squares in the frame of the robot's start `S`: the way
//! goes along `+y`. Row 0 is the wall behind the start; the start is row `behind`; the field is
//! the `depth` rows from `start_gap` cells ahead of the start, `width` columns wide, centred on
//! `S.x`; the goal `G` is `goal_gap` cells beyond the field's last row, straight ahead of the
//! start; columns 0 and `width + 1` are walls on both sides, from row 0 to
//! [`WALL_BEYOND_GOAL`] rows beyond the goal. An occupied cell is a cylinder of radius
//! [`RADIUS`] at its centre (two occupied neighbours touch, so a wall is closed).
//!
//! Each world draws every field cell occupied with probability `fill`, then smooths the field
//! `smoothing` times by the 4-5 rule (see [`smooth`]), then keeps the world if a way through
//! exists for the robot's footprint (see [`World`]): else it draws the cells again from the same
//! stream, up to `max_tries` times.

use std::cmp::Reverse;
use std::collections::{BinaryHeap, VecDeque};

use rand::RngExt;
use rand_chacha::ChaCha8Rng;
use wmr_scenario::scenario::ObstacleCfg;

use crate::spec::{cells, Cellular, CELL};

/// The radius of a cell's cylinder, m: half a cell, so that occupied neighbours touch.
pub const RADIUS: f64 = 0.5 * CELL;

/// Path-grid nodes per cell side: the way through is searched on a grid of `CELL / 6` =
/// 2.5 cm, on which every cylinder's centre is a node (so the exact distance transform of the
/// centres gives exact clearances at every node).
pub const PATH_DIV: usize = 6;

/// The path grid's step, m.
pub const PATH_STEP: f64 = CELL / PATH_DIV as f64;

/// The side walls go on this many cells beyond the goal.
pub const WALL_BEYOND_GOAL: usize = 3;

/// The speed of the benchmark's reference time, m/s: `t_opt = path_length / T_OPT_SPEED`
/// (the BARN challenge's 2 m/s, the Jackal's top speed).
pub const T_OPT_SPEED: f64 = 2.0;

/// An empty cell becomes occupied when at least this many of its 8 neighbours are.
pub const BIRTH: usize = 5;

/// An occupied cell stays occupied when at least this many of its 8 neighbours are.
pub const SURVIVAL: usize = 4;

/// Where everything is: the lattice's size and the rows and columns of its parts.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Layout {
    /// Field columns (`width` in cells); the lattice has `nx + 2` columns with the walls.
    pub nx: usize,
    /// Field rows (`depth` in cells).
    pub ny: usize,
    /// The start's row (row 0 is the wall behind it).
    pub start_row: usize,
    /// The field's first row.
    pub field_row: usize,
    /// The goal's row.
    pub goal_row: usize,
    /// Lattice rows (the last is the side walls' last).
    pub rows: usize,
    /// Lattice columns, `nx + 2`.
    pub cols: usize,
    /// The robot's start, m.
    pub start: [f64; 2],
    /// The centre of cell (column 0, row 0), m.
    pub origin: [f64; 2],
}

impl Layout {
    /// The layout of `cfg` for a start at `start` (m).
    pub fn new(cfg: &Cellular, start: [f64; 2]) -> Self {
        let nx = cells(cfg.width, 3);
        let ny = cells(cfg.depth, 1);
        let start_row = cells(cfg.behind, 1);
        let field_row = start_row + cells(cfg.start_gap, 1);
        let goal_row = field_row + ny - 1 + cells(cfg.goal_gap, 1);
        let rows = goal_row + WALL_BEYOND_GOAL + 1;
        let cols = nx + 2;
        // column (nx + 1) / 2 is straight ahead of the start (between two columns when nx is even)
        let origin = [start[0] - 0.5 * (nx + 1) as f64 * CELL, start[1] - start_row as f64 * CELL];
        Layout { nx, ny, start_row, field_row, goal_row, rows, cols, start, origin }
    }

    /// The centre of cell `(c, r)`, m.
    pub fn centre(&self, c: usize, r: usize) -> [f64; 2] {
        [self.origin[0] + c as f64 * CELL, self.origin[1] + r as f64 * CELL]
    }

    /// The goal, m: straight ahead of the start, on the goal's row.
    pub fn goal(&self) -> [f64; 2] {
        [self.start[0], self.origin[1] + self.goal_row as f64 * CELL]
    }

    /// True for a cell of the field (the automaton's cells).
    pub fn in_field(&self, c: usize, r: usize) -> bool {
        (1..=self.nx).contains(&c) && (self.field_row..self.field_row + self.ny).contains(&r)
    }

    /// True for a cell of the walls: both side columns, and row 0 behind the start.
    pub fn is_wall(&self, c: usize, r: usize) -> bool {
        c == 0 || c == self.cols - 1 || r == 0
    }

    /// Path-grid nodes across and along (`(cols - 1) * PATH_DIV + 1` by `(rows - 1) * PATH_DIV + 1`):
    /// from the left wall's centres to the right wall's, from the back wall's to the last row's.
    fn nodes(&self) -> (usize, usize) {
        ((self.cols - 1) * PATH_DIV + 1, (self.rows - 1) * PATH_DIV + 1)
    }

    /// The path-grid node of the start and of the goal (both are nodes: `S.x` is a whole or a half
    /// number of cells from the left wall, and half a cell is 3 nodes).
    fn start_goal_nodes(&self) -> ((usize, usize), (usize, usize)) {
        let a = (self.nx + 1) * PATH_DIV / 2;
        ((a, self.start_row * PATH_DIV), (a, self.goal_row * PATH_DIV))
    }
}

/// A kept world: the occupied cells, the knobs it was drawn with, and its way through.
///
/// The way through is searched on the path grid (step [`PATH_STEP`]) with exact clearances:
/// a node's clearance is its distance to the nearest cylinder's surface. A node is free for the
/// footprint when its clearance is at least `w / 2 + eps`, `w` the footprint's narrowest width
/// and `eps` the most that the clearance can dip between two free neighbours (under 1 mm), so
/// that the straight segments between free neighbours keep a clearance of at least `w / 2`
/// everywhere: the world is kept when the start and the goal are connected through free nodes
/// (8 neighbours).
///
/// - [`narrowest_gap`](Self::narrowest_gap) is the width of the narrowest passage on the
///   *widest* way through: twice the largest, over all ways through free nodes, of the
///   smallest clearance along the way (the bottleneck), computed exactly on the segments of the
///   way found; clearances here count the field's cylinders and the side walls, not the wall
///   behind the start (which the robot never passes through). It is at least `w` in every kept
///   world. On the grid it is a lower bound of the passage's true width within about 1 cm:
///   0.380 m for the passage between two cylinders 3 and 2 cells apart, whose surfaces are
///   `sqrt(13) 0.15 - 0.15 = 0.391` m apart (cells of 0.15 m make the widths few: 0.391,
///   0.45, 0.468, 0.486, ... m for the narrowest passages a 0.33 m robot fits through).
/// - [`path_length`](Self::path_length) is the length of the *shortest* way through free
///   nodes, pulled taut (a vertex is dropped while the straight segment that skips it keeps a
///   clearance of at least `w / 2`, checked exactly against every cylinder).
#[derive(Clone, Debug, PartialEq)]
pub struct World {
    /// Where everything is.
    pub layout: Layout,
    /// Occupied cells, row-major (`r * cols + c`).
    pub occupied: Vec<bool>,
    /// The fill fraction drawn for the episode.
    pub fill: f64,
    /// The number of smoothing iterations drawn for the episode.
    pub smoothing: u64,
    /// How many worlds were drawn until this one was kept (1: the first).
    pub tries: u32,
    /// The narrowest passage of the widest way through, m (see above).
    pub narrowest_gap: f64,
    /// The length of the shortest way through, pulled taut, m.
    pub path_length: f64,
    /// The shortest way through, from the start to the goal, m.
    pub shortest: Vec<[f64; 2]>,
    /// The widest way through (path-grid nodes), from the start to the goal, m.
    pub widest: Vec<[f64; 2]>,
}

impl World {
    /// The benchmark's reference time, s: the shortest way through at [`T_OPT_SPEED`].
    pub fn t_opt(&self) -> f64 {
        self.path_length / T_OPT_SPEED
    }

    /// True if cell `(c, r)` is occupied.
    pub fn is_occupied(&self, c: usize, r: usize) -> bool {
        self.occupied[r * self.layout.cols + c]
    }

    /// The share of the field's cells that are occupied.
    pub fn occupied_share(&self) -> f64 {
        let l = &self.layout;
        let n = (l.field_row..l.field_row + l.ny).flat_map(|r| (1..=l.nx).map(move |c| (c, r)));
        n.filter(|&(c, r)| self.is_occupied(c, r)).count() as f64 / (l.nx * l.ny) as f64
    }

    /// The world's obstacles: a circle of radius [`RADIUS`] per occupied cell, row by row from
    /// the wall behind the start, named `wall N` (the walls) and `cell N` (the field). A cell
    /// whose 8 neighbours are all occupied is left out: the ring of its neighbours hides it from
    /// every point outside, so distances, contacts and scans are the same without it.
    pub fn obstacles(&self) -> Vec<ObstacleCfg> {
        let l = &self.layout;
        let occ = |c: isize, r: isize| {
            c >= 0
                && r >= 0
                && (c as usize) < l.cols
                && (r as usize) < l.rows
                && self.is_occupied(c as usize, r as usize)
        };
        let (mut walls, mut field) = (0, 0);
        let mut out = Vec::new();
        for r in 0..l.rows {
            for c in 0..l.cols {
                if !self.is_occupied(c, r) {
                    continue;
                }
                let (ci, ri) = (c as isize, r as isize);
                let hidden = (-1..=1).all(|dr| (-1..=1).all(|dc| occ(ci + dc, ri + dr)));
                if hidden {
                    continue;
                }
                let name = if l.is_wall(c, r) {
                    walls += 1;
                    format!("wall {walls}")
                } else {
                    field += 1;
                    format!("cell {field}")
                };
                out.push(ObstacleCfg::Circle {
                    name: Some(name),
                    center: l.centre(c, r),
                    radius: RADIUS,
                    velocity: None,
                    turn_back_every: None,
                    safe_distance: None,
                    detection_distance: None,
                });
            }
        }
        out
    }
}

/// One draw of the lattice: the walls, and each field cell occupied with probability `fill`
/// (one uniform draw per field cell, row by row from the start, left to right).
fn draw(l: &Layout, fill: f64, r: &mut ChaCha8Rng, occ: &mut [bool]) {
    for row in 0..l.rows {
        for c in 0..l.cols {
            occ[row * l.cols + c] = if l.is_wall(c, row) {
                true
            } else if l.in_field(c, row) {
                r.random::<f64>() < fill
            } else {
                false
            };
        }
    }
}

/// One step of the automaton on the field's cells, by the 4-5 rule of cave generators: an
/// occupied cell stays occupied when at least [`SURVIVAL`] (4) of its 8 neighbours are occupied,
/// an empty cell becomes occupied when at least [`BIRTH`] (5) are; equivalently, a cell is
/// occupied after the step when at least 5 of the 9 cells of its 3 x 3 block (itself
/// included) were. The automaton sees the lattice as it is: the side walls occupied, the rows
/// before and after the field empty; cells outside the field do not change.
pub fn smooth(l: &Layout, occ: &mut Vec<bool>, scratch: &mut Vec<bool>) {
    scratch.clone_from(occ);
    for r in l.field_row..l.field_row + l.ny {
        for c in 1..=l.nx {
            let mut n = 0;
            for rr in r - 1..=r + 1 {
                for cc in c - 1..=c + 1 {
                    if (rr, cc) != (r, c) && rr < l.rows && scratch[rr * l.cols + cc] {
                        n += 1;
                    }
                }
            }
            let was = scratch[r * l.cols + c];
            occ[r * l.cols + c] = if was { n >= SURVIVAL } else { n >= BIRTH };
        }
    }
}

/// The lower envelope of parabolas (Felzenszwalb and Huttenlocher 2012): `out[q] = min_p (q -
/// p)^2 + f[p]` over the finite `f[p]` (infinite when there is none). Exact for whole numbers.
fn envelope(f: &[f64], out: &mut [f64], v: &mut Vec<usize>, z: &mut Vec<f64>) {
    v.clear();
    z.clear();
    let key = |p: usize| f[p] + (p * p) as f64;
    for (q, fq) in f.iter().enumerate() {
        if !fq.is_finite() {
            continue;
        }
        let mut s = f64::NEG_INFINITY;
        while let Some(&p) = v.last() {
            s = (key(q) - key(p)) / (2.0 * (q - p) as f64);
            if s <= z[z.len() - 1] {
                v.pop();
                z.pop();
                s = f64::NEG_INFINITY;
            } else {
                break;
            }
        }
        v.push(q);
        z.push(s);
    }
    if v.is_empty() {
        out.fill(f64::INFINITY);
        return;
    }
    let mut k = 0;
    for (q, o) in out.iter_mut().enumerate() {
        while k + 1 < v.len() && z[k + 1] < q as f64 {
            k += 1;
        }
        let d = q as f64 - v[k] as f64;
        *o = d * d + f[v[k]];
    }
}

/// Buffers of the path search, reused over the tries of an episode.
#[derive(Default)]
struct Search {
    /// The squared distance of every node to the nearest cylinder centre but the wall behind
    /// the start, in steps squared (a whole number).
    d2: Vec<f64>,
    col: Vec<f64>,
    row: Vec<f64>,
    out: Vec<f64>,
    v: Vec<usize>,
    z: Vec<f64>,
    seen: Vec<bool>,
    queue: VecDeque<usize>,
}

impl Search {
    /// A node's clearance to the cylinders but the wall behind the start, m.
    fn gap(&self, n: usize) -> f64 {
        self.d2[n].sqrt() * PATH_STEP - RADIUS
    }
}

/// Which nodes are free at a clearance `t` (m): their clearance to every cylinder is at least
/// `t`. The wall behind the start does not change between draws: its part is a table.
struct Free {
    /// `((t + RADIUS) / PATH_STEP)^2`: the least squared distance (steps squared) to the other
    /// cylinders' centres.
    k: f64,
    /// Per node: the wall behind the start leaves clearance `t` there (its nearest cylinder is
    /// the one of the nearest cell column), and the node is not on the grid's last row. (The grid's other borders are the walls' centres: no
    /// free node is on a border.)
    back: Vec<bool>,
}

impl Free {
    fn new(t: f64, na: usize, nb: usize) -> Self {
        let back = (0..na * nb)
            .map(|n| {
                let (a, b) = (n % na, n / na);
                let m = a % PATH_DIV;
                let (dx, dy) = (m.min(PATH_DIV - m) as f64 * PATH_STEP, b as f64 * PATH_STEP);
                // the top row is the way's end: no way goes beyond it
                b + 1 < nb && (dx * dx + dy * dy).sqrt() - RADIUS >= t
            })
            .collect();
        let k = (t + RADIUS) / PATH_STEP;
        Free { k: k * k, back }
    }

    #[inline]
    fn ok(&self, s: &Search, n: usize) -> bool {
        self.back[n] && s.d2[n] >= self.k
    }
}

/// The 8 neighbours of a node and the length of the step to each, in steps.
const STEPS: [(isize, isize, f64); 8] = [
    (1, 0, 1.0),
    (-1, 0, 1.0),
    (0, 1, 1.0),
    (0, -1, 1.0),
    (1, 1, std::f64::consts::SQRT_2),
    (-1, 1, std::f64::consts::SQRT_2),
    (1, -1, std::f64::consts::SQRT_2),
    (-1, -1, std::f64::consts::SQRT_2),
];

/// The distance from `p` to the segment `a`-`b`, m.
fn point_segment(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let len2 = dx * dx + dy * dy;
    let t = if len2 > 0.0 { (((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / len2).clamp(0.0, 1.0) } else { 0.0 };
    let (ex, ey) = (p[0] - a[0] - t * dx, p[1] - a[1] - t * dy);
    (ex * ex + ey * ey).sqrt()
}

/// The whole search for one drawn lattice.
struct Paths<'a> {
    l: &'a Layout,
    occ: &'a [bool],
    na: usize,
    nb: usize,
}

impl Paths<'_> {
    fn pos(&self, n: usize) -> [f64; 2] {
        let (a, b) = (n % self.na, n / self.na);
        [self.l.origin[0] + a as f64 * PATH_STEP, self.l.origin[1] + b as f64 * PATH_STEP]
    }

    /// The 8 neighbours of node `n` and the length of the step to each (in steps). `n` must
    /// not be on the grid's border, which no free node is ([`Free`]).
    fn neighbours(&self, n: usize) -> impl Iterator<Item = (usize, f64)> {
        let na = self.na as isize;
        STEPS.into_iter().map(move |(da, db, len)| ((n as isize + da + db * na) as usize, len))
    }

    /// The exact squared distance of every node to the nearest cylinder centre (all centres
    /// are nodes) but the wall behind the start (`s.d2`): the distance transform of
    /// Felzenszwalb and Huttenlocher, along y then along x.
    fn distances(&self, s: &mut Search) {
        let (na, nb, l) = (self.na, self.nb, self.l);
        s.d2.clear();
        s.d2.resize(na * nb, f64::INFINITY);
        s.col.resize(nb, f64::INFINITY);
        s.row.resize(na, f64::INFINITY);
        s.out.resize(nb.max(na), f64::INFINITY);
        // along y, per column of nodes: only the columns through cell centres hold sites
        for c in 0..l.cols {
            let a = c * PATH_DIV;
            s.col.fill(f64::INFINITY);
            for r in 1..l.rows {
                if self.occ[r * l.cols + c] {
                    s.col[r * PATH_DIV] = 0.0;
                }
            }
            let Search { col, out, v, z, d2, .. } = s;
            envelope(col, &mut out[..nb], v, z);
            for b in 0..nb {
                d2[b * na + a] = out[b];
            }
        }
        // along x, per row of nodes
        for b in 0..nb {
            let Search { row, out, v, z, d2, .. } = s;
            row.copy_from_slice(&d2[b * na..(b + 1) * na]);
            envelope(row, &mut out[..na], v, z);
            d2[b * na..(b + 1) * na].copy_from_slice(&out[..na]);
        }
    }

    /// True if `to` is reached from `from` through free nodes.
    fn connected(&self, s: &mut Search, from: usize, to: usize, free: &Free) -> bool {
        s.seen.clear();
        s.seen.resize(self.na * self.nb, false);
        s.queue.clear();
        if !free.ok(s, from) || !free.ok(s, to) {
            return false;
        }
        s.seen[from] = true;
        s.queue.push_back(from);
        while let Some(n) = s.queue.pop_front() {
            if n == to {
                return true;
            }
            for (m, _) in self.neighbours(n) {
                if !s.seen[m] && free.ok(s, m) {
                    s.seen[m] = true;
                    s.queue.push_back(m);
                }
            }
        }
        false
    }

    /// The way from `from` to `to` through nodes with clearance at least `thr` that maximises its
    /// smallest `gap` clearance, as nodes: a bottleneck search (Dijkstra with max-min labels)
    /// on the whole-number squared distances, with a bucket queue.
    fn widest(&self, s: &Search, from: usize, to: usize, free: &Free) -> Vec<usize> {
        let n = self.na * self.nb;
        // the side walls bound every distance: whole numbers of a few thousand
        let key = |m: usize| s.d2[m].min(1e7) as usize;
        let top = (0..n).map(key).max().unwrap_or(0);
        let mut label: Vec<i64> = vec![-1; n];
        let mut done = vec![false; n];
        let mut parent = vec![usize::MAX; n];
        let mut buckets: Vec<Vec<u32>> = vec![Vec::new(); top + 1];
        let mut k = key(from);
        label[from] = k as i64;
        buckets[k].push(from as u32);
        loop {
            let Some(u) = buckets[k].pop() else {
                if k == 0 {
                    break;
                }
                k -= 1;
                continue;
            };
            let u = u as usize;
            if done[u] || label[u] != k as i64 {
                continue;
            }
            done[u] = true;
            if u == to {
                break;
            }
            for (m, _) in self.neighbours(u) {
                if done[m] || !free.ok(s, m) {
                    continue;
                }
                let cand = k.min(key(m));
                if cand as i64 > label[m] {
                    label[m] = cand as i64;
                    parent[m] = u;
                    buckets[cand].push(m as u32);
                }
            }
        }
        trace(&parent, from, to)
    }

    /// The shortest way from `from` to `to` through nodes with clearance at least `thr` (A*
    /// with the octile distance, 8 neighbours), as nodes.
    fn shortest(&self, s: &Search, from: usize, to: usize, free: &Free) -> Vec<usize> {
        let n = self.na * self.nb;
        let (ta, tb) = ((to % self.na) as f64, (to / self.na) as f64);
        let octile = |m: usize| {
            let (dx, dy) = (((m % self.na) as f64 - ta).abs(), ((m / self.na) as f64 - tb).abs());
            dx.max(dy) + (std::f64::consts::SQRT_2 - 1.0) * dx.min(dy)
        };
        let mut dist = vec![f64::INFINITY; n];
        let mut parent = vec![usize::MAX; n];
        let mut heap = BinaryHeap::new();
        dist[from] = 0.0;
        heap.push((Reverse(octile(from).to_bits()), Reverse(from)));
        while let Some((Reverse(key), Reverse(u))) = heap.pop() {
            if key != (dist[u] + octile(u)).to_bits() {
                continue;
            }
            if u == to {
                break;
            }
            for (m, len) in self.neighbours(u) {
                if !free.ok(s, m) {
                    continue;
                }
                let d = dist[u] + len;
                if d < dist[m] {
                    dist[m] = d;
                    parent[m] = u;
                    heap.push((Reverse((d + octile(m)).to_bits()), Reverse(m)));
                }
            }
        }
        trace(&parent, from, to)
    }

    /// The exact clearance of the segment `p`-`q` (m) to the cylinders (but the wall behind
    /// the start unless `back`), up to `reach`: cylinders farther than `reach` are not
    /// looked at, and `reach` is returned when none is nearer.
    fn segment_clearance(&self, p: [f64; 2], q: [f64; 2], reach: f64, back: bool) -> f64 {
        let l = self.l;
        let m = reach + RADIUS;
        let span = |lo: f64, hi: f64, o: f64, n: usize| {
            let a = ((lo - m - o) / CELL).floor().max(0.0) as usize;
            let b = (((hi + m - o) / CELL).ceil().max(0.0) as usize).min(n - 1);
            (a, b)
        };
        let (c0, c1) = span(p[0].min(q[0]), p[0].max(q[0]), l.origin[0], l.cols);
        let (r0, r1) = span(p[1].min(q[1]), p[1].max(q[1]), l.origin[1], l.rows);
        let mut best = reach;
        for r in r0.max(usize::from(!back))..=r1 {
            for c in c0..=c1 {
                if self.occ[r * l.cols + c] {
                    best = best.min(point_segment(l.centre(c, r), p, q) - RADIUS);
                }
            }
        }
        best
    }

    /// The smallest exact clearance (to the cylinders but the wall behind the start) along the
    /// way through `nodes`, m. A segment is looked at only if it can hold a smaller value than
    /// the smallest node clearance found so far (the clearance changes by at most the distance
    /// moved).
    fn narrowest(&self, s: &Search, nodes: &[usize]) -> f64 {
        let mut best = nodes.iter().map(|&n| s.gap(n)).fold(f64::INFINITY, f64::min);
        for w in nodes.windows(2) {
            let (p, q) = (self.pos(w[0]), self.pos(w[1]));
            let len = (q[0] - p[0]).hypot(q[1] - p[1]);
            let near = s.gap(w[0]).min(s.gap(w[1]));
            if near - 0.5 * len < best {
                best = best.min(self.segment_clearance(p, q, near + len, false));
            }
        }
        best
    }

    /// The way through `nodes` pulled taut: from each kept vertex, the way goes straight to the
    /// farthest vertex after it such that every straight segment to the vertices in between
    /// keeps a clearance of at least `half` (m, exact); returns the vertices, m.
    fn taut(&self, nodes: &[usize], half: f64) -> Vec<[f64; 2]> {
        let pts: Vec<[f64; 2]> = nodes.iter().map(|&n| self.pos(n)).collect();
        let Some(&first) = pts.first() else { return pts };
        let mut out = vec![first];
        let mut anchor = 0;
        let mut j = 1;
        while j + 1 < pts.len() {
            if self.segment_clearance(pts[anchor], pts[j + 1], half, true) >= half {
                j += 1;
            } else {
                out.push(pts[j]);
                anchor = j;
                j += 1;
            }
        }
        if pts.len() > 1 {
            out.push(pts[pts.len() - 1]);
        }
        out
    }
}

/// The nodes from `from` to `to` along the parents (empty when `to` was not reached).
fn trace(parent: &[usize], from: usize, to: usize) -> Vec<usize> {
    let mut way = vec![to];
    let mut n = to;
    while n != from {
        n = parent[n];
        if n == usize::MAX {
            return Vec::new();
        }
        way.push(n);
    }
    way.reverse();
    way
}

/// The length of a polyline, m.
pub fn length(pts: &[[f64; 2]]) -> f64 {
    pts.windows(2).map(|w| (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1])).sum()
}

/// The most the clearance can dip between two neighbours of the path grid whose clearances are
/// at least `half + eps` (m): for a segment of length `h sqrt 2` whose ends are at least `D`
/// from a centre, every point is at least `sqrt(D^2 - h^2 / 2)` from it.
pub fn dip(half: f64) -> f64 {
    let d0 = half + RADIUS;
    (d0 * d0 + 0.5 * PATH_STEP * PATH_STEP).sqrt() - d0
}

/// Generate the world of one episode for a start at `start` (m) and a footprint whose
/// narrowest width is `width` (m), from the episode's stream `r`: the fill and the smoothing
/// drawn first (each only when it is a range), then up to `max_tries` lattices.
pub fn generate(cfg: &Cellular, start: [f64; 2], width: f64, r: &mut ChaCha8Rng) -> Result<World, String> {
    let [f0, f1] = cfg.fill.bounds();
    let fill = if f0 == f1 { f0 } else { r.random_range(f0..=f1) };
    let [s0, s1] = cfg.smoothing.bounds();
    let smoothing = if s0 == s1 { s0 } else { r.random_range(s0..=s1) };
    let l = Layout::new(cfg, start);
    let (na, nb) = l.nodes();
    let ((sa, sb), (ga, gb)) = l.start_goal_nodes();
    let (from, to) = (sb * na + sa, gb * na + ga);
    let half = 0.5 * width;
    let thr = half + dip(half);
    let mut occ = vec![false; l.cols * l.rows];
    let mut scratch = Vec::new();
    let mut s = Search::default();
    // the start and the goal must leave room for the footprint whatever the draw: the nearest
    // wall, or the nearest row of the field
    let side = 0.5 * (l.nx + 1) as f64 * CELL;
    let room = [
        ("start", [l.start_row, l.field_row - l.start_row].map(|k| k as f64 * CELL).into_iter().fold(side, f64::min)),
        ("goal", ((l.goal_row + 1 - l.field_row - l.ny) as f64 * CELL).min(side)),
    ];
    for (what, room) in room {
        if room - RADIUS < thr {
            return Err(format!(
                "random_obstacles (cellular): the {what} can be {:.3} m from the nearest cylinder, less than half the \
                 footprint's width ({half:.3} m) and the grid's margin: lengthen `behind`, `start_gap` or `goal_gap`, or \
                 widen `width`",
                room - RADIUS
            ));
        }
    }
    let free = Free::new(thr, na, nb);
    let mut widest_last = 0.0;
    for tries in 1..=cfg.max_tries {
        draw(&l, fill, r, &mut occ);
        for _ in 0..smoothing {
            smooth(&l, &mut occ, &mut scratch);
        }
        let p = Paths { l: &l, occ: &occ, na, nb };
        p.distances(&mut s);
        if !p.connected(&mut s, from, to, &free) {
            if tries == cfg.max_tries {
                // how wide the last draw's widest way was, for the message
                let w = p.widest(&s, from, to, &Free::new(1e-6, na, nb));
                widest_last = if w.is_empty() { 0.0 } else { p.narrowest(&s, &w).max(0.0) };
            }
            continue;
        }
        let widest_nodes = p.widest(&s, from, to, &free);
        let narrowest = p.narrowest(&s, &widest_nodes);
        let shortest_nodes = p.shortest(&s, from, to, &free);
        let shortest = p.taut(&shortest_nodes, half);
        return Ok(World {
            layout: l,
            occupied: occ.clone(),
            fill,
            smoothing,
            tries,
            narrowest_gap: 2.0 * narrowest,
            path_length: length(&shortest),
            shortest,
            widest: widest_nodes.iter().map(|&n| p.pos(n)).collect(),
        });
    }
    Err(format!(
        "random_obstacles (cellular): no world with a way through for a footprint {width:.3} m wide in {} draws at fill \
         {fill:.3} with {smoothing} smoothing iteration(s) (the widest way of the last draw had a gap of {:.3} m); lower \
         `fill`, change `smoothing`, or raise `max_tries`",
        cfg.max_tries,
        2.0 * widest_last
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    fn cfg(extra: &str) -> Cellular {
        let mut t = extra.to_string();
        for (k, v) in [("fill", "0.45"), ("smoothing", "3")] {
            if !extra.contains(k) {
                t.push_str(&format!("\n{k} = {v}"));
            }
        }
        toml::from_str(&t).unwrap()
    }

    fn world(c: &Cellular, seed: u64) -> Result<World, String> {
        generate(c, [1.0, -2.0], 0.33, &mut ChaCha8Rng::seed_from_u64(seed))
    }

    /// The exact clearance of a segment to every occupied cylinder (`back`: the wall behind
    /// the start too), by brute force.
    fn brute(w: &World, p: [f64; 2], q: [f64; 2], back: bool) -> f64 {
        let l = &w.layout;
        let mut best = f64::INFINITY;
        for r in usize::from(!back)..l.rows {
            for c in 0..l.cols {
                if w.is_occupied(c, r) {
                    best = best.min(point_segment(l.centre(c, r), p, q) - RADIUS);
                }
            }
        }
        best
    }

    #[test]
    fn the_layout_is_as_documented() {
        let c = cfg("width = 4.5\ndepth = 3.0\nstart_gap = 1.0\ngoal_gap = 0.7\nbehind = 0.5");
        let l = Layout::new(&c, [1.0, -2.0]);
        // 30 columns, 20 rows; 1.0 m is 6.67 cells: 7; 0.7 m is 4.67: 5; 0.5 m: 3
        assert_eq!((l.nx, l.ny, l.start_row, l.field_row), (30, 20, 3, 10));
        assert_eq!(l.goal_row, 10 + 19 + 5);
        assert_eq!(l.rows, l.goal_row + WALL_BEYOND_GOAL + 1);
        let g = l.goal();
        assert!((g[0] - 1.0).abs() < 1e-12 && (g[1] - (-2.0 + (5.0 + 19.0 + 7.0) * CELL)).abs() < 1e-12, "{g:?}");
        // the field is centred on the start: as many cell centres left and right of x = 1
        let left = (1..=l.nx).filter(|&c| l.centre(c, 0)[0] < 1.0).count();
        assert_eq!(left, l.nx / 2);
        // the start and the goal are path-grid nodes
        let ((sa, sb), (ga, gb)) = l.start_goal_nodes();
        let p = |a: usize, b: usize| [l.origin[0] + a as f64 * PATH_STEP, l.origin[1] + b as f64 * PATH_STEP];
        let (s, gg) = (p(sa, sb), p(ga, gb));
        assert!((s[0] - 1.0).abs() < 1e-12 && (s[1] + 2.0).abs() < 1e-12, "{s:?}");
        assert!((gg[0] - g[0]).abs() < 1e-12 && (gg[1] - g[1]).abs() < 1e-12);
    }

    #[test]
    fn the_automaton_follows_the_4_5_rule() {
        let c = cfg("width = 0.9\ndepth = 0.9\nstart_gap = 0.3\ngoal_gap = 0.3\nbehind = 0.3");
        let l = Layout::new(&c, [0.0, 0.0]);
        let mut occ = vec![false; l.cols * l.rows];
        for r in 0..l.rows {
            for cc in 0..l.cols {
                occ[r * l.cols + cc] = l.is_wall(cc, r);
            }
        }
        let at = |cc: usize, r: usize| r * l.cols + cc;
        let f = l.field_row;
        // a lone cell (0 neighbours) dies
        let mut scratch = Vec::new();
        let mut a = occ.clone();
        a[at(3, f + 1)] = true;
        smooth(&l, &mut a, &mut scratch);
        assert!(!a[at(3, f + 1)]);
        // an empty cell with 5 occupied neighbours is born; with 4 it stays empty
        let mut b = occ.clone();
        for (cc, r) in [(2, f), (3, f), (4, f), (2, f + 1), (4, f + 1)] {
            b[at(cc, r)] = true;
        }
        let mut b2 = b.clone();
        smooth(&l, &mut b2, &mut scratch);
        assert!(b2[at(3, f + 1)], "5 neighbours: born");
        b[at(4, f + 1)] = false;
        let mut b3 = b.clone();
        smooth(&l, &mut b3, &mut scratch);
        assert!(!b3[at(3, f + 1)], "4 neighbours: not born");
        // an occupied cell with 4 occupied neighbours survives, with 3 it dies; the side wall
        // counts: (1, f + 1) has the wall column 0 at rows f, f + 1, f + 2 beside it
        let mut d = occ.clone();
        d[at(1, f + 1)] = true;
        let mut lone = d.clone();
        smooth(&l, &mut lone, &mut scratch);
        assert!(!lone[at(1, f + 1)], "3 neighbours (the wall): dies");
        d[at(2, f)] = true;
        smooth(&l, &mut d, &mut scratch);
        assert!(d[at(1, f + 1)], "4 neighbours: survives");
        // the walls never change
        for r in 0..l.rows {
            for cc in 0..l.cols {
                if l.is_wall(cc, r) {
                    assert!(d[at(cc, r)]);
                }
            }
        }
    }

    #[test]
    fn distances_are_exact() {
        let c = cfg("fill = 0.4\nwidth = 1.5\ndepth = 1.5");
        let l = Layout::new(&c, [0.0, 0.0]);
        let (na, nb) = l.nodes();
        let mut occ = vec![false; l.cols * l.rows];
        draw(&l, 0.4, &mut ChaCha8Rng::seed_from_u64(5), &mut occ);
        let p = Paths { l: &l, occ: &occ, na, nb };
        let mut s = Search::default();
        p.distances(&mut s);
        for n in 0..na * nb {
            let (a, b) = ((n % na) as f64, (n / na) as f64);
            let mut best = f64::INFINITY;
            for r in 1..l.rows {
                for cc in 0..l.cols {
                    if occ[r * l.cols + cc] {
                        let (x, y) = ((cc * PATH_DIV) as f64 - a, (r * PATH_DIV) as f64 - b);
                        best = best.min(x * x + y * y);
                    }
                }
            }
            assert_eq!(s.d2[n], best, "node {n}");
        }
    }

    #[test]
    fn the_walls_close_the_field() {
        let w = world(&cfg("fill = 0.3"), 1).unwrap();
        let l = &w.layout;
        // every wall cell is occupied and drawn: neighbours in a wall touch, so it is closed
        let obs = w.obstacles();
        let centres: Vec<[f64; 2]> = obs
            .iter()
            .filter_map(|o| match o {
                ObstacleCfg::Circle { center, radius, .. } if *radius == RADIUS => Some(*center),
                _ => None,
            })
            .collect();
        for r in 0..l.rows {
            for c in 0..l.cols {
                if l.is_wall(c, r) {
                    let p = l.centre(c, r);
                    assert!(
                        centres.iter().any(|q| (q[0] - p[0]).abs() < 1e-12 && (q[1] - p[1]).abs() < 1e-12),
                        "{c} {r}"
                    );
                }
            }
        }
        // a point (clearance above 0) from the start never gets beyond a wall's surface
        let (na, nb) = l.nodes();
        let p = Paths { l, occ: &w.occupied, na, nb };
        let mut s = Search::default();
        p.distances(&mut s);
        let free = Free::new(1e-6, na, nb);
        let ((sa, sb), _) = l.start_goal_nodes();
        let from = sb * na + sa;
        let mut seen = vec![false; na * nb];
        let mut queue = vec![from];
        seen[from] = true;
        // (it may reach into the dimple between two of a wall's cylinders, never through)
        let (x_lo, x_hi) = (l.centre(0, 0)[0], l.centre(l.cols - 1, 0)[0]);
        let y_lo = l.centre(0, 0)[1];
        let mut reached = 0;
        while let Some(n) = queue.pop() {
            reached += 1;
            let q = p.pos(n);
            assert!(q[0] > x_lo + 1e-9 && q[0] < x_hi - 1e-9 && q[1] > y_lo + 1e-9, "{q:?}");
            for (m, _) in p.neighbours(n) {
                if !seen[m] && free.ok(&s, m) {
                    seen[m] = true;
                    queue.push(m);
                }
            }
        }
        assert!(reached > 1000, "{reached}");
    }

    #[test]
    fn every_kept_world_has_its_way_through() {
        let c = cfg("fill = [0.3, 0.5]\nsmoothing = [2, 4]");
        for seed in 0..40 {
            let w = world(&c, seed).unwrap();
            let l = &w.layout;
            let (s, g) = (l.start, l.goal());
            for way in [&w.shortest, &w.widest] {
                assert_eq!(way[0], s, "{seed}");
                let last = way[way.len() - 1];
                assert!((last[0] - g[0]).abs() < 1e-12 && (last[1] - g[1]).abs() < 1e-12, "{seed}");
                // every segment, exactly, against every cylinder: room for the footprint
                for seg in way.windows(2) {
                    let c = brute(&w, seg[0], seg[1], true);
                    assert!(c >= 0.165 - 1e-12, "seed {seed}: {c}");
                }
            }
            // the narrowest gap is the widest way's smallest clearance (but the wall behind), twice
            let smallest = w.widest.windows(2).map(|q| brute(&w, q[0], q[1], false)).fold(f64::INFINITY, f64::min);
            assert!((w.narrowest_gap - 2.0 * smallest).abs() < 1e-9, "seed {seed}: {} {smallest}", w.narrowest_gap);
            assert!(w.narrowest_gap >= 0.33 - 1e-12);
            // the shortest way is no shorter than the straight line, and taut
            assert!(w.path_length >= (g[1] - s[1]) - 1e-12);
            assert!((w.path_length - length(&w.shortest)).abs() < 1e-12);
            assert!(w.shortest.len() < w.widest.len() / 4, "pulled taut: {} vertices", w.shortest.len());
            assert!((w.t_opt() - w.path_length / 2.0).abs() < 1e-15);
            assert!((0.3..=0.5).contains(&w.fill) && (2..=4).contains(&w.smoothing));
        }
    }

    #[test]
    fn worlds_are_a_function_of_the_stream() {
        let c = cfg("fill = [0.3, 0.5]\nsmoothing = [2, 4]");
        let a = world(&c, 11).unwrap();
        assert_eq!(a, world(&c, 11).unwrap());
        assert_ne!(a.occupied, world(&c, 12).unwrap().occupied);
    }

    #[test]
    fn more_fill_makes_narrower_gaps() {
        let mean = |fill: f64, what: fn(&World) -> f64| {
            let c = cfg(&format!("fill = {fill}\nsmoothing = 3"));
            (0..60).map(|seed| what(&world(&c, seed).unwrap())).sum::<f64>() / 60.0
        };
        let gaps: Vec<f64> = [0.3, 0.4, 0.5].map(|f| mean(f, |w| w.narrowest_gap)).to_vec();
        assert!(gaps[0] > gaps[1] && gaps[1] > gaps[2], "{gaps:?}");
        let shares: Vec<f64> = [0.3, 0.4, 0.5].map(|f| mean(f, World::occupied_share)).to_vec();
        assert!(shares[0] < shares[1] && shares[1] < shares[2], "{shares:?}");
        let ways: Vec<f64> = [0.3, 0.5].map(|f| mean(f, |w| w.path_length)).to_vec();
        assert!(ways[0] < ways[1], "{ways:?}");
    }

    #[test]
    fn impossible_worlds_say_why() {
        let e = world(&cfg("fill = 0.9\nsmoothing = 1\nmax_tries = 5"), 0).unwrap_err();
        assert!(e.contains("no world with a way through") && e.contains("5 draws") && e.contains("max_tries"), "{e}");
        let e = world(&cfg("behind = 0.15"), 0).unwrap_err();
        assert!(e.contains("the start") && e.contains("behind"), "{e}");
        let e = world(&cfg("goal_gap = 0.15"), 0).unwrap_err();
        assert!(e.contains("the goal") && e.contains("goal_gap"), "{e}");
    }

    #[test]
    fn hidden_cells_are_left_out() {
        let w = world(&cfg("fill = 0.5\nsmoothing = 4"), 2).unwrap();
        let occupied = w.occupied.iter().filter(|o| **o).count();
        let drawn = w.obstacles().len();
        assert!(drawn < occupied, "{drawn} of {occupied}");
        // every cylinder left out has its 8 neighbours drawn... or left out in turn, and none
        // is nearer than a drawn one to a point of the way
        let obs = w.obstacles();
        for p in &w.widest {
            let all = brute(&w, *p, *p, true);
            let shown = obs.iter().map(|o| o.shape().distance(*p)).fold(f64::INFINITY, f64::min);
            assert!((all - shown).abs() < 1e-12, "{all} {shown}");
        }
    }
}
