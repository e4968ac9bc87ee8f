//! Obstacle shapes and the distance from a point to their surface, with its gradient and its
//! Hessian applied to a vector: what the potential (S5), the safety layer and the planners need.
//!
//! # Where `L` is not smooth
//!
//! - [`Shape::Circle`]: `L = |z - c| - rho`. Smooth except at the centre, where the gradient
//!   is undefined: the code returns `grad L = (1, 0)` and `Hess L w = 0` there.
//! - [`Shape::Polygon`] (convex, counter-clockwise): outside, `L` is the distance to the
//!   nearest boundary point. Where that point is inside an edge, `L` is the distance to the
//!   edge's line: `grad L` is the edge's outward normal and `Hess L = 0` (flat). Where it is a
//!   vertex, `L = |z - v|` and `Hess L = (I - g g^T) / |z - v|`. Outside a convex set `L` is
//!   C1 everywhere; its Hessian jumps on the rays from each vertex along the normals of its
//!   two edges (the code uses the edge formula, zero Hessian, on the ray itself). Inside,
//!   `L = max_i n_i . (z - v_i) <= 0` (minus the distance to the nearest edge line, exact for a
//!   convex polygon), with `grad L = n_i` of the maximising edge and zero Hessian; it is not
//!   differentiable on the polygon's medial axis, where the first maximising edge is used.
//! - [`Shape::Segment`] (a wall: a capsule of half-thickness `rho` around the segment
//!   `a b`): `L = dist(z, [a, b]) - rho`. Beside the segment it is the distance to the line
//!   (flat, zero Hessian), around the end caps that to the end point (Hessian as for a circle).
//!   C1 except on the segment itself (`L = -rho`), where the code returns the left normal of
//!   `a -> b` and zero Hessian; the Hessian jumps on the lines through `a` and `b`
//!   perpendicular to the segment.
//!
//! The potential profile is C1 at `L = d_d` (`V' = 0` there) and C1 at the continuation point,
//! so `grad V` is continuous everywhere outside the obstacles; the Hessian product has the
//! jumps of `Hess L` listed above, which the kinematic law only sees through `theta_a'`.
//!

use crate::math::{dot, norm};
use crate::Vec2;

/// Surface distance `L`, its gradient, and its Hessian applied to a vector `w`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SurfaceDistance {
    /// `L`, m (negative inside an obstacle for shapes with an interior).
    pub l: f64,
    /// `grad L` (unit vector where `L` is differentiable), dimensionless.
    pub grad: Vec2,
    /// `Hess L w`, in 1/m times the unit of `w`.
    pub hess_w: Vec2,
}

/// Largest number of vertices of a [`Polygon`] (a fixed capacity: the core allocates nothing).
pub const MAX_VERTICES: usize = 16;

/// Why a list of vertices is not a valid convex polygon.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PolygonError {
    /// Fewer than 3 vertices.
    TooFewVertices,
    /// More than [`MAX_VERTICES`] vertices.
    TooManyVertices,
    /// A coordinate is NaN or infinite.
    NonFinite,
    /// Two consecutive vertices coincide (an edge of zero length); the index is the first of the two.
    RepeatedVertex(usize),
    /// The vertices do not go once around a convex region (a reflex corner at this index, or
    /// a boundary that winds more than once).
    NotConvex(usize),
    /// The polygon has (almost) no area: all vertices lie on one line.
    Degenerate,
}

impl core::fmt::Display for PolygonError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match *self {
            PolygonError::TooFewVertices => write!(f, "a polygon needs at least 3 vertices"),
            PolygonError::TooManyVertices => write!(f, "a polygon has at most {MAX_VERTICES} vertices"),
            PolygonError::NonFinite => write!(f, "every vertex coordinate must be a finite number"),
            PolygonError::RepeatedVertex(i) => {
                write!(f, "vertices {i} and {} coincide (an edge of zero length)", i + 1)
            }
            PolygonError::NotConvex(i) => {
                write!(
                    f,
                    "the polygon is not convex (vertex {i} is a reflex corner or the boundary winds more than once)"
                )
            }
            PolygonError::Degenerate => write!(f, "the polygon has no area (its vertices are collinear)"),
        }
    }
}

/// A convex polygon with at most [`MAX_VERTICES`] vertices, stored counter-clockwise, with
/// its bounding circle precomputed. Build it with [`Polygon::new`] or [`Polygon::rectangle`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Polygon {
    verts: [Vec2; MAX_VERTICES],
    n: usize,
    bound_center: Vec2,
    bound_radius: f64,
}

impl Polygon {
    /// A convex polygon from its vertices (m), in either orientation (clockwise input is
    /// reversed). Collinear consecutive vertices are allowed; reflex corners, repeated
    /// vertices, self-winding boundaries and zero area are errors.
    pub fn new(vertices: &[Vec2]) -> Result<Self, PolygonError> {
        let n = vertices.len();
        if n < 3 {
            return Err(PolygonError::TooFewVertices);
        }
        if n > MAX_VERTICES {
            return Err(PolygonError::TooManyVertices);
        }
        if vertices.iter().any(|v| !(v[0].is_finite() && v[1].is_finite())) {
            return Err(PolygonError::NonFinite);
        }
        let mut scale: f64 = 0.0;
        for v in vertices {
            scale = scale.max(libm::fabs(v[0] - vertices[0][0])).max(libm::fabs(v[1] - vertices[0][1]));
        }
        let tiny = 1e-12 * scale;
        for i in 0..n {
            let (a, b) = (vertices[i], vertices[(i + 1) % n]);
            if scale == 0.0 || norm([b[0] - a[0], b[1] - a[1]]) <= tiny {
                return Err(PolygonError::RepeatedVertex(i));
            }
        }
        let mut verts = [[0.0; 2]; MAX_VERTICES];
        verts[..n].copy_from_slice(vertices);
        // Signed area (shoelace); negative means clockwise: store counter-clockwise.
        let mut area2 = 0.0;
        for i in 0..n {
            let (a, b) = (verts[i], verts[(i + 1) % n]);
            area2 += a[0] * b[1] - a[1] * b[0];
        }
        let reversed = area2 < 0.0;
        if reversed {
            verts[..n].reverse();
        }
        let mut turning = 0.0;
        for i in 0..n {
            let (a, b, c) = (verts[i], verts[(i + 1) % n], verts[(i + 2) % n]);
            let e0 = [b[0] - a[0], b[1] - a[1]];
            let e1 = [c[0] - b[0], c[1] - b[1]];
            let cross = e0[0] * e1[1] - e0[1] * e1[0];
            if cross < -tiny * norm(e0).max(norm(e1)) {
                let j = (i + 1) % n;
                return Err(PolygonError::NotConvex(if reversed { n - 1 - j } else { j }));
            }
            turning += libm::atan2(cross, dot(e0, e1));
        }
        if libm::fabs(area2) <= 1e-9 * scale * scale {
            return Err(PolygonError::Degenerate);
        }
        if libm::fabs(turning - core::f64::consts::TAU) > 1e-6 {
            return Err(PolygonError::NotConvex(0));
        }
        // Bounding circle: centred on the vertex mean, through the farthest vertex.
        let mut c = [0.0; 2];
        for v in &verts[..n] {
            c[0] += v[0] / n as f64;
            c[1] += v[1] / n as f64;
        }
        let mut r: f64 = 0.0;
        for v in &verts[..n] {
            r = r.max(norm([v[0] - c[0], v[1] - c[1]]));
        }
        Ok(Self { verts, n, bound_center: c, bound_radius: r * (1.0 + 1e-12) })
    }

    /// A rectangle of centre `center` (m), side lengths `size = (width along the rotated x
    /// axis, height)` (m), rotated counter-clockwise by `rotation` (rad).
    pub fn rectangle(center: Vec2, size: Vec2, rotation: f64) -> Result<Self, PolygonError> {
        let (s, c) = libm::sincos(rotation);
        let (hw, hh) = (0.5 * size[0], 0.5 * size[1]);
        let corner = |x: f64, y: f64| [center[0] + c * x - s * y, center[1] + s * x + c * y];
        Self::new(&[corner(-hw, -hh), corner(hw, -hh), corner(hw, hh), corner(-hw, hh)])
    }

    /// The vertices, counter-clockwise, m.
    pub fn vertices(&self) -> &[Vec2] {
        // n <= MAX_VERTICES by construction; the `min` lets the compiler drop the bounds check
        &self.verts[..self.n.min(MAX_VERTICES)]
    }

    /// The bounding circle `(centre m, radius m)`: every point of the polygon is inside it.
    pub fn bounding_circle(&self) -> (Vec2, f64) {
        (self.bound_center, self.bound_radius)
    }

    /// The same polygon turned about the origin by the angle whose `(sin, cos)` is `sincos`
    /// (a rotation keeps it convex and counter-clockwise: nothing to check again).
    pub fn rotated(&self, sincos: (f64, f64)) -> Self {
        let (s, c) = sincos;
        let turn = |v: Vec2| [c * v[0] - s * v[1], s * v[0] + c * v[1]];
        let mut p = *self;
        for v in &mut p.verts[..p.n.min(MAX_VERTICES)] {
            *v = turn(*v);
        }
        p.bound_center = turn(p.bound_center);
        p
    }

    /// The same polygon moved by `offset` (m).
    pub fn translated(&self, offset: Vec2) -> Self {
        let mut p = *self;
        for v in &mut p.verts[..p.n.min(MAX_VERTICES)] {
            v[0] += offset[0];
            v[1] += offset[1];
        }
        p.bound_center = [p.bound_center[0] + offset[0], p.bound_center[1] + offset[1]];
        p
    }

    /// The signed distance from `z` (m) to this polygon's surface, its gradient and its Hessian
    /// applied to `w` ([`Shape::surface_distance`] for a polygon, without copying it into a
    /// `Shape`).
    // out of line: the potential and the safety layer both call it, and one copy
    // of a polygon's (or a wall's) distance is enough on a microcontroller
    #[inline(never)]
    pub fn surface_distance(&self, z: Vec2, w: Vec2) -> SurfaceDistance {
        // n <= MAX_VERTICES by construction; saying so lets the compiler drop the index checks
        // (the control step has no panic path: firmware/, `panic-never`)
        let n = self.n.min(MAX_VERTICES);
        // Signed distance to each edge's line (outward normal, CCW order), and the closest
        // boundary point over all edges. The edge vector and length of the maximising and the
        // closest edge are kept for their normals (edge 0's until another one wins).
        let mut max_s = f64::NEG_INFINITY;
        let mut max_edge = ([0.0; 2], 0.0);
        let mut best_d2 = f64::INFINITY;
        let mut best_edge = ([0.0; 2], 0.0);
        let mut best_p = [0.0; 2];
        let mut best_interior = false;
        let verts = &self.verts[..n];
        // the edges (v_0, v_1), ..., (v_n-1, v_0), in order
        let ends = verts.iter().skip(1).chain(verts.first());
        for (i, (a, b)) in verts.iter().zip(ends).enumerate() {
            let e = [b[0] - a[0], b[1] - a[1]];
            let len2 = dot(e, e);
            let d = [z[0] - a[0], z[1] - a[1]];
            let len = libm::sqrt(len2);
            if i == 0 {
                (max_edge, best_edge) = ((e, len), (e, len));
            }
            let s = (e[1] * d[0] - e[0] * d[1]) / len;
            if s > max_s {
                max_s = s;
                max_edge = (e, len);
            }
            let u = dot(d, e) / len2;
            let (t, interior) = if u <= 0.0 {
                (0.0, false)
            } else if u >= 1.0 {
                (1.0, false)
            } else {
                (u, true)
            };
            let p = [a[0] + t * e[0], a[1] + t * e[1]];
            let q = [z[0] - p[0], z[1] - p[1]];
            let d2 = dot(q, q);
            if d2 < best_d2 {
                best_d2 = d2;
                best_edge = (e, len);
                best_p = p;
                best_interior = interior;
            }
        }
        // the outward unit normal of an edge `e` of length `len`
        let normal = |(e, len): (Vec2, f64)| [e[1] / len, -e[0] / len];
        if max_s <= 0.0 {
            // Inside (or on the boundary): L = max_i s_i = minus the distance to the nearest
            // edge line; piecewise linear, so the Hessian is zero.
            return SurfaceDistance { l: max_s, grad: normal(max_edge), hess_w: [0.0; 2] };
        }
        let r = libm::sqrt(best_d2);
        if best_interior || r == 0.0 {
            // Closest to the inside of an edge: L is the distance to that edge's line (flat).
            let g = normal(best_edge);
            return SurfaceDistance { l: dot(g, [z[0] - best_p[0], z[1] - best_p[1]]), grad: g, hess_w: [0.0; 2] };
        }
        // Closest to a vertex: L = |z - v|, Hess L = (I - g g^T) / |z - v|.
        let g = [(z[0] - best_p[0]) / r, (z[1] - best_p[1]) / r];
        let gw = dot(g, w);
        SurfaceDistance { l: r, grad: g, hess_w: [(w[0] - g[0] * gw) / r, (w[1] - g[1] * gw) / r] }
    }
}

/// A line segment with a thickness: the set of points within `radius` of the segment from `a`
/// to `b` (a capsule, or "stadium"). A wall of thickness `2 radius`; `radius = 0` is an ideal
/// line. Build it with [`Segment::new`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Segment {
    a: Vec2,
    b: Vec2,
    radius: f64,
    half_length: f64,
}

impl Segment {
    /// The segment from `a` to `b` (m) with half-thickness `radius` (m, not negative).
    /// `a == b` gives a disc.
    pub fn new(a: Vec2, b: Vec2, radius: f64) -> Self {
        Self { a, b, radius, half_length: 0.5 * norm([b[0] - a[0], b[1] - a[1]]) }
    }

    /// Start point, m.
    pub fn start(&self) -> Vec2 {
        self.a
    }

    /// End point, m.
    pub fn end(&self) -> Vec2 {
        self.b
    }

    /// Half-thickness, m.
    pub fn radius(&self) -> f64 {
        self.radius
    }

    /// The bounding circle `(centre m, radius m)`.
    pub fn bounding_circle(&self) -> (Vec2, f64) {
        ([0.5 * (self.a[0] + self.b[0]), 0.5 * (self.a[1] + self.b[1])], self.half_length + self.radius)
    }

    /// The same segment moved by `offset` (m).
    pub fn translated(&self, offset: Vec2) -> Self {
        Self {
            a: [self.a[0] + offset[0], self.a[1] + offset[1]],
            b: [self.b[0] + offset[0], self.b[1] + offset[1]],
            ..*self
        }
    }

    /// The signed distance from `z` (m) to this polygon's surface, its gradient and its Hessian
    /// applied to `w` ([`Shape::surface_distance`] for a polygon, without copying it into a
    /// `Shape`).
    // out of line: the potential and the safety layer both call it, and one copy
    // of a polygon's (or a wall's) distance is enough on a microcontroller
    #[inline(never)]
    pub fn surface_distance(&self, z: Vec2, w: Vec2) -> SurfaceDistance {
        let e = [self.b[0] - self.a[0], self.b[1] - self.a[1]];
        let len2 = dot(e, e);
        let d = [z[0] - self.a[0], z[1] - self.a[1]];
        let u = if len2 > 0.0 { dot(d, e) / len2 } else { 0.0 };
        let interior = u > 0.0 && u < 1.0;
        let t = u.clamp(0.0, 1.0);
        let q = [d[0] - t * e[0], d[1] - t * e[1]];
        let r = norm(q);
        if r == 0.0 {
            // On the core line: the direction is undefined; push along the left normal
            // (along +x for a degenerate segment).
            let g = if len2 > 0.0 {
                let len = libm::sqrt(len2);
                [-e[1] / len, e[0] / len]
            } else {
                [1.0, 0.0]
            };
            return SurfaceDistance { l: -self.radius, grad: g, hess_w: [0.0; 2] };
        }
        let g = [q[0] / r, q[1] / r];
        if interior {
            // Beside the segment: L is the distance to its line, flat (zero Hessian).
            return SurfaceDistance { l: r - self.radius, grad: g, hess_w: [0.0; 2] };
        }
        let gw = dot(g, w);
        SurfaceDistance { l: r - self.radius, grad: g, hess_w: [(w[0] - g[0] * gw) / r, (w[1] - g[1] * gw) / r] }
    }
}

/// An obstacle's geometry.
// The polygon is stored inline (fixed capacity, no heap in the core), hence the size difference.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Shape {
    /// A disc of centre `center` (m) and radius `radius` (m); radius 0 is the paper's point obstacle.
    Circle {
        /// Centre, m.
        center: Vec2,
        /// Radius, m.
        radius: f64,
    },
    /// A convex polygon (rectangles included).
    Polygon(Polygon),
    /// A segment with a thickness (a wall): a capsule.
    Segment(Segment),
}

impl Shape {
    /// `L`, `grad L` and `Hess L w` at the point `z` (see the module docs for what is returned
    /// where `L` is not twice differentiable).
    #[inline]
    pub fn surface_distance(&self, z: Vec2, w: Vec2) -> SurfaceDistance {
        match self {
            Shape::Circle { center, radius } => {
                let d = [z[0] - center[0], z[1] - center[1]];
                let r = norm(d);
                if r == 0.0 {
                    // At the centre the direction is undefined: push along +x.
                    return SurfaceDistance { l: -radius, grad: [1.0, 0.0], hess_w: [0.0, 0.0] };
                }
                let g = [d[0] / r, d[1] / r];
                // Hess |z - c| = (I - g g^T) / r.
                let gw = dot(g, w);
                SurfaceDistance { l: r - radius, grad: g, hess_w: [(w[0] - g[0] * gw) / r, (w[1] - g[1] * gw) / r] }
            }
            Shape::Polygon(p) => p.surface_distance(z, w),
            Shape::Segment(s) => s.surface_distance(z, w),
        }
    }

    /// The surface distance alone (for clearance metrics), m.
    #[inline]
    pub fn distance(&self, z: Vec2) -> f64 {
        self.surface_distance(z, [0.0, 0.0]).l
    }

    /// A circle `(centre m, radius m)` that contains the whole shape.
    #[inline]
    pub fn bounding_circle(&self) -> (Vec2, f64) {
        match self {
            Shape::Circle { center, radius } => (*center, *radius),
            Shape::Polygon(p) => p.bounding_circle(),
            Shape::Segment(s) => s.bounding_circle(),
        }
    }

    /// A cheap lower bound on `L` at `z` (m): the distance to the bounding circle.
    #[inline]
    pub fn distance_lower_bound(&self, z: Vec2) -> f64 {
        let (c, r) = self.bounding_circle();
        norm([z[0] - c[0], z[1] - c[1]]) - r
    }

    /// True if `L(z) >= limit` is certain from the bounding circle alone (no square root).
    #[inline]
    pub fn surely_beyond(&self, z: Vec2, limit: f64) -> bool {
        let (c, r) = self.bounding_circle();
        let reach = r + limit;
        let d = [z[0] - c[0], z[1] - c[1]];
        reach <= 0.0 || dot(d, d) >= reach * reach
    }

    /// The same shape moved by `offset` (m).
    pub fn translated(&self, offset: Vec2) -> Self {
        match self {
            Shape::Circle { center, radius } => {
                Shape::Circle { center: [center[0] + offset[0], center[1] + offset[1]], radius: *radius }
            }
            Shape::Polygon(p) => Shape::Polygon(p.translated(offset)),
            Shape::Segment(s) => Shape::Segment(s.translated(offset)),
        }
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::math::{dot, norm};

    pub(crate) fn unit_square() -> Polygon {
        Polygon::new(&[[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]).unwrap()
    }

    pub(crate) fn pentagon() -> Polygon {
        Polygon::new(&[[2.0, 1.0], [3.0, 1.2], [3.4, 2.0], [2.6, 2.9], [1.8, 2.1]]).unwrap()
    }

    pub(crate) fn wall() -> Segment {
        Segment::new([-1.0, 0.5], [2.0, 1.5], 0.1)
    }

    /// True if `z` is within `m` (m) of a set where this shape's `L` is not twice
    /// differentiable (module docs): finite differences are not meaningful there.
    pub(crate) fn near_kink(shape: &Shape, z: Vec2, m: f64) -> bool {
        let l = shape.distance(z);
        if l.abs() < m {
            return true;
        }
        match shape {
            Shape::Circle { center, .. } => norm([z[0] - center[0], z[1] - center[1]]) < m,
            Shape::Polygon(p) => {
                let v = p.vertices();
                let n = v.len();
                let mut s: [f64; MAX_VERTICES] = [f64::NEG_INFINITY; MAX_VERTICES];
                for i in 0..n {
                    let (a, b) = (v[i], v[(i + 1) % n]);
                    let e = [b[0] - a[0], b[1] - a[1]];
                    let len = norm(e);
                    let d = [z[0] - a[0], z[1] - a[1]];
                    s[i] = (e[1] * d[0] - e[0] * d[1]) / len;
                    let u = dot(d, e) / len;
                    if s[i] > 0.0 && (u.abs() < m || (u - len).abs() < m) {
                        return true;
                    }
                }
                if l < 0.0 {
                    let mut sorted = s;
                    sorted[..n].sort_by(|a, b| b.partial_cmp(a).unwrap());
                    return sorted[0] - sorted[1] < m;
                }
                false
            }
            Shape::Segment(sg) => {
                let (a, b) = (sg.start(), sg.end());
                let e = [b[0] - a[0], b[1] - a[1]];
                let len = norm(e);
                let d = [z[0] - a[0], z[1] - a[1]];
                let u = dot(d, e) / len;
                u.abs() < m || (u - len).abs() < m || l + sg.radius() < m
            }
        }
    }

    /// `grad L` against central differences of `L`, and `Hess L w` against central
    /// differences of `grad L` along `w`.
    pub(crate) fn fd_shape(shape: &Shape, z: Vec2, w: Vec2) -> Result<(), String> {
        let h = 1e-6;
        let sd = shape.surface_distance(z, w);
        for i in 0..2 {
            let (mut zp, mut zm) = (z, z);
            zp[i] += h;
            zm[i] -= h;
            let g = (shape.distance(zp) - shape.distance(zm)) / (2.0 * h);
            if (g - sd.grad[i]).abs() > 1e-6 {
                return Err(format!("grad[{i}] at {z:?}: fd {g} vs {}", sd.grad[i]));
            }
        }
        let zp = [z[0] + h * w[0], z[1] + h * w[1]];
        let zm = [z[0] - h * w[0], z[1] - h * w[1]];
        let gp = shape.surface_distance(zp, w).grad;
        let gm = shape.surface_distance(zm, w).grad;
        // near a vertex at distance r the difference's truncation error is of order h^2 / r^3
        // times |w|^3: compared with the size of the whole product, not of each component
        let hv = [(gp[0] - gm[0]) / (2.0 * h), (gp[1] - gm[1]) / (2.0 * h)];
        for i in 0..2 {
            if (hv[i] - sd.hess_w[i]).abs() > 1e-5 * (1.0 + norm(hv)) {
                return Err(format!("hess_w[{i}] at {z:?}: fd {} vs {}", hv[i], sd.hess_w[i]));
            }
        }
        Ok(())
    }

    pub(crate) fn shapes() -> [Shape; 5] {
        [
            Shape::Polygon(unit_square()),
            Shape::Polygon(pentagon()),
            Shape::Polygon(Polygon::rectangle([-1.0, 2.0], [1.2, 0.4], 0.7).unwrap()),
            Shape::Segment(wall()),
            Shape::Segment(Segment::new([0.5, -0.5], [0.5, -0.5], 0.2)),
        ]
    }

    #[test]
    fn square_hand_values() {
        let sq = Shape::Polygon(unit_square());
        // beside an edge: flat
        let e = sq.surface_distance([2.0, 0.5], [0.3, 0.7]);
        assert_eq!((e.l, e.grad, e.hess_w), (1.0, [1.0, 0.0], [0.0, 0.0]));
        // off a corner: distance to the vertex (1, 1)
        let e = sq.surface_distance([2.0, 2.0], [1.0, 0.0]);
        let r = core::f64::consts::SQRT_2;
        assert!((e.l - r).abs() < 1e-15);
        assert!((e.grad[0] - 1.0 / r).abs() < 1e-15 && (e.grad[1] - 1.0 / r).abs() < 1e-15);
        // (I - g g^T) (1, 0) / sqrt 2 = (1/2, -1/2) / sqrt 2
        assert!((e.hess_w[0] - 0.5 / r).abs() < 1e-15 && (e.hess_w[1] + 0.5 / r).abs() < 1e-15);
        // inside: minus the distance to the nearest edge
        let e = sq.surface_distance([0.5, 0.25], [1.0, 1.0]);
        assert_eq!((e.l, e.grad, e.hess_w), (-0.25, [0.0, -1.0], [0.0, 0.0]));
        // on the boundary
        assert_eq!(sq.distance([1.0, 0.3]), 0.0);
        assert_eq!(sq.distance([1.0, 1.0]), 0.0);
    }

    #[test]
    fn rectangle_and_clockwise_input() {
        // a 2 x 1 box rotated by 90 degrees is 1 wide in x and 2 tall in y
        let r = Shape::Polygon(Polygon::rectangle([5.0, 5.0], [2.0, 1.0], core::f64::consts::FRAC_PI_2).unwrap());
        assert!((r.distance([6.0, 5.0]) - 0.5).abs() < 1e-12);
        assert!((r.distance([5.0, 7.0]) - 1.0).abs() < 1e-12);
        assert!((r.distance([5.0, 5.0]) + 0.5).abs() < 1e-12);
        let cw = Polygon::new(&[[0.0, 1.0], [1.0, 1.0], [1.0, 0.0], [0.0, 0.0]]).unwrap();
        for z in [[2.0, 0.5], [-0.5, -0.5], [0.4, 0.6]] {
            assert_eq!(Shape::Polygon(cw).distance(z), Shape::Polygon(unit_square()).distance(z));
        }
    }

    #[test]
    fn segment_hand_values() {
        let s = Shape::Segment(Segment::new([0.0, 0.0], [4.0, 0.0], 0.1));
        let e = s.surface_distance([1.0, 0.5], [1.0, 1.0]);
        assert!((e.l - 0.4).abs() < 1e-15);
        assert_eq!((e.grad, e.hess_w), ([0.0, 1.0], [0.0, 0.0]));
        // beyond the end cap: like a circle of radius 0.1 around (4, 0)
        let e = s.surface_distance([7.0, 4.0], [0.0, 1.0]);
        assert!((e.l - 4.9).abs() < 1e-12);
        assert!((e.grad[0] - 0.6).abs() < 1e-15 && (e.grad[1] - 0.8).abs() < 1e-15);
        // (I - g g^T)(0, 1) / 5 = (-0.48, 0.36) / 5
        assert!((e.hess_w[0] + 0.096).abs() < 1e-15 && (e.hess_w[1] - 0.072).abs() < 1e-15);
        // on the core line: left normal
        let e = s.surface_distance([2.0, 0.0], [1.0, 0.0]);
        assert_eq!((e.l, e.grad), (-0.1, [0.0, 1.0]));
    }

    #[test]
    fn polygon_errors() {
        assert_eq!(Polygon::new(&[[0.0, 0.0], [1.0, 0.0]]), Err(PolygonError::TooFewVertices));
        let many: [Vec2; 17] = core::array::from_fn(|i| {
            let a = i as f64 * core::f64::consts::TAU / 17.0;
            [libm::cos(a), libm::sin(a)]
        });
        assert_eq!(Polygon::new(&many), Err(PolygonError::TooManyVertices));
        assert!(Polygon::new(&many[..16]).is_ok());
        assert_eq!(Polygon::new(&[[0.0, 0.0], [1.0, 0.0], [f64::NAN, 1.0]]), Err(PolygonError::NonFinite));
        assert_eq!(
            Polygon::new(&[[0.0, 0.0], [1.0, 0.0], [1.0, 0.0], [0.0, 1.0]]),
            Err(PolygonError::RepeatedVertex(1))
        );
        // an arrow head: vertex 2 is reflex
        assert_eq!(
            Polygon::new(&[[0.0, 0.0], [2.0, 0.0], [1.0, 0.5], [2.0, 1.0], [0.0, 1.0]]),
            Err(PolygonError::NotConvex(2))
        );
        assert_eq!(Polygon::new(&[[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]]), Err(PolygonError::Degenerate));
        // a pentagram turns left at every corner but winds twice
        let star: [Vec2; 5] = core::array::from_fn(|i| {
            let a = (2 * i) as f64 * core::f64::consts::TAU / 5.0;
            [libm::cos(a), libm::sin(a)]
        });
        assert!(matches!(Polygon::new(&star), Err(PolygonError::NotConvex(_))));
        // collinear vertices on an edge are fine
        let p = Polygon::new(&[[0.0, 0.0], [0.5, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]).unwrap();
        assert_eq!(Shape::Polygon(p).distance([0.5, -2.0]), 2.0);
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(2000))]

        /// Every shape: L, grad L and Hess L w against finite differences at random points of a
        /// box around it, away from the kinks listed in the module docs.
        #[test]
        fn shapes_match_finite_differences(k in 0usize..5, x in -2.5f64..4.5, y in -1.5f64..4.0,
                                           wx in -1.0f64..1.0, wy in -1.0f64..1.0) {
            let shape = shapes()[k];
            proptest::prop_assume!(!near_kink(&shape, [x, y], 1e-4));
            fd_shape(&shape, [x, y], [wx, wy]).map_err(proptest::test_runner::TestCaseError::fail)?;
        }

        /// Points within 0.2 m of a vertex or an end point (the corners).
        #[test]
        fn shapes_match_finite_differences_near_vertices(k in 0usize..4, j in 0usize..5, ang in 0.0f64..core::f64::consts::TAU,
                                                         rad in 1e-3f64..0.2, wx in -1.0f64..1.0, wy in -1.0f64..1.0) {
            let shape = shapes()[k];
            let v = match &shape {
                Shape::Polygon(p) => p.vertices()[j % p.vertices().len()],
                Shape::Segment(s) => if j % 2 == 0 { s.start() } else { s.end() },
                Shape::Circle { center, .. } => *center,
            };
            let z = [v[0] + rad * libm::cos(ang), v[1] + rad * libm::sin(ang)];
            proptest::prop_assume!(!near_kink(&shape, z, 1e-4));
            // near a vertex the Hessian of L jumps across the surface itself (curvature 1/r
            // outside, flat inside): a central difference that straddles it is not a derivative
            proptest::prop_assume!(shape.distance(z).abs() > 1e-4);
            fd_shape(&shape, z, [wx, wy]).map_err(proptest::test_runner::TestCaseError::fail)?;
        }

        /// The bound used to skip obstacles is a lower bound.
        #[test]
        fn lower_bound_is_a_lower_bound(k in 0usize..5, x in -6.0f64..8.0, y in -6.0f64..8.0, lim in 0.0f64..3.0) {
            let shape = shapes()[k];
            let l = shape.distance([x, y]);
            proptest::prop_assert!(shape.distance_lower_bound([x, y]) <= l + 1e-12);
            if shape.surely_beyond([x, y], lim) {
                proptest::prop_assert!(l >= lim - 1e-12);
            }
        }
    }
}
