//! The true world and the part of it the controller knows.
//!
//! Collisions, avoidance violations and clearances are always judged against the *true*
//! world: every obstacle, at its true position at `t_k`, from the robot's true position. The
//! controller's potential is computed over the obstacles it *knows*: all of them (the paper),
//! or, with `sensors.detection_range = R`, those whose true surface distance from the true
//! position of P0 has been at most `R` at some tick so far. Once detected an obstacle stays
//! known (a map that is never forgotten: forgetting it would switch the repulsion off behind
//! the robot while it may still be close, and nothing is gained by it), and its geometry and
//! velocity are known exactly from then on. Detection is judged at the tick's true state,
//! before the (possibly delayed) measurement reaches the controller.
//!
//! Far obstacles cost one bounding-circle test per tick (a squared distance, no square root);
//! the lists are preallocated, so a tick never allocates.

use wmr_core::{Obstacle, PotentialEval, PotentialField, Vec2};

/// What the true world says about the robot's position at one tick.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Contact {
    /// Smallest true surface distance `L` over all obstacles, m (`inf` without obstacles).
    pub distance: f64,
    /// Some `L < footprint`.
    pub collided: bool,
    /// Some `L <= d_s`.
    pub violated: bool,
    /// Some `L < d_d`.
    pub in_detection: bool,
}

/// The obstacles, and which of them the controller knows.
#[derive(Clone, Debug)]
pub struct World {
    truth: Vec<Obstacle>,
    range: Option<f64>,
    /// Known obstacles, in the order they were detected (capacity: all of them).
    known: Vec<Obstacle>,
    /// Indices into `truth` of the obstacles not yet known.
    unknown: Vec<usize>,
    /// The largest `max(d_d, d_s)` over obstacles: beyond it an obstacle cannot matter to
    /// the facts but the clearance.
    reach: f64,
}

impl World {
    /// A world of `obstacles`, with an optional detection range (m of surface distance).
    pub fn new(obstacles: Vec<Obstacle>, range: Option<f64>) -> Self {
        let n = obstacles.len();
        let reach = obstacles.iter().map(|o| o.avoidance.d_d.max(o.avoidance.d_s)).fold(0.0, f64::max);
        let (known, unknown) = match range {
            None => (Vec::new(), Vec::new()),
            Some(_) => (Vec::with_capacity(n), (0..n).collect()),
        };
        Self { truth: obstacles, range, known, unknown, reach }
    }

    /// Every obstacle of the true world.
    pub fn truth(&self) -> &[Obstacle] {
        &self.truth
    }

    /// The obstacles the controller knows now.
    #[inline]
    pub fn known(&self) -> &[Obstacle] {
        match self.range {
            None => &self.truth,
            Some(_) => &self.known,
        }
    }

    /// True if the controller knows obstacle `i` (an index into [`truth`](Self::truth)).
    pub fn is_known(&self, i: usize) -> bool {
        self.range.is_none() || !self.unknown.contains(&i)
    }

    /// Detect, from the true position `z` at time `t`, the obstacles within the range.
    #[inline]
    pub fn sense(&mut self, z: Vec2, t: f64) {
        let Some(range) = self.range else { return };
        let mut j = 0;
        while j < self.unknown.len() {
            let ob = &self.truth[self.unknown[j]];
            if !ob.surely_beyond(z, t, range) && ob.distance(z, t) <= range {
                self.known.push(*ob);
                self.unknown.remove(j);
            } else {
                j += 1;
            }
        }
    }

    /// The true distances at `z`, time `t`, for a robot of footprint radius `footprint` (m).
    #[inline]
    pub fn contact(&self, z: Vec2, t: f64, footprint: f64) -> Contact {
        let mut c = Contact { distance: f64::INFINITY, collided: false, violated: false, in_detection: false };
        let floor = self.reach.max(footprint);
        for ob in &self.truth {
            // skip what can neither be the nearest nor change a flag
            if ob.surely_beyond(z, t, floor.max(c.distance)) {
                continue;
            }
            let l = ob.distance(z, t);
            c.distance = c.distance.min(l);
            c.collided |= l < footprint;
            c.violated |= l <= ob.avoidance.d_s;
            c.in_detection |= l < ob.avoidance.d_d;
        }
        c
    }
}

impl PotentialField for World {
    #[inline]
    fn potential(&self, z: Vec2, w: Vec2, t: f64) -> PotentialEval {
        self.known().potential(z, w, t)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use wmr_core::{Avoidance, Shape};

    fn disc(x: f64) -> Obstacle {
        Obstacle::new(Shape::Circle { center: [x, 0.0], radius: 0.2 }, Avoidance::default())
    }

    #[test]
    fn detection_range_is_honoured_and_known_obstacles_stay_known() {
        let mut w = World::new(vec![disc(2.0), disc(5.0), disc(9.0)], Some(1.0));
        assert!(w.known().is_empty());
        // surface distance from (0.5, 0) to the first disc is 1.3 > 1.0
        w.sense([0.5, 0.0], 0.0);
        assert!(w.known().is_empty());
        assert_eq!(w.potential([1.5, 0.0], [0.1, 0.0], 0.0), PotentialEval::default());
        // at (0.81, 0) it is 0.99: known
        w.sense([0.81, 0.0], 0.0);
        assert_eq!(w.known().len(), 1);
        assert!(w.is_known(0) && !w.is_known(1));
        // going back out of range: still known
        w.sense([-10.0, 0.0], 0.0);
        assert_eq!(w.known().len(), 1);
        assert_eq!(w.potential([1.5, 0.0], [0.1, 0.0], 0.0), [disc(2.0)].potential([1.5, 0.0], [0.1, 0.0], 0.0));
        // the true world still judges collisions with unknown obstacles
        let c = w.contact([5.1, 0.0], 0.0, 0.25);
        assert!(c.collided && c.violated && c.in_detection);
        assert!((c.distance - -0.1).abs() < 1e-12);
    }

    #[test]
    fn without_range_everything_is_known() {
        let w = World::new(vec![disc(2.0), disc(5.0)], None);
        assert_eq!(w.known().len(), 2);
        assert!(w.is_known(1));
    }

    #[test]
    fn contact_matches_a_brute_force_minimum() {
        let obs: Vec<Obstacle> = (0..200).map(|i| disc(0.37 * i as f64)).collect();
        let w = World::new(obs.clone(), None);
        for k in 0..500 {
            let z = [0.157 * k as f64 - 3.0, 0.01 * k as f64 - 1.0];
            let c = w.contact(z, 0.0, 0.25);
            let brute = obs.iter().map(|o| o.distance(z, 0.0)).fold(f64::INFINITY, f64::min);
            assert_eq!(c.distance, brute);
            assert_eq!(c.in_detection, obs.iter().any(|o| o.distance(z, 0.0) < 0.6));
        }
    }
}
