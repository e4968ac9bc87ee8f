//! The scene of a recording: obstacles with their avoidance and detection regions, the robot's
//! footprint, and the paths, as Foxglove scene entities.
//!
//! Every obstacle kind of wmr (circle, convex polygon, rectangle, wall segment) is a convex
//! *core* (one point, a convex polygon, or the two ends of a segment) grown by a radius (the
//! circle's radius, the wall's half thickness, 0 for a polygon). SPEC S5 measures `d_s` and
//! `d_d` from the obstacle's surface, so the region at surface distance `d` is the core grown
//! by `radius + d`: a rounded convex curve, sampled by [`boundary`]. Being convex, each curve
//! fills as a triangle fan around its centroid.

use wmr_core::Shape;
use wmr_scenario::Scenario;

use crate::foxglove::{
    ArrowPrimitive, Color, CubePrimitive, CylinderPrimitive, LinePrimitive, Pose, SceneEntity, SceneUpdate,
    TextPrimitive, Time, TriangleListPrimitive, Vector3, LINE_LOOP, LINE_STRIP,
};

/// Points per full turn of a rounded corner or circle.
pub const TURN_POINTS: usize = 128;

/// Height of an obstacle's body, m (drawn as a prism; the regions are flat on the ground).
pub const BODY_HEIGHT: f64 = 0.25;

/// The frame every recording is given in: the plane of SPEC S1, z up.
pub const WORLD: &str = "world";
/// The robot's frame: origin at P0, x along the heading.
pub const ROBOT: &str = "robot";

/// Colours as in the report's Fig. 5: detection region, avoidance region, body.
const DETECT: (u8, u8, u8) = (255, 214, 140);
const AVOID: (u8, u8, u8) = (245, 140, 120);
const BODY: (u8, u8, u8) = (85, 85, 85);

/// The frame of moving obstacle `i` (its translation from `world` is `velocity * t`).
pub fn obstacle_frame(i: usize) -> String {
    format!("obstacle_{i}")
}

/// The convex core of `shape` (points counter-clockwise) and the radius it is grown by, m.
fn core(shape: &Shape) -> (Vec<[f64; 2]>, f64) {
    match shape {
        Shape::Circle { center, radius } => (vec![*center], *radius),
        Shape::Polygon(p) => (p.vertices().to_vec(), 0.0),
        Shape::Segment(s) if s.start() == s.end() => (vec![s.start()], s.radius()),
        Shape::Segment(s) => (vec![s.start(), s.end()], s.radius()),
    }
}

/// The curve at surface distance `offset` (m) from `shape`, counter-clockwise, not closed (the
/// last point is not repeated). For a positive total radius it is the core's outline moved out
/// with round corners, at most `2 pi / TURN_POINTS` rad per step; for a zero total radius the
/// core itself (a point, a segment's two ends, a polygon); for a negative one, nothing.
pub fn boundary(shape: &Shape, offset: f64) -> Vec<[f64; 2]> {
    let (pts, radius) = core(shape);
    let r = radius + offset;
    if !r.is_finite() || r < 0.0 {
        return Vec::new();
    }
    if r == 0.0 {
        return pts;
    }
    let n = pts.len();
    let step = std::f64::consts::TAU / TURN_POINTS as f64;
    // the outward normal's angle of the edge from pts[i] to pts[i + 1] (counter-clockwise)
    let normal = |i: usize| {
        let (a, b) = (pts[i % n], pts[(i + 1) % n]);
        (a[0] - b[0]).atan2(b[1] - a[1])
    };
    let mut out = Vec::new();
    for (i, p) in pts.iter().enumerate() {
        // the corner at p turns from the normal of the edge before it to that of the edge after
        let (from, mut to) = if n == 1 { (0.0, std::f64::consts::TAU) } else { (normal(i + n - 1), normal(i)) };
        while to < from {
            to += std::f64::consts::TAU;
        }
        // (the tolerance keeps a half or full turn at exactly its number of steps)
        let steps = if n == 1 { TURN_POINTS } else { ((to - from) / step - 1e-9).ceil().max(0.0) as usize };
        // a full circle does not repeat its first point
        let last = if n == 1 { steps - 1 } else { steps };
        for k in 0..=last {
            let a = if steps == 0 { from } else { from + (to - from) * k as f64 / steps as f64 };
            out.push([p[0] + r * a.cos(), p[1] + r * a.sin()]);
        }
    }
    out
}

fn v3(p: [f64; 2], z: f64) -> Vector3 {
    Vector3::new(p[0], p[1], z)
}

/// The convex curve `pts` filled at height `z` as a fan around its centroid (no triangles for
/// fewer than three points).
fn fill(pts: &[[f64; 2]], z: f64, color: Color) -> Option<TriangleListPrimitive> {
    if pts.len() < 3 {
        return None;
    }
    let n = pts.len();
    let c = pts.iter().fold([0.0; 2], |a, p| [a[0] + p[0] / n as f64, a[1] + p[1] / n as f64]);
    let mut points = vec![v3(c, z)];
    points.extend(pts.iter().map(|p| v3(*p, z)));
    let indices = (0..n as u32).flat_map(|i| [0, i + 1, (i + 1) % n as u32 + 1]).collect();
    Some(TriangleListPrimitive { pose: Pose::at(0.0, 0.0, 0.0), points, color, colors: Vec::new(), indices })
}

/// The convex curve `pts` extruded from the ground to `height`: side walls and a top.
fn prism(pts: &[[f64; 2]], height: f64, color: Color) -> Option<TriangleListPrimitive> {
    let n = pts.len() as u32;
    if n < 2 {
        return None;
    }
    let mut t = fill(pts, height, color).unwrap_or(TriangleListPrimitive {
        pose: Pose::at(0.0, 0.0, 0.0),
        points: Vec::new(),
        color,
        colors: Vec::new(),
        indices: Vec::new(),
    });
    let base = t.points.len() as u32;
    t.points.extend(pts.iter().map(|p| v3(*p, 0.0)));
    t.points.extend(pts.iter().map(|p| v3(*p, height)));
    for i in 0..n {
        let j = (i + 1) % n;
        let (b0, b1, t0, t1) = (base + i, base + j, base + n + i, base + n + j);
        t.indices.extend([b0, b1, t1, b0, t1, t0]);
    }
    Some(t)
}

/// The closed outline `pts` at height `z`, `px` pixels wide.
fn outline(pts: &[[f64; 2]], z: f64, px: f64, color: Color) -> Option<LinePrimitive> {
    let kind = if pts.len() > 2 { LINE_LOOP } else { LINE_STRIP };
    (!pts.is_empty()).then(|| LinePrimitive::new(kind, pts.iter().map(|p| v3(*p, z)).collect(), px, color))
}

/// Which layer of an obstacle an entity draws.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Layer {
    /// The obstacle itself (a prism of [`BODY_HEIGHT`]) and its name.
    Body,
    /// The avoidance region `L <= d_s` (translucent).
    Avoidance,
    /// The detection region `L < d_d` (more translucent).
    Detection,
}

/// One entity per obstacle of `scenario` for `layer`, at `stamp`. A static obstacle is given
/// in `world`; a moving one in its own frame ([`obstacle_frame`]), locked to it, with its
/// geometry as at `t = 0`.
pub fn obstacles(scenario: &Scenario, layer: Layer, stamp: Time) -> SceneUpdate {
    let mut entities = Vec::new();
    for (i, o) in scenario.obstacles.iter().enumerate() {
        let shape = o.shape();
        let (d_s, d_d) = o.radii(&scenario.avoidance);
        let moving = o.velocity() != [0.0; 2];
        let frame = if moving { obstacle_frame(i) } else { WORLD.to_string() };
        let (suffix, offset, z, rgb, alpha) = match layer {
            Layer::Body => ("", 0.0, 0.0, BODY, 1.0),
            Layer::Avoidance => ("/avoidance", d_s, 0.002, AVOID, 0.45),
            Layer::Detection => ("/detection", d_d, 0.001, DETECT, 0.3),
        };
        let mut e = SceneEntity::new(stamp, &frame, format!("obstacle/{i}{suffix}"), moving);
        e.meta("name", o.name());
        e.meta("kind", o.kind());
        e.meta("d_s", d_s);
        e.meta("d_d", d_d);
        let pts = boundary(&shape, offset);
        let solid = Color::rgb8(rgb.0, rgb.1, rgb.2, 1.0);
        if layer == Layer::Body {
            e.triangles.extend(prism(&pts, BODY_HEIGHT, Color::rgb8(rgb.0, rgb.1, rgb.2, alpha)));
            e.lines.extend(outline(&pts, BODY_HEIGHT, 2.0, Color::rgb8(30, 30, 30, 1.0)));
            let (c, _) = shape.bounding_circle();
            e.texts.push(TextPrimitive {
                pose: Pose::at(c[0], c[1], BODY_HEIGHT + 0.15),
                billboard: true,
                font_size: 14.0,
                scale_invariant: true,
                color: Color::rgb8(20, 20, 20, 1.0),
                text: o.name().to_string(),
            });
        } else {
            e.triangles.extend(fill(&pts, z, Color::rgb8(rgb.0, rgb.1, rgb.2, alpha)));
            e.lines.extend(outline(&pts, z, 1.5, solid));
        }
        entities.push(e);
    }
    SceneUpdate { deletions: Vec::new(), entities }
}

/// The robot in its own frame, locked to it: the footprint disc (radius
/// `robot.footprint_radius`), an arrow along the heading, and the two driving wheels at
/// `+-robot.half_track`.
pub fn robot(scenario: &Scenario, stamp: Time) -> SceneUpdate {
    let r = &scenario.robot;
    let mut e = SceneEntity::new(stamp, ROBOT, "robot".into(), true);
    e.meta("footprint_radius", r.footprint_radius);
    e.meta("half_track", r.half_track);
    e.meta("wheel_radius", r.wheel_radius);
    let h = 0.05;
    e.cylinders.push(CylinderPrimitive {
        pose: Pose::at(0.0, 0.0, 0.5 * h),
        size: Vector3::new(2.0 * r.footprint_radius, 2.0 * r.footprint_radius, h),
        bottom_scale: 1.0,
        top_scale: 1.0,
        color: Color::rgb8(31, 119, 180, 0.45),
    });
    let len = r.footprint_radius.max(0.05);
    e.arrows.push(ArrowPrimitive {
        pose: Pose::at(0.0, 0.0, h + 0.01),
        shaft_length: 0.7 * len,
        shaft_diameter: 0.08 * len,
        head_length: 0.3 * len,
        head_diameter: 0.2 * len,
        color: Color::rgb8(20, 60, 120, 1.0),
    });
    for side in [1.0, -1.0] {
        e.cubes.push(CubePrimitive {
            pose: Pose::at(0.0, side * r.half_track, r.wheel_radius),
            size: Vector3::new(2.0 * r.wheel_radius, 0.03, 2.0 * r.wheel_radius),
            color: Color::rgb8(40, 40, 40, 1.0),
        });
    }
    SceneUpdate { deletions: Vec::new(), entities: vec![e] }
}

/// A path through `points` (m) on the ground, as one line entity `id` in `world`.
pub fn path(id: &str, points: &[[f64; 2]], color: Color, stamp: Time) -> SceneUpdate {
    let mut e = SceneEntity::new(stamp, WORLD, id.into(), false);
    e.meta("points", points.len());
    e.lines.push(LinePrimitive::new(LINE_STRIP, points.iter().map(|p| v3(*p, 0.003)).collect(), 2.0, color));
    SceneUpdate { deletions: Vec::new(), entities: vec![e] }
}

#[cfg(test)]
mod tests {
    use super::*;
    use wmr_core::geometry::{Polygon, Segment};

    #[test]
    fn boundaries_lie_at_their_surface_distance() {
        let shapes = [
            Shape::Circle { center: [3.0, 1.8], radius: 0.2 },
            Shape::Circle { center: [0.0, 0.0], radius: 0.0 },
            Shape::Polygon(Polygon::new(&[[0.0, 0.0], [1.0, 0.0], [1.5, 0.8], [0.2, 1.0]]).unwrap()),
            Shape::Polygon(Polygon::rectangle([3.0, 1.0], [0.8, 0.4], 0.5).unwrap()),
            Shape::Segment(Segment::new([-1.0, 0.0], [2.0, 1.0], 0.05)),
            Shape::Segment(Segment::new([-1.0, 0.0], [2.0, 1.0], 0.0)),
        ];
        for s in &shapes {
            for d in [0.3, 0.6] {
                let pts = boundary(s, d);
                assert!(pts.len() >= TURN_POINTS, "{s:?}: {} points", pts.len());
                for p in &pts {
                    assert!((s.distance(*p) - d).abs() < 1e-9, "{s:?} at {d}: L = {}", s.distance(*p));
                }
                // a closed curve without gaps: no step longer than the longest edge plus an arc step
                let max_edge = 3.2;
                for w in pts.windows(2) {
                    assert!(((w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1])) < max_edge);
                }
                // counter-clockwise: positive signed area
                let area: f64 = (0..pts.len())
                    .map(|i| {
                        let (a, b) = (pts[i], pts[(i + 1) % pts.len()]);
                        a[0] * b[1] - a[1] * b[0]
                    })
                    .sum();
                assert!(area > 0.0, "{s:?}");
            }
        }
        // a circle of radius rho + d: its points are exactly that far from the centre, and the
        // first is not repeated
        let c = boundary(&shapes[0], 0.3);
        assert_eq!(c.len(), TURN_POINTS);
        assert!(c.iter().all(|p| ((p[0] - 3.0).hypot(p[1] - 1.8) - 0.5).abs() < 1e-12));
    }

    #[test]
    fn zero_and_negative_radii() {
        let square = Shape::Polygon(Polygon::new(&[[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]).unwrap());
        assert_eq!(boundary(&square, 0.0), vec![[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]);
        assert!(boundary(&square, -0.1).is_empty());
        let wall = Shape::Segment(Segment::new([0.0, 0.0], [2.0, 0.0], 0.0));
        assert_eq!(boundary(&wall, 0.0), vec![[0.0, 0.0], [2.0, 0.0]]);
        let point = Shape::Circle { center: [1.0, 2.0], radius: 0.0 };
        assert_eq!(boundary(&point, 0.0), vec![[1.0, 2.0]]);
        // a square grown by 0.5: its area is 1 + 4 * 0.5 + pi 0.25, to the sampling's accuracy
        let pts = boundary(&square, 0.5);
        let area: f64 = (0..pts.len())
            .map(|i| {
                let (a, b) = (pts[i], pts[(i + 1) % pts.len()]);
                0.5 * (a[0] * b[1] - a[1] * b[0])
            })
            .sum();
        let exact = 1.0 + 2.0 + std::f64::consts::PI * 0.25;
        assert!((area - exact).abs() < 2e-3 * exact, "{area} vs {exact}");
    }

    #[test]
    fn fans_and_prisms_index_their_points() {
        let pts = boundary(&Shape::Circle { center: [0.0, 0.0], radius: 1.0 }, 0.0);
        let f = fill(&pts, 0.0, Color::rgb8(0, 0, 0, 1.0)).unwrap();
        assert_eq!(f.indices.len(), 3 * pts.len());
        assert!(f.indices.iter().all(|&i| (i as usize) < f.points.len()));
        let p = prism(&pts, 0.25, Color::rgb8(0, 0, 0, 1.0)).unwrap();
        assert_eq!(p.indices.len(), 3 * pts.len() + 6 * pts.len());
        assert!(p.indices.iter().all(|&i| (i as usize) < p.points.len()));
        // a wall of no thickness: side walls only
        let wall = prism(&[[0.0, 0.0], [1.0, 0.0]], 0.25, Color::rgb8(0, 0, 0, 1.0)).unwrap();
        assert_eq!(wall.indices.len(), 12);
        assert!(fill(&[[0.0, 0.0], [1.0, 0.0]], 0.0, Color::rgb8(0, 0, 0, 1.0)).is_none());
    }
}
