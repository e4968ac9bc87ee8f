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

/// One obstacle: its geometry (tagged by `kind`) and optional per-obstacle settings.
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
}

impl ObstacleCfg {
    /// The settings common to every kind.
    pub fn common(&mut self) -> ObstacleCommon<'_> {
        match self {
            ObstacleCfg::Circle { name, safe_distance, detection_distance, .. } => {
                ObstacleCommon { name, safe_distance, detection_distance }
            }
        }
    }

    /// The name (resolved scenarios always have one).
    pub fn name(&self) -> &str {
        match self {
            ObstacleCfg::Circle { name, .. } => name.as_deref().unwrap_or("obstacle"),
        }
    }

    /// `(d_s, d_d)`, m, with `avoidance` supplying what the obstacle leaves out.
    pub fn radii(&self, avoidance: &AvoidanceCfg) -> (f64, f64) {
        match self {
            ObstacleCfg::Circle { safe_distance, detection_distance, .. } => (
                safe_distance.unwrap_or(avoidance.safe_distance),
                detection_distance.unwrap_or(avoidance.detection_distance),
            ),
        }
    }

    /// The core's geometry of this obstacle.
    pub fn shape(&self) -> wmr_core::Shape {
        match *self {
            ObstacleCfg::Circle { center, radius, .. } => wmr_core::Shape::Circle { center, radius },
        }
    }
}

/// Which dynamic law, and the gains of every law (only the chosen law's are used).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ControllerCfg {
    /// The dynamic law: `"eso"` (the paper's eq. 15) or `"pd"` (Table I's baseline).
    pub law: LawKind,
    /// Kinematic law (SPEC S6).
    pub kinematic: KinematicCfg,
    /// ESO-based dynamic law (SPEC S8).
    pub eso: EsoLawCfg,
    /// PD baseline (SPEC S8).
    pub pd: PdCfg,
}

impl Default for ControllerCfg {
    fn default() -> Self {
        Self { law: LawKind::Eso, kinematic: KinematicCfg::default(), eso: EsoLawCfg::default(), pd: PdCfg::default() }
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
    /// Gain on the avoidance potential's gradient, m^2. Paper: 1.
    pub potential_gain: f64,
    /// `"reverse"` (the literal eq. 12, paper) or `"forward"`.
    pub heading: HeadingCfg,
}

impl Default for KinematicCfg {
    fn default() -> Self {
        let k = wmr_core::KinematicParams::default();
        Self { k1: k.k1, k2: k.k2, sigma: k.sigma, potential_gain: k.potential_gain, heading: HeadingCfg::Reverse }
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
    /// Laws to run, by the names of `controller.law`.
    pub laws: Vec<LawKind>,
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
