//! Reference trajectories (SPEC S4): a sample carries position, velocity, acceleration and
//! heading, all analytic at any time.
//!
//! Here are the references that need no storage: [`Line`] (the paper's), [`Circle`],
//! [`Lemniscate`] (a figure eight), [`Sinusoid`] and [`Goal`] (a set-point). Each heading is
//! the direction of the velocity (for a line, the given direction; for a goal, the given
//! heading). The timed-waypoint spline needs its coefficients and lives in the simulator.

use crate::math::deg;
use crate::Vec2;

/// The reference at one instant.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RefSample {
    /// Position `z_r`, m.
    pub pos: Vec2,
    /// Velocity `z_r'`, m/s.
    pub vel: Vec2,
    /// Acceleration `z_r''`, m/s^2.
    pub acc: Vec2,
    /// Heading `theta_ref`, rad.
    pub heading: f64,
}

/// The paper's reference: a straight line at constant speed, `z_r(t) = start + speed t (cos h, sin h)`.
///
/// Build it with [`Line::new`]: it computes `sin h` and `cos h` once, not at every
/// [`sample`](Line::sample) (on a Cortex-M4 they were a sixth of the control step). The public
/// fields stay the line's definition: a `sample` after `heading` was changed recomputes them.
#[derive(Clone, Copy)]
pub struct Line {
    /// Position at `t = 0`, m. Paper: (1.2, 0.0).
    pub start: Vec2,
    /// Direction of travel, rad. Paper: 45 deg.
    pub heading: f64,
    /// Speed along the line, m/s. Paper: 0.2.
    pub speed: f64,
    /// `(sin, cos)` of the heading whose bit pattern is `dir_of`.
    dir: (f64, f64),
    dir_of: u64,
}

impl Default for Line {
    fn default() -> Self {
        Self::new([1.2, 0.0], deg(45.0), 0.2)
    }
}

impl PartialEq for Line {
    /// Lines are equal when their definitions are (`start`, `heading`, `speed`).
    fn eq(&self, other: &Self) -> bool {
        (self.start, self.heading, self.speed) == (other.start, other.heading, other.speed)
    }
}

impl core::fmt::Debug for Line {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("Line")
            .field("start", &self.start)
            .field("heading", &self.heading)
            .field("speed", &self.speed)
            .finish()
    }
}

impl Line {
    /// The line from `start` (m) in the direction `heading` (rad) at `speed` (m/s).
    pub fn new(start: Vec2, heading: f64, speed: f64) -> Self {
        Self { start, heading, speed, dir: libm::sincos(heading), dir_of: heading.to_bits() }
    }

    /// The reference at time `t` (s).
    #[inline]
    pub fn sample(&self, t: f64) -> RefSample {
        let (s, c) = if self.heading.to_bits() == self.dir_of { self.dir } else { libm::sincos(self.heading) };
        let vel = [self.speed * c, self.speed * s];
        RefSample {
            pos: [self.start[0] + vel[0] * t, self.start[1] + vel[1] * t],
            vel,
            acc: [0.0; 2],
            heading: self.heading,
        }
    }
}

/// The direction of `vel` (rad), or `fallback` where the speed is zero.
#[inline]
fn heading_of(vel: Vec2, fallback: f64) -> f64 {
    if vel[0] == 0.0 && vel[1] == 0.0 {
        fallback
    } else {
        libm::atan2(vel[1], vel[0])
    }
}

/// A circle run at constant speed: `z_r = c + R (cos phi, sin phi)`, `phi = phi0 + (v / R) t`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Circle {
    /// Centre, m.
    pub center: Vec2,
    /// Radius `R`, m (positive).
    pub radius: f64,
    /// Speed along the circle, m/s: positive counter-clockwise, negative clockwise.
    pub speed: f64,
    /// Polar angle `phi0` of the start point about the centre, rad.
    pub start_angle: f64,
}

impl Circle {
    /// The reference at time `t` (s). With zero speed it stays at the start point, heading
    /// along the counter-clockwise tangent.
    #[inline]
    pub fn sample(&self, t: f64) -> RefSample {
        let w = self.speed / self.radius;
        let phi = self.start_angle + w * t;
        let (s, c) = libm::sincos(phi);
        let r = self.radius;
        let vel = [-r * w * s, r * w * c];
        let tangent = if w < 0.0 { phi - core::f64::consts::FRAC_PI_2 } else { phi + core::f64::consts::FRAC_PI_2 };
        RefSample {
            pos: [self.center[0] + r * c, self.center[1] + r * s],
            vel,
            acc: [-r * w * w * c, -r * w * w * s],
            heading: libm::atan2(libm::sin(tangent), libm::cos(tangent)),
        }
    }
}

/// A figure eight (the lemniscate of Gerono, stretched): in a frame rotated by `rotation`
/// about `center`, `(a sin(w t), b sin(2 w t))` with `w = 2 pi / period`. It starts at the
/// centre, crossing it twice per period.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Lemniscate {
    /// Centre (the crossing point), m.
    pub center: Vec2,
    /// Half-width `a` along the figure's long axis, m.
    pub half_width: f64,
    /// Half-height `b` of each lobe across it, m.
    pub half_height: f64,
    /// Time for one full figure eight, s (positive).
    pub period: f64,
    /// Direction of the long axis, rad (counter-clockwise from x).
    pub rotation: f64,
}

impl Lemniscate {
    /// The reference at time `t` (s). The speed never vanishes (`cos(w t)` and `cos(2 w t)`
    /// are never zero together), so the heading is always defined.
    #[inline]
    pub fn sample(&self, t: f64) -> RefSample {
        let w = core::f64::consts::TAU / self.period;
        let (s1, c1) = libm::sincos(w * t);
        let (s2, c2) = libm::sincos(2.0 * w * t);
        let (a, b) = (self.half_width, self.half_height);
        let local = [[a * s1, b * s2], [a * w * c1, 2.0 * b * w * c2], [-a * w * w * s1, -4.0 * b * w * w * s2]];
        let (sr, cr) = libm::sincos(self.rotation);
        let rot = |p: Vec2| [cr * p[0] - sr * p[1], sr * p[0] + cr * p[1]];
        let pos = rot(local[0]);
        let vel = rot(local[1]);
        RefSample {
            pos: [self.center[0] + pos[0], self.center[1] + pos[1]],
            vel,
            acc: rot(local[2]),
            heading: heading_of(vel, self.rotation),
        }
    }
}

/// A sine wave along a straight axis, run at constant speed along the axis:
/// `z_r = start + s u + A sin(2 pi s / lambda + phase) n`, `s = speed t`, `u` the axis
/// direction and `n` its left normal.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sinusoid {
    /// Position of the axis at `t = 0`, m (the wave is offset from it by `A sin(phase)`).
    pub start: Vec2,
    /// Direction of the axis, rad.
    pub heading: f64,
    /// Speed along the axis, m/s.
    pub speed: f64,
    /// Amplitude `A` across the axis, m.
    pub amplitude: f64,
    /// Wavelength `lambda` along the axis, m (positive).
    pub wavelength: f64,
    /// Phase at `t = 0`, rad.
    pub phase: f64,
}

impl Sinusoid {
    /// The reference at time `t` (s).
    #[inline]
    pub fn sample(&self, t: f64) -> RefSample {
        let (su, cu) = libm::sincos(self.heading);
        let (u, n) = ([cu, su], [-su, cu]);
        let k = core::f64::consts::TAU / self.wavelength;
        let s = self.speed * t;
        let (sp, cp) = libm::sincos(k * s + self.phase);
        let lat = self.amplitude * sp;
        let lat_v = self.amplitude * k * self.speed * cp;
        let lat_a = -self.amplitude * k * k * self.speed * self.speed * sp;
        let vel = [self.speed * u[0] + lat_v * n[0], self.speed * u[1] + lat_v * n[1]];
        RefSample {
            pos: [self.start[0] + s * u[0] + lat * n[0], self.start[1] + s * u[1] + lat * n[1]],
            vel,
            acc: [lat_a * n[0], lat_a * n[1]],
            heading: heading_of(vel, self.heading),
        }
    }
}

/// A static goal (set-point regulation): constant position, zero velocity and acceleration.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Goal {
    /// Goal position, m.
    pub position: Vec2,
    /// Heading reported as `theta_ref`, rad (only the metrics' `e_theta` uses it).
    pub heading: f64,
}

impl Goal {
    /// The reference at any time.
    #[inline]
    pub fn sample(&self, _t: f64) -> RefSample {
        RefSample { pos: self.position, vel: [0.0; 2], acc: [0.0; 2], heading: self.heading }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_hand_values() {
        let r = Line::default().sample(10.0);
        // 1.2 + 2 cos 45 = 2.6142135623730951
        assert!((r.pos[0] - (1.2 + 2.0 * core::f64::consts::FRAC_1_SQRT_2)).abs() < 1e-14);
        assert!((r.pos[1] - 2.0 * core::f64::consts::FRAC_1_SQRT_2).abs() < 1e-14);
        assert!((r.vel[0] - 0.2 * core::f64::consts::FRAC_1_SQRT_2).abs() < 1e-15);
        assert_eq!(r.acc, [0.0, 0.0]);
    }

    #[test]
    fn line_follows_its_public_fields() {
        // sin/cos are computed once by `new`; a changed heading is still honoured, bit for bit
        let mut l = Line::new([0.5, -1.0], 0.3, 0.7);
        let fresh = |l: &Line| {
            let (s, c) = libm::sincos(l.heading);
            [l.speed * c, l.speed * s]
        };
        assert_eq!(l.sample(2.0).vel, fresh(&l));
        l.heading = 2.5;
        assert_eq!(l.sample(2.0).vel, fresh(&l));
        assert_eq!(l.sample(2.0).heading, 2.5);
        assert_eq!(l, Line::new([0.5, -1.0], 2.5, 0.7));
        l.speed = -0.2;
        assert_eq!(l.sample(1.0).pos, [0.5 + fresh(&l)[0], -1.0 + fresh(&l)[1]]);
    }

    /// Velocity and acceleration against central differences of position and velocity, and
    /// the heading against the direction of the velocity.
    pub(crate) fn check_derivatives(f: &dyn Fn(f64) -> RefSample, t: f64) {
        let h = 1e-5;
        let (a, b, c) = (f(t - h), f(t), f(t + h));
        for i in 0..2 {
            let v = (c.pos[i] - a.pos[i]) / (2.0 * h);
            let acc = (c.vel[i] - a.vel[i]) / (2.0 * h);
            assert!((v - b.vel[i]).abs() < 1e-7 * (1.0 + v.abs()), "vel[{i}] at t={t}: fd {v} vs {}", b.vel[i]);
            assert!((acc - b.acc[i]).abs() < 1e-6 * (1.0 + acc.abs()), "acc[{i}] at t={t}: fd {acc} vs {}", b.acc[i]);
        }
        if libm::hypot(b.vel[0], b.vel[1]) > 1e-9 {
            let d = crate::math::wrap_angle(b.heading - libm::atan2(b.vel[1], b.vel[0]));
            assert!(d.abs() < 1e-12, "heading at t={t}");
        }
    }

    #[test]
    fn analytic_references_match_finite_differences() {
        let circle = Circle { center: [1.0, -2.0], radius: 1.5, speed: -0.3, start_angle: 0.4 };
        let lem = Lemniscate { center: [2.0, 1.0], half_width: 2.0, half_height: 0.8, period: 40.0, rotation: 0.3 };
        let sin =
            Sinusoid { start: [0.0, 1.0], heading: 0.2, speed: 0.25, amplitude: 0.6, wavelength: 3.0, phase: 0.5 };
        let line = Line::default();
        for k in 0..200 {
            let t = 0.37 * k as f64;
            check_derivatives(&|t| circle.sample(t), t);
            check_derivatives(&|t| lem.sample(t), t);
            check_derivatives(&|t| sin.sample(t), t);
            check_derivatives(&|t| line.sample(t), t);
        }
    }

    #[test]
    fn hand_values() {
        let c = Circle { center: [0.0, 0.0], radius: 2.0, speed: 0.5, start_angle: 0.0 }.sample(0.0);
        assert_eq!(c.pos, [2.0, 0.0]);
        assert!((c.vel[1] - 0.5).abs() < 1e-15 && c.vel[0].abs() < 1e-15);
        assert!((c.acc[0] + 0.125).abs() < 1e-15); // -v^2 / R
        assert!((c.heading - core::f64::consts::FRAC_PI_2).abs() < 1e-15);
        let cw = Circle { center: [0.0, 0.0], radius: 2.0, speed: -0.5, start_angle: 0.0 }.sample(0.0);
        assert!((cw.heading + core::f64::consts::FRAC_PI_2).abs() < 1e-15);
        // the figure eight is back at its centre after half a period, then at +a after a quarter
        let lem = Lemniscate { center: [1.0, 1.0], half_width: 2.0, half_height: 0.5, period: 20.0, rotation: 0.0 };
        assert!((lem.sample(10.0).pos[0] - 1.0).abs() < 1e-12);
        assert!((lem.sample(5.0).pos[0] - 3.0).abs() < 1e-12 && (lem.sample(5.0).pos[1] - 1.0).abs() < 1e-12);
        let sin = Sinusoid { start: [0.0, 0.0], heading: 0.0, speed: 1.0, amplitude: 0.5, wavelength: 4.0, phase: 0.0 };
        assert!((sin.sample(1.0).pos[1] - 0.5).abs() < 1e-15 && sin.sample(1.0).pos[0] == 1.0);
        let g = Goal { position: [3.0, 4.0], heading: 1.0 }.sample(7.0);
        assert_eq!((g.pos, g.vel, g.acc, g.heading), ([3.0, 4.0], [0.0; 2], [0.0; 2], 1.0));
    }
}
