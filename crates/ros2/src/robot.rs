//! `wmr-ros2 robot`: wmr's plant as a ROS 2 robot. At every tick `t_k = k Ts` it publishes
//! what its sensors measure (`nav_msgs/Odometry`, and `sensor_msgs/JointState` with the
//! wheel rates and applied efforts), then holds the efforts over `[t_k, t_k+1)` and steps the
//! plant exactly as the simulator does ([`crate::session::RobotPlant`]).
//!
//! - Real time (default): a tick every `Ts` of wall clock; the efforts are the latest command
//!   received (zero before the first), as a ros2_control hardware interface holds them.
//! - `--lockstep`: publish the state of `t_k`, wait for the command *of `t_k`* (its label, see
//!   [`crate::msg::command_label`]), then step. Nothing depends on timing, so a run is
//!   deterministic and ends where `wmr run` ends, bit for bit.
//!
//! A velocity-driven robot (`robot.drive = "velocity"`) takes `geometry_msgs/Twist` (or
//! `TwistStamped`, `--stamped`) on `/cmd_vel`, holds it and runs its wheel-speed loop every
//! tick (docs/velocity.md); in lockstep it waits for the command of each command instant only.
//! With `[sensors.lidar]` it publishes the simulated lidar's scans as `sensor_msgs/LaserScan`
//! at the lidar's rate, stamped with their tick, before that tick's state.
//!
//! At the end it prints the final state as JSON (every number in its shortest round-trip form).

use std::time::{Duration, Instant};

use anyhow::{anyhow, bail, Result};
use clap::Args;
use ros2_client::{Publisher, Subscription};
use rustdds::mio1::{Events, Interest, Poll, Token};
use serde_json::json;
use wmr_core::Measurement;

use crate::dds::{parse_networks, Net};
use crate::msg::{self, *};
use crate::session::RobotPlant;
use crate::Common;

/// `wmr-ros2 robot`.
#[derive(Args, Debug)]
pub struct RobotArgs {
    #[command(flatten)]
    common: Common,
    /// Publish the state of t_k, wait for its command, then step: a deterministic run.
    #[arg(long)]
    lockstep: bool,
    /// Lockstep: give up when the command of a tick has not come after this long, s.
    #[arg(long, default_value_t = 10.0, value_name = "SECONDS")]
    command_timeout: f64,
    /// Wait this long (s) for the controller to be discovered before the first tick.
    #[arg(long, default_value_t = 30.0, value_name = "SECONDS")]
    wait_peer: f64,
    /// Topic of the exact state (`[x, y, theta, v, omega]`, see `controller --exact-state`),
    /// published beside the odometry.
    #[arg(long, default_value = "/wmr/state")]
    exact_state_topic: String,
    /// Frame of the odometry's pose.
    #[arg(long, default_value = "odom")]
    frame: String,
    /// Frame of the odometry's twist.
    #[arg(long, default_value = "base_link")]
    child_frame: String,
    /// Frame of the laser scans.
    #[arg(long, default_value = "laser")]
    laser_frame: String,
    /// End the run, as `wmr run` does, at the first tick the true position is within the
    /// scenario goal's tolerance (a scenario whose reference is a goal).
    #[arg(long)]
    stop_at_goal: bool,
}

const COMMANDS: Token = Token(1);
const CMD_VEL: Token = Token(2);

/// The velocity command subscription: `Twist` or `TwistStamped`.
enum CmdVel {
    Plain(Subscription<Twist>),
    Stamped(Subscription<TwistStamped>),
}

impl CmdVel {
    /// The next command received: its stamp (`None` for a `Twist`) and `[v m/s, omega rad/s]`.
    fn take(&self) -> Option<(Option<Time>, Twist)> {
        match self {
            CmdVel::Plain(s) => s.take().ok().flatten().map(|(t, _)| (None, t)),
            CmdVel::Stamped(s) => s.take().ok().flatten().map(|(t, _)| (Some(t.header.stamp), t.twist)),
        }
    }
}

/// `[v, omega]` of a velocity command, `None` if either is not finite.
fn velocity(t: &Twist) -> Option<[f64; 2]> {
    let nu = [t.linear.x, t.angular.z];
    nu.iter().all(|v| v.is_finite()).then_some(nu)
}

/// A scan as a `sensor_msgs/LaserScan` (angles and limits rounded to `f32`), and its exact
/// geometry for the exact-state message.
fn laser_scan(scan: &wmr_nav::scan::Scan<'_>, stamp: Time, frame: &str, rate: f64) -> (LaserScan, ScanGeometry) {
    let n = scan.ranges.len();
    let msg = LaserScan {
        header: Header { stamp, frame_id: frame.into() },
        angle_min: scan.angle_min as f32,
        angle_max: scan.angle(n.saturating_sub(1)) as f32,
        angle_increment: scan.angle_increment as f32,
        time_increment: 0.0,
        scan_time: (1.0 / rate) as f32,
        range_min: scan.range_min as f32,
        range_max: scan.range_max as f32,
        ranges: scan.ranges.to_vec(),
        intensities: Vec::new(),
    };
    (msg, [scan.angle_min, scan.angle_increment, scan.range_min, scan.range_max])
}

/// The true plant's wheel geometry `(r, b)`, m.
fn geometry(s: &wmr_scenario::Scenario) -> (f64, f64) {
    (s.robot.wheel_radius, s.robot.half_track)
}

fn odometry(m: &Measurement, stamp: Time, frame: &str, child: &str) -> Odometry {
    Odometry {
        header: Header { stamp, frame_id: frame.into() },
        child_frame_id: child.into(),
        pose: PoseWithCovariance {
            pose: Pose { position: Point { x: m.x, y: m.y, z: 0.0 }, orientation: msg::planar_quaternion(m.theta) },
            covariance: Covariance::default(),
        },
        twist: TwistWithCovariance {
            twist: Twist {
                linear: Vector3 { x: m.v, ..Default::default() },
                angular: Vector3 { z: m.omega, ..Default::default() },
            },
            covariance: Covariance::default(),
        },
    }
}

struct Io {
    odom: Publisher<Odometry>,
    scans: Option<Publisher<LaserScan>>,
    exact: Publisher<Float64MultiArray>,
    joints: Publisher<JointState>,
    names: [String; 2],
    geometry: (f64, f64),
    left_first: bool,
    frame: String,
    child: String,
}

impl Io {
    /// Publish the tick's scan (if any), then its joint state, exact state and odometry.
    fn publish(
        &self,
        m: &Measurement,
        stamp: Time,
        applied: [f64; 2],
        scan: Option<&(LaserScan, ScanGeometry)>,
    ) -> Odometry {
        if let (Some(p), Some((s, _))) = (&self.scans, scan) {
            let _ = p.publish(s.clone());
        }
        // the joint state first: a controller that takes its wheel rates steps on the odometry
        let (r, b) = self.geometry;
        let _ = self.joints.publish(JointState {
            header: Header { stamp, frame_id: self.child.clone() },
            name: self.names.to_vec(),
            position: Vec::new(),
            velocity: vec![(m.v + b * m.omega) / r, (m.v - b * m.omega) / r],
            effort: applied.to_vec(),
        });
        let o = odometry(m, stamp, &self.frame, &self.child);
        let _ =
            self.exact.publish(msg::exact_state_with_scan(stamp, [m.x, m.y, m.theta, m.v, m.omega], scan.map(|s| s.1)));
        let _ = self.odom.publish(o.clone());
        o
    }

    /// `(tau_r, tau_l)` of a command, `None` if it does not hold two finite efforts.
    fn wheels(&self, c: &Float64MultiArray) -> Option<[f64; 2]> {
        let off = c.layout.data_offset as usize;
        match c.data.get(off..) {
            Some(&[a, b]) if a.is_finite() && b.is_finite() => Some(if self.left_first { [b, a] } else { [a, b] }),
            _ => None,
        }
    }
}

/// Run the robot node over the scenario's whole duration (or to its goal, `--stop-at-goal`).
pub fn run(a: RobotArgs) -> Result<()> {
    let c = &a.common;
    let scenario = c.scenario(None)?;
    let resolved = scenario.clone().resolve();
    let mut plant = RobotPlant::new(&scenario);
    let ts = plant.period();
    let period_ns = (ts * 1e9).round() as i64;
    let velocity_driven = !resolved.robot.drive.is_torque();
    let every = if velocity_driven { resolved.command_every().max(1) } else { 1 };
    let lidar_rate = plant.lidar().map(|l| l.rate);
    let mut net = Net::open("wmr_robot", c.domain()?, &parse_networks(&c.networks)?)?;
    let io = Io {
        odom: net.publisher(&c.odom_topic, ("nav_msgs", "Odometry"), c.state_qos)?,
        scans: match lidar_rate {
            Some(_) => Some(net.publisher(&c.scan_topic, ("sensor_msgs", "LaserScan"), c.scan_qos)?),
            None => None,
        },
        exact: net.publisher(&a.exact_state_topic, ("std_msgs", "Float64MultiArray"), c.state_qos)?,
        joints: net.publisher(&c.joint_states_topic, ("sensor_msgs", "JointState"), c.state_qos)?,
        names: c.joint_names()?,
        geometry: geometry(&resolved),
        left_first: c.left_first()?,
        frame: a.frame.clone(),
        child: a.child_frame.clone(),
    };
    let mut poll = Poll::new()?;
    let (commands, cmd_vel): (Option<Subscription<Float64MultiArray>>, Option<CmdVel>) = if velocity_driven {
        let sub = if c.stamped {
            let mut s: Subscription<TwistStamped> =
                net.subscription(&c.cmd_vel_topic, ("geometry_msgs", "TwistStamped"), c.command_qos)?;
            poll.registry().register(&mut s, CMD_VEL, Interest::READABLE)?;
            CmdVel::Stamped(s)
        } else {
            let mut s: Subscription<Twist> =
                net.subscription(&c.cmd_vel_topic, ("geometry_msgs", "Twist"), c.command_qos)?;
            poll.registry().register(&mut s, CMD_VEL, Interest::READABLE)?;
            CmdVel::Plain(s)
        };
        (None, Some(sub))
    } else {
        let mut s: Subscription<Float64MultiArray> =
            net.subscription(&c.command_topic, ("std_msgs", "Float64MultiArray"), c.command_qos)?;
        poll.registry().register(&mut s, COMMANDS, Interest::READABLE)?;
        (Some(s), None)
    };
    let mut events = Events::with_capacity(16);
    let start = Instant::now();
    // discovery: both of our endpoints matched before the first tick
    let cmd_guid = match (&commands, &cmd_vel) {
        (Some(s), _) => s.guid(),
        (None, Some(CmdVel::Plain(s))) => s.guid(),
        (None, Some(CmdVel::Stamped(s))) => s.guid(),
        (None, None) => unreachable!("a command subscription is made above"),
    };
    let odom_guid = io.odom.guid();
    loop {
        for p in net.poll_events() {
            eprintln!("wmr-ros2 robot: {p}");
        }
        if net.is_matched(odom_guid) && net.is_matched(cmd_guid) {
            break;
        }
        if start.elapsed().as_secs_f64() > a.wait_peer {
            bail!(
                "no controller discovered within {} s (odometry matched: {}, commands matched: {})",
                a.wait_peer,
                net.is_matched(odom_guid),
                net.is_matched(cmd_guid)
            );
        }
        poll.poll(&mut events, Some(Duration::from_millis(10)))?;
    }
    // a controller that sees through the lidar subscribes to the scans: give it up to 2 s more
    // to match them, so that the first scan is not sent into the void (one that does not
    // subscribe does not hold the run up longer)
    if let Some(p) = &io.scans {
        let until = Instant::now() + Duration::from_secs(2);
        while !net.is_matched(p.guid()) && Instant::now() < until {
            for p in net.poll_events() {
                eprintln!("wmr-ros2 robot: {p}");
            }
            poll.poll(&mut events, Some(Duration::from_millis(10)))?;
        }
    }
    let discovered = start.elapsed().as_secs_f64();
    eprintln!(
        "wmr-ros2 robot: controller discovered after {discovered:.3} s; {} ticks of {} ms{}{}{}",
        plant.last_tick() + 1,
        ts * 1e3,
        if a.lockstep { ", lockstep" } else { ", real time" },
        if velocity_driven {
            format!(", velocity commands on {} every {} ticks", c.cmd_vel_topic, every)
        } else {
            String::new()
        },
        lidar_rate.map_or(String::new(), |r| format!(", scans on {} at {r} Hz", c.scan_topic)),
    );
    let (mut ignored, mut bad, mut resent, mut inexact) = (0u64, 0u64, 0u64, 0u64);
    let (mut scans_published, mut velocity_commands) = (0u64, 0u64);
    let mut applied = [0.0; 2];
    let mut held = [0.0; 2];
    let mut reached = false;
    let run_start = Instant::now();
    loop {
        let k = plant.tick() as i64;
        let stamp = Time::from_nanos(k * period_ns).ok_or_else(|| anyhow!("tick {k}: time out of range"))?;
        let m = plant.measure();
        let scan = match plant.scan() {
            Some(s) => Some(laser_scan(&s, stamp, &a.laser_frame, lidar_rate.unwrap_or(1.0))),
            None => None,
        };
        if !a.lockstep {
            // real time: tick k at start + k Ts
            let due = run_start + Duration::from_nanos((k * period_ns) as u64);
            while Instant::now() < due {
                let left = due - Instant::now();
                poll.poll(&mut events, Some(left.saturating_sub(Duration::from_millis(1))))?;
            }
        }
        let instant = plant.tick() % every == 0;
        if let (Some(sub), true, true) = (&cmd_vel, a.lockstep, instant) {
            // lockstep: a velocity command left over (an answer to a resent state) is not this
            // instant's
            while sub.take().is_some() {
                ignored += 1;
            }
        }
        let sent = io.publish(&m, stamp, applied, scan.as_ref());
        scans_published += u64::from(scan.is_some());
        if msg::yaw(&sent.pose.pose.orientation) != m.theta {
            inexact += 1;
        }
        if a.stop_at_goal && plant.reached_goal() {
            reached = true;
            break;
        }
        let last = plant.tick() >= plant.last_tick();
        let wait_for_command = a.lockstep && instant;
        if last && !wait_for_command {
            break;
        }
        // in lockstep the last instant's answer is waited for too, though not applied: it shows
        // the controller has had every state (those between two instants of a velocity-driven
        // robot are not waited for, and a robot that exits at once can take the last of them
        // with it, undelivered)
        if wait_for_command {
            let asked = Instant::now();
            let mut last_send = asked;
            let got = 'wait: loop {
                match (&commands, &cmd_vel) {
                    (Some(cmds), _) => {
                        while let Ok(Some((cmd, _))) = cmds.take() {
                            let label = cmd.layout.dim.first().and_then(|d| msg::parse_command_label(&d.label));
                            match (label, io.wheels(&cmd)) {
                                (Some((false, s)), Some(w)) if s == stamp => break 'wait w,
                                (_, None) => bad += 1,
                                _ => ignored += 1,
                            }
                        }
                    }
                    (None, Some(sub)) => {
                        while let Some((s, tw)) = sub.take() {
                            match (s, velocity(&tw)) {
                                (_, None) => bad += 1,
                                (Some(s), Some(_)) if s != stamp => ignored += 1,
                                (_, Some(nu)) => break 'wait nu,
                            }
                        }
                    }
                    (None, None) => unreachable!("a command subscription is made above"),
                }
                let now = Instant::now();
                if now.duration_since(asked).as_secs_f64() > a.command_timeout {
                    bail!("lockstep: no command for t = {} s within {} s", k as f64 * ts, a.command_timeout);
                }
                // a state sent before the controller's command writer matched us is answered
                // into the void: send it again (the controller answers a duplicate again)
                if now.duration_since(last_send) > Duration::from_millis(500) {
                    if let (Some(p), Some((s, _))) = (&io.scans, &scan) {
                        let _ = p.publish(s.clone());
                    }
                    let g = scan.as_ref().map(|s| s.1);
                    let _ = io.exact.publish(msg::exact_state_with_scan(stamp, [m.x, m.y, m.theta, m.v, m.omega], g));
                    let _ = io.odom.publish(sent.clone());
                    resent += 1;
                    last_send = now;
                }
                poll.poll(&mut events, Some(Duration::from_millis(100)))?;
            };
            if velocity_driven {
                held = got;
                velocity_commands += 1;
            } else {
                applied = got;
            }
            if last {
                break;
            }
        } else if !a.lockstep {
            match (&commands, &cmd_vel) {
                (Some(cmds), _) => {
                    while let Ok(Some((cmd, _))) = cmds.take() {
                        match io.wheels(&cmd) {
                            Some(w) => applied = w,
                            None => {
                                bad += 1;
                                applied = [0.0; 2];
                            }
                        }
                    }
                }
                (None, Some(sub)) => {
                    while let Some((_, tw)) = sub.take() {
                        velocity_commands += 1;
                        match velocity(&tw) {
                            Some(nu) => held = nu,
                            None => {
                                bad += 1;
                                held = [0.0; 2];
                            }
                        }
                    }
                }
                (None, None) => unreachable!("a command subscription is made above"),
            }
        }
        if velocity_driven {
            // the wheel loop's torques, for the next joint state's efforts
            applied = plant.step_velocity(held).unwrap_or([0.0; 2]);
        } else {
            plant.step(applied);
        }
        for p in net.poll_events() {
            eprintln!("wmr-ros2 robot: {p}");
        }
    }
    let s = plant.state();
    let wall = run_start.elapsed().as_secs_f64();
    println!(
        "{}",
        json!({
            "node": "robot",
            "lockstep": a.lockstep,
            "t": plant.time(),
            "ticks": plant.tick() + 1,
            "x": s.x, "y": s.y, "theta": s.theta, "v": s.v, "omega": s.omega,
            "reached_goal": reached,
            "discovery_s": discovered,
            "wall_s": wall,
            "drive": if velocity_driven { "velocity" } else { "torque" },
            "velocity_commands": velocity_commands,
            "scans_published": scans_published,
            "ignored_commands": ignored,
            "bad_commands": bad,
            "resent_states": resent,
            "inexact_headings": inexact,
            "qos_mismatches": net.qos_mismatches,
            "type_mismatches": net.type_mismatches,
        })
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn odometry_carries_the_measurement_exactly() {
        let m = Measurement { x: 1.25, y: -0.5, theta: 3.9269908169872414, v: -0.2, omega: 1e-3 };
        let o = odometry(&m, Time { sec: 1, nanosec: 5 }, "odom", "base_link");
        assert_eq!(msg::yaw(&o.pose.pose.orientation), m.theta);
        assert_eq!((o.pose.pose.position.x, o.pose.pose.position.y), (m.x, m.y));
        assert_eq!((o.twist.twist.linear.x, o.twist.twist.angular.z), (m.v, m.omega));
        // CDR-shaped: the covariance is 36 numbers with no length, every field in order
        let j = serde_json::to_value(&o).unwrap();
        assert_eq!(j["pose"]["covariance"].as_array().unwrap().len(), 36);
    }
}
