//! Physical and geometric validity of a resolved scenario: every finding at once, each naming
//! its key.

use crate::load::Diagnostic;
use crate::scenario::{DisturbanceTerm, ObstacleCfg, Scenario};

/// Largest number of obstacles accepted unless `simulation.max_obstacles` says otherwise.
pub const MAX_OBSTACLES: usize = 10_000;

/// Check a resolved scenario. Returns errors and warnings (empty when all is well).
pub fn validate(s: &Scenario) -> Vec<Diagnostic> {
    let mut d = Vec::new();
    let mut positive = |key: &str, v: f64, what: &str| {
        if !v.is_finite() {
            d.push(Diagnostic::error(key, format!("{what} must be a finite number, got {v}")));
        } else if v <= 0.0 {
            d.push(Diagnostic::error(key, format!("{what} must be positive, got {v}")));
        }
    };
    let sim = &s.simulation;
    positive("simulation.duration", sim.duration, "the duration (s)");
    positive("simulation.step", sim.step, "the step (s)");
    let r = &s.robot;
    positive("robot.mass", r.mass, "the mass (kg)");
    positive("robot.inertia", r.inertia, "the moment of inertia (kg m^2)");
    positive("robot.half_track", r.half_track, "the half track (m)");
    positive("robot.wheel_radius", r.wheel_radius, "the wheel radius (m)");
    positive("robot.footprint_radius", r.footprint_radius, "the footprint radius (m)");
    positive("avoidance.safe_distance", s.avoidance.safe_distance, "d_s (m)");
    positive("avoidance.detection_distance", s.avoidance.detection_distance, "d_d (m)");
    if let Some(t) = r.torque_limit {
        positive("robot.torque_limit", t, "the torque limit (N m)");
    }
    let n = &s.nominal;
    for (key, v) in [
        ("nominal.mass", n.mass),
        ("nominal.inertia", n.inertia),
        ("nominal.half_track", n.half_track),
        ("nominal.wheel_radius", n.wheel_radius),
    ] {
        if let Some(v) = v {
            positive(key, v, "a nominal parameter");
        }
    }
    let k = &s.controller.kinematic;
    positive("controller.kinematic.k1", k.k1, "k1 (1/s)");
    positive("controller.kinematic.k2", k.k2, "k2 (1/s)");
    positive("controller.eso.k3", s.controller.eso.k3, "k3");
    positive("controller.eso.delta", s.controller.eso.delta, "the fal band delta");
    positive("observer.beta01", s.observer.beta01, "beta01 (1/s)");
    positive("observer.beta02", s.observer.beta02, "beta02");
    positive("observer.delta", s.observer.delta, "the fal band delta");
    positive(
        "controller.pd.filter_time_constant",
        s.controller.pd.filter_time_constant,
        "the filter time constant (s)",
    );

    let mut errors = |key: &str, msg: String| d.push(Diagnostic::error(key, msg));
    for (key, v) in [
        ("robot.com_offset", r.com_offset),
        ("robot.initial.x", r.initial.x),
        ("robot.initial.y", r.initial.y),
        ("robot.initial.heading_deg", r.initial.heading_deg),
        ("robot.initial.v", r.initial.v),
        ("robot.initial.omega", r.initial.omega),
        ("controller.kinematic.sigma", k.sigma),
        ("controller.kinematic.potential_gain", k.potential_gain),
        ("controller.pd.kp", s.controller.pd.kp),
        ("controller.pd.kd", s.controller.pd.kd),
        ("friction.viscous_v", s.friction.viscous_v),
        ("friction.coulomb_v", s.friction.coulomb_v),
        ("friction.viscous_omega", s.friction.viscous_omega),
        ("friction.coulomb_omega", s.friction.coulomb_omega),
        ("sensors.noise_std_xy", s.sensors.noise_std_xy),
        ("sensors.noise_std_heading", s.sensors.noise_std_heading),
        ("sensors.noise_std_v", s.sensors.noise_std_v),
        ("sensors.noise_std_omega", s.sensors.noise_std_omega),
    ] {
        if !v.is_finite() {
            errors(key, format!("must be a finite number, got {v}"));
        }
    }
    for (key, v) in [
        ("sensors.noise_std_xy", s.sensors.noise_std_xy),
        ("sensors.noise_std_heading", s.sensors.noise_std_heading),
        ("sensors.noise_std_v", s.sensors.noise_std_v),
        ("sensors.noise_std_omega", s.sensors.noise_std_omega),
        ("friction.viscous_v", s.friction.viscous_v),
        ("friction.coulomb_v", s.friction.coulomb_v),
        ("friction.viscous_omega", s.friction.viscous_omega),
        ("friction.coulomb_omega", s.friction.coulomb_omega),
    ] {
        if v < 0.0 {
            errors(key, format!("must not be negative, got {v}"));
        }
    }
    for (key, v) in [("observer.alpha", s.observer.alpha), ("controller.eso.alpha", s.controller.eso.alpha)] {
        if !(v > 0.0 && v <= 1.0) {
            errors(key, format!("the fal exponent must be in (0, 1], got {v}"));
        }
    }
    if r.mass > 0.0 && r.inertia > 0.0 && r.inertia < r.mass * r.com_offset * r.com_offset {
        errors(
            "robot.inertia",
            format!(
                "the inertia about P0 ({}) is less than m d^2 = {} kg m^2; it must contain the centre-of-mass term",
                r.inertia,
                r.mass * r.com_offset * r.com_offset
            ),
        );
    }
    if sim.duration > 0.0 && sim.step > 0.0 {
        let n = sim.duration / sim.step;
        if (n - n.round()).abs() > 1e-9 * n.max(1.0) {
            errors(
                "simulation.step",
                format!("the step {} s does not divide the duration {} s", sim.step, sim.duration),
            );
        } else if n.round() as u64 > sim.max_ticks {
            errors(
                "simulation.duration",
                format!(
                    "{} ticks exceed simulation.max_ticks = {}; raise max_ticks (e.g. --set simulation.max_ticks={}) if this is intended",
                    n.round() as u64,
                    sim.max_ticks,
                    n.round() as u64
                ),
            );
        }
    }
    if sim.log_every == 0 {
        errors("simulation.log_every", "must be at least 1".into());
    }
    if s.avoidance.safe_distance >= s.avoidance.detection_distance {
        errors("avoidance.safe_distance", "d_s must be smaller than d_d (avoidance.detection_distance)".into());
    }
    for (i, term) in s.disturbance.v.iter().chain(&s.disturbance.omega).enumerate() {
        let (chan, j) = if i < s.disturbance.v.len() { ("v", i) } else { ("omega", i - s.disturbance.v.len()) };
        let vals: Vec<f64> = match *term {
            DisturbanceTerm::Constant { value } => vec![value],
            DisturbanceTerm::Sine { amplitude, angular_frequency, phase } => vec![amplitude, angular_frequency, phase],
            DisturbanceTerm::Step { time, value } => vec![time, value],
        };
        if vals.iter().any(|v| !v.is_finite()) {
            errors(&format!("disturbance.{chan}[{j}]"), "every number must be finite".into());
        }
    }
    if s.obstacles.len() > MAX_OBSTACLES {
        errors("obstacles", format!("{} obstacles exceed the limit of {MAX_OBSTACLES}", s.obstacles.len()));
    }
    let mut warnings = Vec::new();
    let start = [r.initial.x, r.initial.y];
    for (i, o) in s.obstacles.iter().enumerate() {
        let key = format!("obstacles[{i}]");
        let (d_s, d_d) = o.radii(&s.avoidance);
        match o {
            ObstacleCfg::Circle { center, radius, .. } => {
                if !(center[0].is_finite() && center[1].is_finite()) {
                    errors(&format!("{key}.center"), "the centre must be finite".into());
                }
                if !radius.is_finite() || *radius < 0.0 {
                    errors(
                        &format!("{key}.radius"),
                        format!("the radius must be finite and not negative, got {radius}"),
                    );
                }
            }
        }
        if !(d_s > 0.0 && d_s < d_d && d_d.is_finite()) {
            errors(&format!("{key}.safe_distance"), format!("needs 0 < d_s < d_d, got d_s = {d_s}, d_d = {d_d}"));
        }
        if start.iter().all(|v| v.is_finite()) {
            let l = o.shape().distance(start);
            if l < r.footprint_radius {
                errors(
                    "robot.initial",
                    format!(
                        "the robot starts inside `{}` (surface distance {l:.3} m < footprint {} m)",
                        o.name(),
                        r.footprint_radius
                    ),
                );
            } else if l <= d_s {
                errors("robot.initial", format!("the robot starts inside the avoidance region of `{}` (surface distance {l:.3} m <= d_s = {d_s} m)", o.name()));
            }
        }
        if r.footprint_radius > d_s {
            warnings.push(Diagnostic::warning(
                key.clone(),
                format!(
                    "the footprint radius {} m is larger than d_s = {d_s} m of `{}`: avoidance cannot prevent contact",
                    r.footprint_radius,
                    o.name()
                ),
            ));
        }
    }
    d.extend(warnings);
    d
}
