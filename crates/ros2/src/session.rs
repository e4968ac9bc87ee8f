//! The two ends of the loop that the nodes drive from outside, built from a scenario with the
//! simulator's own pieces: [`ControlSession`] (the controller's side: reference, world,
//! controller) and [`RobotPlant`] (the plant's side: true plant, disturbance, sensors, RK4).
//!
//! [`ControlSession`] is a thin layer on `wmr_nav::Session` (issue 12), so the
//! node's controller is built and stepped exactly as the simulator's. Both ends call exactly the functions `Simulation::tick` calls, in
//! its order (SPEC S2), so a loop closed through them, in process or over DDS, ends where
//! `wmr run` ends, bit for bit (tested below and by `scripts/ros2-check.sh`).

use wmr_core::math::deg;
use wmr_core::{Command, Measurement, Plant, PlantState, Stage, Vec2};
use wmr_nav::reference::Reference;
use wmr_nav::session::{Session, StepStatus};
use wmr_nav::ObstacleMap;
use wmr_scenario::build::plant;
use wmr_scenario::Scenario;
use wmr_sim::disturbance::Disturbance;
use wmr_sim::sensors::{Sensors, WheelGeometry};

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
        let step = self.inner.step(t, m);
        if step.status == StepStatus::Ok {
            self.inner.diagnostics().command
        } else {
            Command { wheels: [0.0; 2], ..Command::default() }
        }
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

/// The plant's side of the loop: the true plant, the disturbance, the sensors, and the clock
/// `t_k = k Ts`, `k = 0..=N`.
#[derive(Clone, Debug)]
pub struct RobotPlant {
    plant: Plant,
    disturbance: Disturbance,
    sensors: Sensors,
    arc: f64,
    state: PlantState,
    k: u64,
    n: u64,
    dt: f64,
}

impl RobotPlant {
    /// The plant of a (loaded, validated) scenario at `t = 0`, in its initial state.
    pub fn new(scenario: &Scenario) -> Self {
        let s = scenario.clone().resolve();
        let i = &s.robot.initial;
        let (r, n) = (&s.robot, &s.nominal);
        let geom = WheelGeometry {
            half_track: r.half_track,
            wheel_radius: r.wheel_radius,
            nominal_half_track: n.half_track.unwrap_or(r.half_track),
            nominal_wheel_radius: n.wheel_radius.unwrap_or(r.wheel_radius),
        };
        RobotPlant {
            plant: plant(&s),
            disturbance: Disturbance::from_cfg(&s.disturbance, s.simulation.seed),
            sensors: Sensors::new(&s.sensors, s.simulation.seed, s.simulation.step, geom),
            arc: 0.0,
            state: PlantState { x: i.x, y: i.y, theta: deg(i.heading_deg), v: i.v, omega: i.omega },
            k: 0,
            n: s.ticks(),
            dt: s.simulation.step,
        }
    }

    /// The true state at the current tick.
    pub fn state(&self) -> &PlantState {
        &self.state
    }

    /// The current tick `k`.
    pub fn tick(&self) -> u64 {
        self.k
    }

    /// The last tick `N`.
    pub fn last_tick(&self) -> u64 {
        self.n
    }

    /// The current time `t_k = k Ts`, s.
    pub fn time(&self) -> f64 {
        self.k as f64 * self.dt
    }

    /// The control period `Ts`, s.
    pub fn period(&self) -> f64 {
        self.dt
    }

    /// What the sensors report at the current tick (call once per tick, before
    /// [`step`](Self::step): noise streams and delays advance with each call).
    pub fn measure(&mut self) -> Measurement {
        self.sensors.measure(&self.state, self.arc)
    }

    /// Hold the wheel torques `(tau_r, tau_l)` (N m) over `[t_k, t_k+1)` and integrate to
    /// `t_k+1` (one RK4 step, the disturbance at the stage times: SPEC S2 step 7). Returns
    /// false, and does nothing, at the last tick `N` (the simulator does not integrate past
    /// it).
    pub fn step(&mut self, wheels: Vec2) -> bool {
        if self.k >= self.n {
            return false;
        }
        let (k, dt) = (self.k, self.dt);
        let t = k as f64 * dt;
        let s = self.state;
        let sc = libm::sincos(s.theta);
        let tau_bar = self.plant.robot.wheels_to_generalized(wheels);
        let k1 = self.plant.derivative_sincos(&s, sc, tau_bar, self.disturbance.eval(t));
        let d = &self.disturbance;
        let step = self.plant.rk4_zoh(&s, sc, &k1, tau_bar, dt, |stage| match stage {
            Stage::Mid => d.eval(t + 0.5 * dt),
            Stage::End => d.eval((k + 1) as f64 * dt),
        });
        self.state = step.state;
        if self.sensors.has_encoders() {
            let v = step.stage_v;
            self.arc += dt / 6.0 * (v[0] + 2.0 * v[1] + 2.0 * v[2] + v[3]);
        }
        self.k += 1;
        true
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
