//! # wmr-ros2: wmr as a ROS 2 node, over DDS, without a ROS installation
//!
//! The binary `wmr-ros2` has two subcommands (docs/ros2.md):
//!
//! - `controller`: the control session on a ROS 2 robot ([`controller`]): wheel efforts, or a
//!   `Twist` on `/cmd_vel` for a velocity-driven robot; scans from `/scan`, goals from
//!   `/goal_pose`;
//! - `robot`: wmr's plant as a ROS 2 robot ([`robot`]), optionally in lockstep, with its lidar
//!   and, for a velocity-driven robot, its wheel-speed loop.
//!
//! ROS 2 speaks DDS: the messages are serde structs in IDL field order ([`msg`]), put on the
//! wire by `ros2-client` on RustDDS ([`dds`]). The safety layer is [`safety`]; the two ends of
//! the loop are built from the simulator's own pieces in [`session`].

use clap::Args;

pub mod controller;
pub mod dds;
pub mod msg;
pub mod robot;
pub mod safety;
pub mod session;

use dds::QosSpec;

/// What both nodes share: the scenario, DDS and the QoS of the state and command topics.
#[derive(Args, Debug, Clone)]
pub struct Common {
    /// Scenario: a shipped name (`paper`, ...) or a TOML file.
    #[arg(long)]
    scenario: String,
    /// Override a scenario key (`--set simulation.duration=5`); repeatable.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
    /// DDS domain id; default: `ROS_DOMAIN_ID`, or 0.
    #[arg(long)]
    domain: Option<u16>,
    /// Use only the network interface with this address (repeatable); `127.0.0.1`: loopback
    /// only. Default: every interface.
    #[arg(long = "network", value_name = "IP")]
    networks: Vec<String>,
    /// QoS of the state topics (odometry, joint states): `reliable[:DEPTH]` or
    /// `best-effort[:DEPTH]`. The default best effort matches any publisher.
    #[arg(long, default_value_t = QosSpec::best_effort(100))]
    state_qos: QosSpec,
    /// QoS of the command topic. The default reliable matches any subscriber.
    #[arg(long, default_value_t = QosSpec::reliable(100))]
    command_qos: QosSpec,
    /// Odometry topic (`nav_msgs/msg/Odometry`).
    #[arg(long, default_value = "/odom")]
    odom_topic: String,
    /// Joint-state topic (`sensor_msgs/msg/JointState`).
    #[arg(long, default_value = "/joint_states")]
    joint_states_topic: String,
    /// Wheel-effort command topic (`std_msgs/msg/Float64MultiArray`, ros2_control's
    /// `JointGroupEffortController`).
    #[arg(long, default_value = "/wheel_effort_controller/commands")]
    command_topic: String,
    /// Velocity command topic (`geometry_msgs/msg/Twist`, or `TwistStamped` with `--stamped`):
    /// the command of a velocity-driven robot (`robot.drive = "velocity"`, docs/velocity.md).
    #[arg(long, default_value = "/cmd_vel")]
    cmd_vel_topic: String,
    /// Velocity commands as `geometry_msgs/msg/TwistStamped` (the stamp of the state each
    /// answers) instead of `Twist`: what Jazzy's `diff_drive_controller` takes.
    #[arg(long)]
    stamped: bool,
    /// Laser scan topic (`sensor_msgs/msg/LaserScan`).
    #[arg(long, default_value = "/scan")]
    scan_topic: String,
    /// QoS of the scan topic; the default is ROS 2's sensor-data profile (best effort, keep
    /// last 5), which matches any publisher.
    #[arg(long, default_value_t = QosSpec::best_effort(5))]
    scan_qos: QosSpec,
    /// The wheel joints' names, right then left (joint states; the robot's messages).
    #[arg(long, value_delimiter = ',', default_value = "right_wheel_joint,left_wheel_joint")]
    joint_names: Vec<String>,
    /// Order of the efforts in a command: `right,left` or `left,right` (the order of the
    /// effort controller's `joints` parameter).
    #[arg(long, value_delimiter = ',', default_value = "right,left")]
    joint_order: Vec<String>,
}

impl Common {
    /// The scenario, loaded and validated like `wmr run` does, with the law applied.
    pub fn scenario(&self, law: Option<&str>) -> anyhow::Result<wmr_scenario::Scenario> {
        let stdin = if self.scenario == "-" { Some(std::io::read_to_string(std::io::stdin())?) } else { None };
        let loaded = wmr_scenario::load::load(&self.scenario, &self.set, stdin.as_deref())
            .map_err(|e| anyhow::anyhow!("{e}"))?;
        let mut s = loaded.scenario;
        if let Some(l) = law {
            wmr_scenario::laws::apply_law(&mut s, l).map_err(|e| anyhow::anyhow!("--law: {e}"))?;
        }
        Ok(s)
    }

    /// The DDS domain: `--domain`, else `ROS_DOMAIN_ID`, else 0.
    pub fn domain(&self) -> anyhow::Result<u16> {
        match (self.domain, std::env::var("ROS_DOMAIN_ID")) {
            (Some(d), _) => Ok(d),
            (None, Ok(v)) if !v.is_empty() => {
                v.parse().map_err(|_| anyhow::anyhow!("ROS_DOMAIN_ID=`{v}` is not a domain id (0-232)"))
            }
            _ => Ok(0),
        }
    }

    /// True if the command's first element is the left wheel's.
    pub fn left_first(&self) -> anyhow::Result<bool> {
        match self.joint_order.iter().map(String::as_str).collect::<Vec<_>>()[..] {
            ["right", "left"] => Ok(false),
            ["left", "right"] => Ok(true),
            _ => anyhow::bail!("--joint-order is `right,left` or `left,right`, not `{}`", self.joint_order.join(",")),
        }
    }

    /// The wheel joints' names, right then left.
    pub fn joint_names(&self) -> anyhow::Result<[String; 2]> {
        match &self.joint_names[..] {
            [r, l] => Ok([r.clone(), l.clone()]),
            _ => anyhow::bail!("--joint-names takes two names, right then left"),
        }
    }
}
