//! Reference trajectories (SPEC S4): a sample carries position, velocity, acceleration and
//! heading, all analytic at any time.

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
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Line {
    /// Position at `t = 0`, m. Paper: (1.2, 0.0).
    pub start: Vec2,
    /// Direction of travel, rad. Paper: 45 deg.
    pub heading: f64,
    /// Speed along the line, m/s. Paper: 0.2.
    pub speed: f64,
}

impl Default for Line {
    fn default() -> Self {
        Self { start: [1.2, 0.0], heading: deg(45.0), speed: 0.2 }
    }
}

impl Line {
    /// The reference at time `t` (s).
    #[inline]
    pub fn sample(&self, t: f64) -> RefSample {
        let (s, c) = libm::sincos(self.heading);
        let vel = [self.speed * c, self.speed * s];
        RefSample {
            pos: [self.start[0] + vel[0] * t, self.start[1] + vel[1] * t],
            vel,
            acc: [0.0; 2],
            heading: self.heading,
        }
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
}
