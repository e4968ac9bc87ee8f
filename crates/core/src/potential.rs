//! Obstacles and the avoidance potential (SPEC S5, paper eq. 6-7).
//!
//! Each obstacle contributes `V_j(z) = (min{0, (L^2 - d_d^2) / (L^2 - d_s^2)})^2`, where `L` is
//! the distance from P0 to the obstacle's *surface*. The potential is written as a profile
//! `V(L)` composed with the shape's distance `L(z)`, so every shape needs only `L`, `grad L`
//! and `Hess L w`:
//!
//! ```text
//! grad V   = V'(L) grad L
//! Hess V w = V''(L) (grad L . w) grad L + V'(L) Hess L w
//! ```
//!
//! Erratum (S5): the literal formula is zero for `L < d_s`, the very region it must keep the
//! robot out of. Here the profile is continued below `L_c = d_s + 1e-3 (d_d - d_s)` by its
//! tangent (`V'` held at `V'(L_c)`, `V'' = 0`), so the repulsion never vanishes and never
//! becomes infinite; the region `L <= d_s` is flagged in [`PotentialEval::violated`] so that
//! the simulator can report it. The paper scenario never comes near `L_c`.
//!
//! # Many obstacles, moving obstacles
//!
//! [`Obstacle::accumulate`] first compares the squared distance to the shape's bounding
//! circle with `(R + d_d)^2`, so an obstacle farther than its detection radius costs a few
//! flops and no square root. A moving obstacle translates at a constant velocity `c'`; its
//! potential at time `t` is the static one evaluated at `z - c' t`, and
//! `d/dt grad V = Hess V (z' - c')`, which is what [`PotentialEval::hess_w`] carries when the
//! caller passes `w = z'`.

use crate::footprint::Body;
use crate::geometry::{Shape, SurfaceDistance};
use crate::math::dot;
use crate::Vec2;

/// Radii of the avoidance and detection regions, measured from the obstacle's surface (S5).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Avoidance {
    /// Avoidance radius `d_s`, m (`0 < d_s < d_d`). Paper: 0.30.
    pub d_s: f64,
    /// Detection radius `d_d`, m: the potential is zero for `L >= d_d`. Paper: 0.60.
    pub d_d: f64,
}

impl Default for Avoidance {
    fn default() -> Self {
        Self { d_s: 0.30, d_d: 0.60 }
    }
}

/// The potential profile as a function of the surface distance.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Profile {
    /// `V(L)`, dimensionless.
    pub value: f64,
    /// `dV/dL`, 1/m.
    pub d1: f64,
    /// `d^2V/dL^2`, 1/m^2.
    pub d2: f64,
}

impl Avoidance {
    /// The distance below which the profile is continued linearly (see the module docs), m.
    #[inline]
    pub fn continuation_distance(&self) -> f64 {
        self.d_s + 1e-3 * (self.d_d - self.d_s)
    }

    /// `V(L)` and its first two derivatives with respect to `L`.
    #[inline]
    pub fn profile(&self, l: f64) -> Profile {
        if l >= self.d_d {
            return Profile::default();
        }
        let lc = self.continuation_distance();
        if l < lc {
            let p = self.profile_band(lc);
            return Profile { value: p.value + p.d1 * (l - lc), d1: p.d1, d2: 0.0 };
        }
        self.profile_band(l)
    }

    /// The literal S5 formula, valid for `d_s < L < d_d`.
    #[inline]
    fn profile_band(&self, l: f64) -> Profile {
        let s = l * l;
        let ds2 = self.d_s * self.d_s;
        let a = self.d_d * self.d_d - ds2;
        let den = s - ds2;
        let r = (s - self.d_d * self.d_d) / den; // R(s) < 0 in the band
        let r1 = a / (den * den); // R'(s)
        let r2 = -2.0 * r1 / den; // R''(s)
        let v_s = 2.0 * r * r1;
        let v_ss = 2.0 * (r1 * r1 + r * r2);
        Profile { value: r * r, d1: v_s * 2.0 * l, d2: v_ss * 4.0 * s + 2.0 * v_s }
    }
}

/// An obstacle: its shape (at `t = 0`), its avoidance/detection radii, and its motion: a
/// constant velocity (zero for a static obstacle), straight on or back and forth.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Obstacle {
    /// Geometry at `t = 0`.
    pub shape: Shape,
    /// Avoidance (`d_s`) and detection (`d_d`) radii.
    pub avoidance: Avoidance,
    /// Velocity `c'` of the whole shape, m/s: at time `t` the shape is moved by `c' t` (or, going
    /// back and forth, by `c' s(t)`, see [`turn_back_every`](Self::turn_back_every)).
    pub velocity: Vec2,
    /// Back and forth: the obstacle turns back every `T` seconds, so that it is moved by
    /// `c' s(t)` with `s` the triangle wave of slope `+-1` between 0 and `T` (period `2 T`), s.
    /// `0`: it goes straight on for ever.
    pub turn_back_every: f64,
}

/// One evaluation of the total potential at a point.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PotentialEval {
    /// `V`, dimensionless.
    pub value: f64,
    /// `grad V`, 1/m.
    pub grad: Vec2,
    /// `Hess V (w - c')` summed over obstacles, 1/m^2 times the unit of `w`: for static
    /// obstacles `Hess V w`; with `w = z'` it is the exact time derivative of `grad V` along
    /// the motion, moving obstacles included.
    pub hess_w: Vec2,
    /// True if some obstacle has `L <= d_s` (the avoidance region is entered, S5).
    pub violated: bool,
    /// True if some obstacle has `L < d_d` (the robot is in a detection region).
    pub in_detection: bool,
}

impl Obstacle {
    /// A static obstacle.
    pub fn new(shape: Shape, avoidance: Avoidance) -> Self {
        Self { shape, avoidance, velocity: [0.0; 2], turn_back_every: 0.0 }
    }

    /// How far along its velocity the obstacle has gone at time `t` (s), and which way it goes
    /// now: `(t, 1)` straight on; `(s(t), +-1)` back and forth (the field's docs).
    #[inline]
    fn travel(&self, t: f64) -> (f64, f64) {
        let period = self.turn_back_every;
        if period <= 0.0 {
            return (t, 1.0);
        }
        // t modulo the period 2 T (libm's fmod has panicking branches; the control step has none)
        let u = t - 2.0 * period * libm::floor(t / (2.0 * period));
        if u <= period {
            (u, 1.0)
        } else {
            (2.0 * period - u, -1.0)
        }
    }

    /// The obstacle's velocity at time `t`, m/s.
    #[inline]
    pub fn velocity_at(&self, t: f64) -> Vec2 {
        let (_, dir) = self.travel(t);
        [dir * self.velocity[0], dir * self.velocity[1]]
    }

    /// True if the obstacle's velocity is `+0.0` in both components (a static obstacle), tested
    /// on the bits: then `z - c' t = z` and `w - c' = w` exactly, with no arithmetic.
    #[inline]
    fn is_static(&self) -> bool {
        (self.velocity[0].to_bits() | self.velocity[1].to_bits()) == 0
    }

    /// The point `z` in the frame of the shape at `t = 0`: `z - c' t` (or `z - c' s(t)`).
    #[inline]
    fn local(&self, z: Vec2, t: f64) -> Vec2 {
        // for a static obstacle and a finite t >= +0, c' t = +0.0 and z - (+0.0) = z
        if self.is_static() && t.to_bits() < f64::INFINITY.to_bits() {
            return z;
        }
        let (s, _) = self.travel(t);
        [z[0] - self.velocity[0] * s, z[1] - self.velocity[1] * s]
    }

    /// The shape where it is at time `t` (s).
    pub fn shape_at(&self, t: f64) -> Shape {
        if self.velocity == [0.0; 2] {
            self.shape
        } else {
            let (s, _) = self.travel(t);
            self.shape.translated([self.velocity[0] * s, self.velocity[1] * s])
        }
    }

    /// The surface distance `L` (m) from `z` at time `t` (s).
    #[inline]
    pub fn distance(&self, z: Vec2, t: f64) -> f64 {
        self.shape.distance(self.local(z, t))
    }

    /// The distance `L` (m) from a footprint placed at a pose ([`Body`]) at time `t` (s).
    #[inline]
    pub fn distance_body(&self, body: &Body, t: f64) -> f64 {
        Body { z: self.local(body.z, t), ..*body }.distance_to(&self.shape, [0.0; 2]).l
    }

    /// True if `L(z, t) >= limit` is certain from the bounding circle alone.
    #[inline]
    pub fn surely_beyond(&self, z: Vec2, t: f64, limit: f64) -> bool {
        self.shape.surely_beyond(self.local(z, t), limit)
    }

    /// The obstacle as the safety layer sees it from `z` at time `t`, if `L < range` (m).
    #[inline]
    pub fn near(&self, z: Vec2, t: f64, range: f64) -> Option<Near> {
        let zl = self.local(z, t);
        if self.shape.surely_beyond(zl, range) {
            return None;
        }
        let sd = self.shape.surface_distance(zl, [0.0; 2]);
        (sd.l < range).then_some(Near {
            l: sd.l,
            normal: sd.grad,
            d_s: self.avoidance.d_s,
            velocity: self.velocity_at(t),
            lever: [0.0; 2],
        })
    }

    /// [`near`](Self::near) for a footprint placed at a pose ([`Body`]).
    #[inline]
    pub fn near_body(&self, body: &Body, t: f64, range: f64) -> Option<Near> {
        if body.rotated.is_none() {
            return self.near(body.z, t, range);
        }
        let local = Body { z: self.local(body.z, t), ..*body };
        if self.shape.surely_beyond(local.z, range + body.reach) {
            return None;
        }
        let d = local.distance_to(&self.shape, [0.0; 2]);
        (d.l < range).then_some(Near {
            l: d.l,
            normal: d.grad,
            d_s: self.avoidance.d_s,
            velocity: self.velocity_at(t),
            lever: d.lever,
        })
    }

    /// [`accumulate`](Self::accumulate) for a footprint placed at a pose ([`Body`]), the
    /// Hessian applied to P0's velocity `w` relative to the obstacle (the heading held).
    #[inline]
    pub fn accumulate_body(&self, body: &Body, w: Vec2, t: f64, acc: &mut PotentialEval) {
        if body.rotated.is_none() {
            return self.accumulate(body.z, w, t, acc);
        }
        let local = Body { z: self.local(body.z, t), ..*body };
        if self.shape.surely_beyond(local.z, self.avoidance.d_d + body.reach) {
            return;
        }
        let wl = if self.is_static() {
            w
        } else {
            let c = self.velocity_at(t);
            [w[0] - c[0], w[1] - c[1]]
        };
        let d = local.distance_to(&self.shape, wl);
        self.add(d.l, d.grad, d.hess_w, wl, acc);
    }

    /// Add this obstacle's contribution to `acc` at point `z` and time `t`, the Hessian
    /// applied to the relative velocity `w - c'`. Obstacles whose bounding circle is at least
    /// `d_d` away cost one squared-distance test.
    #[inline]
    pub fn accumulate(&self, z: Vec2, w: Vec2, t: f64, acc: &mut PotentialEval) {
        let zl = self.local(z, t);
        if self.shape.surely_beyond(zl, self.avoidance.d_d) {
            return;
        }
        let wl = if self.is_static() {
            w
        } else {
            let c = self.velocity_at(t);
            [w[0] - c[0], w[1] - c[1]]
        };
        let sd = self.shape.surface_distance(zl, wl);
        self.add(sd.l, sd.grad, sd.hess_w, wl, acc);
    }

    /// Add the profile at the distance `l` with `grad L`, `Hess L w` (`w` the relative velocity).
    #[inline(always)]
    fn add(&self, l: f64, grad: Vec2, hess_w: Vec2, wl: Vec2, acc: &mut PotentialEval) {
        let sd = SurfaceDistance { l, grad, hess_w };
        if sd.l >= self.avoidance.d_d {
            return;
        }
        acc.in_detection = true;
        acc.violated |= sd.l <= self.avoidance.d_s;
        let p = self.avoidance.profile(sd.l);
        let gw = dot(sd.grad, wl);
        acc.value += p.value;
        for i in 0..2 {
            acc.grad[i] += p.d1 * sd.grad[i];
            acc.hess_w[i] += p.d2 * gw * sd.grad[i] + p.d1 * sd.hess_w[i];
        }
    }
}

/// Largest number of obstacles the safety layer looks at in one tick (the nearest ones).
pub const MAX_NEARBY: usize = 8;

/// One obstacle near the robot, as the safety layer sees it.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Near {
    /// Surface distance `L`, m.
    pub l: f64,
    /// `grad L` (unit outward normal at the robot), dimensionless.
    pub normal: Vec2,
    /// The obstacle's avoidance radius `d_s`, m.
    pub d_s: f64,
    /// The obstacle's velocity `c'`, m/s.
    pub velocity: Vec2,
    /// The footprint's point nearest the obstacle, minus P0, m (zero for a point robot): the
    /// rate of `L` is `normal . (z' + omega perp(lever) - c')`.
    pub lever: Vec2,
}

/// Keep the `n` entries of `out` sorted by `l - d_s`, inserting `x` if it is among the
/// nearest [`MAX_NEARBY`]; returns the new count.
#[inline]
pub fn insert_nearest(out: &mut [Near; MAX_NEARBY], n: usize, x: Near) -> usize {
    let key = |a: &Near| a.l - a.d_s;
    let n = n.min(MAX_NEARBY);
    let mut j = if n < MAX_NEARBY {
        out[n] = x;
        n
    } else if key(&x) < key(&out[MAX_NEARBY - 1]) {
        out[MAX_NEARBY - 1] = x;
        MAX_NEARBY - 1
    } else {
        return n;
    };
    while j > 0 && key(&out[j]) < key(&out[j - 1]) {
        out.swap(j, j - 1);
        j -= 1;
    }
    (n + 1).min(MAX_NEARBY)
}

/// Anything that yields the total avoidance potential at a point.
pub trait PotentialField {
    /// The total potential at `z` (m) and time `t` (s), its gradient, and `Hess V (w - c')`
    /// (for static obstacles `Hess V w`; `w` is the robot's planar velocity, m/s).
    fn potential(&self, z: Vec2, w: Vec2, t: f64) -> PotentialEval;

    /// The known obstacles with surface distance `L < range` (m) from `z` at time `t`, the
    /// nearest (by `L - d_s`) [`MAX_NEARBY`] of them, sorted, in `out`; returns how many. Used
    /// by the safety layer ([`crate::safety`]). A field without obstacles has none.
    fn nearby(&self, z: Vec2, t: f64, range: f64, out: &mut [Near; MAX_NEARBY]) -> usize {
        let _ = (z, t, range, out);
        0
    }

    /// [`potential`](Self::potential) for a footprint placed at a pose: every distance from the
    /// footprint's edge ([`crate::footprint`]). A point body is the point query itself.
    fn potential_body(&self, body: &Body, w: Vec2, t: f64) -> PotentialEval {
        self.potential(body.z, w, t)
    }

    /// [`nearby`](Self::nearby) for a footprint placed at a pose.
    fn nearby_body(&self, body: &Body, t: f64, range: f64, out: &mut [Near; MAX_NEARBY]) -> usize {
        self.nearby(body.z, t, range, out)
    }
}

impl PotentialField for [Obstacle] {
    #[inline]
    fn potential(&self, z: Vec2, w: Vec2, t: f64) -> PotentialEval {
        let mut acc = PotentialEval::default();
        for ob in self {
            ob.accumulate(z, w, t, &mut acc);
        }
        acc
    }

    fn nearby(&self, z: Vec2, t: f64, range: f64, out: &mut [Near; MAX_NEARBY]) -> usize {
        let mut n = 0;
        for ob in self {
            if let Some(x) = ob.near(z, t, within_list(out, n, ob, range)) {
                n = insert_nearest(out, n, x);
            }
        }
        n
    }

    fn potential_body(&self, body: &Body, w: Vec2, t: f64) -> PotentialEval {
        let mut acc = PotentialEval::default();
        for ob in self {
            ob.accumulate_body(body, w, t, &mut acc);
        }
        acc
    }

    fn nearby_body(&self, body: &Body, t: f64, range: f64, out: &mut [Near; MAX_NEARBY]) -> usize {
        let mut n = 0;
        for ob in self {
            if let Some(x) = ob.near_body(body, t, within_list(out, n, ob, range)) {
                n = insert_nearest(out, n, x);
            }
        }
        n
    }
}

/// The range (m) within which `ob` could still enter the list `out[..n]` of the nearest:
/// `range`, or once the list is full, the surface distance at which `ob`'s key `L - d_s` would
/// equal the last one's (plus 1 nm for the roundings), so that the cheap bounds of
/// [`Obstacle::near`] and [`Obstacle::near_body`] pass over what could not enter it. The list
/// comes out the same (an obstacle is inserted only when its key is below the last one's).
#[inline]
fn within_list(out: &[Near; MAX_NEARBY], n: usize, ob: &Obstacle, range: f64) -> f64 {
    if n < MAX_NEARBY {
        return range;
    }
    let last = &out[MAX_NEARBY - 1];
    range.min(last.l - last.d_s + ob.avoidance.d_s + 1e-9)
}

/// A world without obstacles.
#[derive(Clone, Copy, Debug, Default)]
pub struct NoObstacles;

impl PotentialField for NoObstacles {
    fn potential(&self, _z: Vec2, _w: Vec2, _t: f64) -> PotentialEval {
        PotentialEval::default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::tests::{near_kink, pentagon, shapes, wall};

    fn paper_obstacle() -> Obstacle {
        Obstacle::new(Shape::Circle { center: [3.0, 1.8], radius: 0.2 }, Avoidance::default())
    }

    /// `tests/vectors/potential.csv`: gradient and Hessian-vector product from an independent implementation.
    #[test]
    fn matches_independent_vectors() {
        let text = include_str!("../../../tests/vectors/potential.csv");
        let mut n = 0;
        for line in text.lines().skip(1) {
            let v: Vec<f64> = line.split(',').map(|f| f.parse().unwrap()).collect();
            let ob =
                Obstacle::new(Shape::Circle { center: [v[4], v[5]], radius: v[6] }, Avoidance { d_s: v[7], d_d: v[8] });
            let e = [ob].potential([v[0], v[1]], [v[2], v[3]], 0.0);
            for (got, want) in [(e.grad[0], v[9]), (e.grad[1], v[10]), (e.hess_w[0], v[11]), (e.hess_w[1], v[12])] {
                assert!((got - want).abs() <= 1e-9 * (1.0 + want.abs()), "{line}: {got} vs {want}");
            }
            n += 1;
        }
        assert!(n >= 4);
    }

    #[test]
    fn hand_value_on_axis() {
        // z = c + (0, 0.6): L = 0.4, s = 0.16; R = -0.2/0.07, R' = 0.27/0.0049;
        // grad V = 2 R R' 2 L (0, 1).
        let e = [paper_obstacle()].potential([3.0, 2.4], [0.0, 0.0], 0.0);
        let r = -0.2 / 0.07;
        let r1 = 0.27 / (0.07 * 0.07);
        assert!((e.grad[1] - 2.0 * r * r1 * 0.8).abs() < 1e-9);
        assert!((e.value - r * r).abs() < 1e-12);
        assert!(e.in_detection && !e.violated);
    }

    #[test]
    fn zero_outside_detection_and_pushes_inside_avoidance() {
        let ob = [paper_obstacle()];
        let far = ob.potential([3.0, 2.61], [0.1, 0.1], 0.0);
        assert_eq!(far, PotentialEval::default());
        // Inside the avoidance region the gradient still points away from the obstacle.
        let near = ob.potential([3.0, 2.2], [0.0, 0.0], 0.0);
        assert!(near.violated && near.grad[1] < -1e3 && near.grad[1].is_finite());
    }

    fn fd_check(ob: &Obstacle, z: Vec2, w: Vec2) {
        let h = 1e-6;
        let e = [*ob].potential(z, w, 0.0);
        let v = |p: Vec2| [*ob].potential(p, [0.0; 2], 0.0);
        for i in 0..2 {
            let mut zp = z;
            let mut zm = z;
            zp[i] += h;
            zm[i] -= h;
            let g = (v(zp).value - v(zm).value) / (2.0 * h);
            assert!((g - e.grad[i]).abs() <= 1e-5 * (1.0 + g.abs()), "grad[{i}] at {z:?}: fd {g} vs {}", e.grad[i]);
        }
        let zp = [z[0] + h * w[0], z[1] + h * w[1]];
        let zm = [z[0] - h * w[0], z[1] - h * w[1]];
        // near d_s the profile's third derivative grows like (L - d_s)^-5 and the difference's
        // truncation error with it: compared with the size of the whole product, as in
        // geometry's fd_shape, not of each component
        let hv: [f64; 2] = core::array::from_fn(|i| (v(zp).grad[i] - v(zm).grad[i]) / (2.0 * h));
        let size = libm::hypot(hv[0], hv[1]);
        for (i, (fd, exact)) in hv.iter().zip(e.hess_w).enumerate() {
            assert!((fd - exact).abs() <= 1e-5 * (1.0 + size), "hess_w[{i}] at {z:?}: fd {fd} vs {exact}");
        }
    }

    proptest::proptest! {
        #[test]
        fn gradient_and_hessian_match_finite_differences(
            ang in 0.0f64..core::f64::consts::TAU, l in 0.31f64..0.59, wx in -1.0f64..1.0, wy in -1.0f64..1.0) {
            let ob = paper_obstacle();
            let z = [3.0 + (0.2 + l) * ang.cos(), 1.8 + (0.2 + l) * ang.sin()];
            fd_check(&ob, z, [wx, wy]);
        }
    }

    #[test]
    fn bounding_circle_skips_far_obstacles_exactly() {
        // 200 obstacles, one near: the far ones change nothing, not even by rounding.
        let near = Obstacle::new(Shape::Polygon(pentagon()), Avoidance::default());
        let mut world = [Obstacle::new(Shape::Segment(wall()), Avoidance::default()); 200];
        for (i, o) in world.iter_mut().enumerate() {
            o.shape = o.shape.translated([100.0 + i as f64, 50.0]);
        }
        world[17] = near;
        let z = [3.8, 2.0];
        assert!(near.shape.distance(z) < 0.6);
        assert_eq!(world.potential(z, [0.1, -0.2], 0.0), [near].potential(z, [0.1, -0.2], 0.0));
    }

    #[test]
    fn moving_obstacle_hessian_product_is_the_time_derivative() {
        // d/dt grad V(z0 + w t, t) = Hess V (w - c'), checked by a central difference in time.
        let ob =
            Obstacle { velocity: [0.15, -0.05], ..Obstacle::new(Shape::Polygon(pentagon()), Avoidance::default()) };
        let (z0, w, t) = ([3.9, 2.3], [-0.1, 0.05], 2.0);
        let at = |t: f64| [ob].potential([z0[0] + w[0] * t, z0[1] + w[1] * t], w, t);
        let e = at(t);
        assert!(e.in_detection);
        let h = 1e-5;
        for i in 0..2 {
            let fd = (at(t + h).grad[i] - at(t - h).grad[i]) / (2.0 * h);
            assert!((fd - e.hess_w[i]).abs() < 1e-6 * (1.0 + fd.abs()), "{fd} vs {}", e.hess_w[i]);
        }
        // the shape at time t is the one at 0 moved by c' t
        let moved = ob.shape_at(t);
        assert!((moved.distance([4.0, 2.0]) - ob.distance([4.0, 2.0], t)).abs() < 1e-12);
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(2000))]

        /// The potential (profile composed with L) of each shape in the band d_s < L < d_d.
        #[test]
        fn potential_of_every_shape_matches_finite_differences(k in 0usize..5, x in -2.5f64..4.5, y in -1.5f64..4.0,
                                                               wx in -1.0f64..1.0, wy in -1.0f64..1.0) {
            let shape = shapes()[k];
            // move the point along grad L into the band (exact outside a convex shape)
            let sd = shape.surface_distance([x, y], [0.0; 2]);
            let target = 0.31 + 0.28 * (wx * 0.5 + 0.5);
            let z = [x + (target - sd.l) * sd.grad[0], y + (target - sd.l) * sd.grad[1]];
            let l = shape.distance(z);
            proptest::prop_assume!(l > 0.31 && l < 0.59 && !near_kink(&shape, z, 1e-4));
            fd_check(&Obstacle::new(shape, Avoidance::default()), z, [wx, wy]);
        }
    }

    #[test]
    fn insert_keeps_the_nearest_sorted() {
        let mut out = [Near::default(); MAX_NEARBY];
        let mut n = 0;
        for k in 0..20 {
            let l = ((k * 7) % 20) as f64 * 0.1;
            n = insert_nearest(&mut out, n, Near { l, d_s: 0.0, ..Default::default() });
        }
        assert_eq!(n, MAX_NEARBY);
        for (j, o) in out.iter().enumerate() {
            assert!((o.l - 0.1 * j as f64).abs() < 1e-12);
        }
    }
}
