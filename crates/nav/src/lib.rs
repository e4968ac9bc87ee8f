//! # wmr-nav: the controller's parts that need memory
//!
//! `wmr-core` is the control core: `no_std`, no heap, every piece a `Copy` struct. What a
//! controller needs beyond it lives here, on the controller's side of every boundary (the
//! simulator, the C ABI, Python, the wasm playground and the ROS 2 node all use it the same
//! way):
//!
//! - [`session`]: the controller as a component, stepped once per control period by someone
//!   else's loop (measurement in, wheel torques out);
//! - [`obstacles`]: the obstacles the controller is told about, indexed, and which it knows;
//! - [`detour`]: the detour planner that gets the robot out of the potential's local minima;
//! - [`goal`]: going to a goal: a planned path with a speed profile as the reference;
//! - [`planner`]: the grid planner both plan with;
//! - [`local_map`]: the controller's own map when it sees only scans ([`scan`]);
//! - [`reference`]: the references, with the waypoint spline's storage.
//!
//! The crate is `no_std` with `alloc` when built without its `std` feature: every buffer is
//! sized when a piece is built and never grows, so a firmware with a heap it fills once at
//! start-up can carry these pieces too. Nothing allocates per step.

#![forbid(unsafe_code)]
#![cfg_attr(not(feature = "std"), no_std)]

extern crate alloc;

pub mod detour;
pub mod goal;
pub mod local_map;
mod math;
pub mod obstacles;
pub mod planner;
pub mod reference;
pub mod scan;
pub mod session;
pub mod tracks;

pub use detour::{DetourParams, Navigator};
pub use local_map::{LocalMap, LocalMapParams};
pub use obstacles::ObstacleMap;
pub use reference::Reference;
pub use session::Session;
