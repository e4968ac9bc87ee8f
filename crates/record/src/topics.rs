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
/// The detection regions `L < d_d` (`foxglove.SceneUpdate`, translucent), once.
pub const DETECTION: &str = "/wmr/obstacles/detection";

/// One numeric column of `trajectory.csv` as a topic of `wmr.Scalar` messages (`{"value": x}`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ScalarTopic {
    /// The column of `trajectory.csv` (SPEC S11), as in [`wmr_sim::COLUMNS`].
    pub column: &'static str,
    /// The topic.
    pub topic: &'static str,
    /// The SI unit of the values (`1`: dimensionless).
    pub unit: &'static str,
}

const fn s(column: &'static str, topic: &'static str, unit: &'static str) -> ScalarTopic {
    ScalarTopic { column, topic, unit }
}

/// Every column of `trajectory.csv` but `t` (the messages' log time), in the order of
/// [`wmr_sim::COLUMNS`] (`COLUMNS[i + 1]` is `SCALARS[i].column`).
pub const SCALARS: [ScalarTopic; 25] = [
    s("x", "/wmr/state/x", "m"),
    s("y", "/wmr/state/y", "m"),
    s("theta", "/wmr/state/theta", "rad"),
    s("v", "/wmr/state/v", "m/s"),
    s("omega", "/wmr/state/omega", "rad/s"),
    s("x_ref", "/wmr/reference/x_ref", "m"),
    s("y_ref", "/wmr/reference/y_ref", "m"),
    s("theta_ref", "/wmr/reference/theta_ref", "rad"),
    s("e_x", "/wmr/error/e_x", "m"),
    s("e_y", "/wmr/error/e_y", "m"),
    s("e_theta", "/wmr/error/e_theta", "rad"),
    s("v_r", "/wmr/command/v_r", "m/s"),
    s("omega_r", "/wmr/command/omega_r", "rad/s"),
    s("tau_r", "/wmr/torque/tau_r", "N m"),
    s("tau_l", "/wmr/torque/tau_l", "N m"),
    s("eso_v", "/wmr/observer/eso_v", "m/s"),
    s("eso_omega", "/wmr/observer/eso_omega", "rad/s"),
    s("eso_f_v", "/wmr/observer/eso_f_v", "m/s^2"),
    s("eso_f_omega", "/wmr/observer/eso_f_omega", "rad/s^2"),
    s("clearance", "/wmr/avoidance/clearance", "m"),
    s("f_v", "/wmr/lumped/f_v", "m/s^2"),
    s("f_omega", "/wmr/lumped/f_omega", "rad/s^2"),
    s("distance", "/wmr/avoidance/distance", "m"),
    s("e_heading", "/wmr/error/e_heading", "rad"),
    s("potential", "/wmr/avoidance/potential", "1"),
];

/// Name of the schema of the scalar topics.
pub const SCALAR_SCHEMA_NAME: &str = "wmr.Scalar";
/// The JSON schema of the scalar topics (`schemas/wmr.Scalar.json`).
pub const SCALAR_SCHEMA: &str = include_str!("../schemas/wmr.Scalar.json");

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scalars_are_every_column_but_t_in_order() {
        let columns: Vec<&str> = SCALARS.iter().map(|s| s.column).collect();
        assert_eq!(columns, wmr_sim::COLUMNS[1..]);
        for s in SCALARS {
            assert!(s.topic.starts_with("/wmr/") && s.topic.ends_with(&format!("/{}", s.column)), "{s:?}");
        }
    }
}
