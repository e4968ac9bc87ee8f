//! People crossing the robot's way (`[random_people]`): moving circles timed to meet the
//! robot's way while the robot is there.
//!
//! The robot's way is the straight line from its start `S` to the goal `G` for a goal
//! reference, travelled at the assumed `robot_speed` (`T = |G - S| / robot_speed`), or the
//! reference itself for a timed one (`T = simulation.duration`). Each person draws, from the
//! episode's stream, in this order: a speed `u`, a radius, whether it paces (with probability
//! `pacing`), a pacing length, a meeting fraction `f` (from `meet`), a crossing angle `phi`
//! and a side. It meets the way at `M`, the way's point at `t_m = f T`, crossing it at `phi`
//! from the way's direction there (to the left or the right, evenly). A person who crosses
//! straight on walks at `u` along that direction and is at `M` at `t_m`. A person who paces
//! walks back and forth along the same line, turning back every `pace_length / u` seconds
//! (`turn_back_every`), and is at `M` at `t_m` too (its way of `pace_length` holds `M`). A
//! draw that puts a person's surface within `max(footprint, d_s) + start_margin` of the start
//! at `t = 0` is drawn again.
//!
//! People ignore the static obstacles (they walk through them): they stand for what a robot
//! meets in an open space; with a cellular world, keep `meet` where the way is open, or accept
//! people who walk through the cylinders.

use rand::RngExt;
use rand_chacha::ChaCha8Rng;
use wmr_scenario::scenario::{ObstacleCfg, ReferenceCfg};
use wmr_scenario::Scenario;

use crate::spec::{RandomPeople, Span};

/// A value drawn from a span (no draw when it is one value).
fn draw(r: &mut ChaCha8Rng, s: Span) -> f64 {
    match s.bounds() {
        [lo, hi] if lo == hi => lo,
        [lo, hi] => r.random_range(lo..=hi),
    }
}

/// Where the triangle wave of slope +-1 between 0 and `period` is at `t` (s), as the core's
/// back-and-forth obstacles move (`wmr_core::Obstacle::turn_back_every`).
fn triangle(t: f64, period: f64) -> f64 {
    let u = t.rem_euclid(2.0 * period);
    if u <= period {
        u
    } else {
        2.0 * period - u
    }
}

/// The robot's way: where the robot is assumed to be at a fraction of its trip.
enum Way {
    /// A straight line from `start` to `goal` in `duration` seconds.
    Line { start: [f64; 2], goal: [f64; 2], duration: f64 },
    /// A timed reference over the run.
    Timed { reference: wmr_nav::Reference, duration: f64 },
}

impl Way {
    fn of(cfg: &RandomPeople, s: &Scenario) -> Result<Way, String> {
        let start = [s.robot.initial.x, s.robot.initial.y];
        Ok(match &s.reference {
            ReferenceCfg::Goal { goal, speed_limit, .. } => {
                let speed = cfg.robot_speed.unwrap_or(0.5 * speed_limit);
                let len = (goal[0] - start[0]).hypot(goal[1] - start[1]);
                if !(speed > 0.0 && len > 0.0) {
                    return Err(format!(
                        "random_people: the goal is {len} m from the start at an assumed {speed} m/s: the people have no \
                         way to cross"
                    ));
                }
                Way::Line { start, goal: *goal, duration: len / speed }
            }
            other => Way::Timed { reference: wmr_scenario::build::reference(other), duration: s.simulation.duration },
        })
    }

    /// The time, the point and the way's unit direction at fraction `f` of the trip.
    fn at(&self, f: f64) -> (f64, [f64; 2], [f64; 2]) {
        match self {
            Way::Line { start, goal, duration } => {
                let d = [goal[0] - start[0], goal[1] - start[1]];
                let len = d[0].hypot(d[1]);
                (f * duration, [start[0] + f * d[0], start[1] + f * d[1]], [d[0] / len, d[1] / len])
            }
            Way::Timed { reference, duration } => {
                let t = f * duration;
                let s = reference.sample(t);
                let speed = s.vel[0].hypot(s.vel[1]);
                let dir = if speed > 1e-9 {
                    [s.vel[0] / speed, s.vel[1] / speed]
                } else {
                    [s.heading.cos(), s.heading.sin()]
                };
                (t, s.pos, dir)
            }
        }
    }
}

/// Add the episode's people to a scenario (named `person 1`, `person 2`, ...); returns how
/// many. After `1000 (count + 1)` draws the episode gives up with a message.
pub fn add_people(cfg: &RandomPeople, s: &mut Scenario, r: &mut ChaCha8Rng) -> Result<usize, String> {
    let [c0, c1] = cfg.count.bounds();
    let count = if c0 == c1 { c0 } else { r.random_range(c0..=c1) };
    let way = Way::of(cfg, s)?;
    let start = [s.robot.initial.x, s.robot.initial.y];
    let keep = s.robot.footprint_radius.max(s.avoidance.safe_distance) + cfg.start_margin;
    let (mut placed, mut tries) = (0u64, 0u64);
    while placed < count {
        tries += 1;
        if tries > 1000 * (count + 1) {
            return Err(format!(
                "random_people: placed {placed} of {count} people after {} draws, the others all within {keep:.3} m of the \
                 start at t = 0 (max(footprint, d_s) + start_margin); lower `start_margin`, or move `meet` further along \
                 the way",
                tries - 1
            ));
        }
        let u = draw(r, cfg.speed);
        let radius = draw(r, cfg.radius);
        let paces = r.random::<f64>() < cfg.pacing;
        let pace = draw(r, cfg.pace_length);
        let (t_m, m, along) = way.at(draw(r, cfg.meet));
        let phi = draw(r, cfg.crossing_deg).to_radians() * if r.random_bool(0.5) { 1.0 } else { -1.0 };
        let dir = [along[0] * phi.cos() - along[1] * phi.sin(), along[0] * phi.sin() + along[1] * phi.cos()];
        let v = [u * dir[0], u * dir[1]];
        let (travel, turn_back_every) = if paces {
            let period = pace / u;
            (triangle(t_m, period), Some(period))
        } else {
            (t_m, None)
        };
        let centre = [m[0] - v[0] * travel, m[1] - v[1] * travel];
        if (centre[0] - start[0]).hypot(centre[1] - start[1]) - radius <= keep {
            continue;
        }
        placed += 1;
        s.obstacles.push(ObstacleCfg::Circle {
            name: Some(format!("person {placed}")),
            center: centre,
            radius,
            velocity: Some(v),
            turn_back_every,
            safe_distance: None,
            detection_distance: None,
        });
    }
    Ok(placed as usize)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_triangle_is_the_cores() {
        let o = wmr_core::Obstacle {
            shape: wmr_core::Shape::Circle { center: [0.0, 0.0], radius: 0.2 },
            avoidance: wmr_core::potential::Avoidance { d_s: 0.1, d_d: 0.3 },
            velocity: [1.0, 0.0],
            turn_back_every: 2.5,
        };
        for k in 0..200 {
            let t = 0.137 * k as f64;
            let [x, _] = match o.shape_at(t) {
                wmr_core::Shape::Circle { center, .. } => center,
                _ => unreachable!(),
            };
            assert!((x - triangle(t, 2.5)).abs() < 1e-12, "{t}");
        }
    }
}
