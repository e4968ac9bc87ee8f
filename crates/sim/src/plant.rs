//! The scenario's robot as a simulated plant: the true dynamics, the disturbance, the sensors
//! and the clock, integrated by RK4 under a zero-order hold (SPEC S2 steps 1 and 7). The
//! simulator drives it with the control session's (`wmr_nav::Session`) command; the bindings
//! give it to anyone who wants to close the loop through the controller from outside.
//!
//! Tick order: [`measure`](SimPlant::measure) at `t_k` (exactly once per tick: the sensors'
//! noise streams and delay line advance with it), then [`step`](SimPlant::step) with the wheel
//! torques held over `[t_k, t_k+1)`, which integrates to `t_k+1 = (k + 1) Ts`.
//!
//! A velocity-driven robot (`robot.drive = "velocity"`) is stepped with
//! [`step_velocity`](SimPlant::step_velocity) instead: its wheel-speed loop
//! ([`crate::wheel_loop`]) turns the body velocity command held over the step into the wheel
//! torques, from the true state at `t_k`, and the same dynamics integrate them.

use wmr_core::math::deg;
use wmr_core::{Measurement, Plant, PlantState, Stage, Vec2};

use wmr_scenario::build::plant;
use wmr_scenario::Scenario;

use crate::disturbance::Disturbance;
use crate::sensors::{Sensors, WheelGeometry};
use crate::wheel_loop::WheelLoop;

/// A scenario's plant, sensors, disturbance and clock.
#[derive(Clone, Debug)]
pub struct SimPlant {
    plant: Plant,
    disturbance: Disturbance,
    /// `tau_d(t_k)` of the current tick when the previous RK4 step already evaluated it at its
    /// last stage (`t_k-1 + Ts`, computed as `k Ts`): the disturbance is evaluated once per time.
    d_next: Option<[f64; 2]>,
    sensors: Sensors,
    /// Arc length travelled by P0, m (integrated only when encoders need it).
    arc: f64,
    state: PlantState,
    /// The measurement of the current tick, once taken.
    measured: Option<Measurement>,
    initial: PlantState,
    sensors0: Sensors,
    /// The robot's wheel-speed loop (`[robot.wheel_loop]`; used under velocity drive).
    wheel_loop: WheelLoop,
    k: u64,
    dt: f64,
}

impl SimPlant {
    /// The plant of a (validated) scenario at `t = 0`, in its initial state.
    pub fn new(scenario: &Scenario) -> Self {
        let s = scenario.clone().resolve();
        let i = &s.robot.initial;
        let state = PlantState { x: i.x, y: i.y, theta: deg(i.heading_deg), v: i.v, omega: i.omega };
        let (r, n) = (&s.robot, &s.nominal);
        let geom = WheelGeometry {
            half_track: r.half_track,
            wheel_radius: r.wheel_radius,
            nominal_half_track: n.half_track.unwrap_or(r.half_track),
            nominal_wheel_radius: n.wheel_radius.unwrap_or(r.wheel_radius),
        };
        let sensors = Sensors::new(&s.sensors, s.simulation.seed, s.simulation.step, geom);
        let wheel_loop = WheelLoop::of(&s);
        Self {
            plant: plant(&s),
            disturbance: Disturbance::from_cfg(&s.disturbance, s.simulation.seed),
            d_next: None,
            sensors0: sensors.clone(),
            sensors,
            arc: 0.0,
            state,
            measured: None,
            initial: state,
            wheel_loop,
            k: 0,
            dt: s.simulation.step,
        }
    }

    /// Back to `t = 0` and the initial state (the noise streams restart too).
    pub fn reset(&mut self) {
        self.state = self.initial;
        self.sensors = self.sensors0.clone();
        self.d_next = None;
        self.measured = None;
        self.arc = 0.0;
        self.wheel_loop.reset();
        self.k = 0;
    }

    /// The true state at the current tick (m, rad, m/s, rad/s).
    pub fn state(&self) -> &PlantState {
        &self.state
    }

    /// The true model.
    pub fn model(&self) -> &Plant {
        &self.plant
    }

    /// The current time `k Ts`, s.
    pub fn time(&self) -> f64 {
        self.k as f64 * self.dt
    }

    /// The tick index `k`.
    pub fn tick_index(&self) -> u64 {
        self.k
    }

    /// The integration step `Ts`, s.
    pub fn period(&self) -> f64 {
        self.dt
    }

    /// What the sensors report at the current tick (noise, encoders, delay as configured).
    /// The sensors sample once per tick: a second call in the same tick returns the same
    /// measurement; a tick that is never measured is skipped by the sensors (their noise
    /// streams and delay line advance only when measured).
    #[inline]
    pub fn measure(&mut self) -> Measurement {
        if let Some(m) = self.measured {
            return m;
        }
        let m = self.sensors.measure(&self.state, self.arc);
        self.measured = Some(m);
        m
    }

    /// The state derivative at the current tick under the generalized force `tau_bar`, with
    /// `sincos` of the true heading (the disturbance at `t_k` is evaluated once).
    #[inline]
    pub(crate) fn derivative(&mut self, sincos: (f64, f64), tau_bar: Vec2) -> PlantState {
        let t = self.time();
        let d0 = self.d_next.take().unwrap_or_else(|| self.disturbance.eval(t));
        self.plant.derivative_sincos(&self.state, sincos, tau_bar, d0)
    }

    /// Integrate from `t_k` to `t_k+1` under `tau_bar` held, `k1` from [`derivative`](Self::derivative).
    #[inline]
    pub(crate) fn integrate(&mut self, sincos: (f64, f64), k1: &PlantState, tau_bar: Vec2) {
        let (k, h) = (self.k, self.dt);
        let t = k as f64 * h;
        let (disturbance, d_next) = (&self.disturbance, &mut self.d_next);
        let step = self.plant.rk4_zoh(&self.state, sincos, k1, tau_bar, h, |stage| match stage {
            Stage::Mid => disturbance.eval(t + 0.5 * h),
            // the last stage is at t_k+1 = (k + 1) Ts, the next tick's time, which reuses it
            Stage::End => *d_next.insert(disturbance.eval((k + 1) as f64 * h)),
        });
        self.state = step.state;
        if self.sensors.has_encoders() {
            // s' = v, integrated by the same RK4 step (the stage values of v)
            let v = step.stage_v;
            self.arc += h / 6.0 * (v[0] + 2.0 * v[1] + 2.0 * v[2] + v[3]);
        }
    }

    /// Move to the next tick without integrating (the simulator's last tick).
    #[inline]
    pub(crate) fn advance_clock(&mut self) {
        self.measured = None;
        self.k += 1;
    }

    /// The wheel-speed loop's torques `[right, left]` (N m) to hold over `[t_k, t_k+1)` for the
    /// body velocity command `[v m/s, omega rad/s]`, from the true velocities at `t_k` (one step
    /// of [`WheelLoop::step`]: call it once per tick).
    #[inline]
    pub fn wheel_torques(&mut self, command: Vec2) -> Vec2 {
        self.wheel_loop.step(command, [self.state.v, self.state.omega])
    }

    /// The robot's wheel-speed loop.
    pub fn wheel_loop(&self) -> &WheelLoop {
        &self.wheel_loop
    }

    /// Command the body velocity `[v m/s, omega rad/s]` over `[t_k, t_k+1)`: the wheel loop's
    /// torques ([`wheel_torques`](Self::wheel_torques)) applied as by [`step`](Self::step).
    /// Returns those torques, N m. No allocation.
    #[inline]
    pub fn step_velocity(&mut self, command: Vec2) -> Vec2 {
        let wheels = self.wheel_torques(command);
        self.step(wheels);
        wheels
    }

    /// Apply the wheel torques `[right, left]` (N m, turned into generalized forces with the
    /// true geometry) over `[t_k, t_k+1)` and integrate to `t_k+1`. No allocation.
    #[inline]
    pub fn step(&mut self, wheels: Vec2) {
        let sc = libm::sincos(self.state.theta);
        let tau_bar = self.plant.robot.wheels_to_generalized(wheels);
        let k1 = self.derivative(sc, tau_bar);
        self.integrate(sc, &k1, tau_bar);
        self.advance_clock();
    }
}
