//! The sampled-data loop (SPEC S2): a continuous plant integrated by RK4 under a controller
//! that runs every `Ts` with a zero-order hold.
//!
//! At each tick `t_k = k Ts`, `k = 0..=N`, in this order:
//!
//! 1. measure the true state at `t_k` (S3);
//! 2. update the ESO from `t_k-1` to `t_k` with the input applied during `[t_k-1, t_k)`;
//! 3. evaluate the reference at `t_k`;
//! 4. run the kinematic law;
//! 5. run the dynamic law, map to wheel torques, saturate, record the applied input;
//! 6. log the row for `t_k`;
//! 7. integrate the plant to `t_k+1` with one RK4 step under the held torques, the
//!    disturbance evaluated at the stage times (not after the last tick).
//!
//! Steps 2, 4 and 5 are [`wmr_core::Controller::step`]. The clock is `k * Ts`, never a running
//! sum, so no rounding accumulates in `t`.
//!
//! With a lidar (`[sensors.lidar]`), a tick at which a scan is due casts it between steps 1 and
//! 2, from the true state at `t_k` ([`crate::lidar`]), and hands it to the control session
//! (`Session::scan`), which folds it into its local map in that same tick's step with that
//! step's measured pose; [`Simulation::run`] also gives it to the sink ([`Sink::scan`], with the
//! robot's true pose at `t_k`) and, when the controller sees through it, what the controller
//! then believed ([`Sink::belief`]: its local map after that tick's step, its planned path;
//! read-only, changing no number of the run). Without a lidar nothing of this runs.
//!
//! # A velocity-driven robot (`robot.drive = "velocity"`)
//!
//! The robot takes a body velocity command at the command rate, period `h = M Ts`
//! (`M = command_every`, [`Scenario::command_every`]), and closes its own wheel-speed loop every
//! `Ts` ([`crate::wheel_loop`]). At each tick `t_k = k Ts`, in this order:
//!
//! 1. measure the true state at `t_k` (S3; the sensors sample every tick, as under torque drive);
//! 2. if `k` is a multiple of `M` (a command instant `t_j = j h`): the control session runs on
//!    this measurement (the velocity observer from `t_j-1` to `t_j` with the command sent over
//!    `[t_j-1, t_j)`, the reference at `t_j`, the kinematic law, the safety layer and the
//!    planners, the correction) and its velocity command replaces the held one; otherwise the
//!    command of the last instant is held;
//! 3. the wheel loop turns the held command and the true wheel speeds at `t_k` into the wheel
//!    torques, limited by `robot.torque_limit`, held over `[t_k, t_k+1)`;
//! 4. log the row for `t_k`: the state and the reference at `t_k` (sampled every tick; a goal
//!    planner's reference extrapolated from its last instant), `v_r`, `omega_r` the command held,
//!    `tau_r`, `tau_l` the wheel loop's torques, the `eso_*` columns the velocity observer's
//!    estimates `(nu_hat, d_hat)` of the last instant, and `f_v`, `f_omega` the true lumped term
//!    of its model, `nu' - (nu_cmd - nu) / T_v`;
//! 5. integrate the plant to `t_k+1` under those torques (RK4, as in S2's step 7).

use std::time::Instant;

use wmr_core::footprint::Footprint;
use wmr_core::math::wrap_angle;
use wmr_core::reference::RefSample;
use wmr_core::{Command, Drive, Measurement, PlantState, Vec2};
use wmr_nav::Session;
use wmr_scenario::scenario::ReferenceCfg;
use wmr_scenario::{build, Scenario};

use crate::lidar::Lidar;
use crate::metrics::{Metrics, Status, Summary, TickFacts};
use crate::plant::SimPlant;
use crate::sink::{Belief, Row, Sink};
use crate::world::World;

/// Table I's averaging window for the final errors (S9), s.
pub const FINAL_WINDOW: f64 = 5.0;

/// Bounds beyond which a state is taken as diverged: |x|, |y| (m), |v| (m/s), |omega| (rad/s).
pub const STATE_BOUNDS: [(&str, f64); 3] = [("position", 1e6), ("forward speed", 1e3), ("turning rate", 1e4)];

/// A failure of a run that is not the scenario's fault: a sink could not be written.
#[derive(Debug, thiserror::Error)]
#[error("writing the trajectory failed: {0}")]
pub struct SinkError(#[from] pub std::io::Error);

/// One simulation: the scenario's plant (with its sensors, disturbance and clock), the true
/// world, the control session (controller, reference, the obstacles it is told about), and the
/// loop that joins them.
#[derive(Clone, Debug)]
pub struct Simulation {
    /// The resolved scenario this simulation was built from.
    pub scenario: Scenario,
    plant: SimPlant,
    world: World,
    session: Session,
    /// The footprint radius of a point robot (a collision is `L < footprint`), m; 0 with a polygon.
    footprint: f64,
    /// The footprint, as the controller and the true world both use it.
    body: Footprint,
    /// A goal reference's goal (m) and tolerance (m): the run ends when it is reached.
    goal: Option<(Vec2, f64)>,
    n: u64,
    dt: f64,
    log_every: u64,
    /// The simulated lidar, with `[sensors.lidar]`.
    lidar: Option<Lidar>,
    /// The robot's true pose `[x, y, theta]` when the current tick took a scan.
    scanned: Option<[f64; 3]>,
    /// Scans the session refused (`Session::scan`'s error): none for a validated scenario.
    refused: u64,
    /// The buffer of a goal run's final window (made here, so that a run allocates nothing).
    recent: Vec<[f64; 3]>,
    /// Under velocity drive: the model's time constants `T_v` (s) and the ticks per command.
    velocity: Option<(Vec2, u64)>,
    /// Under velocity drive: the last command, held between command instants, and its time, s.
    held: (Command, f64),
}

impl Simulation {
    /// Build a simulation at `t = 0` from a (validated) scenario.
    pub fn new(scenario: &Scenario) -> Self {
        let scenario = scenario.clone().resolve();
        let world = World::new(build::obstacles(&scenario), world_reach(&scenario));
        // the ray index only for a lidar
        let world = if scenario.sensors.lidar.is_some() { world.with_rays() } else { world };
        let lidar = scenario.sensors.lidar.map(|p| Lidar::new(&p, scenario.simulation.seed, &world));
        Self {
            plant: SimPlant::new(&scenario),
            world,
            session: build::session(&scenario),
            footprint: if scenario.robot.footprint.is_some() { 0.0 } else { scenario.robot.footprint_radius },
            body: build::footprint(&scenario),
            goal: match scenario.reference {
                ReferenceCfg::Goal { goal, tolerance, .. } => Some((goal, tolerance)),
                _ => None,
            },
            n: scenario.ticks(),
            dt: scenario.simulation.step,
            log_every: scenario.simulation.log_every.max(1),
            lidar,
            scanned: None,
            refused: 0,
            recent: match scenario.reference {
                ReferenceCfg::Goal { .. } => Vec::with_capacity(
                    Metrics::new(scenario.simulation.step, scenario.ticks(), FINAL_WINDOW, false).early_end_len(),
                ),
                _ => Vec::new(),
            },
            velocity: match build::controller_params(&scenario).drive {
                Drive::Velocity(v) => Some((v.time_constants(), scenario.command_every())),
                Drive::Torque => None,
            },
            held: (Command::default(), 0.0),
            scenario,
        }
    }

    /// The simulated lidar (`[sensors.lidar]`), with its last scan.
    pub fn lidar(&self) -> Option<&Lidar> {
        self.lidar.as_ref()
    }

    /// The number of scans the control session refused (`wmr_nav::scan::ScanError`); zero for a
    /// scenario `wmr check` accepts.
    pub fn refused_scans(&self) -> u64 {
        self.refused
    }

    /// True if the last [`tick`](Self::tick) took a lidar scan (then [`lidar`](Self::lidar)
    /// holds it).
    pub fn scanned(&self) -> bool {
        self.scanned.is_some()
    }

    /// The detour planner, if the controller has one (`[controller.detour]`).
    pub fn navigator(&self) -> Option<&wmr_nav::Navigator> {
        self.session.navigator()
    }

    /// The control session the simulation calls for the command at every tick.
    pub fn session(&self) -> &Session {
        &self.session
    }

    /// The plant's true state at the current tick.
    pub fn state(&self) -> &PlantState {
        self.plant.state()
    }

    /// The true world (what the controller knows of it: [`session`](Self::session)`().world()`).
    pub fn world(&self) -> &World {
        &self.world
    }

    /// The current time, s.
    pub fn time(&self) -> f64 {
        self.plant.time()
    }

    /// The number of integration steps `N` of the whole run.
    pub fn steps(&self) -> u64 {
        self.n
    }

    /// True once the last tick has run.
    pub fn finished(&self) -> bool {
        self.plant.tick_index() > self.n
    }

    /// Run one tick (SPEC S2 steps 1-7). Returns the row of `t_k` and what the metrics need.
    #[inline]
    pub fn tick(&mut self) -> (Row, TickFacts) {
        let k = self.plant.tick_index();
        let t = self.plant.time();
        let s = *self.plant.state();
        // 1. measure
        let m: Measurement = self.plant.measure();
        // sin and cos of the heading serve the controller and the first RK4 stage alike when
        // the heading is measured exactly
        let sc = libm::sincos(s.theta);
        let sc_m = if m.theta == s.theta { sc } else { libm::sincos(m.theta) };
        // a lidar scan due now: cast from the true state at t_k, folded in by this tick's step
        self.scanned = None;
        if let Some(lidar) = &mut self.lidar {
            let pose = [s.x, s.y, s.theta];
            if lidar.scan_if_due(&self.world, pose, t) {
                if self.session.scan(&lidar.view()).is_err() {
                    self.refused += 1;
                }
                self.scanned = Some(pose);
            }
        }
        // 2-5: the session detects the obstacles within the sensors' range (from the true
        // position), samples the reference and runs the controller
        let (cmd, r, wheels) = match self.velocity {
            None => {
                let cmd = self.session.step_sincos(t, &m, sc_m, [s.x, s.y]);
                (cmd, self.session.last_reference(), cmd.wheels)
            }
            // velocity drive (module docs): a command at the command instants, held between
            // them, and the robot's wheel loop every tick
            Some((_, every)) => {
                let r = if k % every == 0 {
                    self.held = (self.session.step_sincos(t, &m, sc_m, [s.x, s.y]), t);
                    self.session.last_reference()
                } else {
                    self.reference_between(t)
                };
                let nu = self.held.0.velocity.unwrap_or([0.0; 2]);
                (self.held.0, r, self.plant.wheel_torques(nu))
            }
        };
        // the plant turns the wheel torques into generalized forces with its true geometry
        let tau_bar = self.plant.model().robot.wheels_to_generalized(wheels);
        let k1 = self.plant.derivative(sc, tau_bar);
        // true surface distances (collisions are judged against the true world), from P0 or
        // from the footprint polygon at the true pose
        let contact = match &self.body {
            Footprint::Point => self.world.contact([s.x, s.y], t, self.footprint),
            fp => self.world.contact_body(&fp.place([s.x, s.y], sc), t),
        };
        let distance = contact.distance;
        let mut facts = TickFacts { integrates: k < self.n, ..Default::default() };
        facts.collided = contact.collided;
        facts.violated = contact.violated;
        facts.in_detection = contact.in_detection;
        let mut row = Row {
            t,
            x: s.x,
            y: s.y,
            theta: s.theta,
            v: s.v,
            omega: s.omega,
            x_ref: r.pos[0],
            y_ref: r.pos[1],
            theta_ref: r.heading,
            e_x: s.x - r.pos[0],
            e_y: s.y - r.pos[1],
            e_theta: wrap_angle(s.theta - r.heading),
            v_r: cmd.velocity.map_or(cmd.kin.v_r, |nu| nu[0]),
            omega_r: cmd.velocity.map_or(cmd.kin.omega_r, |nu| nu[1]),
            tau_r: wheels[0],
            tau_l: wheels[1],
            eso_v: cmd.eso.x1[0],
            eso_omega: cmd.eso.x1[1],
            eso_f_v: cmd.eso.x2[0],
            eso_f_omega: cmd.eso.x2[1],
            clearance: distance - self.footprint,
            f_v: k1.v - cmd.u[0],
            f_omega: k1.omega - cmd.u[1],
            distance,
            e_heading: cmd.kin.e_th,
            potential: cmd.potential.value,
        };
        if let (Some((tv, _)), Some(nu)) = (self.velocity, cmd.velocity) {
            // the velocity observer's lumped term, nu' - (nu_cmd - nu) / T_v
            row.f_v = k1.v - (nu[0] - s.v) / tv[0];
            row.f_omega = k1.omega - (nu[1] - s.omega) / tv[1];
        }
        // 7. integrate to t_k+1 under the held input
        if facts.integrates {
            self.plant.integrate(sc, &k1, tau_bar);
        }
        self.plant.advance_clock();
        (row, facts)
    }

    /// The reference logged at `t` between two command instants of a velocity-driven robot: the
    /// scenario's, sampled at `t`; a goal planner's (which moves only when the controller runs),
    /// extrapolated from the last instant with its velocity and acceleration.
    fn reference_between(&self, t: f64) -> RefSample {
        if self.session.goal().is_none() {
            return self.session.reference().sample(t);
        }
        let r = self.session.last_reference();
        let dt = t - self.held.1;
        let at = |i: usize| r.pos[i] + dt * (r.vel[i] + 0.5 * dt * r.acc[i]);
        RefSample { pos: [at(0), at(1)], vel: [r.vel[0] + dt * r.acc[0], r.vel[1] + dt * r.acc[1]], ..r }
    }

    /// The path the controller's planner follows now (world frame, m): the goal planner's, or
    /// the detour planner's while it guides; empty without a planner.
    pub fn planned_path(&self) -> &[[f64; 2]] {
        self.session.planned_path()
    }

    /// Why the current state is unphysical, if it is ([`fault`]).
    pub fn fault(&self) -> Option<String> {
        fault(self.plant.state())
    }

    /// Run every remaining tick, streaming logged rows into `sink`; returns the summary.
    /// A state that becomes non-finite or leaves [`STATE_BOUNDS`] stops the run with status
    /// `diverged`; the rows logged so far are flushed in either case.
    ///
    /// The sink is a `dyn Sink` so that a program running several kinds of sink has one copy of
    /// this loop, with [`tick`](Self::tick) inlined into it; one copy per sink type left `tick` out
    /// of line in all of them (about 13 % more CPU time per tick in `wmr`, docs/firmware.md).
    pub fn run(&mut self, sink: &mut dyn Sink) -> Result<Summary, SinkError> {
        let start = Instant::now();
        let mut metrics = Metrics::new(self.dt, self.n, FINAL_WINDOW, self.session.params().uses_observer());
        if self.world.obstacles().iter().any(|o| o.velocity != [0.0; 2]) {
            metrics = metrics.with_contacts();
        }
        if self.goal.is_some() {
            // the window's buffer was made with the simulation: the run allocates nothing
            metrics = metrics.with_early_end(std::mem::take(&mut self.recent));
        }
        let mut diverged = None;
        let mut reached = false;
        while !self.finished() {
            let k = self.plant.tick_index();
            let (row, facts) = self.tick();
            if let (Some(pose), Some(lidar)) = (self.scanned, &self.lidar) {
                sink.scan(&lidar.view(), pose)?;
                if let Some(map) = self.session.local_map() {
                    sink.belief(&Belief { time: row.t, map, path: self.planned_path() })?;
                }
            }
            metrics.add(k, &row, facts);
            // a goal run ends at the tick the true position is within the tolerance (logged)
            reached = self.goal.is_some_and(|(g, tol)| (row.x - g[0]).hypot(row.y - g[1]) <= tol);
            if k % self.log_every == 0 || k == self.n || reached {
                sink.row(&row)?;
            }
            if reached {
                metrics.reached_goal(row.t);
                break;
            }
            if let Some(reason) = self.fault() {
                diverged = Some((self.time(), reason));
                break;
            }
        }
        sink.finish()?;
        let steps = self.plant.tick_index().min(self.n);
        let mut summary = metrics.summary(steps, self.scenario.simulation.duration, start.elapsed().as_secs_f64());
        if let Some((t, reason)) = diverged {
            summary.status = Status::Diverged;
            summary.stopped_at = Some(t);
            summary.reason = Some(reason);
        } else if reached {
            summary.status = Status::ReachedGoal;
            summary.stopped_at = summary.time_to_goal;
        }
        Ok(summary)
    }
}

/// How far from P0 the true world's index must look: the footprint radius of a point robot; for
/// a polygon, the farthest detection radius plus the polygon's reach from P0 (so that every
/// obstacle within `d_d` of its edge is seen).
pub fn world_reach(s: &Scenario) -> f64 {
    let reach = build::footprint(s).outer_radius();
    if reach > 0.0 {
        build::obstacles(s).iter().map(|o| o.avoidance.d_d).fold(s.avoidance.detection_distance, f64::max) + reach
    } else {
        s.robot.footprint_radius
    }
}

/// Why a state is unphysical, if it is: non-finite, or beyond [`STATE_BOUNDS`] (the one
/// divergence test of the simulator and the playground).
pub fn fault(s: &PlantState) -> Option<String> {
    if !s.is_finite() {
        return Some(format!(
            "the state became non-finite (x={}, y={}, theta={}, v={}, omega={})",
            s.x, s.y, s.theta, s.v, s.omega
        ));
    }
    let vals = [s.x.abs().max(s.y.abs()), s.v.abs(), s.omega.abs()];
    for ((what, bound), val) in STATE_BOUNDS.iter().zip(vals) {
        if val > *bound {
            return Some(format!("the {what} reached {val:.3e}, beyond the physical bound {bound:.0e}"));
        }
    }
    None
}
