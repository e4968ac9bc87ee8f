//! `wmr-ros2 controller`: the control session on a ROS 2 robot.
//!
//! Every state that arrives (`nav_msgs/Odometry`; velocities optionally from
//! `sensor_msgs/JointState`) is judged by the safety layer ([`crate::safety`]) and, when good,
//! steps the session once at the tick of its stamp; the wheel efforts go out at once as a
//! `std_msgs/Float64MultiArray`. Under velocity drive (`robot.drive = "velocity"`) the session
//! steps at the first state of each command period and its body velocity goes out as a
//! `geometry_msgs/Twist` (or `TwistStamped`) on `/cmd_vel` (`--output twist`). Between states a
//! timer watches for silence. A controller that sees through a lidar takes
//! `sensor_msgs/LaserScan` on `/scan` (REP 117), each scan handed to the session with the
//! first state at or after its stamp; a scan older than `--scan-timeout` is a fault answered
//! with zero efforts. Goals come as `geometry_msgs/PoseStamped` on `/goal_pose` (RViz's
//! "2D Goal Pose"). The reference (`nav_msgs/Path`), the obstacles and their regions
//! (`visualization_msgs/MarkerArray`) and the diagnostics (`diagnostic_msgs/DiagnosticArray`)
//! are published once a second, the diagnostics also at every change of status; the planned
//! path (`nav_msgs/Path`) and the local map (`nav_msgs/OccupancyGrid`) at `--map-rate`.

use std::time::{Duration, Instant};

use anyhow::{anyhow, Result};
use clap::Args;
use ros2_client::{Publisher, Subscription};
use rustdds::mio1::{Events, Interest, Poll, Token};
use serde_json::json;
use wmr_core::{Measurement, Shape, Vec2};
use wmr_nav::scan::Scan;

use crate::dds::{dds_topic, dds_type, parse_networks, Net, QosSpec};
use crate::msg::{self, *};
use crate::safety::{stale_scan, Fault, Guard, Verdict};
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
    /// What the controller sends: `efforts` (wheel efforts on `--command-topic`, for
    /// `robot.drive = "torque"`) or `twist` (a body velocity on `--cmd-vel-topic` at
    /// `robot.command_rate`, for `robot.drive = "velocity"`). Default: the scenario's drive.
    #[arg(long, value_name = "efforts|twist")]
    output: Option<OutputKind>,
    /// Frame of a `TwistStamped` command (the robot's base).
    #[arg(long, default_value = "base_link")]
    base_frame: String,
    /// The laser's pose on the robot about P0: `x,y,yaw` (m, m, rad; `x,y,YAWdeg` for degrees,
    /// e.g. `0.12,0,90deg`). Default: the scenario's `[sensors.lidar] mount`, else `0,0,0`.
    #[arg(long, value_name = "X,Y,YAW")]
    laser_pose: Option<LaserPose>,
    /// A scan older than this (s, on the stamps' clock: state stamp minus scan stamp), or none
    /// yet, at a good state → zero efforts. Default: 3 scan periods of the scenario's
    /// `[sensors.lidar] rate`, else 0.5 s.
    #[arg(long, value_name = "SECONDS")]
    scan_timeout: Option<f64>,
    /// Goal topic (`geometry_msgs/msg/PoseStamped`, RViz's "2D Goal Pose"), for a scenario whose
    /// reference is a goal. Its frame must be `--frame` (or empty).
    #[arg(long, default_value = "/goal_pose")]
    goal_topic: String,
    /// Planned path topic (`nav_msgs/msg/Path`: the goal or detour planner's path).
    #[arg(long, default_value = "/plan")]
    plan_topic: String,
    /// Local map topic (`nav_msgs/msg/OccupancyGrid`: the points the controller's local map
    /// holds, with a lidar).
    #[arg(long, default_value = "/wmr/local_map")]
    map_topic: String,
    /// Rate of the planned path and the local map, Hz.
    #[arg(long, default_value_t = 2.0, value_name = "HZ")]
    map_rate: f64,
}

/// What the controller sends (`--output`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum OutputKind {
    /// Wheel efforts, N m (`std_msgs/msg/Float64MultiArray`).
    Efforts,
    /// A body velocity, m/s and rad/s (`geometry_msgs/msg/Twist` or `TwistStamped`).
    Twist,
}

/// The laser's pose on the robot, `[x m, y m, yaw rad]` about P0 (`--laser-pose`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LaserPose(pub [f64; 3]);

impl std::str::FromStr for LaserPose {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let parts: Vec<&str> = s.split(',').map(str::trim).collect();
        let [x, y, yaw] = parts[..] else {
            return Err(format!("`{s}`: the laser pose is `x,y,yaw` (m, m, rad; or `x,y,YAWdeg`)"));
        };
        let num = |v: &str, what: &str| -> Result<f64, String> {
            match v.parse::<f64>() {
                Ok(n) if n.is_finite() => Ok(n),
                _ => Err(format!("`{s}`: {what} `{v}` is not a finite number")),
            }
        };
        let yaw = match yaw.strip_suffix("deg") {
            Some(d) => wmr_core::math::deg(num(d.trim(), "the yaw in degrees")?),
            None => num(yaw, "the yaw (rad)")?,
        };
        Ok(LaserPose([num(x, "x (m)")?, num(y, "y (m)")?, yaw]))
    }
}

const ODOM: Token = Token(1);
const JOINTS: Token = Token(2);
const EXACT: Token = Token(3);
const SCANS: Token = Token(4);
const GOALS: Token = Token(5);

/// Where the commands go.
enum Output {
    Efforts(Publisher<Float64MultiArray>),
    Twist(Publisher<Twist>),
    TwistStamped(Publisher<TwistStamped>, String),
}

/// A scan received and checked, waiting for the first state at or after its stamp.
struct HeldScan {
    stamp: i64,
    /// `angle_min`, `angle_increment` (rad), `range_min`, `range_max` (m), from the message.
    geometry: ScanGeometry,
    ranges: Vec<f32>,
}

/// A state held until the scan its exact-state message announced arrives (lockstep).
struct Deferred {
    stamp: Time,
    m: Measurement,
    fields: Vec<(&'static str, f64)>,
    geometry: ScanGeometry,
    since: Instant,
}

/// What the node counts of scans and goals.
#[derive(Default)]
struct ScanCounts {
    received: u64,
    refused: u64,
    superseded: u64,
    handed: u64,
    /// Distinct scans folded into the local map (a scan re-handed to a restarted session
    /// counts once).
    used: u64,
    announced_missing: u64,
    stale_answers: u64,
    stale_episodes: u64,
    /// The scan's age (state stamp minus scan stamp, ms; `None`: no scan yet) at the first zero
    /// of each stale-scan episode.
    stale_first_age_ms: Vec<Option<f64>>,
    goals_accepted: u64,
    goals_refused: u64,
}

struct Node {
    session: ControlSession,
    /// The scenario (with the law applied), to build the session anew on a restart.
    scenario: wmr_scenario::Scenario,
    guard: Guard,
    /// The control period, s (the command period under velocity drive).
    ts: f64,
    /// The clock's grid, s: the scenario's `simulation.step` (`t = k grid`).
    grid: f64,
    /// Grid ticks per control step (1 under torque drive, `command_every` under velocity drive).
    every: i64,
    left_first: bool,
    output: Output,
    diagnostics: Publisher<DiagnosticArray>,
    /// The last command's stamp and data (answered again to a duplicate).
    last: Option<(Time, [f64; 2])>,
    /// The tick of the last good state, and of the last one the session stepped on.
    last_state_k: Option<i64>,
    last_step_k: Option<i64>,
    /// With a local map: the laser's pose, the scan timeout, the scan waiting for its state,
    /// the last scan's stamp (ns), a state waiting for its announced scan.
    expect_scans: bool,
    laser_pose: [f64; 3],
    scan_timeout: Duration,
    held_scan: Option<HeldScan>,
    last_scan: Option<i64>,
    /// The last scan handed to the session (re-handed to a restarted one), and whether it is
    /// still waiting to be folded in.
    handed: Option<HeldScan>,
    handed_pending: bool,
    last_used: Option<i64>,
    deferred: Option<Deferred>,
    stale: bool,
    scans: ScanCounts,
    /// A goal received on the goal topic: `(x, y)` m and the heading (rad, `None`: any).
    goal: Option<(Vec2, Option<f64>)>,
    reported: std::collections::HashSet<String>,
    /// Steps of the session (every good state under torque drive; one per command period under
    /// velocity drive).
    control_steps: u64,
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
    fn send(&mut self, zero: bool, stamp: Time, out: [f64; 2]) {
        let failed = match &self.output {
            Output::Efforts(p) => {
                let label = msg::command_label(zero, stamp);
                let data = if self.left_first { vec![out[1], out[0]] } else { vec![out[0], out[1]] };
                let m = Float64MultiArray {
                    layout: MultiArrayLayout {
                        dim: vec![MultiArrayDimension { label, size: 2, stride: 2 }],
                        data_offset: 0,
                    },
                    data,
                };
                p.publish(m).is_err()
            }
            Output::Twist(p) => p.publish(twist(out)).is_err(),
            Output::TwistStamped(p, frame) => p
                .publish(TwistStamped { header: Header { stamp, frame_id: frame.clone() }, twist: twist(out) })
                .is_err(),
        };
        if failed {
            self.publish_errors += 1;
        }
        self.sent += 1;
        if zero {
            self.zeros += 1;
        } else {
            self.last = Some((stamp, out));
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

    /// A problem for the diagnostics and stderr, once per distinct `key`.
    fn problem(&mut self, key: &str, text: String) {
        if self.reported.insert(key.to_string()) {
            eprintln!("wmr-ros2 controller: {text}");
            self.problems.push(text);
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

    fn on_exact(&mut self, stamp: Time, x: [f64; 5], scan: Option<ScanGeometry>, now: Instant) {
        let fields = [("x", x[0]), ("y", x[1]), ("theta", x[2]), ("v", x[3]), ("omega", x[4])];
        let m = Measurement { x: x[0], y: x[1], theta: x[2], v: x[3], omega: x[4] };
        match scan {
            // lockstep: the robot published a scan of this tick; step once it is here
            Some(geometry) if self.expect_scans && !self.has_scan_of(stamp.to_nanos()) => {
                self.flush_deferred(now);
                self.deferred = Some(Deferred { stamp, m, fields: fields.to_vec(), geometry, since: now });
            }
            _ => self.on_state(stamp, m, &fields, scan, now),
        }
    }

    fn has_scan_of(&self, stamp: i64) -> bool {
        self.held_scan.as_ref().is_some_and(|h| h.stamp == stamp) || self.last_scan == Some(stamp)
    }

    /// Step on a deferred state: its scan came, or waiting longer is pointless (`force`).
    fn flush_deferred(&mut self, now: Instant) {
        if let Some(d) = self.deferred.take() {
            if !self.has_scan_of(d.stamp.to_nanos()) {
                self.scans.announced_missing += 1;
            }
            self.on_state(d.stamp, d.m, &d.fields, Some(d.geometry), now);
        }
    }

    /// The deferred state, if its scan has come or it waited the state timeout (wall clock: as
    /// long as a state may be late).
    fn poll_deferred(&mut self, now: Instant) {
        let ready = self.deferred.as_ref().is_some_and(|d| {
            self.has_scan_of(d.stamp.to_nanos()) || now.duration_since(d.since) > self.guard.timeout()
        });
        if ready {
            self.flush_deferred(now);
        }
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
        self.on_state(o.header.stamp, m, &fields, None, now);
    }

    /// A scan as it arrives: checked ([`check_scan`]); a good one waits for the first state at
    /// or after its stamp, a refused one is counted and reported (once per kind of error).
    fn on_scan(&mut self, s: &LaserScan) {
        self.scans.received += 1;
        let capacity = self.session.local_map().map_or(usize::MAX, |m| m.params().max_beams);
        let geometry = match check_scan(s, capacity) {
            Ok(g) => g,
            Err(e) => {
                self.scans.refused += 1;
                self.problem(
                    e.name(),
                    format!("a scan on the scan topic is refused ({e}); the controller keeps what it knew"),
                );
                return;
            }
        };
        let held = HeldScan { stamp: s.header.stamp.to_nanos(), geometry, ranges: s.ranges.clone() };
        if self.held_scan.replace(held).is_some() {
            self.scans.superseded += 1;
        }
    }

    fn scan_view<'a>(&self, time: f64, g: ScanGeometry, ranges: &'a [f32]) -> Scan<'a> {
        Scan {
            time,
            angle_min: g[0],
            angle_increment: g[1],
            range_min: g[2],
            range_max: g[3],
            mount: self.laser_pose,
            ranges,
        }
    }

    /// Hand the held scan to the session if a state stamped `stamp` (ns) has reached it; with
    /// `exact` (the lockstep robot's announcement), its geometry in `f64`.
    fn hand_scan(&mut self, stamp: i64, exact: Option<ScanGeometry>) {
        let Some(mut h) = self.held_scan.take_if(|h| h.stamp <= stamp) else { return };
        if let Some(g) = exact.filter(|_| h.stamp == stamp) {
            h.geometry = g;
        }
        if self.give(&h) {
            if self.handed_pending {
                // under velocity drive, two scans within one command period: the later is folded
                self.scans.superseded += 1;
            }
            self.scans.handed += 1;
            self.last_scan = Some(h.stamp);
            self.handed_pending = true;
            self.handed = Some(h);
        }
    }

    /// Give a scan to the session at its tick's time on the controller's clock.
    fn give(&mut self, h: &HeldScan) -> bool {
        let origin = self.guard.origin().unwrap_or(h.stamp);
        let k = ((h.stamp - origin) as f64 / (self.grid * 1e9)).round();
        let view = self.scan_view(k * self.grid, h.geometry, &h.ranges);
        match self.session.scan(&view) {
            Ok(()) => true,
            Err(e) => {
                self.scans.refused += 1;
                self.problem(e.name(), format!("a scan is refused by the controller ({e})"));
                false
            }
        }
    }

    /// After a session step: the handed scan has been folded in.
    fn folded(&mut self) {
        if std::mem::take(&mut self.handed_pending) {
            let stamp = self.handed.as_ref().map(|h| h.stamp);
            if stamp != self.last_used {
                self.scans.used += 1;
                self.last_used = stamp;
            }
        }
    }

    /// Restart the controller from the next measurement, keeping the goal the node was given. A
    /// session that has not stepped yet is fresh already. The session is built anew from the
    /// scenario rather than `reset`: a reset goal planner is a clone of the one built, and a
    /// cloned planner has lost the buffer capacities that bound its search (it then plans no
    /// path; `wmr_nav::planner`), so the restarted controller would differ from a fresh one.
    fn restart(&mut self) {
        self.last_step_k = None;
        if !self.session.started() {
            return;
        }
        self.session = ControlSession::new(&self.scenario);
        // the restarted map starts from the last scan, not from nothing
        if let Some(h) = self.handed.take() {
            // folded at the next step; counted as used only if it was not yet
            if !self.give(&h) {
                self.handed_pending = false;
            }
            self.handed = Some(h);
        }
        if let Some((p, h)) = self.goal {
            let _ = self.session.set_goal(p, h);
        }
    }

    /// A state stamped `stamp`, measurement `m`, read from `fields` (for the NaN check); `exact`:
    /// the geometry of the scan its exact-state message announced.
    fn on_state(
        &mut self,
        stamp: Time,
        m: Measurement,
        fields: &[(&'static str, f64)],
        exact: Option<ScanGeometry>,
        now: Instant,
    ) {
        match self.guard.on_state(stamp.to_nanos(), fields, now) {
            Verdict::Step { k, restart, recovered, .. } => {
                if restart {
                    self.restart();
                }
                self.last_state_k = Some(k);
                if self.expect_scans {
                    self.hand_scan(stamp.to_nanos(), exact);
                }
                // under velocity drive, the first state of each command period
                if self.last_step_k.is_some_and(|j| j.div_euclid(self.every) == k.div_euclid(self.every)) {
                    if let Some(f) = recovered {
                        self.set_status(0, format!("recovered from: {f}"));
                    }
                    return;
                }
                let t = k as f64 * self.grid;
                let (cmd, out) = self.session.step_output(t, &m);
                self.folded();
                self.control_steps += 1;
                self.last_step_k = Some(k);
                self.last_cmd = cmd;
                self.last_t = t;
                self.next_zero = None;
                let stale = if self.expect_scans {
                    stale_scan(stamp.to_nanos(), self.last_scan, self.scan_timeout)
                } else {
                    None
                };
                if let Some(f) = stale {
                    // perception is stale: the answer of a missing state
                    self.scans.stale_answers += 1;
                    if !self.stale {
                        self.scans.stale_episodes += 1;
                        let age = |f: &Fault| match f {
                            Fault::StaleScan { age, .. } => age.map(|a| a.as_secs_f64() * 1e3),
                            _ => None,
                        };
                        self.scans.stale_first_age_ms.push(age(&f));
                    }
                    self.stale = true;
                    self.send(true, stamp, [0.0; 2]);
                    self.session.applied_zero();
                    self.set_status(2, f.to_string());
                    return;
                }
                self.send(false, stamp, out);
                if let Some(f) = recovered {
                    self.set_status(0, format!("recovered from: {f}"));
                } else if self.status.0 == 2 || self.status.1.starts_with("waiting") {
                    let why = if self.stale { "recovered from: a stale scan" } else { "ok" };
                    self.set_status(0, why.into());
                }
                self.stale = false;
            }
            Verdict::Duplicate => {
                if let (Some((stamp, w)), true) = (self.last, self.last_state_k == self.last_step_k) {
                    self.send(false, stamp, w);
                }
            }
            Verdict::Reject(f) => self.zero(&f, now, true),
        }
    }

    /// A goal from the goal topic (RViz's "2D Goal Pose"), read by [`goal_of`], for a session
    /// whose reference is a goal; otherwise refused and reported.
    fn on_goal(&mut self, g: &PoseStamped, frame: &str) {
        let (p, heading) = match goal_of(g, frame) {
            Ok(goal) => goal,
            Err(why) => {
                self.scans.goals_refused += 1;
                self.problem(&format!("goal frame {}", g.header.frame_id), why);
                return;
            }
        };
        match self.session.set_goal(p, heading) {
            Ok(()) => {
                self.scans.goals_accepted += 1;
                self.goal = Some((p, heading));
                let h = heading.map_or("any heading".into(), |h| format!("heading {h:.3} rad"));
                self.set_status(self.status.0, format!("goal ({:.3}, {:.3}) m, {h}", p[0], p[1]));
            }
            Err(e) => {
                self.scans.goals_refused += 1;
                self.problem(&format!("goal {}", e.name()), format!("a goal is refused: {}", e.message()));
            }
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
            kv("v_r", format!("{}", c.velocity.map_or(c.kin.v_r, |nu| nu[0]))),
            kv("omega_r", format!("{}", c.velocity.map_or(c.kin.omega_r, |nu| nu[1]))),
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
        if self.expect_scans {
            values.extend([
                kv("scans_received", self.scans.received.to_string()),
                kv("scans_used", self.scans.used.to_string()),
                kv("scans_refused", self.scans.refused.to_string()),
                kv("stale_scan_answers", self.scans.stale_answers.to_string()),
            ]);
        }
        if let Some(g) = self.session.goal() {
            values.push(kv("goal", format!("{}, {}", g.position[0], g.position[1])));
        }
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

/// Check a `LaserScan` as REP 117 and the controller need it (`wmr_nav::scan::Scan::check`,
/// `check_angle_max`): beams, finite geometry, a non-zero increment spanning at most a turn,
/// `0 <= range_min < range_max`, no negative finite range, and as many ranges as
/// `round((angle_max - angle_min) / angle_increment) + 1`; at most `capacity` beams. Returns
/// its geometry in `f64`.
pub fn check_scan(s: &LaserScan, capacity: usize) -> Result<ScanGeometry, wmr_nav::scan::ScanError> {
    let g = [s.angle_min as f64, s.angle_increment as f64, s.range_min as f64, s.range_max as f64];
    let view = Scan {
        time: 0.0,
        angle_min: g[0],
        angle_increment: g[1],
        range_min: g[2],
        range_max: g[3],
        mount: [0.0; 3],
        ranges: &s.ranges,
    };
    view.check_angle_max(s.angle_max as f64)?;
    view.check(capacity, f64::INFINITY)?;
    Ok(g)
}

/// The goal of a `PoseStamped` in `frame`: `(x, y)` m and the heading (the yaw of its
/// orientation, rad; `None`, any heading, for a zero or non-finite quaternion). A goal in another
/// frame is refused (an empty frame is taken as `frame`); a non-finite position is left to the
/// session, which refuses it.
pub fn goal_of(g: &PoseStamped, frame: &str) -> Result<(Vec2, Option<f64>), String> {
    let f = &g.header.frame_id;
    if !f.is_empty() && f != frame {
        return Err(format!("a goal in frame `{f}` is refused: goals are taken in `{frame}` (--frame)"));
    }
    let q = &g.pose.orientation;
    let norm = (q.z * q.z + q.w * q.w).sqrt();
    let heading = (norm > 1e-9 && norm.is_finite()).then(|| msg::yaw(q));
    Ok(([g.pose.position.x, g.pose.position.y], heading))
}

/// A body velocity `[v m/s, omega rad/s]` as a `Twist` (`linear.x`, `angular.z`).
fn twist(out: [f64; 2]) -> Twist {
    Twist { linear: Vector3 { x: out[0], ..Default::default() }, angular: Vector3 { z: out[1], ..Default::default() } }
}

/// The planner's path (m) as a `nav_msgs/Path`, each pose facing the next point.
fn plan(points: &[Vec2], frame: &str) -> Path {
    let header = Header { stamp: now_stamp(), frame_id: frame.into() };
    let poses = points
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let (a, b) = if i + 1 < points.len() { (*p, points[i + 1]) } else { (points[i.saturating_sub(1)], *p) };
            let heading = libm::atan2(b[1] - a[1], b[0] - a[0]);
            PoseStamped {
                header: header.clone(),
                pose: Pose {
                    position: Point { x: p[0], y: p[1], z: 0.0 },
                    orientation: msg::planar_quaternion(heading),
                },
            }
        })
        .collect();
    Path { header, poses }
}

/// The local map as an occupancy grid: the map's window (`window` m square, cells of `cell` m)
/// around `centre` (m), a cell holding a stored point 100, every other 0 (the local map holds
/// returns, not free space: what was never seen counts as free for its planners too).
fn occupancy(map: &wmr_nav::local_map::LocalMap, centre: Vec2, frame: &str) -> OccupancyGrid {
    let p = map.params();
    let n = (p.window / p.cell).ceil().clamp(8.0, 4096.0) as usize;
    let origin = [
        ((centre[0] / p.cell).floor() - (n / 2) as f64) * p.cell,
        ((centre[1] / p.cell).floor() - (n / 2) as f64) * p.cell,
    ];
    let mut data = vec![0i8; n * n];
    for (q, _) in map.stored() {
        let (i, j) = (((q[0] - origin[0]) / p.cell).floor(), ((q[1] - origin[1]) / p.cell).floor());
        if (0.0..n as f64).contains(&i) && (0.0..n as f64).contains(&j) {
            data[j as usize * n + i as usize] = 100;
        }
    }
    let stamp = now_stamp();
    OccupancyGrid {
        header: Header { stamp, frame_id: frame.into() },
        info: MapMetaData {
            map_load_time: stamp,
            resolution: p.cell as f32,
            width: n as u32,
            height: n as u32,
            origin: Pose { position: Point { x: origin[0], y: origin[1], z: 0.0 }, ..Default::default() },
        },
        data,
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
    let resolved = scenario.clone().resolve();
    let session = ControlSession::new(&scenario);
    let ts = session.period();
    let velocity = session.velocity_driven();
    let output = a.output.unwrap_or(if velocity { OutputKind::Twist } else { OutputKind::Efforts });
    match (output, velocity) {
        (OutputKind::Efforts, true) => {
            return Err(anyhow!(
                "{}: robot.drive = \"velocity\": the robot takes a body velocity, not wheel efforts (use --output twist)",
                c.scenario
            ))
        }
        (OutputKind::Twist, false) => {
            return Err(anyhow!(
                "{}: --output twist needs a velocity-driven robot (robot.drive = \"velocity\", docs/velocity.md); this one takes wheel efforts",
                c.scenario
            ))
        }
        _ => {}
    }
    let timeout = match a.timeout {
        Some(s) if s.is_finite() && s > 0.0 => Duration::from_secs_f64(s),
        Some(s) => return Err(anyhow!("--timeout {s}: a timeout is a positive number of seconds")),
        None => Duration::from_secs_f64(3.0 * ts),
    };
    let lidar = resolved.sensors.lidar;
    let scan_timeout = match a.scan_timeout {
        Some(s) if s.is_finite() && s > 0.0 => Duration::from_secs_f64(s),
        Some(s) => return Err(anyhow!("--scan-timeout {s}: a timeout is a positive number of seconds")),
        None => Duration::from_secs_f64(lidar.map_or(0.5, |l| 3.0 / l.rate)),
    };
    if !(a.map_rate.is_finite() && a.map_rate > 0.0) {
        return Err(anyhow!("--map-rate {}: a rate is a positive number of Hz", a.map_rate));
    }
    let laser_pose = a.laser_pose.map_or_else(|| lidar.map_or([0.0; 3], |l| l.mount_rad()), |p| p.0);
    let expect_scans = session.local_map().is_some();
    let grid = resolved.simulation.step;
    let every = if velocity { resolved.command_every().max(1) as i64 } else { 1 };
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
    let mut scans: Option<Subscription<LaserScan>> = if expect_scans {
        Some(net.subscription(&c.scan_topic, ("sensor_msgs", "LaserScan"), c.scan_qos)?)
    } else {
        None
    };
    let mut goals: Subscription<PoseStamped> =
        net.subscription(&a.goal_topic, ("geometry_msgs", "PoseStamped"), QosSpec::reliable(10))?;
    let (out_topic, out_type) = match (output, c.stamped) {
        (OutputKind::Efforts, _) => (&c.command_topic, ("std_msgs", "Float64MultiArray")),
        (OutputKind::Twist, false) => (&c.cmd_vel_topic, ("geometry_msgs", "Twist")),
        (OutputKind::Twist, true) => (&c.cmd_vel_topic, ("geometry_msgs", "TwistStamped")),
    };
    let output = match (output, c.stamped) {
        (OutputKind::Efforts, _) => Output::Efforts(net.publisher(out_topic, out_type, c.command_qos)?),
        (OutputKind::Twist, false) => Output::Twist(net.publisher(out_topic, out_type, c.command_qos)?),
        (OutputKind::Twist, true) => {
            Output::TwistStamped(net.publisher(out_topic, out_type, c.command_qos)?, a.base_frame.clone())
        }
    };
    let path_pub: Publisher<Path> = net.publisher(&a.path_topic, ("nav_msgs", "Path"), QosSpec::reliable(1))?;
    let plan_pub: Publisher<Path> = net.publisher(&a.plan_topic, ("nav_msgs", "Path"), QosSpec::reliable(1))?;
    let map_pub: Option<Publisher<OccupancyGrid>> = if expect_scans {
        Some(net.publisher(&a.map_topic, ("nav_msgs", "OccupancyGrid"), QosSpec::reliable(1))?)
    } else {
        None
    };
    let marker_pub: Publisher<MarkerArray> =
        net.publisher(&a.markers_topic, ("visualization_msgs", "MarkerArray"), QosSpec::reliable(1))?;
    let diagnostics =
        net.publisher(&a.diagnostics_topic, ("diagnostic_msgs", "DiagnosticArray"), QosSpec::reliable(10))?;
    eprintln!(
        "wmr-ros2 controller: period {} ms, timeout {:.3} ms; state {} ({}, {} on {}){}{}; commands {} ({}, {} on {}){}",
        ts * 1e3,
        timeout.as_secs_f64() * 1e3,
        if a.exact_state { &a.exact_state_topic } else { &c.odom_topic },
        c.state_qos,
        dds_type("nav_msgs", "Odometry"),
        dds_topic(&c.odom_topic),
        if a.joint_states { format!(" + {} ({})", c.joint_states_topic, c.state_qos) } else { String::new() },
        if expect_scans {
            format!(
                "; scans {} ({}, laser at {:?} m, m, rad, scan timeout {:.3} ms)",
                c.scan_topic,
                c.scan_qos,
                laser_pose,
                scan_timeout.as_secs_f64() * 1e3
            )
        } else {
            String::new()
        },
        out_topic,
        c.command_qos,
        dds_type(out_type.0, out_type.1),
        dds_topic(out_topic),
        if velocity { String::new() } else { format!(", order {}", c.joint_order.join(",")) },
    );
    let nominal = wmr_scenario::build::controller_params(&resolved).nominal;
    let mut node = Node {
        session,
        scenario: scenario.clone(),
        guard: Guard::new(grid, timeout),
        ts,
        grid,
        every,
        left_first,
        output,
        diagnostics,
        last: None,
        last_state_k: None,
        last_step_k: None,
        expect_scans,
        laser_pose,
        scan_timeout,
        held_scan: None,
        last_scan: None,
        handed: None,
        handed_pending: false,
        last_used: None,
        deferred: None,
        stale: false,
        scans: ScanCounts::default(),
        goal: None,
        reported: Default::default(),
        control_steps: 0,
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
    poll.registry().register(&mut goals, GOALS, Interest::READABLE)?;
    if let Some(j) = &mut joints {
        poll.registry().register(j, JOINTS, Interest::READABLE)?;
    }
    if let Some(e) = &mut exact {
        poll.registry().register(e, EXACT, Interest::READABLE)?;
    }
    if let Some(s) = &mut scans {
        poll.registry().register(s, SCANS, Interest::READABLE)?;
    }
    let mut events = Events::with_capacity(16);
    let start = Instant::now();
    let mut first_state: Option<f64> = None;
    let mut received = 0u64;
    let mut next_housekeeping = start;
    let mut next_map = start;
    let second = Duration::from_secs(1);
    let map_period = Duration::from_secs_f64(1.0 / a.map_rate);
    let exit = loop {
        let now = Instant::now();
        // when to wake: the watchdog's deadline, the next zero of a timeout, housekeeping
        let mut wake = next_housekeeping.min(next_map);
        if let Some(d) = node.guard.deadline() {
            wake = wake.min(match node.guard.fault() {
                Some(Fault::Timeout { .. }) => node.next_zero.unwrap_or(now),
                _ => d + Duration::from_micros(1),
            });
        }
        if let Some(d) = &node.deferred {
            wake = wake.min(d.since + node.guard.timeout() + Duration::from_micros(1));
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
        while let Ok(Some((g, _))) = goals.take() {
            node.on_goal(&g, &a.frame);
        }
        if let Some(j) = &joints {
            while let Ok(Some((m, _))) = j.take() {
                let rate = |name: &str| m.name.iter().position(|n| n == name).and_then(|i| m.velocity.get(i).copied());
                if let (Some(r), Some(l)) = (rate(&joint_r), rate(&joint_l)) {
                    node.wheel_rates = Some([r, l]);
                }
            }
        }
        // scans before states: a state steps with every scan stamped at or before it
        if let Some(sub) = &scans {
            loop {
                match sub.take() {
                    Ok(Some((s, _))) => {
                        node.on_scan(&s);
                        node.poll_deferred(now);
                    }
                    Ok(None) => break,
                    Err(e) => {
                        node.problem("scan read", format!("a scan could not be read: {e:?}"));
                        break;
                    }
                }
            }
        }
        node.poll_deferred(now);
        while let Some(e) = &exact {
            match e.take() {
                Ok(Some((s, _))) => {
                    received += 1;
                    first_state.get_or_insert(start.elapsed().as_secs_f64());
                    match msg::parse_exact_state_with_scan(&s) {
                        Some((stamp, x, scan)) => node.on_exact(stamp, x, scan, now),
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
        if now >= next_map {
            let _ = plan_pub.publish(plan(node.session.plan(), &a.frame));
            if let (Some(p), Some(map)) = (&map_pub, node.session.local_map()) {
                let m = node.session.last_measurement();
                let _ = p.publish(occupancy(map, [m.x, m.y], &a.frame));
            }
            next_map = now + map_period;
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
    let sc = &node.scans;
    let summary = json!({
        "node": "controller",
        "exit": exit,
        "period_s": ts,
        "timeout_s": timeout.as_secs_f64(),
        "output": if velocity { if c.stamped { "twist_stamped" } else { "twist" } } else { "efforts" },
        "states_received": received,
        "first_state_after_s": first_state,
        "origin_stamp_ns": node.guard.origin(),
        "last_stamp_ns": node.guard.last_stamp(),
        "stepped": n.stepped,
        "control_steps": node.control_steps,
        "duplicates": n.duplicates,
        "not_finite": n.not_finite,
        "time_backwards": n.backwards,
        "timeouts": n.timeouts,
        "recoveries": n.recoveries,
        "timeout_reaction_ms": reaction_summary(&node.reactions_ms),
        "commands_sent": node.sent,
        "zero_efforts_sent": node.zeros,
        "scans_received": sc.received,
        "scans_used": sc.used,
        "scans_refused": sc.refused,
        "scans_superseded": sc.superseded,
        "scans_announced_missing": sc.announced_missing,
        "scan_timeout_s": scan_timeout.as_secs_f64(),
        "stale_scan_answers": sc.stale_answers,
        "stale_scan_episodes": sc.stale_episodes,
        "stale_scan_first_age_ms": sc.stale_first_age_ms,
        "goals_accepted": sc.goals_accepted,
        "goals_refused": sc.goals_refused,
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

    fn scan(n: usize) -> LaserScan {
        let fov = 270f64.to_radians();
        LaserScan {
            angle_min: (-fov / 2.0) as f32,
            angle_max: (fov / 2.0) as f32,
            angle_increment: (fov / (n - 1) as f64) as f32,
            range_min: 0.1,
            range_max: 30.0,
            ranges: vec![f32::INFINITY; n],
            ..Default::default()
        }
    }

    #[test]
    fn scans_are_checked_as_rep_117_says() {
        use wmr_nav::scan::ScanError;
        let mut s = scan(720);
        s.ranges[3] = f32::NEG_INFINITY;
        s.ranges[4] = f32::NAN;
        s.ranges[5] = 0.05; // below range_min: read as -inf
        let g = check_scan(&s, 2048).unwrap();
        assert_eq!(g[0], s.angle_min as f64);
        // one range too few for the angles: refused, with the counts
        s.ranges.pop();
        let e = check_scan(&s, 2048).unwrap_err();
        assert_eq!(e, ScanError::LengthMismatch(719, 720));
        assert!(e.to_string().contains("719 ranges but its angles describe 720 beams"), "{e}");
        let mut s = scan(720);
        s.ranges[7] = -1.0;
        assert_eq!(check_scan(&s, 2048), Err(ScanError::NegativeRange(7)));
        assert_eq!(check_scan(&scan(720), 100), Err(ScanError::TooManyBeams(720, 100)));
        let mut s = scan(720);
        s.angle_increment = f32::NAN;
        assert_eq!(check_scan(&s, 2048), Err(ScanError::NonFiniteGeometry));
        let mut s = scan(720);
        s.range_min = 40.0;
        assert_eq!(check_scan(&s, 2048), Err(ScanError::BadRangeLimits));
        assert!(check_scan(&LaserScan::default(), 2048).is_err()); // no beams
    }

    #[test]
    fn goals_are_taken_in_the_odometry_frame() {
        let mut g = PoseStamped::default();
        g.pose.position = Point { x: 1.0, y: 2.0, z: 0.0 };
        g.pose.orientation = msg::planar_quaternion(0.5);
        g.header.frame_id = "odom".into();
        assert_eq!(goal_of(&g, "odom"), Ok(([1.0, 2.0], Some(0.5))));
        g.header.frame_id = String::new();
        assert!(goal_of(&g, "odom").is_ok());
        g.header.frame_id = "map".into();
        assert!(goal_of(&g, "odom").unwrap_err().contains("a goal in frame `map` is refused"));
        g.header.frame_id = "odom".into();
        g.pose.orientation = Quaternion { x: 0.0, y: 0.0, z: 0.0, w: 0.0 };
        assert_eq!(goal_of(&g, "odom"), Ok(([1.0, 2.0], None)));
    }

    #[test]
    fn laser_poses_parse_in_radians_or_degrees() {
        assert_eq!("0.12,0,0".parse::<LaserPose>(), Ok(LaserPose([0.12, 0.0, 0.0])));
        assert_eq!("0.1, -0.2, 1.5".parse::<LaserPose>(), Ok(LaserPose([0.1, -0.2, 1.5])));
        let p = "0,0,90deg".parse::<LaserPose>().unwrap();
        assert_eq!(p.0[2], std::f64::consts::FRAC_PI_2);
        assert!("0,0".parse::<LaserPose>().unwrap_err().contains("x,y,yaw"));
        assert!("0,0,inf".parse::<LaserPose>().unwrap_err().contains("not a finite number"));
        assert!("a,0,0".parse::<LaserPose>().unwrap_err().contains("x (m) `a`"));
    }

    #[test]
    fn the_local_map_as_an_occupancy_grid() {
        let text = crate::session::tests_support::jackal(2.0);
        let s = wmr_scenario::load::from_str(&text, "jackal", &[]).unwrap().scenario;
        let mut session = ControlSession::new(&s);
        let mut robot = crate::session::RobotPlant::new(&s);
        let m = robot.measure();
        let scan = robot.scan().unwrap();
        session.scan(&scan).unwrap();
        session.step(0.0, &m, 1e-3);
        let map = session.local_map().unwrap();
        assert!(map.points() > 0);
        let grid = occupancy(map, [m.x, m.y], "odom");
        assert_eq!((grid.info.width, grid.info.height), (240, 240)); // 12 m of 5 cm cells
        assert_eq!(grid.data.len(), 240 * 240);
        let occupied = grid.data.iter().filter(|&&c| c == 100).count();
        assert_eq!(occupied, map.points()); // one point per cell
        assert!(!session.plan().is_empty());
        let p = plan(session.plan(), "odom");
        assert_eq!(p.poses.len(), session.plan().len());
    }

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
