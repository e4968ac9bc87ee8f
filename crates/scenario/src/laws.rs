//! Named control-law presets: every law can run on any world (`wmr run WORLD --law NAME`).
//!
//! A preset replaces the scenario's `[controller]` and `[observer]` tables and keeps
//! everything else: the robot and its torque limit, the controller's nominal model (so a
//! mismatch world stays a mismatch world), sensors, reference, obstacles and seeds.
//! `docs/laws.md` gives each law's equations and source.
//!
//! Every baseline that has no obstacle avoidance in its original form gets the S6 one: the
//! potential's gradient added to its position error, with the same gain `g_V` as the
//! `enhanced` law, so that the comparison is about the laws and not about who avoids.
//!
//! ```
//! use wmr_scenario::{laws, load};
//! let mut s = load::from_shipped("paper-mismatch").unwrap();
//! let (mass, obstacles) = (s.robot.mass, s.obstacles.clone());
//! laws::apply_law(&mut s, "enhanced").unwrap();
//! assert_eq!(s.controller.kinematic.heading, wmr_core::HeadingMode::Forward);
//! assert!(s.controller.safety.is_some() && s.controller.detour.is_some());
//! assert_eq!((s.robot.mass, &s.obstacles), (mass, &obstacles));
//! assert!(laws::apply_law(&mut s, "nope").unwrap_err().contains("enhanced"));
//! ```
//!
//! (What each preset achieves on the shipped worlds: `crates/sim/tests/laws.rs`.)

use wmr_core::dwa::DwaParams;
use wmr_core::safety::SafetyParams;
use wmr_core::{EsoParams, HeadingMode, KinematicParams};
use wmr_nav::DetourParams;

use crate::scenario::{ControllerCfg, Drive, KinematicLawKind, LawKind, Scenario};

/// A named law: its name (as given to `--law`) and what it is, in one line.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct LawPreset {
    /// Name, e.g. `enhanced`.
    pub name: &'static str,
    /// One line: the law and its source.
    pub description: &'static str,
}

/// Every preset, in the order of comparison tables.
pub const LAWS: &[LawPreset] = &[
    LawPreset {
        name: "paper",
        description: "the paper's law: literal eq. 12 (reverse, no feed-forward) + nonlinear ESO law eq. 15",
    },
    LawPreset { name: "pd", description: "Table I's PD baseline: the paper's kinematic law + PD on the velocity error, no observer" },
    LawPreset {
        name: "enhanced",
        description: "S6-S8 enhanced: forward, sigma = 1, acceleration feed-forward, circulation, lead limit, smooth heading + ESO",
    },
    LawPreset {
        name: "kanayama",
        description: "Kanayama et al. (1990) tracking law with the S6 potential, nonlinear ESO inner loop",
    },
    LawPreset {
        name: "fierro-lewis",
        description: "Fierro & Lewis (1997/98) backstepping: Kanayama law into computed torque, nominal model, no observer",
    },
    LawPreset {
        name: "ladrc",
        description: "enhanced kinematic law + linear ADRC (Gao 2003): linear ESO, bandwidths w_c = 10, w_o = 40 rad/s",
    },
    LawPreset {
        name: "dwa",
        description: "dynamic window approach (Fox, Burgard & Thrun 1997), DWB-style critics, the detour planner, nonlinear ESO inner loop",
    },
];

/// The names of all presets.
pub fn names() -> Vec<&'static str> {
    LAWS.iter().map(|l| l.name).collect()
}

/// The kinematic gains of the `enhanced` law (also the kinematic law of `ladrc`).
pub fn enhanced_kinematic() -> KinematicParams {
    KinematicParams {
        k1: 0.5,
        heading: HeadingMode::Forward,
        sigma: 1.0,
        potential_gain: ENHANCED_POTENTIAL_GAIN,
        circulation_gain: 8.0,
        circulation_speed: Some(1.0),
        lead_speed_fraction: Some(0.8),
        heading_epsilon: 0.02,
        ..KinematicParams::default()
    }
}

/// Bound on the `enhanced` law's avoidance speed, m/s (`c tanh(q / c)`).
pub const ENHANCED_REPULSION_LIMIT: f64 = 1.0;

/// Potential gain `g_V` of the `enhanced` law, m^2, also given to the baselines.
pub const ENHANCED_POTENTIAL_GAIN: f64 = 0.1;

/// The `[controller]` and `[observer]` tables of the preset `name`, if it exists.
pub fn preset(name: &str) -> Option<(ControllerCfg, EsoParams)> {
    let paper = ControllerCfg::default();
    let observer = EsoParams::default();
    let with_feedforward = |mut c: ControllerCfg| {
        c.eso.accel_feedforward = true;
        c
    };
    let c = match name {
        "paper" => paper,
        "pd" => ControllerCfg { law: LawKind::Pd, ..paper },
        "enhanced" => with_feedforward(ControllerCfg {
            kinematic: KinematicParams { repulsion_limit: Some(ENHANCED_REPULSION_LIMIT), ..enhanced_kinematic() },
            safety: Some(SafetyParams::default()),
            detour: Some(DetourParams::default()),
            ..paper
        }),
        "kanayama" => with_feedforward(ControllerCfg {
            kinematic_law: KinematicLawKind::Kanayama,
            kinematic: KinematicParams { potential_gain: ENHANCED_POTENTIAL_GAIN, ..KinematicParams::default() },
            ..paper
        }),
        "fierro-lewis" => ControllerCfg {
            law: LawKind::ComputedTorque,
            kinematic_law: KinematicLawKind::Kanayama,
            kinematic: KinematicParams { potential_gain: ENHANCED_POTENTIAL_GAIN, ..KinematicParams::default() },
            ..paper
        },
        "ladrc" => ControllerCfg { law: LawKind::Ladrc, kinematic: enhanced_kinematic(), ..paper },
        "dwa" => with_feedforward(ControllerCfg {
            kinematic_law: KinematicLawKind::Dwa,
            dwa: Some(DwaParams::default()),
            detour: Some(DetourParams::default()),
            ..paper
        }),
        _ => return None,
    };
    Some((c, observer))
}

/// Replace the scenario's controller (and observer) with the preset `name`, keeping the rest
/// of the world and `[controller.velocity]` (how a velocity-driven robot is sent the law's
/// output). An unknown name gives a message that lists the names; so does a law that ends in a
/// torque law (`pd`, `fierro-lewis`, `ladrc`) for a velocity-driven robot.
pub fn apply_law(s: &mut Scenario, name: &str) -> Result<(), String> {
    let (c, o) = preset(name).ok_or_else(|| {
        let mut msg = format!("no control law named `{name}`; laws: {}", names().join(", "));
        if let Some(best) = names().into_iter().min_by_key(|n| strsim::levenshtein(n, name)) {
            if strsim::levenshtein(best, name) <= 2 {
                msg.push_str(&format!(" (did you mean `{best}`?)"));
            }
        }
        msg
    })?;
    if s.robot.drive == Drive::Velocity && c.law != LawKind::Eso {
        return Err(format!(
            "the law `{name}` ends in a torque law, and the scenario's robot takes velocity commands \
             (robot.drive = \"velocity\"): no dynamic law runs there; use a law whose inner loop is the \
             ESO (paper, enhanced, kanayama, dwa), whose kinematic law's (v_r, omega_r) is then sent, or \
             --set robot.drive=\"torque\""
        ));
    }
    // the velocity output is the robot's interface, not the law's: it survives the preset
    let velocity = s.controller.velocity;
    s.controller = ControllerCfg { velocity, ..c };
    s.observer = o;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_listed_law_has_a_preset_and_names_are_unique() {
        for l in LAWS {
            assert!(preset(l.name).is_some(), "{}", l.name);
        }
        let mut n = names();
        n.sort_unstable();
        n.dedup();
        assert_eq!(n.len(), LAWS.len());
    }

    #[test]
    fn paper_preset_is_the_paper_controller() {
        let mut s = Scenario::default();
        s.controller.kinematic.k1 = 9.0;
        apply_law(&mut s, "paper").unwrap();
        assert_eq!(s, Scenario::default());
    }

    #[test]
    fn unknown_law_lists_the_names_and_suggests() {
        let mut s = Scenario::default();
        let e = apply_law(&mut s, "enhancd").unwrap_err();
        assert!(e.contains("paper, pd, enhanced, kanayama, fierro-lewis, ladrc"), "{e}");
        assert!(e.contains("did you mean `enhanced`"), "{e}");
    }

    #[test]
    fn apply_law_keeps_the_world() {
        let mut s = Scenario::default();
        s.robot.mass = 15.0;
        s.nominal.mass = Some(10.0);
        s.robot.torque_limit = Some(2.0);
        apply_law(&mut s, "fierro-lewis").unwrap();
        assert_eq!((s.robot.mass, s.nominal.mass, s.robot.torque_limit), (15.0, Some(10.0), Some(2.0)));
        assert_eq!(s.controller.law, LawKind::ComputedTorque);
    }

    #[test]
    fn velocity_drive_keeps_its_output_and_refuses_torque_laws() {
        let mut s = Scenario::default();
        s.robot.drive = Drive::Velocity;
        let plain = wmr_core::velocity::VelocityParams {
            correction: wmr_core::velocity::Correction::Plain,
            ..Default::default()
        };
        s.controller.velocity = Some(plain);
        for law in ["paper", "enhanced", "kanayama", "dwa"] {
            apply_law(&mut s, law).unwrap();
            assert_eq!(s.controller.velocity, Some(plain), "{law}");
        }
        for law in ["pd", "fierro-lewis", "ladrc"] {
            let e = apply_law(&mut s, law).unwrap_err();
            assert!(e.contains(&format!("the law `{law}` ends in a torque law")), "{e}");
            assert_eq!(s.controller.kinematic_law, KinematicLawKind::Dwa, "{law}: left as it was");
        }
    }
}
