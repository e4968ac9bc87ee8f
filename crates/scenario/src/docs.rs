//! The rows `docs/scenario.md` shows for the parameter tables: made from each table's own
//! declaration (`wmr_core::params`), so that a key added to a table is documented by the same
//! edit. `tests/scenario_docs.rs` checks that the document holds exactly these rows, and
//! rewrites them with `WMR_BLESS=1`.

use serde::Serialize;
use wmr_core::controller::{ComputedTorqueParams, EsoLawParams, LadrcParams, PdParams};
use wmr_core::dwa::DwaParams;
use wmr_core::params::{Field, Params};
use wmr_core::safety::SafetyParams;
use wmr_core::velocity::VelocityParams;
use wmr_core::{EsoParams, Friction, KanayamaParams, KinematicParams};
use wmr_nav::{DetourParams, LocalMapParams};

use crate::scenario::{LidarParams, WheelLoopParams};

/// Every parameter table of a scenario: its dotted path and its rows.
pub fn tables() -> Vec<(&'static str, String)> {
    vec![
        ("robot.wheel_loop", rows::<WheelLoopParams>("robot.wheel_loop")),
        ("friction", rows::<Friction>("friction")),
        ("observer", rows::<EsoParams>("observer")),
        ("controller.kinematic", rows::<KinematicParams>("controller.kinematic")),
        ("controller.kanayama", rows::<KanayamaParams>("controller.kanayama")),
        ("controller.eso", rows::<EsoLawParams>("controller.eso")),
        ("controller.pd", rows::<PdParams>("controller.pd")),
        ("controller.ladrc", rows::<LadrcParams>("controller.ladrc")),
        ("controller.computed_torque", rows::<ComputedTorqueParams>("controller.computed_torque")),
        ("controller.safety", rows::<SafetyParams>("controller.safety")),
        ("controller.detour", rows::<DetourParams>("controller.detour")),
        ("controller.dwa", rows::<DwaParams>("controller.dwa")),
        ("controller.local_map", rows::<LocalMapParams>("controller.local_map")),
        ("controller.velocity", rows::<VelocityParams>("controller.velocity")),
        ("sensors.lidar", rows::<LidarParams>("sensors.lidar")),
    ]
}

/// The Markdown table of `P` at the dotted path `prefix`: a header, then per field its key,
/// unit, default, valid values and meaning.
pub fn rows<P: Params + Serialize>(prefix: &str) -> String {
    let defaults = toml::Value::try_from(P::default()).ok();
    let mut out = String::from("| key | unit | default | valid | meaning |\n|---|---|---|---|---|\n");
    for f in P::FIELDS {
        let value = defaults.as_ref().and_then(|d| d.get(f.key));
        let path = format!("{prefix}.{}", f.key);
        out.push_str(&format!(
            "| `{path}` | {} | {} | {} | {} |\n",
            f.unit,
            default_text(value),
            valid_text(f, value, &path),
            f.meaning().to_string().replace('|', "\\|")
        ));
    }
    out
}

fn default_text(v: Option<&toml::Value>) -> String {
    match v {
        None => "absent".into(),
        Some(toml::Value::Float(x)) if x.fract() == 0.0 && x.abs() < 1e15 => format!("{}", *x as i64),
        Some(toml::Value::Float(x)) => format!("{x}"),
        Some(toml::Value::String(s)) => format!("`\"{s}\"`"),
        Some(toml::Value::Integer(i)) => format!("{i}"),
        Some(v) => format!("`{v}`"),
    }
}

fn valid_text(f: &Field, v: Option<&toml::Value>, path: &str) -> String {
    match v {
        Some(toml::Value::Boolean(_)) => "boolean".into(),
        Some(toml::Value::String(_)) => crate::load::known_keys()
            .iter()
            .find(|k| k.path == path)
            .map(|k| k.values.iter().map(|v| format!("`\"{v}\"`")).collect::<Vec<_>>().join(", "))
            .unwrap_or_default(),
        Some(toml::Value::Integer(_)) => format!("integer {}", f.valid),
        None => format!("absent, or {}", f.valid),
        _ => f.valid.to_string(),
    }
}
