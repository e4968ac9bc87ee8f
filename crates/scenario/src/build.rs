//! From a (validated, resolved) scenario to what a run is made of: the controller's parameters,
//! the plant's true model, the obstacles in the core's form, the reference, and the control
//! session that joins the controller-side pieces. The one place where the text model meets the
//! crates that compute, so that every front end (the simulator, the C ABI, Python, the
//! playground, the ROS 2 node) builds the same thing from the same file.

use wmr_core::controller::KinematicLaw;
use wmr_core::footprint::Footprint;
use wmr_core::math::deg;
use wmr_core::reference::{Circle, Goal, Lemniscate, Line, Sinusoid};
use wmr_core::{Avoidance, ControllerParams, Drive, LawParams, Measurement, Obstacle, Plant, RobotParams};
use wmr_nav::goal::{Goal as GoalTarget, GoalPlanner, GoalSettings};
use wmr_nav::planner::PlanSettings;
use wmr_nav::reference::{Ends, Spline};
use wmr_nav::{LocalMap, Navigator, ObstacleMap, Reference, Session};

use crate::diagnostic::Severity;
use crate::load;
use crate::scenario::{Drive as DriveKind, KinematicLawKind, LawKind, Perception, ReferenceCfg, Scenario, SplineEnd};

/// The controller's nominal model: the `[nominal]` table, each absent key the robot's.
pub fn nominal(s: &Scenario) -> RobotParams {
    let (r, n) = (&s.robot, &s.nominal);
    RobotParams {
        mass: n.mass.unwrap_or(r.mass),
        inertia: n.inertia.unwrap_or(r.inertia),
        com_offset: n.com_offset.unwrap_or(r.com_offset),
        half_track: n.half_track.unwrap_or(r.half_track),
        wheel_radius: n.wheel_radius.unwrap_or(r.wheel_radius),
    }
}

/// The core's controller parameters of a scenario: the chosen laws with their tables.
pub fn controller_params(s: &Scenario) -> ControllerParams {
    let c = &s.controller;
    let kinematic_law = match c.kinematic_law {
        KinematicLawKind::Potential => KinematicLaw::Potential,
        KinematicLawKind::Kanayama => KinematicLaw::Kanayama(c.kanayama),
        KinematicLawKind::Dwa => KinematicLaw::Dwa(c.dwa.unwrap_or_default()),
    };
    let law = match c.law {
        LawKind::Eso => LawParams::Eso(c.eso),
        LawKind::Pd => LawParams::Pd(c.pd),
        LawKind::Ladrc => LawParams::Ladrc(c.ladrc),
        LawKind::ComputedTorque => LawParams::ComputedTorque(c.computed_torque),
    };
    ControllerParams {
        nominal: nominal(s),
        kinematic: c.kinematic,
        kinematic_law,
        law,
        observer: s.observer,
        torque_limit: s.robot.torque_limit,
        safety: c.safety,
        footprint: footprint(s),
        drive: match s.robot.drive {
            DriveKind::Torque => Drive::Torque,
            DriveKind::Velocity => Drive::Velocity(c.velocity.unwrap_or_default()),
        },
        // seeing through a lidar that does not see all round, backwards only slowly
        reverse_speed_limit: match (s.sensors.perception, &s.sensors.lidar) {
            (Perception::Lidar, Some(l)) if l.fov_deg < 360.0 => Some(c.local_map.unwrap_or_default().reverse_speed),
            _ => None,
        },
    }
}

/// The robot's footprint: the polygon of `robot.footprint` (validated convex), or a point.
pub fn footprint(s: &Scenario) -> Footprint {
    s.footprint()
}

/// The plant (true parameters) of a scenario.
pub fn plant(s: &Scenario) -> Plant {
    let r = &s.robot;
    Plant {
        robot: RobotParams {
            mass: r.mass,
            inertia: r.inertia,
            com_offset: r.com_offset,
            half_track: r.half_track,
            wheel_radius: r.wheel_radius,
        },
        friction: s.friction,
    }
}

/// The obstacles of a scenario in the core's form.
pub fn obstacles(s: &Scenario) -> Vec<Obstacle> {
    s.obstacles
        .iter()
        .map(|o| {
            let (d_s, d_d) = o.radii(&s.avoidance);
            Obstacle {
                shape: o.shape(),
                avoidance: Avoidance { d_s, d_d },
                velocity: o.velocity(),
                turn_back_every: o.turn_back_every().unwrap_or(0.0),
            }
        })
        .collect()
}

/// The reference of a scenario (validated: numbers finite, a spline with at least two points
/// and increasing times; anything else gives a reference that still evaluates without
/// panicking).
pub fn reference(cfg: &ReferenceCfg) -> Reference {
    match cfg {
        ReferenceCfg::Line { start, heading_deg, speed } => {
            Reference::Line(Line::new(*start, deg(*heading_deg), *speed))
        }
        ReferenceCfg::Circle { center, radius, speed, start_angle_deg } => Reference::Circle(Circle {
            center: *center,
            radius: *radius,
            speed: *speed,
            start_angle: deg(*start_angle_deg),
        }),
        ReferenceCfg::Lemniscate { center, half_width, half_height, period, rotation_deg } => {
            Reference::Lemniscate(Lemniscate {
                center: *center,
                half_width: *half_width,
                half_height: *half_height,
                period: *period,
                rotation: deg(*rotation_deg),
            })
        }
        ReferenceCfg::Sinusoid { start, heading_deg, speed, amplitude, wavelength, phase_deg } => {
            Reference::Sinusoid(Sinusoid {
                start: *start,
                heading: deg(*heading_deg),
                speed: *speed,
                amplitude: *amplitude,
                wavelength: *wavelength,
                phase: deg(*phase_deg),
            })
        }
        ReferenceCfg::Waypoints { points, end_condition, start_velocity, end_velocity } => {
            let ends = match end_condition {
                SplineEnd::Natural => Ends::Natural,
                SplineEnd::Clamped => {
                    Ends::Clamped(start_velocity.unwrap_or([0.0; 2]), end_velocity.unwrap_or([0.0; 2]))
                }
            };
            Reference::Spline(Spline::new(points, ends))
        }
        ReferenceCfg::Goal { goal, heading_deg, .. } => {
            Reference::Goal(Goal { position: *goal, heading: deg(heading_deg.unwrap_or(0.0)) })
        }
    }
}

/// The control session of a (validated) scenario: its controller ([`controller_params`]), its
/// reference, its obstacles and detection range, its period (`simulation.step`, or the command
/// period of a velocity-driven robot, [`Scenario::control_period`]), and its detour planner.
pub fn session(scenario: &Scenario) -> Session {
    let s = scenario.clone().resolve();
    let params = controller_params(&s);
    let obstacles = obstacles(&s);
    let max_d_s = obstacles.iter().map(|o| o.avoidance.d_s).fold(s.avoidance.safe_distance, f64::max);
    let goal = goal_planner(&s, &params, max_d_s);
    // going to a goal, the goal planner plans around what is in the way: no detour planner
    let navigator = s.controller.detour.filter(|d| d.enabled && goal.is_none()).map(|p| {
        let max_d_s = obstacles.iter().map(|o| o.avoidance.d_s).fold(0.0, f64::max);
        Navigator::new(p, max_d_s, params.footprint.inner_radius())
    });
    // the map's grid lists what the safety layer and the planner look at (from a footprint's
    // edge: as far again as the footprint reaches from P0)
    let mut range = params
        .safety
        .filter(|p| p.enabled)
        .map_or(0.0, |p| p.range)
        .max(navigator.as_ref().map_or(0.0, |n| n.range()))
        .max(goal.as_ref().map_or(0.0, |g| g.range()));
    let reach = params.footprint.outer_radius();
    if reach > 0.0 {
        range = range.max(s.avoidance.detection_distance) + reach;
    }
    let lidar = s.sensors.perception == Perception::Lidar;
    // seeing through a lidar, the controller is told of no obstacle at all
    let told = if lidar { Vec::new() } else { obstacles };
    let map = ObstacleMap::new(told, s.sensors.detection_range, s.robot.footprint_radius).with_safety_range(range);
    let mut session =
        Session::from_params(params, reference(&s.reference), map, s.robot.footprint_radius, s.control_period());
    if lidar {
        let a = &s.avoidance;
        let avoidance = Avoidance { d_s: a.safe_distance, d_d: a.detection_distance };
        session = session.with_local_map(LocalMap::new(s.controller.local_map.unwrap_or_default(), avoidance));
    }
    if let Some(g) = goal {
        session = session.with_goal(g);
    }
    match navigator {
        Some(n) => session.with_navigator(n),
        None => session,
    }
}

/// The goal planner of a goal reference: the grid settings of `[controller.detour]` (or its
/// defaults), the goal's speed limit, and the deceleration the safety layer counts on (1 m/s^2
/// without one) as the profile's acceleration.
pub fn goal_planner(s: &Scenario, params: &ControllerParams, max_d_s: f64) -> Option<GoalPlanner> {
    let ReferenceCfg::Goal { goal, heading_deg, tolerance, speed_limit } = &s.reference else { return None };
    let d = s.controller.detour.unwrap_or_default();
    let n = &params.nominal;
    let accel =
        params.safety.filter(|p| p.enabled).map_or(1.0, |p| p.brake(n.mass, n.wheel_radius, params.torque_limit));
    let inflate = params.footprint.inner_radius();
    let settings = GoalSettings {
        plan: PlanSettings {
            resolution: d.resolution,
            window_margin: d.window_margin,
            clearance: d.clearance,
            hard_clearance: d.hard_clearance,
            range: max_d_s + d.clearance + 2.0 * d.resolution + inflate,
            inflate,
            optimistic: true,
            footprint: if d.fit_footprint { params.footprint } else { wmr_core::footprint::Footprint::Point },
            body_margin: 0.0,
        },
        max_cells: d.max_cells,
        lookahead: d.lookahead,
        replan: d.replan,
        accel,
        stall_time: d.stall_time,
        backoff: d.backoff,
        turn_first: deg(d.turn_first_deg),
    };
    let target =
        GoalTarget { position: *goal, heading: heading_deg.map(deg), tolerance: *tolerance, speed_limit: *speed_limit };
    Some(GoalPlanner::new(target, settings))
}

/// The initial measurement of a scenario's robot without sensor noise (its initial state),
/// m, rad, m/s, rad/s.
pub fn initial_measurement(s: &Scenario) -> Measurement {
    let i = &s.robot.initial;
    Measurement { x: i.x, y: i.y, theta: deg(i.heading_deg), v: i.v, omega: i.omega }
}

/// The errors of a scenario text, one per line, rendered as the CLI renders them.
pub fn render_errors(e: &load::ScenarioError) -> String {
    e.diagnostics
        .iter()
        .filter(|d| d.severity == Severity::Error)
        .map(|d| load::render(&e.origin, &e.source, d))
        .collect::<Vec<_>>()
        .join("\n")
}

/// Load and validate a scenario text (TOML) as `wmr run` does, then apply the law preset `law`
/// (`wmr laws`; `None`, `""` or `"scenario"` keep the scenario's own controller).
pub fn scenario_from_text(text: &str, origin: &str, law: Option<&str>) -> Result<Scenario, String> {
    let mut s = load::from_str(text, origin, &[]).map_err(|e| render_errors(&e))?.scenario;
    apply_law(&mut s, law)?;
    Ok(s)
}

/// Apply the law preset `law` (`wmr laws`); `None`, `""` and `"scenario"` keep the scenario's
/// own controller. The error names the presets.
pub fn apply_law(s: &mut Scenario, law: Option<&str>) -> Result<(), String> {
    match law.filter(|l| !l.is_empty() && *l != "scenario") {
        Some(l) => crate::laws::apply_law(s, l),
        None => Ok(()),
    }
}

/// The shipped scenario `name` (`wmr scenarios`), with the law preset `law` as in
/// [`scenario_from_text`].
pub fn scenario_from_name(name: &str, law: Option<&str>) -> Result<Scenario, String> {
    let s = crate::shipped::find(name).ok_or_else(|| {
        format!("no shipped scenario named `{name}`; shipped: {}", crate::shipped::names().join(", "))
    })?;
    scenario_from_text(s.text, s.name, law)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_reference_kind_builds_from_the_scenario() {
        let cfgs: Vec<ReferenceCfg> = toml::from_str::<std::collections::BTreeMap<String, Vec<ReferenceCfg>>>(
            r#"
            r = [
              { kind = "line", start = [1.2, 0.0], heading_deg = 45.0, speed = 0.2 },
              { kind = "circle", center = [0.0, 0.0], radius = 2.0, speed = 0.3 },
              { kind = "lemniscate", center = [0.0, 0.0], half_width = 2.0, half_height = 1.0, period = 60.0 },
              { kind = "sinusoid", start = [0.0, 0.0], heading_deg = 0.0, speed = 0.2, amplitude = 0.5, wavelength = 4.0 },
              { kind = "waypoints", points = [[0.0, 0.0, 0.0], [10.0, 1.0, 1.0]] },
              { kind = "goal", position = [2.0, 3.0] },
            ]"#,
        )
        .unwrap()
        .remove("r")
        .unwrap();
        for c in &cfgs {
            let r = reference(c);
            for k in 1..100 {
                let t = 0.61 * k as f64;
                let s = r.sample(t);
                assert!(s.pos.iter().chain(&s.vel).chain(&s.acc).all(|v| v.is_finite()) && s.heading.is_finite());
            }
        }
        assert_eq!(reference(&cfgs[0]).sample(3.0), Line::default().sample(3.0));
    }
}
