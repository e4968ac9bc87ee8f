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
}

const COMMANDS: Token = Token(1);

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
    exact: Publisher<Float64MultiArray>,
    joints: Publisher<JointState>,
    names: [String; 2],
    geometry: (f64, f64),
    left_first: bool,
    frame: String,
    child: String,
}

impl Io {
    fn publish(&self, m: &Measurement, stamp: Time, applied: [f64; 2]) -> Odometry {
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
        let _ = self.exact.publish(msg::exact_state(stamp, [m.x, m.y, m.theta, m.v, m.omega]));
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

/// Run the robot node over the scenario's whole duration.
pub fn run(a: RobotArgs) -> Result<()> {
    let c = &a.common;
    let scenario = c.scenario(None)?;
    let mut plant = RobotPlant::new(&scenario);
    let ts = plant.period();
    let period_ns = (ts * 1e9).round() as i64;
    let mut net = Net::open("wmr_robot", c.domain()?, &parse_networks(&c.networks)?)?;
    let io = Io {
        odom: net.publisher(&c.odom_topic, ("nav_msgs", "Odometry"), c.state_qos)?,
        exact: net.publisher(&a.exact_state_topic, ("std_msgs", "Float64MultiArray"), c.state_qos)?,
        joints: net.publisher(&c.joint_states_topic, ("sensor_msgs", "JointState"), c.state_qos)?,
        names: c.joint_names()?,
        geometry: geometry(&scenario.clone().resolve()),
        left_first: c.left_first()?,
        frame: a.frame.clone(),
        child: a.child_frame.clone(),
    };
    let mut commands: Subscription<Float64MultiArray> =
        net.subscription(&c.command_topic, ("std_msgs", "Float64MultiArray"), c.command_qos)?;
    let mut poll = Poll::new()?;
    poll.registry().register(&mut commands, COMMANDS, Interest::READABLE)?;
    let mut events = Events::with_capacity(16);
    let start = Instant::now();
    // discovery: both of our endpoints matched before the first tick
    let (odom_guid, cmd_guid) = (io.odom.guid(), commands.guid());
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
    let discovered = start.elapsed().as_secs_f64();
    eprintln!(
        "wmr-ros2 robot: controller discovered after {discovered:.3} s; {} ticks of {} ms{}",
        plant.last_tick() + 1,
        ts * 1e3,
        if a.lockstep { ", lockstep" } else { ", real time" }
    );
    let (mut ignored, mut bad, mut resent, mut inexact) = (0u64, 0u64, 0u64, 0u64);
    let mut applied = [0.0; 2];
    let run_start = Instant::now();
    loop {
        let k = plant.tick() as i64;
        let stamp = Time::from_nanos(k * period_ns).ok_or_else(|| anyhow!("tick {k}: time out of range"))?;
        let m = plant.measure();
        if !a.lockstep {
            // real time: tick k at start + k Ts
            let due = run_start + Duration::from_nanos((k * period_ns) as u64);
            while Instant::now() < due {
                let left = due - Instant::now();
                poll.poll(&mut events, Some(left.saturating_sub(Duration::from_millis(1))))?;
            }
        }
        let sent = io.publish(&m, stamp, applied);
        if msg::yaw(&sent.pose.pose.orientation) != m.theta {
            inexact += 1;
        }
        if plant.tick() >= plant.last_tick() {
            break;
        }
        if a.lockstep {
            let asked = Instant::now();
            let mut last_send = asked;
            applied = 'wait: loop {
                while let Ok(Some((cmd, _))) = commands.take() {
                    let label = cmd.layout.dim.first().and_then(|d| msg::parse_command_label(&d.label));
                    match (label, io.wheels(&cmd)) {
                        (Some((false, s)), Some(w)) if s == stamp => break 'wait w,
                        (_, None) => bad += 1,
                        _ => ignored += 1,
                    }
                }
                let now = Instant::now();
                if now.duration_since(asked).as_secs_f64() > a.command_timeout {
                    bail!("lockstep: no command for t = {} s within {} s", k as f64 * ts, a.command_timeout);
                }
                // a state sent before the controller's command writer matched us is answered
                // into the void: send it again (the controller answers a duplicate again)
                if now.duration_since(last_send) > Duration::from_millis(500) {
                    let _ = io.exact.publish(msg::exact_state(stamp, [m.x, m.y, m.theta, m.v, m.omega]));
                    let _ = io.odom.publish(sent.clone());
                    resent += 1;
                    last_send = now;
                }
                poll.poll(&mut events, Some(Duration::from_millis(100)))?;
            };
        } else {
            while let Ok(Some((cmd, _))) = commands.take() {
                match io.wheels(&cmd) {
                    Some(w) => applied = w,
                    None => {
                        bad += 1;
                        applied = [0.0; 2];
                    }
                }
            }
        }
        plant.step(applied);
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
            "discovery_s": discovered,
            "wall_s": wall,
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
