//! The complete controller of one tick (SPEC S2 steps 2, 4 and 5): observer update,
//! kinematic law, dynamic law, wheel-torque mapping and saturation.
//!
//! Under [`Drive::Velocity`] (a robot that takes body velocity commands and closes its own
//! wheel-speed loop, [`crate::velocity`]) the tick stops after the kinematic law and the safety
//! layer: the velocity observer is updated, the command corrected (or sent as is) and clamped to
//! what the safety layer allows, and [`Command::velocity`] holds it; no torque is computed.
//!
//! Parameters ([`ControllerParams`]) are fixed during a run; state ([`ControllerState`]) is
//! what [`Controller::step`] updates. The controller only knows the *nominal* model
//! (`C0`, wheel radius, half track), never the plant's true parameters.

pub use crate::dynamic::{ComputedTorqueParams, EsoLawParams, LadrcParams, PdParams, PdState};
pub use crate::kanayama::KanayamaParams;
pub use crate::kinematic::{KinematicOutput, KinematicState, Measurement};

#[cfg(feature = "dwa")]
use crate::dwa::{dwa_law, DwaLimits, DwaParams, DwaState};
use crate::dynamic::{computed_torque_law, eso_law, ladrc_law, pd_law};
use crate::footprint::Footprint;
use crate::kanayama::kanayama_law;
use crate::kinematic::{kinematic_law_filtered, KinematicParams};
use crate::math::{clamp_abs, dot, Fal};
use crate::observer::{Eso, EsoParams, EsoState};
use crate::plant::RobotParams;
use crate::potential::{Near, PotentialEval, PotentialField, MAX_NEARBY};
use crate::reference::RefSample;
use crate::safety::{accel_cap, allocate, clamp_to, project, speed_interval, turn_interval, Barriers, SpeedInterval};
pub use crate::safety::{RepulsionBound, SafetyParams};
#[cfg(feature = "velocity")]
use crate::velocity::Correction;
#[cfg(feature = "velocity")]
pub use crate::velocity::{VelocityObserver, VelocityParams};
use crate::Vec2;

/// What the robot takes as its command.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum Drive {
    /// Wheel torques `(tau_r, tau_l)`, N m (SPEC S1; the paper's).
    #[default]
    Torque,
    /// A body velocity `(v m/s, omega rad/s)` held until the next command, which the robot's own
    /// wheel-speed loop follows ([`crate::velocity`], feature `velocity`); the controller runs at
    /// the command rate, the period it is stepped with.
    #[cfg(feature = "velocity")]
    Velocity(VelocityParams),
}

/// Which kinematic (outer-loop) law turns the tracking error into reference velocities.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum KinematicLaw {
    /// SPEC S6 (the paper's eq. 12) with the enhanced options of [`ControllerParams::kinematic`].
    #[default]
    Potential,
    /// Kanayama et al. (1990), with the S6 potential (gain and bound of
    /// [`ControllerParams::kinematic`]) added to its error.
    Kanayama(KanayamaParams),
    /// The dynamic window approach (Fox, Burgard and Thrun 1997), `crate::dwa` (feature `dwa`).
    #[cfg(feature = "dwa")]
    Dwa(DwaParams),
}

/// Which dynamic law turns the velocity error into torques.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum LawParams {
    /// The paper's ESO-based law (eq. 15), with S7's observer.
    Eso(EsoLawParams),
    /// The PD baseline of Table I (no observer).
    Pd(PdParams),
    /// Linear ADRC with Gao's bandwidth parameterisation (its own linear ESO).
    Ladrc(LadrcParams),
    /// Fierro and Lewis's computed torque with the nominal model (no observer).
    ComputedTorque(ComputedTorqueParams),
}

impl LawParams {
    /// True if the law uses the extended state observer.
    pub fn uses_observer(&self) -> bool {
        matches!(self, LawParams::Eso(_) | LawParams::Ladrc(_))
    }
}

/// Everything the controller is configured with.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ControllerParams {
    /// The controller's nominal model: `C0 = diag(mass, inertia)`, and the wheel geometry used
    /// to map `tau_bar` to wheel torques. Paper: equal to the plant.
    pub nominal: RobotParams,
    /// The S6 law's gains and options; its potential gain and repulsion bound serve every
    /// kinematic law that uses the potential.
    pub kinematic: KinematicParams,
    /// Which kinematic law runs (S6, or a baseline's with its own gains).
    pub kinematic_law: KinematicLaw,
    /// Dynamic law (S8, or a baseline's).
    pub law: LawParams,
    /// Observer gains (S7), used by [`LawParams::Eso`]; LADRC derives its own from its bandwidth.
    pub observer: EsoParams,
    /// Per-wheel torque limit `|tau| <= limit`, N m; `None` for no limit (paper).
    pub torque_limit: Option<f64>,
    /// The safety layer ([`crate::safety`]); `None` or not `enabled`: off (paper).
    pub safety: Option<SafetyParams>,
    /// The robot's footprint ([`crate::footprint`]): distances from P0 (paper), or from a
    /// convex polygon's edge.
    pub footprint: Footprint,
    /// What the robot takes as its command: wheel torques (paper) or a body velocity.
    pub drive: Drive,
    /// The largest backward speed the safety layer allows, m/s (`None`: its `speed_limit`, as
    /// forwards; paper). A robot whose sensor does not see behind it sets one.
    pub reverse_speed_limit: Option<f64>,
}

impl Default for ControllerParams {
    fn default() -> Self {
        Self {
            nominal: RobotParams::default(),
            kinematic: KinematicParams::default(),
            kinematic_law: KinematicLaw::default(),
            law: LawParams::Eso(EsoLawParams::default()),
            observer: EsoParams::default(),
            torque_limit: None,
            safety: None,
            footprint: Footprint::Point,
            drive: Drive::Torque,
            reverse_speed_limit: None,
        }
    }
}

impl ControllerParams {
    /// The observer gains actually used: S7's for the ESO law, Gao's linear ESO for LADRC.
    pub fn effective_observer(&self) -> EsoParams {
        match self.law {
            LawParams::Ladrc(l) => l.observer(),
            _ => self.observer,
        }
    }

    /// True if an observer runs: the dynamic law's (torque drive) or the velocity observer
    /// (velocity drive with [`Correction::Observer`](crate::velocity::Correction::Observer)).
    pub fn uses_observer(&self) -> bool {
        match &self.drive {
            Drive::Torque => self.law.uses_observer(),
            #[cfg(feature = "velocity")]
            Drive::Velocity(v) => v.correction == Correction::Observer,
        }
    }
}

/// The controller's state between ticks.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ControllerState {
    /// Kinematic-law state (held heading direction, circulation side).
    pub kinematic: KinematicState,
    /// Observer (present even when the law does not use it; then it is not updated).
    pub eso: Eso,
    /// PD filter state.
    pub pd: PdState,
    /// `u = C0^-1 tau_bar_applied` of the previous interval (zero before the first), m/s^2 and rad/s^2.
    pub u_prev: Vec2,
    /// Guided mode (a detour planner drives the reference, [`Controller::set_guided`]): the
    /// unit vector across the planned path; `None`: normal tracking.
    pub guided: Option<Vec2>,
    /// State of the DWA law (its held choice).
    #[cfg(feature = "dwa")]
    pub dwa: DwaState,
    /// The velocity observer (velocity drive; present but not updated otherwise).
    #[cfg(feature = "velocity")]
    pub velocity: VelocityObserver,
}

/// What one controller tick produces (all at `t_k`).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Command {
    /// Applied wheel torques `(tau_r, tau_l)` after saturation, N m.
    pub wheels: Vec2,
    /// Applied generalized input `tau_bar` (from the saturated wheel torques, nominal geometry), N and N m.
    pub tau_bar: Vec2,
    /// `u = C0^-1 tau_bar` applied, m/s^2 and rad/s^2 (what the observer is fed next tick).
    pub u: Vec2,
    /// Kinematic-law output (`v_r`, `omega_r`, ...).
    pub kin: KinematicOutput,
    /// Observer estimates after this tick's update (zero for a law without observer).
    pub eso: EsoState,
    /// The potential as the controller saw it.
    pub potential: PotentialEval,
    /// True if a wheel torque was clipped by the limit.
    pub saturated: bool,
    /// True if the safety layer changed the command (projected `u_d`, clamped `v_r` or
    /// `omega_r`, capped the acceleration).
    pub safety_active: bool,
    /// Under velocity drive, the command sent `(v m/s, omega rad/s)`, to hold until the next
    /// command (then `wheels`, `tau_bar` and `u` are zero: the robot's own loop makes the
    /// torques); `None` under torque drive, whose command is `wheels`.
    pub velocity: Option<Vec2>,
}

/// The controller: parameters, precomputed constants, state.
#[derive(Clone, Copy, Debug)]
pub struct Controller {
    /// Parameters (fixed during a run).
    pub params: ControllerParams,
    /// State.
    pub state: ControllerState,
    law_fal: Fal,
    /// The bound on the avoidance term ([`KinematicParams::repulsion_bound`]).
    repulsion: RepulsionBound,
    /// The deceleration the safety layer counts on, m/s^2 ([`SafetyParams::brake`]).
    brake: f64,
    /// The accelerations of the DWA law's dynamic window.
    #[cfg(feature = "dwa")]
    dwa_limits: DwaLimits,
}

impl Controller {
    /// A controller started from the first measurement (`x1_hat(0) = y(0)`, held heading
    /// direction = measured heading, `u_prev = 0`).
    pub fn new(mut params: ControllerParams, first: &Measurement) -> Self {
        params.safety = params.safety.filter(|s| s.enabled);
        let law_fal = match params.law {
            LawParams::Eso(p) => p.fal(),
            _ => Fal::new(1.0, 1.0),
        };
        Self {
            params,
            state: ControllerState {
                kinematic: KinematicState::new(first.theta),
                eso: Eso::new(params.effective_observer(), [first.v, first.omega]),
                pd: PdState::default(),
                u_prev: [0.0; 2],
                guided: None,
                #[cfg(feature = "dwa")]
                dwa: DwaState::default(),
                #[cfg(feature = "velocity")]
                velocity: VelocityObserver::new(
                    &match params.drive {
                        Drive::Velocity(v) => v,
                        Drive::Torque => VelocityParams::default(),
                    },
                    [first.v, first.omega],
                ),
            },
            law_fal,
            repulsion: params.kinematic.repulsion_bound(),
            brake: params
                .safety
                .map_or(0.0, |s| s.brake(params.nominal.mass, params.nominal.wheel_radius, params.torque_limit)),
            #[cfg(feature = "dwa")]
            dwa_limits: Self::dwa_limits(&params),
        }
    }

    /// The DWA window's accelerations: what the torque limit allows with the nominal model, or
    /// the law's own without a limit.
    #[cfg(feature = "dwa")]
    fn dwa_limits(p: &ControllerParams) -> DwaLimits {
        let n = &p.nominal;
        match (p.kinematic_law, p.torque_limit) {
            (KinematicLaw::Dwa(_), Some(lim)) => DwaLimits {
                a_v: 2.0 * lim / (n.wheel_radius * n.mass),
                a_w: 2.0 * n.half_track * lim / (n.wheel_radius * n.inertia),
            },
            (KinematicLaw::Dwa(d), None) => DwaLimits { a_v: d.accel, a_w: d.angular_accel },
            _ => DwaLimits { a_v: 0.0, a_w: 0.0 },
        }
    }

    /// Enter guided mode with `across` the unit normal of the planned path (or leave it with
    /// `None`): while guided, the reference handed to [`step`](Self::step) is a point on a
    /// planned detour, the circulation is off (the path already goes around), and only the
    /// part of the repulsion across the path is kept, so the potential cannot stall the robot
    /// along a path that is clear by construction.
    pub fn set_guided(&mut self, across: Option<Vec2>) {
        self.state.guided = across;
    }

    /// Tell the controller that nothing was applied over the last period instead of its command
    /// (zero torque, or a zero velocity command): its observer is fed that at the next step.
    pub fn applied_zero(&mut self) {
        self.state.u_prev = [0.0; 2];
        #[cfg(feature = "velocity")]
        {
            self.state.velocity.u_prev = [0.0; 2];
        }
    }

    /// One tick at time `t` (s) with period `dt` (s): observer update from the previous
    /// interval, kinematic law, dynamic law, mapping and saturation (SPEC S2 steps 2, 4, 5).
    /// Under saturation the observer is fed the *applied* input next tick (no wind-up).
    #[inline]
    pub fn step<W: PotentialField + ?Sized>(
        &mut self,
        m: &Measurement,
        reference: &RefSample,
        world: &W,
        t: f64,
        dt: f64,
    ) -> Command {
        self.step_sincos(m, libm::sincos(m.theta), reference, world, t, dt)
    }

    /// [`step`](Self::step) with `(sin, cos)` of the measured heading already known.
    #[inline(always)]
    pub fn step_sincos<W: PotentialField + ?Sized>(
        &mut self,
        m: &Measurement,
        sincos: (f64, f64),
        reference: &RefSample,
        world: &W,
        t: f64,
        dt: f64,
    ) -> Command {
        let p = &self.params;
        let y = [m.v, m.omega];
        // the torque-level observer (under velocity drive the velocity observer runs instead)
        let uses_observer = p.law.uses_observer() && p.drive == Drive::Torque;
        if uses_observer {
            self.state.eso.step(y, self.state.u_prev, dt);
        }
        let zdot = [m.v * sincos.1, m.v * sincos.0];
        // a footprint polygon is placed at the measured pose; a point robot asks at P0 (paper)
        let body = p.footprint.place_body([m.x, m.y], sincos);
        let mut raw = match &body {
            None => world.potential([m.x, m.y], zdot, t),
            Some(b) => world.potential_body(b, zdot, t),
        };
        let guided = self.state.guided;
        if let Some(a) = guided {
            let (g, hw) = (dot(raw.grad, a), dot(raw.hess_w, a));
            raw.grad = [g * a[0], g * a[1]];
            raw.hess_w = [hw * a[0], hw * a[1]];
        }
        // bounded avoidance term (untouched, same bits, below the bound's linear range)
        let g = p.kinematic.potential_gain;
        let potential = match &p.kinematic_law {
            KinematicLaw::Potential => self.repulsion.apply(&raw, p.kinematic.k1 * g),
            KinematicLaw::Kanayama(kp) => self.repulsion.apply(&raw, kp.kx * g),
            #[cfg(feature = "dwa")]
            KinematicLaw::Dwa(_) => raw,
        };
        let mut barriers = Barriers::default();
        if let Some(sp) = &p.safety {
            let mut near = [Near::default(); MAX_NEARBY];
            let n = match &body {
                None => world.nearby([m.x, m.y], t, sp.range, &mut near),
                Some(b) => world.nearby_body(b, t, sp.range, &mut near),
            };
            let near = &near[..n.min(MAX_NEARBY)];
            barriers = match &p.drive {
                Drive::Torque => sp.barriers(near, self.brake),
                // a velocity-driven robot reacts late: it must start braking earlier
                #[cfg(feature = "velocity")]
                Drive::Velocity(v) => sp.barriers_with_lag(near, self.brake, v.reaction_time(dt)),
            };
        }
        // with a footprint, turning moves its nearest points: the planar conditions hold at the
        // measured turning rate
        let planar = if body.is_some() { barriers.at_turn_rate(m.omega) } else { barriers };
        let b = planar.as_slice();
        let mut safety_active = false;
        // the parameters are matched by reference: no copy of them per tick
        let unguided;
        let mut kp = &p.kinematic;
        if guided.is_some() {
            unguided = KinematicParams { circulation_gain: 0.0, ..*kp };
            kp = &unguided;
        }
        let mut kin = match &p.kinematic_law {
            // one call site of the S6 law (a second would double its code on a microcontroller):
            // without barriers the filter is the identity
            KinematicLaw::Potential => {
                kinematic_law_filtered(kp, &mut self.state.kinematic, m, sincos, reference, &potential, |u, ud| {
                    if b.is_empty() {
                        return (u, ud);
                    }
                    let (w, active, n) = project(b, u);
                    safety_active |= active > 0;
                    match active {
                        0 => (u, ud),
                        // sliding along one boundary: keep the tangential part of u_d'
                        1 => {
                            let a = dot(ud, n);
                            (w, [ud[0] - a * n[0], ud[1] - a * n[1]])
                        }
                        _ => (w, [0.0; 2]),
                    }
                })
            }
            KinematicLaw::Kanayama(kk) => kanayama_law(kk, g, m, sincos, reference, &potential),
            #[cfg(feature = "dwa")]
            KinematicLaw::Dwa(dp) => {
                dwa_law(dp, &p.footprint, &self.dwa_limits, &mut self.state.dwa, m, reference, world, t)
            }
        };
        let mut interval: Option<SpeedInterval> = None;
        // the turning rates a footprint allows (read by the velocity output)
        let mut turn: Option<(f64, f64)> = None;
        if let (Some(sp), Some(_)) = (&p.safety, &body) {
            // a footprint: the turning rate first (the interval that keeps every corner out at
            // the measured planar velocity), then the speed at that turning rate
            let (lo, hi) = turn_interval(barriers.as_slice(), zdot, sp.turn_rate_limit);
            turn = Some((lo, hi));
            if kin.omega_r < lo || kin.omega_r > hi {
                kin.omega_r = clamp_to(kin.omega_r, lo, hi);
                kin.omega_r_dot = 0.0;
                kin.ff[1] = 0.0;
                safety_active = true;
            }
            let from = match &p.drive {
                Drive::Torque => kin.omega_r,
                // the robot's turn lags: the speed holds at every rate it passes through
                #[cfg(feature = "velocity")]
                Drive::Velocity(_) => m.omega,
            };
            let turned = barriers.at_turn_rates(from, kin.omega_r);
            let mut si = speed_interval(turned.as_slice(), [sincos.1, sincos.0], sp.speed_limit);
            reverse_bound(&mut si, p.reverse_speed_limit);
            if kin.v_r < si.lo || kin.v_r > si.hi {
                kin.v_r = clamp_to(kin.v_r, si.lo, si.hi);
                kin.v_r_dot = 0.0;
                kin.ff[0] = 0.0;
                safety_active = true;
            }
            interval = Some(si);
        } else if let Some(sp) = &p.safety {
            let mut si = speed_interval(b, [sincos.1, sincos.0], sp.speed_limit);
            reverse_bound(&mut si, p.reverse_speed_limit);
            if kin.v_r < si.lo || kin.v_r > si.hi {
                kin.v_r = clamp_to(kin.v_r, si.lo, si.hi);
                kin.v_r_dot = 0.0;
                kin.ff[0] = 0.0;
                safety_active = true;
            }
            if libm::fabs(kin.omega_r) > sp.turn_rate_limit {
                kin.omega_r = clamp_abs(kin.omega_r, sp.turn_rate_limit);
                kin.omega_r_dot = 0.0;
                kin.ff[1] = 0.0;
                safety_active = true;
            }
            interval = Some(si);
        }
        #[cfg(feature = "velocity")]
        if let Drive::Velocity(vp) = p.drive {
            return self.velocity_output(&vp, y, kin, interval, turn, potential, safety_active, dt);
        }
        #[cfg(not(feature = "velocity"))]
        let _ = turn;
        let nu_r = [kin.v_r, kin.omega_r];
        let e_nu = [nu_r[0] - y[0], nu_r[1] - y[1]];
        let ff = kin.ff;
        let eso = self.state.eso.state;
        let mut u = match &p.law {
            LawParams::Eso(lp) => eso_law(lp, &self.law_fal, e_nu, eso.x2, ff),
            LawParams::Pd(pp) => pd_law(pp, &mut self.state.pd, e_nu, dt),
            LawParams::Ladrc(lp) => ladrc_law(lp, nu_r, eso.x1, eso.x2, ff),
            LawParams::ComputedTorque(cp) => computed_torque_law(cp, &p.nominal, e_nu, y, ff),
        };
        let mut braking = false;
        if let Some(si) = &interval {
            let capped = accel_cap(u[0], m.v, si);
            safety_active |= capped != u[0];
            braking = si.lo_obstacle || si.hi_obstacle || capped * m.v < 0.0;
            u[0] = capped;
        }
        let nom = &p.nominal;
        let tau_cmd = [nom.mass * u[0], nom.inertia * u[1]];
        let mut wheels = nom.generalized_to_wheels(tau_cmd);
        let mut saturated = false;
        let (tau_bar, u_applied) = match p.torque_limit {
            Some(lim) if libm::fabs(wheels[0]) > lim || libm::fabs(wheels[1]) > lim => {
                saturated = true;
                wheels = match &p.safety {
                    // braking first, `turn_reserve` of the limit kept for turning
                    Some(sp) if braking => {
                        allocate(0.5 * (wheels[0] + wheels[1]), 0.5 * (wheels[0] - wheels[1]), lim, sp.turn_reserve)
                    }
                    _ => [clamp_abs(wheels[0], lim), clamp_abs(wheels[1], lim)],
                };
                let tb = nom.wheels_to_generalized(wheels);
                (tb, [tb[0] / nom.mass, tb[1] / nom.inertia])
            }
            _ => (tau_cmd, u),
        };
        self.state.u_prev = u_applied;
        Command {
            wheels,
            tau_bar,
            u: u_applied,
            kin,
            eso: if uses_observer { eso } else { EsoState::default() },
            potential,
            saturated,
            safety_active,
            velocity: None,
        }
    }

    /// The end of a tick under velocity drive (module docs): the velocity observer's update, the
    /// command (corrected or plain), clamped to the speed interval `interval` and the turning
    /// rates the safety layer allows (`turn` for a footprint, else its `turn_rate_limit`).
    #[cfg(feature = "velocity")]
    #[allow(clippy::too_many_arguments)]
    #[inline(never)]
    fn velocity_output(
        &mut self,
        vp: &VelocityParams,
        y: Vec2,
        kin: KinematicOutput,
        interval: Option<SpeedInterval>,
        turn: Option<(f64, f64)>,
        potential: PotentialEval,
        mut safety_active: bool,
        dt: f64,
    ) -> Command {
        let observer = vp.correction == Correction::Observer;
        let obs = &mut self.state.velocity;
        let nu_r = [kin.v_r, kin.omega_r];
        let mut u = if observer {
            obs.step(y, dt);
            obs.command(nu_r, kin.ff, dt)
        } else {
            nu_r
        };
        // the correction must not take the command past what the safety layer allows
        if let Some(si) = &interval {
            let c = brake_command(clamp_to(u[0], si.lo, si.hi), y[0], si);
            safety_active |= c != u[0];
            u[0] = c;
        }
        if let Some(sp) = &self.params.safety {
            let c = match turn {
                Some((lo, hi)) => clamp_to(u[1], lo, hi),
                None => clamp_abs(u[1], sp.turn_rate_limit),
            };
            safety_active |= c != u[1];
            u[1] = c;
        }
        obs.u_prev = u;
        Command {
            kin,
            eso: if observer { obs.state } else { EsoState::default() },
            potential,
            safety_active,
            velocity: Some(u),
            ..Command::default()
        }
    }
}

/// The forward command `u` (m/s, already inside the interval `si`) when the measured speed
/// `v` (m/s) is outside `si` on an obstacle's side (the robot's own speed loop lagged or
/// overshot): mirrored about the violated end, `2 lo - v` (or `2 hi - v`), as far as `si` allows,
/// so the speed loop is asked to come back at least as fast as the interval's end alone would
/// ask; like `accel_cap` under torque drive, braking comes first. Otherwise `u` as is.
#[cfg(feature = "velocity")]
#[inline]
fn brake_command(u: f64, v: f64, si: &SpeedInterval) -> f64 {
    if si.lo_obstacle && v < si.lo {
        let m = 2.0 * si.lo - v;
        if m > u {
            return if m < si.hi { m } else { si.hi };
        }
    } else if si.hi_obstacle && v > si.hi {
        let m = 2.0 * si.hi - v;
        if m < u {
            return if m > si.lo { m } else { si.lo };
        }
    }
    u
}

/// The speed interval's lower end raised to `-limit` (m/s) when a reverse limit is set; where
/// the barriers ask for backing off faster than that (the interval's upper end below `-limit`),
/// the interval shrinks to `-limit`: the robot backs off, but no faster than the limit.
#[inline]
fn reverse_bound(si: &mut crate::safety::SpeedInterval, limit: Option<f64>) {
    if let Some(r) = limit {
        if si.lo < -r {
            // a barrier ahead asking to back off faster than `r` gets `r`: backing blind into
            // what the sensor cannot see is worse than staying a little inside d_s
            si.lo = -r;
            if si.hi < si.lo {
                si.hi = si.lo;
            }
        }
    }
}

#[cfg(test)]
mod tests {

    #[test]
    fn reverse_bound_raises_only_the_lower_end() {
        use crate::safety::SpeedInterval;
        let si = |lo, hi| SpeedInterval { lo, hi, lo_obstacle: false, hi_obstacle: false };
        let mut a = si(-1.0, 1.0);
        reverse_bound(&mut a, Some(0.2));
        assert_eq!((a.lo, a.hi), (-0.2, 1.0));
        // a barrier ahead asks for backing off faster than the limit: the limit
        let mut b = si(-1.0, -0.5);
        reverse_bound(&mut b, Some(0.2));
        assert_eq!((b.lo, b.hi), (-0.2, -0.2));
        let mut c = si(-1.0, 1.0);
        reverse_bound(&mut c, None);
        assert_eq!((c.lo, c.hi), (-1.0, 1.0));
    }

    use super::*;
    use crate::potential::NoObstacles;

    /// The robot backs at 0.9 m/s where an obstacle behind allows 0.4: the command inside
    /// `[-0.4, 0.5]` becomes the mirror `2 (-0.4) + 0.9 = 0.1` when it asked for less; a command
    /// already braking harder, or a speed inside the interval, or an end set by the speed limit
    /// (not an obstacle), is left alone; the mirror never leaves the interval.
    #[cfg(feature = "velocity")]
    #[test]
    fn brake_command_hand_values() {
        use crate::safety::SpeedInterval;
        let si = |lo, hi, lo_obstacle, hi_obstacle| SpeedInterval { lo, hi, lo_obstacle, hi_obstacle };
        let s = si(-0.4, 0.5, true, true);
        assert!((brake_command(-0.4, -0.9, &s) - 0.1).abs() < 1e-15);
        assert_eq!(brake_command(0.3, -0.9, &s), 0.3);
        assert_eq!(brake_command(-0.2, -0.3, &s), -0.2);
        assert_eq!(brake_command(-0.4, -0.9, &si(-0.4, 0.5, false, true)), -0.4);
        // forward past hi = 0.5 at 0.8: 0.2; at 2.0 the mirror -1.0 is cut at lo
        assert!((brake_command(0.5, 0.8, &s) - 0.2).abs() < 1e-15);
        assert_eq!(brake_command(0.5, 2.0, &s), -0.4);
    }

    #[test]
    fn paper_first_tick_torques() {
        // tests/vectors/paper-first-ticks.csv, t = 0: tau_r, tau_l.
        let m = Measurement { x: 1.0, y: 1.5, theta: 1.0471975511965976, v: 0.35, omega: 0.2 };
        let mut c = Controller::new(ControllerParams::default(), &m);
        let r = crate::reference::Line::default().sample(0.0);
        let cmd = c.step(&m, &r, &NoObstacles, 0.0, 1e-3);
        assert!((cmd.wheels[0] - -0.6575908975202068).abs() < 1e-13, "{:?}", cmd.wheels);
        assert!((cmd.wheels[1] - -1.5417328447249503).abs() < 1e-13);
        let pd = ControllerParams { law: LawParams::Pd(PdParams::default()), ..Default::default() };
        let cmd = Controller::new(pd, &m).step(&m, &r, &NoObstacles, 0.0, 1e-3);
        assert!((cmd.wheels[0] - -0.6105642656726529).abs() < 1e-13);
        assert!((cmd.wheels[1] - -1.7112076974649029).abs() < 1e-13);
        assert_eq!(cmd.eso, EsoState::default());
    }

    #[test]
    fn saturation_feeds_applied_input_to_observer() {
        let m = Measurement { x: 1.0, y: 1.5, theta: 1.0471975511965976, v: 0.35, omega: 0.2 };
        let p = ControllerParams { torque_limit: Some(1.0), ..Default::default() };
        let mut c = Controller::new(p, &m);
        let r = crate::reference::Line::default().sample(0.0);
        let cmd = c.step(&m, &r, &NoObstacles, 0.0, 1e-3);
        assert!(cmd.saturated);
        assert_eq!(cmd.wheels[1], -1.0);
        let back = p.nominal.wheels_to_generalized(cmd.wheels);
        assert!((c.state.u_prev[0] - back[0] / 10.0).abs() < 1e-15);
        assert!((c.state.u_prev[1] - back[1] / 0.75).abs() < 1e-15);
    }
}
