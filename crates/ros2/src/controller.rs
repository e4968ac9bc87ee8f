//! `wmr-ros2 controller`: the control session on a ROS 2 robot.
//!
//! Every state that arrives (`nav_msgs/Odometry`; velocities optionally from
//! `sensor_msgs/JointState`) is judged by the safety layer ([`crate::safety`]) and, when good,
//! steps the session once at the tick of its stamp; the wheel efforts go out at once as a
//! `std_msgs/Float64MultiArray`. Between states a timer watches for silence. The reference
//! (`nav_msgs/Path`), the obstacles and their regions (`visualization_msgs/MarkerArray`) and
//! the diagnostics (`diagnostic_msgs/DiagnosticArray`) are published once a second, and the
//! diagnostics also at every change of status.

use std::time::{Duration, Instant};

use anyhow::{anyhow, Result};
use clap::Args;
use ros2_client::{Publisher, Subscription};
use rustdds::mio1::{Events, Interest, Poll, Token};
use serde_json::json;
use wmr_core::{Measurement, Shape};

use crate::dds::{dds_topic, dds_type, parse_networks, Net, QosSpec};
use crate::msg::{self, *};
use crate::safety::{Fault, Guard, Verdict};
use crate::session::ControlSession;
use crate::Common;

/// `wmr-ros2 controller`.
#[derive(Args, Debug)]
pub struct ControllerArgs {
    #[command(flatten)]
    common: Common,
    /// Control law preset (`paper`, `enhanced`, ...; `wmr run --law`); default: the scenario's.
    #[arg(long)]
    law: Option<String>,
    /// Take the wheel velocities from `sensor_msgs/JointState` (wheel encoders) instead of the
    /// odometry's twist; the pose still comes from the odometry.
    #[arg(long)]
    joint_states: bool,
    /// Take the state from wmr's robot node's exact-state topic (`Float64MultiArray`
    /// `[x, y, theta, v, omega]`, heading unchanged) instead of the odometry: for lockstep
    /// runs that must end bit for bit where `wmr run` ends.
    #[arg(long)]
    exact_state: bool,
    /// Exact-state topic (see `--exact-state`).
    #[arg(long, default_value = "/wmr/state")]
    exact_state_topic: String,
    /// No good state for longer than this (s) → zero efforts. Default: 3 control periods.
    #[arg(long, value_name = "SECONDS")]
    timeout: Option<f64>,
    /// Reference path topic (`nav_msgs/msg/Path`).
    #[arg(long, default_value = "/wmr/reference")]
    path_topic: String,
    /// Obstacles and regions topic (`visualization_msgs/msg/MarkerArray`).
    #[arg(long, default_value = "/wmr/obstacles")]
    markers_topic: String,
    /// Diagnostics topic (`diagnostic_msgs/msg/DiagnosticArray`).
    #[arg(long, default_value = "/diagnostics")]
    diagnostics_topic: String,
    /// Frame of the path and markers (the odometry's frame).
    #[arg(long, default_value = "odom")]
    frame: String,
    /// Exit (printing the summary) when no state came for this long (s) after the first.
    #[arg(long, value_name = "SECONDS")]
    exit_after_idle: Option<f64>,
    /// Exit (printing the summary) when no state came this long (s) after the start.
    #[arg(long, value_name = "SECONDS")]
    max_wait: Option<f64>,
}

const ODOM: Token = Token(1);
const JOINTS: Token = Token(2);
const EXACT: Token = Token(3);

struct Node {
    session: ControlSession,
    guard: Guard,
    ts: f64,
    left_first: bool,
    commands: Publisher<Float64MultiArray>,
    diagnostics: Publisher<DiagnosticArray>,
    /// The last command's label and data (answered again to a duplicate).
    last: Option<(String, [f64; 2])>,
    /// The last command, for the diagnostics.
    last_cmd: wmr_core::Command,
    last_t: f64,
    /// Wheel velocities `(right, left)` from the latest joint state, rad/s.
    wheel_rates: Option<[f64; 2]>,
    wheel_geometry: (f64, f64),
    status: (u8, String),
    status_changed: bool,
    problems: Vec<String>,
    sent: u64,
    zeros: u64,
    publish_errors: u64,
    next_zero: Option<Instant>,
    /// Time from the last good state to the first zero efforts, per timeout, ms.
    reactions_ms: Vec<f64>,
}

impl Node {
    fn send(&mut self, zero: bool, stamp: Time, wheels: [f64; 2]) {
        let label = msg::command_label(zero, stamp);
        let data = if self.left_first { vec![wheels[1], wheels[0]] } else { vec![wheels[0], wheels[1]] };
        let m = Float64MultiArray {
            layout: MultiArrayLayout {
                dim: vec![MultiArrayDimension { label: label.clone(), size: 2, stride: 2 }],
                data_offset: 0,
            },
            data,
        };
        if self.commands.publish(m).is_err() {
            self.publish_errors += 1;
        }
        self.sent += 1;
        if zero {
            self.zeros += 1;
        } else {
            self.last = Some((label, wheels));
        }
    }

    fn set_status(&mut self, level: u8, message: String) {
        if self.status.0 != level || self.status.1 != message {
            if level != 0 || self.status.0 != 0 {
                eprintln!("wmr-ros2 controller: {message}");
            }
            self.status = (level, message);
            self.status_changed = true;
        }
    }

    fn last_stamp(&self) -> Time {
        self.guard.last_stamp().and_then(Time::from_nanos).unwrap_or_default()
    }

    /// Zero efforts because of `f`; `announce`: a new fault (the diagnostics say why), not the
    /// repetition of a timeout's zeros every period.
    fn zero(&mut self, f: &Fault, now: Instant, announce: bool) {
        self.send(true, self.last_stamp(), [0.0; 2]);
        self.session.applied_zero();
        self.next_zero = Some(now + Duration::from_secs_f64(self.ts));
        if announce {
            self.set_status(2, f.to_string());
        }
    }

    fn on_exact(&mut self, stamp: Time, x: [f64; 5], now: Instant) {
        let fields = [("x", x[0]), ("y", x[1]), ("theta", x[2]), ("v", x[3]), ("omega", x[4])];
        let m = Measurement { x: x[0], y: x[1], theta: x[2], v: x[3], omega: x[4] };
        self.on_state(stamp, m, &fields, now);
    }

    fn on_odom(&mut self, o: &Odometry, now: Instant) {
        let q = &o.pose.pose.orientation;
        let p = &o.pose.pose.position;
        let tw = &o.twist.twist;
        let (v, omega) = match self.wheel_rates {
            Some([wr, wl]) => {
                let (r, b) = self.wheel_geometry;
                (0.5 * r * (wr + wl), 0.5 * r * (wr - wl) / b)
            }
            None => (tw.linear.x, tw.angular.z),
        };
        let fields = [
            ("pose.pose.position.x", p.x),
            ("pose.pose.position.y", p.y),
            ("pose.pose.orientation.z", q.z),
            ("pose.pose.orientation.w", q.w),
            (if self.wheel_rates.is_some() { "joint_states.velocity" } else { "twist.twist.linear.x" }, v),
            (if self.wheel_rates.is_some() { "joint_states.velocity" } else { "twist.twist.angular.z" }, omega),
        ];
        let m = Measurement { x: p.x, y: p.y, theta: msg::yaw(q), v, omega };
        self.on_state(o.header.stamp, m, &fields, now);
    }

    /// A state stamped `stamp`, measurement `m`, read from `fields` (for the NaN check).
    fn on_state(&mut self, stamp: Time, m: Measurement, fields: &[(&'static str, f64)], now: Instant) {
        match self.guard.on_state(stamp.to_nanos(), fields, now) {
            Verdict::Step { k, ticks, restart, recovered } => {
                if restart {
                    self.session.reset();
                }
                let t = k as f64 * self.ts;
                let cmd = self.session.step(t, &m, ticks as f64 * self.ts);
                self.send(false, stamp, cmd.wheels);
                self.last_cmd = cmd;
                self.last_t = t;
                self.next_zero = None;
                if let Some(f) = recovered {
                    self.set_status(0, format!("recovered from: {f}"));
                } else if self.status.0 == 2 || self.status.1.starts_with("waiting") {
                    self.set_status(0, "ok".into());
                }
            }
            Verdict::Duplicate => {
                if let Some((label, w)) = self.last.clone() {
                    let (_, stamp) = msg::parse_command_label(&label).unwrap_or((false, stamp));
                    self.send(false, stamp, w);
                }
            }
            Verdict::Reject(f) => self.zero(&f, now, true),
        }
    }

    fn diagnostics(&mut self, frame: &str) {
        let c = &self.last_cmd;
        let n = &self.guard.counts;
        let kv = |k: &str, v: String| KeyValue { key: k.into(), value: v };
        let mut values = vec![
            kv("t", format!("{}", self.last_t)),
            kv("tau_r", format!("{}", c.wheels[0])),
            kv("tau_l", format!("{}", c.wheels[1])),
            kv("v_r", format!("{}", c.kin.v_r)),
            kv("omega_r", format!("{}", c.kin.omega_r)),
            kv("eso_v", format!("{}", c.eso.x1[0])),
            kv("eso_omega", format!("{}", c.eso.x1[1])),
            kv("eso_f_v", format!("{}", c.eso.x2[0])),
            kv("eso_f_omega", format!("{}", c.eso.x2[1])),
            kv("potential", format!("{}", c.potential.value)),
            kv("saturated", format!("{}", c.saturated)),
            kv("stepped", n.stepped.to_string()),
            kv("not_finite", n.not_finite.to_string()),
            kv("time_backwards", n.backwards.to_string()),
            kv("timeouts", n.timeouts.to_string()),
            kv("commands_sent", self.sent.to_string()),
            kv("zero_efforts_sent", self.zeros.to_string()),
        ];
        for (i, p) in self.problems.iter().enumerate() {
            values.push(kv(&format!("problem_{i}"), p.clone()));
        }
        let level = if self.status.0 == 0 && !self.problems.is_empty() { 1 } else { self.status.0 };
        let d = DiagnosticArray {
            header: Header { stamp: now_stamp(), frame_id: frame.into() },
            status: vec![DiagnosticStatus {
                level,
                name: "wmr-ros2: controller".into(),
                message: self.status.1.clone(),
                hardware_id: "wmr".into(),
                values,
            }],
        };
        if self.diagnostics.publish(d).is_err() {
            self.publish_errors += 1;
        }
        self.status_changed = false;
    }
}

/// Count, min, median, max and last of the times from the last good state to the first zero
/// efforts of each timeout, ms.
fn reaction_summary(ms: &[f64]) -> serde_json::Value {
    let mut s = ms.to_vec();
    s.sort_by(f64::total_cmp);
    let at = |q: f64| s.get(((s.len() as f64 - 1.0) * q).round() as usize).copied();
    json!({"count": s.len(), "min": at(0.0), "median": at(0.5), "max": at(1.0), "last": ms.last()})
}

/// The wall clock as a ROS time.
fn now_stamp() -> Time {
    let ns = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.as_nanos() as i64);
    Time::from_nanos(ns).unwrap_or_default()
}

/// The reference as a path: a pose every 0.1 s (at most 2 000) over the run.
fn path(session: &ControlSession, duration: f64, frame: &str) -> Path {
    let n = ((duration / 0.1).ceil() as usize).clamp(1, 2000);
    let header = Header { stamp: now_stamp(), frame_id: frame.into() };
    let poses = (0..=n)
        .map(|i| {
            let r = session.reference().sample(duration * i as f64 / n as f64);
            PoseStamped {
                header: header.clone(),
                pose: Pose {
                    position: Point { x: r.pos[0], y: r.pos[1], z: 0.0 },
                    orientation: msg::planar_quaternion(r.heading),
                },
            }
        })
        .collect();
    Path { header, poses }
}

/// The obstacles at time `t`, and the avoidance (`d_s`) and detection (`d_d`) regions of the
/// circular ones, for RViz. Obstacles the controller does not know yet are grey.
fn markers(session: &ControlSession, t: f64, frame: &str) -> MarkerArray {
    let header = Header { stamp: now_stamp(), frame_id: frame.into() };
    let mut markers = vec![Marker { header: header.clone(), action: marker::DELETEALL, ..Default::default() }];
    let color = |r, g, b, a| ColorRGBA { r, g, b, a };
    let world = session.world();
    for (i, o) in world.truth().iter().enumerate() {
        let known = world.is_known(i);
        let solid = if known { color(0.8, 0.1, 0.1, 0.9) } else { color(0.5, 0.5, 0.5, 0.6) };
        let base = Marker { header: header.clone(), id: i as i32, action: marker::ADD, ..Default::default() };
        match o.shape_at(t) {
            Shape::Circle { center, radius } => {
                for (ns, grow, c, h) in [
                    ("obstacles", 0.0, solid, 0.3),
                    ("avoidance", o.avoidance.d_s, color(1.0, 0.5, 0.0, 0.25), 0.02),
                    ("detection", o.avoidance.d_d, color(1.0, 1.0, 0.0, 0.12), 0.01),
                ] {
                    let d = 2.0 * (radius + grow).max(0.01);
                    markers.push(Marker {
                        ns: ns.into(),
                        r#type: marker::CYLINDER,
                        pose: Pose { position: Point { x: center[0], y: center[1], z: 0.5 * h }, ..Default::default() },
                        scale: Vector3 { x: d, y: d, z: h },
                        color: c,
                        ..base.clone()
                    });
                }
            }
            Shape::Polygon(p) => {
                let mut points: Vec<Point> = p.vertices().iter().map(|v| Point { x: v[0], y: v[1], z: 0.0 }).collect();
                points.extend(points.first().copied());
                markers.push(Marker {
                    ns: "obstacles".into(),
                    r#type: marker::LINE_STRIP,
                    scale: Vector3 { x: 0.03, ..Default::default() },
                    color: solid,
                    points,
                    ..base
                });
            }
            Shape::Segment(s) => {
                let (a, b) = (s.start(), s.end());
                markers.push(Marker {
                    ns: "obstacles".into(),
                    r#type: marker::LINE_STRIP,
                    scale: Vector3 { x: 2.0 * s.radius().max(0.01), ..Default::default() },
                    color: solid,
                    points: vec![Point { x: a[0], y: a[1], z: 0.0 }, Point { x: b[0], y: b[1], z: 0.0 }],
                    ..base
                });
            }
        }
    }
    MarkerArray { markers }
}

/// Run the controller node until an exit condition (or forever).
pub fn run(a: ControllerArgs) -> Result<()> {
    let c = &a.common;
    let scenario = c.scenario(a.law.as_deref())?;
    let session = ControlSession::new(&scenario);
    let ts = session.period();
    let timeout = match a.timeout {
        Some(s) if s.is_finite() && s > 0.0 => Duration::from_secs_f64(s),
        Some(s) => return Err(anyhow!("--timeout {s}: a timeout is a positive number of seconds")),
        None => Duration::from_secs_f64(3.0 * ts),
    };
    let [joint_r, joint_l] = c.joint_names()?;
    let left_first = c.left_first()?;
    let mut net = Net::open("wmr_controller", c.domain()?, &parse_networks(&c.networks)?)?;
    let mut odom: Subscription<Odometry> = net.subscription(&c.odom_topic, ("nav_msgs", "Odometry"), c.state_qos)?;
    let mut exact: Option<Subscription<Float64MultiArray>> = if a.exact_state {
        Some(net.subscription(&a.exact_state_topic, ("std_msgs", "Float64MultiArray"), c.state_qos)?)
    } else {
        None
    };
    let mut joints: Option<Subscription<JointState>> = if a.joint_states {
        Some(net.subscription(&c.joint_states_topic, ("sensor_msgs", "JointState"), c.state_qos)?)
    } else {
        None
    };
    let commands = net.publisher(&c.command_topic, ("std_msgs", "Float64MultiArray"), c.command_qos)?;
    let path_pub: Publisher<Path> = net.publisher(&a.path_topic, ("nav_msgs", "Path"), QosSpec::reliable(1))?;
    let marker_pub: Publisher<MarkerArray> =
        net.publisher(&a.markers_topic, ("visualization_msgs", "MarkerArray"), QosSpec::reliable(1))?;
    let diagnostics =
        net.publisher(&a.diagnostics_topic, ("diagnostic_msgs", "DiagnosticArray"), QosSpec::reliable(10))?;
    eprintln!(
        "wmr-ros2 controller: period {} ms, timeout {:.3} ms; state {} ({}, {} on {}){}; commands {} ({}, {} on {}), order {}",
        ts * 1e3,
        timeout.as_secs_f64() * 1e3,
        if a.exact_state { &a.exact_state_topic } else { &c.odom_topic },
        c.state_qos,
        dds_type("nav_msgs", "Odometry"),
        dds_topic(&c.odom_topic),
        if a.joint_states { format!(" + {} ({})", c.joint_states_topic, c.state_qos) } else { String::new() },
        c.command_topic,
        c.command_qos,
        dds_type("std_msgs", "Float64MultiArray"),
        dds_topic(&c.command_topic),
        c.joint_order.join(","),
    );
    let nominal = wmr_scenario::build::controller_params(&scenario.clone().resolve()).nominal;
    let mut node = Node {
        session,
        guard: Guard::new(ts, timeout),
        ts,
        left_first,
        commands,
        diagnostics,
        last: None,
        last_cmd: Default::default(),
        last_t: 0.0,
        wheel_rates: None,
        wheel_geometry: (nominal.wheel_radius, nominal.half_track),
        status: (0, "waiting for the first state".into()),
        status_changed: true,
        problems: Vec::new(),
        sent: 0,
        zeros: 0,
        publish_errors: 0,
        next_zero: None,
        reactions_ms: Vec::new(),
    };
    let mut poll = Poll::new()?;
    poll.registry().register(&mut odom, ODOM, Interest::READABLE)?;
    if let Some(j) = &mut joints {
        poll.registry().register(j, JOINTS, Interest::READABLE)?;
    }
    if let Some(e) = &mut exact {
        poll.registry().register(e, EXACT, Interest::READABLE)?;
    }
    let mut events = Events::with_capacity(16);
    let start = Instant::now();
    let mut first_state: Option<f64> = None;
    let mut received = 0u64;
    let mut next_housekeeping = start;
    let second = Duration::from_secs(1);
    let exit = loop {
        let now = Instant::now();
        // when to wake: the watchdog's deadline, the next zero of a timeout, housekeeping
        let mut wake = next_housekeeping;
        if let Some(d) = node.guard.deadline() {
            wake = wake.min(match node.guard.fault() {
                Some(Fault::Timeout { .. }) => node.next_zero.unwrap_or(now),
                _ => d + Duration::from_micros(1),
            });
        }
        let left = wake.saturating_duration_since(now);
        // epoll counts whole milliseconds: wake a millisecond early and spin the rest
        let wait = if left > Duration::from_millis(1) { left - Duration::from_millis(1) } else { Duration::ZERO };
        poll.poll(&mut events, Some(wait))?;
        let now = Instant::now();
        for p in net.poll_events() {
            eprintln!("wmr-ros2 controller: {p}");
            node.problems.push(p);
            node.status_changed = true;
        }
        if let Some(j) = &joints {
            while let Ok(Some((m, _))) = j.take() {
                let rate = |name: &str| m.name.iter().position(|n| n == name).and_then(|i| m.velocity.get(i).copied());
                if let (Some(r), Some(l)) = (rate(&joint_r), rate(&joint_l)) {
                    node.wheel_rates = Some([r, l]);
                }
            }
        }
        while let Some(e) = &exact {
            match e.take() {
                Ok(Some((s, _))) => {
                    received += 1;
                    first_state.get_or_insert(start.elapsed().as_secs_f64());
                    match msg::parse_exact_state(&s) {
                        Some((stamp, x)) => node.on_exact(stamp, x, now),
                        None => node.problems.push("an exact state without `state@` label or 5 values".into()),
                    }
                }
                Ok(None) => break,
                Err(e) => {
                    node.problems.push(format!("a state could not be read: {e:?}"));
                    break;
                }
            }
        }
        // with --exact-state the odometry is read and dropped
        loop {
            match odom.take() {
                Ok(Some(_)) if exact.is_some() => {}
                Ok(Some((o, _))) => {
                    received += 1;
                    first_state.get_or_insert(start.elapsed().as_secs_f64());
                    if joints.is_some() && node.wheel_rates.is_none() {
                        node.set_status(1, "waiting for joint states".into());
                        continue;
                    }
                    node.on_odom(&o, now);
                }
                Ok(None) => break,
                Err(e) => {
                    node.problems.push(format!("a state could not be read: {e:?}"));
                    break;
                }
            }
        }
        let now = Instant::now();
        let before = node.guard.counts.timeouts;
        if let Some(f) = node.guard.on_timer(now) {
            if node.guard.counts.timeouts > before {
                let since = node.guard.last_arrival().map_or(0.0, |a| now.duration_since(a).as_secs_f64() * 1e3);
                node.zero(&f, now, true);
                node.reactions_ms.push(since);
            } else if node.next_zero.is_none_or(|z| now >= z) {
                node.zero(&f, now, false);
            }
        }
        if node.status_changed || now >= next_housekeeping {
            node.diagnostics(&a.frame);
        }
        if now >= next_housekeeping {
            let _ = path_pub.publish(path(&node.session, scenario.simulation.duration, &a.frame));
            let _ = marker_pub.publish(markers(&node.session, node.last_t, &a.frame));
            next_housekeeping = now + second;
        }
        if let (Some(idle), Some(at)) = (a.exit_after_idle, node.guard.last_arrival()) {
            if now.duration_since(at).as_secs_f64() > idle {
                break "idle";
            }
        }
        if let (Some(w), None) = (a.max_wait, first_state) {
            if start.elapsed().as_secs_f64() > w {
                break "no state";
            }
        }
    };
    let n = node.guard.counts;
    let summary = json!({
        "node": "controller",
        "exit": exit,
        "period_s": ts,
        "timeout_s": timeout.as_secs_f64(),
        "states_received": received,
        "first_state_after_s": first_state,
        "stepped": n.stepped,
        "duplicates": n.duplicates,
        "not_finite": n.not_finite,
        "time_backwards": n.backwards,
        "timeouts": n.timeouts,
        "recoveries": n.recoveries,
        "timeout_reaction_ms": reaction_summary(&node.reactions_ms),
        "commands_sent": node.sent,
        "zero_efforts_sent": node.zeros,
        "publish_errors": node.publish_errors,
        "qos_mismatches": net.qos_mismatches,
        "type_mismatches": net.type_mismatches,
        "problems": node.problems,
    });
    println!("{summary}");
    if exit == "no state" {
        return Err(anyhow!("no state on {} within {} s", c.odom_topic, a.max_wait.unwrap_or(0.0)));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn markers_show_every_obstacle_and_the_regions_of_circles() {
        let s = wmr_scenario::load::from_shipped("paper").unwrap();
        let session = ControlSession::new(&s);
        let m = markers(&session, 0.0, "odom");
        assert_eq!(m.markers[0].action, marker::DELETEALL);
        assert_eq!(m.markers.len(), 4); // one circle: the obstacle, d_s, d_d
        let d = &m.markers[3]; // detection region: radius 0.2 + d_d 0.6
        assert_eq!(d.ns, "detection");
        assert!((d.scale.x - 1.6).abs() < 1e-12, "{}", d.scale.x);
        assert_eq!((d.pose.position.x, d.pose.position.y), (3.0, 1.8));
        let p = path(&session, 60.0, "odom");
        assert_eq!(p.poses.len(), 601);
        let last = &p.poses[600].pose;
        // z_r(60) = (1.2, 0) + 12 (cos 45, sin 45)
        assert!((last.position.x - (1.2 + 12.0 * std::f64::consts::FRAC_1_SQRT_2)).abs() < 1e-9);
        assert!((msg::yaw(&last.orientation) - std::f64::consts::FRAC_PI_4).abs() < 1e-15);
    }
}
