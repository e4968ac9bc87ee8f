//! The scenario: everything that describes one experiment, as read from a TOML file.
//!
//! Every field has the paper's value as its default (SPEC S1-S10), so an empty file is the
//! `paper` scenario. Unknown keys are rejected (`deny_unknown_fields`). [`Scenario::resolve`]
//! fills in what defaults to other values (the nominal model defaults to the robot), and
//! [`crate::validate`] checks physical validity.

use serde::{Deserialize, Serialize};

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
    pub friction: FrictionCfg,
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
    pub observer: ObserverCfg,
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
            friction: FrictionCfg::default(),
            disturbance: DisturbanceCfg::default(),
            nominal: NominalCfg::default(),
            sensors: SensorsCfg::default(),
            reference: ReferenceCfg::default(),
            avoidance: AvoidanceCfg::default(),
            obstacles: vec![ObstacleCfg::default()],
            controller: ControllerCfg::default(),
            observer: ObserverCfg::default(),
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
            max_obstacles: crate::validate::MAX_OBSTACLES as u64,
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
    /// Per-wheel torque limit, N m (absent: no limit, as in the paper).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub torque_limit: Option<f64>,
    /// Coefficient of friction between the wheels and the ground (absent: not given). wmr's own
    /// plant assumes ideal rolling and does not use it; a plant with wheel-ground contact does
    /// (`wmr.mujoco`, docs/mujoco.md).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub ground_friction: Option<f64>,
    /// Initial state.
    pub initial: InitialCfg,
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
            torque_limit: None,
            ground_friction: None,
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

/// Friction of the plant (SPEC S1).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FrictionCfg {
    /// Viscous coefficient, forward channel, N s/m. Paper: 0.5.
    pub viscous_v: f64,
    /// Coulomb level, forward channel, N. Paper: 0.3.
    pub coulomb_v: f64,
    /// Viscous coefficient, turning channel, N m s. Paper: 0.05.
    pub viscous_omega: f64,
    /// Coulomb level, turning channel, N m. Paper: 0.03.
    pub coulomb_omega: f64,
    /// Speed scale of the smoothed sign `tanh(v / s)`, m/s. Paper: 0.01.
    pub smoothing_v: f64,
    /// Turning-rate scale of `tanh(omega / s)`, rad/s. Paper: 0.01.
    pub smoothing_omega: f64,
}

impl Default for FrictionCfg {
    fn default() -> Self {
        let f = wmr_core::Friction::default();
        Self {
            viscous_v: f.viscous_v,
            coulomb_v: f.coulomb_v,
            viscous_omega: f.viscous_omega,
            coulomb_omega: f.coulomb_omega,
            smoothing_v: f.smoothing_v,
            smoothing_omega: f.smoothing_omega,
        }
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
    /// A static goal (set-point regulation).
    Goal {
        /// Goal position, m.
        position: [f64; 2],
        /// Heading reported as the reference heading, degrees (only `e_theta` uses it). Default 0.
        #[serde(default)]
        heading_deg: f64,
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
}

impl ObstacleCfg {
    /// The settings common to every kind.
    pub fn common(&mut self) -> ObstacleCommon<'_> {
        match self {
            ObstacleCfg::Circle { name, safe_distance, detection_distance, velocity, .. }
            | ObstacleCfg::Polygon { name, safe_distance, detection_distance, velocity, .. }
            | ObstacleCfg::Rectangle { name, safe_distance, detection_distance, velocity, .. }
            | ObstacleCfg::Segment { name, safe_distance, detection_distance, velocity, .. } => {
                ObstacleCommon { name, safe_distance, detection_distance, velocity }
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
    /// Kinematic law (SPEC S6).
    pub kinematic: KinematicCfg,
    /// Kanayama kinematic law gains (used with `kinematic_law = "kanayama"`).
    pub kanayama: KanayamaCfg,
    /// ESO-based dynamic law (SPEC S8).
    pub eso: EsoLawCfg,
    /// PD baseline (SPEC S8).
    pub pd: PdCfg,
    /// Linear ADRC (used with `law = "ladrc"`).
    pub ladrc: LadrcCfg,
    /// Computed torque (used with `law = "computed_torque"`).
    pub computed_torque: ComputedTorqueCfg,
    /// The safety layer (issue 11, `docs/laws.md`): barrier conditions that know the torque
    /// limit. Absent: off (paper); on in the `enhanced` preset.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub safety: Option<SafetyCfg>,
    /// The detour planner (issue 11, `docs/laws.md`): plans around obstacles when the straight
    /// way to the reference is blocked. Absent: off (paper); on in the `enhanced` preset.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub detour: Option<DetourCfg>,
    /// The dynamic window approach's gains (used with `kinematic_law = "dwa"`; absent: defaults).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dwa: Option<DwaCfg>,
}

/// The DWA law's keys (`[controller.dwa]`); see [`wmr_core::dwa`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DwaCfg {
    /// Time between two choices, s. Default 0.05.
    pub period: f64,
    /// Dynamic window: the time over which reachable velocities are counted, s. Default 0.25.
    pub window: f64,
    /// Rollout horizon, s. Default 1.5.
    pub horizon: f64,
    /// Rollout step, s. Default 0.1.
    pub rollout_step: f64,
    /// Largest forward speed, m/s. Default 1.
    pub max_speed: f64,
    /// Largest turning rate, rad/s. Default 3.
    pub max_turn_rate: f64,
    /// Forward acceleration of the window without a torque limit, m/s^2. Default 2.
    pub accel: f64,
    /// Angular acceleration of the window without a torque limit, rad/s^2. Default 6.
    pub angular_accel: f64,
    /// Braking deceleration counted on by the admissibility test, m/s^2. Default 1.
    pub brake_decel: f64,
    /// Clearance `L - d_s` below which an arc counts as hitting, m. Default 0.05.
    pub margin: f64,
    /// Clearance at which the obstacle critic vanishes, m. Default 0.3.
    pub clear_ref: f64,
    /// Samples of `v` in the window. Default 9.
    pub n_v: usize,
    /// Samples of `omega` in the window. Default 15.
    pub n_w: usize,
    /// Weight of the goal distance, 1/m. Default 4.
    pub w_goal: f64,
    /// Weight of the heading difference, 1/rad. Default 0.2.
    pub w_heading: f64,
    /// Weight of the obstacle critic. Default 1.
    pub w_clear: f64,
    /// Weight of the speed critic. Default 0.1.
    pub w_speed: f64,
}

impl Default for DwaCfg {
    fn default() -> Self {
        let p = wmr_core::dwa::DwaParams::default();
        Self {
            period: p.period,
            window: p.window,
            horizon: p.horizon,
            rollout_step: p.rollout_step,
            max_speed: p.max_speed,
            max_turn_rate: p.max_turn_rate,
            accel: p.accel,
            angular_accel: p.angular_accel,
            brake_decel: p.brake_decel,
            margin: p.margin,
            clear_ref: p.clear_ref,
            n_v: p.n_v,
            n_w: p.n_w,
            w_goal: p.w_goal,
            w_heading: p.w_heading,
            w_clear: p.w_clear,
            w_speed: p.w_speed,
        }
    }
}

impl DwaCfg {
    /// The core's parameters.
    pub fn params(&self) -> wmr_core::dwa::DwaParams {
        wmr_core::dwa::DwaParams {
            period: self.period,
            window: self.window,
            horizon: self.horizon,
            rollout_step: self.rollout_step,
            max_speed: self.max_speed,
            max_turn_rate: self.max_turn_rate,
            accel: self.accel,
            angular_accel: self.angular_accel,
            brake_decel: self.brake_decel,
            margin: self.margin,
            clear_ref: self.clear_ref,
            n_v: self.n_v,
            n_w: self.n_w,
            w_goal: self.w_goal,
            w_heading: self.w_heading,
            w_clear: self.w_clear,
            w_speed: self.w_speed,
        }
    }
}

/// The detour planner's keys (`[controller.detour]`); see [`crate::navigator`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DetourCfg {
    /// On or off (a table that is present is on unless this says otherwise).
    pub enabled: bool,
    /// Grid cell size, m. Default 0.1.
    pub resolution: f64,
    /// Growth of the planning box around robot and goal, m. Default 3.
    pub window_margin: f64,
    /// Largest number of grid cells (the cell size grows to respect it). Default 40000.
    pub max_cells: usize,
    /// Clearance `L - d_s` a way must keep to count as clear, m. Default 0.4.
    pub clearance: f64,
    /// Clearance below which a grid cell is blocked, m. Default 0.05.
    pub hard_clearance: f64,
    /// Distance of the followed point ahead of the robot along the path, m. Default 0.6.
    pub lookahead: f64,
    /// Speed of the followed point along the path, m/s. Default 0.6.
    pub speed: f64,
    /// Replanning period while on a detour, s. Default 0.5.
    pub replan: f64,
    /// Period of the line-of-sight check, s. Default 0.1.
    pub check: f64,
    /// How long the way to the reference must stay clear before tracking resumes, s. Default 0.5.
    pub release: f64,
    /// How far ahead on the reference a goal is looked for, s. Default 30.
    pub horizon: f64,
}

impl Default for DetourCfg {
    fn default() -> Self {
        let p = crate::navigator::DetourParams::default();
        Self {
            enabled: true,
            resolution: p.resolution,
            window_margin: p.window_margin,
            max_cells: p.max_cells,
            clearance: p.clearance,
            hard_clearance: p.hard_clearance,
            lookahead: p.lookahead,
            speed: p.speed,
            replan: p.replan,
            check: p.check,
            release: p.release,
            horizon: p.horizon,
        }
    }
}

impl DetourCfg {
    /// The planner's parameters, if enabled.
    pub fn params(&self) -> Option<crate::navigator::DetourParams> {
        self.enabled.then_some(crate::navigator::DetourParams {
            resolution: self.resolution,
            window_margin: self.window_margin,
            max_cells: self.max_cells,
            clearance: self.clearance,
            hard_clearance: self.hard_clearance,
            lookahead: self.lookahead,
            speed: self.speed,
            replan: self.replan,
            check: self.check,
            release: self.release,
            horizon: self.horizon,
        })
    }
}

/// The safety layer's keys (`[controller.safety]`); see [`wmr_core::safety`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SafetyCfg {
    /// On or off (a table that is present is on unless this says otherwise).
    pub enabled: bool,
    /// Margin added to `d_s` in the clearance `h = L - d_s - margin`, m. Default 0.05.
    pub margin: f64,
    /// Class-K gain `alpha` of the barrier, 1/s. Default 2.
    pub alpha: f64,
    /// Largest deceleration the barrier counts on, m/s^2. Default 2.
    pub brake_decel: f64,
    /// Fraction (0..1] of the deceleration the torque limit allows that the barrier counts on. Default 0.5.
    pub brake_fraction: f64,
    /// Largest reference speed, m/s. Default 1.
    pub speed_limit: f64,
    /// Largest reference turning rate, rad/s. Default 3.
    pub turn_rate_limit: f64,
    /// Fraction [0, 1) of the wheel torque limit kept for turning while braking. Default 0.3.
    pub turn_reserve: f64,
    /// Obstacles nearer than this surface distance are looked at, m. Default 1.
    pub range: f64,
}

impl Default for SafetyCfg {
    fn default() -> Self {
        let p = wmr_core::safety::SafetyParams::default();
        Self {
            enabled: true,
            margin: p.margin,
            alpha: p.alpha,
            brake_decel: p.brake_decel,
            brake_fraction: p.brake_fraction,
            speed_limit: p.speed_limit,
            turn_rate_limit: p.turn_rate_limit,
            turn_reserve: p.turn_reserve,
            range: p.range,
        }
    }
}

impl SafetyCfg {
    /// The core's parameters, if enabled.
    pub fn params(&self) -> Option<wmr_core::safety::SafetyParams> {
        self.enabled.then_some(wmr_core::safety::SafetyParams {
            margin: self.margin,
            alpha: self.alpha,
            brake_decel: self.brake_decel,
            brake_fraction: self.brake_fraction,
            speed_limit: self.speed_limit,
            turn_rate_limit: self.turn_rate_limit,
            turn_reserve: self.turn_reserve,
            range: self.range,
        })
    }
}

impl Default for ControllerCfg {
    fn default() -> Self {
        Self {
            law: LawKind::Eso,
            kinematic_law: KinematicLawKind::Potential,
            kinematic: KinematicCfg::default(),
            kanayama: KanayamaCfg::default(),
            eso: EsoLawCfg::default(),
            pd: PdCfg::default(),
            ladrc: LadrcCfg::default(),
            computed_torque: ComputedTorqueCfg::default(),
            safety: None,
            detour: None,
            dwa: None,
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

/// Kinematic-law gains (SPEC S6).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct KinematicCfg {
    /// Position gain `k1`, 1/s. Paper: sqrt(2)/4.
    pub k1: f64,
    /// Heading gain `k2`, 1/s. Paper: 2.
    pub k2: f64,
    /// Reference-velocity feed-forward weight `sigma`, 0..1. Paper: 0.
    pub sigma: f64,
    /// Gain `g_V` on the avoidance potential's gradient, m^2 (also used by the Kanayama law).
    /// Paper: 1.
    pub potential_gain: f64,
    /// `"reverse"` (the literal eq. 12, paper) or `"forward"`.
    pub heading: HeadingCfg,
    /// Circulation gain `gamma` (dimensionless): tangential avoidance speed around an obstacle
    /// as a multiple of the normal (repulsive) one, side chosen on entering the detection
    /// region and held. Paper: 0 (none).
    pub circulation_gain: f64,
    /// Speed `eps` of the regularised heading law, m/s: the heading reference blends to the
    /// reference heading when `|u_d|` falls below about `eps`. Paper: 0 (SPEC S6's hold rule).
    pub heading_epsilon: f64,
    /// Lead limit `kappa`, dimensionless: when the robot is ahead of its moving reference, its
    /// pull-back speed along the reference's direction is limited (smoothly) to `kappa` times
    /// the reference's speed, so it slows down instead of turning back. Absent: no limit (paper).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lead_speed_fraction: Option<f64>,
    /// Cap on the circulation's tangential speed, m/s (smooth, `v_c tanh(q / v_c)`). Absent: no cap.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub circulation_speed: Option<f64>,
    /// Ramp of the circulation, a value `V_r` of the potential (dimensionless): the tangential
    /// term is scaled by `V / (V + V_r)` so it starts smoothly at the detection boundary. Absent: none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub circulation_ramp: Option<f64>,
    /// Limit on the heading-rate feed-forward `|theta_a'|` of the regularised heading law, rad/s.
    /// Absent: none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub heading_rate_limit: Option<f64>,
    /// Bound on the avoidance term's speed `k g_V |grad V|`, m/s, applied as `c tanh(q / c)`
    /// (also by the Kanayama law, with `k = Kx`). Absent: the safeguard every law carries
    /// (untouched up to 5 m/s, never above 10 m/s; paper mode never reaches it).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub repulsion_limit: Option<f64>,
}

impl Default for KinematicCfg {
    fn default() -> Self {
        let k = wmr_core::KinematicParams::default();
        Self {
            k1: k.k1,
            k2: k.k2,
            sigma: k.sigma,
            potential_gain: k.potential_gain,
            heading: HeadingCfg::Reverse,
            circulation_gain: k.circulation_gain,
            heading_epsilon: k.heading_epsilon,
            lead_speed_fraction: k.lead_speed_fraction,
            circulation_speed: k.circulation_speed,
            circulation_ramp: k.circulation_ramp,
            heading_rate_limit: k.heading_rate_limit,
            repulsion_limit: None,
        }
    }
}

/// Kanayama et al. (1990) kinematic law gains.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct KanayamaCfg {
    /// Longitudinal gain `Kx`, 1/s. Default: 1.
    pub kx: f64,
    /// Lateral gain `Ky`, 1/m^2. Default: 25.
    pub ky: f64,
    /// Heading gain `Ktheta`, 1/m. Default: 10.
    pub ktheta: f64,
}

impl Default for KanayamaCfg {
    fn default() -> Self {
        let k = wmr_core::KanayamaParams::default();
        Self { kx: k.kx, ky: k.ky, ktheta: k.ktheta }
    }
}

/// Linear ADRC gains (Gao's bandwidth parameterisation): the two knobs.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LadrcCfg {
    /// Controller bandwidth `w_c`, rad/s (proportional gain on `nu_r - x1_hat`). Default: 10.
    pub controller_bandwidth: f64,
    /// Observer bandwidth `w_o`, rad/s (`beta01 = 2 w_o`, `beta02 = w_o^2`, linear ESO; the
    /// `[observer]` table is not used by this law). Default: 40.
    pub observer_bandwidth: f64,
}

impl Default for LadrcCfg {
    fn default() -> Self {
        let p = wmr_core::controller::LadrcParams::default();
        Self { controller_bandwidth: p.controller_bandwidth, observer_bandwidth: p.observer_bandwidth }
    }
}

/// Computed-torque gains (Fierro and Lewis).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ComputedTorqueCfg {
    /// Velocity-error gain `K4`, 1/s. Default: 10.
    pub k4: f64,
}

impl Default for ComputedTorqueCfg {
    fn default() -> Self {
        Self { k4: wmr_core::controller::ComputedTorqueParams::default().k4 }
    }
}

/// Heading convention of the kinematic law.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum HeadingCfg {
    /// Heading reference along `+E`: drives backwards (paper).
    Reverse,
    /// Heading reference along the desired velocity: drives nose first.
    Forward,
}

/// ESO-based law gains (SPEC S8).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EsoLawCfg {
    /// Gain `k3`, 1/s. Paper: 5.
    pub k3: f64,
    /// `fal` exponent. Paper: 0.5.
    pub alpha: f64,
    /// `fal` linear band, m/s or rad/s. Paper: 0.05.
    pub delta: f64,
    /// Feed the reference acceleration forward. Paper: false.
    pub accel_feedforward: bool,
}

impl Default for EsoLawCfg {
    fn default() -> Self {
        let p = wmr_core::controller::EsoLawParams::default();
        Self { k3: p.k3, alpha: p.alpha, delta: p.delta, accel_feedforward: p.accel_feedforward }
    }
}

/// PD baseline gains (SPEC S8).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PdCfg {
    /// Proportional gain `Kp`, 1/s. SPEC: 6.
    pub kp: f64,
    /// Derivative gain `Kd`, dimensionless. SPEC: 0.05.
    pub kd: f64,
    /// Derivative filter time constant `Tf`, s. SPEC: 0.01.
    pub filter_time_constant: f64,
}

impl Default for PdCfg {
    fn default() -> Self {
        let p = wmr_core::controller::PdParams::default();
        Self { kp: p.kp, kd: p.kd, filter_time_constant: p.tf }
    }
}

/// Extended state observer gains (SPEC S7).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ObserverCfg {
    /// `beta01`, 1/s. Paper: 50.
    pub beta01: f64,
    /// `beta02`. Paper: 135.
    pub beta02: f64,
    /// `fal` exponent. SPEC: 0.5.
    pub alpha: f64,
    /// `fal` linear band, m/s or rad/s. SPEC: 0.01.
    pub delta: f64,
}

impl Default for ObserverCfg {
    fn default() -> Self {
        let p = wmr_core::EsoParams::default();
        Self { beta01: p.beta01, beta02: p.beta02, alpha: p.alpha, delta: p.delta }
    }
}

/// Settings for `wmr compare`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CompareCfg {
    /// Laws to run, by preset name (`wmr laws` lists them), in table order.
    pub laws: Vec<String>,
}

impl Scenario {
    /// Number of control ticks `N = round(T / Ts)`; the run has `N + 1` ticks, `k = 0..=N`.
    pub fn ticks(&self) -> u64 {
        (self.simulation.duration / self.simulation.step).round() as u64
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
