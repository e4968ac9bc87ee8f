//! Validity of the control-law keys (`docs/laws.md`): each law table's ranges, declared with
//! the table itself (`wmr_core::params`), and what involves several keys: discrete-time
//! stability against the step, a range against the detection radius, a clearance against
//! another. Finiteness of every number is checked elsewhere ([`super::validate`]).

use super::check_table;
use crate::diagnostic::Diagnostic;
use crate::scenario::{KinematicLawKind, LawKind, Scenario};

/// Append the findings about the control-law keys of `s` to `out`: each law table's own ranges
/// (for the tables of the laws in use), then what involves several keys.
pub fn validate_laws(s: &Scenario, out: &mut Vec<Diagnostic>) {
    let c = &s.controller;
    let k = &c.kinematic;
    let ts = s.simulation.step;
    check_table("controller.kinematic", k, out);
    check_table("controller.eso", &c.eso, out);
    check_table("controller.pd", &c.pd, out);
    check_table("observer", &s.observer, out);
    if c.kinematic_law == KinematicLawKind::Kanayama {
        check_table("controller.kanayama", &c.kanayama, out);
    }
    if c.law == LawKind::Ladrc {
        check_table("controller.ladrc", &c.ladrc, out);
        let l = &c.ladrc;
        rate(
            out,
            ts,
            "controller.ladrc.observer_bandwidth",
            l.observer_bandwidth,
            "the observer bandwidth w_o (rad/s)",
        );
        rate(
            out,
            ts,
            "controller.ladrc.controller_bandwidth",
            l.controller_bandwidth,
            "the controller bandwidth w_c (rad/s)",
        );
        let (wo, wc) = (c.ladrc.observer_bandwidth, c.ladrc.controller_bandwidth);
        if wo > 0.0 && wc > 0.0 && wo < wc {
            out.push(Diagnostic::warning(
                "controller.ladrc.observer_bandwidth",
                format!("the observer bandwidth {wo} rad/s is below the controller bandwidth {wc} rad/s; Gao suggests w_o = 3 to 10 w_c"),
            ));
        }
    }
    if c.law == LawKind::ComputedTorque {
        check_table("controller.computed_torque", &c.computed_torque, out);
        rate(out, ts, "controller.computed_torque.k4", c.computed_torque.k4, "the velocity gain K4 (1/s)");
    }
    if let Some(sf) = &c.safety {
        check_table("controller.safety", sf, out);
        let d_d = s.avoidance.detection_distance;
        if sf.range.is_finite() && sf.range > 0.0 && sf.range < d_d {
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
        check_table("controller.detour", d, out);
        if d.hard_clearance > 0.0 && d.clearance > 0.0 && d.hard_clearance >= d.clearance {
            out.push(Diagnostic::error(
                "controller.detour.hard_clearance",
                format!("must be below `clearance` = {} m, got {} m", d.clearance, d.hard_clearance),
            ));
        }
    }
    if let (KinematicLawKind::Dwa, Some(d)) = (c.kinematic_law, &c.dwa) {
        check_table("controller.dwa", d, out);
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

/// A rate `v` (1/s) of a discrete loop with step `ts` (s): unstable from `v ts = 2` on.
fn rate(out: &mut Vec<Diagnostic>, ts: f64, key: &str, v: f64, what: &str) {
    if !(v > 0.0 && v.is_finite() && ts > 0.0) {
        return;
    }
    if v * ts >= 2.0 {
        out.push(Diagnostic::error(
            key,
            format!(
                "{what} = {v} times the step {ts} s is {:.3}, at least 2: the discrete loop is unstable; lower it below {:.1}",
                v * ts,
                2.0 / ts
            ),
        ));
    } else if v * ts > 0.5 {
        out.push(Diagnostic::warning(
            key,
            format!("{what} = {v} is large for the step {ts} s (product {:.3} > 0.5): expect sampling effects", v * ts),
        ));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::diagnostic::Severity;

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
                "controller.safety.margin",
                "controller.safety.alpha",
                "controller.safety.brake_fraction",
                "controller.safety.turn_reserve"
            ]
        );
    }
}
