//! # wmr-core: the control core
//!
//! Everything a controller on a robot needs and nothing else: the reduced dynamic model of a
//! differential-drive robot (SPEC S1), Han's `fal` and angle wrapping, the extended state
//! observer (S7), the obstacle avoidance potential with its gradient and Hessian-vector product
//! (S5), the kinematic law (S6) and the dynamic laws (S8).
//!
//! The crate is `no_std`, makes no heap allocation and is deterministic: every function is a
//! pure function of its arguments, and every stateful piece is a struct holding its
//! *parameters* (immutable during a run) and its *state* (updated by `step`). Time is never
//! read from a clock; the caller passes the sampling period.
//!
//! Units are SI throughout: metres, seconds, radians, kilograms, newtons, newton-metres.
//!
//! ```
//! use wmr_core::math::fal;
//! // Inside the linear band fal is e / delta^(1 - alpha); outside it is sign(e) |e|^alpha.
//! assert!((fal(0.005, 0.5, 0.01) - 0.05).abs() < 1e-15);
//! assert!((fal(-4.0, 0.5, 0.01) + 2.0).abs() < 1e-15);
//! ```
#![forbid(unsafe_code)]
#![cfg_attr(not(any(test, feature = "std")), no_std)]

// `wmr_core::...` paths in the parameter tables' serde attributes resolve inside this crate too
extern crate self as wmr_core;

pub mod controller;
#[cfg(feature = "dwa")]
pub mod dwa;
pub mod dynamic;
pub mod footprint;
pub mod geometry;
pub mod kanayama;
pub mod kinematic;
pub mod math;
pub mod observer;
pub mod paper;
pub mod params;
pub mod plant;
pub mod potential;
pub mod ray;
pub mod reference;
pub mod safety;

pub use controller::{Command, Controller, ControllerParams, KinematicLaw, LawParams, Measurement};
pub use geometry::Shape;
pub use kanayama::KanayamaParams;
pub use kinematic::{HeadingMode, KinematicParams};
pub use observer::{Eso, EsoParams};
pub use plant::{Forcing, Friction, Plant, PlantState, Rk4Step, RobotParams, Stage};
pub use potential::{Avoidance, Obstacle, PotentialEval, PotentialField};
pub use reference::RefSample;

/// A two-vector `[x, y]` (or `[v, omega]` for the two velocity channels).
pub type Vec2 = [f64; 2];
