//! Physical and geometric validity of a resolved scenario: every finding at once, each naming
//! its key and saying what would be valid.
//!
//! The checks here are the ones that concern the robot, the clock, the controller and the
//! observer, and the start position against every obstacle; they avoid exhaustive matches on
//! the enums other parts extend (obstacle shapes, references, disturbance kinds), whose own
//! checks live beside their definitions. Finiteness is checked generically: every number of the
//! scenario, whatever table it is in, must be finite.

use wmr_core::params::{Bound, Field, Params, Valid};

use crate::diagnostic::Diagnostic;
use crate::scenario::{Drive, LawKind, ObstacleCfg, Scenario, DEFAULT_COMMAND_RATE};

mod laws;
mod world;

/// Report every value of the parameter table `p` (the scenario's table at the dotted path
/// `table`) that is outside its range, in the table's order.
pub fn check_table<P: Params>(table: &str, p: &P, out: &mut Vec<Diagnostic>) {
    p.check(&mut |f, x| out.push(Diagnostic::error(format!("{table}.{}", f.key), out_of_range(f, x))));
}

/// "the position gain k1 of eq. 12 (1/s) must be > 0, got 0": the field's doc comment up to its
/// first clause, its unit, its range.
fn out_of_range(f: &Field, x: f64) -> String {
    let doc = f.meaning().to_string();
    let mut end = doc.len();
    for stop in [": ", " (", ", ", "; "] {
        if let Some(i) = doc.find(stop) {
            end = end.min(i);
        }
    }
    // a sentence ends at ". " before a capital letter (not in "eq. 12")
    for (i, _) in doc.match_indices(". ") {
        if doc[i + 2..].starts_with(|c: char| c.is_uppercase()) {
            end = end.min(i);
        }
    }
    let what = doc[..end].trim_end_matches('.');
    let mut what: String = what.chars().take(1).flat_map(char::to_lowercase).chain(what.chars().skip(1)).collect();
    if !f.unit.is_empty() {
        what.push_str(&format!(" ({})", f.unit));
    }
    format!("{what} {}, got {x}", requirement(&f.valid))
}

/// "must be positive", "must not be negative", "must be in (0, 1]", "must be at least 16".
fn requirement(v: &Valid) -> String {
    match (v.lo, v.hi) {
        (Bound::Open(0.0), Bound::Unbounded) => "must be positive".into(),
        (Bound::Closed(0.0), Bound::Unbounded) => "must not be negative".into(),
        (Bound::Closed(a), Bound::Unbounded) => format!("must be at least {a}"),
        (Bound::Open(a), Bound::Unbounded) => format!("must be more than {a}"),
        _ => format!("must be in {v}"),
    }
}

/// Relative tolerance of "the step divides the duration".
const DIVIDES_TOL: f64 = 1e-9;

/// Check a resolved scenario. Returns errors and warnings (empty when all is well).
pub fn validate(s: &Scenario) -> Vec<Diagnostic> {
    let mut v = Checks::default();
    non_finite(s, &mut v.d);
    clock(s, &mut v);
    robot(s, &mut v);
    drive(s, &mut v);
    control(s, &mut v);
    avoidance_and_start(s, &mut v);
    world::validate_world(s, &mut v.d);
    laws::validate_laws(s, &mut v.d);
    v.d
}

#[derive(Default)]
struct Checks {
    d: Vec<Diagnostic>,
}

impl Checks {
    fn error(&mut self, key: &str, msg: impl Into<String>) {
        self.d.push(Diagnostic::error(key, msg));
    }
    fn warning(&mut self, key: &str, msg: impl Into<String>) {
        self.d.push(Diagnostic::warning(key, msg));
    }
    /// `value > 0` (a finite value: non-finite ones are reported once, by [`non_finite`]).
    fn positive(&mut self, key: &str, value: f64, what: &str) {
        if value.is_finite() && value <= 0.0 {
            self.error(key, format!("{what} must be positive, got {value}"));
        }
    }
    /// `value >= 0`.
    fn non_negative(&mut self, key: &str, value: f64, what: &str) {
        if value.is_finite() && value < 0.0 {
            self.error(key, format!("{what} must not be negative, got {value}"));
        }
    }
}

/// Every non-finite number anywhere in the scenario (TOML accepts `nan` and `inf`).
fn non_finite(s: &Scenario, d: &mut Vec<Diagnostic>) {
    fn walk(v: &toml::Value, path: &str, d: &mut Vec<Diagnostic>) {
        match v {
            toml::Value::Float(f) if !f.is_finite() => {
                d.push(Diagnostic::error(
                    path,
                    format!("must be a finite number, got {}", crate::diagnostic::toml_float(*f)),
                ));
            }
            toml::Value::Array(a) => {
                for (i, e) in a.iter().enumerate() {
                    walk(e, &format!("{path}[{i}]"), d);
                }
            }
            toml::Value::Table(t) => {
                for (k, e) in t {
                    let p = if path.is_empty() { k.clone() } else { format!("{path}.{k}") };
                    walk(e, &p, d);
                }
            }
            _ => {}
        }
    }
    if let Ok(v) = toml::Value::try_from(s) {
        walk(&v, "", d);
    }
}

fn clock(s: &Scenario, v: &mut Checks) {
    let sim = &s.simulation;
    v.positive("simulation.duration", sim.duration, "the duration (s)");
    v.positive("simulation.step", sim.step, "the step (s)");
    if sim.log_every == 0 {
        v.error("simulation.log_every", "must be at least 1 (1 logs every tick)");
    }
    if !(sim.duration > 0.0 && sim.step > 0.0 && sim.duration.is_finite() && sim.step.is_finite()) {
        return;
    }
    if sim.step > sim.duration {
        v.error("simulation.step", format!("the step {} s is longer than the duration {} s", sim.step, sim.duration));
        return;
    }
    let n = sim.duration / sim.step;
    let k = n.round();
    if (n - k).abs() > DIVIDES_TOL * n.max(1.0) {
        let lo = n.floor() * sim.step;
        let hi = n.ceil() * sim.step;
        v.error(
            "simulation.step",
            format!(
                "the step {} s does not divide the duration {} s (duration / step = {n:.3})\n\
                 the nearest durations that it divides are {} s and {} s",
                sim.step,
                sim.duration,
                round_sig(lo),
                round_sig(hi)
            ),
        );
    } else if k > sim.max_ticks as f64 {
        let ticks = if k < 1e18 { format!("{}", k as u64) } else { format!("{k:e}") };
        v.error(
            "simulation.duration",
            format!(
                "{ticks} ticks (duration / step) exceed the limit simulation.max_ticks = {}\n\
                 this guards against a mistyped step; if the run is meant to be this long, raise the limit: \
                 `max_ticks = {ticks}` in [simulation], or `--set simulation.max_ticks={ticks}`",
                sim.max_ticks
            ),
        );
    }
}

/// `x` printed with at most 12 significant digits (for suggestions).
fn round_sig(x: f64) -> f64 {
    if x == 0.0 || !x.is_finite() {
        return x;
    }
    let p = 10f64.powi(11 - x.abs().log10().floor() as i32);
    if !p.is_finite() || p == 0.0 {
        return x;
    }
    (x * p).round() / p
}

/// `x` to 4 significant digits, for a suggestion (29.41 Hz, not 29.4117647059 Hz).
fn sig4(x: f64) -> f64 {
    if x == 0.0 || !x.is_finite() {
        return x;
    }
    let p = 10f64.powi(3 - x.abs().log10().floor() as i32);
    if !p.is_finite() || p == 0.0 {
        return x;
    }
    (x * p).round() / p
}

fn robot(s: &Scenario, v: &mut Checks) {
    let r = &s.robot;
    v.positive("robot.mass", r.mass, "the mass (kg)");
    v.positive("robot.inertia", r.inertia, "the moment of inertia (kg m^2)");
    v.positive("robot.half_track", r.half_track, "the half track (m)");
    v.positive("robot.wheel_radius", r.wheel_radius, "the wheel radius (m)");
    v.positive("robot.footprint_radius", r.footprint_radius, "the footprint radius (m)");
    if let Some(t) = r.torque_limit {
        v.positive("robot.torque_limit", t, "the torque limit (N m)");
    }
    if let Some(mu) = r.ground_friction {
        v.positive("robot.ground_friction", mu, "the wheel-ground friction coefficient");
    }
    let md2 = r.mass * r.com_offset * r.com_offset;
    if r.mass > 0.0 && r.inertia > 0.0 && md2.is_finite() && r.inertia < md2 {
        v.error(
            "robot.inertia",
            format!(
                "the inertia about P0 ({} kg m^2) is less than m d^2 = {} kg m^2 (mass {} kg, com_offset {} m)\n\
                 it is the inertia about the axle midpoint P0, which contains the centre-of-mass term m d^2 \
                 (parallel-axis theorem): use at least {}",
                r.inertia,
                round_sig(md2),
                r.mass,
                r.com_offset,
                round_sig(md2)
            ),
        );
    }
    check_table("friction", &s.friction, &mut v.d);

    // The nominal model: only where it differs from the robot (else the robot's key says it).
    let n = &s.nominal;
    for (key, x, real, what) in [
        ("nominal.mass", n.mass, r.mass, "the nominal mass (kg)"),
        ("nominal.inertia", n.inertia, r.inertia, "the nominal inertia (kg m^2)"),
        ("nominal.half_track", n.half_track, r.half_track, "the nominal half track (m)"),
        ("nominal.wheel_radius", n.wheel_radius, r.wheel_radius, "the nominal wheel radius (m)"),
    ] {
        if let Some(x) = x.filter(|x| x.to_bits() != real.to_bits()) {
            v.positive(key, x, what);
        }
    }
    let (m0, j0, d0) = (n.mass.unwrap_or(r.mass), n.inertia.unwrap_or(r.inertia), n.com_offset.unwrap_or(r.com_offset));
    let differs = m0 != r.mass || j0 != r.inertia || d0 != r.com_offset;
    if differs && m0 > 0.0 && j0 > 0.0 && j0 < m0 * d0 * d0 {
        v.warning(
            "nominal.inertia",
            format!(
                "the nominal inertia {j0} kg m^2 is less than m0 d0^2 = {}: no rigid body has it",
                round_sig(m0 * d0 * d0)
            ),
        );
    }

    let sn = &s.sensors;
    for (key, x) in [
        ("sensors.noise_std_xy", sn.noise_std_xy),
        ("sensors.noise_std_heading", sn.noise_std_heading),
        ("sensors.noise_std_v", sn.noise_std_v),
        ("sensors.noise_std_omega", sn.noise_std_omega),
    ] {
        v.non_negative(key, x, "a standard deviation");
    }
}

/// The drive (`robot.drive`): under `"velocity"` the command rate against the step, the wheel
/// loop's gains against the step, the velocity output's table; under `"torque"` a warning for
/// each of their keys that is set (they do nothing there).
fn drive(s: &Scenario, v: &mut Checks) {
    let r = &s.robot;
    if r.drive == Drive::Torque {
        let unused = [
            ("robot.command_rate", r.command_rate.is_some()),
            ("robot.wheel_loop", r.wheel_loop.is_some()),
            ("controller.velocity", s.controller.velocity.is_some()),
        ];
        for (key, set) in unused {
            if set {
                v.warning(
                    key,
                    "is used only by a velocity-driven robot, and this one takes wheel torques: set \
                     robot.drive = \"velocity\", or remove the key",
                );
            }
        }
        return;
    }
    // the dynamic laws turn reference velocities into torques: a velocity-driven robot runs none
    // (its kinematic law's output is what is sent); "eso", the default, stands for "not set"
    let law = match s.controller.law {
        LawKind::Eso => None,
        LawKind::Pd => Some("pd"),
        LawKind::Ladrc => Some("ladrc"),
        LawKind::ComputedTorque => Some("computed_torque"),
    };
    if let Some(law) = law {
        v.error(
            "controller.law",
            format!(
                "controller.law = \"{law}\" is a torque law, and this robot takes velocity commands \
                 (robot.drive = \"velocity\"): no dynamic law runs, the kinematic law's (v_r, omega_r) is \
                 sent, plain or corrected (controller.velocity.correction = \"plain\" or \"observer\"); \
                 remove controller.law (the presets that work are those with the ESO inner loop: paper, \
                 enhanced, kanayama, dwa), or set robot.drive = \"torque\""
            ),
        );
    }
    if let Some(w) = &r.wheel_loop {
        check_table("robot.wheel_loop", w, &mut v.d);
    }
    if let Some(c) = &s.controller.velocity {
        check_table("controller.velocity", c, &mut v.d);
    }
    let step = s.simulation.step;
    let rate = r.command_rate.unwrap_or(DEFAULT_COMMAND_RATE);
    v.positive("robot.command_rate", rate, "the command rate (Hz)");
    if rate > 0.0 && rate.is_finite() && step > 0.0 && step.is_finite() {
        let n = 1.0 / (rate * step);
        let k = n.round();
        if n < 1.0 - DIVIDES_TOL {
            v.error(
                "robot.command_rate",
                format!(
                    "the command rate {rate} Hz is faster than the simulation ({} Hz, simulation.step = {step} s): \
                     a command is held over at least one step; use at most {}",
                    round_sig(1.0 / step),
                    round_sig(1.0 / step)
                ),
            );
        } else if (n - k).abs() > DIVIDES_TOL * n {
            v.error(
                "robot.command_rate",
                format!(
                    "the command period 1 / {rate} Hz = {} s is not a whole number of simulation steps ({step} s; \
                     period / step = {n:.3})\n\
                     the nearest rates that are: {} Hz ({} steps) and {} Hz ({} steps)",
                    sig4(1.0 / rate),
                    sig4(1.0 / (n.ceil() * step)),
                    n.ceil(),
                    sig4(1.0 / (n.floor().max(1.0) * step)),
                    n.floor().max(1.0)
                ),
            );
        }
    }
    // the wheel loop's proportional part alone: w' = a kp e per wheel with a = 2 / (m r^2)
    // (forward) or 2 b^2 / (J r^2) (turning), exact under the held torque: the pole
    // 1 - a kp Ts oscillates beyond 1 and is unstable beyond 2
    let kp = r.wheel_loop.unwrap_or_default().kp;
    let rr = r.wheel_radius * r.wheel_radius;
    let a = (2.0 / (r.mass * rr)).max(2.0 * r.half_track * r.half_track / (r.inertia * rr));
    let x = a * kp * step;
    if x.is_finite() && x >= 2.0 {
        v.error(
            "robot.wheel_loop.kp",
            format!(
                "the wheel loop is unstable at this step: kp a Ts = {} >= 2 (a = {} 1/(kg m^2), the wheel's \
                 acceleration per N m); use kp below {} N m s/rad or a smaller simulation.step",
                round_sig(x),
                round_sig(a),
                round_sig(1.0 / (a * step))
            ),
        );
    } else if x.is_finite() && x >= 1.0 {
        v.warning(
            "robot.wheel_loop.kp",
            format!(
                "the wheel loop oscillates from step to step: kp a Ts = {} >= 1 (a = {} 1/(kg m^2)); \
                 use kp below {} N m s/rad or a smaller simulation.step",
                round_sig(x),
                round_sig(a),
                round_sig(1.0 / (a * step))
            ),
        );
    }
}

/// The warnings about the controller that concern the rest of the scenario (the law tables'
/// own checks are in `laws.rs`).
fn control(s: &Scenario, v: &mut Checks) {
    let k = &s.controller.kinematic;
    if k.potential_gain == 0.0 && !s.obstacles.is_empty() {
        v.warning(
            "controller.kinematic.potential_gain",
            "the potential gain is 0: obstacles are ignored by the controller (avoidance is off)",
        );
    }
    let o = &s.observer;
    let h = o.beta01 * s.simulation.step;
    if h.is_finite() && h >= 1.0 && s.simulation.step > 0.0 {
        v.warning(
            "observer.beta01",
            format!(
                "beta01 * step = {} >= 1: the observer's Euler update overshoots (it is unstable from 2 on); \
                 use a smaller step or a smaller beta01",
                round_sig(h)
            ),
        );
    }
}

fn avoidance_and_start(s: &Scenario, v: &mut Checks) {
    let a = &s.avoidance;
    let r = &s.robot;
    v.positive("avoidance.safe_distance", a.safe_distance, "d_s (m)");
    v.positive("avoidance.detection_distance", a.detection_distance, "d_d (m)");
    if a.safe_distance.is_finite() && a.detection_distance.is_finite() && a.safe_distance >= a.detection_distance {
        v.error(
            "avoidance.safe_distance",
            format!(
                "d_s = {} m must be smaller than d_d = {} m (avoidance.detection_distance): the potential rises \
                 from 0 at d_d to infinity at d_s",
                a.safe_distance, a.detection_distance
            ),
        );
    }
    let circle = r.footprint.is_none();
    if circle && r.footprint_radius.is_finite() && a.safe_distance.is_finite() && r.footprint_radius > a.safe_distance {
        v.warning(
            "avoidance.safe_distance",
            format!(
                "the footprint radius {} m is larger than d_s = {} m: the avoidance region is inside the robot's \
                 footprint, so avoidance cannot prevent contact",
                r.footprint_radius, a.safe_distance
            ),
        );
    }
    let max = s.simulation.max_obstacles;
    if s.obstacles.len() as u64 > max {
        v.error(
            "obstacles",
            format!(
                "{} obstacles exceed the limit simulation.max_obstacles = {max}\n\
                 if this is intended, raise the limit: `max_obstacles = {}` in [simulation], or \
                 `--set simulation.max_obstacles={}`",
                s.obstacles.len(),
                s.obstacles.len(),
                s.obstacles.len()
            ),
        );
        return;
    }
    let start = [r.initial.x, r.initial.y];
    let fp = s.footprint();
    let body = (fp.outer_radius() > 0.0 && r.initial.heading_deg.is_finite())
        .then(|| fp.place(start, r.initial.heading_deg.to_radians().sin_cos()));
    let mut names: Vec<&str> = Vec::new();
    for (i, o) in s.obstacles.iter().enumerate() {
        let key = format!("obstacles[{i}]");
        let name = o.name();
        if names.contains(&name) {
            v.warning(
                &format!("{key}.name"),
                format!("another obstacle is already named `{name}`; messages and figures will not tell them apart"),
            );
        }
        names.push(name);
        #[allow(irrefutable_let_patterns)]
        if let ObstacleCfg::Circle { radius, .. } = o {
            v.non_negative(&format!("{key}.radius"), *radius, "the radius (m)");
        }
        let (d_s, d_d) = o.radii(a);
        let own = d_s != a.safe_distance || d_d != a.detection_distance;
        if own {
            v.positive(&format!("{key}.safe_distance"), d_s, "d_s (m)");
            v.positive(&format!("{key}.detection_distance"), d_d, "d_d (m)");
            if d_s.is_finite() && d_d.is_finite() && d_s >= d_d {
                v.error(
                    &format!("{key}.safe_distance"),
                    format!("d_s = {d_s} m of `{name}` must be smaller than its d_d = {d_d} m"),
                );
            }
            if circle
                && r.footprint_radius.is_finite()
                && d_s.is_finite()
                && r.footprint_radius > d_s
                && d_s != a.safe_distance
            {
                v.warning(
                    &format!("{key}.safe_distance"),
                    format!(
                        "the footprint radius {} m is larger than d_s = {d_s} m of `{name}`: avoidance cannot \
                         prevent contact with it",
                        r.footprint_radius
                    ),
                );
            }
        }
        if !start.iter().all(|c| c.is_finite()) || !d_s.is_finite() {
            continue;
        }
        // from P0, or from the footprint polygon at the initial heading
        let (l, collide) = match &body {
            Some(b) => (b.distance_to(&o.shape(), [0.0; 2]).l, 0.0),
            None => (o.shape().distance(start), r.footprint_radius),
        };
        if !l.is_finite() {
            continue;
        }
        if l < collide || (body.is_some() && l <= 0.0) {
            let how = if body.is_some() {
                "under the footprint".to_string()
            } else if l <= 0.0 {
                "inside it".to_string()
            } else {
                format!("{l:.3} m from its surface, less than the footprint radius {} m", r.footprint_radius)
            };
            v.error(
                "robot.initial",
                format!(
                    "the robot starts inside obstacle `{name}` ({key}): P0 = ({}, {}) is {how}\n\
                     move robot.initial.x / robot.initial.y, or the obstacle",
                    start[0], start[1]
                ),
            );
        } else if l <= d_s {
            v.error(
                "robot.initial",
                format!(
                    "the robot starts inside the avoidance region of obstacle `{name}` ({key}): P0 = ({}, {}) is \
                     {l:.3} m from its surface, not more than d_s = {d_s} m, where the potential is not defined \
                     (SPEC S5)\nmove robot.initial.x / robot.initial.y, or make d_s smaller than {l:.3}",
                    start[0], start[1]
                ),
            );
        }
    }
}
