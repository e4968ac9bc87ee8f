//! The robot's footprint, and the exact distance from a footprint placed at a pose to an
//! obstacle's surface: what the potential, the safety layer and the planners use when the robot
//! is not a point.
//!
//! [`Footprint::Point`] is the paper's model: every distance is from P0 (a circle of
//! `footprint_radius` about P0 only decides, in the simulator, what counts as a collision).
//! [`Footprint::Polygon`] is a convex polygon in the robot's frame (x forward, y to the left)
//! about P0: the distance `L` is then from its edge, so `d_s` and `d_d` count from there.
//!
//! With the robot's heading held, `L` is a function of P0's position `z` only, and this module
//! gives `L`, `grad_z L` and `Hess_z L w` exactly, as [`crate::geometry`] does for a point:
//!
//! - a circle (centre `c`, radius `rho`): `L = dist(c, F(z)) - rho`, `F(z) = z + R F0`;
//!   `dist(c, F(z)) = g(c - z)` with `g` the distance to the rotated footprint, so
//!   `grad_z L = -grad g` and `Hess_z L = Hess g`;
//! - a convex polygon or a wall (a capsule): when apart, the nearest pair of points of two
//!   convex sets has a vertex of one of them, so `L` is the smallest of the distances from the
//!   footprint's vertices to the obstacle and from the obstacle's vertices (a wall's two ends)
//!   to the footprint, each exact with its own gradient and Hessian. When they overlap (a
//!   separating-axis test over both edge sets), `L` is minus the smallest overlap along an axis,
//!   with that axis as the gradient: a collision, pushed out the shortest way.
//!
//! Each answer also carries the **lever**: the footprint's point nearest the obstacle, relative
//! to P0 (world frame), so that the rate of `L` when the robot also turns is
//! `grad L . (z' + omega perp(lever)) - grad L . c'`, which the safety layer uses.

use crate::geometry::{Polygon, Segment, Shape, SurfaceDistance, MAX_VERTICES};
use crate::math::dot;
use crate::Vec2;

/// The robot's footprint (module docs).
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum Footprint {
    /// Distances from P0 (the paper's).
    #[default]
    Point,
    /// A convex polygon in the robot's frame about P0 (m), and its reach: the largest distance
    /// from P0 to it, m. Build it with [`Footprint::polygon`]. (With the crate's `footprint`
    /// feature, on by default; a firmware that leaves it out has point robots only.)
    #[cfg(feature = "footprint")]
    Polygon {
        /// The polygon, m.
        polygon: Polygon,
        /// The largest distance from P0 to the polygon, m.
        reach: f64,
    },
}

/// A footprint placed at a pose: P0 at `z` (m), the polygon rotated by the heading.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Body {
    /// P0, m.
    pub z: Vec2,
    /// The footprint polygon in the world's axes about P0 (rotated, not moved), m; `None` for a point.
    pub rotated: Option<Polygon>,
    /// The largest distance from P0 to the footprint, m (0 for a point).
    pub reach: f64,
}

impl Footprint {
    /// The footprint of the convex polygon `p` (robot frame, about P0, m).
    #[cfg(feature = "footprint")]
    pub fn polygon(p: Polygon) -> Self {
        let reach = p.vertices().iter().map(|v| libm::hypot(v[0], v[1])).fold(0.0, f64::max);
        Footprint::Polygon { polygon: p, reach }
    }

    /// The footprint at position `z` (m) and heading `(sin, cos)`.
    #[inline]
    pub fn place(&self, z: Vec2, sincos: (f64, f64)) -> Body {
        let _ = sincos;
        match self {
            Footprint::Point => Body { z, rotated: None, reach: 0.0 },
            #[cfg(feature = "footprint")]
            Footprint::Polygon { polygon, reach } => Body { z, rotated: Some(polygon.rotated(sincos)), reach: *reach },
        }
    }

    /// The footprint polygon placed at position `z` (m) and heading `(sin, cos)`; `None` for a
    /// point robot, whose distances are from `z` itself.
    #[inline]
    pub fn place_body(&self, z: Vec2, sincos: (f64, f64)) -> Option<Body> {
        let _ = (z, sincos);
        match self {
            Footprint::Point => None,
            #[cfg(feature = "footprint")]
            fp => Some(fp.place(z, sincos)),
        }
    }

    /// The radius of the largest circle about P0 inside the footprint, m (0 for a point): how
    /// near an obstacle may come to P0 whatever the heading.
    pub fn inner_radius(&self) -> f64 {
        match self {
            Footprint::Point => 0.0,
            #[cfg(feature = "footprint")]
            Footprint::Polygon { polygon, .. } => -Shape::Polygon(*polygon).distance([0.0; 2]),
        }
    }

    /// The radius of the smallest circle about P0 that holds the footprint, m (0 for a point).
    pub fn outer_radius(&self) -> f64 {
        match self {
            Footprint::Point => 0.0,
            #[cfg(feature = "footprint")]
            Footprint::Polygon { reach, .. } => *reach,
        }
    }
}

/// The distance from a placed footprint to a surface, with its derivatives in P0's position.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BodyDistance {
    /// `L`, m (negative when they overlap).
    pub l: f64,
    /// `grad_z L` (a unit vector pointing from the obstacle towards the robot).
    pub grad: Vec2,
    /// `Hess_z L w`, in 1/m times the unit of `w`.
    pub hess_w: Vec2,
    /// The footprint's point nearest the obstacle, minus P0, m.
    pub lever: Vec2,
}

impl From<(SurfaceDistance, Vec2)> for BodyDistance {
    fn from((sd, lever): (SurfaceDistance, Vec2)) -> Self {
        Self { l: sd.l, grad: sd.grad, hess_w: sd.hess_w, lever }
    }
}

impl Body {
    /// The distance from this body to `shape` (placed where it is), the Hessian applied to the
    /// velocity `w` of P0 relative to the shape.
    #[inline]
    pub fn distance_to(&self, shape: &Shape, w: Vec2) -> BodyDistance {
        let Some(fp) = &self.rotated else {
            let sd = shape.surface_distance(self.z, w);
            return BodyDistance::from((sd, [0.0; 2]));
        };
        match shape {
            Shape::Circle { center, radius } => self.point_distance(fp, *center, *radius, w),
            Shape::Polygon(p) => self.convex_distance(fp, shape, p.vertices(), 0.0, w),
            Shape::Segment(s) => {
                let ends = [s.start(), s.end()];
                let core = Shape::Segment(Segment::new(s.start(), s.end(), 0.0));
                self.convex_distance(fp, &core, &ends, s.radius(), w)
            }
        }
    }

    /// A point `c` grown by `rho` against the footprint `fp` (rotated, about P0).
    #[inline]
    fn point_distance(&self, fp: &Polygon, c: Vec2, rho: f64, w: Vec2) -> BodyDistance {
        let q = [c[0] - self.z[0], c[1] - self.z[1]];
        let sd = fp.surface_distance(q, w);
        // the footprint's point nearest c: c moved back along the gradient by L (outside), or
        // c itself pushed to the nearest edge (inside)
        let lever = [q[0] - sd.l * sd.grad[0], q[1] - sd.l * sd.grad[1]];
        BodyDistance { l: sd.l - rho, grad: [-sd.grad[0], -sd.grad[1]], hess_w: sd.hess_w, lever }
    }

    /// A convex obstacle (`shape`, whose vertices are `verts`, grown by `rho`) against the
    /// footprint `fp`.
    fn convex_distance(&self, fp: &Polygon, shape: &Shape, verts: &[Vec2], rho: f64, w: Vec2) -> BodyDistance {
        let mut world = [[0.0; 2]; MAX_VERTICES];
        let n = fp.vertices().len().min(MAX_VERTICES);
        for (d, v) in world.iter_mut().zip(fp.vertices()) {
            *d = [self.z[0] + v[0], self.z[1] + v[1]];
        }
        let world = &world[..n];
        if let Some((depth, axis, lever)) = overlap(world, verts, self.z) {
            return BodyDistance { l: -depth - rho, grad: axis, hess_w: [0.0; 2], lever };
        }
        let mut best = BodyDistance { l: f64::INFINITY, ..Default::default() };
        // the footprint's vertices against the obstacle: each moves with z
        for (v, fv) in world.iter().zip(fp.vertices()) {
            let sd = shape.surface_distance(*v, w);
            if sd.l < best.l {
                best = BodyDistance::from((sd, *fv));
            }
        }
        // the obstacle's vertices against the footprint
        for c in verts {
            let d = self.point_distance(fp, *c, 0.0, w);
            if d.l < best.l {
                best = d;
            }
        }
        best.l -= rho;
        best
    }
}

/// The separating-axis test of two convex point sets (counter-clockwise polygons, or a
/// segment's two ends): `None` when some edge normal separates them, else the smallest overlap,
/// its axis oriented from `b` towards `a`, and `a`'s deepest point relative to `z`.
fn overlap(a: &[Vec2], b: &[Vec2], z: Vec2) -> Option<(f64, Vec2, Vec2)> {
    let first = *a.first()?;
    let mut best: Option<(f64, Vec2)> = None;
    for poly in [a, b] {
        // the edges (p_0, p_1), ..., (p_n-1, p_0); a segment's two ends make one edge
        let ends = poly.iter().skip(1).chain(poly.first());
        let edges = if poly.len() == 2 { 1 } else { poly.len() };
        for (p, q) in poly.iter().zip(ends).take(edges) {
            let e = [q[0] - p[0], q[1] - p[1]];
            let len = libm::hypot(e[0], e[1]);
            if len == 0.0 {
                continue;
            }
            let axis = [e[1] / len, -e[0] / len];
            let span = |s: &[Vec2]| {
                s.iter()
                    .map(|v| dot(*v, axis))
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), x| (lo.min(x), hi.max(x)))
            };
            let ((alo, ahi), (blo, bhi)) = (span(a), span(b));
            if ahi <= blo || bhi <= alo {
                return None;
            }
            // push a out along +axis (by bhi - alo) or -axis (by ahi - blo)
            let (depth, dir) =
                if bhi - alo < ahi - blo { (bhi - alo, axis) } else { (ahi - blo, [-axis[0], -axis[1]]) };
            if best.is_none_or(|(d, _)| depth < d) {
                best = Some((depth, dir));
            }
        }
    }
    let (depth, dir) = best?;
    // a's point deepest against dir: the one with the smallest projection
    let deepest = a.iter().copied().fold(first, |m, v| if dot(v, dir) < dot(m, dir) { v } else { m });
    Some((depth, dir, [deepest[0] - z[0], deepest[1] - z[1]]))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Segment;

    fn jackal() -> Footprint {
        Footprint::polygon(Polygon::rectangle([0.0, 0.0], [0.42, 0.33], 0.0).unwrap())
    }

    /// Brute force: the smallest distance from dense samples of the footprint's boundary to the
    /// shape (the boundary of a convex set is where the distance to an outside set is least).
    fn brute(fp: &Footprint, z: Vec2, th: f64, shape: &Shape) -> f64 {
        let Footprint::Polygon { polygon: p, .. } = fp else { return shape.distance(z) };
        let (s, c) = libm::sincos(th);
        let v = p.vertices();
        let mut best = f64::INFINITY;
        for i in 0..v.len() {
            let (a, b) = (v[i], v[(i + 1) % v.len()]);
            for k in 0..=2000 {
                let f = k as f64 / 2000.0;
                let x = [a[0] + f * (b[0] - a[0]), a[1] + f * (b[1] - a[1])];
                let wpt = [z[0] + c * x[0] - s * x[1], z[1] + s * x[0] + c * x[1]];
                best = best.min(shape.distance(wpt));
            }
        }
        best
    }

    fn shapes() -> [Shape; 4] {
        [
            Shape::Circle { center: [1.0, 0.4], radius: 0.2 },
            Shape::Polygon(Polygon::rectangle([0.9, -0.5], [0.4, 0.3], 0.4).unwrap()),
            Shape::Segment(Segment::new([-0.8, 0.9], [1.2, 1.1], 0.05)),
            Shape::Circle { center: [0.0, 1.0], radius: 0.0 },
        ]
    }

    #[test]
    fn matches_brute_force_outside() {
        let fp = jackal();
        for (k, shape) in shapes().iter().enumerate() {
            for j in 0..40 {
                let th = 0.157 * j as f64;
                let z = [0.05 * (j % 7) as f64 - 0.2, 0.03 * (j % 5) as f64 - 0.1];
                let body = fp.place(z, libm::sincos(th));
                let d = body.distance_to(shape, [0.0; 2]);
                let b = brute(&fp, z, th, shape);
                if b > 1e-3 {
                    assert!((d.l - b).abs() < 1e-6, "shape {k} pose {j}: {} vs brute {b}", d.l);
                } else {
                    assert!(d.l < 1e-6, "shape {k} pose {j}: overlap reads {}", d.l);
                }
            }
        }
    }

    #[test]
    fn box_beside_a_wall_hand_values() {
        // the box's left side at y = 0.165, a wall along y = 0.5 of half-thickness 0.05
        let wall = Shape::Segment(Segment::new([-3.0, 0.5], [3.0, 0.5], 0.05));
        let d = jackal().place([0.0, 0.0], (0.0, 1.0)).distance_to(&wall, [0.2, 0.1]);
        assert!((d.l - (0.5 - 0.05 - 0.165)).abs() < 1e-12);
        assert!((d.grad[0]).abs() < 1e-12 && (d.grad[1] + 1.0).abs() < 1e-12);
        assert_eq!(d.hess_w, [0.0; 2]);
        assert!((d.lever[1] - 0.165).abs() < 1e-12);
        // turned by 90 degrees, the long side faces the wall: 0.21 from P0
        let d = jackal().place([0.0, 0.0], (1.0, 0.0)).distance_to(&wall, [0.0; 2]);
        assert!((d.l - (0.45 - 0.21)).abs() < 1e-12);
        // a point robot sees the wall from P0
        let d = Footprint::Point.place([0.0, 0.0], (0.0, 1.0)).distance_to(&wall, [0.0; 2]);
        assert!((d.l - 0.45).abs() < 1e-12);
    }

    #[test]
    fn overlap_is_negative_and_pushes_out() {
        let fp = jackal();
        let post = Shape::Circle { center: [0.15, 0.0], radius: 0.1 };
        let d = fp.place([0.0, 0.0], (0.0, 1.0)).distance_to(&post, [0.0; 2]);
        // the centre is 0.06 inside the front edge, the post reaches 0.1 further
        assert!((d.l - (-0.06 - 0.1)).abs() < 1e-12, "{}", d.l);
        assert!((d.grad[0] + 1.0).abs() < 1e-12);
        let block = Shape::Polygon(Polygon::rectangle([0.3, 0.0], [0.2, 0.2], 0.0).unwrap());
        let d = fp.place([0.0, 0.0], (0.0, 1.0)).distance_to(&block, [0.0; 2]);
        assert!((d.l - -0.01).abs() < 1e-12, "{}", d.l);
        assert!((d.grad[0] + 1.0).abs() < 1e-12, "{:?}", d.grad);
    }

    fn fd(fp: &Footprint, shape: &Shape, z: Vec2, th: f64, w: Vec2) {
        let sc = libm::sincos(th);
        let l = |p: Vec2| fp.place(p, sc).distance_to(shape, [0.0; 2]);
        let d = fp.place(z, sc).distance_to(shape, w);
        let h = 1e-6;
        for i in 0..2 {
            let (mut zp, mut zm) = (z, z);
            zp[i] += h;
            zm[i] -= h;
            let g = (l(zp).l - l(zm).l) / (2.0 * h);
            assert!((g - d.grad[i]).abs() < 1e-5, "grad[{i}] at {z:?} {th}: fd {g} vs {}", d.grad[i]);
        }
        let zp = [z[0] + h * w[0], z[1] + h * w[1]];
        let zm = [z[0] - h * w[0], z[1] - h * w[1]];
        let hv = [(l(zp).grad[0] - l(zm).grad[0]) / (2.0 * h), (l(zp).grad[1] - l(zm).grad[1]) / (2.0 * h)];
        let size = 1.0 + libm::hypot(hv[0], hv[1]);
        for (i, (fd, got)) in hv.iter().zip(d.hess_w).enumerate() {
            assert!((fd - got).abs() < 1e-4 * size, "hess[{i}] at {z:?} {th}: fd {fd} vs {got}");
        }
    }

    proptest::proptest! {
        #[test]
        fn derivatives_match_finite_differences(k in 0usize..4, x in -0.5f64..0.5, y in -0.4f64..0.3,
                                                 th in 0.0f64..core::f64::consts::TAU, wx in -1.0f64..1.0, wy in -1.0f64..1.0) {
            let fp = jackal();
            let shape = shapes()[k];
            let d = fp.place([x, y], libm::sincos(th)).distance_to(&shape, [0.0; 2]);
            // away from contact and from the switches between nearest features
            proptest::prop_assume!(d.l > 0.02);
            let probe = |p: Vec2| fp.place(p, libm::sincos(th)).distance_to(&shape, [0.0; 2]);
            let e = 1e-4;
            let smooth = [[e, 0.0], [-e, 0.0], [0.0, e], [0.0, -e]].iter().all(|o| {
                let q = probe([x + o[0], y + o[1]]);
                (q.grad[0] - d.grad[0]).abs() + (q.grad[1] - d.grad[1]).abs() < 0.05
            });
            proptest::prop_assume!(smooth);
            fd(&fp, &shape, [x, y], th, [wx, wy]);
        }
    }
}
