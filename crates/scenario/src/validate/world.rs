//! Validity of the world-side keys: obstacle shapes, references, disturbance terms and
//! sensors (the keys of [`crate::world`], [`crate::reference`], [`crate::disturbance`] and
//! [`crate::sensors`]). Called by [`crate::validate::validate`]; non-finite numbers are
//! reported there once, so these checks look only at finite values.

use wmr_core::geometry::{PolygonError, MAX_VERTICES};

use super::check_table;
use crate::diagnostic::Diagnostic;
use crate::scenario::{DisturbanceTerm, ObstacleCfg, Perception, ReferenceCfg, Scenario, SplineEnd};

/// Largest accepted `sensors.delay_ticks` (the delay ring holds this many measurements).
pub const MAX_DELAY_TICKS: u32 = 1_000_000;

/// Largest accepted `components` of a random disturbance term.
pub const MAX_COMPONENTS: u32 = 4096;

/// Encoder velocity resolution (per wheel, m/s) above which a warning is given.
pub const COARSE_ENCODER: f64 = 0.1;

fn err(out: &mut Vec<Diagnostic>, key: String, msg: String) {
    out.push(Diagnostic::error(key, msg));
}

/// `value > 0` when finite.
fn positive(out: &mut Vec<Diagnostic>, key: String, value: f64, what: &str) {
    if value.is_finite() && value <= 0.0 {
        err(out, key, format!("{what} must be positive, got {value}"));
    }
}

/// Check the world-side keys of a resolved scenario, appending to `out`.
pub fn validate_world(s: &Scenario, out: &mut Vec<Diagnostic>) {
    obstacles(s, out);
    reference(s, out);
    disturbance(s, out);
    sensors(s, out);
}

fn obstacles(s: &Scenario, out: &mut Vec<Diagnostic>) {
    for (i, o) in s.obstacles.iter().enumerate() {
        let key = format!("obstacles[{i}]");
        let name = o.name();
        match o {
            ObstacleCfg::Circle { .. } => {}
            ObstacleCfg::Polygon { vertices, .. } => {
                if vertices.iter().flatten().all(|v| v.is_finite()) {
                    if let Err(e) = o.try_shape() {
                        let hint = match e {
                            PolygonError::TooFewVertices | PolygonError::TooManyVertices => {
                                format!(" (got {}; 3 to {MAX_VERTICES} `[x, y]` pairs)", vertices.len())
                            }
                            PolygonError::NotConvex(_) => {
                                "; give the vertices in order around the boundary, or split a non-convex shape \
                                 into several convex polygons"
                                    .to_string()
                            }
                            _ => String::new(),
                        };
                        err(out, format!("{key}.vertices"), format!("polygon `{name}`: {e}{hint}"));
                    }
                }
            }
            ObstacleCfg::Rectangle { size, .. } => {
                for (j, what) in ["width", "height"].iter().enumerate() {
                    positive(out, format!("{key}.size"), size[j], &format!("the {what} of rectangle `{name}` (m)"));
                }
            }
            ObstacleCfg::Segment { start, end, thickness, .. } => {
                if thickness.is_finite() && *thickness < 0.0 {
                    err(
                        out,
                        format!("{key}.thickness"),
                        format!("the thickness of segment `{name}` must not be negative, got {thickness} m"),
                    );
                }
                if start == end {
                    out.push(Diagnostic::warning(
                        format!("{key}.end"),
                        format!(
                            "segment `{name}` has its start equal to its end: it is a disc of diameter {thickness} m"
                        ),
                    ));
                }
            }
        }
        if let Some(p) = o.turn_back_every() {
            positive(out, format!("{key}.turn_back_every"), p, &format!("the turn-back period of `{name}` (s)"));
            if o.velocity() == [0.0; 2] {
                err(out, format!("{key}.turn_back_every"), format!("`{name}` turns back but has no `velocity`"));
            }
        }
        if let Some(range) = s.sensors.detection_range {
            let (_, d_d) = o.radii(&s.avoidance);
            if range.is_finite() && range > 0.0 && range < d_d {
                out.push(Diagnostic::warning(
                    "sensors.detection_range",
                    format!(
                        "the detection range {range} m is smaller than d_d = {d_d} m of `{name}` ({key}): its repulsion \
                         will switch on abruptly when it is detected, already inside its detection region"
                    ),
                ));
            }
        }
    }
}

fn reference(s: &Scenario, out: &mut Vec<Diagnostic>) {
    match &s.reference {
        ReferenceCfg::Line { .. } => {}
        ReferenceCfg::Goal { tolerance, speed_limit, .. } => {
            positive(out, "reference.tolerance".into(), *tolerance, "the goal tolerance (m)");
            positive(out, "reference.speed_limit".into(), *speed_limit, "the speed limit (m/s)");
        }
        ReferenceCfg::Circle { radius, .. } => {
            positive(out, "reference.radius".into(), *radius, "the circle's radius (m)")
        }
        ReferenceCfg::Lemniscate { half_width, half_height, period, .. } => {
            positive(out, "reference.half_width".into(), *half_width, "the half-width (m)");
            positive(out, "reference.half_height".into(), *half_height, "the half-height (m)");
            positive(out, "reference.period".into(), *period, "the period (s)");
        }
        ReferenceCfg::Sinusoid { wavelength, .. } => {
            positive(out, "reference.wavelength".into(), *wavelength, "the wavelength (m)")
        }
        ReferenceCfg::Waypoints { points, end_condition, start_velocity, end_velocity } => {
            if points.len() < 2 {
                err(
                    out,
                    "reference.points".into(),
                    format!("a spline needs at least two waypoints `[t, x, y]`, got {}", points.len()),
                );
            }
            for (j, w) in points.windows(2).enumerate() {
                if w[0][0].is_finite() && w[1][0].is_finite() && w[1][0] <= w[0][0] {
                    err(
                        out,
                        format!("reference.points[{}]", j + 1),
                        format!(
                            "waypoint times must increase strictly: t = {} s does not come after t = {} s of the waypoint before",
                            w[1][0], w[0][0]
                        ),
                    );
                }
            }
            if *end_condition == SplineEnd::Natural {
                for (k, v) in [("start_velocity", start_velocity), ("end_velocity", end_velocity)] {
                    if v.is_some() {
                        err(
                            out,
                            format!("reference.{k}"),
                            format!("`{k}` is only used with end_condition = \"clamped\" (a natural spline has zero end accelerations instead)"),
                        );
                    }
                }
            }
        }
    }
}

fn disturbance(s: &Scenario, out: &mut Vec<Diagnostic>) {
    for (chan, terms) in [("v", &s.disturbance.v), ("omega", &s.disturbance.omega)] {
        for (j, t) in terms.iter().enumerate() {
            let key = format!("disturbance.{chan}[{j}]");
            if let DisturbanceTerm::Random { std, min_angular_frequency: lo, max_angular_frequency: hi, components } =
                *t
            {
                if std.is_finite() && std < 0.0 {
                    err(out, format!("{key}.std"), format!("the standard deviation must not be negative, got {std}"));
                }
                if lo.is_finite() && lo < 0.0 {
                    err(out, format!("{key}.min_angular_frequency"), format!("must not be negative, got {lo} rad/s"));
                }
                if lo.is_finite() && hi.is_finite() && hi < lo {
                    err(
                        out,
                        format!("{key}.max_angular_frequency"),
                        format!("the band's upper edge {hi} rad/s is below its lower edge {lo} rad/s"),
                    );
                }
                if components == 0 || components > MAX_COMPONENTS {
                    err(out, format!("{key}.components"), format!("must be 1 to {MAX_COMPONENTS}, got {components}"));
                }
            }
        }
    }
}

fn sensors(s: &Scenario, out: &mut Vec<Diagnostic>) {
    let sn = &s.sensors;
    if let Some(n) = sn.encoder_counts_per_rev {
        if n == 0 {
            err(out, "sensors.encoder_counts_per_rev".into(), "must be at least 1 count per revolution".into());
        } else {
            let r = s.nominal.wheel_radius.unwrap_or(s.robot.wheel_radius);
            let res = std::f64::consts::TAU * r / (f64::from(n) * s.simulation.step);
            if res.is_finite() && res > COARSE_ENCODER {
                out.push(Diagnostic::warning(
                    "sensors.encoder_counts_per_rev",
                    format!(
                        "with {n} counts per revolution and a {} s step a wheel's speed is measured in steps of \
                         2 pi r / (N Ts) = {res:.3} m/s, coarse for a robot at walking speed; more counts (or a \
                         longer step) give a finer speed",
                        s.simulation.step
                    ),
                ));
            }
        }
    }
    if sn.delay_ticks > MAX_DELAY_TICKS {
        err(out, "sensors.delay_ticks".into(), format!("must be at most {MAX_DELAY_TICKS}, got {}", sn.delay_ticks));
    }
    if let Some(r) = sn.detection_range {
        positive(out, "sensors.detection_range".into(), r, "the detection range (m)");
    }
    if let Some(l) = &sn.lidar {
        check_table("sensors.lidar", l, out);
        if l.range_min.is_finite() && l.range_max.is_finite() && l.range_min >= l.range_max {
            err(
                out,
                "sensors.lidar.range_min".into(),
                format!("must be below `range_max` = {} m, got {} m", l.range_max, l.range_min),
            );
        }
        let step = s.simulation.step;
        if l.rate.is_finite() && l.rate > 0.0 && step > 0.0 && l.rate * step > 1.0 + 1e-9 {
            err(
                out,
                "sensors.lidar.rate".into(),
                format!("{} Hz is more than one scan per control tick ({} s); at most {} Hz", l.rate, step, 1.0 / step),
            );
        }
    }
    if sn.perception == Perception::Lidar && sn.lidar.is_none() {
        err(
            out,
            "sensors.perception".into(),
            "`\"lidar\"` needs a lidar: add a `[sensors.lidar]` table (its defaults are a usual robot's)".into(),
        );
    }
    if let Some(v) = &s.robot.footprint {
        if v.iter().flatten().all(|x| x.is_finite()) {
            match wmr_core::geometry::Polygon::new(v) {
                Err(e) => err(out, "robot.footprint".into(), format!("the footprint polygon: {e}")),
                Ok(p) if wmr_core::Shape::Polygon(p).distance([0.0; 2]) > 0.0 => out.push(Diagnostic::warning(
                    "robot.footprint",
                    "P0, the axle's midpoint, is outside the footprint polygon: is it given in the robot's frame?",
                )),
                Ok(_) => {}
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn diags(toml_text: &str) -> Vec<Diagnostic> {
        let s: Scenario = toml::from_str(toml_text).unwrap();
        let mut out = Vec::new();
        validate_world(&s.resolve(), &mut out);
        out
    }

    fn keys(toml_text: &str) -> Vec<String> {
        diags(toml_text).into_iter().map(|d| d.key).collect()
    }

    #[test]
    fn paper_is_clean() {
        assert!(diags("").is_empty());
    }

    #[test]
    fn bad_obstacles_are_named_by_key() {
        let k = keys(
            r#"
            [[obstacles]]
            kind = "polygon"
            vertices = [[0.0, 0.0], [2.0, 0.0], [1.0, 0.5], [2.0, 1.0], [0.0, 1.0]]
            [[obstacles]]
            kind = "polygon"
            vertices = [[0.0, 0.0], [1.0, 0.0]]
            [[obstacles]]
            kind = "rectangle"
            center = [5.0, 5.0]
            size = [0.0, 1.0]
            [[obstacles]]
            kind = "segment"
            start = [0.0, 5.0]
            end = [1.0, 5.0]
            thickness = -0.1
            "#,
        );
        assert_eq!(
            k,
            ["obstacles[0].vertices", "obstacles[1].vertices", "obstacles[2].size", "obstacles[3].thickness"]
        );
        let d = diags(
            r#"
            [[obstacles]]
            kind = "polygon"
            name = "arrow"
            vertices = [[0.0, 0.0], [2.0, 0.0], [1.0, 0.5], [2.0, 1.0], [0.0, 1.0]]
            "#,
        );
        assert!(d[0].message.contains("`arrow`") && d[0].message.contains("not convex"), "{}", d[0].message);
    }

    #[test]
    fn bad_references() {
        assert_eq!(
            keys("[reference]\nkind = \"circle\"\ncenter = [0.0, 0.0]\nradius = 0.0\nspeed = 0.2"),
            ["reference.radius"]
        );
        assert_eq!(
            keys("[reference]\nkind = \"waypoints\"\npoints = [[0.0, 0.0, 0.0], [5.0, 1.0, 1.0], [5.0, 2.0, 1.0]]"),
            ["reference.points[2]"]
        );
        assert_eq!(keys("[reference]\nkind = \"waypoints\"\npoints = [[0.0, 0.0, 0.0]]"), ["reference.points"]);
        assert_eq!(
            keys(
                "[reference]\nkind = \"waypoints\"\nend_condition = \"natural\"\nstart_velocity = [0.1, 0.0]\n\
                 points = [[0.0, 0.0, 0.0], [5.0, 1.0, 1.0]]"
            ),
            ["reference.start_velocity"]
        );
        assert_eq!(
            keys(
                "[reference]\nkind = \"lemniscate\"\ncenter = [0.0, 0.0]\nhalf_width = 1.0\nhalf_height = -1.0\nperiod = 0.0"
            ),
            ["reference.half_height", "reference.period"]
        );
    }

    #[test]
    fn bad_disturbances_and_sensors() {
        let k = keys(
            r#"
            [[disturbance.omega]]
            kind = "random"
            std = -1.0
            min_angular_frequency = 5.0
            max_angular_frequency = 1.0
            components = 0
            [sensors]
            encoder_counts_per_rev = 0
            detection_range = -1.0
            delay_ticks = 2000000
            "#,
        );
        assert_eq!(
            k,
            [
                "disturbance.omega[0].std",
                "disturbance.omega[0].max_angular_frequency",
                "disturbance.omega[0].components",
                "sensors.encoder_counts_per_rev",
                "sensors.delay_ticks",
                "sensors.detection_range"
            ]
        );
        // coarse encoders and a short range are warnings
        let d = diags("[sensors]\nencoder_counts_per_rev = 1024\ndetection_range = 0.4");
        assert_eq!(d.len(), 2);
        assert!(d.iter().all(|d| d.severity == crate::diagnostic::Severity::Warning));
    }
}
