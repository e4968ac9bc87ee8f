//! The scenario: everything that describes one experiment, as read from a TOML file.
//!
//! Every field has the paper's value as its default (SPEC S1-S10), so an empty file is the
//! `paper` scenario. Unknown keys are rejected (`deny_unknown_fields`). [`Scenario::resolve`]
//! fills in what defaults to other values (the nominal model defaults to the robot), and
//! [`crate::validate`] checks physical validity.

use serde::{Deserialize, Serialize};
use wmr_core::controller::{ComputedTorqueParams, EsoLawParams, LadrcParams, PdParams};
use wmr_core::dwa::DwaParams;
use wmr_core::params::{Bound, Valid};
use wmr_core::safety::SafetyParams;
use wmr_core::velocity::VelocityParams;
use wmr_core::{EsoParams, Friction, KanayamaParams, KinematicParams};
use wmr_nav::{DetourParams, LocalMapParams};

/// The default of `simulation.max_obstacles`: a guard against a runaway generated world.
pub const MAX_OBSTACLES: usize = 10_000;

/// The command rate of a velocity-driven robot when `robot.command_rate` is absent, Hz.
pub const DEFAULT_COMMAND_RATE: f64 = 20.0;

/// One experiment: robot, world, controller and simulation settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Scenario {
    /// Short name, used for the default output folder.
    pub name: String,
    /// One line saying what the scenario shows.
    pub description: String,
    /// Clock, seed and logging.
    pub simulation: SimulationCfg,
    /// The physical robot (the plant).
    pub robot: RobotCfg,
    /// Friction of the plant.
    pub friction: Friction,
    /// External disturbance `tau_d` per channel.
    pub disturbance: DisturbanceCfg,
    /// The controller's nominal model; each absent field equals the robot's.
    pub nominal: NominalCfg,
    /// What the controller measures.
    pub sensors: SensorsCfg,
    /// The reference trajectory.
    pub reference: ReferenceCfg,
    /// Default avoidance and detection radii of every obstacle.
    pub avoidance: AvoidanceCfg,
    /// Obstacles.
    pub obstacles: Vec<ObstacleCfg>,
    /// Control laws and their gains.
    pub controller: ControllerCfg,
    /// Extended state observer gains.
    pub observer: EsoParams,
    /// For `wmr compare`: the laws this scenario is meant to be compared under.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub compare: Option<CompareCfg>,
}

impl Default for Scenario {
    fn default() -> Self {
        Self {
            name: "paper".into(),
            description: "The paper's simulation: straight-line reference, one round obstacle, ESO-based law".into(),
            simulation: SimulationCfg::default(),
            robot: RobotCfg::default(),
            friction: Friction::default(),
            disturbance: DisturbanceCfg::default(),
            nominal: NominalCfg::default(),
            sensors: SensorsCfg::default(),
            reference: ReferenceCfg::default(),
            avoidance: AvoidanceCfg::default(),
            obstacles: vec![ObstacleCfg::default()],
            controller: ControllerCfg::default(),
            observer: EsoParams::default(),
            compare: None,
        }
    }
}

/// Clock, seed and logging (SPEC S2).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SimulationCfg {
    /// Simulated time `T`, s. Paper: 60.
    pub duration: f64,
    /// Control period and integration step `Ts`, s. Paper: 0.001. Must divide `duration`.
    pub step: f64,
    /// Seed of every random process (noise, random disturbances, random worlds).
    pub seed: u64,
    /// Log every n-th tick to `trajectory.csv` (the last tick is always logged). Paper: 1.
    pub log_every: u64,
    /// Upper bound on `duration / step`, a guard against a mistyped step. Raise it to run longer.
    pub max_ticks: u64,
    /// Upper bound on the number of obstacles, a guard against a runaway generated world. Raise it for more.
    pub max_obstacles: u64,
    /// Make the run fail (exit status 1) if the avoidance region `L <= d_s` is entered.
    pub fail_on_avoidance_violation: bool,
}

impl Default for SimulationCfg {
    fn default() -> Self {
        Self {
            duration: 60.0,
            step: 0.001,
            seed: 0,
            log_every: 1,
            max_ticks: 20_000_000,
            max_obstacles: MAX_OBSTACLES as u64,
            fail_on_avoidance_violation: false,
        }
    }
}

/// The physical robot (SPEC S1).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RobotCfg {
    /// Mass `m`, kg. Paper: 10.
    pub mass: f64,
    /// Moment of inertia about the vertical axis through P0, kg m^2 (at least `mass * com_offset^2`). Paper: 0.75.
    pub inertia: f64,
    /// Distance `d` from P0 forward to the centre of mass, m. Paper: 0.17.
    pub com_offset: f64,
    /// Half track width `b`, m. Paper: 0.22.
    pub half_track: f64,
    /// Wheel radius `r`, m. Paper: 0.05.
    pub wheel_radius: f64,
    /// Radius of the robot's footprint around P0, m; a collision is `L < footprint_radius`. Paper: 0.25.
    pub footprint_radius: f64,
    /// The footprint as a convex polygon `[[x, y], ...]` in the robot's frame about P0 (x
    /// forward, y to the left), m: collisions, clearances and the avoidance and detection radii
    /// then count from its edge (absent: the circle of `footprint_radius`, the paper's).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub footprint: Option<Vec<[f64; 2]>>,
    /// Per-wheel torque limit, N m (absent: no limit, as in the paper).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub torque_limit: Option<f64>,
    /// Coefficient of friction between the wheels and the ground (absent: not given). wmr's own
    /// plant assumes ideal rolling and does not use it; a plant with wheel-ground contact does
    /// (`wmr.mujoco`, docs/mujoco.md).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub ground_friction: Option<f64>,
    /// What the robot takes as its command: `"torque"` (wheel torques, the paper's) or
    /// `"velocity"` (a body velocity held between command instants, followed by the robot's own
    /// wheel-speed loop `[robot.wheel_loop]`; docs/velocity.md).
    #[serde(default, skip_serializing_if = "Drive::is_torque")]
    pub drive: Drive,
    /// The rate at which a velocity-driven robot is sent commands (each held until the next), Hz
    /// (absent: [`DEFAULT_COMMAND_RATE`]). Its period must be a whole number of `simulation.step`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub command_rate: Option<f64>,
    /// The wheel-speed loop of a velocity-driven robot (absent: the defaults).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wheel_loop: Option<WheelLoopParams>,
    /// Initial state.
    pub initial: InitialCfg,
}

/// What the robot takes as its command (`robot.drive`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Drive {
    /// Wheel torques (SPEC S1, the paper's).
    #[default]
    Torque,
    /// A body velocity `(v, omega)`, through the robot's wheel-speed loop.
    Velocity,
}

impl Drive {
    /// True for the paper's `"torque"`.
    pub fn is_torque(&self) -> bool {
        *self == Drive::Torque
    }
}

wmr_core::params! {
    #![serde]
    /// The wheel-speed loop of a velocity-driven robot (`[robot.wheel_loop]`, docs/velocity.md): per
    /// wheel a PI on the wheel's speed, run every simulation step in front of the dynamics, with
    /// the robot's torque limit and conditional integration against wind-up. Defaults are a
    /// typical motor controller's.
    pub struct WheelLoopParams {
        /// The proportional gain on the wheel-speed error.
        kp: f64 = 0.5; "N m s/rad", Valid::POSITIVE;
        /// The integral gain on the wheel-speed error.
        ki: f64 = 5.0; "N m/rad", Valid::NON_NEGATIVE;
    }
}

impl Default for RobotCfg {
    fn default() -> Self {
        Self {
            mass: 10.0,
            inertia: 0.75,
            com_offset: 0.17,
            half_track: 0.22,
            wheel_radius: 0.05,
            footprint_radius: 0.25,
            footprint: None,
            torque_limit: None,
            ground_friction: None,
            drive: Drive::Torque,
            command_rate: None,
            wheel_loop: None,
            initial: InitialCfg::default(),
        }
    }
}

/// Initial state of the plant (SPEC S2).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct InitialCfg {
    /// x of P0, m. Paper: 1.0.
    pub x: f64,
    /// y of P0, m. Paper: 1.5.
    pub y: f64,
    /// Heading, degrees. Paper: 60.
    pub heading_deg: f64,
    /// Forward speed, m/s. Paper: 0.35.
    pub v: f64,
    /// Turning rate, rad/s. Paper: 0.2.
    pub omega: f64,
}

impl Default for InitialCfg {
    fn default() -> Self {
        Self { x: 1.0, y: 1.5, heading_deg: 60.0, v: 0.35, omega: 0.2 }
    }
}

/// The disturbance `tau_d` of SPEC S1: a sum of terms per channel.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DisturbanceCfg {
    /// Terms on the forward channel, N. Paper: 0.5 + 1.0 sin(0.5 t).
    pub v: Vec<DisturbanceTerm>,
    /// Terms on the turning channel, N m. Paper: 0.2 sin(0.8 t).
    pub omega: Vec<DisturbanceTerm>,
}

impl Default for DisturbanceCfg {
    fn default() -> Self {
        Self {
            v: vec![
                DisturbanceTerm::Constant { value: 0.5 },
                DisturbanceTerm::Sine { amplitude: 1.0, angular_frequency: 0.5, phase: 0.0 },
            ],
            omega: vec![DisturbanceTerm::Sine { amplitude: 0.2, angular_frequency: 0.8, phase: 0.0 }],
        }
    }
}

/// One additive disturbance term (unit: N on `v`, N m on `omega`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum DisturbanceTerm {
    /// A constant `value`.
    Constant {
        /// Level, N or N m.
        value: f64,
    },
    /// `amplitude sin(angular_frequency t + phase)`.
    Sine {
        /// Amplitude, N or N m.
        amplitude: f64,
        /// Angular frequency, rad/s.
        angular_frequency: f64,
        /// Phase, rad.
        #[serde(default)]
        phase: f64,
    },
    /// A step: 0 before `time`, `value` from `time` on.
    Step {
        /// Switching time, s.
        time: f64,
        /// Level after the step, N or N m.
        value: f64,
    },
    /// Band-limited random noise, seeded by `simulation.seed`: a sum of `components` sines
    /// with random phases and frequencies spread over the band, scaled so that its standard
    /// deviation is `std`. A deterministic function of time (the RK4 stages evaluate it).
    Random {
        /// Standard deviation, N or N m.
        std: f64,
        /// Lower edge of the band, rad/s (not negative).
        min_angular_frequency: f64,
        /// Upper edge of the band, rad/s (at least `min_angular_frequency`).
        max_angular_frequency: f64,
        /// Number of sinusoids (1 to 4096). Default 32.
        #[serde(default = "default_components")]
        components: u32,
    },
}

fn default_components() -> u32 {
    32
}

fn default_goal_tolerance() -> f64 {
    0.1
}

fn default_goal_speed() -> f64 {
    1.0
}

/// The controller's nominal model (mismatch between plant and controller). Absent fields equal the robot's.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct NominalCfg {
    /// Nominal mass `m0`, kg.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mass: Option<f64>,
    /// Nominal inertia `J0` about P0, kg m^2.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub inertia: Option<f64>,
    /// Nominal centre-of-mass offset, m.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub com_offset: Option<f64>,
    /// Nominal half track, m.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub half_track: Option<f64>,
    /// Nominal wheel radius, m.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub wheel_radius: Option<f64>,
}

/// What the controller measures (SPEC S3). Paper: noise-free, everything known.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SensorsCfg {
    /// Standard deviation of Gaussian noise on x and y, m.
    pub noise_std_xy: f64,
    /// Standard deviation of Gaussian noise on the heading, rad.
    pub noise_std_heading: f64,
    /// Standard deviation of Gaussian noise on the forward speed, m/s.
    pub noise_std_v: f64,
    /// Standard deviation of Gaussian noise on the turning rate, rad/s.
    pub noise_std_omega: f64,
    /// Wheel encoders, counts per wheel revolution (absent: the velocities are measured
    /// directly, as in the paper). When set, `v` and `omega` are derived from the count
    /// differences over one tick (plus `noise_std_v`, `noise_std_omega` if those are set).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub encoder_counts_per_rev: Option<u32>,
    /// Measurement delay, whole ticks: the controller at `t_k` sees the measurement taken at
    /// `t_(k - delay_ticks)` (the first measurement until then). Paper: 0.
    pub delay_ticks: u32,
    /// Detection range, m of surface distance: an obstacle is unknown to the controller until
    /// its surface distance from P0 is at most this, and known from then on (absent: every
    /// obstacle is known from the start, as in the paper).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub detection_range: Option<f64>,
    /// What the controller knows of the obstacles: `"known"` (the obstacle list, cut by
    /// `detection_range`; the paper's) or `"lidar"` (no list at all: only the scans of
    /// `[sensors.lidar]`, turned into a local map of its own).
    #[serde(default, skip_serializing_if = "Perception::is_known")]
    pub perception: Perception,
    /// A 2-D lidar on the robot (absent: none).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lidar: Option<LidarParams>,
}

/// What the controller knows of the obstacles (`sensors.perception`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Perception {
    /// The obstacle list, exactly (cut by `sensors.detection_range` when set).
    #[default]
    Known,
    /// Nothing but the lidar's scans.
    Lidar,
}

impl Perception {
    /// True for the paper's `"known"`.
    pub fn is_known(&self) -> bool {
        *self == Perception::Known
    }
}

wmr_core::params! {
    #![serde]
    /// A 2-D lidar (`[sensors.lidar]`): beams cast exactly against every obstacle from the
    /// sensor's true pose, at `rate`, with noise and dropouts; the controller gets the latest
    /// scan. Ranges follow REP 117: `+inf` no return within `range_max`, `-inf` nearer than
    /// `range_min`, NaN a dropout. Defaults are a usual robot's (270 degrees, 720 beams, 0.1 to
    /// 30 m, 1 cm noise, 1 % dropout, 20 Hz).
    pub struct LidarParams {
        /// The field of view, centred on the sensor's forward axis; the first beam is at
        /// `-fov_deg / 2`, the last at `+fov_deg / 2`.
        fov_deg: f64 = 270.0; "degrees", Valid { lo: Bound::Open(0.0), hi: Bound::Closed(360.0) };
        /// The number of beams over the field of view.
        beams: usize = 720; "", Valid::between(2.0, 10_000.0);
        /// The nearest range the sensor measures (nearer: `-inf`).
        range_min: f64 = 0.1; "m", Valid::NON_NEGATIVE;
        /// The farthest range the sensor measures (no return within it: `+inf`).
        range_max: f64 = 30.0; "m", Valid::POSITIVE;
        /// The number of scans per second (at most one per control tick).
        rate: f64 = 20.0; "Hz", Valid::POSITIVE;
        /// The standard deviation of the Gaussian noise on every range.
        noise_std: f64 = 0.01; "m", Valid::NON_NEGATIVE;
        /// The probability that a beam returns nothing (NaN).
        dropout: f64 = 0.01; "", Valid::PROBABILITY;
        /// The sensor's pose on the robot, `[x, y, yaw_deg]` (m, m, degrees) about P0.
        mount: [f64; 3] = [0.0, 0.0, 0.0]; "m, m, degrees", Valid::ANY;
    }
}

impl LidarParams {
    /// The beams as a scan describes them (REP 117, `wmr_nav::scan::Scan`): `(angle_min,
    /// angle_increment)`, rad, in the sensor's frame: `-fov / 2` and `fov / (beams - 1)`, so
    /// that the last beam is at `+fov / 2` (one beam straight ahead, `(0, 1)`, if `beams < 2`,
    /// which the validation refuses). The simulated lidar and the bindings use this.
    pub fn angles(&self) -> (f64, f64) {
        let fov = wmr_core::math::deg(self.fov_deg);
        if self.beams >= 2 {
            (-0.5 * fov, fov / (self.beams - 1) as f64)
        } else {
            (0.0, 1.0)
        }
    }

    /// The sensor's pose on the robot, `[x m, y m, yaw rad]` about P0.
    pub fn mount_rad(&self) -> [f64; 3] {
        let [x, y, yaw_deg] = self.mount;
        [x, y, wmr_core::math::deg(yaw_deg)]
    }
}

/// The reference trajectory (SPEC S4).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum ReferenceCfg {
    /// A straight line at constant speed.
    Line {
        /// Position at t = 0, m.
        start: [f64; 2],
        /// Direction of travel, degrees.
        heading_deg: f64,
        /// Speed, m/s.
        speed: f64,
    },
    /// A circle at constant speed.
    Circle {
        /// Centre, m.
        center: [f64; 2],
        /// Radius, m (positive).
        radius: f64,
        /// Speed along the circle, m/s: positive counter-clockwise, negative clockwise.
        speed: f64,
        /// Polar angle of the start point about the centre, degrees. Default 0.
        #[serde(default)]
        start_angle_deg: f64,
    },
    /// A figure eight (lemniscate of Gerono): `(a sin(w t), b sin(2 w t))` about `center`,
    /// rotated by `rotation_deg`, `w = 2 pi / period`.
    Lemniscate {
        /// Centre (crossing point, and the start), m.
        center: [f64; 2],
        /// Half-width `a` along the long axis, m (positive).
        half_width: f64,
        /// Half-height `b` of the lobes, m (positive).
        half_height: f64,
        /// Time for one full figure, s (positive).
        period: f64,
        /// Direction of the long axis, degrees. Default 0.
        #[serde(default)]
        rotation_deg: f64,
    },
    /// A sine wave along a straight axis, at constant speed along the axis.
    Sinusoid {
        /// Point of the axis at t = 0, m.
        start: [f64; 2],
        /// Direction of the axis, degrees.
        heading_deg: f64,
        /// Speed along the axis, m/s.
        speed: f64,
        /// Amplitude across the axis, m.
        amplitude: f64,
        /// Wavelength along the axis, m (positive).
        wavelength: f64,
        /// Phase at t = 0, degrees. Default 0.
        #[serde(default)]
        phase_deg: f64,
    },
    /// Timed waypoints through a C2 cubic spline per axis; before the first time the
    /// reference holds the first point, after the last it holds the last point.
    Waypoints {
        /// `[t, x, y]` per waypoint (s, m, m), at least two, times strictly increasing.
        points: Vec<[f64; 3]>,
        /// `"clamped"` (default: given end velocities, zero unless set) or `"natural"`
        /// (zero end accelerations).
        #[serde(default)]
        end_condition: SplineEnd,
        /// Clamped only: velocity at the first waypoint, m/s. Default [0, 0].
        #[serde(default, skip_serializing_if = "Option::is_none")]
        start_velocity: Option<[f64; 2]>,
        /// Clamped only: velocity at the last waypoint, m/s. Default [0, 0].
        #[serde(default, skip_serializing_if = "Option::is_none")]
        end_velocity: Option<[f64; 2]>,
    },
    /// Go to a goal: a path planned on what the controller knows (the obstacle list, or the
    /// lidar's local map), time-parametrized under `speed_limit` and the acceleration the torque
    /// limit allows, tracked by the control law; the run ends when the goal is reached.
    Goal {
        /// The goal, m.
        #[serde(alias = "position")]
        goal: [f64; 2],
        /// The heading to arrive with, degrees (absent: any).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        heading_deg: Option<f64>,
        /// The distance from the goal at which it counts as reached, m. Default 0.1.
        #[serde(default = "default_goal_tolerance")]
        tolerance: f64,
        /// The largest speed along the planned path, m/s. Default 1.
        #[serde(default = "default_goal_speed")]
        speed_limit: f64,
    },
}

/// End conditions of the waypoint spline.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SplineEnd {
    /// Prescribed end velocities (`start_velocity`, `end_velocity`, zero by default): the
    /// reference starts and stops smoothly.
    #[default]
    Clamped,
    /// Zero second derivative at both ends (the velocity jumps to zero after the last point).
    Natural,
}

impl Default for ReferenceCfg {
    fn default() -> Self {
        ReferenceCfg::Line { start: [1.2, 0.0], heading_deg: 45.0, speed: 0.2 }
    }
}

/// Avoidance (`d_s`) and detection (`d_d`) radii, measured from an obstacle's surface (SPEC S5).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct AvoidanceCfg {
    /// Avoidance radius `d_s`, m. Paper: 0.30.
    pub safe_distance: f64,
    /// Detection radius `d_d`, m (greater than `safe_distance`). Paper: 0.60.
    pub detection_distance: f64,
}

impl Default for AvoidanceCfg {
    fn default() -> Self {
        Self { safe_distance: 0.30, detection_distance: 0.60 }
    }
}

/// One obstacle: its geometry (tagged by `kind`) and optional per-obstacle settings. Every
/// kind also takes `name`, `velocity` (m/s, a constant drift; default static),
/// `safe_distance` and `detection_distance`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum ObstacleCfg {
    /// A disc (`radius = 0`: the paper's point obstacle).
    Circle {
        /// A name for messages and figures (default: `obstacle N`).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        name: Option<String>,
        /// Centre, m.
        center: [f64; 2],
        /// Radius, m.
        radius: f64,
        /// Constant velocity, m/s (default: static).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        velocity: Option<[f64; 2]>,
        /// With `velocity`: turn back every this many seconds, going back and forth on a line
        /// (default: straight on).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        turn_back_every: Option<f64>,
        /// This obstacle's `d_s`, m (default: `avoidance.safe_distance`).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        safe_distance: Option<f64>,
        /// This obstacle's `d_d`, m (default: `avoidance.detection_distance`).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        detection_distance: Option<f64>,
    },
    /// A convex polygon, vertices in either orientation (3 to 16).
    Polygon {
        /// A name for messages and figures (default: `obstacle N`).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        name: Option<String>,
        /// Vertices `[x, y]`, m.
        vertices: Vec<[f64; 2]>,
        /// Constant velocity, m/s (default: static).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        velocity: Option<[f64; 2]>,
        /// With `velocity`: turn back every this many seconds, going back and forth on a line
        /// (default: straight on).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        turn_back_every: Option<f64>,
        /// This obstacle's `d_s`, m (default: `avoidance.safe_distance`).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        safe_distance: Option<f64>,
        /// This obstacle's `d_d`, m (default: `avoidance.detection_distance`).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        detection_distance: Option<f64>,
    },
    /// A rectangle (a box): a polygon given by centre, size and rotation.
    Rectangle {
        /// A name for messages and figures (default: `obstacle N`).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        name: Option<String>,
        /// Centre, m.
        center: [f64; 2],
        /// `[width, height]` before rotation, m (positive).
        size: [f64; 2],
        /// Rotation counter-clockwise, degrees. Default 0.
        #[serde(default)]
        rotation_deg: f64,
        /// Constant velocity, m/s (default: static).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        velocity: Option<[f64; 2]>,
        /// With `velocity`: turn back every this many seconds, going back and forth on a line
        /// (default: straight on).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        turn_back_every: Option<f64>,
        /// This obstacle's `d_s`, m (default: `avoidance.safe_distance`).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        safe_distance: Option<f64>,
        /// This obstacle's `d_d`, m (default: `avoidance.detection_distance`).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        detection_distance: Option<f64>,
    },
    /// A wall: the points within `thickness / 2` of the segment from `start` to `end`.
    Segment {
        /// A name for messages and figures (default: `obstacle N`).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        name: Option<String>,
        /// One end of the centre line, m.
        start: [f64; 2],
        /// The other end, m.
        end: [f64; 2],
        /// Full thickness, m (not negative; 0 is an ideal line). Default 0.
        #[serde(default)]
        thickness: f64,
        /// Constant velocity, m/s (default: static).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        velocity: Option<[f64; 2]>,
        /// With `velocity`: turn back every this many seconds, going back and forth on a line
        /// (default: straight on).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        turn_back_every: Option<f64>,
        /// This obstacle's `d_s`, m (default: `avoidance.safe_distance`).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        safe_distance: Option<f64>,
        /// This obstacle's `d_d`, m (default: `avoidance.detection_distance`).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        detection_distance: Option<f64>,
    },
}

impl Default for ObstacleCfg {
    fn default() -> Self {
        ObstacleCfg::Circle {
            name: None,
            center: [3.0, 1.8],
            radius: 0.2,
            velocity: None,
            turn_back_every: None,
            safe_distance: None,
            detection_distance: None,
        }
    }
}

/// The settings every obstacle kind has, borrowed mutably.
pub struct ObstacleCommon<'a> {
    /// Name.
    pub name: &'a mut Option<String>,
    /// `d_s`, m.
    pub safe_distance: &'a mut Option<f64>,
    /// `d_d`, m.
    pub detection_distance: &'a mut Option<f64>,
    /// Constant velocity, m/s.
    pub velocity: &'a mut Option<[f64; 2]>,
    /// Period of turning back, s.
    pub turn_back_every: &'a mut Option<f64>,
}

impl ObstacleCfg {
    /// The settings common to every kind.
    pub fn common(&mut self) -> ObstacleCommon<'_> {
        match self {
            ObstacleCfg::Circle { name, safe_distance, detection_distance, velocity, turn_back_every, .. }
            | ObstacleCfg::Polygon { name, safe_distance, detection_distance, velocity, turn_back_every, .. }
            | ObstacleCfg::Rectangle { name, safe_distance, detection_distance, velocity, turn_back_every, .. }
            | ObstacleCfg::Segment { name, safe_distance, detection_distance, velocity, turn_back_every, .. } => {
                ObstacleCommon { name, safe_distance, detection_distance, velocity, turn_back_every }
            }
        }
    }

    /// The kind, as written in the file (`circle`, `polygon`, `rectangle`, `segment`).
    pub fn kind(&self) -> &'static str {
        match self {
            ObstacleCfg::Circle { .. } => "circle",
            ObstacleCfg::Polygon { .. } => "polygon",
            ObstacleCfg::Rectangle { .. } => "rectangle",
            ObstacleCfg::Segment { .. } => "segment",
        }
    }

    /// The name (resolved scenarios always have one).
    pub fn name(&self) -> &str {
        match self {
            ObstacleCfg::Circle { name, .. }
            | ObstacleCfg::Polygon { name, .. }
            | ObstacleCfg::Rectangle { name, .. }
            | ObstacleCfg::Segment { name, .. } => name.as_deref().unwrap_or("obstacle"),
        }
    }

    /// The constant velocity, m/s (zero for a static obstacle).
    pub fn velocity(&self) -> [f64; 2] {
        match self {
            ObstacleCfg::Circle { velocity, .. }
            | ObstacleCfg::Polygon { velocity, .. }
            | ObstacleCfg::Rectangle { velocity, .. }
            | ObstacleCfg::Segment { velocity, .. } => velocity.unwrap_or([0.0; 2]),
        }
    }

    /// The period of turning back, s (absent: straight on).
    pub fn turn_back_every(&self) -> Option<f64> {
        match self {
            ObstacleCfg::Circle { turn_back_every, .. }
            | ObstacleCfg::Polygon { turn_back_every, .. }
            | ObstacleCfg::Rectangle { turn_back_every, .. }
            | ObstacleCfg::Segment { turn_back_every, .. } => *turn_back_every,
        }
    }

    /// `(d_s, d_d)`, m, with `avoidance` supplying what the obstacle leaves out.
    pub fn radii(&self, avoidance: &AvoidanceCfg) -> (f64, f64) {
        let (s, d) = match self {
            ObstacleCfg::Circle { safe_distance, detection_distance, .. }
            | ObstacleCfg::Polygon { safe_distance, detection_distance, .. }
            | ObstacleCfg::Rectangle { safe_distance, detection_distance, .. }
            | ObstacleCfg::Segment { safe_distance, detection_distance, .. } => (safe_distance, detection_distance),
        };
        (s.unwrap_or(avoidance.safe_distance), d.unwrap_or(avoidance.detection_distance))
    }

    /// The core's geometry of this obstacle (at `t = 0`), or why the numbers do not make one
    /// (a polygon that is not convex, too many vertices, ...).
    pub fn try_shape(&self) -> Result<wmr_core::Shape, wmr_core::geometry::PolygonError> {
        use wmr_core::geometry::{Polygon, Segment};
        Ok(match self {
            ObstacleCfg::Circle { center, radius, .. } => wmr_core::Shape::Circle { center: *center, radius: *radius },
            ObstacleCfg::Polygon { vertices, .. } => wmr_core::Shape::Polygon(Polygon::new(vertices)?),
            ObstacleCfg::Rectangle { center, size, rotation_deg, .. } => {
                wmr_core::Shape::Polygon(Polygon::rectangle(*center, *size, rotation_deg.to_radians())?)
            }
            ObstacleCfg::Segment { start, end, thickness, .. } => {
                wmr_core::Shape::Segment(Segment::new(*start, *end, 0.5 * thickness))
            }
        })
    }

    /// The core's geometry of this obstacle (at `t = 0`). Never panics: numbers that make no
    /// valid polygon (which validation rejects) give a point at the mean of the vertices.
    pub fn shape(&self) -> wmr_core::Shape {
        self.try_shape().unwrap_or_else(|_| {
            let pts: Vec<[f64; 2]> = match self {
                ObstacleCfg::Polygon { vertices, .. } => vertices.clone(),
                ObstacleCfg::Rectangle { center, .. } => vec![*center],
                _ => Vec::new(),
            };
            let n = pts.len().max(1) as f64;
            let c = pts.iter().fold([0.0; 2], |a, p| [a[0] + p[0] / n, a[1] + p[1] / n]);
            wmr_core::Shape::Circle { center: c, radius: 0.0 }
        })
    }
}

/// Which laws, and the gains of every law (only the chosen laws' are used). `docs/laws.md`
/// gives every law's equations and source; [`crate::laws`] has named presets.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ControllerCfg {
    /// The dynamic law: `"eso"` (the paper's eq. 15), `"pd"` (Table I's baseline), `"ladrc"`
    /// (linear ADRC, Gao) or `"computed_torque"` (Fierro and Lewis). Paper: `"eso"`.
    pub law: LawKind,
    /// The kinematic law: `"potential"` (SPEC S6, the paper's eq. 12 and its enhanced
    /// options) or `"kanayama"` (Kanayama et al. 1990 with the S6 potential). Paper: `"potential"`.
    pub kinematic_law: KinematicLawKind,
    /// Kinematic law (SPEC S6); its potential gain and bound serve every kinematic law.
    pub kinematic: KinematicParams,
    /// Kanayama kinematic law gains (used with `kinematic_law = "kanayama"`).
    pub kanayama: KanayamaParams,
    /// ESO-based dynamic law (SPEC S8).
    pub eso: EsoLawParams,
    /// PD baseline (SPEC S8).
    pub pd: PdParams,
    /// Linear ADRC (used with `law = "ladrc"`).
    pub ladrc: LadrcParams,
    /// Computed torque (used with `law = "computed_torque"`).
    pub computed_torque: ComputedTorqueParams,
    /// The safety layer (issue 11, `docs/laws.md`): barrier conditions that know the torque
    /// limit. Absent: off (paper); on in the `enhanced` preset.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub safety: Option<SafetyParams>,
    /// The detour planner (issue 11, `docs/laws.md`): plans around obstacles when the straight
    /// way to the reference is blocked. Absent: off (paper); on in the `enhanced` preset.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub detour: Option<DetourParams>,
    /// The dynamic window approach's gains (used with `kinematic_law = "dwa"`; absent: defaults).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dwa: Option<DwaParams>,
    /// The local map the controller builds from scans (used with `sensors.perception =
    /// "lidar"`; absent: defaults).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub local_map: Option<LocalMapParams>,
    /// The velocity output (used with `robot.drive = "velocity"`; absent: defaults): the
    /// velocity observer and its correction of the command (`docs/velocity.md`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub velocity: Option<VelocityParams>,
}

impl Default for ControllerCfg {
    fn default() -> Self {
        Self {
            law: LawKind::Eso,
            kinematic_law: KinematicLawKind::Potential,
            kinematic: KinematicParams::default(),
            kanayama: KanayamaParams::default(),
            eso: EsoLawParams::default(),
            pd: PdParams::default(),
            ladrc: LadrcParams::default(),
            computed_torque: ComputedTorqueParams::default(),
            safety: None,
            detour: None,
            dwa: None,
            local_map: None,
            velocity: None,
        }
    }
}

/// The dynamic laws.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LawKind {
    /// The paper's ESO-based law.
    Eso,
    /// PD baseline without observer.
    Pd,
    /// Linear ADRC with Gao's bandwidth parameterisation (its own linear ESO).
    Ladrc,
    /// Fierro and Lewis's computed torque with the nominal model, no observer.
    ComputedTorque,
}

/// The kinematic laws.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum KinematicLawKind {
    /// SPEC S6: `u_d = sigma z_r' - k1 (e + g_V grad V) + circulation`, heading along `u_d`.
    Potential,
    /// Kanayama et al. (1990), reference point moved by `-g_V grad V`.
    Kanayama,
    /// The dynamic window approach (Fox, Burgard and Thrun 1997), gains in `[controller.dwa]`.
    Dwa,
}

/// Settings for `wmr compare`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CompareCfg {
    /// Laws to run, by preset name (`wmr laws` lists them), in table order.
    pub laws: Vec<String>,
}

impl Scenario {
    /// The robot's footprint for the controller and the true world: the `robot.footprint`
    /// polygon (vertices in the robot frame about P0, m), or a point robot (the paper's, and any
    /// polygon validation refuses).
    pub fn footprint(&self) -> wmr_core::footprint::Footprint {
        use wmr_core::footprint::Footprint;
        match self.robot.footprint.as_deref().map(wmr_core::geometry::Polygon::new) {
            Some(Ok(p)) => Footprint::polygon(p),
            _ => Footprint::Point,
        }
    }

    /// Number of control ticks `N = round(T / Ts)`; the run has `N + 1` ticks, `k = 0..=N`.
    pub fn ticks(&self) -> u64 {
        (self.simulation.duration / self.simulation.step).round() as u64
    }

    /// The command rate of a velocity-driven robot, Hz (`robot.command_rate` or
    /// [`DEFAULT_COMMAND_RATE`]); `None` under torque drive.
    pub fn command_rate(&self) -> Option<f64> {
        (self.robot.drive == Drive::Velocity).then(|| self.robot.command_rate.unwrap_or(DEFAULT_COMMAND_RATE))
    }

    /// Simulation steps per control period: 1 under torque drive (the controller runs every
    /// step, SPEC S2), `round(1 / (command_rate step))` under velocity drive (at least 1).
    pub fn command_every(&self) -> u64 {
        match self.command_rate() {
            Some(rate) => (1.0 / (rate * self.simulation.step)).round().max(1.0) as u64,
            None => 1,
        }
    }

    /// The controller's period, s: `simulation.step` under torque drive, `command_every` steps
    /// under velocity drive.
    pub fn control_period(&self) -> f64 {
        self.command_every() as f64 * self.simulation.step
    }

    /// Fill in every value that defaults to another one (the nominal model defaults to the
    /// robot, obstacle radii to `avoidance`), so that the result is explicit and printing it
    /// gives a file that runs identically.
    pub fn resolve(mut self) -> Self {
        let r = &self.robot;
        let n = &mut self.nominal;
        n.mass.get_or_insert(r.mass);
        n.inertia.get_or_insert(r.inertia);
        n.com_offset.get_or_insert(r.com_offset);
        n.half_track.get_or_insert(r.half_track);
        n.wheel_radius.get_or_insert(r.wheel_radius);
        for (i, o) in self.obstacles.iter_mut().enumerate() {
            let c = o.common();
            c.name.get_or_insert_with(|| format!("obstacle {}", i + 1));
            c.safe_distance.get_or_insert(self.avoidance.safe_distance);
            c.detection_distance.get_or_insert(self.avoidance.detection_distance);
        }
        self
    }

    /// The fully resolved scenario as TOML text.
    pub fn to_toml(&self) -> String {
        toml::to_string(self).expect("a scenario always serialises")
    }
}
