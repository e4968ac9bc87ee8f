//! The control session: the controller as a component that someone else's loop calls once per
//! control period (measurements in, wheel torques out), with the reference and the obstacle
//! world it knows.
//!
//! Layering (`docs/architecture.md`): `wmr-core` has the laws, the observer and the plant model
//! (`no_std`, no heap); this module puts a controller, its reference and the obstacles it knows
//! together into one [`Session`] (`wmr-scenario` builds one from a scenario file); the simulator
//! (`wmr-sim`) owns the plant, the clock and the integrator and calls the session for the
//! command at every tick; the bindings (the C ABI in `wmr-ffi`, the Python package, the wasm
//! playground, the ROS 2 node) are thin layers over the session and the plant. No rule lives in
//! two places.
//!
//! # Tick order
//!
//! At each control instant `t_k` the caller
//!
//! 1. measures the robot (`x, y, theta, v, omega` of P0);
//! 2. calls [`Session::step`] with `t_k` and the measurement, which
//!    - checks the inputs (see [`StepStatus`]); a rejected input gives zero torque;
//!    - marks as known the obstacles within the detection range of the measured position;
//!    - advances the observer from the previous accepted step to `t_k`, assuming the torque the
//!      previous step returned was applied over the whole period (zero after a rejection);
//!    - samples the reference at `t_k`, runs the kinematic and dynamic laws, saturates;
//! 3. applies the returned wheel torques (N m, right then left) until `t_k+1 = t_k + Ts`.
//!
//! Under velocity drive (`wmr_core::Drive::Velocity`) the period `Ts` is the command period, the
//! observer advanced in step 2 is the velocity observer (fed the velocity command of the previous
//! step), and step 3 sends the returned body velocity ([`Step::velocity`], m/s and rad/s) to the
//! robot, which holds it until the next command.
//!
//! The controller is a discrete-time one designed for its period `Ts` (the scenario's
//! `simulation.step`): it always integrates its observer over `Ts`, whatever the spacing of the
//! times it is given; the times are checked (increasing, no more than 1.5 `Ts` apart) and used
//! to sample the reference and the moving obstacles.
//!
//! `step` makes no heap allocation (tested in `wmr-sim`'s `tests/session.rs`).

use alloc::vec::Vec;

use wmr_core::reference::RefSample;
use wmr_core::{Command, Controller, ControllerParams, Measurement, Obstacle, Vec2};

use crate::detour::Navigator;
use crate::goal::{Goal, GoalPlanner};
use crate::local_map::LocalMap;
use crate::obstacles::ObstacleMap;
use crate::planner::Clearance;
use crate::reference::Reference;
use crate::scan::{Scan, ScanError};

/// Largest accepted spacing of two consecutive step times, in control periods `Ts`.
pub const MAX_GAP_PERIODS: f64 = 1.5;

/// What a [`Session::step`] did with its inputs. Every status but [`StepStatus::Ok`] comes
/// with zero wheel torques, the controller's safe output.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum StepStatus {
    /// No step has been made since the session was built or reset.
    #[default]
    NotStarted,
    /// The controller ran; the torques are its command.
    Ok,
    /// The time is NaN or infinite. Nothing changes.
    NonFiniteTime,
    /// A measurement is NaN or infinite. Nothing changes but the assumed applied torque (zero).
    NonFiniteMeasurement,
    /// The time is not later than the previous accepted step's. Nothing changes but the
    /// assumed applied torque (zero).
    TimeNotIncreasing,
    /// The time is more than [`MAX_GAP_PERIODS`] periods after the previous accepted step's:
    /// the step is refused and the session's clock is set to this time, so that the next step,
    /// one period later, runs normally (the observer does not integrate across the gap).
    TimeSkipped,
    /// The controller's command came out NaN or infinite (its state has diverged): `reset` it.
    NonFiniteCommand,
}

impl StepStatus {
    /// The status's name, as the bindings print it (`ok`, `time_not_increasing`, ...).
    pub fn name(self) -> &'static str {
        match self {
            StepStatus::NotStarted => "not_started",
            StepStatus::Ok => "ok",
            StepStatus::NonFiniteTime => "non_finite_time",
            StepStatus::NonFiniteMeasurement => "non_finite_measurement",
            StepStatus::TimeNotIncreasing => "time_not_increasing",
            StepStatus::TimeSkipped => "time_skipped",
            StepStatus::NonFiniteCommand => "non_finite_command",
        }
    }

    /// A sentence saying why the step gave zero torque (empty for `Ok` and `NotStarted`).
    pub fn message(self) -> &'static str {
        match self {
            StepStatus::NotStarted | StepStatus::Ok => "",
            StepStatus::NonFiniteTime => "the time is not finite",
            StepStatus::NonFiniteMeasurement => "a measurement is not finite",
            StepStatus::TimeNotIncreasing => "the time is not later than the previous step's",
            StepStatus::TimeSkipped => "the time skips more than 1.5 control periods after the previous step's",
            StepStatus::NonFiniteCommand => "the controller's command is not finite (its state diverged); reset it",
        }
    }
}

/// Why [`Session::set_goal`] refused a goal.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GoalError {
    /// The session follows a clock's reference (not `[reference] kind = "goal"`).
    NotAGoalSession,
    /// The position or heading is NaN or infinite, or the tolerance or speed limit is not a
    /// positive number.
    NonFinite,
}

impl GoalError {
    /// The error's name, as the bindings print it.
    pub fn name(self) -> &'static str {
        match self {
            GoalError::NotAGoalSession => "not_a_goal_session",
            GoalError::NonFinite => "non_finite_goal",
        }
    }

    /// A sentence saying why.
    pub fn message(self) -> &'static str {
        match self {
            GoalError::NotAGoalSession => {
                "this controller follows a clock's reference: goals need a scenario with [reference] kind = \"goal\""
            }
            GoalError::NonFinite => {
                "the goal's position or heading is not finite, or its tolerance or speed limit is not positive"
            }
        }
    }
}

/// The answer of one [`Session::step`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Step {
    /// Wheel torques to apply until the next step, N m: `[right, left]` (zero under velocity
    /// drive).
    pub wheels: Vec2,
    /// Under velocity drive (`wmr_core::Drive::Velocity`), the body velocity to command until the
    /// next step, `[v m/s, omega rad/s]` (zero when the status is not `Ok`); `None` under
    /// torque drive.
    pub velocity: Option<Vec2>,
    /// What the step did.
    pub status: StepStatus,
}

/// What the controller computed at its last accepted step, and how the last step went.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Diagnostics {
    /// Status of the last step (accepted or not).
    pub status: StepStatus,
    /// Accepted steps since the session was built or reset.
    pub steps: u64,
    /// Time of the last accepted step, s.
    pub t: f64,
    /// The measurement of the last accepted step (m, rad, m/s, rad/s).
    pub measurement: Measurement,
    /// The reference at the last accepted step (m, m/s, m/s^2, rad).
    pub reference: RefSample,
    /// The controller's full output at the last accepted step: wheel torques (N m), the
    /// generalized force and input, the kinematic law's output (`v_r` m/s, `omega_r` rad/s),
    /// the observer's estimates (`x1` = `[v, omega]` estimate, `x2` = lumped disturbance
    /// estimate, m/s^2 and rad/s^2), the potential and whether the torque saturated.
    pub command: Command,
    /// Smallest surface distance from the measured position to an obstacle the session was
    /// given (known yet or not), minus the footprint radius, m (`inf` without obstacles).
    pub clearance: f64,
    /// The number of obstacles the controller knows (all of them without a detection range).
    pub known_obstacles: usize,
}

/// One controller with its reference and world, stepped by the caller's loop (see the
/// [module docs](self) for the tick order).
#[derive(Clone, Debug)]
pub struct Session {
    params: ControllerParams,
    controller: Controller,
    reference: Reference,
    world: ObstacleMap,
    /// The map as built, for [`reset`](Self::reset) (detection marks forgotten).
    world0: ObstacleMap,
    footprint: f64,
    dt: f64,
    started: bool,
    steps: u64,
    t_prev: f64,
    status: StepStatus,
    last_m: Measurement,
    last_r: RefSample,
    last_cmd: Command,
    /// The detour planner (`[controller.detour]`), part of the controller: it sees the
    /// measurement and the known world.
    navigator: Option<Navigator>,
    /// The planner as built, for [`reset`](Self::reset).
    navigator0: Option<Navigator>,
    /// The local map from scans (`sensors.perception = "lidar"`): then the controller sees it
    /// instead of [`world`](Self::world), which is empty.
    local: Option<LocalMap>,
    /// The map as built, for [`reset`](Self::reset).
    local0: Option<LocalMap>,
    /// The latest scan handed in, folded into the local map at the next step.
    pending: PendingScan,
    /// Going to a goal: the planner whose path is the reference (then no detour planner).
    goal: Option<GoalPlanner>,
    /// The goal planner as built, for [`reset`](Self::reset).
    goal0: Option<GoalPlanner>,
}

/// A scan's geometry and ranges, copied into a buffer made when the session was built.
#[derive(Clone, Debug, Default)]
struct PendingScan {
    fresh: bool,
    time: f64,
    angle_min: f64,
    angle_increment: f64,
    range_min: f64,
    range_max: f64,
    mount: [f64; 3],
    ranges: Vec<f32>,
}

impl PendingScan {
    fn view(&self) -> Scan<'_> {
        Scan {
            time: self.time,
            angle_min: self.angle_min,
            angle_increment: self.angle_increment,
            range_min: self.range_min,
            range_max: self.range_max,
            mount: self.mount,
            ranges: &self.ranges,
        }
    }
}

impl Session {
    /// The same session with a detour planner ([`crate::detour`]); the map is grown to the
    /// planner's range ([`ObstacleMap::with_safety_range`]).
    pub fn with_navigator(mut self, navigator: Navigator) -> Self {
        self.world = self.world.with_safety_range(navigator.range());
        self.world0 = self.world.clone();
        self.navigator0 = Some(navigator.clone());
        self.navigator = Some(navigator);
        self
    }

    /// The same session seeing the world through scans only: the controller's potential, safety
    /// layer and planner run on `map` ([`Session::scan`] feeds it), never on the obstacle list.
    pub fn with_local_map(mut self, map: LocalMap) -> Self {
        self.pending.ranges = Vec::with_capacity(map.params().max_beams);
        self.local0 = Some(map.clone());
        self.local = Some(map);
        self
    }

    /// The same session going to a goal: `planner`'s path, time-parametrized, is the reference.
    pub fn with_goal(mut self, planner: GoalPlanner) -> Self {
        self.goal0 = Some(planner.clone());
        self.goal = Some(planner);
        self
    }

    /// The goal planner, if the session goes to a goal.
    pub fn goal(&self) -> Option<&GoalPlanner> {
        self.goal.as_ref()
    }

    /// Go to `goal` from the next step on ([`GoalPlanner::set_goal`]: replanned at once), with
    /// the scenario's tolerance and speed limit unless `goal` says otherwise. Refused, changing
    /// nothing, when the session does not go to goals (its reference is a clock's) or when the
    /// goal's numbers are not finite (a heading may be `None`: any). [`reset`](Self::reset) goes
    /// back to the scenario's goal. No allocation.
    pub fn set_goal(&mut self, goal: Goal) -> Result<(), GoalError> {
        let Some(planner) = self.goal.as_mut() else { return Err(GoalError::NotAGoalSession) };
        let finite = goal.position.iter().chain(goal.heading.as_ref()).all(|v| v.is_finite());
        let positive = |v: f64| v > 0.0 && v.is_finite();
        if !(finite && positive(goal.tolerance) && positive(goal.speed_limit)) {
            return Err(GoalError::NonFinite);
        }
        planner.set_goal(goal);
        Ok(())
    }

    /// The local map from scans, if the controller sees through a lidar.
    pub fn local_map(&self) -> Option<&LocalMap> {
        self.local.as_ref()
    }

    /// Hand the session a scan (REP 117 conventions, [`Scan`]); it is folded into the local map
    /// at the next [`step`](Self::step), with that step's measured pose. A scan the check refuses
    /// changes nothing. A session that knows the obstacles (no local map) accepts and ignores
    /// scans. No allocation: the ranges are copied into a buffer made when the session was built.
    pub fn scan(&mut self, scan: &Scan<'_>) -> Result<(), ScanError> {
        let Some(map) = &self.local else { return Ok(()) };
        let now = if self.started { self.t_prev + MAX_GAP_PERIODS * self.dt } else { f64::INFINITY };
        scan.check(map.params().max_beams, now)?;
        self.keep(scan);
        Ok(())
    }

    /// One [`step`](Self::step) with the scan taken for it, as a binding hands both at once
    /// (`wmr_controller_step_scan`, `Controller.step(..., scan=...)`): the scan is checked
    /// against this step's time `t` (a scan later than `t` is from the future) and the beams the
    /// controller takes; a refused scan is an error and changes nothing, not even the step,
    /// which is not made. An accepted scan is folded into the local map by this step, with its
    /// measured pose; if the step itself is rejected ([`StepStatus`]), the scan is dropped with
    /// it (it has no pose to be placed with). A session that knows the obstacles checks the scan
    /// the same way (any number of beams) and ignores it. This is exactly [`scan`](Self::scan)
    /// then [`step`](Self::step) for a valid scan, which is what the simulator does. No
    /// allocation.
    pub fn step_with_scan(&mut self, t: f64, m: &Measurement, scan: &Scan<'_>) -> Result<Step, ScanError> {
        let capacity = self.local.as_ref().map_or(usize::MAX, |map| map.params().max_beams);
        scan.check(capacity, t)?;
        if self.local.is_some() {
            self.keep(scan);
        }
        let step = self.step(t, m);
        if step.status != StepStatus::Ok {
            self.pending.fresh = false;
        }
        Ok(step)
    }

    /// Copy a checked scan into the pending buffer, to be folded in at the next step.
    fn keep(&mut self, scan: &Scan<'_>) {
        let p = &mut self.pending;
        p.ranges.clear();
        p.ranges.extend_from_slice(scan.ranges);
        (p.time, p.angle_min, p.angle_increment) = (scan.time, scan.angle_min, scan.angle_increment);
        (p.range_min, p.range_max, p.mount) = (scan.range_min, scan.range_max, scan.mount);
        p.fresh = true;
    }

    /// The detour planner, if the session has one.
    pub fn navigator(&self) -> Option<&Navigator> {
        self.navigator.as_ref()
    }

    /// The path the controller's planner follows now (world frame, m): the goal planner's, or
    /// the detour planner's while it guides; empty without a planner.
    pub fn planned_path(&self) -> &[Vec2] {
        match (&self.goal, &self.navigator) {
            (Some(g), _) => g.path(),
            (None, Some(n)) => n.path(),
            (None, None) => &[],
        }
    }

    /// A session built from parameters, without a scenario file: the controller's parameters,
    /// the reference, the obstacles it is told about (see [`ObstacleMap::new`]), the footprint
    /// radius (m) and the control period `Ts` (s).
    pub fn from_params(
        params: ControllerParams,
        reference: Reference,
        world: ObstacleMap,
        footprint: f64,
        dt: f64,
    ) -> Self {
        let m0 = Measurement::default();
        Self {
            params,
            controller: Controller::new(params, &m0),
            reference,
            world0: world.clone(),
            world,
            footprint,
            dt,
            started: false,
            steps: 0,
            t_prev: 0.0,
            status: StepStatus::NotStarted,
            last_m: m0,
            last_r: RefSample::default(),
            last_cmd: Command::default(),
            navigator: None,
            navigator0: None,
            local: None,
            local0: None,
            pending: PendingScan::default(),
            goal: None,
            goal0: None,
        }
    }

    /// A session with the obstacles given as the core's obstacles (no detection range).
    pub fn with_obstacles(
        params: ControllerParams,
        reference: Reference,
        obstacles: Vec<Obstacle>,
        footprint: f64,
        dt: f64,
    ) -> Self {
        Self::from_params(params, reference, ObstacleMap::new(obstacles, None, footprint), footprint, dt)
    }

    /// The controller's parameters.
    pub fn params(&self) -> &ControllerParams {
        &self.params
    }

    /// The controller (its parameters and state).
    pub fn controller(&self) -> &Controller {
        &self.controller
    }

    /// The obstacles the controller was told about, and which of them it knows so far.
    pub fn world(&self) -> &ObstacleMap {
        &self.world
    }

    /// The reference.
    pub fn reference(&self) -> &Reference {
        &self.reference
    }

    /// The control period `Ts`, s.
    pub fn period(&self) -> f64 {
        self.dt
    }

    /// The robot's footprint radius, m.
    pub fn footprint(&self) -> f64 {
        self.footprint
    }

    /// Back to the state just after construction: the observer and the laws' memories are
    /// restarted by the next step's measurement, detected obstacles are forgotten, the clock
    /// accepts any time. (May allocate: it copies the world back.)
    pub fn reset(&mut self) {
        self.world = self.world0.clone();
        self.controller = Controller::new(self.params, &Measurement::default());
        self.started = false;
        self.steps = 0;
        self.t_prev = 0.0;
        self.status = StepStatus::NotStarted;
        self.last_m = Measurement::default();
        self.last_r = RefSample::default();
        self.last_cmd = Command::default();
        self.navigator = self.navigator0.clone();
        self.local = self.local0.clone();
        self.goal = self.goal0.clone();
        self.pending.fresh = false;
    }

    /// One control step at time `t` (s) with measurement `m`: the wheel torques to apply until
    /// the next step, and why they are zero when they are (see [`StepStatus`]). No allocation.
    #[inline]
    pub fn step(&mut self, t: f64, m: &Measurement) -> Step {
        let status = if !t.is_finite() {
            StepStatus::NonFiniteTime
        } else if ![m.x, m.y, m.theta, m.v, m.omega].iter().all(|v| v.is_finite()) {
            StepStatus::NonFiniteMeasurement
        } else if self.started && t <= self.t_prev {
            StepStatus::TimeNotIncreasing
        } else if self.started && t - self.t_prev > MAX_GAP_PERIODS * self.dt {
            self.t_prev = t;
            StepStatus::TimeSkipped
        } else {
            let cmd = self.step_sincos(t, m, libm::sincos(m.theta), [m.x, m.y]);
            let out = cmd.velocity.unwrap_or(cmd.wheels);
            if out[0].is_finite() && out[1].is_finite() {
                self.status = StepStatus::Ok;
                return Step { wheels: cmd.wheels, velocity: cmd.velocity, status: StepStatus::Ok };
            }
            StepStatus::NonFiniteCommand
        };
        self.status = status;
        if status != StepStatus::NonFiniteTime {
            // the caller applies zero torque (or commands zero velocity) until the next step:
            // the observer assumes so
            self.controller.applied_zero();
        }
        let velocity = (self.params.drive != wmr_core::Drive::Torque).then_some([0.0; 2]);
        Step { wheels: [0.0; 2], velocity, status }
    }

    /// The step without input checks, as the simulator calls it: `sincos` is that of
    /// `m.theta`, and obstacles are detected from `sense_at` (the simulator's true position).
    #[inline(always)]
    pub fn step_sincos(&mut self, t: f64, m: &Measurement, sincos: (f64, f64), sense_at: Vec2) -> Command {
        self.world.sense(sense_at, t);
        if !self.started {
            // the observer starts at the first measurement
            self.controller = Controller::new(self.params, m);
            self.started = true;
        }
        let mut planners =
            Planners { navigator: &mut self.navigator, goal: &mut self.goal, reference: &self.reference };
        let (cmd, r) = match &mut self.local {
            Some(map) => {
                if self.pending.fresh {
                    self.pending.fresh = false;
                    map.integrate(&self.pending.view(), [m.x, m.y, m.theta]);
                }
                control(&mut self.controller, &mut planners, &*map, m, sincos, t, self.dt)
            }
            None => control(&mut self.controller, &mut planners, &self.world, m, sincos, t, self.dt),
        };
        self.t_prev = t;
        self.steps += 1;
        self.last_m = *m;
        self.last_r = r;
        self.last_cmd = cmd;
        cmd
    }

    /// Tell the session that zero torques were applied (or a zero velocity commanded) instead of
    /// the last command (an outer safety layer, e.g. a watchdog, overrode it): the observer is
    /// fed zero input next step.
    pub fn applied_zero(&mut self) {
        self.controller.applied_zero();
    }

    /// True once a step has started the controller from its measurement.
    pub fn started(&self) -> bool {
        self.started
    }

    /// The reference sampled by the last accepted step.
    #[inline]
    pub fn last_reference(&self) -> RefSample {
        self.last_r
    }

    /// The status of the last step.
    pub fn status(&self) -> StepStatus {
        self.status
    }

    /// What the controller computed at its last accepted step (clearance computed here, from
    /// the measured position: the step itself does not compute it).
    pub fn diagnostics(&self) -> Diagnostics {
        let m = &self.last_m;
        let clearance = if self.started {
            self.world.contact([m.x, m.y], self.t_prev, self.footprint).distance - self.footprint
        } else {
            f64::INFINITY
        };
        Diagnostics {
            status: self.status,
            steps: self.steps,
            t: self.t_prev,
            measurement: *m,
            reference: self.last_r,
            command: self.last_cmd,
            clearance,
            known_obstacles: self.world.known_count(),
        }
    }
}

/// What plans the reference the controller tracks.
struct Planners<'a> {
    navigator: &'a mut Option<Navigator>,
    goal: &'a mut Option<GoalPlanner>,
    reference: &'a Reference,
}

/// The controller's step on what it sees (`world`): the reference is the goal planner's, or
/// the scenario's, for which the detour planner hands the controller a point of its path when
/// the way is blocked. Returns the command and the reference the step tracked.
#[inline(always)]
fn control<W: Clearance + ?Sized>(
    controller: &mut Controller,
    planners: &mut Planners<'_>,
    world: &W,
    m: &Measurement,
    sincos: (f64, f64),
    t: f64,
    dt: f64,
) -> (Command, RefSample) {
    if let Some(goal) = planners.goal.as_mut() {
        let r = goal.update(t, m, world);
        return (controller.step_sincos(m, sincos, &r, world, t, dt), r);
    }
    let r = planners.reference.sample(t);
    let mut r_ctrl = r;
    if let Some(nav) = planners.navigator.as_mut() {
        let g = nav.update(t, [m.x, m.y], planners.reference, world);
        controller.set_guided(g.map(|g| g.across));
        if let Some(g) = g {
            r_ctrl = g.sample;
        }
    }
    (controller.step_sincos(m, sincos, &r_ctrl, world, t, dt), r)
}
