//! The topics of a recording. `docs/recordings.md` lists them with what each panel shows.

/// World to robot (`foxglove.FrameTransform`), every recorded tick.
pub const TF: &str = "/wmr/tf";
/// World to each moving obstacle (`foxglove.FrameTransforms`), every recorded tick; only in
/// scenarios with a moving obstacle.
pub const OBSTACLES_TF: &str = "/wmr/obstacles/tf";
/// The robot's true pose (`foxglove.PoseInFrame`, frame `world`), every recorded tick.
pub const ROBOT_POSE: &str = "/wmr/robot/pose";
/// The reference sample `(x_ref, y_ref, theta_ref)` (`foxglove.PoseInFrame`), every recorded tick.
pub const REFERENCE_POSE: &str = "/wmr/reference/pose";
/// The robot's footprint, heading arrow and wheels (`foxglove.SceneUpdate`, frame `robot`), once.
pub const ROBOT_FOOTPRINT: &str = "/wmr/robot/footprint";
/// The whole path P0 drove (`foxglove.SceneUpdate`), once, stamped at the start.
pub const ROBOT_PATH: &str = "/wmr/robot/path";
/// The whole reference path (`foxglove.SceneUpdate`), once, stamped at the start.
pub const REFERENCE_PATH: &str = "/wmr/reference/path";
/// The obstacles' bodies and names (`foxglove.SceneUpdate`), once.
pub const OBSTACLES: &str = "/wmr/obstacles";
/// The avoidance regions `L <= d_s` (`foxglove.SceneUpdate`, translucent), once.
pub const AVOIDANCE: &str = "/wmr/obstacles/avoidance";
/// The lidar's scans (`foxglove.LaserScan`, frame `world`, the sensor's true pose at the scan),
/// every scan; only in scenarios with a lidar (`[sensors.lidar]`).
pub const SCAN: &str = "/wmr/scan";
/// The controller's local map (`foxglove.Grid`, frame `world`), at [`crate::BELIEF_RATE`]; only
/// when the controller sees through the lidar (`sensors.perception = "lidar"`).
pub const CONTROLLER_MAP: &str = "/wmr/controller/map";
/// The path the controller's planner follows (`foxglove.SceneUpdate`, one line strip replaced
/// at each message), at [`crate::BELIEF_RATE`], with the map.
pub const CONTROLLER_PATH: &str = "/wmr/controller/path";
/// The detection regions `L < d_d` (`foxglove.SceneUpdate`, translucent), once.
pub const DETECTION: &str = "/wmr/obstacles/detection";

/// One field of a group topic: a numeric column of `trajectory.csv`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Field {
    /// The column of `trajectory.csv` (SPEC S11), as in [`wmr_sim::COLUMNS`]; also the field's
    /// name in the message.
    pub column: &'static str,
    /// The SI unit of the values (`1`: dimensionless).
    pub unit: &'static str,
}

/// A topic whose messages are one JSON object of several columns of `trajectory.csv`, grouped
/// by meaning: each field is a number (or `null` where the CSV has `inf` or `NaN`), so that
/// Foxglove and Lichtblick plot `/wmr/error.e_x` as one series.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Group {
    /// The topic.
    pub topic: &'static str,
    /// The name of its schema (and of the file `schemas/wmr/<name>.json`).
    pub schema_name: &'static str,
    /// The JSON schema (committed in `schemas/wmr/`).
    pub schema: &'static str,
    /// The fields, in the order the messages print them.
    pub fields: &'static [Field],
}

const fn f(column: &'static str, unit: &'static str) -> Field {
    Field { column, unit }
}

/// Every column of `trajectory.csv` but `t` (the messages' log time), each in exactly one
/// group, as the topics of a recording in this order.
pub const GROUPS: [Group; 8] = [
    Group {
        topic: "/wmr/state",
        schema_name: "wmr.State",
        schema: include_str!("../schemas/wmr/wmr.State.json"),
        fields: &[f("x", "m"), f("y", "m"), f("theta", "rad"), f("v", "m/s"), f("omega", "rad/s")],
    },
    Group {
        topic: "/wmr/reference",
        schema_name: "wmr.Reference",
        schema: include_str!("../schemas/wmr/wmr.Reference.json"),
        fields: &[f("x_ref", "m"), f("y_ref", "m"), f("theta_ref", "rad")],
    },
    Group {
        topic: "/wmr/error",
        schema_name: "wmr.Error",
        schema: include_str!("../schemas/wmr/wmr.Error.json"),
        fields: &[f("e_x", "m"), f("e_y", "m"), f("e_theta", "rad"), f("e_heading", "rad")],
    },
    Group {
        topic: "/wmr/command",
        schema_name: "wmr.Command",
        schema: include_str!("../schemas/wmr/wmr.Command.json"),
        fields: &[f("v_r", "m/s"), f("omega_r", "rad/s")],
    },
    Group {
        topic: "/wmr/torque",
        schema_name: "wmr.Torque",
        schema: include_str!("../schemas/wmr/wmr.Torque.json"),
        fields: &[f("tau_r", "N m"), f("tau_l", "N m")],
    },
    Group {
        topic: "/wmr/observer",
        schema_name: "wmr.Observer",
        schema: include_str!("../schemas/wmr/wmr.Observer.json"),
        fields: &[f("eso_v", "m/s"), f("eso_omega", "rad/s"), f("eso_f_v", "m/s^2"), f("eso_f_omega", "rad/s^2")],
    },
    Group {
        topic: "/wmr/lumped",
        schema_name: "wmr.Lumped",
        schema: include_str!("../schemas/wmr/wmr.Lumped.json"),
        fields: &[f("f_v", "m/s^2"), f("f_omega", "rad/s^2")],
    },
    Group {
        topic: "/wmr/avoidance",
        schema_name: "wmr.Avoidance",
        schema: include_str!("../schemas/wmr/wmr.Avoidance.json"),
        fields: &[f("clearance", "m"), f("distance", "m"), f("potential", "1")],
    },
];

/// The index in [`wmr_sim::COLUMNS`] (and in `Row::values`) of `column`.
pub fn column_index(column: &str) -> Option<usize> {
    wmr_sim::COLUMNS.iter().position(|c| *c == column)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn groups_hold_every_column_but_t_once() {
        let mut columns: Vec<&str> = GROUPS.iter().flat_map(|g| g.fields.iter().map(|f| f.column)).collect();
        assert_eq!(columns.len(), 25);
        columns.sort_unstable();
        let mut want = wmr_sim::COLUMNS[1..].to_vec();
        want.sort_unstable();
        assert_eq!(columns, want);
    }

    #[test]
    fn each_committed_schema_describes_its_group() {
        for g in GROUPS {
            let s: serde_json::Value = serde_json::from_str(g.schema).unwrap();
            assert_eq!(s["title"], g.schema_name);
            assert_eq!(s["type"], "object");
            assert_eq!(s["additionalProperties"], false, "{}", g.schema_name);
            let props = s["properties"].as_object().unwrap();
            let names: Vec<&str> = props.keys().map(String::as_str).collect();
            let mut fields: Vec<&str> = g.fields.iter().map(|f| f.column).collect();
            let required: Vec<&str> = s["required"].as_array().unwrap().iter().map(|r| r.as_str().unwrap()).collect();
            assert_eq!(required, fields, "{}: every field is required, in order", g.schema_name);
            fields.sort_unstable();
            let mut names_sorted = names.clone();
            names_sorted.sort_unstable();
            assert_eq!(names_sorted, fields, "{}", g.schema_name);
            for field in g.fields {
                let p = &props[field.column];
                assert_eq!(p["type"], serde_json::json!(["number", "null"]), "{}.{}", g.schema_name, field.column);
                let d = p["description"].as_str().unwrap();
                let unit = if field.unit == "1" { "dimensionless" } else { field.unit };
                assert!(d.contains(unit), "{}.{}: the description names the unit {unit}", g.schema_name, field.column);
            }
            assert!(g.topic.starts_with("/wmr/"));
        }
    }
}
