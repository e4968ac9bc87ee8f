//! Obstacle geometry for figures: the curves at a given distance from an obstacle's surface.
//!
//! SPEC S5 measures the avoidance (`d_s`) and detection (`d_d`) regions from the obstacle's
//! *surface*, so the figure of a region is the curve at surface distance `d_s` (or `d_d`)
//! from the shape, not a circle around a centre. [`outline`] is the one place that knows how
//! to draw each [`Shape`]; a new shape kind needs one new arm there and nothing else in this
//! crate (labels and plot ranges are derived from the outline's points).

use wmr_core::Shape;

/// Number of straight segments used for a full circle (and for the round corners of offset
/// curves).
pub const SEGMENTS: usize = 256;

/// The closed curve at surface distance `offset` (m) from `shape`, as points `(x, y)` in m with
/// the last point equal to the first.
///
/// `offset = 0` is the obstacle's own boundary; `offset = d_s` and `offset = d_d` are the
/// boundaries of its avoidance and detection regions (SPEC S5: `L = d_s`, `L = d_d`).
///
/// - [`Shape::Circle`] of radius `rho`: the circle of radius `rho + offset` around the centre.
///   A point obstacle (`rho + offset = 0`) gives the single point of its centre; a negative
///   total radius (an offset deeper than the shape) gives no points.
///
/// - [`Shape::Polygon`] (convex): its Minkowski sum with a disc of radius `offset`, i.e. the
///   edges moved out by `offset` joined by circular arcs around each vertex (the vertices
///   themselves for `offset = 0`). A negative offset gives no points.
/// - [`Shape::Segment`] of half-thickness `rho`: a stadium, two edges parallel to the segment
///   at `rho + offset` joined by half circles around its end points; a total radius of zero
///   gives the segment itself (there and back), a negative one no points.
pub fn outline(shape: &Shape, offset: f64) -> Vec<(f64, f64)> {
    outline_with(shape, offset, SEGMENTS)
}

/// [`outline`] with `segments` (at least 4) straight pieces per full turn instead of
/// [`SEGMENTS`]: coarser curves for obstacles that are a few pixels across.
pub fn outline_with(shape: &Shape, offset: f64, segments: usize) -> Vec<(f64, f64)> {
    let n = segments.max(4);
    match *shape {
        Shape::Circle { center, radius } => circle_with((center[0], center[1]), radius + offset, n),
        Shape::Polygon(ref p) => polygon_offset(p.vertices(), offset, n),
        Shape::Segment(ref s) => stadium(s.start(), s.end(), s.radius() + offset, n),
    }
}

/// The axis-aligned bounding box `((x_min, x_max), (y_min, y_max))` of the region within
/// surface distance `offset` (m) of `shape`, computed from the shape alone (no outline); `None`
/// when that region is empty or not finite.
pub fn bbox(shape: &Shape, offset: f64) -> Option<((f64, f64), (f64, f64))> {
    let grow = |b: ((f64, f64), (f64, f64)), r: f64| {
        let ((x0, x1), (y0, y1)) = b;
        (r >= 0.0 && r.is_finite()).then_some(((x0 - r, x1 + r), (y0 - r, y1 + r)))
    };
    let pts: Vec<(f64, f64)> = match *shape {
        Shape::Circle { center, .. } => vec![(center[0], center[1])],
        Shape::Polygon(ref p) => p.vertices().iter().map(|v| (v[0], v[1])).collect(),
        Shape::Segment(ref s) => vec![(s.start()[0], s.start()[1]), (s.end()[0], s.end()[1])],
    };
    let r = match *shape {
        Shape::Circle { radius, .. } => radius + offset,
        Shape::Polygon(_) => offset,
        Shape::Segment(ref s) => s.radius() + offset,
    };
    grow(bounds(&pts)?, r)
}

/// Points of the arc of radius `r` around `c` from angle `a0` counter-clockwise to `a1` (rad),
/// both ends included, at most `2 pi / segments` apart.
fn arc(out: &mut Vec<(f64, f64)>, c: [f64; 2], r: f64, a0: f64, a1: f64, segments: usize) {
    let steps = (((a1 - a0) / std::f64::consts::TAU * segments as f64).ceil() as usize).max(1);
    for k in 0..=steps {
        let a = a0 + (a1 - a0) * k as f64 / steps as f64;
        out.push((c[0] + r * a.cos(), c[1] + r * a.sin()));
    }
}

/// The convex polygon `v` (counter-clockwise) pushed out by `offset` with rounded corners.
fn polygon_offset(v: &[[f64; 2]], offset: f64, segments: usize) -> Vec<(f64, f64)> {
    if offset.is_nan() || offset < 0.0 || !offset.is_finite() || v.len() < 3 {
        return Vec::new();
    }
    let n = v.len();
    let normal = |i: usize| {
        let (a, b) = (v[i], v[(i + 1) % n]);
        // the outward normal of a counter-clockwise edge e is (e_y, -e_x)
        (-(b[0] - a[0])).atan2(b[1] - a[1])
    };
    let mut pts = Vec::new();
    for (i, &vi) in v.iter().enumerate() {
        if offset == 0.0 {
            pts.push((vi[0], vi[1]));
            continue;
        }
        // around vertex i: from the outward normal of the edge before it to that of the edge after it
        let a0 = normal((i + n - 1) % n);
        let mut a1 = normal(i);
        while a1 < a0 {
            a1 += std::f64::consts::TAU;
        }
        arc(&mut pts, vi, offset, a0, a1, segments);
    }
    pts.push(pts[0]);
    pts
}

/// The stadium of radius `r` around the segment `a b`.
fn stadium(a: [f64; 2], b: [f64; 2], r: f64, segments: usize) -> Vec<(f64, f64)> {
    if r.is_nan() || r < 0.0 || !r.is_finite() || a == b {
        return circle_with((a[0], a[1]), r, segments);
    }
    if r == 0.0 {
        return vec![(a[0], a[1]), (b[0], b[1]), (a[0], a[1])];
    }
    let along = (b[1] - a[1]).atan2(b[0] - a[0]);
    let half = std::f64::consts::FRAC_PI_2;
    let mut pts = Vec::new();
    // right side a -> b, half circle around b, left side b -> a, half circle around a
    arc(&mut pts, b, r, along - half, along + half, segments);
    arc(&mut pts, a, r, along + half, along + 3.0 * half, segments);
    pts.push(pts[0]);
    pts
}

/// The closed circle of centre `c` and radius `r` (m): [`SEGMENTS`] + 1 points, the last equal to
/// the first. A zero radius gives the centre alone; a negative or non-finite one gives nothing.
pub fn circle(c: (f64, f64), r: f64) -> Vec<(f64, f64)> {
    circle_with(c, r, SEGMENTS)
}

/// [`circle`] with `n` segments.
fn circle_with(c: (f64, f64), r: f64, n: usize) -> Vec<(f64, f64)> {
    if r.is_nan() || r < 0.0 || !r.is_finite() || !c.0.is_finite() || !c.1.is_finite() {
        return Vec::new();
    }
    if r == 0.0 {
        return vec![c];
    }
    let mut pts: Vec<(f64, f64)> = (0..n)
        .map(|i| {
            let a = std::f64::consts::TAU * i as f64 / n as f64;
            (c.0 + r * a.cos(), c.1 + r * a.sin())
        })
        .collect();
    pts.push(pts[0]);
    pts
}

/// The axis-aligned bounding box `((x_min, x_max), (y_min, y_max))` of some points, if any.
pub fn bounds(points: &[(f64, f64)]) -> Option<((f64, f64), (f64, f64))> {
    let mut it = points.iter().filter(|p| p.0.is_finite() && p.1.is_finite());
    let first = it.next()?;
    let init = ((first.0, first.0), (first.1, first.1));
    Some(it.fold(init, |((x0, x1), (y0, y1)), p| ((x0.min(p.0), x1.max(p.0)), (y0.min(p.1), y1.max(p.1)))))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn circle_outline_is_at_surface_distance() {
        let s = Shape::Circle { center: [3.0, 1.8], radius: 0.2 };
        for offset in [0.0, 0.3, 0.6] {
            let pts = outline(&s, offset);
            assert_eq!(pts.len(), SEGMENTS + 1);
            assert_eq!(pts.first(), pts.last());
            for p in &pts {
                // the curve is where the surface distance L equals the offset
                let l = s.distance([p.0, p.1]);
                assert!((l - offset).abs() < 1e-12, "L = {l} at offset {offset}");
            }
        }
    }

    #[test]
    fn polygon_and_segment_outlines_are_at_surface_distance() {
        use wmr_core::geometry::{Polygon, Segment};
        let shapes = [
            Shape::Polygon(Polygon::new(&[[0.0, 0.0], [1.0, 0.0], [1.5, 0.8], [0.2, 1.0]]).unwrap()),
            Shape::Polygon(Polygon::rectangle([3.0, 1.0], [0.8, 0.4], 0.5).unwrap()),
            Shape::Segment(Segment::new([-1.0, 0.0], [2.0, 1.0], 0.05)),
        ];
        for s in &shapes {
            for offset in [0.0, 0.3, 0.6] {
                let pts = outline(s, offset);
                assert!(pts.len() >= 3);
                assert_eq!(pts.first(), pts.last());
                for p in &pts {
                    let l = s.distance([p.0, p.1]);
                    assert!((l - offset).abs() < 1e-9, "L = {l} at offset {offset} for {s:?}");
                }
                // consecutive points are close: the curve has no gaps but its straight edges
                for w in pts.windows(2) {
                    let d = ((w[1].0 - w[0].0).powi(2) + (w[1].1 - w[0].1).powi(2)).sqrt();
                    assert!(d < 3.2 + 1e-9, "{d}");
                }
            }
            assert!(outline(s, -0.01).is_empty() || matches!(s, Shape::Segment(_)));
        }
        // a wall of zero thickness at zero offset is the segment itself
        assert_eq!(outline(&Shape::Segment(Segment::new([0.0, 0.0], [1.0, 0.0], 0.0)), 0.0).len(), 3);
    }

    #[test]
    fn boxes_hold_the_outlines() {
        use wmr_core::geometry::{Polygon, Segment};
        let shapes = [
            Shape::Circle { center: [3.0, 1.8], radius: 0.2 },
            Shape::Polygon(Polygon::new(&[[0.0, 0.0], [1.0, 0.0], [1.5, 0.8], [0.2, 1.0]]).unwrap()),
            Shape::Segment(Segment::new([-1.0, 0.0], [2.0, 1.0], 0.05)),
        ];
        for s in &shapes {
            for offset in [0.0, 0.6] {
                let ((x0, x1), (y0, y1)) = bbox(s, offset).unwrap();
                let ((a0, a1), (b0, b1)) = bounds(&outline(s, offset)).unwrap();
                // the outline is inside the box and touches it (to the curve's resolution)
                let tol = 1e-9 + (0.2 + offset) * (1.0 - (std::f64::consts::PI / SEGMENTS as f64).cos());
                assert!(a0 >= x0 - 1e-12 && a1 <= x1 + 1e-12 && b0 >= y0 - 1e-12 && b1 <= y1 + 1e-12, "{s:?}");
                assert!(a0 - x0 < tol && x1 - a1 < tol && b0 - y0 < tol && y1 - b1 < tol, "{s:?} {offset}");
                // a coarse outline is still at the surface distance at its points
                for p in outline_with(s, offset, 12) {
                    assert!((s.distance([p.0, p.1]) - offset).abs() < 1e-9);
                }
            }
        }
        assert_eq!(bbox(&shapes[0], 0.6), Some(((2.2, 3.8), (1.0, 2.6))));
        assert_eq!(bbox(&shapes[0], -1.0), None);
        assert_eq!(outline_with(&shapes[0], 0.0, 12).len(), 13);
        assert_eq!(outline_with(&shapes[0], 0.0, SEGMENTS), outline(&shapes[0], 0.0));
    }

    #[test]
    fn degenerate_circles() {
        let point = Shape::Circle { center: [1.0, 2.0], radius: 0.0 };
        assert_eq!(outline(&point, 0.0), vec![(1.0, 2.0)]);
        assert_eq!(outline(&point, 0.5).len(), SEGMENTS + 1);
        assert!(outline(&point, -0.1).is_empty());
        assert!(circle((0.0, 0.0), f64::NAN).is_empty());
        assert!(circle((f64::INFINITY, 0.0), 1.0).is_empty());
    }

    #[test]
    fn bounds_skip_non_finite() {
        assert_eq!(bounds(&[]), None);
        assert_eq!(bounds(&[(f64::NAN, 1.0)]), None);
        assert_eq!(bounds(&[(1.0, 5.0), (f64::NAN, 0.0), (-1.0, 2.0)]), Some(((-1.0, 1.0), (2.0, 5.0))));
    }
}
