//! One playground session: a set-up (a resolved, validated [`Scenario`]), the simulation of
//! that set-up from `t = 0`, and the knobs the page turns. Plain safe Rust; the `extern "C"`
//! layer in `ffi` only moves bytes and numbers in and out of it.
//!
//! Every change of the set-up is validated exactly as `wmr run` validates a file
//! ([`wmr_scenario::validate::validate`]) and refused, with the message, when it is not valid; so
//! [`Session::export`] always writes a file that `wmr run` accepts and reproduces: the
//! simulation here always runs the current set-up from `t = 0` (a change restarts it, and the
//! page fast-forwards to where it was).

use wmr_scenario::build::render_errors;
use wmr_scenario::scenario::{DisturbanceCfg, DisturbanceTerm, LawKind, ObstacleCfg, ReferenceCfg};
use wmr_scenario::{laws, shipped, Scenario};
use wmr_scenario::{load, Severity};
use wmr_sim::disturbance::Disturbance;
use wmr_sim::metrics::Metrics;
use wmr_sim::sim::FINAL_WINDOW;
use wmr_sim::{Row, Simulation, COLUMNS};

/// Values per logged row: the columns of [`wmr_sim::COLUMNS`], in that order.
pub const ROW_LEN: usize = COLUMNS.len();

/// How the simulation stands.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Status {
    /// More ticks to run.
    Running = 0,
    /// The last tick (`t = T`) has run.
    Finished = 1,
    /// The state became non-finite or left [`wmr_sim::sim::STATE_BOUNDS`]; stepping stops.
    Diverged = 2,
}

/// The knobs of the page, by the names the page uses (see [`Session::set_param`]).
pub const PARAMS: [&str; 8] = ["k1", "k2", "k3", "beta01", "beta02", "disturbance", "noise", "mass_ratio"];

/// One playground: the set-up as loaded (`base`), the current set-up, and its simulation.
#[derive(Clone, Debug)]
pub struct Session {
    /// The scenario as loaded (after the law preset), before any knob was turned: the
    /// reference for the relative knobs (disturbance scale, mass ratio).
    base: Scenario,
    /// The scenario's own controller and observer, for the law choice "scenario".
    own: Scenario,
    /// The current set-up.
    scenario: Scenario,
    /// The current disturbance scale (1 = as loaded).
    disturbance_scale: f64,
    sim: Simulation,
    metrics: Metrics,
    status: Status,
    /// Tick index of the next tick.
    k: u64,
    /// The last row produced (zeros before the first tick).
    last: Row,
    /// Rows recorded by the last [`step`](Self::step), flattened, [`ROW_LEN`] values each.
    rows: Vec<f64>,
    /// Why the run diverged, when it did.
    reason: String,
    /// The robot's true pose `[x m, y m, theta rad]` at the latest lidar scan (none yet: `None`).
    scan_pose: Option<[f64; 3]>,
}

/// Validate a set-up; the first error's key and message when it is not valid.
fn check(s: &Scenario) -> Result<(), String> {
    let errors: Vec<String> = wmr_scenario::validate::validate(s)
        .into_iter()
        .filter(|d| d.severity == Severity::Error)
        .map(|d| if d.key.is_empty() { d.message } else { format!("`{}`: {}", d.key, d.message) })
        .collect();
    if errors.is_empty() {
        Ok(())
    } else {
        Err(errors.join("\n"))
    }
}

/// Multiply every term of a disturbance by `s` (levels, amplitudes, standard deviations).
fn scaled(d: &DisturbanceCfg, s: f64) -> DisturbanceCfg {
    let term = |t: &DisturbanceTerm| match t.clone() {
        DisturbanceTerm::Constant { value } => DisturbanceTerm::Constant { value: value * s },
        DisturbanceTerm::Sine { amplitude, angular_frequency, phase } => {
            DisturbanceTerm::Sine { amplitude: amplitude * s, angular_frequency, phase }
        }
        DisturbanceTerm::Step { time, value } => DisturbanceTerm::Step { time, value: value * s },
        DisturbanceTerm::Random { std, min_angular_frequency, max_angular_frequency, components } => {
            DisturbanceTerm::Random { std: std * s, min_angular_frequency, max_angular_frequency, components }
        }
    };
    DisturbanceCfg { v: d.v.iter().map(term).collect(), omega: d.omega.iter().map(term).collect() }
}

/// The point an obstacle is dragged by: the centre of a circle or rectangle, the mean of a
/// polygon's vertices, the midpoint of a wall.
pub fn anchor(o: &ObstacleCfg) -> [f64; 2] {
    match o {
        ObstacleCfg::Circle { center, .. } | ObstacleCfg::Rectangle { center, .. } => *center,
        ObstacleCfg::Polygon { vertices, .. } => {
            let n = vertices.len().max(1) as f64;
            vertices.iter().fold([0.0; 2], |a, p| [a[0] + p[0] / n, a[1] + p[1] / n])
        }
        ObstacleCfg::Segment { start, end, .. } => [0.5 * (start[0] + end[0]), 0.5 * (start[1] + end[1])],
    }
}

/// Move an obstacle rigidly so that its [`anchor`] is at `to`. A circle or rectangle gets
/// `to` as its centre exactly (no rounding through a difference).
fn move_obstacle(o: &mut ObstacleCfg, to: [f64; 2]) {
    let from = anchor(o);
    let d = [to[0] - from[0], to[1] - from[1]];
    match o {
        ObstacleCfg::Circle { center, .. } | ObstacleCfg::Rectangle { center, .. } => *center = to,
        ObstacleCfg::Polygon { vertices, .. } => {
            for p in vertices {
                *p = [p[0] + d[0], p[1] + d[1]];
            }
        }
        ObstacleCfg::Segment { start, end, .. } => {
            *start = [start[0] + d[0], start[1] + d[1]];
            *end = [end[0] + d[0], end[1] + d[1]];
        }
    }
}

/// The draggable points of a reference: every waypoint, or the one point that places it
/// (a line's or sine's start, a circle's or figure eight's centre, a goal).
pub fn reference_points(r: &ReferenceCfg) -> Vec<[f64; 2]> {
    match r {
        ReferenceCfg::Line { start, .. } | ReferenceCfg::Sinusoid { start, .. } => vec![*start],
        ReferenceCfg::Circle { center, .. } | ReferenceCfg::Lemniscate { center, .. } => vec![*center],
        ReferenceCfg::Goal { goal, .. } => vec![*goal],
        ReferenceCfg::Waypoints { points, .. } => points.iter().map(|p| [p[1], p[2]]).collect(),
    }
}

/// A JSON number: the shortest text that reads back as the same `f64`; `null` if not finite.
pub fn json_number(x: f64) -> String {
    if x.is_finite() {
        // Rust's `Display` of f64 is the shortest round-trip form and never uses an exponent
        format!("{x}")
    } else {
        "null".into()
    }
}

impl Session {
    /// A session on a loaded (resolved, validated) scenario.
    pub fn new(scenario: Scenario) -> Self {
        let sim = Simulation::new(&scenario);
        let metrics = Self::metrics_for(&scenario);
        Session {
            base: scenario.clone(),
            own: scenario.clone(),
            scenario,
            disturbance_scale: 1.0,
            sim,
            metrics,
            status: Status::Running,
            k: 0,
            last: Row::default(),
            rows: Vec::new(),
            reason: String::new(),
            scan_pose: None,
        }
    }

    /// A session on the shipped scenario `name`.
    pub fn shipped(name: &str) -> Result<Self, String> {
        let s = shipped::find(name)
            .ok_or_else(|| format!("no shipped scenario named `{name}`; shipped: {}", shipped::names().join(", ")))?;
        Self::from_toml(s.text, s.name)
    }

    /// A session on a scenario text (TOML), validated like `wmr run` validates a file.
    pub fn from_toml(text: &str, origin: &str) -> Result<Self, String> {
        load::from_str(text, origin, &[]).map(|l| Self::new(l.scenario)).map_err(|e| render_errors(&e))
    }

    fn metrics_for(s: &Scenario) -> Metrics {
        let uses_observer = wmr_scenario::build::controller_params(s).law.uses_observer();
        Metrics::new(s.simulation.step, s.ticks(), FINAL_WINDOW, uses_observer)
    }

    /// The current set-up.
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }

    /// Restart the simulation of the current set-up at `t = 0`.
    pub fn reset(&mut self) {
        self.sim = Simulation::new(&self.scenario);
        self.metrics = Self::metrics_for(&self.scenario);
        self.status = Status::Running;
        self.k = 0;
        self.last = Row::default();
        self.rows.clear();
        self.reason.clear();
        self.scan_pose = None;
    }

    /// Replace the set-up with `s` if it is valid (and restart); the old one stays otherwise.
    fn try_set(&mut self, s: Scenario) -> Result<(), String> {
        check(&s)?;
        self.scenario = s;
        self.reset();
        Ok(())
    }

    /// Use the law preset `name` (`wmr laws`), or `"scenario"` for the scenario's own
    /// controller. The knobs keep their values except the gains, which become the law's.
    pub fn apply_law(&mut self, name: &str) -> Result<(), String> {
        let mut s = self.scenario.clone();
        if name.is_empty() || name == "scenario" {
            s.controller = self.own.controller.clone();
            s.observer = self.own.observer;
        } else {
            laws::apply_law(&mut s, name)?;
        }
        self.try_set(s)?;
        self.base.controller = self.scenario.controller.clone();
        self.base.observer = self.scenario.observer;
        Ok(())
    }

    /// The knob `name` of [`PARAMS`] as the current set-up has it.
    pub fn param(&self, name: &str) -> Option<f64> {
        let s = &self.scenario;
        Some(match name {
            "k1" => s.controller.kinematic.k1,
            "k2" => s.controller.kinematic.k2,
            "k3" => s.controller.eso.k3,
            "beta01" => s.observer.beta01,
            "beta02" => s.observer.beta02,
            "disturbance" => self.disturbance_scale,
            "noise" => s.sensors.noise_std_v,
            "mass_ratio" => s.robot.mass / s.nominal.mass.unwrap_or(s.robot.mass),
            _ => return None,
        })
    }

    /// Whether the current law reads the knob `name` (a PD law has no observer, so `beta01`
    /// does nothing; the Kanayama kinematic law has no `k1`, `k2`).
    pub fn param_used(&self, name: &str) -> bool {
        use wmr_scenario::scenario::KinematicLawKind;
        let c = &self.scenario.controller;
        match name {
            "k1" | "k2" => c.kinematic_law == KinematicLawKind::Potential,
            "k3" | "beta01" | "beta02" => c.law == LawKind::Eso,
            _ => true,
        }
    }

    /// Turn a knob: a gain (`k1`, `k2`, `k3`, `beta01`, `beta02`), the disturbance scale
    /// (`disturbance`, times the loaded scenario's), the velocity-sensor noise (`noise`, the
    /// standard deviation on v in m/s and on omega in rad/s), or the mass mismatch
    /// (`mass_ratio`: the plant's mass and inertia over the controller's nominal ones).
    pub fn set_param(&mut self, name: &str, value: f64) -> Result<(), String> {
        if !value.is_finite() {
            return Err(format!("{name} must be a finite number"));
        }
        let mut s = self.scenario.clone();
        match name {
            "k1" => s.controller.kinematic.k1 = value,
            "k2" => s.controller.kinematic.k2 = value,
            "k3" => s.controller.eso.k3 = value,
            "beta01" => s.observer.beta01 = value,
            "beta02" => s.observer.beta02 = value,
            "disturbance" => s.disturbance = scaled(&self.base.disturbance, value),
            "noise" => {
                s.sensors.noise_std_v = value;
                s.sensors.noise_std_omega = value;
            }
            "mass_ratio" => {
                let m0 = s.nominal.mass.unwrap_or(self.base.robot.mass);
                let j0 = s.nominal.inertia.unwrap_or(self.base.robot.inertia);
                s.nominal.mass = Some(m0);
                s.nominal.inertia = Some(j0);
                s.robot.mass = m0 * value;
                s.robot.inertia = j0 * value;
            }
            _ => return Err(format!("no knob named `{name}`; knobs: {}", PARAMS.join(", "))),
        }
        self.try_set(s)?;
        if name == "disturbance" {
            self.disturbance_scale = value;
        }
        Ok(())
    }

    /// Set the simulated duration `T`, s (validated: the step must divide it).
    pub fn set_duration(&mut self, seconds: f64) -> Result<(), String> {
        let mut s = self.scenario.clone();
        s.simulation.duration = seconds;
        self.try_set(s)
    }

    /// Move obstacle `i` (its [`anchor`]) to `(x, y)`.
    pub fn move_obstacle(&mut self, i: usize, x: f64, y: f64) -> Result<(), String> {
        let mut s = self.scenario.clone();
        let n = s.obstacles.len();
        let o = s.obstacles.get_mut(i).ok_or_else(|| format!("no obstacle {i} (there are {n})"))?;
        move_obstacle(o, [x, y]);
        self.try_set(s)
    }

    /// Put the robot's start at `(x, y)` with heading `heading_deg` (degrees).
    pub fn move_start(&mut self, x: f64, y: f64, heading_deg: f64) -> Result<(), String> {
        let mut s = self.scenario.clone();
        let i = &mut s.robot.initial;
        i.x = x;
        i.y = y;
        i.heading_deg = heading_deg;
        self.try_set(s)
    }

    /// Move the reference's draggable point `i` (see [`reference_points`]) to `(x, y)`.
    pub fn move_reference_point(&mut self, i: usize, x: f64, y: f64) -> Result<(), String> {
        let mut s = self.scenario.clone();
        let p = match &mut s.reference {
            ReferenceCfg::Line { start, .. } | ReferenceCfg::Sinusoid { start, .. } if i == 0 => start,
            ReferenceCfg::Circle { center, .. } | ReferenceCfg::Lemniscate { center, .. } if i == 0 => center,
            ReferenceCfg::Goal { goal, .. } if i == 0 => goal,
            ReferenceCfg::Waypoints { points, .. } if i < points.len() => {
                points[i][1] = x;
                points[i][2] = y;
                return self.try_set(s);
            }
            _ => return Err(format!("the reference has no point {i}")),
        };
        *p = [x, y];
        self.try_set(s)
    }

    /// Run up to `n` ticks. The rows of the ticks `k` with `k % every == 0`, and the row of the
    /// last tick of the run, are kept in [`rows`](Self::rows) (cleared first). Stops at the end
    /// of the run or when the state diverges. Returns the number of ticks run.
    pub fn step(&mut self, n: u64, every: u64) -> u64 {
        self.rows.clear();
        let every = every.max(1);
        let last_k = self.sim.steps();
        let mut done = 0;
        while done < n && self.status == Status::Running {
            let k = self.k;
            let (row, facts) = self.sim.tick();
            self.metrics.add(k, &row, facts);
            self.k += 1;
            done += 1;
            self.last = row;
            if self.sim.scanned() {
                // the scan was cast from the true pose at t_k, the row's
                self.scan_pose = Some([row.x, row.y, row.theta]);
            }
            if k % every == 0 || k == last_k {
                self.rows.extend_from_slice(&row.values());
            }
            if let Some(reason) = self.fault() {
                self.reason = reason;
                self.status = Status::Diverged;
                if k % every != 0 && k != last_k {
                    self.rows.extend_from_slice(&row.values());
                }
            } else if self.sim.finished() {
                self.status = Status::Finished;
            }
        }
        done
    }

    /// Why the state (after the last integration) is unphysical, if it is: the simulator's
    /// own test ([`wmr_sim::sim::fault`]).
    fn fault(&self) -> Option<String> {
        self.sim.fault()
    }

    /// The rows kept by the last [`step`](Self::step), flattened ([`ROW_LEN`] values each).
    pub fn rows(&self) -> &[f64] {
        &self.rows
    }

    /// The last row produced: the logged quantities at the last tick run.
    pub fn last(&self) -> &Row {
        &self.last
    }

    /// How the run stands.
    pub fn status(&self) -> Status {
        self.status
    }

    /// Ticks run since `t = 0`.
    pub fn ticks_done(&self) -> u64 {
        self.k
    }

    /// Why the run diverged (empty unless it did).
    pub fn reason(&self) -> &str {
        &self.reason
    }

    /// What the lidar saw and what the controller believes, as JSON, for the page to draw:
    /// `scan` the latest scan (`null` before the first, or without a lidar) with its time `t`
    /// (s), the sensor's true position `origin` (m) and the world-frame end `hits` (m) of every
    /// beam with a finite range, in beam order; `map` the controller's local map
    /// (`sensors.perception = "lidar"`; else `null`) as its `cell` size (m) and the stored
    /// `points` (m); `path` the path its planner follows now (m, empty without one).
    pub fn perception_json(&self) -> String {
        let pts = |v: &mut String, it: &mut dyn Iterator<Item = [f64; 2]>| {
            v.push('[');
            for (i, p) in it.enumerate() {
                if i > 0 {
                    v.push(',');
                }
                v.push_str(&format!("[{},{}]", json_number(p[0]), json_number(p[1])));
            }
            v.push(']');
        };
        let mut out = String::from("{\"scan\":");
        match (self.sim.lidar(), self.scan_pose) {
            (Some(lidar), Some(pose)) => {
                let scan = lidar.view();
                let (s, c) = (pose[2].sin(), pose[2].cos());
                let [mx, my, myaw] = scan.mount;
                let (ox, oy, yaw) = (pose[0] + c * mx - s * my, pose[1] + s * mx + c * my, pose[2] + myaw);
                out.push_str(&format!(
                    "{{\"t\":{},\"origin\":[{},{}],\"hits\":",
                    json_number(scan.time),
                    json_number(ox),
                    json_number(oy)
                ));
                let mut hits = scan.ranges.iter().enumerate().filter(|(_, r)| r.is_finite()).map(|(i, r)| {
                    let a = yaw + scan.angle_min + i as f64 * scan.angle_increment;
                    let r = f64::from(*r);
                    [ox + r * a.cos(), oy + r * a.sin()]
                });
                pts(&mut out, &mut hits);
                out.push('}');
            }
            _ => out.push_str("null"),
        }
        out.push_str(",\"map\":");
        match self.sim.session().local_map() {
            Some(map) => {
                out.push_str(&format!("{{\"cell\":{},\"points\":", json_number(map.params().cell)));
                pts(&mut out, &mut map.stored().map(|(p, _)| p));
                out.push('}');
            }
            None => out.push_str("null"),
        }
        out.push_str(",\"path\":");
        pts(&mut out, &mut self.sim.planned_path().iter().copied());
        out.push('}');
        out
    }

    /// The current set-up as scenario TOML: `wmr run` on this file reproduces the run.
    pub fn export(&self) -> String {
        let mut text =
            String::from("# Exported by the wmr playground: `wmr run <this file>` reproduces the page's run.\n");
        text.push_str(&self.scenario.to_toml());
        text
    }

    /// The metrics of the ticks run so far (SPEC S9), as JSON (wall time 0).
    pub fn summary_json(&self) -> String {
        let steps = self.k.min(self.sim.steps());
        let mut s = self.metrics.summary(steps, self.scenario.simulation.duration, 0.0);
        if self.status == Status::Diverged {
            s.status = wmr_sim::Status::Diverged;
            s.reason = Some(self.reason.clone());
            s.stopped_at = Some(self.last.t);
        }
        serde_json::to_string(&s).unwrap_or_else(|_| "{}".into())
    }

    /// Everything the page draws of the set-up, as JSON: the scenario (serde's form, as in
    /// `summary.json`), the drag handles (obstacle anchors, the reference's points) and the
    /// reference path sampled at `samples` times over `[0, T]`.
    pub fn setup_json(&self, samples: usize) -> String {
        let s = &self.scenario;
        let reference = wmr_scenario::build::reference(&s.reference);
        let n = samples.clamp(2, 100_000);
        let t_end = s.simulation.duration;
        let mut path = String::from("[");
        for i in 0..n {
            let t = t_end * i as f64 / (n - 1) as f64;
            let p = reference.sample(t).pos;
            if i > 0 {
                path.push(',');
            }
            path.push_str(&format!("[{},{}]", json_number(p[0]), json_number(p[1])));
        }
        path.push(']');
        let pts = |v: Vec<[f64; 2]>| {
            let items: Vec<String> =
                v.iter().map(|p| format!("[{},{}]", json_number(p[0]), json_number(p[1]))).collect();
            format!("[{}]", items.join(","))
        };
        let anchors = pts(s.obstacles.iter().map(anchor).collect());
        let ref_points = pts(reference_points(&s.reference));
        let mut params = String::from("{");
        for (i, p) in PARAMS.iter().enumerate() {
            if i > 0 {
                params.push(',');
            }
            let v = self.param(p).map_or("null".into(), json_number);
            params.push_str(&format!("\"{p}\":{{\"value\":{v},\"used\":{}}}", self.param_used(p)));
        }
        params.push('}');
        let scenario = serde_json::to_string(s).unwrap_or_else(|_| "null".into());
        // the disturbance as loaded, for the page's true-disturbance readout
        let d0 = Disturbance::from_cfg(&s.disturbance, s.simulation.seed).eval(0.0);
        format!(
            "{{\"scenario\":{scenario},\"anchors\":{anchors},\"reference_points\":{ref_points},\
             \"reference_path\":{path},\"params\":{params},\"ticks\":{},\"disturbance_at_0\":[{},{}]}}",
            s.ticks() + 1,
            json_number(d0[0]),
            json_number(d0[1]),
        )
    }
}

/// The shipped scenarios, the law presets and the row columns, as JSON.
pub fn info_json() -> String {
    let quote = |s: &str| serde_json::to_string(s).unwrap_or_else(|_| "\"\"".into());
    let scenarios: Vec<String> = shipped::SHIPPED
        .iter()
        .map(|s| format!("{{\"name\":{},\"summary\":{}}}", quote(s.name), quote(s.summary)))
        .collect();
    let laws: Vec<String> = laws::LAWS
        .iter()
        .map(|l| format!("{{\"name\":{},\"description\":{}}}", quote(l.name), quote(l.description)))
        .collect();
    let columns: Vec<String> = COLUMNS.iter().map(|c| quote(c)).collect();
    let params: Vec<String> = PARAMS.iter().map(|c| quote(c)).collect();
    format!(
        "{{\"version\":{},\"scenarios\":[{}],\"laws\":[{}],\"columns\":[{}],\"params\":[{}]}}",
        quote(env!("CARGO_PKG_VERSION")),
        scenarios.join(","),
        laws.join(","),
        columns.join(","),
        params.join(","),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use wmr_sim::Decimator;

    /// The last row of `wmr run`'s loop for a scenario.
    fn native_last(s: &Scenario) -> Row {
        let mut keep = Decimator::with_stride(u64::MAX);
        Simulation::new(s).run(&mut keep).unwrap();
        *keep.rows.last().unwrap()
    }

    fn run_all(p: &mut Session) {
        while p.status() == Status::Running {
            p.step(7919, 10);
        }
    }

    #[test]
    fn chunked_stepping_is_the_native_loop_bit_for_bit() {
        let mut p = Session::shipped("paper").unwrap();
        p.set_duration(3.0).unwrap();
        run_all(&mut p);
        assert_eq!(p.status(), Status::Finished);
        let want = native_last(p.scenario());
        assert_eq!(p.last().values(), want.values());
        assert_eq!(p.last().t, 3.0);
        assert_eq!(p.ticks_done(), 3001);
    }

    /// The page's view of the lidar and the local map: nothing for a scenario without them; for
    /// `scenarios/narrow.toml` (nothing known but scans) after 1 s, the scan of `t = 1` with one
    /// hit per finite range, at that range from the sensor, every stored point of the map, and
    /// the goal planner's path.
    #[test]
    fn perception_is_the_latest_scan_the_map_and_the_plan() {
        let p = Session::shipped("paper").unwrap();
        let v: serde_json::Value = serde_json::from_str(&p.perception_json()).unwrap();
        assert_eq!(v, serde_json::json!({"scan": null, "map": null, "path": []}));
        let mut p = Session::from_toml(include_str!("../../../scenarios/narrow.toml"), "narrow").unwrap();
        p.step(1001, 100);
        assert_eq!(p.last().t, 1.0);
        let v: serde_json::Value = serde_json::from_str(&p.perception_json()).unwrap();
        let scan = p.sim.lidar().unwrap().view();
        assert_eq!(v["scan"]["t"], 1.0);
        let hits = v["scan"]["hits"].as_array().unwrap();
        let finite: Vec<f32> = scan.ranges.iter().copied().filter(|r| r.is_finite()).collect();
        assert!(finite.len() > 300, "{}", finite.len());
        assert_eq!(hits.len(), finite.len());
        let o = [v["scan"]["origin"][0].as_f64().unwrap(), v["scan"]["origin"][1].as_f64().unwrap()];
        for (h, r) in hits.iter().zip(&finite) {
            let d = (h[0].as_f64().unwrap() - o[0]).hypot(h[1].as_f64().unwrap() - o[1]);
            assert!((d - f64::from(*r)).abs() < 1e-9, "{d} vs {r}");
        }
        let map = p.sim.session().local_map().unwrap();
        assert_eq!(v["map"]["cell"], map.params().cell);
        assert_eq!(v["map"]["points"].as_array().unwrap().len(), map.points());
        assert!(map.points() > 300);
        assert!(v["path"].as_array().unwrap().len() >= 2, "the goal planner's path");
        p.reset();
        assert_eq!(
            serde_json::from_str::<serde_json::Value>(&p.perception_json()).unwrap()["scan"],
            serde_json::Value::Null
        );
    }

    #[test]
    fn rows_are_kept_every_nth_tick_and_at_the_end() {
        let mut p = Session::shipped("paper").unwrap();
        p.set_duration(0.105).unwrap();
        let mut ts = Vec::new();
        while p.status() == Status::Running {
            p.step(13, 10);
            ts.extend(p.rows().chunks(ROW_LEN).map(|r| r[0]));
        }
        assert_eq!(ts.len(), 12);
        assert_eq!(ts[1], 0.01);
        assert_eq!(*ts.last().unwrap(), 0.105);
    }

    #[test]
    fn every_edit_exports_a_file_that_reruns_identically() {
        let mut p = Session::shipped("corridor").unwrap();
        p.apply_law("enhanced").unwrap();
        p.set_param("k1", 0.7).unwrap();
        p.set_param("k3", 7.5).unwrap();
        p.set_param("beta01", 60.0).unwrap();
        p.set_param("disturbance", 2.5).unwrap();
        p.set_param("noise", 0.003).unwrap();
        p.set_param("mass_ratio", 1.3).unwrap();
        p.move_obstacle(2, 5.0, 0.2).unwrap();
        p.move_obstacle(0, 5.5, 1.6).unwrap();
        p.move_start(-0.4, 0.3, 10.0).unwrap();
        p.move_reference_point(2, 5.0, 0.4).unwrap();
        p.set_duration(12.0).unwrap();
        run_all(&mut p);
        let text = p.export();
        let loaded = load::from_str(&text, "export", &[]).unwrap();
        assert_eq!(&loaded.scenario, p.scenario());
        assert_eq!(native_last(&loaded.scenario).values(), p.last().values());
    }

    #[test]
    fn knobs_read_back_and_scale_from_the_loaded_scenario() {
        let mut p = Session::shipped("paper-mismatch").unwrap();
        let r0 = p.param("mass_ratio").unwrap();
        assert!((r0 - 1.5).abs() < 1e-12, "{r0}");
        p.set_param("disturbance", 2.0).unwrap();
        p.set_param("disturbance", 0.5).unwrap();
        let want = scaled(&Session::shipped("paper-mismatch").unwrap().scenario.disturbance, 0.5);
        assert_eq!(p.scenario().disturbance, want);
        assert_eq!(p.param("disturbance"), Some(0.5));
        p.set_param("mass_ratio", 1.0).unwrap();
        assert_eq!(p.scenario().robot.mass, p.scenario().nominal.mass.unwrap());
        p.apply_law("pd").unwrap();
        assert!(!p.param_used("beta01") && p.param_used("k1"));
        p.apply_law("scenario").unwrap();
        assert_eq!(p.scenario().controller, Session::shipped("paper-mismatch").unwrap().scenario.controller);
    }

    #[test]
    fn invalid_edits_are_refused_and_leave_the_set_up() {
        let mut p = Session::shipped("paper").unwrap();
        let before = p.scenario().clone();
        assert!(p.set_param("beta01", -1.0).is_err());
        assert!(p.set_param("k1", f64::NAN).is_err());
        assert!(p.set_param("nope", 1.0).unwrap_err().contains("k1"));
        assert!(p.move_obstacle(5, 0.0, 0.0).is_err());
        assert!(p.apply_law("nope").is_err());
        assert!(p.set_duration(-1.0).is_err());
        assert!(p.set_duration(1.0005).is_err(), "the step must divide the duration");
        assert_eq!(p.scenario(), &before);
        assert!(Session::from_toml("robot.mass = -1", "x").unwrap_err().contains("robot.mass"));
    }

    #[test]
    fn dragging_the_obstacle_changes_the_path() {
        let mut a = Session::shipped("paper").unwrap();
        a.set_duration(30.0).unwrap();
        let mut b = a.clone();
        b.move_obstacle(0, 2.5, 1.0).unwrap();
        run_all(&mut a);
        run_all(&mut b);
        assert!((a.last().x - b.last().x).abs() + (a.last().y - b.last().y).abs() > 1e-3);
    }

    #[test]
    fn json_is_well_formed() {
        let p = Session::shipped("complex").unwrap();
        let v: serde_json::Value = serde_json::from_str(&p.setup_json(50)).unwrap();
        assert_eq!(v["reference_path"].as_array().unwrap().len(), 50);
        assert_eq!(v["anchors"].as_array().unwrap().len(), p.scenario().obstacles.len());
        let v: serde_json::Value = serde_json::from_str(&info_json()).unwrap();
        assert_eq!(v["scenarios"].as_array().unwrap().len(), shipped::SHIPPED.len());
        let v: serde_json::Value = serde_json::from_str(&p.summary_json()).unwrap();
        assert!(v.get("rms_e_x").is_some());
        assert_eq!(json_number(0.1), "0.1");
        assert_eq!(json_number(60.0), "60");
        assert_eq!(json_number(f64::NAN), "null");
    }
}
