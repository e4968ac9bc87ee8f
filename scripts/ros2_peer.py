#!/usr/bin/env python3
"""An independent DDS peer for `wmr-ros2 controller`: Eclipse Cyclone DDS (PyPI `cyclonedds`)
playing a simple robot, the way a ROS 2 robot speaks (topic `rt/odom`, type
`nav_msgs::msg::dds_::Odometry_`; commands on `rt/wheel_effort_controller/commands`).

Run by scripts/ros2-check.sh, inside a loopback-only network namespace. Phases:
  1. discovery: publish odometry every period until the first command comes back;
  2. the measured run: `--duration` s at `--rate` Hz, each command paired with its state by
     the stamp in its label (`efforts@SEC.NANOSEC`) for the round trip;
  3. the timeout case: stop publishing for `--pause` s (the controller must send zero
     efforts, `zero@...`), then publish again for `--resume` s (it must recover).
Prints one JSON object of measurements.

With `--scan-rate HZ` it also plays a lidar: after discovery (the first command, zero efforts
included: a controller that sees through a lidar answers zeros until its first scan) and
`--settle` s of odometry alone, it publishes a `sensor_msgs/LaserScan` every `1 / HZ` s on
`rt/scan` (best effort, keep last 5: ROS 2's sensor-data profile), stamped with its tick and
sent before that tick's odometry, 270 degrees, 720 beams, with `+inf`, `-inf` and NaN ranges
(REP 117); with `--scan-pause S` the scans stop for S s in the middle of the run (the odometry
goes on), and the peer reports the stamp at which the controller's zero efforts began.

With `--twist` it plays a velocity-driven robot instead: it takes `geometry_msgs/Twist` on
`rt/cmd_vel` (no labels: no round trips), its velocity following the command with a 0.1 s lag,
and counts the commands and their rate.

The robot is a unicycle with the paper's mass, inertia and wheel geometry and viscous friction
(semi-implicit Euler): it only has to move plausibly under the efforts; the bit-exact check is
the lockstep run against wmr's own plant.
"""
import argparse
import json
import math
import os
import statistics
import time
from dataclasses import dataclass, field

from cyclonedds.core import InstanceState, ReadCondition, SampleState, ViewState, WaitSet
from cyclonedds.domain import DomainParticipant
from cyclonedds.idl import IdlStruct
from cyclonedds.idl.types import array, float32, float64, int32, sequence, uint32
from cyclonedds.pub import DataWriter
from cyclonedds.qos import Policy, Qos
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic


# ---- messages, fields in IDL order, DDS type names as ROS 2 uses them -----------------------
@dataclass
class Time(IdlStruct, typename="builtin_interfaces::msg::dds_::Time_"):
    sec: int32 = 0
    nanosec: uint32 = 0


@dataclass
class Header(IdlStruct, typename="std_msgs::msg::dds_::Header_"):
    stamp: Time = field(default_factory=Time)
    frame_id: str = ""


@dataclass
class Point(IdlStruct, typename="geometry_msgs::msg::dds_::Point_"):
    x: float64 = 0.0
    y: float64 = 0.0
    z: float64 = 0.0


@dataclass
class Quaternion(IdlStruct, typename="geometry_msgs::msg::dds_::Quaternion_"):
    x: float64 = 0.0
    y: float64 = 0.0
    z: float64 = 0.0
    w: float64 = 1.0


@dataclass
class Pose(IdlStruct, typename="geometry_msgs::msg::dds_::Pose_"):
    position: Point = field(default_factory=Point)
    orientation: Quaternion = field(default_factory=Quaternion)


@dataclass
class PoseWithCovariance(IdlStruct, typename="geometry_msgs::msg::dds_::PoseWithCovariance_"):
    pose: Pose = field(default_factory=Pose)
    covariance: array[float64, 36] = field(default_factory=lambda: [0.0] * 36)


@dataclass
class Vector3(IdlStruct, typename="geometry_msgs::msg::dds_::Vector3_"):
    x: float64 = 0.0
    y: float64 = 0.0
    z: float64 = 0.0


@dataclass
class Twist(IdlStruct, typename="geometry_msgs::msg::dds_::Twist_"):
    linear: Vector3 = field(default_factory=Vector3)
    angular: Vector3 = field(default_factory=Vector3)


@dataclass
class TwistWithCovariance(IdlStruct, typename="geometry_msgs::msg::dds_::TwistWithCovariance_"):
    twist: Twist = field(default_factory=Twist)
    covariance: array[float64, 36] = field(default_factory=lambda: [0.0] * 36)


@dataclass
class LaserScan(IdlStruct, typename="sensor_msgs::msg::dds_::LaserScan_"):
    header: Header = field(default_factory=Header)
    angle_min: float32 = 0.0
    angle_max: float32 = 0.0
    angle_increment: float32 = 0.0
    time_increment: float32 = 0.0
    scan_time: float32 = 0.0
    range_min: float32 = 0.0
    range_max: float32 = 0.0
    ranges: sequence[float32] = field(default_factory=list)
    intensities: sequence[float32] = field(default_factory=list)


@dataclass
class Odometry(IdlStruct, typename="nav_msgs::msg::dds_::Odometry_"):
    header: Header = field(default_factory=Header)
    child_frame_id: str = ""
    pose: PoseWithCovariance = field(default_factory=PoseWithCovariance)
    twist: TwistWithCovariance = field(default_factory=TwistWithCovariance)


@dataclass
class MultiArrayDimension(IdlStruct, typename="std_msgs::msg::dds_::MultiArrayDimension_"):
    label: str = ""
    size: uint32 = 0
    stride: uint32 = 0


@dataclass
class MultiArrayLayout(IdlStruct, typename="std_msgs::msg::dds_::MultiArrayLayout_"):
    dim: sequence[MultiArrayDimension] = field(default_factory=list)
    data_offset: uint32 = 0


@dataclass
class Float64MultiArray(IdlStruct, typename="std_msgs::msg::dds_::Float64MultiArray_"):
    layout: MultiArrayLayout = field(default_factory=MultiArrayLayout)
    data: sequence[float64] = field(default_factory=list)


# ---- the robot ------------------------------------------------------------------------------
M, J, R, B = 10.0, 0.75, 0.05, 0.22  # kg, kg m^2, m, m (the paper's robot)
C_V, C_W = 0.5, 0.05  # viscous friction, N s/m and N m s


class Robot:
    def __init__(self):
        self.x, self.y, self.theta, self.v, self.omega = 1.0, 1.5, math.radians(60), 0.35, 0.2

    def follow(self, nu, dt, lag=0.1):
        """A velocity-driven robot: v and omega follow the command `nu` with a first-order lag."""
        self.v += dt * (nu[0] - self.v) / lag
        self.omega += dt * (nu[1] - self.omega) / lag
        self.theta += dt * self.omega
        self.x += dt * self.v * math.cos(self.theta)
        self.y += dt * self.v * math.sin(self.theta)

    def step(self, tau, dt):
        tr, tl = tau
        self.v += dt * ((tr + tl) / R - C_V * self.v) / M
        self.omega += dt * (B * (tr - tl) / R - C_W * self.omega) / J
        self.theta += dt * self.omega
        self.x += dt * self.v * math.cos(self.theta)
        self.y += dt * self.v * math.sin(self.theta)

    def odometry(self, k, period_ns):
        ns = k * period_ns
        h = 0.5 * self.theta
        return Odometry(
            header=Header(stamp=Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000), frame_id="odom"),
            child_frame_id="base_link",
            pose=PoseWithCovariance(pose=Pose(
                position=Point(x=self.x, y=self.y),
                orientation=Quaternion(z=math.sin(h), w=math.cos(h)))),
            twist=TwistWithCovariance(twist=Twist(linear=Vector3(x=self.v), angular=Vector3(z=self.omega))),
        )


class Clock:
    """Ticks every `period_ns` (tick k due at `t0 + k period_ns`, perf_counter ns), waiting on
    the waitset `ws` between ticks and calling `drain` when it fires, so that arrivals are
    timestamped as they come."""

    def __init__(self, ws, period_ns):
        self.ws, self.period_ns = ws, period_ns
        self.k = 0
        self.t0 = time.perf_counter_ns()

    def due(self, k):
        return self.t0 + k * self.period_ns

    def run_until(self, until_ns, drain, tick):
        """Run `tick(k)` at every tick due before `until_ns`."""
        while True:
            due = self.due(self.k)
            if due >= until_ns:
                return
            while True:
                now = time.perf_counter_ns()
                if now >= due:
                    break
                if self.ws.wait(due - now) > 0:
                    drain()
            tick(self.k)
            self.k += 1


def open_peer(a, command_topic, command_type):
    """The participant, its odometry writer on --odom-topic and its reader of `command_type` on
    `command_topic` (reliable, keep last --depth, volatile), and a waitset on the reader."""
    dp = DomainParticipant(0)
    qos = Qos(Policy.Reliability.Reliable(max_blocking_time=100_000_000),
              Policy.History.KeepLast(a.depth), Policy.Durability.Volatile)
    writer = DataWriter(dp, Topic(dp, a.odom_topic, Odometry), qos=qos)
    reader = DataReader(dp, Topic(dp, command_topic, command_type), qos=qos)
    ws = WaitSet(dp)
    ws.attach(ReadCondition(reader, SampleState.Any | ViewState.Any | InstanceState.Any))
    return dp, writer, reader, ws


def parse_label(label):
    """`efforts@SEC.NANOSEC` or `zero@SEC.NANOSEC` -> (zero, stamp in ns)."""
    kind, _, stamp = label.partition("@")
    sec, _, nsec = stamp.partition(".")
    return kind == "zero", int(sec) * 1_000_000_000 + int(nsec)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--rate", type=float, default=1000.0, help="states per second")
    ap.add_argument("--duration", type=float, default=10.0, help="measured run, s")
    ap.add_argument("--pause", type=float, default=0.1, help="silence of the timeout case, s")
    ap.add_argument("--resume", type=float, default=0.5, help="publishing again after it, s")
    ap.add_argument("--depth", type=int, default=100, help="keep-last depth of both topics")
    ap.add_argument("--discovery-timeout", type=float, default=20.0)
    ap.add_argument("--odom-topic", default="rt/odom")
    ap.add_argument("--command-topic", default="rt/wheel_effort_controller/commands")
    ap.add_argument("--scan-rate", type=float, default=0.0, help="LaserScan per second (0: none)")
    ap.add_argument("--scan-pause", type=float, default=0.0, help="scans stop for this long mid-run, s")
    ap.add_argument("--settle", type=float, default=0.5, help="odometry alone before the scans, s")
    ap.add_argument("--scan-topic", default="rt/scan")
    ap.add_argument("--twist", action="store_true", help="take Twist on --cmd-vel-topic instead of efforts")
    ap.add_argument("--cmd-vel-topic", default="rt/cmd_vel")
    a = ap.parse_args()
    if a.twist:
        return twist_peer(a)

    t_start = time.perf_counter_ns()
    period_ns = round(1e9 / a.rate)
    dp, writer, reader, ws = open_peer(a, a.command_topic, Float64MultiArray)
    sensor_qos = Qos(Policy.Reliability.BestEffort, Policy.History.KeepLast(5), Policy.Durability.Volatile)
    scan_writer = DataWriter(dp, Topic(dp, a.scan_topic, LaserScan), qos=sensor_qos) if a.scan_rate > 0 else None
    scan_every = max(1, round(a.rate / a.scan_rate)) if a.scan_rate > 0 else 0
    scans = {"on": False, "published": 0, "last_stamp": None, "stamps": []}
    scan_msg = laser_scan(0, a.scan_rate) if scan_writer else None  # the ranges built once

    robot = Robot()
    tau = [0.0, 0.0]
    sent = {}  # stamp ns -> publish time ns
    answers = {}  # stamp ns -> arrival time ns (efforts only)
    zeros = []  # (arrival ns, stamp ns, data)
    efforts_after = []  # arrival times of efforts commands
    clock = Clock(ws, period_ns)

    def drain():
        nonlocal tau
        now = time.perf_counter_ns()
        for c in reader.take(N=1000):
            if not c.layout.dim or len(c.data) != 2:
                continue
            zero, stamp = parse_label(c.layout.dim[0].label)
            tau = [c.data[0], c.data[1]]
            if zero:
                zeros.append((now, stamp, list(c.data)))
            else:
                answers.setdefault(stamp, now)
                efforts_after.append(now)

    def run_until(until_ns, publish):
        """Tick until `until_ns`, publishing the state at each tick if `publish`."""
        def tick(k):
            if publish:
                stamp = k * period_ns
                if scans["on"] and k % scan_every == 0:
                    scan_msg.header.stamp = Time(sec=stamp // 1_000_000_000, nanosec=stamp % 1_000_000_000)
                    scan_writer.write(scan_msg)
                    scans["published"] += 1
                    scans["last_stamp"] = stamp
                    scans["stamps"].append(stamp)
                sent[stamp] = time.perf_counter_ns()
                writer.write(robot.odometry(k, period_ns))
            drain()
            robot.step(tau, period_ns * 1e-9)
        clock.run_until(until_ns, drain, tick)

    # 1. discovery: until the first command comes back (with scans, zero efforts count: the
    #    controller answers zeros until its first scan)
    deadline = t_start + int(a.discovery_timeout * 1e9)
    while not (answers or (scan_writer and zeros)):
        if time.perf_counter_ns() > deadline:
            print(json.dumps({"error": f"no command within {a.discovery_timeout} s"}))
            raise SystemExit(1)
        run_until(clock.due(clock.k + 1), True)
    discovery_s = (min(list(answers.values()) + [z[0] for z in zeros]) - t_start) * 1e-9
    scan_pause = None
    if scan_writer:
        # odometry alone while the scan endpoints match, then the scans with it
        run_until(time.perf_counter_ns() + int(a.settle * 1e9), True)
        scans["on"] = True
    # 2. the measured run
    first_k = clock.k
    begin = clock.due(clock.k)
    if scan_writer and a.scan_pause > 0:
        run_until(begin + int(a.duration * 5e8), True)
        scans["on"] = False
        paused_after = scans["last_stamp"]
        n_zeros = len(zeros)
        run_until(time.perf_counter_ns() + int(a.scan_pause * 1e9), True)
        scans["on"] = True
        stale = [z for z in zeros[n_zeros:] if z[1] > paused_after]
        scan_pause = {
            "last_scan_stamp_s": paused_after * 1e-9,
            "zero_after_stamp_ms": round((stale[0][1] - paused_after) * 1e-6, 3) if stale else None,
            "zero_commands": len(stale),
            "all_zero": all(z[2] == [0.0, 0.0] for z in stale) and bool(stale),
        }
        n_eff = len(efforts_after)
        run_until(begin + int(a.duration * 1e9), True)
        scan_pause["efforts_again"] = len(efforts_after) > n_eff
    else:
        run_until(begin + int(a.duration * 1e9), True)
    measured = [s for s in sent if s >= first_k * period_ns]
    end_k = clock.k
    last_sent = sent[max(sent)]
    # 3. the timeout case: silence (answers to the last states still count), then publish again
    run_until(time.perf_counter_ns() + int(a.pause * 1e9), False)
    zeros_in_pause = [z for z in zeros if z[0] > last_sent]
    answered = [s for s in measured if s in answers]
    rtts = sorted((answers[s] - sent[s]) * 1e-6 for s in answered)
    span_s = (max(answers[s] for s in answered) - min(answers[s] for s in answered)) * 1e-9 if answered else 0.0
    resumed_at = time.perf_counter_ns()
    n_efforts_before = len(efforts_after)
    run_until(resumed_at + int(a.resume * 1e9), True)
    recovered = [t for t in efforts_after[n_efforts_before:] if t > resumed_at]
    p99 = rtts[min(len(rtts) - 1, int(math.ceil(0.99 * len(rtts))) - 1)] if rtts else None
    out = {
        "discovery_s": round(discovery_s, 4),
        "states_published": len(measured),
        "commands_answered": len(answered),
        "received_fraction": round(len(answered) / len(measured), 6) if measured else 0.0,
        "rate_hz": round((len(answered) - 1) / span_s, 1) if span_s > 0 else 0.0,
        "rtt_median_ms": round(statistics.median(rtts), 4) if rtts else None,
        "rtt_p99_ms": round(p99, 4) if p99 is not None else None,
        "rtt_max_ms": round(rtts[-1], 4) if rtts else None,
        "ticks": end_k - first_k,
        "timeout_zero_after_ms": round((zeros_in_pause[0][0] - last_sent) * 1e-6, 3) if zeros_in_pause else None,
        "timeout_zero_commands": len(zeros_in_pause),
        "timeout_zero_all_zero": all(z[2] == [0.0, 0.0] for z in zeros_in_pause) and bool(zeros_in_pause),
        "timeout_recovered_after_ms": round((recovered[0] - resumed_at) * 1e-6, 3) if recovered else None,
        "load_avg_1m": round(os.getloadavg()[0], 2),
    }
    if scan_writer:
        out["scans_published"] = scans["published"]
        out["scan_every_ticks"] = scan_every
        out["scan_pause"] = scan_pause
    print(json.dumps(out))


def laser_scan(stamp_ns, rate, beams=720):
    """A 270 degree scan of open space (REP 117): +inf (nothing within range_max) but for a
    dropout (NaN) every 10th beam and one beam too near (-inf)."""
    fov = math.radians(270.0)
    ranges = [math.inf] * beams
    for i in range(0, beams, 10):
        ranges[i] = math.nan
    ranges[beams // 2] = -math.inf
    return LaserScan(
        header=Header(stamp=Time(sec=stamp_ns // 1_000_000_000, nanosec=stamp_ns % 1_000_000_000), frame_id="laser"),
        angle_min=-fov / 2, angle_max=fov / 2, angle_increment=fov / (beams - 1),
        scan_time=1.0 / rate, range_min=0.1, range_max=30.0, ranges=ranges)


def twist_peer(a):
    """A velocity-driven robot: odometry at --rate for --duration s after the first Twist, every
    Twist counted."""
    t_start = time.perf_counter_ns()
    period_ns = round(1e9 / a.rate)
    _, writer, reader, ws = open_peer(a, a.cmd_vel_topic, Twist)
    robot = Robot()
    nu = [0.0, 0.0]
    arrivals = []
    clock = Clock(ws, period_ns)

    def drain():
        nonlocal nu
        now = time.perf_counter_ns()
        for c in reader.take(N=1000):
            nu = [c.linear.x, c.angular.z]
            arrivals.append(now)

    def run_until(until_ns, publish=True):
        def tick(k):
            if publish:
                writer.write(robot.odometry(k, period_ns))
            drain()
            robot.follow(nu, period_ns * 1e-9)
        clock.run_until(until_ns, drain, tick)

    deadline = t_start + int(a.discovery_timeout * 1e9)
    # the controller's Twist writer matched before the first state, and a little more for it to
    # have matched us (the controller answers from the first state it gets: none is lost)
    while reader.get_subscription_matched_status().current_count < 1:
        if time.perf_counter_ns() > deadline:
            print(json.dumps({"error": f"no Twist writer on {a.cmd_vel_topic} within {a.discovery_timeout} s"}))
            raise SystemExit(1)
        time.sleep(0.01)
    time.sleep(0.3)
    clock.t0 = time.perf_counter_ns()
    while not arrivals:
        if time.perf_counter_ns() > deadline:
            print(json.dumps({"error": f"no Twist within {a.discovery_timeout} s"}))
            raise SystemExit(1)
        run_until(clock.due(clock.k + 1))
    discovery_s = (arrivals[0] - t_start) * 1e-9
    run_until(clock.due(clock.k) + int(a.duration * 1e9))
    states = clock.k
    # the last answers, not the zeros of the controller's timeout (3 command periods later)
    run_until(time.perf_counter_ns() + 20_000_000, publish=False)
    span = (arrivals[-1] - arrivals[0]) * 1e-9
    print(json.dumps({
        "discovery_s": round(discovery_s, 4),
        "states_published": states,
        "twists_received": len(arrivals),
        "twist_rate_hz": round((len(arrivals) - 1) / span, 3) if span > 0 else 0.0,
        "load_avg_1m": round(os.getloadavg()[0], 2),
    }))


if __name__ == "__main__":
    main()
