//! The detour planner (issue 11, item 3, "getting unstuck"; `docs/laws.md`).
//!
//! A potential field has local minima: between obstacles whose gap is narrower than `2 d_s`,
//! in concave pockets, behind a wall across the reference. The safety layer keeps the robot
//! out of the avoidance regions, so in such places it stops at a barrier and waits for ever.
//! The planner watches for that and, when the straight way to the reference is blocked, plans
//! a way around on a grid of the known obstacles and lets the controller follow it:
//!
//! 1. every `check` seconds, the segment from the measured position to the reference point is
//!    traced (sphere tracing on the clearance `c(z) = min_i (L_i - d_s,i)`): it is clear if
//!    `c >= clearance` all along;
//! 2. when it is blocked, the goal is the first point of the reference, from now to `horizon`
//!    seconds ahead (every 0.25 s), whose clearance is at least `clearance`; a grid of
//!    `resolution` m cells over the box around the robot and the goal (grown by
//!    `window_margin`, at most `max_cells` cells) marks cells with `c < hard_clearance` as
//!    blocked, and A* (8 neighbours, cost = length times `1 + 4 (1 - c / clearance)` where
//!    `c < clearance`) finds the cheapest path; the path is shortened by string pulling, each
//!    shortcut kept only where it is clear by `clearance` (never tighter than the grid path);
//! 3. the controller is handed a carrot, the point `lookahead` m further along the path than
//!    the robot's projection, moving along it at `speed` (zero at the end), in guided mode
//!    ([`wmr_core::Controller::set_guided`]); it replans every `replan` seconds;
//! 4. once the way to the reference has been clear for `release` seconds, normal tracking
//!    resumes.
//!
//! Every buffer is allocated when the planner is built: planning allocates nothing, so the
//! tick loop stays allocation-free. The planner sees only the obstacles the controller knows,
//! from the measured position (it is part of the controller, not of the simulator).

use wmr_core::{RefSample, Vec2};

use wmr_core::params::Valid;

use crate::math::atan2;
use crate::planner::{Clearance, GridPlanner, PlanSettings};
use crate::reference::Reference;

wmr_core::params! {
    /// The planner's parameters, the scenario's `[controller.detour]`. Defaults are the
    /// `enhanced` law's.
    pub struct DetourParams {
        /// On or off: a table that is present is on unless this says otherwise.
        enabled: bool = true; "", Valid::ANY;
        /// The grid cell size.
        resolution: f64 = 0.1; "m", Valid::POSITIVE;
        /// The growth of the planning box around the robot and the goal.
        window_margin: f64 = 3.0; "m", Valid::POSITIVE;
        /// The largest number of grid cells (the cell size grows to respect it).
        max_cells: usize = 40_000; "", Valid::between(16.0, 1_000_000.0);
        /// The clearance `L - d_s` a way must keep to count as clear.
        clearance: f64 = 0.4; "m", Valid::POSITIVE;
        /// The clearance below which a grid cell is blocked.
        hard_clearance: f64 = 0.05; "m", Valid::POSITIVE;
        /// The distance of the followed point (the carrot) ahead of the robot along the path.
        lookahead: f64 = 0.6; "m", Valid::POSITIVE;
        /// The speed of the carrot along the path.
        speed: f64 = 0.6; "m/s", Valid::POSITIVE;
        /// The replanning period while on a detour.
        replan: f64 = 0.5; "s", Valid::POSITIVE;
        /// The period of the line-of-sight check.
        check: f64 = 0.1; "s", Valid::POSITIVE;
        /// How long the way to the reference must stay clear before tracking resumes.
        release: f64 = 0.5; "s", Valid::POSITIVE;
        /// How far ahead on the reference a goal is looked for.
        horizon: f64 = 30.0; "s", Valid::POSITIVE;
        /// Goal references: how long the robot may stand (moving less than 5 cm and turning
        /// less than 0.2 rad) short of the goal before it backs off along its own trail.
        stall_time: f64 = 3.0; "s", Valid::POSITIVE;
        /// Goal references: how far it backs off along its trail, where it has been and so
        /// knows free (0: it never backs off).
        backoff: f64 = 0.4; "m", Valid::NON_NEGATIVE;
        /// Goal references with a polygon footprint: keep a shortcut of the path only where the
        /// polygon, carried along it at its heading, stays out of every `d_s` and can turn onto
        /// it and off it in place (off: the inner disc's test alone, optimistic at the corners).
        fit_footprint: bool = true; "", Valid::ANY;
        /// Goal references: a robot whose heading is more than this from the way to its
        /// reference turns in place towards it first (until within half of it), instead of
        /// reversing towards it into what its lidar does not see (180: never).
        turn_first_deg: f64 = 90.0; "deg", Valid::between(1.0, 180.0);
    }
}

/// The detour planner: parameters, the grid planner, and its state.
#[derive(Clone, Debug)]
pub struct Navigator {
    params: DetourParams,
    settings: PlanSettings,
    grid: GridPlanner,
    guided: bool,
    next_check: f64,
    next_plan: f64,
    clear_since: Option<f64>,
}

/// What the planner tells the controller at one tick.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Guidance {
    /// The carrot, as a reference sample.
    pub sample: RefSample,
    /// Unit vector across the path at the carrot.
    pub across: Vec2,
}

impl Navigator {
    /// A planner for a world whose largest avoidance radius is `max_d_s` (m), for a robot whose
    /// footprint's inner radius is `inflate` (m, 0 for a point robot).
    pub fn new(params: DetourParams, max_d_s: f64, inflate: f64) -> Self {
        Self {
            params,
            settings: PlanSettings {
                resolution: params.resolution,
                window_margin: params.window_margin,
                clearance: params.clearance,
                hard_clearance: params.hard_clearance,
                optimistic: false,
                footprint: wmr_core::footprint::Footprint::Point,
                body_margin: 0.0,
                range: max_d_s + params.clearance + 2.0 * params.resolution + inflate,
                inflate,
            },
            grid: GridPlanner::new(params.max_cells),
            guided: false,
            next_check: 0.0,
            next_plan: 0.0,
            clear_since: None,
        }
    }

    /// The range (m of surface distance) the planner's clearance queries need from the world.
    pub fn range(&self) -> f64 {
        self.settings.range
    }

    /// True while a detour is being followed.
    pub fn guided(&self) -> bool {
        self.guided
    }

    /// Number of plans made (a diagnostic).
    pub fn plans(&self) -> u64 {
        self.grid.plans
    }

    /// The current path (empty when not guided), m.
    pub fn path(&self) -> &[Vec2] {
        if self.guided {
            self.grid.path()
        } else {
            &[]
        }
    }

    /// The carrot's guidance, or `None` for normal tracking, at time `t` (s) for the measured
    /// position `z` (m); `reference` is the true reference the robot tracks.
    pub fn update<W: Clearance + ?Sized>(
        &mut self,
        t: f64,
        z: Vec2,
        reference: &Reference,
        world: &W,
    ) -> Option<Guidance> {
        let p = self.params;
        let s = self.settings;
        if t >= self.next_check {
            self.next_check = t + p.check;
            let r = reference.sample(t).pos;
            let los = GridPlanner::segment_clear(world, z, r, t, p.clearance, &s);
            if !self.guided {
                if !los {
                    self.guided = true;
                    self.next_plan = t;
                    self.clear_since = None;
                }
            } else if los {
                let since = *self.clear_since.get_or_insert(t);
                if t - since >= p.release {
                    self.guided = false;
                }
            } else {
                self.clear_since = None;
            }
        }
        if !self.guided {
            return None;
        }
        if t >= self.next_plan {
            self.next_plan = t + p.replan;
            // the goal: the first point of the reference, from now to `horizon` ahead, that is
            // clear; none, or no way to it: keep tracking the reference (the safety layer keeps
            // the robot safe)
            let steps = libm::ceil(p.horizon / 0.25) as usize;
            let goal = (0..=steps)
                .map(|k| reference.sample(t + 0.25 * k as f64).pos)
                .find(|&g| GridPlanner::clearance(world, g, t, &s) >= p.clearance);
            match goal {
                Some(goal) => {
                    self.grid.plan(world, z, goal, t, &s);
                }
                None => {
                    self.grid.plans += 1;
                    self.grid.clear();
                }
            }
        }
        if self.grid.path().len() < 2 {
            return None;
        }
        Some(self.carrot(z))
    }

    /// The carrot `lookahead` m beyond the robot's projection on the path.
    fn carrot(&self, z: Vec2) -> Guidance {
        let total = self.grid.length();
        let s = (self.grid.progress(z) + self.params.lookahead).min(total);
        let (pos, dir) = self.grid.at(s);
        let speed = if s < total { self.params.speed } else { 0.0 };
        Guidance {
            sample: RefSample {
                pos,
                vel: [speed * dir[0], speed * dir[1]],
                acc: [0.0; 2],
                heading: atan2(dir[1], dir[0]),
            },
            across: [-dir[1], dir[0]],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::obstacles::ObstacleMap;
    use wmr_core::reference::Line;
    use wmr_core::{Avoidance, Obstacle, Shape};

    fn wall_world() -> ObstacleMap {
        // a wall of discs across the line y = x between (3, 1) and (1, 3), with no gap
        let obs: Vec<Obstacle> = (0..9)
            .map(|i| {
                let f = i as f64 / 8.0;
                Obstacle::new(
                    Shape::Circle { center: [3.0 - 2.0 * f, 1.0 + 2.0 * f], radius: 0.15 },
                    Avoidance::default(),
                )
            })
            .collect();
        ObstacleMap::new(obs, None, 0.25).with_safety_range(1.0)
    }

    #[test]
    fn plans_around_a_wall_with_clearance() {
        let world = wall_world();
        let reference = Reference::Line(Line::default());
        let mut nav = Navigator::new(DetourParams::default(), 0.3, 0.0);
        let st = nav.settings;
        // the time at which the paper's line reference is beyond the wall
        let t = (0..2000).map(|k| 0.1 * k as f64).find(|&t| reference.sample(t).pos[0] > 3.2).unwrap();
        let z = [1.2, 1.2];
        let goal = reference.sample(t).pos;
        assert!(!GridPlanner::segment_clear(&world, z, goal, t, 0.4, &st));
        assert!(GridPlanner::segment_clear(&world, [0.0, 0.0], [0.5, 0.5], t, 0.4, &st));
        assert!(nav.grid.plan(&world, z, goal, t, &st));
        let path = nav.grid.path().to_vec();
        assert!(path.len() >= 3, "{path:?}");
        // every segment of the pulled path keeps the hard clearance, and goes around the wall's end
        for w in path.windows(2) {
            assert!(GridPlanner::segment_clear(&world, w[0], w[1], t, 0.05, &st), "{w:?}");
        }
        assert_eq!(*path.last().unwrap(), goal);
        // the carrot is on the path, ahead of the robot, moving at the planner's speed
        nav.guided = true;
        let g = nav.carrot(z);
        let d = (g.sample.pos[0] - z[0]).hypot(g.sample.pos[1] - z[1]);
        assert!((d - 0.6).abs() < 1e-9, "{d}");
        assert!((g.sample.vel[0].hypot(g.sample.vel[1]) - 0.6).abs() < 1e-12);
        assert!((g.across[0] * g.sample.vel[0] + g.across[1] * g.sample.vel[1]).abs() < 1e-12);
    }

    #[test]
    fn a_cloned_planner_plans_what_the_original_plans() {
        // the search is bounded by the buffers' capacities: a clone (a session's reset) that
        // lost them found no path (seen through wmr-ros2's restart)
        let world = wall_world();
        let reference = Reference::Line(Line::default());
        let fresh = Navigator::new(DetourParams::default(), 0.3, 0.0);
        let st = fresh.settings;
        let t = (0..2000).map(|k| 0.1 * k as f64).find(|&t| reference.sample(t).pos[0] > 3.2).unwrap();
        let (z, goal) = ([1.2, 1.2], reference.sample(t).pos);
        let mut used = fresh.clone();
        assert!(used.grid.plan(&world, z, goal, t, &st));
        for mut nav in [fresh.clone(), used.clone()] {
            assert!(nav.grid.plan(&world, z, goal, t, &st));
            assert_eq!(nav.grid.path(), used.grid.path());
        }
    }
}
