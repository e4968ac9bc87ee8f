//! Validity of the control-law keys beyond the paper (`docs/laws.md`): the enhanced kinematic
//! options, the Kanayama, LADRC and computed-torque gains. Finiteness of every number is
//! checked elsewhere ([`crate::validate`]); here, signs, ranges and discrete-time stability.

use crate::load::Diagnostic;
use crate::scenario::{KinematicLawKind, LawKind, Scenario};

/// Append the findings about the control-law keys of `s` to `out`.
pub fn validate_laws(s: &Scenario, out: &mut Vec<Diagnostic>) {
    let c = &s.controller;
    let k = &c.kinematic;
    let ts = s.simulation.step;
    let mut err = |key: &str, msg: String| out.push(Diagnostic::error(key, msg));
    let bad = |v: f64| !v.is_finite();
    if !bad(k.circulation_gain) && k.circulation_gain < 0.0 {
        err(
            "controller.kinematic.circulation_gain",
            format!("the circulation gain (dimensionless) must not be negative, got {}", k.circulation_gain),
        );
    }
    if !bad(k.heading_epsilon) && k.heading_epsilon < 0.0 {
        err(
            "controller.kinematic.heading_epsilon",
            format!("the heading regularisation speed (m/s) must not be negative (0 = off), got {}", k.heading_epsilon),
        );
    }
    for (key, v, what) in [
        (
            "controller.kinematic.lead_speed_fraction",
            k.lead_speed_fraction,
            "the lead limit (fraction of the reference speed)",
        ),
        ("controller.kinematic.circulation_speed", k.circulation_speed, "the circulation speed cap (m/s)"),
        ("controller.kinematic.circulation_ramp", k.circulation_ramp, "the circulation ramp (a potential value)"),
        ("controller.kinematic.heading_rate_limit", k.heading_rate_limit, "the heading-rate limit (rad/s)"),
    ] {
        if let Some(v) = v {
            if !bad(v) && v <= 0.0 {
                err(key, format!("{what} must be positive (leave the key out for no limit), got {v}"));
            }
        }
    }
    if c.kinematic_law == KinematicLawKind::Kanayama {
        for (key, v, what) in [
            ("controller.kanayama.kx", c.kanayama.kx, "Kx (1/s)"),
            ("controller.kanayama.ky", c.kanayama.ky, "Ky (1/m^2)"),
            ("controller.kanayama.ktheta", c.kanayama.ktheta, "Ktheta (1/m)"),
        ] {
            if !bad(v) && v <= 0.0 {
                err(key, format!("the Kanayama gain {what} must be positive, got {v}"));
            }
        }
    }
    let mut pos_rate = |key: &str, v: f64, what: &str, law: bool| {
        if !law || bad(v) {
            return;
        }
        if v <= 0.0 {
            out.push(Diagnostic::error(key, format!("{what} must be positive, got {v}")));
        } else if ts > 0.0 && v * ts >= 2.0 {
            out.push(Diagnostic::error(
                key,
                format!(
                    "{what} = {v} times the step {ts} s is {:.3}, at least 2: the discrete loop is unstable; lower it below {:.1}",
                    v * ts,
                    2.0 / ts
                ),
            ));
        } else if ts > 0.0 && v * ts > 0.5 {
            out.push(Diagnostic::warning(
                key,
                format!(
                    "{what} = {v} is large for the step {ts} s (product {:.3} > 0.5): expect sampling effects",
                    v * ts
                ),
            ));
        }
    };
    let ladrc = c.law == LawKind::Ladrc;
    pos_rate(
        "controller.ladrc.observer_bandwidth",
        c.ladrc.observer_bandwidth,
        "the observer bandwidth w_o (rad/s)",
        ladrc,
    );
    pos_rate(
        "controller.ladrc.controller_bandwidth",
        c.ladrc.controller_bandwidth,
        "the controller bandwidth w_c (rad/s)",
        ladrc,
    );
    pos_rate(
        "controller.computed_torque.k4",
        c.computed_torque.k4,
        "the velocity gain K4 (1/s)",
        c.law == LawKind::ComputedTorque,
    );
    if ladrc {
        let (wo, wc) = (c.ladrc.observer_bandwidth, c.ladrc.controller_bandwidth);
        if wo > 0.0 && wc > 0.0 && wo < wc {
            out.push(Diagnostic::warning(
                "controller.ladrc.observer_bandwidth",
                format!("the observer bandwidth {wo} rad/s is below the controller bandwidth {wc} rad/s; Gao suggests w_o = 3 to 10 w_c"),
            ));
        }
    }
    if let Some(v) = k.repulsion_limit {
        if !bad(v) && v <= 0.0 {
            out.push(Diagnostic::error(
                "controller.kinematic.repulsion_limit",
                format!("the bound on the avoidance speed (m/s) must be positive (leave the key out for the safeguard), got {v}"),
            ));
        }
    }
    if let Some(sf) = &c.safety {
        let positive = [
            ("alpha", sf.alpha, "the barrier gain alpha (1/s)"),
            ("brake_decel", sf.brake_decel, "the braking deceleration (m/s^2)"),
            ("speed_limit", sf.speed_limit, "the speed limit (m/s)"),
            ("turn_rate_limit", sf.turn_rate_limit, "the turn-rate limit (rad/s)"),
            ("range", sf.range, "the safety range (m)"),
        ];
        for (key, v, what) in positive {
            if !bad(v) && v <= 0.0 {
                out.push(Diagnostic::error(
                    format!("controller.safety.{key}"),
                    format!("{what} must be positive, got {v}"),
                ));
            }
        }
        if !bad(sf.margin) && sf.margin < 0.0 {
            out.push(Diagnostic::error(
                "controller.safety.margin",
                format!("the margin (m) must not be negative, got {}", sf.margin),
            ));
        }
        if !(bad(sf.brake_fraction) || sf.brake_fraction > 0.0 && sf.brake_fraction <= 1.0) {
            out.push(Diagnostic::error(
                "controller.safety.brake_fraction",
                format!("the braking fraction must be in (0, 1], got {}", sf.brake_fraction),
            ));
        }
        if !bad(sf.turn_reserve) && !(0.0..1.0).contains(&sf.turn_reserve) {
            out.push(Diagnostic::error(
                "controller.safety.turn_reserve",
                format!("the turn reserve must be in [0, 1), got {}", sf.turn_reserve),
            ));
        }
        let d_d = s.avoidance.detection_distance;
        if !bad(sf.range) && sf.range > 0.0 && sf.range < d_d {
            out.push(Diagnostic::warning(
                "controller.safety.range",
                format!(
                    "the safety range {} m is below the detection radius d_d = {d_d} m: obstacles are seen late",
                    sf.range
                ),
            ));
        }
    }
    if let Some(d) = &c.detour {
        let positive = [
            ("resolution", d.resolution),
            ("window_margin", d.window_margin),
            ("clearance", d.clearance),
            ("hard_clearance", d.hard_clearance),
            ("lookahead", d.lookahead),
            ("speed", d.speed),
            ("replan", d.replan),
            ("check", d.check),
            ("release", d.release),
            ("horizon", d.horizon),
        ];
        for (key, v) in positive {
            if !bad(v) && v <= 0.0 {
                out.push(Diagnostic::error(format!("controller.detour.{key}"), format!("must be positive, got {v}")));
            }
        }
        if d.max_cells < 16 {
            out.push(Diagnostic::error(
                "controller.detour.max_cells",
                format!("the planning grid needs at least 16 cells, got {}", d.max_cells),
            ));
        }
        if d.hard_clearance > 0.0 && d.clearance > 0.0 && d.hard_clearance >= d.clearance {
            out.push(Diagnostic::error(
                "controller.detour.hard_clearance",
                format!("must be below `clearance` = {} m, got {} m", d.clearance, d.hard_clearance),
            ));
        }
    }
    if let (KinematicLawKind::Dwa, Some(d)) = (c.kinematic_law, &c.dwa) {
        let positive = [
            ("period", d.period),
            ("window", d.window),
            ("horizon", d.horizon),
            ("rollout_step", d.rollout_step),
            ("max_speed", d.max_speed),
            ("max_turn_rate", d.max_turn_rate),
            ("accel", d.accel),
            ("angular_accel", d.angular_accel),
            ("brake_decel", d.brake_decel),
            ("margin", d.margin),
            ("clear_ref", d.clear_ref),
            ("w_goal", d.w_goal),
            ("w_heading", d.w_heading),
            ("w_clear", d.w_clear),
            ("w_speed", d.w_speed),
        ];
        for (key, v) in positive {
            if !bad(v) && v <= 0.0 {
                out.push(Diagnostic::error(format!("controller.dwa.{key}"), format!("must be positive, got {v}")));
            }
        }
        for (key, v) in [("n_v", d.n_v), ("n_w", d.n_w)] {
            if v == 0 || v > 101 {
                out.push(Diagnostic::error(
                    format!("controller.dwa.{key}"),
                    format!("must be 1 to 101 samples, got {v}"),
                ));
            }
        }
        if d.rollout_step > 0.0 && d.horizon > 0.0 && d.rollout_step > d.horizon {
            out.push(Diagnostic::error(
                "controller.dwa.rollout_step",
                format!("must not exceed the horizon {} s, got {} s", d.horizon, d.rollout_step),
            ));
        } else if d.rollout_step > 0.0 && d.horizon / d.rollout_step > 1000.0 {
            out.push(Diagnostic::error(
                "controller.dwa.rollout_step",
                format!("{} s gives more than 1000 rollout steps over the horizon {} s", d.rollout_step, d.horizon),
            ));
        }
    }
    if k.circulation_gain > 0.0 && c.kinematic_law == KinematicLawKind::Kanayama {
        out.push(Diagnostic::warning(
            "controller.kinematic.circulation_gain",
            "the circulation term belongs to the potential kinematic law; the Kanayama law ignores it".to_string(),
        ));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::load::Severity;

    fn findings(f: impl FnOnce(&mut Scenario)) -> Vec<Diagnostic> {
        let mut s = Scenario::default();
        f(&mut s);
        let mut out = Vec::new();
        validate_laws(&s.resolve(), &mut out);
        out
    }

    #[test]
    fn paper_and_every_preset_are_clean() {
        assert!(findings(|_| ()).is_empty());
        for l in crate::laws::LAWS {
            let d = findings(|s| crate::laws::apply_law(s, l.name).unwrap());
            assert!(d.is_empty(), "{}: {d:?}", l.name);
        }
    }

    #[test]
    fn bad_values_name_their_keys() {
        let d = findings(|s| {
            s.controller.kinematic.circulation_gain = -1.0;
            s.controller.kinematic.lead_speed_fraction = Some(0.0);
            s.controller.law = LawKind::Ladrc;
            s.controller.ladrc.observer_bandwidth = 3000.0;
        });
        let keys: Vec<&str> = d.iter().filter(|d| d.severity == Severity::Error).map(|d| d.key.as_str()).collect();
        assert_eq!(
            keys,
            [
                "controller.kinematic.circulation_gain",
                "controller.kinematic.lead_speed_fraction",
                "controller.ladrc.observer_bandwidth"
            ]
        );
        assert!(d[2].message.contains("unstable"), "{}", d[2].message);
    }

    #[test]
    fn safety_keys_are_checked() {
        let d = findings(|s| {
            crate::laws::apply_law(s, "enhanced").unwrap();
            s.controller.kinematic.repulsion_limit = Some(0.0);
            let sf = s.controller.safety.as_mut().unwrap();
            sf.alpha = -1.0;
            sf.brake_fraction = 1.5;
            sf.turn_reserve = 1.0;
            sf.margin = -0.1;
        });
        let keys: Vec<&str> = d.iter().filter(|d| d.severity == Severity::Error).map(|d| d.key.as_str()).collect();
        assert_eq!(
            keys,
            [
                "controller.kinematic.repulsion_limit",
                "controller.safety.alpha",
                "controller.safety.margin",
                "controller.safety.brake_fraction",
                "controller.safety.turn_reserve"
            ]
        );
    }
}
