//! The paper scenario's inputs that are not the default of a parameter struct (SPEC S1-S5,
//! S10): the clock, the initial state, the disturbance, the reference and the obstacle.
//!
//! Together with `ControllerParams::default()` and `Plant::default()` (the paper's gains and
//! robot) they are the whole of the shipped `paper` scenario, so a program without a scenario
//! loader (the firmware in `firmware/`) can run exactly that loop. wmr-sim's test
//! `paper_defaults` builds the core's structs from `scenarios/paper.toml` and checks that they
//! equal these values and those defaults, bit for bit.

use crate::geometry::Shape;
use crate::plant::{Forcing, PlantState};
use crate::potential::{Avoidance, Obstacle};
use crate::reference::Line;
use crate::Vec2;

/// Control period and RK4 step `Ts`, s (S2).
pub const STEP: f64 = 0.001;

/// Simulated duration `T`, s (S2).
pub const DURATION: f64 = 60.0;

/// Integration steps `N = round(T / Ts)`; the loop runs the ticks `k = 0..=N` (S2).
pub const STEPS: u64 = 60_000;

/// Forward-channel disturbance terms: `tau_d_1(t) = 0.5 + 1.0 sin(0.5 t)` N (S1).
pub const DISTURBANCE_V: [Forcing; 2] =
    [Forcing::Constant(0.5), Forcing::Sine { amplitude: 1.0, angular_frequency: 0.5, phase: 0.0 }];

/// Turning-channel disturbance terms: `tau_d_2(t) = 0.2 sin(0.8 t)` N m (S1).
pub const DISTURBANCE_OMEGA: [Forcing; 1] = [Forcing::Sine { amplitude: 0.2, angular_frequency: 0.8, phase: 0.0 }];

/// `tau_d(t)` (N, N m) at time `t` (s): each channel's terms summed in order (S1).
#[inline]
pub fn disturbance(t: f64) -> Vec2 {
    [Forcing::sum(&DISTURBANCE_V, t), Forcing::sum(&DISTURBANCE_OMEGA, t)]
}

/// The initial state (S2): `(x, y, theta) = (1.0 m, 1.5 m, 60 deg)`, `v = 0.35 m/s`,
/// `omega = 0.2 rad/s`.
pub fn initial_state() -> PlantState {
    PlantState { x: 1.0, y: 1.5, theta: crate::math::deg(60.0), v: 0.35, omega: 0.2 }
}

/// The reference (S4): the line from `(1.2, 0)` m at 45 deg and 0.2 m/s.
pub fn reference() -> Line {
    Line::default()
}

/// The obstacle (S5): a circle of centre `(3.0, 1.8)` m and radius 0.2 m, `d_s = 0.30` m,
/// `d_d = 0.60` m.
pub fn obstacles() -> [Obstacle; 1] {
    [Obstacle::new(Shape::Circle { center: [3.0, 1.8], radius: 0.2 }, Avoidance::default())]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hand_values() {
        // N = round(T / Ts)
        assert_eq!(STEPS, libm::round(DURATION / STEP) as u64);
        // tau_d(2) = (0.5 + sin 1, 0.2 sin 1.6)
        let d = disturbance(2.0);
        assert_eq!(d, [0.5 + libm::sin(1.0), 0.2 * libm::sin(1.6)]);
        assert_eq!(disturbance(0.0), [0.5, 0.0]);
        assert!((initial_state().theta - core::f64::consts::FRAC_PI_3).abs() < 1e-15);
    }
}
