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

use crate::math::{dot, norm};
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

/// An obstacle's geometry.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Shape {
    /// A disc of centre `center` (m) and radius `radius` (m); radius 0 is the paper's point obstacle.
    Circle {
        /// Centre, m.
        center: Vec2,
        /// Radius, m.
        radius: f64,
    },
}

impl Shape {
    /// `L`, `grad L` and `Hess L w` at the point `z`.
    #[inline]
    pub fn surface_distance(&self, z: Vec2, w: Vec2) -> SurfaceDistance {
        match *self {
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
        }
    }

    /// The surface distance alone (for clearance metrics).
    #[inline]
    pub fn distance(&self, z: Vec2) -> f64 {
        self.surface_distance(z, [0.0, 0.0]).l
    }

    /// A cheap lower bound on `L` at `z`, used to skip far obstacles.
    #[inline]
    pub fn distance_lower_bound(&self, z: Vec2) -> f64 {
        self.distance(z)
    }
}

/// An obstacle: its shape and its avoidance/detection radii.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Obstacle {
    /// Geometry.
    pub shape: Shape,
    /// Avoidance (`d_s`) and detection (`d_d`) radii.
    pub avoidance: Avoidance,
}

/// One evaluation of the total potential at a point.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PotentialEval {
    /// `V`, dimensionless.
    pub value: f64,
    /// `grad V`, 1/m.
    pub grad: Vec2,
    /// `Hess V w`, 1/m^2 times the unit of `w`.
    pub hess_w: Vec2,
    /// True if some obstacle has `L <= d_s` (the avoidance region is entered, S5).
    pub violated: bool,
    /// True if some obstacle has `L < d_d` (the robot is in a detection region).
    pub in_detection: bool,
}

impl Obstacle {
    /// Add this obstacle's contribution to `acc` at point `z`, Hessian applied to `w`.
    #[inline]
    pub fn accumulate(&self, z: Vec2, w: Vec2, acc: &mut PotentialEval) {
        if self.shape.distance_lower_bound(z) >= self.avoidance.d_d {
            return;
        }
        let sd = self.shape.surface_distance(z, w);
        if sd.l >= self.avoidance.d_d {
            return;
        }
        acc.in_detection = true;
        acc.violated |= sd.l <= self.avoidance.d_s;
        let p = self.avoidance.profile(sd.l);
        let gw = dot(sd.grad, w);
        acc.value += p.value;
        for i in 0..2 {
            acc.grad[i] += p.d1 * sd.grad[i];
            acc.hess_w[i] += p.d2 * gw * sd.grad[i] + p.d1 * sd.hess_w[i];
        }
    }
}

/// Anything that yields the total avoidance potential at a point.
pub trait PotentialField {
    /// The total potential, its gradient, and its Hessian times `w`, at `z` and time `t` (s).
    fn potential(&self, z: Vec2, w: Vec2, t: f64) -> PotentialEval;
}

impl PotentialField for [Obstacle] {
    #[inline]
    fn potential(&self, z: Vec2, w: Vec2, _t: f64) -> PotentialEval {
        let mut acc = PotentialEval::default();
        for ob in self {
            ob.accumulate(z, w, &mut acc);
        }
        acc
    }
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

    fn paper_obstacle() -> Obstacle {
        Obstacle { shape: Shape::Circle { center: [3.0, 1.8], radius: 0.2 }, avoidance: Avoidance::default() }
    }

    /// `tests/vectors/potential.csv`: gradient and Hessian-vector product from an independent implementation.
    #[test]
    fn matches_independent_vectors() {
        let text = include_str!("../../../tests/vectors/potential.csv");
        let mut n = 0;
        for line in text.lines().skip(1) {
            let v: Vec<f64> = line.split(',').map(|f| f.parse().unwrap()).collect();
            let ob = Obstacle {
                shape: Shape::Circle { center: [v[4], v[5]], radius: v[6] },
                avoidance: Avoidance { d_s: v[7], d_d: v[8] },
            };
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
        for i in 0..2 {
            let hv = (v(zp).grad[i] - v(zm).grad[i]) / (2.0 * h);
            assert!(
                (hv - e.hess_w[i]).abs() <= 1e-5 * (1.0 + hv.abs()),
                "hess_w[{i}] at {z:?}: fd {hv} vs {}",
                e.hess_w[i]
            );
        }
    }

    proptest::proptest! {
        #[test]
        fn gradient_and_hessian_match_finite_differences(
            ang in 0.0f64..6.283, l in 0.31f64..0.59, wx in -1.0f64..1.0, wy in -1.0f64..1.0) {
            let ob = paper_obstacle();
            let z = [3.0 + (0.2 + l) * ang.cos(), 1.8 + (0.2 + l) * ang.sin()];
            fd_check(&ob, z, [wx, wy]);
        }
    }
}
