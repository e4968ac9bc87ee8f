//! The Foxglove well-known message types this crate writes, as serde structs whose JSON is what
//! the schemas in `schemas/foxglove/` describe (every field there is required, so every field
//! is here, empty arrays included).
//!
//! Field names and nesting follow the schemas exactly; the test in `python/tests/test_mcap.py`
//! validates every message of a recording against them. Lengths are in m, angles in rad.

use serde::Serialize;

/// Schema name, file and text of each Foxglove schema used (schema encoding `jsonschema`).
/// (`foxglove.LaserScan` is written only into recordings of scenarios with a lidar,
/// `foxglove.Grid` only when the controller sees through it; their texts are wmr's own,
/// `schemas/foxglove/README.md`.)
pub const SCHEMAS: [(&str, &str, &str); 6] = [
    ("foxglove.FrameTransform", "FrameTransform.json", include_str!("../schemas/foxglove/FrameTransform.json")),
    ("foxglove.FrameTransforms", "FrameTransforms.json", include_str!("../schemas/foxglove/FrameTransforms.json")),
    ("foxglove.PoseInFrame", "PoseInFrame.json", include_str!("../schemas/foxglove/PoseInFrame.json")),
    ("foxglove.SceneUpdate", "SceneUpdate.json", include_str!("../schemas/foxglove/SceneUpdate.json")),
    ("foxglove.LaserScan", "LaserScan.json", include_str!("../schemas/foxglove/LaserScan.json")),
    ("foxglove.Grid", "Grid.json", include_str!("../schemas/foxglove/Grid.json")),
];

/// The text of the Foxglove schema named `name` (one of [`SCHEMAS`]).
pub fn schema(name: &str) -> Option<&'static str> {
    SCHEMAS.iter().find(|s| s.0 == name).map(|s| s.2)
}

/// A type with no values: the element type of arrays that are always empty (the schemas require
/// them, wmr never fills them).
#[derive(Clone, Copy, Debug, Serialize)]
pub enum Never {}

/// A time (`foxglove.Time`): seconds and nanoseconds since the start of the run (the
/// simulation clock).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
pub struct Time {
    /// Whole seconds, s.
    pub sec: u64,
    /// Nanoseconds within the second, ns (0..=999 999 999).
    pub nsec: u32,
}

impl Time {
    /// A time from nanoseconds.
    pub fn from_nanos(ns: u64) -> Self {
        Self { sec: ns / 1_000_000_000, nsec: (ns % 1_000_000_000) as u32 }
    }
}

/// A vector or a point (`foxglove.Vector3`, `foxglove.Point3`), m.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct Vector3 {
    /// x, m.
    pub x: f64,
    /// y, m.
    pub y: f64,
    /// z, m.
    pub z: f64,
}

impl Vector3 {
    /// `(x, y, z)`.
    pub fn new(x: f64, y: f64, z: f64) -> Self {
        Self { x, y, z }
    }
}

/// A rotation (`foxglove.Quaternion`), unit quaternion.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Quaternion {
    /// x component.
    pub x: f64,
    /// y component.
    pub y: f64,
    /// z component.
    pub z: f64,
    /// w (scalar) component.
    pub w: f64,
}

impl Quaternion {
    /// No rotation.
    pub const IDENTITY: Self = Self { x: 0.0, y: 0.0, z: 0.0, w: 1.0 };

    /// A rotation by `yaw` (rad) about the z axis (the plane's heading).
    pub fn yaw(yaw: f64) -> Self {
        let (s, c) = (0.5 * yaw).sin_cos();
        Self { x: 0.0, y: 0.0, z: s, w: c }
    }
}

/// A position and an orientation (`foxglove.Pose`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Pose {
    /// Position, m.
    pub position: Vector3,
    /// Orientation.
    pub orientation: Quaternion,
}

impl Pose {
    /// The pose at `(x, y, z)` m with heading `yaw` rad.
    pub fn planar(x: f64, y: f64, z: f64, yaw: f64) -> Self {
        Self { position: Vector3::new(x, y, z), orientation: Quaternion::yaw(yaw) }
    }

    /// The pose at `(x, y, z)` m without rotation.
    pub fn at(x: f64, y: f64, z: f64) -> Self {
        Self { position: Vector3::new(x, y, z), orientation: Quaternion::IDENTITY }
    }
}

/// A colour (`foxglove.Color`), components in 0..=1 (`a` = 1 opaque).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Color {
    /// Red.
    pub r: f64,
    /// Green.
    pub g: f64,
    /// Blue.
    pub b: f64,
    /// Alpha (opacity).
    pub a: f64,
}

impl Color {
    /// A colour from 8-bit components and an opacity in 0..=1.
    pub fn rgb8(r: u8, g: u8, b: u8, a: f64) -> Self {
        Self { r: f64::from(r) / 255.0, g: f64::from(g) / 255.0, b: f64::from(b) / 255.0, a }
    }
}

/// `foxglove.FrameTransform`: where `child_frame_id` is in `parent_frame_id`.
#[derive(Clone, Debug, Serialize)]
pub struct FrameTransform<'a> {
    /// Time of the transform (the simulation clock).
    pub timestamp: Time,
    /// Parent frame.
    pub parent_frame_id: &'a str,
    /// Child frame.
    pub child_frame_id: &'a str,
    /// Origin of the child frame in the parent frame, m.
    pub translation: Vector3,
    /// Orientation of the child frame in the parent frame.
    pub rotation: Quaternion,
}

/// `foxglove.FrameTransforms`: several transforms at once.
#[derive(Clone, Debug, Serialize)]
pub struct FrameTransforms<'a> {
    /// The transforms.
    pub transforms: Vec<FrameTransform<'a>>,
}

/// `foxglove.PoseInFrame`: a timestamped pose.
#[derive(Clone, Debug, Serialize)]
pub struct PoseInFrame<'a> {
    /// Time of the pose (the simulation clock).
    pub timestamp: Time,
    /// Frame the pose is given in.
    pub frame_id: &'a str,
    /// The pose.
    pub pose: Pose,
}

/// `foxglove.SceneUpdate`: entities to add or replace (wmr deletes none).
#[derive(Clone, Debug, Serialize)]
pub struct SceneUpdate {
    /// Entities to delete (always empty).
    pub deletions: Vec<Never>,
    /// Entities to add or replace.
    pub entities: Vec<SceneEntity>,
}

/// `foxglove.KeyValuePair`.
#[derive(Clone, Debug, Serialize)]
pub struct KeyValuePair {
    /// Key.
    pub key: String,
    /// Value.
    pub value: String,
}

/// `foxglove.SceneEntity`: a set of primitives in one frame.
#[derive(Clone, Debug, Serialize)]
pub struct SceneEntity {
    /// Time the entity appears (the simulation clock).
    pub timestamp: Time,
    /// Frame its primitives are given in.
    pub frame_id: String,
    /// Identifier, unique on its topic.
    pub id: String,
    /// How long it stays; zero: until replaced.
    pub lifetime: Time,
    /// True: it moves with `frame_id`; false: it stays where that frame was at `timestamp`.
    pub frame_locked: bool,
    /// Key-value details shown when the entity is selected.
    pub metadata: Vec<KeyValuePair>,
    /// Arrows.
    pub arrows: Vec<ArrowPrimitive>,
    /// Boxes.
    pub cubes: Vec<CubePrimitive>,
    /// Spheres (always empty).
    pub spheres: Vec<Never>,
    /// Cylinders.
    pub cylinders: Vec<CylinderPrimitive>,
    /// Lines.
    pub lines: Vec<LinePrimitive>,
    /// Triangle lists.
    pub triangles: Vec<TriangleListPrimitive>,
    /// Texts.
    pub texts: Vec<TextPrimitive>,
    /// Models (always empty).
    pub models: Vec<Never>,
}

impl SceneEntity {
    /// An empty entity `id` in `frame_id` that appears at `timestamp` and stays.
    pub fn new(timestamp: Time, frame_id: &str, id: String, frame_locked: bool) -> Self {
        Self {
            timestamp,
            frame_id: frame_id.to_string(),
            id,
            lifetime: Time::default(),
            frame_locked,
            metadata: Vec::new(),
            arrows: Vec::new(),
            cubes: Vec::new(),
            spheres: Vec::new(),
            cylinders: Vec::new(),
            lines: Vec::new(),
            triangles: Vec::new(),
            texts: Vec::new(),
            models: Vec::new(),
        }
    }

    /// Add a metadata entry.
    pub fn meta(&mut self, key: &str, value: impl ToString) {
        self.metadata.push(KeyValuePair { key: key.to_string(), value: value.to_string() });
    }
}

/// `foxglove.ArrowPrimitive`: an arrow along the +x axis of its pose.
#[derive(Clone, Debug, Serialize)]
pub struct ArrowPrimitive {
    /// Pose of the tail.
    pub pose: Pose,
    /// Shaft length, m.
    pub shaft_length: f64,
    /// Shaft diameter, m.
    pub shaft_diameter: f64,
    /// Head length, m.
    pub head_length: f64,
    /// Head diameter, m.
    pub head_diameter: f64,
    /// Colour.
    pub color: Color,
}

/// `foxglove.CubePrimitive`: a box centred on its pose.
#[derive(Clone, Debug, Serialize)]
pub struct CubePrimitive {
    /// Pose of the centre.
    pub pose: Pose,
    /// Size along x, y, z, m.
    pub size: Vector3,
    /// Colour.
    pub color: Color,
}

/// `foxglove.CylinderPrimitive`: a cylinder (or cone) centred on its pose, axis along z.
#[derive(Clone, Debug, Serialize)]
pub struct CylinderPrimitive {
    /// Pose of the centre.
    pub pose: Pose,
    /// Bounding box size (diameters along x, y; height along z), m.
    pub size: Vector3,
    /// Bottom diameter as a fraction of `size`.
    pub bottom_scale: f64,
    /// Top diameter as a fraction of `size`.
    pub top_scale: f64,
    /// Colour.
    pub color: Color,
}

/// `foxglove.LineType`: 0 strip, 1 loop, 2 list.
pub const LINE_STRIP: u8 = 0;
/// `foxglove.LineType` LINE_LOOP: the last point joins the first.
pub const LINE_LOOP: u8 = 1;

/// `foxglove.LinePrimitive`.
#[derive(Clone, Debug, Serialize)]
pub struct LinePrimitive {
    /// [`LINE_STRIP`] or [`LINE_LOOP`].
    #[serde(rename = "type")]
    pub kind: u8,
    /// Pose of the points' origin.
    pub pose: Pose,
    /// Thickness: pixels if `scale_invariant`, else m.
    pub thickness: f64,
    /// True: `thickness` is in screen pixels.
    pub scale_invariant: bool,
    /// Points, m.
    pub points: Vec<Vector3>,
    /// Colour of the whole line.
    pub color: Color,
    /// Per-point colours (always empty).
    pub colors: Vec<Never>,
    /// Indices into `points` (always empty: no indexing).
    pub indices: Vec<Never>,
}

impl LinePrimitive {
    /// A line of `kind` through `points` (m), `thickness` pixels wide.
    pub fn new(kind: u8, points: Vec<Vector3>, thickness: f64, color: Color) -> Self {
        Self {
            kind,
            pose: Pose::at(0.0, 0.0, 0.0),
            thickness,
            scale_invariant: true,
            points,
            color,
            colors: Vec::new(),
            indices: Vec::new(),
        }
    }
}

/// `foxglove.TriangleListPrimitive`: triangles `indices[3i..3i+3]` of `points`.
#[derive(Clone, Debug, Serialize)]
pub struct TriangleListPrimitive {
    /// Pose of the points' origin.
    pub pose: Pose,
    /// Vertices, m.
    pub points: Vec<Vector3>,
    /// Colour of every triangle.
    pub color: Color,
    /// Per-vertex colours (always empty).
    pub colors: Vec<Never>,
    /// Three indices into `points` per triangle.
    pub indices: Vec<u32>,
}

/// `foxglove.TextPrimitive`.
#[derive(Clone, Debug, Serialize)]
pub struct TextPrimitive {
    /// Position of the text.
    pub pose: Pose,
    /// True: always faces the camera.
    pub billboard: bool,
    /// Height of a line: pixels if `scale_invariant`, else m.
    pub font_size: f64,
    /// True: `font_size` is in screen pixels.
    pub scale_invariant: bool,
    /// Colour.
    pub color: Color,
    /// The text.
    pub text: String,
}

/// A size in the plane (`foxglove.Vector2`), m.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Vector2 {
    /// x, m.
    pub x: f64,
    /// y, m.
    pub y: f64,
}

/// `foxglove.PackedElementField`: one field packed in each cell of a grid.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PackedElementField {
    /// The field's name.
    pub name: String,
    /// Its offset from the cell's first byte, bytes.
    pub offset: u32,
    /// Its `foxglove.NumericType` (1: `UINT8`).
    #[serde(rename = "type")]
    pub kind: u8,
}

/// `foxglove.NumericType` `UINT8`.
pub const UINT8: u8 = 1;

/// `foxglove.Grid`: a 2-D grid of cells, row after row along the pose's +y axis, each row's
/// cells along its +x axis, the first cell's corner at the pose.
#[derive(Clone, Debug, Serialize)]
pub struct Grid<'a> {
    /// Time of the grid (the simulation clock).
    pub timestamp: Time,
    /// Frame the pose is given in.
    pub frame_id: &'a str,
    /// The corner of cell (row 0, column 0) and the grid's orientation.
    pub pose: Pose,
    /// Cells per row.
    pub column_count: u32,
    /// A cell's size along x and y, m.
    pub cell_size: Vector2,
    /// Bytes from a row to the next.
    pub row_stride: u32,
    /// Bytes from a cell to the next.
    pub cell_stride: u32,
    /// The fields of a cell.
    pub fields: Vec<PackedElementField>,
    /// The cells' bytes, base64 (JSON has no bytes).
    pub data: String,
}

/// `bytes` in standard base64 with padding (RFC 4648), as JSON carries a `bytes` field.
pub fn base64(bytes: &[u8]) -> String {
    use base64::Engine as _;
    base64::engine::general_purpose::STANDARD.encode(bytes)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn times_split_nanoseconds() {
        assert_eq!(Time::from_nanos(0), Time { sec: 0, nsec: 0 });
        assert_eq!(Time::from_nanos(60_000_000_000), Time { sec: 60, nsec: 0 });
        assert_eq!(Time::from_nanos(1_999_999_999), Time { sec: 1, nsec: 999_999_999 });
    }

    #[test]
    fn yaw_quaternion_of_a_quarter_turn() {
        let q = Quaternion::yaw(std::f64::consts::FRAC_PI_2);
        let h = std::f64::consts::FRAC_1_SQRT_2;
        assert!((q.z - h).abs() < 1e-15 && (q.w - h).abs() < 1e-15 && q.x == 0.0 && q.y == 0.0);
    }

    #[test]
    fn json_field_names_are_the_schemas() {
        let l = LinePrimitive::new(LINE_LOOP, vec![Vector3::new(1.0, 2.0, 0.0)], 2.0, Color::rgb8(255, 0, 0, 1.0));
        let v = serde_json::to_value(&l).unwrap();
        assert_eq!(v["type"], 1);
        assert_eq!(v["points"][0]["y"], 2.0);
        assert_eq!(v["colors"], serde_json::json!([]));
        // every required property of foxglove.LinePrimitive is present, and nothing else
        let schema: serde_json::Value = serde_json::from_str(schema("foxglove.SceneUpdate").unwrap()).unwrap();
        let line = &schema["properties"]["entities"]["items"]["properties"]["lines"]["items"];
        let mut required: Vec<&str> =
            line["required"].as_array().unwrap().iter().map(|s| s.as_str().unwrap()).collect();
        let mut ours: Vec<&str> = v.as_object().unwrap().keys().map(String::as_str).collect();
        required.sort_unstable();
        ours.sort_unstable();
        assert_eq!(ours, required);
    }

    #[test]
    fn base64_of_rfc_4648s_examples() {
        for (raw, enc) in [
            ("", ""),
            ("f", "Zg=="),
            ("fo", "Zm8="),
            ("foo", "Zm9v"),
            ("foob", "Zm9vYg=="),
            ("fooba", "Zm9vYmE="),
            ("foobar", "Zm9vYmFy"),
        ] {
            assert_eq!(base64(raw.as_bytes()), enc);
        }
        assert_eq!(base64(&[0xff, 0xfe, 0x00]), "//4A");
    }
}
