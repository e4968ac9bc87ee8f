//! The true world: every obstacle at its true position, against which collisions, avoidance
//! violations and clearances are judged (SPEC S9), whatever the controller knows of it.
//!
//! The simulator keeps it apart from the obstacles the controller is told about (the control
//! session's [`ObstacleMap`], where a detection range decides what is known): the truth is
//! consulted from the robot's true position at every tick, the controller's map from what its
//! sensors say. Both use the same index ([`ObstacleMap`]), so a world of hundreds of obstacles
//! costs about what the near ones cost.

use wmr_core::footprint::Body;
use wmr_core::{Obstacle, Vec2};
pub use wmr_nav::obstacles::Contact;
use wmr_nav::ObstacleMap;

/// Every obstacle of a run, indexed for the nearest-distance query.
#[derive(Clone, Debug)]
pub struct World {
    map: ObstacleMap,
}

impl World {
    /// The world of `obstacles`, indexed for queries from as far as `reach` (m): a point robot's
    /// footprint radius, or what a footprint polygon needs (its reach plus `d_d`).
    pub fn new(obstacles: Vec<Obstacle>, reach: f64) -> Self {
        Self { map: ObstacleMap::new(obstacles, None, reach) }
    }

    /// Every obstacle (at `t = 0`; each moves with its constant velocity).
    pub fn obstacles(&self) -> &[Obstacle] {
        self.map.truth()
    }

    /// The true distances at `z` (m), time `t` (s), for a robot of footprint radius
    /// `footprint` (m, at most the one given to [`new`](Self::new)).
    #[inline]
    pub fn contact(&self, z: Vec2, t: f64, footprint: f64) -> Contact {
        self.map.contact(z, t, footprint)
    }

    /// The true distances from a footprint polygon placed at the robot's true pose ([`Body`]):
    /// from its edge, a collision below zero.
    #[inline]
    pub fn contact_body(&self, body: &Body, t: f64) -> Contact {
        self.map.contact_body(body, t, 0.0)
    }
}
