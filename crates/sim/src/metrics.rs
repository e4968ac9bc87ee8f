//! The metrics of one run (SPEC S9), accumulated tick by tick without storing the trajectory.

use serde::{Deserialize, Serialize};

use crate::sink::Row;

/// How a run ended.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Status {
    /// Ran to the end.
    Completed,
    /// Stopped early: the state became non-finite or left physical bounds.
    Diverged,
    /// Stopped early: the goal of a `goal` reference was reached.
    ReachedGoal,
}

/// The summary of a run: SPEC S9's metrics under their exact names, and how the run ended.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// `"completed"`, `"diverged"` or `"reached_goal"`.
    pub status: Status,
    /// Why the run diverged (absent when it completed).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reason: Option<String>,
    /// Time at which the run stopped early, s (absent when it completed).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub stopped_at: Option<f64>,
    /// RMS of `e_x` over all ticks, m.
    pub rms_e_x: f64,
    /// RMS of `e_y` over all ticks, m.
    pub rms_e_y: f64,
    /// RMS of `e_theta` over all ticks, rad.
    pub rms_e_theta: f64,
    /// Max over ticks of `hypot(e_x, e_y)`, m.
    pub max_e_xy: f64,
    /// Integral of the position error `∫ hypot(e_x, e_y) dt` (rectangle rule over the held
    /// intervals), m s: the IAE a tuner minimises.
    pub iae_e_xy: f64,
    /// Mean of `e_x` over the ticks with `t >= T - 5 s`, m (Table I).
    pub final_e_x: f64,
    /// Mean of `e_y` over the ticks with `t >= T - 5 s`, m (Table I).
    pub final_e_y: f64,
    /// Mean of `|e_theta|` over the ticks with `t >= T - 5 s`, rad (Table I).
    pub final_abs_e_theta: f64,
    /// Min over ticks and obstacles of `L` minus the footprint radius, m (null without obstacles).
    pub min_clearance: Option<f64>,
    /// True if the footprint overlapped an obstacle (`L < footprint`) at some tick.
    pub collided: bool,
    /// True if `L <= d_s` at some tick (S5).
    pub avoidance_violated: bool,
    /// Time spent with some `L < d_d`, s.
    pub time_in_detection: f64,
    /// Total variation of the wheel torques per second, `sum |dtau_r| + |dtau_l| / (2 T)`, N m/s.
    pub jitter: f64,
    /// Largest `|tau_r|` or `|tau_l|`, N m.
    pub max_abs_tau: f64,
    /// Integral of `tau_r^2 + tau_l^2` over the run, N^2 m^2 s.
    pub effort: f64,
    /// RMS of `x1_hat - v`, m/s (null for a law without observer).
    pub eso_rms_error_v: Option<f64>,
    /// RMS of `x1_hat - omega`, rad/s (null without observer).
    pub eso_rms_error_omega: Option<f64>,
    /// RMS of `x2_hat - x2` (forward), m/s^2 (null without observer).
    pub eso_rms_error_f_v: Option<f64>,
    /// RMS of `x2_hat - x2` (turning), rad/s^2 (null without observer).
    pub eso_rms_error_f_omega: Option<f64>,
    /// True if the robot made no progress along its reference for [`StuckParams::window`]
    /// seconds while away from it (see [`StuckDetector`]).
    #[serde(default)]
    pub stuck: bool,
    /// Start of the first such interval without progress, s (null when never stuck).
    #[serde(default)]
    pub stuck_at: Option<f64>,
    /// A goal run: the time at which the robot's true position came within the goal's
    /// tolerance, s (absent when it did not, or without a goal).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub time_to_goal: Option<f64>,
    /// A world with moving obstacles: the contacts (runs of ticks with the footprint on an
    /// obstacle) that began while the robot moved (`|v| >= 0.05 m/s`): the ones it drove into
    /// (absent without moving obstacles).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub contacts_driving: Option<u64>,
    /// A world with moving obstacles: the contacts that began while the robot was at rest
    /// (`|v| < 0.05 m/s`): the other moved into it (absent without moving obstacles).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub contacts_at_rest: Option<u64>,
    /// Number of integration steps taken (`N` for a completed run).
    pub steps: u64,
    /// Wall-clock time of the run, s (the one field that differs between identical runs).
    pub wall_seconds: f64,
}

impl Summary {
    /// Why a finished run counts as failed (the CLI's exit status 1), if it does: it diverged,
    /// or it entered an avoidance region while the scenario sets
    /// `simulation.fail_on_avoidance_violation`.
    pub fn failure(&self, scenario: &wmr_scenario::Scenario) -> Option<String> {
        if self.status == Status::Diverged {
            return Some(format!(
                "the run diverged at t = {:.3} s: {}",
                self.stopped_at.unwrap_or(f64::NAN),
                self.reason.as_deref().unwrap_or("unknown reason")
            ));
        }
        if self.avoidance_violated && scenario.simulation.fail_on_avoidance_violation {
            return Some(
                "the avoidance region was entered (L <= d_s) and simulation.fail_on_avoidance_violation is set".into(),
            );
        }
        None
    }
}

/// Streaming accumulator of [`Summary`].
#[derive(Clone, Debug)]
pub struct Metrics {
    dt: f64,
    final_from: u64,
    has_observer: bool,
    ticks: u64,
    sq: [f64; 3],
    max_e_xy: f64,
    iae: f64,
    final_sum: [f64; 3],
    final_n: u64,
    min_clearance: f64,
    collided: bool,
    violated: bool,
    detection_ticks: u64,
    tv: f64,
    prev_tau: Option<[f64; 2]>,
    max_abs_tau: f64,
    effort: f64,
    eso_sq: [f64; 4],
    stuck: StuckDetector,
    /// Contact events `(driving, at rest)`, when counted ([`Metrics::with_contacts`]).
    contacts: Option<[u64; 2]>,
    in_contact: bool,
    time_to_goal: Option<f64>,
    /// A run that may stop early (at a goal): the last `final_window` of `(e_x, e_y, |e_theta|)`,
    /// a ring of that many ticks (empty otherwise).
    recent: Vec<[f64; 3]>,
    recent_len: usize,
}

/// Below this true speed (m/s) a contact counts as the other's doing.
pub const AT_REST_SPEED: f64 = 0.05;

/// What a tick contributes beyond its [`Row`].
#[derive(Clone, Copy, Debug, Default)]
pub struct TickFacts {
    /// Some true `L < footprint`.
    pub collided: bool,
    /// Some true `L <= d_s`.
    pub violated: bool,
    /// Some true `L < d_d`.
    pub in_detection: bool,
    /// True if an integration step follows this tick (false at the last tick).
    pub integrates: bool,
}

impl Metrics {
    /// An accumulator for a run of `n` steps of `dt` seconds (`n + 1` ticks); `final_window`
    /// is the length of Table I's averaging window (5 s).
    pub fn new(dt: f64, n: u64, final_window: f64, has_observer: bool) -> Self {
        let w = (final_window / dt).round() as u64;
        Self {
            dt,
            final_from: n.saturating_sub(w),
            has_observer,
            ticks: 0,
            sq: [0.0; 3],
            max_e_xy: 0.0,
            iae: 0.0,
            final_sum: [0.0; 3],
            final_n: 0,
            min_clearance: f64::INFINITY,
            collided: false,
            violated: false,
            detection_ticks: 0,
            tv: 0.0,
            prev_tau: None,
            max_abs_tau: 0.0,
            effort: 0.0,
            eso_sq: [0.0; 4],
            stuck: StuckDetector::new(StuckParams::default()),
            contacts: None,
            in_contact: false,
            time_to_goal: None,
            recent: Vec::new(),
            recent_len: (w as usize).max(1),
        }
    }

    /// A run that may end early (at a goal): its final errors are the means over the last
    /// `final_window` before it ends (a ring of that many ticks, allocated here).
    ///
    /// `buffer` holds the window's errors (a buffer of [`early_end_len`](Self::early_end_len)
    /// entries allocated beforehand costs no allocation here).
    pub fn with_early_end(mut self, mut buffer: Vec<[f64; 3]>) -> Self {
        buffer.clear();
        buffer.reserve_exact(self.recent_len);
        self.recent = buffer;
        self
    }

    /// The number of ticks in the final window of a run that may end early.
    pub fn early_end_len(&self) -> usize {
        self.recent_len
    }

    /// Count contact events, split by whether the robot was at rest (worlds with moving obstacles).
    pub fn with_contacts(mut self) -> Self {
        self.contacts = Some([0, 0]);
        self
    }

    /// The goal was reached at `t` (s).
    pub fn reached_goal(&mut self, t: f64) {
        self.time_to_goal.get_or_insert(t);
    }

    /// Use other stuck-detection settings than [`StuckParams::default`].
    pub fn with_stuck(mut self, p: StuckParams) -> Self {
        self.stuck = StuckDetector::new(p);
        self
    }

    /// Add tick `k`.
    #[inline]
    pub fn add(&mut self, k: u64, r: &Row, f: TickFacts) {
        self.ticks += 1;
        self.stuck.add(r.t, [r.x, r.y], [r.x_ref, r.y_ref]);
        self.sq[0] += r.e_x * r.e_x;
        self.sq[1] += r.e_y * r.e_y;
        self.sq[2] += r.e_theta * r.e_theta;
        let e_xy = wmr_core::math::norm([r.e_x, r.e_y]);
        self.max_e_xy = self.max_e_xy.max(e_xy);
        if f.integrates {
            self.iae += e_xy * self.dt;
        }
        if self.recent.capacity() > 0 {
            let e = [r.e_x, r.e_y, r.e_theta.abs()];
            if self.recent.len() < self.recent_len {
                self.recent.push(e);
            } else {
                self.recent[(self.ticks as usize - 1) % self.recent_len] = e;
            }
        }
        if k >= self.final_from {
            self.final_sum[0] += r.e_x;
            self.final_sum[1] += r.e_y;
            self.final_sum[2] += r.e_theta.abs();
            self.final_n += 1;
        }
        self.min_clearance = self.min_clearance.min(r.clearance);
        self.collided |= f.collided;
        if let Some(c) = &mut self.contacts {
            if f.collided && !self.in_contact {
                c[usize::from(r.v.abs() < AT_REST_SPEED)] += 1;
            }
        }
        self.in_contact = f.collided;
        self.violated |= f.violated;
        self.detection_ticks += f.in_detection as u64;
        let tau = [r.tau_r, r.tau_l];
        if let Some(p) = self.prev_tau {
            self.tv += (tau[0] - p[0]).abs() + (tau[1] - p[1]).abs();
        }
        self.prev_tau = Some(tau);
        self.max_abs_tau = self.max_abs_tau.max(tau[0].abs()).max(tau[1].abs());
        if f.integrates {
            // exact integral of the held torques over [t_k, t_k+1)
            self.effort += (tau[0] * tau[0] + tau[1] * tau[1]) * self.dt;
        }
        if self.has_observer {
            let e = [r.eso_v - r.v, r.eso_omega - r.omega, r.eso_f_v - r.f_v, r.eso_f_omega - r.f_omega];
            for (s, x) in self.eso_sq.iter_mut().zip(e) {
                *s += x * x;
            }
        }
    }

    /// The summary after `steps` integration steps; `duration` is the scenario's `T` (s).
    pub fn summary(&self, steps: u64, duration: f64, wall_seconds: f64) -> Summary {
        let n = self.ticks.max(1) as f64;
        let rms = |s: f64| (s / n).sqrt();
        // a run that ended early: the means over its own last window
        let (final_sum, final_n) = if self.final_n == 0 && !self.recent.is_empty() {
            let sum = self.recent.iter().fold([0.0; 3], |a, e| [a[0] + e[0], a[1] + e[1], a[2] + e[2]]);
            (sum, self.recent.len() as u64)
        } else {
            (self.final_sum, self.final_n)
        };
        let fin = final_n.max(1) as f64;
        let nan_if_none = |x: f64| if final_n == 0 { f64::NAN } else { x / fin };
        let eso = |i: usize| self.has_observer.then(|| rms(self.eso_sq[i]));
        Summary {
            status: Status::Completed,
            reason: None,
            stopped_at: None,
            rms_e_x: rms(self.sq[0]),
            rms_e_y: rms(self.sq[1]),
            rms_e_theta: rms(self.sq[2]),
            max_e_xy: self.max_e_xy,
            iae_e_xy: self.iae,
            final_e_x: nan_if_none(final_sum[0]),
            final_e_y: nan_if_none(final_sum[1]),
            final_abs_e_theta: nan_if_none(final_sum[2]),
            min_clearance: self.min_clearance.is_finite().then_some(self.min_clearance),
            collided: self.collided,
            avoidance_violated: self.violated,
            time_in_detection: self.detection_ticks as f64 * self.dt,
            jitter: self.tv / (2.0 * duration),
            max_abs_tau: self.max_abs_tau,
            effort: self.effort,
            eso_rms_error_v: eso(0),
            eso_rms_error_omega: eso(1),
            eso_rms_error_f_v: eso(2),
            eso_rms_error_f_omega: eso(3),
            stuck: self.stuck.stuck_at.is_some(),
            stuck_at: self.stuck.stuck_at,
            time_to_goal: self.time_to_goal,
            contacts_driving: self.contacts.map(|c| c[0]),
            contacts_at_rest: self.contacts.map(|c| c[1]),
            steps,
            wall_seconds,
        }
    }
}

/// Settings of the stuck detector. Defaults: 10 s without 5 cm of progress, 5 cm tolerance.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StuckParams {
    /// How long without progress counts as stuck, s. Default: 10.
    pub window: f64,
    /// Progress along the reference that counts, m. Default: 0.05.
    pub min_progress: f64,
    /// For a slow reference, progress of this fraction of the reference's own advance also
    /// counts (dimensionless). Default: 0.5.
    pub progress_fraction: f64,
    /// Within this distance of the reference the robot is never stuck, m. Default: 0.05.
    pub tolerance: f64,
}

impl Default for StuckParams {
    fn default() -> Self {
        Self { window: 10.0, min_progress: 0.05, progress_fraction: 0.5, tolerance: 0.05 }
    }
}

/// Detects a robot that makes no progress along its reference (trapped in a local minimum of
/// the potential, circling, or sliding along an obstacle).
///
/// Progress is the robot's displacement projected on the reference's direction of travel
/// (tick by tick, `dz . dz_r / |dz_r|`; toward the reference, `-e / |e|`, when the reference
/// stands still), accumulated. The robot *made progress* when the accumulated progress since
/// the last checkpoint reaches `min(min_progress, progress_fraction x the reference's advance
/// since then)` (`min_progress` for a static reference); the checkpoint then moves to now, as
/// it does while the robot is within `tolerance` of the reference. The robot is *stuck* once
/// `window` seconds pass without a checkpoint; `stuck_at` is the first such checkpoint time.
/// A robot holding a steady lag behind a moving reference advances with it, so it is not stuck.
#[derive(Clone, Debug)]
pub struct StuckDetector {
    p: StuckParams,
    prev: Option<([f64; 2], [f64; 2])>,
    progress: f64,
    advance: f64,
    checkpoint: (f64, f64, f64),
    /// Start of the first interval without progress that lasted `window` seconds, s.
    pub stuck_at: Option<f64>,
}

impl StuckDetector {
    /// A detector with settings `p`.
    pub fn new(p: StuckParams) -> Self {
        Self { p, prev: None, progress: 0.0, advance: 0.0, checkpoint: (0.0, 0.0, 0.0), stuck_at: None }
    }

    /// Add the tick at time `t` (s): robot position `z` and reference position `z_r` (m).
    #[inline]
    pub fn add(&mut self, t: f64, z: [f64; 2], z_r: [f64; 2]) {
        let e = [z[0] - z_r[0], z[1] - z_r[1]];
        let en = wmr_core::math::norm(e);
        match self.prev {
            None => self.checkpoint = (t, 0.0, 0.0),
            Some((z0, r0)) => {
                let dr = [z_r[0] - r0[0], z_r[1] - r0[1]];
                let drn = wmr_core::math::norm(dr);
                let dir = if drn > 1e-12 {
                    [dr[0] / drn, dr[1] / drn]
                } else if en > 0.0 {
                    [-e[0] / en, -e[1] / en]
                } else {
                    [0.0; 2]
                };
                self.progress += (z[0] - z0[0]) * dir[0] + (z[1] - z0[1]) * dir[1];
                self.advance += drn;
            }
        }
        self.prev = Some((z, z_r));
        let (t0, p0, a0) = self.checkpoint;
        let made = self.progress - p0;
        let adv = self.advance - a0;
        let need =
            if adv > 0.0 { self.p.min_progress.min(self.p.progress_fraction * adv) } else { self.p.min_progress };
        if en <= self.p.tolerance || (made > 0.0 && made >= need) {
            self.checkpoint = (t, self.progress, self.advance);
        } else if t - t0 >= self.p.window && self.stuck_at.is_none() {
            self.stuck_at = Some(t0);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hand_computed_metrics() {
        // Three ticks, dt = 1, window 1 s -> final window is ticks k >= 1.
        let mut m = Metrics::new(1.0, 2, 1.0, false);
        let rows = [
            Row { e_x: 3.0, e_y: 4.0, tau_r: 1.0, tau_l: -1.0, clearance: 0.5, ..Default::default() },
            Row { e_x: 1.0, e_y: 0.0, e_theta: -0.5, tau_r: 2.0, tau_l: -1.0, clearance: 0.2, ..Default::default() },
            Row { e_x: -1.0, e_y: 2.0, e_theta: 0.5, tau_r: 0.0, tau_l: 1.0, clearance: 0.3, ..Default::default() },
        ];
        for (k, r) in rows.iter().enumerate() {
            m.add(k as u64, r, TickFacts { integrates: k < 2, in_detection: k == 1, ..Default::default() });
        }
        let s = m.summary(2, 2.0, 0.0);
        assert!((s.rms_e_x - (11.0f64 / 3.0).sqrt()).abs() < 1e-15);
        assert_eq!(s.max_e_xy, 5.0);
        // IAE = 5 * 1 + 1 * 1 (the last tick is not integrated).
        assert_eq!(s.iae_e_xy, 6.0);
        assert_eq!((s.final_e_x, s.final_e_y, s.final_abs_e_theta), (0.0, 1.0, 0.5));
        // TV = (1 + 0) + (2 + 2) = 5; / (2 T) = 5 / 4.
        assert_eq!(s.jitter, 1.25);
        // effort = (1 + 1) * 1 + (4 + 1) * 1 = 7 (the last tick is not integrated).
        assert_eq!(s.effort, 7.0);
        assert_eq!(s.max_abs_tau, 2.0);
        assert_eq!(s.min_clearance, Some(0.2));
        assert_eq!(s.time_in_detection, 1.0);
        assert_eq!(s.eso_rms_error_v, None);
    }

    #[test]
    fn stuck_detector_flags_a_trapped_robot_and_not_a_lagging_one() {
        let dt = 0.01;
        // a robot held 0.4 m behind a reference moving at 0.2 m/s: never stuck
        let mut lag = StuckDetector::new(StuckParams::default());
        // a robot standing still while the reference leaves from t = 3 s: stuck since 3 s
        let mut trapped = StuckDetector::new(StuckParams::default());
        // a robot at a static goal: never stuck; away from it and not moving: stuck
        let mut at_goal = StuckDetector::new(StuckParams::default());
        let mut away = StuckDetector::new(StuckParams::default());
        for k in 0..3000 {
            let t = k as f64 * dt;
            let r = [0.2 * t, 0.0];
            lag.add(t, [0.2 * t - 0.4, 0.0], r);
            trapped.add(t, [0.6, 0.0], r);
            at_goal.add(t, [1.0 + 0.01, 1.0], [1.0, 1.0]);
            away.add(t, [2.0, 1.0], [1.0, 1.0]);
        }
        assert_eq!(lag.stuck_at, None);
        assert_eq!(at_goal.stuck_at, None);
        assert_eq!(away.stuck_at, Some(0.0));
        // the reference passes the robot at t = 3 s (within 5 cm for 0.5 s, last at 3.24 s)
        let t0 = trapped.stuck_at.unwrap();
        assert!((t0 - 3.24).abs() < 0.02, "{t0}");
    }
}
