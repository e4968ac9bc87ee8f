//! The paper's closed loop (SPEC S2), tick by tick in the order of `wmr_sim::Simulation::tick`,
//! with the same functions: `Line::sample`, `Controller::step_sincos`, the plant's
//! `wheels_to_generalized`, `derivative_sincos` and `rk4_zoh`, and the disturbance terms of
//! `wmr_core::paper` (the ones wmr-sim evaluates through `wmr_core::Forcing`).
//!
//! No target-specific code here: the firmware passes a [`Probe`] that reads its instruction
//! counter, and wmr-sim's test `firmware_loop` compiles this very file on the host and checks
//! the state of every tick against `Simulation` bit for bit.

use wmr_core::reference::Line;
use wmr_core::{paper, Controller, ControllerParams, Measurement, Obstacle, Plant, PlantState, Stage};

/// What the control step of a tick is about to see (read by the firmware's `pieces` feature).
#[allow(dead_code)]
pub struct TickInput<'a> {
    /// The controller before the step.
    pub controller: &'a Controller,
    /// The measurement.
    pub measurement: &'a Measurement,
    /// The obstacles.
    pub world: &'a [Obstacle],
    /// `t_k`, s.
    pub t: f64,
}

/// Where a tick's pieces begin and end (the firmware counts instructions between them).
pub trait Probe {
    /// A tick begins: the state at `t_k` is measured, the control step comes next.
    fn tick_start(&mut self, input: TickInput<'_>);
    /// The control step is done (reference, sin/cos of the heading, observer, laws,
    /// potential, torques); the plant comes next.
    fn control_done(&mut self);
    /// The plant is done (generalized input, disturbance, the RK4 step to `t_k+1`); only
    /// called for ticks that integrate (all but the last).
    fn plant_done(&mut self);
}

/// A probe that does nothing (wmr-sim's host test `firmware_loop` runs the loop with it).
#[allow(dead_code)]
pub struct NoProbe;

impl Probe for NoProbe {
    fn tick_start(&mut self, _: TickInput<'_>) {}
    fn control_done(&mut self) {}
    fn plant_done(&mut self) {}
}

/// The sensors of the paper scenario are exact: the controller sees the true state (S3).
#[inline]
fn measure(s: &PlantState) -> Measurement {
    Measurement { x: s.x, y: s.y, theta: s.theta, v: s.v, omega: s.omega }
}

/// Run the paper loop for the ticks `k = 0..=paper::STEPS` (60 001) under the controller
/// `params`, the plant `plant`, the reference `reference` and the obstacles `world`, and return the state at the last
/// tick (`t = 60 s`), which is `trajectory.csv`'s last row. `each_tick` sees the state at
/// every tick, before its control step.
pub fn run<P: Probe>(
    probe: &mut P,
    params: &ControllerParams,
    plant: &Plant,
    reference: &Line,
    world: &[Obstacle],
    mut each_tick: impl FnMut(u64, &PlantState),
) -> PlantState {
    let dt = paper::STEP;
    let n = paper::STEPS;
    let mut s = paper::initial_state();
    let mut controller = Controller::new(*params, &measure(&s));
    // tau_d(t_k): the previous RK4 step's last stage, as in wmr-sim (the first one at t = 0)
    let mut d_now = paper::disturbance(0.0);
    for k in 0..=n {
        each_tick(k, &s);
        let t = k as f64 * dt;
        // 1. measure
        let m = measure(&s);
        probe.tick_start(TickInput { controller: &controller, measurement: &m, world, t });
        // 3. reference; 2, 4, 5 in the controller's step, with sin/cos of the heading that the
        // first RK4 stage reuses
        let r = reference.sample(t);
        let sc = libm::sincos(s.theta);
        let cmd = controller.step_sincos(&m, sc, &r, world, t, dt);
        probe.control_done();
        // 7. integrate to t_k+1 under the held wheel torques (not after the last tick)
        if k < n {
            let tau_bar = plant.robot.wheels_to_generalized(cmd.wheels);
            let k1 = plant.derivative_sincos(&s, sc, tau_bar, d_now);
            s = plant
                .rk4_zoh(&s, sc, &k1, tau_bar, dt, |stage| match stage {
                    Stage::Mid => paper::disturbance(t + 0.5 * dt),
                    Stage::End => {
                        d_now = paper::disturbance((k + 1) as f64 * dt);
                        d_now
                    }
                })
                .state;
            probe.plant_done();
        }
    }
    s
}
