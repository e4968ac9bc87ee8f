//! The two ends of the loop that the nodes drive from outside, built from a scenario with the
//! simulator's own pieces: [`ControlSession`] (the controller's side: reference, world,
//! controller, local map and goal planner) and [`RobotPlant`] (the plant's side: true plant,
//! disturbance, sensors, RK4, the wheel-speed loop of a velocity-driven robot, the lidar).
//!
//! [`ControlSession`] is a thin layer on `wmr_nav::Session` (issue 12), so the
//! node's controller is built and stepped exactly as the simulator's. Both ends call exactly the functions `Simulation::tick` calls, in
//! its order (SPEC S2), so a loop closed through them, in process or over DDS, ends where
//! `wmr run` ends, bit for bit (tested below and by `scripts/ros2-check.sh`).

use wmr_core::{Command, Drive, Measurement, PlantState, Vec2};
use wmr_nav::goal::Goal;
use wmr_nav::local_map::LocalMap;
use wmr_nav::reference::Reference;
use wmr_nav::scan::{Scan, ScanError};
use wmr_nav::session::{GoalError, Session, StepStatus};
use wmr_nav::ObstacleMap;
use wmr_scenario::scenario::{LidarParams, ReferenceCfg};
use wmr_scenario::Scenario;
use wmr_sim::lidar::Lidar;
use wmr_sim::plant::SimPlant;
use wmr_sim::world::World;

/// The controller's side of the loop: the control session of `wmr_nav::session` (reference,
/// world, controller with its safety layer and detour planner), with the node's two extra
/// needs: a command for every state and a way to say that zero was applied instead.
#[derive(Clone, Debug)]
pub struct ControlSession {
    inner: Session,
}

impl ControlSession {
    /// A session for a (loaded, validated) scenario.
    pub fn new(scenario: &Scenario) -> Self {
        ControlSession { inner: wmr_scenario::build::session(scenario) }
    }

    /// The control period `Ts`, s.
    pub fn period(&self) -> f64 {
        self.inner.period()
    }

    /// The reference trajectory.
    pub fn reference(&self) -> &Reference {
        self.inner.reference()
    }

    /// The obstacle world (all obstacles, and which of them the controller knows).
    pub fn world(&self) -> &ObstacleMap {
        self.inner.world()
    }

    /// True once a measurement has started the controller.
    pub fn started(&self) -> bool {
        self.inner.started()
    }

    /// One control tick at time `t` (s) with the measurement of `t` (SPEC S2 steps 2-5), through
    /// [`Session::step`]: the first call starts the controller from its measurement, as the
    /// simulator does; obstacles within the sensors' range are detected from the *measured*
    /// position. A step the session refuses (a non-finite value, a time that does not increase
    /// or skips more than 1.5 periods) gives zero torques, and the observer assumes them.
    /// `_dt` is the time since the previous tick; the session's own period is used.
    pub fn step(&mut self, t: f64, m: &Measurement, _dt: f64) -> Command {
        self.step_output(t, m).0
    }

    /// [`step`](Self::step), with what the robot is sent: the wheel torques `[right, left]` (N m)
    /// under torque drive, the body velocity `[v m/s, omega rad/s]` under velocity drive (the
    /// session's velocity output, docs/velocity.md); zero when the step is refused.
    pub fn step_output(&mut self, t: f64, m: &Measurement) -> (Command, Vec2) {
        let step = self.inner.step(t, m);
        if step.status == StepStatus::Ok {
            (self.inner.diagnostics().command, step.velocity.unwrap_or(step.wheels))
        } else {
            (Command { wheels: [0.0; 2], ..Command::default() }, [0.0; 2])
        }
    }

    /// True if the scenario's robot takes a body velocity (`robot.drive = "velocity"`): then
    /// [`period`](Self::period) is the command period `1 / robot.command_rate`.
    pub fn velocity_driven(&self) -> bool {
        self.inner.params().drive != Drive::Torque
    }

    /// Hand the session a scan (REP 117, [`Scan`]): it is folded into the local map at the next
    /// step with that step's measured pose, as the simulator does ([`Session::scan`]). A refused
    /// scan changes nothing; a session that knows its obstacles accepts and ignores scans.
    pub fn scan(&mut self, scan: &Scan<'_>) -> Result<(), ScanError> {
        self.inner.scan(scan)
    }

    /// The local map built from scans (`sensors.perception = "lidar"`), if the controller sees
    /// through a lidar.
    pub fn local_map(&self) -> Option<&LocalMap> {
        self.inner.local_map()
    }

    /// The goal the controller drives to, if its reference is a goal (`[reference] kind =
    /// "goal"`).
    pub fn goal(&self) -> Option<Goal> {
        self.inner.goal().map(|g| *g.goal())
    }

    /// Go to `(x, y)` (m), arriving with `heading` (rad; `None`: any), with the scenario's
    /// tolerance and speed limit ([`Session::set_goal`]: replanned at the next step). Refused,
    /// changing nothing, when the reference is not a goal or a number is not finite.
    pub fn set_goal(&mut self, position: Vec2, heading: Option<f64>) -> Result<(), GoalError> {
        let Some(old) = self.goal() else { return Err(GoalError::NotAGoalSession) };
        self.inner.set_goal(Goal { position, heading, ..old })
    }

    /// The path the controller's planner follows now (the goal planner's, else the detour
    /// planner's; empty without one), m.
    pub fn plan(&self) -> &[Vec2] {
        self.inner.planned_path()
    }

    /// The measurement of the last accepted step (m, rad, m/s, rad/s).
    pub fn last_measurement(&self) -> Measurement {
        self.inner.diagnostics().measurement
    }

    /// Record that zero torques were applied instead of the last command (the safety layer
    /// overrode it): the observer is fed zero input next tick.
    pub fn applied_zero(&mut self) {
        self.inner.applied_zero();
    }

    /// Forget the controller's state: the next [`step`](Self::step) starts it afresh from its
    /// measurement (observer at the measurement, no held input, detected obstacles forgotten).
    pub fn reset(&mut self) {
        self.inner.reset();
    }
}

/// The plant's side of the loop: the simulator's plant ([`SimPlant`]: the true plant, the
/// disturbance, the sensors, the wheel-speed loop of a velocity-driven robot), the scenario's
/// lidar with the true world it scans, and the clock `t_k = k Ts`, `k = 0..=N`.
#[derive(Clone, Debug)]
pub struct RobotPlant {
    plant: SimPlant,
    /// The simulated lidar (`[sensors.lidar]`) and the true world.
    lidar: Option<(Lidar, World)>,
    /// A goal reference's goal (m) and tolerance (m).
    goal: Option<(Vec2, f64)>,
    n: u64,
}

impl RobotPlant {
    /// The plant of a (loaded, validated) scenario at `t = 0`, in its initial state.
    pub fn new(scenario: &Scenario) -> Self {
        let s = scenario.clone().resolve();
        let lidar = s.sensors.lidar.map(|p| {
            let world = World::new(wmr_scenario::build::obstacles(&s), wmr_sim::sim::world_reach(&s)).with_rays();
            (Lidar::new(&p, s.simulation.seed, &world), world)
        });
        let goal = match s.reference {
            ReferenceCfg::Goal { goal, tolerance, .. } => Some((goal, tolerance)),
            _ => None,
        };
        RobotPlant { plant: SimPlant::new(&s), lidar, goal, n: s.ticks() }
    }

    /// The true state at the current tick.
    pub fn state(&self) -> &PlantState {
        self.plant.state()
    }

    /// The current tick `k`.
    pub fn tick(&self) -> u64 {
        self.plant.tick_index()
    }

    /// The last tick `N`.
    pub fn last_tick(&self) -> u64 {
        self.n
    }

    /// The current time `t_k = k Ts`, s.
    pub fn time(&self) -> f64 {
        self.plant.time()
    }

    /// The control period `Ts`, s.
    pub fn period(&self) -> f64 {
        self.plant.period()
    }

    /// What the sensors report at the current tick (the sensors sample once per tick: a second
    /// call in the same tick gives the same measurement).
    pub fn measure(&mut self) -> Measurement {
        self.plant.measure()
    }

    /// The scenario's lidar parameters (`[sensors.lidar]`), if it has one.
    pub fn lidar(&self) -> Option<&LidarParams> {
        self.lidar.as_ref().map(|(l, _)| l.params())
    }

    /// The lidar's scan of the current tick, if one is due (exactly as `wmr run` casts it: from
    /// the true pose at `t_k`, against the true world, with the scenario's noise and dropouts;
    /// `docs/perception.md`). Call it once per tick: each call that finds a scan due casts it.
    pub fn scan(&mut self) -> Option<Scan<'_>> {
        let (lidar, world) = self.lidar.as_mut()?;
        let s = *self.plant.state();
        lidar.scan_if_due(world, [s.x, s.y, s.theta], self.plant.time()).then(|| lidar.view())
    }

    /// True if the scenario's reference is a goal and the true position is within its tolerance
    /// (where `wmr run` ends a goal run).
    pub fn reached_goal(&self) -> bool {
        let s = self.plant.state();
        self.goal.is_some_and(|(g, tol)| (s.x - g[0]).hypot(s.y - g[1]) <= tol)
    }

    /// Hold the wheel torques `(tau_r, tau_l)` (N m) over `[t_k, t_k+1)` and integrate to
    /// `t_k+1` (one RK4 step, the disturbance at the stage times: SPEC S2 step 7). Returns
    /// false, and does nothing, at the last tick `N` (the simulator does not integrate past
    /// it).
    pub fn step(&mut self, wheels: Vec2) -> bool {
        if self.tick() >= self.n {
            return false;
        }
        self.plant.step(wheels);
        true
    }

    /// A velocity-driven robot's tick: its wheel-speed loop turns the body velocity command
    /// `[v m/s, omega rad/s]` held over `[t_k, t_k+1)` into wheel torques, which are applied as
    /// by [`step`](Self::step). Returns the torques (N m), `None` (doing nothing) at the last
    /// tick.
    pub fn step_velocity(&mut self, command: Vec2) -> Option<Vec2> {
        if self.tick() >= self.n {
            return None;
        }
        Some(self.plant.step_velocity(command))
    }
}

/// Scenarios for the tests of other modules.
#[cfg(test)]
pub(crate) mod tests_support {
    /// sweeps/jackal.toml (a lidar, nothing known but scans, a goal 8 m ahead) among a few
    /// posts, `duration` s.
    pub(crate) fn jackal(duration: f64) -> String {
        let posts = "obstacles = [\n  { kind = \"circle\", center = [0.3, 2.0], radius = 0.15 },\n  \
                     { kind = \"circle\", center = [-0.5, 3.5], radius = 0.2 },\n  \
                     { kind = \"rectangle\", center = [0.6, 5.0], size = [0.6, 0.3] },\n]\n";
        let text = include_str!("../../../sweeps/jackal.toml").replacen("obstacles = []", posts, 1);
        text.replacen("duration = 100.0", &format!("duration = {duration:?}"), 1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use wmr_scenario::load;
    use wmr_sim::{NullSink, Simulation};

    /// Close the loop in process through the two ends (with `quaternion`, the heading through
    /// the quaternion of the odometry message, as over DDS); the final state of `Simulation`,
    /// and the number of ticks whose heading came back one ulp off and whose wheel torques that
    /// changed.
    fn both(name: &str, law: Option<&str>, set: &[&str], quaternion: bool) -> (PlantState, PlantState, usize, usize) {
        let text = wmr_scenario::shipped::find(name).unwrap().text;
        let set: Vec<String> = set.iter().map(|s| s.to_string()).collect();
        let mut s = load::from_str(text, name, &set).unwrap().scenario;
        if let Some(l) = law {
            wmr_scenario::laws::apply_law(&mut s, l).unwrap();
        }
        let mut sim = Simulation::new(&s);
        sim.run(&mut NullSink).unwrap();
        let mut session = ControlSession::new(&s);
        let mut robot = RobotPlant::new(&s);
        let (mut inexact, mut changed) = (0, 0);
        loop {
            let mut m = robot.measure();
            let theta = if quaternion { crate::msg::yaw(&crate::msg::planar_quaternion(m.theta)) } else { m.theta };
            if theta != m.theta {
                inexact += 1;
                let exact = session.clone().step(robot.time(), &m, session.period());
                m.theta = theta;
                let sent = session.clone().step(robot.time(), &m, session.period());
                changed += usize::from(exact.wheels != sent.wheels);
            }
            m.theta = theta;
            let cmd = session.step(robot.time(), &m, session.period());
            if !robot.step(cmd.wheels) {
                break;
            }
        }
        (*robot.state(), *sim.state(), inexact, changed)
    }

    #[test]
    fn paper_loop_ends_at_the_simulators_state_bit_for_bit() {
        let (a, b, _, _) = both("paper", None, &[], false);
        assert_eq!(a, b);
        // through the quaternion: 5 of the 60 001 headings come back one ulp off (see
        // msg::planar_quaternion) and change that tick's torques in the last bits; the closed
        // loop contracts the difference away, and the run still ends at the same state
        let (q, _, inexact, changed) = both("paper", None, &[], true);
        assert_eq!(q, b);
        assert_eq!((inexact, changed), (5, 5));
        // 60 s along the line at 0.2 m/s from x = 1.2, 0.4 m behind (Table I's lag)
        assert!((a.x - (1.2 + 12.0 * std::f64::consts::FRAC_1_SQRT_2 - 0.4)).abs() < 0.01, "{a:?}");
    }

    #[test]
    fn noisy_worlds_and_other_laws_end_there_too() {
        let sensors = ["sensors.noise_std_xy=0.01", "sensors.encoder_counts_per_rev=1024", "sensors.delay_ticks=2"];
        for (name, law, set) in [
            ("paper", None, &sensors[..]),
            ("complex", None, &["sensors.detection_range=1.0"][..]),
            ("corridor", Some("enhanced"), &[][..]),
            ("paper-pd", None, &[][..]),
        ] {
            let (a, b, _, _) = both(name, law, set, false);
            assert_eq!(a, b, "{name}");
        }
    }

    /// Close the loop in process as the nodes do over DDS, with scans and velocity commands:
    /// each tick the robot measures and casts its scan if due; the scan goes to the session at
    /// its tick's time, which steps at every tick (torque drive) or every `command_every` ticks
    /// (velocity drive, the command held between); a goal run ends where `wmr run` ends it.
    /// Returns the final state, the scans handed over and the commands sent.
    fn close(s: &Scenario) -> (PlantState, u64, u64) {
        let mut session = ControlSession::new(s);
        let mut robot = RobotPlant::new(s);
        let every = if session.velocity_driven() { s.command_every() } else { 1 };
        let (mut held, mut scans, mut commands) = ([0.0; 2], 0, 0);
        loop {
            let m = robot.measure();
            let t = robot.time();
            if let Some(scan) = robot.scan() {
                session.scan(&scan).unwrap();
                scans += 1;
            }
            if robot.tick() % every == 0 {
                held = session.step_output(t, &m).1;
                commands += 1;
            }
            if robot.reached_goal() {
                break;
            }
            let more = if session.velocity_driven() { robot.step_velocity(held).is_some() } else { robot.step(held) };
            if !more {
                break;
            }
        }
        (*robot.state(), scans, commands)
    }

    struct Last(Option<wmr_sim::Row>);

    impl wmr_sim::Sink for Last {
        fn row(&mut self, row: &wmr_sim::Row) -> std::io::Result<()> {
            self.0 = Some(*row);
            Ok(())
        }
    }

    /// `wmr run`'s last logged state (the state of the tick a goal run ends at: the simulator
    /// has integrated past it, the log has not) and its summary.
    fn simulated(s: &Scenario) -> (PlantState, wmr_sim::Summary) {
        let mut last = Last(None);
        let summary = Simulation::new(s).run(&mut last).unwrap();
        let r = last.0.unwrap();
        (PlantState { x: r.x, y: r.y, theta: r.theta, v: r.v, omega: r.omega }, summary)
    }

    #[test]
    fn a_lidar_loop_ends_at_the_simulators_state_bit_for_bit() {
        let text = super::tests_support::jackal(20.0);
        let mut s = load::from_str(&text, "jackal among posts", &[]).unwrap().scenario;
        wmr_scenario::laws::apply_law(&mut s, "enhanced").unwrap();
        let (want, summary) = simulated(&s);
        assert_eq!(summary.status, wmr_sim::Status::ReachedGoal, "{summary:?}");
        let (got, scans, _) = close(&s);
        assert_eq!(got, want);
        // 20 Hz from t = 0, to the tick the goal was reached
        let t = summary.stopped_at.unwrap();
        assert_eq!(scans, (t * 20.0 + 1e-9).floor() as u64 + 1);
    }

    #[test]
    fn a_velocity_loop_ends_at_the_simulators_state_bit_for_bit() {
        let text = wmr_scenario::shipped::find("paper").unwrap().text;
        let set = ["robot.drive=\"velocity\"".to_string(), "simulation.duration=5".to_string()];
        let s = load::from_str(text, "paper", &set).unwrap().scenario;
        let (want, _) = simulated(&s);
        let (got, scans, commands) = close(&s);
        assert_eq!(got, want);
        assert_eq!((scans, commands), (0, 101)); // 20 Hz over 5 s, from t = 0
                                                 // the torque-driven paper loop through the same function, for comparison
        let p = load::from_shipped("paper").unwrap();
        assert_eq!(close(&p).0, simulated(&p).0);
    }

    #[test]
    fn reset_restarts_from_the_measurement_and_zero_feeds_the_observer() {
        let s = load::from_shipped("paper").unwrap();
        let mut session = ControlSession::new(&s);
        let mut robot = RobotPlant::new(&s);
        let m = robot.measure();
        let first = session.step(0.0, &m, 1e-3);
        let again = session.step(0.0, &m, 1e-3);
        assert_ne!(first.eso, again.eso); // the observer moved on
        session.reset();
        assert!(!session.started());
        assert_eq!(session.step(0.0, &m, 1e-3).wheels, first.wheels);
        session.applied_zero();
        let mut fresh = ControlSession::new(&s);
        fresh.step(0.0, &m, 1e-3);
        let with_zero = session.step(1e-3, &m, 1e-3);
        let with_held = fresh.step(1e-3, &m, 1e-3);
        assert_ne!(with_zero.eso, with_held.eso);
    }
}
