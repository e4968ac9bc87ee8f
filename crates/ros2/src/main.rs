//! `wmr-ros2`: wmr as a ROS 2 node, over DDS, without a ROS installation (docs/ros2.md).
//!
//! - `wmr-ros2 controller --scenario FILE|NAME [--law L]`: the controller on a ROS 2 robot.
//! - `wmr-ros2 robot --scenario FILE|NAME [--lockstep]`: wmr's plant as a ROS 2 robot.

use std::process::ExitCode;

use clap::{Parser, Subcommand};

use wmr_ros2::{controller, robot};

/// wmr as a ROS 2 node over DDS (docs/ros2.md)
#[derive(Parser, Debug)]
#[command(name = "wmr-ros2", version)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Run the controller: subscribe to the robot's state (and scans, goals), publish wheel efforts or a velocity every period.
    Controller(Box<controller::ControllerArgs>),
    /// Run wmr's plant as a ROS 2 robot: publish odometry (and scans), apply the received efforts or velocity.
    Robot(Box<robot::RobotArgs>),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let r = match cli.command {
        Command::Controller(a) => controller::run(*a),
        Command::Robot(a) => robot::run(*a),
    };
    match r {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("wmr-ros2: error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
