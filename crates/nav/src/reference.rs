//! The references a controller can follow (SPEC S4): the core's analytic references and the
//! timed-waypoint spline, which needs storage for its coefficients (allocated when built).

use alloc::vec;
use alloc::vec::Vec;

use wmr_core::reference::{Circle, Goal, Lemniscate, Line, RefSample, Sinusoid};
use wmr_core::Vec2;

/// A reference trajectory with analytic derivatives.
#[derive(Clone, Debug, PartialEq)]
pub enum Reference {
    /// Straight line at constant speed (the paper's).
    Line(Line),
    /// Circle at constant speed.
    Circle(Circle),
    /// Figure eight.
    Lemniscate(Lemniscate),
    /// Sine wave along an axis.
    Sinusoid(Sinusoid),
    /// Timed waypoints through a cubic spline.
    Spline(Spline),
    /// Static goal.
    Goal(Goal),
}

impl Reference {
    /// Position, velocity, acceleration and heading at time `t` (s).
    #[inline]
    pub fn sample(&self, t: f64) -> RefSample {
        match self {
            Reference::Line(l) => l.sample(t),
            Reference::Circle(c) => c.sample(t),
            Reference::Lemniscate(l) => l.sample(t),
            Reference::Sinusoid(s) => s.sample(t),
            Reference::Spline(s) => s.sample(t),
            Reference::Goal(g) => g.sample(t),
        }
    }
}

/// End conditions of a [`Spline`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Ends {
    /// Zero second derivative at both ends.
    Natural,
    /// Given velocities at the first and the last waypoint, m/s.
    Clamped(Vec2, Vec2),
}

/// A C2 interpolating cubic spline through timed waypoints `(t_i, x_i, y_i)`, one per axis,
/// in the moment (second-derivative) form. Before `t_0` it holds the first point, after `t_n`
/// the last, with zero velocity and acceleration: with clamped zero end velocities (the
/// default) the reference is C1 at both ends and C2 in between; with natural ends the
/// velocity jumps there.
#[derive(Clone, Debug, PartialEq)]
pub struct Spline {
    t: Vec<f64>,
    p: Vec<Vec2>,
    /// Second derivatives at the knots, m/s^2.
    m: Vec<Vec2>,
    start_heading: f64,
    end_heading: f64,
}

impl Spline {
    /// The spline through `points = [t, x, y]` (s, m, m). Fewer than two points give a
    /// reference that holds the first point (or the origin); times that do not increase are
    /// rejected by validation and here give a spline whose segments of zero length are skipped.
    pub fn new(points: &[[f64; 3]], ends: Ends) -> Self {
        let t: Vec<f64> = points.iter().map(|p| p[0]).collect();
        let p: Vec<Vec2> = points.iter().map(|q| [q[1], q[2]]).collect();
        let n = points.len();
        let mut m = vec![[0.0; 2]; n];
        if n >= 2 {
            for axis in 0..2 {
                let y: Vec<f64> = p.iter().map(|q| q[axis]).collect();
                let slopes = match ends {
                    Ends::Natural => None,
                    Ends::Clamped(a, b) => Some((a[axis], b[axis])),
                };
                for (mi, v) in m.iter_mut().zip(moments(&t, &y, slopes)) {
                    mi[axis] = v;
                }
            }
        }
        let mut s = Self { t, p, m, start_heading: 0.0, end_heading: 0.0 };
        if n >= 2 {
            s.start_heading = s.direction_near(0, true);
            s.end_heading = s.direction_near(n - 2, false);
        }
        s
    }

    /// The heading of motion just inside segment `i` at its start (or end): the velocity's
    /// direction, or the acceleration's (signed) when the velocity is zero there.
    fn direction_near(&self, i: usize, at_start: bool) -> f64 {
        let h = self.t[i + 1] - self.t[i];
        let (tt, sign) = if at_start { (self.t[i], 1.0) } else { (self.t[i + 1], -1.0) };
        let s = self.segment(i, tt);
        for (v, k) in [(s.vel, 1.0), (s.acc, sign)] {
            if libm::hypot(v[0], v[1]) > 1e-12 {
                return libm::atan2(k * v[1], k * v[0]);
            }
        }
        let s = self.segment(i, if at_start { tt + 0.5 * h } else { tt - 0.5 * h });
        libm::atan2(s.vel[1], s.vel[0])
    }

    /// The waypoints' times, s.
    pub fn times(&self) -> &[f64] {
        &self.t
    }

    /// The waypoints, m.
    pub fn points(&self) -> &[Vec2] {
        &self.p
    }

    /// Evaluate segment `i` (between knots `i` and `i + 1`) at time `t`.
    #[inline]
    fn segment(&self, i: usize, t: f64) -> RefSample {
        let (t0, t1) = (self.t[i], self.t[i + 1]);
        let h = t1 - t0;
        let (a, b) = (t1 - t, t - t0);
        let mut out = RefSample::default();
        for k in 0..2 {
            let (m0, m1) = (self.m[i][k], self.m[i + 1][k]);
            let (y0, y1) = (self.p[i][k], self.p[i + 1][k]);
            let c0 = y0 / h - m0 * h / 6.0;
            let c1 = y1 / h - m1 * h / 6.0;
            out.pos[k] = (m0 * a * a * a + m1 * b * b * b) / (6.0 * h) + c0 * a + c1 * b;
            out.vel[k] = (-m0 * a * a + m1 * b * b) / (2.0 * h) - c0 + c1;
            out.acc[k] = (m0 * a + m1 * b) / h;
        }
        out
    }

    /// The reference at time `t` (s).
    pub fn sample(&self, t: f64) -> RefSample {
        let n = self.t.len();
        let hold = |p: Vec2, heading: f64| RefSample { pos: p, vel: [0.0; 2], acc: [0.0; 2], heading };
        if n == 0 {
            return hold([0.0; 2], 0.0);
        }
        // (a NaN time also holds the first point)
        if n == 1 || t <= self.t[0] || t.is_nan() {
            return hold(self.p[0], self.start_heading);
        }
        if t >= self.t[n - 1] {
            return hold(self.p[n - 1], self.end_heading);
        }
        // the segment with t_i <= t < t_i+1
        let i = self.t.partition_point(|&ti| ti <= t).saturating_sub(1).min(n - 2);
        if self.t[i + 1] <= self.t[i] {
            return hold(self.p[i + 1], self.end_heading);
        }
        let mut s = self.segment(i, t);
        s.heading = if s.vel[0] != 0.0 || s.vel[1] != 0.0 {
            libm::atan2(s.vel[1], s.vel[0])
        } else if s.acc[0] != 0.0 || s.acc[1] != 0.0 {
            libm::atan2(s.acc[1], s.acc[0])
        } else {
            self.start_heading
        };
        s
    }
}

/// The knot second derivatives of the cubic spline through `(t_i, y_i)`: natural
/// (`slopes = None`, zero end moments) or clamped to the given end slopes. Thomas algorithm on
/// the tridiagonal system.
fn moments(t: &[f64], y: &[f64], slopes: Option<(f64, f64)>) -> Vec<f64> {
    let n = t.len();
    let h: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).collect();
    if h.iter().any(|&h| h <= 0.0 || h.is_nan()) {
        return vec![0.0; n];
    }
    let d: Vec<f64> = (0..n - 1).map(|i| (y[i + 1] - y[i]) / h[i]).collect();
    // rows: sub[i] M[i-1] + diag[i] M[i] + sup[i] M[i+1] = rhs[i]
    let mut sub = vec![0.0; n];
    let mut diag = vec![1.0; n];
    let mut sup = vec![0.0; n];
    let mut rhs = vec![0.0; n];
    for i in 1..n - 1 {
        sub[i] = h[i - 1];
        diag[i] = 2.0 * (h[i - 1] + h[i]);
        sup[i] = h[i];
        rhs[i] = 6.0 * (d[i] - d[i - 1]);
    }
    if let Some((s0, s1)) = slopes {
        diag[0] = 2.0 * h[0];
        sup[0] = h[0];
        rhs[0] = 6.0 * (d[0] - s0);
        sub[n - 1] = h[n - 2];
        diag[n - 1] = 2.0 * h[n - 2];
        rhs[n - 1] = 6.0 * (s1 - d[n - 2]);
    }
    // forward sweep
    for i in 1..n {
        let w = sub[i] / diag[i - 1];
        diag[i] -= w * sup[i - 1];
        rhs[i] -= w * rhs[i - 1];
    }
    let mut m = vec![0.0; n];
    m[n - 1] = rhs[n - 1] / diag[n - 1];
    for i in (0..n - 1).rev() {
        m[i] = (rhs[i] - sup[i] * m[i + 1]) / diag[i];
    }
    m
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pts() -> Vec<[f64; 3]> {
        vec![[0.0, 0.0, 0.0], [4.0, 1.0, 0.5], [9.0, 2.5, -0.3], [12.0, 3.0, 1.0], [20.0, 1.0, 2.0]]
    }

    fn check_fd(s: &Spline, t: f64) {
        let h = 1e-6;
        let (a, b, c) = (s.sample(t - h), s.sample(t), s.sample(t + h));
        for i in 0..2 {
            let v = (c.pos[i] - a.pos[i]) / (2.0 * h);
            let acc = (c.vel[i] - a.vel[i]) / (2.0 * h);
            assert!((v - b.vel[i]).abs() < 1e-7, "vel at {t}: {v} vs {}", b.vel[i]);
            assert!((acc - b.acc[i]).abs() < 1e-6, "acc at {t}: {acc} vs {}", b.acc[i]);
        }
        if libm::hypot(b.vel[0], b.vel[1]) > 1e-9 {
            assert!((b.heading - libm::atan2(b.vel[1], b.vel[0])).abs() < 1e-12);
        }
    }

    #[test]
    fn passes_through_waypoints_with_continuous_acceleration() {
        for ends in [Ends::Natural, Ends::Clamped([0.0; 2], [0.0; 2]), Ends::Clamped([0.2, 0.1], [-0.1, 0.0])] {
            let s = Spline::new(&pts(), ends);
            for (i, p) in pts().iter().enumerate() {
                let at = s.sample(p[0]);
                assert!((at.pos[0] - p[1]).abs() < 1e-12 && (at.pos[1] - p[2]).abs() < 1e-12, "{ends:?} knot {i}");
                if i > 0 && i + 1 < pts().len() {
                    // the two segments meeting at an interior knot agree in value, slope and curvature
                    let (l, r) = (s.segment(i - 1, p[0]), s.segment(i, p[0]));
                    for k in 0..2 {
                        assert!((l.pos[k] - r.pos[k]).abs() < 1e-12);
                        assert!((l.vel[k] - r.vel[k]).abs() < 1e-12);
                        assert!((l.acc[k] - r.acc[k]).abs() < 1e-12, "{ends:?} acc jump at knot {i}");
                    }
                }
            }
            for k in 1..2000 {
                let t = 0.01 * k as f64 + 0.0013;
                check_fd(&s, t);
            }
            match ends {
                Ends::Natural => {
                    assert!(s.segment(0, 0.0).acc[0].abs() < 1e-12 && s.segment(3, 20.0).acc[1].abs() < 1e-12)
                }
                Ends::Clamped(a, b) => {
                    let (v0, v1) = (s.segment(0, 0.0).vel, s.segment(3, 20.0).vel);
                    for k in 0..2 {
                        assert!((v0[k] - a[k]).abs() < 1e-12 && (v1[k] - b[k]).abs() < 1e-12);
                    }
                }
            }
        }
    }

    #[test]
    fn holds_before_and_after_and_heads_the_right_way() {
        let s = Spline::new(&pts(), Ends::Clamped([0.0; 2], [0.0; 2]));
        let after = s.sample(30.0);
        assert_eq!((after.pos, after.vel, after.acc), ([1.0, 2.0], [0.0; 2], [0.0; 2]));
        // starting from rest towards (1, 0.5): the start heading points roughly that way
        let h0 = s.sample(0.0).heading;
        let early = s.sample(0.01);
        assert!((h0 - libm::atan2(early.vel[1], early.vel[0])).abs() < 0.05, "{h0}");
        // at the end it arrives from (3, 1) towards (1, 2)
        let late = s.sample(19.99);
        assert!((after.heading - libm::atan2(late.vel[1], late.vel[0])).abs() < 0.05);
        // two points, natural: a straight line at constant velocity
        let line = Spline::new(&[[1.0, 0.0, 0.0], [3.0, 2.0, 1.0]], Ends::Natural);
        let m = line.sample(2.0);
        assert_eq!((m.pos, m.vel, m.acc), ([1.0, 0.5], [1.0, 0.5], [0.0, 0.0]));
        // degenerate inputs never panic
        let _ = Spline::new(&[], Ends::Natural).sample(1.0);
        let _ = Spline::new(&[[0.0, 1.0, 1.0]], Ends::Natural).sample(1.0);
        let _ = Spline::new(&[[0.0, 1.0, 1.0], [0.0, 2.0, 1.0], [-1.0, 0.0, 0.0]], Ends::Natural).sample(0.5);
    }
}
