//! Ray casting: where a ray first meets a shape, exactly (up to rounding), for the simulator's
//! lidar and for anything else that needs a line of sight.
//!
//! A ray is `origin + t dir`, `t >= 0`, with `dir` a unit vector, so `t` is a distance (m).
//! Every shape is a closed convex set or, for a wall, a union of closed convex sets, so the
//! first point of the ray in it is the smallest `t` of each part's entry:
//!
//! - [`Shape::Circle`]: the smaller root of `|o + t d - c|^2 = rho^2`, computed as
//!   `c / (-b + sqrt(D))` (`b = (o - c) . d`, `c = |o - c|^2 - rho^2`, `D = rho^2 - |p|^2`
//!   with `p` the part of `o - c` across the ray), which has no cancellation when the ray comes
//!   from afar; a ray that only touches the circle (`D = 0`) meets it.
//! - [`Shape::Polygon`] (convex, counter-clockwise): the ray clipped against each edge's
//!   half-plane (Cyrus and Beck): edges the ray enters raise the entry, edges it leaves lower the
//!   exit; it meets the polygon if the entry is not past the exit.
//! - [`Shape::Segment`] (a capsule of half-thickness `rho` around `a b`): the union of the
//!   rectangle `[a, b] x [-rho, rho]` (clipped as a polygon, in the segment's frame) and the two
//!   end discs; the first of their entries.
//!
//! An origin inside (or on the surface of) the shape gives `Some(0.0)`. Nothing allocates, and
//! no input panics: a NaN anywhere gives `None`, as does a negative or NaN `max`.
//!
//! ```
//! use wmr_core::Shape;
//! let disc = Shape::Circle { center: [5.0, 0.0], radius: 1.0 };
//! assert_eq!(disc.ray_cast([0.0, 0.0], [1.0, 0.0], 30.0), Some(4.0));
//! assert_eq!(disc.ray_cast([0.0, 0.0], [-1.0, 0.0], 30.0), None);
//! assert_eq!(disc.ray_cast([0.0, 0.0], [1.0, 0.0], 3.5), None); // beyond max
//! assert_eq!(disc.ray_cast([5.5, 0.0], [1.0, 0.0], 30.0), Some(0.0)); // inside
//! ```

use crate::geometry::{Polygon, Segment, Shape};
use crate::math::dot;
use crate::Vec2;

/// `Some(t)` if `0 <= t <= max` (false for NaN).
#[inline]
fn accept(t: f64, max: f64) -> Option<f64> {
    (t >= 0.0 && t <= max).then_some(t)
}

/// The first `t` in `[0, max]` (m) where the ray `o + t d` (`d` a unit vector) is within `r`
/// (m) of `c` (m): [`Shape::ray_cast`] of a [`Shape::Circle`], the same arithmetic, for callers
/// that hold a circle's centre and radius and have checked that `o` and `d` are finite.
#[inline]
pub fn circle(o: Vec2, d: Vec2, c: Vec2, r: f64, max: f64) -> Option<f64> {
    CircleRays::new(o, c, r).cast(d, max)
}

/// Rays from one origin against one circle: what does not depend on the direction, computed
/// once. [`cast`](Self::cast) gives exactly what [`circle`] gives (the same operations in the same
/// order), so a fan of beams can share the work.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CircleRays {
    /// `o - c`, m.
    oc: Vec2,
    /// `|o - c|^2 - r^2`, m^2 (`<= 0`: the origin is inside).
    cc: f64,
    /// `r^2`, m^2.
    r2: f64,
}

impl CircleRays {
    /// Rays from `o` (m) against the circle of centre `c` (m) and radius `r` (m).
    #[inline]
    pub fn new(o: Vec2, c: Vec2, r: f64) -> Self {
        let oc = [o[0] - c[0], o[1] - c[1]];
        let r2 = r * r;
        Self { oc, cc: dot(oc, oc) - r2, r2 }
    }

    /// The first `t` in `[0, max]` (m) along the unit direction `d` where the ray meets the
    /// circle ([`circle`]).
    #[inline]
    pub fn cast(&self, d: Vec2, max: f64) -> Option<f64> {
        let (oc, cc) = (self.oc, self.cc);
        if cc <= 0.0 {
            // inside or on the circle
            return accept(0.0, max);
        }
        let b = dot(oc, d);
        if b.is_nan() || b >= 0.0 {
            // outside and not moving towards the centre (or NaN)
            return None;
        }
        let p = [oc[0] - b * d[0], oc[1] - b * d[1]];
        let disc = self.r2 - dot(p, p);
        if disc.is_nan() || disc < 0.0 {
            return None;
        }
        accept(cc / (libm::sqrt(disc) - b), max)
    }
}

/// Clip `[t0, t1]` to where `o + t d` is within `[lo, hi]` along one axis (`o`, `d` the
/// ray's coordinate and rate along it). `None` when nothing is left.
#[inline]
fn slab(o: f64, d: f64, lo: f64, hi: f64, (t0, t1): (f64, f64)) -> Option<(f64, f64)> {
    if d == 0.0 {
        return (o >= lo && o <= hi).then_some((t0, t1));
    }
    let (ta, tb) = ((lo - o) / d, (hi - o) / d);
    let (ta, tb) = if ta <= tb { (ta, tb) } else { (tb, ta) };
    let (t0, t1) = (t0.max(ta), t1.min(tb));
    // (NaN fails here: a NaN coordinate gives no interval)
    (t0 <= t1).then_some((t0, t1))
}

impl Polygon {
    /// The first `t` in `[0, max]` where the ray meets the polygon (module docs).
    fn ray_cast(&self, o: Vec2, d: Vec2, max: f64) -> Option<f64> {
        let verts = self.vertices();
        let ends = verts.iter().skip(1).chain(verts.first());
        let (mut t0, mut t1) = (0.0, max);
        for (a, b) in verts.iter().zip(ends) {
            // the outward normal of a counter-clockwise edge, not normalised: `num > 0` outside
            let n = [b[1] - a[1], a[0] - b[0]];
            let num = n[0] * (o[0] - a[0]) + n[1] * (o[1] - a[1]);
            let den = dot(n, d);
            if den == 0.0 {
                // parallel to the edge: never crosses its line
                if num.is_nan() || num > 0.0 {
                    return None;
                }
                continue;
            }
            let t = -num / den;
            if den < 0.0 {
                t0 = f64::max(t0, t);
            } else {
                t1 = f64::min(t1, t);
            }
            if t0.is_nan() || t1.is_nan() || t0 > t1 {
                return None;
            }
        }
        accept(t0, max)
    }
}

impl Segment {
    /// The first `t` in `[0, max]` where the ray meets the capsule (module docs).
    fn ray_cast(&self, o: Vec2, d: Vec2, max: f64) -> Option<f64> {
        let (a, b, r) = (self.start(), self.end(), self.radius());
        let caps = match (circle(o, d, a, r, max), circle(o, d, b, r, max)) {
            (Some(x), Some(y)) => Some(x.min(y)),
            (x, y) => x.or(y),
        };
        let e = [b[0] - a[0], b[1] - a[1]];
        let len2 = dot(e, e);
        if len2.is_nan() || len2 <= 0.0 {
            // a disc
            return caps;
        }
        // the rectangle in the frame (along e, across e), both axes scaled by |e|
        let q = [o[0] - a[0], o[1] - a[1]];
        let (u, du) = (dot(q, e), dot(d, e));
        let (w, dw) = (e[0] * q[1] - e[1] * q[0], e[0] * d[1] - e[1] * d[0]);
        let half = r * libm::sqrt(len2);
        let side = slab(u, du, 0.0, len2, (0.0, max))
            .and_then(|span| slab(w, dw, -half, half, span))
            .and_then(|(t0, _)| accept(t0, max));
        match (side, caps) {
            (Some(x), Some(y)) => Some(x.min(y)),
            (x, y) => x.or(y),
        }
    }
}

impl Shape {
    /// The distance `t` (m) along the ray `origin + t dir` (`dir` a unit vector) to the first
    /// point of the shape, if it is within `[0, max]` (m); `Some(0.0)` when `origin` is inside
    /// the shape or on its surface (module docs). Exact up to rounding; no allocation.
    #[inline]
    pub fn ray_cast(&self, origin: Vec2, dir: Vec2, max: f64) -> Option<f64> {
        if !(origin[0].is_finite() && origin[1].is_finite() && dir[0].is_finite() && dir[1].is_finite()) {
            return None;
        }
        match self {
            Shape::Circle { center, radius } => circle(origin, dir, *center, *radius, max),
            Shape::Polygon(p) => p.ray_cast(origin, dir, max),
            Shape::Segment(s) => s.ray_cast(origin, dir, max),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::tests::{shapes, unit_square};

    const SQ2: f64 = core::f64::consts::SQRT_2;

    #[test]
    fn circle_hand_values() {
        let c = Shape::Circle { center: [5.0, 0.0], radius: 1.0 };
        assert_eq!(c.ray_cast([0.0, 0.0], [1.0, 0.0], 30.0), Some(4.0));
        // a 3-4-5 triangle: the centre is 5 m along (0.6, 0.8)
        let c2 = Shape::Circle { center: [3.0, 4.0], radius: 1.0 };
        let t = c2.ray_cast([0.0, 0.0], [0.6, 0.8], 30.0).unwrap();
        assert!((t - 4.0).abs() < 1e-15, "{t}");
        // a ray that touches the circle at (5, 1) meets it 5 m away; one just beside misses
        assert_eq!(Shape::Circle { center: [5.0, 1.0], radius: 1.0 }.ray_cast([0.0, 0.0], [1.0, 0.0], 30.0), Some(5.0));
        assert_eq!(
            Shape::Circle { center: [5.0, 1.0 + 1e-9], radius: 1.0 }.ray_cast([0.0, 0.0], [1.0, 0.0], 30.0),
            None
        );
        // behind, beyond max, inside, on the surface
        assert_eq!(c.ray_cast([0.0, 0.0], [-1.0, 0.0], 30.0), None);
        assert_eq!(c.ray_cast([0.0, 0.0], [1.0, 0.0], 3.999), None);
        assert_eq!(c.ray_cast([0.0, 0.0], [1.0, 0.0], 4.0), Some(4.0));
        assert_eq!(c.ray_cast([5.2, 0.3], [0.0, 1.0], 30.0), Some(0.0));
        assert_eq!(c.ray_cast([4.0, 0.0], [-1.0, 0.0], 30.0), Some(0.0));
        // a point obstacle is met only by a ray through it
        let p = Shape::Circle { center: [0.0, 3.0], radius: 0.0 };
        assert_eq!(p.ray_cast([0.0, 0.0], [0.0, 1.0], 30.0), Some(3.0));
        assert_eq!(p.ray_cast([0.0, 0.0], [0.6, 0.8], 30.0), None);
    }

    #[test]
    fn polygon_hand_values() {
        let sq = Shape::Polygon(unit_square());
        assert_eq!(sq.ray_cast([-1.0, 0.5], [1.0, 0.0], 30.0), Some(1.0));
        assert_eq!(sq.ray_cast([0.5, 3.0], [0.0, -1.0], 30.0), Some(2.0));
        assert_eq!(sq.ray_cast([0.5, 0.5], [1.0, 0.0], 30.0), Some(0.0));
        assert_eq!(sq.ray_cast([2.0, 0.5], [1.0, 0.0], 30.0), None);
        assert_eq!(sq.ray_cast([-1.0, 0.5], [1.0, 0.0], 0.5), None);
        // through the corner (0, 0) from (-1, -1)
        let t = sq.ray_cast([-1.0, -1.0], [1.0 / SQ2, 1.0 / SQ2], 30.0).unwrap();
        assert!((t - SQ2).abs() < 1e-15, "{t}");
        // along the line of an edge (y = 1): the closed square is met at its corner (0, 1)
        assert_eq!(sq.ray_cast([-2.0, 1.0], [1.0, 0.0], 30.0), Some(2.0));
        // parallel to an edge, outside it
        assert_eq!(sq.ray_cast([-2.0, 1.5], [1.0, 0.0], 30.0), None);
        // a rotated rectangle: 2 x 1 centred at (5, 0), turned by 90 degrees: 1 wide in x
        let r = Shape::Polygon(Polygon::rectangle([5.0, 0.0], [2.0, 1.0], core::f64::consts::FRAC_PI_2).unwrap());
        let t = r.ray_cast([0.0, 0.0], [1.0, 0.0], 30.0).unwrap();
        assert!((t - 4.5).abs() < 1e-12, "{t}");
    }

    #[test]
    fn segment_hand_values() {
        let w = Shape::Segment(Segment::new([0.0, 0.0], [4.0, 0.0], 0.1));
        // beside the segment: its flat side
        let t = w.ray_cast([2.0, 1.0], [0.0, -1.0], 30.0).unwrap();
        assert!((t - 0.9).abs() < 1e-15, "{t}");
        let t = w.ray_cast([2.0, -1.0], [0.0, 1.0], 30.0).unwrap();
        assert!((t - 0.9).abs() < 1e-15, "{t}");
        // head-on into the end cap at a
        let t = w.ray_cast([-1.0, 0.0], [1.0, 0.0], 30.0).unwrap();
        assert!((t - 0.9).abs() < 1e-15, "{t}");
        // into the cap at b, 5 cm off the axis: x = 4 + sqrt(0.1^2 - 0.05^2)
        let t = w.ray_cast([6.0, 0.05], [-1.0, 0.0], 30.0).unwrap();
        assert!((t - (2.0 - 0.0075f64.sqrt())).abs() < 1e-15, "{t}");
        // past the end cap, inside, behind
        assert_eq!(w.ray_cast([4.2, 1.0], [0.0, -1.0], 30.0), None);
        assert_eq!(w.ray_cast([1.0, 0.05], [0.0, 1.0], 30.0), Some(0.0));
        assert_eq!(w.ray_cast([2.0, 1.0], [0.0, 1.0], 30.0), None);
        // a diagonal wall of no thickness, crossed at (1, 1)
        let line = Shape::Segment(Segment::new([0.0, 0.0], [2.0, 2.0], 0.0));
        let t = line.ray_cast([1.0, 3.0], [0.0, -1.0], 30.0).unwrap();
        assert!((t - 2.0).abs() < 1e-15, "{t}");
        // along it: met at its end
        let t = line.ray_cast([-1.0, -1.0], [1.0 / SQ2, 1.0 / SQ2], 30.0).unwrap();
        assert!((t - SQ2).abs() < 1e-15, "{t}");
        // a segment of no length is a disc
        let dot_ = Shape::Segment(Segment::new([3.0, 0.0], [3.0, 0.0], 0.5));
        assert_eq!(dot_.ray_cast([0.0, 0.0], [1.0, 0.0], 30.0), Some(2.5));
    }

    #[test]
    fn bad_numbers_give_none() {
        for s in shapes().iter().chain(&[Shape::Circle { center: [1.0, 1.0], radius: 0.3 }]) {
            assert_eq!(s.ray_cast([f64::NAN, 0.0], [1.0, 0.0], 30.0), None, "{s:?}");
            assert_eq!(s.ray_cast([-5.0, 0.7], [f64::NAN, 0.0], 30.0), None, "{s:?}");
            assert_eq!(s.ray_cast([-5.0, 0.7], [1.0, 0.0], f64::NAN), None, "{s:?}");
            assert_eq!(s.ray_cast([-5.0, 0.7], [1.0, 0.0], -1.0), None, "{s:?}");
            // infinite max: only a hit, never inf
            if let Some(t) = s.ray_cast([-5.0, 0.7], [1.0, 0.0], f64::INFINITY) {
                assert!(t.is_finite());
            }
        }
    }

    /// What bisection on `L` along the ray says: `L(t) = distance(o + t d)` is convex in `t`
    /// (the signed distance of a convex set is convex; a capsule is one), so its minimum over
    /// `[0, max]` is found by golden-section search, and the first crossing of zero, if the
    /// minimum is below it, by bisection between 0 and the minimum.
    struct Oracle {
        /// `min L` over `[0, max]` and where.
        min: (f64, f64),
        /// The first `t` with `L(t) = 0`, if `L(0) > 0 >= min L`.
        crossing: Option<f64>,
    }

    fn oracle(s: &Shape, o: Vec2, d: Vec2, max: f64) -> Oracle {
        let f = |t: f64| s.distance([o[0] + t * d[0], o[1] + t * d[1]]);
        let (mut lo, mut hi) = (0.0, max);
        let g = 0.5 * (5f64.sqrt() - 1.0);
        for _ in 0..200 {
            let (m1, m2) = (hi - g * (hi - lo), lo + g * (hi - lo));
            if f(m1) <= f(m2) {
                hi = m2;
            } else {
                lo = m1;
            }
        }
        let tm = 0.5 * (lo + hi);
        let min = [(f(0.0), 0.0), (f(tm), tm), (f(max), max)].into_iter().fold((f64::INFINITY, 0.0), |a, b| {
            if b.0 < a.0 {
                b
            } else {
                a
            }
        });
        let crossing = (f(0.0) > 0.0 && min.0 <= 0.0).then(|| {
            let (mut a, mut b) = (0.0, min.1);
            for _ in 0..200 {
                let m = 0.5 * (a + b);
                if f(m) > 0.0 {
                    a = m;
                } else {
                    b = m;
                }
            }
            b
        });
        Oracle { min, crossing }
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(3000))]

        /// Every shape of the geometry tests and discs: the cast against bisection on `L`.
        #[test]
        fn ray_cast_matches_bisection_on_the_distance(k in 0usize..7, x in -4.0f64..6.0, y in -3.0f64..6.0,
                                                       ang in 0.0f64..core::f64::consts::TAU, max in 0.1f64..12.0) {
            let extra = [Shape::Circle { center: [1.0, 1.0], radius: 0.6 }, Shape::Circle { center: [0.3, 2.0], radius: 0.075 }];
            let s = if k < 5 { shapes()[k] } else { extra[k - 5] };
            let (o, d) = ([x, y], [libm::cos(ang), libm::sin(ang)]);
            let l0 = s.distance(o);
            // on the surface the answer turns on rounding
            proptest::prop_assume!(l0.abs() > 1e-9);
            let got = s.ray_cast(o, d, max);
            if l0 < 0.0 {
                proptest::prop_assert_eq!(got, Some(0.0));
                return Ok(());
            }
            let or = oracle(&s, o, d, max);
            match (got, or.crossing) {
                (Some(t), Some(tb)) => {
                    proptest::prop_assert!(t <= max);
                    proptest::prop_assert!(s.distance([o[0] + t * d[0], o[1] + t * d[1]]).abs() < 1e-9, "L at the hit");
                    // a ray that grazes the shape crosses zero where L is flat: compare only clear crossings
                    if or.min.0 < -1e-6 {
                        proptest::prop_assert!((t - tb).abs() < 1e-7, "cast {} vs bisection {}", t, tb);
                    }
                }
                (None, Some(tb)) => {
                    // only a graze, or a crossing at max itself, may be missed
                    proptest::prop_assert!(or.min.0 > -1e-9 || (tb - max).abs() < 1e-9, "missed the crossing at {} (min L {})", tb, or.min.0);
                }
                (Some(t), None) => {
                    // only a graze may be hit where bisection sees none
                    proptest::prop_assert!(or.min.0 < 1e-9, "hit at {} but min L is {}", t, or.min.0);
                    proptest::prop_assert!(s.distance([o[0] + t * d[0], o[1] + t * d[1]]).abs() < 1e-9);
                }
                (None, None) => {}
            }
        }

        /// Rays aimed at a point inside the shape (between its bounding circle's centre and a
        /// vertex or an end) always hit it, no farther than that point.
        #[test]
        fn rays_aimed_inside_hit(k in 0usize..5, j in 0usize..5, ang in 0.0f64..core::f64::consts::TAU,
                                 dist in 0.2f64..8.0, u in 0.0f64..0.99) {
            let s = shapes()[k];
            let (c, r) = s.bounding_circle();
            let p = match &s {
                Shape::Polygon(p) => p.vertices()[j % p.vertices().len()],
                Shape::Segment(w) => if j % 2 == 0 { w.start() } else { w.end() },
                Shape::Circle { center, .. } => *center,
            };
            let target = [c[0] + u * (p[0] - c[0]), c[1] + u * (p[1] - c[1])];
            proptest::prop_assert!(s.distance(target) < 0.0);
            let o = [c[0] + (r + dist) * libm::cos(ang), c[1] + (r + dist) * libm::sin(ang)];
            let to = [target[0] - o[0], target[1] - o[1]];
            let len = libm::sqrt(dot(to, to));
            let d = [to[0] / len, to[1] / len];
            let t = s.ray_cast(o, d, 100.0);
            proptest::prop_assert!(t.is_some_and(|t| t <= len + 1e-12 && t > 0.0), "{:?} for a target {} away", t, len);
        }
    }
}
