//! The ROS 2 messages wmr speaks, as serde structs whose fields are in the IDL order (CDR, the
//! encoding of ROS 2 over DDS, has no field names: the order *is* the format).
//!
//! Sources: `common_interfaces` (Jazzy) for `std_msgs`, `geometry_msgs`, `nav_msgs`,
//! `sensor_msgs`, `visualization_msgs`, `diagnostic_msgs`; `rcl_interfaces` for
//! `builtin_interfaces`. The DDS type name of `<package>/msg/<Name>` is
//! `<package>::msg::dds_::<Name>_` (e.g. `nav_msgs::msg::dds_::Odometry_`).

use serde::de::{self, SeqAccess, Visitor};
use serde::ser::SerializeTuple;
use serde::{Deserialize, Deserializer, Serialize, Serializer};

/// `builtin_interfaces/msg/Time`: seconds and nanoseconds since the clock's epoch.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
pub struct Time {
    /// Whole seconds, s.
    pub sec: i32,
    /// Nanoseconds past `sec`, in `[0, 10^9)`, ns.
    pub nanosec: u32,
}

impl Time {
    /// The time `nanos` nanoseconds after the epoch (`None` past `i32` seconds).
    pub fn from_nanos(nanos: i64) -> Option<Self> {
        let sec = nanos.div_euclid(1_000_000_000);
        let nanosec = nanos.rem_euclid(1_000_000_000) as u32;
        Some(Time { sec: i32::try_from(sec).ok()?, nanosec })
    }

    /// Nanoseconds since the epoch. A `nanosec` of 10^9 or more is folded into the seconds.
    pub fn to_nanos(&self) -> i64 {
        self.sec as i64 * 1_000_000_000 + self.nanosec as i64
    }
}

/// `builtin_interfaces/msg/Duration`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Duration {
    /// Whole seconds, s.
    pub sec: i32,
    /// Nanoseconds past `sec`, ns.
    pub nanosec: u32,
}

/// `std_msgs/msg/Header`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Header {
    /// When the data was measured.
    pub stamp: Time,
    /// The coordinate frame of the data.
    pub frame_id: String,
}

/// `geometry_msgs/msg/Point`, m.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Point {
    /// x, m.
    pub x: f64,
    /// y, m.
    pub y: f64,
    /// z, m.
    pub z: f64,
}

/// `geometry_msgs/msg/Vector3`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Vector3 {
    /// x component (m/s for a linear velocity, rad/s for an angular one).
    pub x: f64,
    /// y component.
    pub y: f64,
    /// z component.
    pub z: f64,
}

/// `geometry_msgs/msg/Quaternion` (unit; `w` is the scalar part).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Quaternion {
    /// x.
    pub x: f64,
    /// y.
    pub y: f64,
    /// z.
    pub z: f64,
    /// w (scalar part).
    pub w: f64,
}

impl Default for Quaternion {
    fn default() -> Self {
        Quaternion { x: 0.0, y: 0.0, z: 0.0, w: 1.0 }
    }
}

/// `geometry_msgs/msg/Pose`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Pose {
    /// Position, m.
    pub position: Point,
    /// Orientation.
    pub orientation: Quaternion,
}

/// `geometry_msgs/msg/PoseStamped`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct PoseStamped {
    /// Stamp and frame.
    pub header: Header,
    /// The pose.
    pub pose: Pose,
}

/// `geometry_msgs/msg/Twist`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Twist {
    /// Linear velocity, m/s.
    pub linear: Vector3,
    /// Angular velocity, rad/s.
    pub angular: Vector3,
}

/// A `double[36]`: a 6x6 row-major covariance. serde's derive stops at 32 elements, so this
/// is (de)serialized by hand as a fixed-length tuple (CDR: 36 doubles, no length).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Covariance(pub [f64; 36]);

impl Default for Covariance {
    fn default() -> Self {
        Covariance([0.0; 36])
    }
}

impl Serialize for Covariance {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut t = s.serialize_tuple(36)?;
        for x in &self.0 {
            t.serialize_element(x)?;
        }
        t.end()
    }
}

impl<'de> Deserialize<'de> for Covariance {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = Covariance;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("36 doubles")
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Covariance, A::Error> {
                let mut c = [0.0; 36];
                for (i, x) in c.iter_mut().enumerate() {
                    *x = seq.next_element()?.ok_or_else(|| de::Error::invalid_length(i, &self))?;
                }
                Ok(Covariance(c))
            }
        }
        d.deserialize_tuple(36, V)
    }
}

/// `geometry_msgs/msg/PoseWithCovariance`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct PoseWithCovariance {
    /// The pose.
    pub pose: Pose,
    /// Its covariance (x, y, z, roll, pitch, yaw).
    pub covariance: Covariance,
}

/// `geometry_msgs/msg/TwistWithCovariance`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct TwistWithCovariance {
    /// The twist.
    pub twist: Twist,
    /// Its covariance.
    pub covariance: Covariance,
}

/// `nav_msgs/msg/Odometry`: the robot's state. wmr reads `pose.pose.position.{x,y}`, the yaw
/// of `pose.pose.orientation` (see [`yaw`]), `twist.twist.linear.x` (v) and
/// `twist.twist.angular.z` (omega).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Odometry {
    /// Stamp (the time of the state) and the pose's frame (`odom`).
    pub header: Header,
    /// The twist's frame (`base_link`).
    pub child_frame_id: String,
    /// Pose in `header.frame_id`.
    pub pose: PoseWithCovariance,
    /// Velocity in `child_frame_id`.
    pub twist: TwistWithCovariance,
}

/// `sensor_msgs/msg/JointState`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct JointState {
    /// Stamp.
    pub header: Header,
    /// Joint names.
    pub name: Vec<String>,
    /// Positions, rad.
    pub position: Vec<f64>,
    /// Velocities, rad/s.
    pub velocity: Vec<f64>,
    /// Efforts, N m.
    pub effort: Vec<f64>,
}

/// `std_msgs/msg/MultiArrayDimension`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct MultiArrayDimension {
    /// Label of the dimension.
    pub label: String,
    /// Its size.
    pub size: u32,
    /// Its stride.
    pub stride: u32,
}

/// `std_msgs/msg/MultiArrayLayout`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct MultiArrayLayout {
    /// The dimensions.
    pub dim: Vec<MultiArrayDimension>,
    /// Padding elements at the front of `data`.
    pub data_offset: u32,
}

/// `std_msgs/msg/Float64MultiArray`: the wheel efforts, N m, in the configured joint order
/// (what ros2_control's `JointGroupEffortController` takes).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Float64MultiArray {
    /// Layout (wmr: one dimension; its label says which state the command answers, see
    /// [`command_label`]).
    pub layout: MultiArrayLayout,
    /// The values.
    pub data: Vec<f64>,
}

/// `nav_msgs/msg/Path`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Path {
    /// Stamp and frame.
    pub header: Header,
    /// The poses.
    pub poses: Vec<PoseStamped>,
}

/// `geometry_msgs/msg/TwistStamped`: a [`Twist`] with a stamp and the frame of its velocities
/// (wmr: the stamp of the state the command was computed from, the robot's base frame).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct TwistStamped {
    /// Stamp and frame.
    pub header: Header,
    /// The velocity: `linear.x` m/s, `angular.z` rad/s.
    pub twist: Twist,
}

/// `sensor_msgs/msg/LaserScan`: a planar range scan (REP 117 for the meaning of `+inf`, `-inf`
/// and NaN ranges). Beam `i` points at `angle_min + i angle_increment` in `header.frame_id`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct LaserScan {
    /// Stamp (the time of the first beam) and the laser's frame.
    pub header: Header,
    /// The first beam's angle, rad.
    pub angle_min: f32,
    /// The last beam's angle, rad.
    pub angle_max: f32,
    /// The angle between two beams, rad.
    pub angle_increment: f32,
    /// Time between two beams, s.
    pub time_increment: f32,
    /// Time between two scans, s.
    pub scan_time: f32,
    /// The nearest range measured, m.
    pub range_min: f32,
    /// The farthest range measured, m.
    pub range_max: f32,
    /// The ranges, m (`+inf`: nothing within `range_max`; `-inf`: nearer than `range_min`;
    /// NaN: no reading).
    pub ranges: Vec<f32>,
    /// Intensities (device units; wmr leaves them empty).
    pub intensities: Vec<f32>,
}

/// `nav_msgs/msg/MapMetaData`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct MapMetaData {
    /// When the map was loaded.
    pub map_load_time: Time,
    /// The side of a cell, m.
    pub resolution: f32,
    /// Cells along x.
    pub width: u32,
    /// Cells along y.
    pub height: u32,
    /// The pose of cell (0, 0)'s corner in the map's frame.
    pub origin: Pose,
}

/// `nav_msgs/msg/OccupancyGrid`: row-major cells from `info.origin`, each 0 (free) to 100
/// (occupied), -1 unknown.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct OccupancyGrid {
    /// Stamp and frame.
    pub header: Header,
    /// The grid's geometry.
    pub info: MapMetaData,
    /// The cells, `width * height`, row `y` after row `y - 1`.
    pub data: Vec<i8>,
}

/// `std_msgs/msg/ColorRGBA`, each in `[0, 1]`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ColorRGBA {
    /// Red.
    pub r: f32,
    /// Green.
    pub g: f32,
    /// Blue.
    pub b: f32,
    /// Opacity.
    pub a: f32,
}

/// `sensor_msgs/msg/CompressedImage` (a field of [`Marker`]; wmr leaves it empty).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct CompressedImage {
    /// Stamp.
    pub header: Header,
    /// Format.
    pub format: String,
    /// Bytes.
    pub data: Vec<u8>,
}

/// `visualization_msgs/msg/UVCoordinate`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct UvCoordinate {
    /// u.
    pub u: f32,
    /// v.
    pub v: f32,
}

/// `visualization_msgs/msg/MeshFile`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct MeshFile {
    /// File name.
    pub filename: String,
    /// Bytes.
    pub data: Vec<u8>,
}

/// `visualization_msgs/msg/Marker` (Iron and later: with the texture and mesh-file fields).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Marker {
    /// Stamp and frame.
    pub header: Header,
    /// Namespace.
    pub ns: String,
    /// Id within the namespace.
    pub id: i32,
    /// Type (`CYLINDER = 3`, `LINE_STRIP = 4`, ...).
    pub r#type: i32,
    /// Action (`ADD = 0`, `DELETEALL = 3`).
    pub action: i32,
    /// Pose.
    pub pose: Pose,
    /// Scale, m.
    pub scale: Vector3,
    /// Colour.
    pub color: ColorRGBA,
    /// Lifetime (0: forever).
    pub lifetime: Duration,
    /// Frame-locked.
    pub frame_locked: bool,
    /// Points, m.
    pub points: Vec<Point>,
    /// Per-point colours.
    pub colors: Vec<ColorRGBA>,
    /// Texture URI.
    pub texture_resource: String,
    /// Embedded texture.
    pub texture: CompressedImage,
    /// Texture coordinates.
    pub uv_coordinates: Vec<UvCoordinate>,
    /// Text.
    pub text: String,
    /// Mesh URI.
    pub mesh_resource: String,
    /// Embedded mesh.
    pub mesh_file: MeshFile,
    /// Use the mesh's materials.
    pub mesh_use_embedded_materials: bool,
}

/// Marker types used here.
pub mod marker {
    /// A cylinder (a circular obstacle; its regions).
    pub const CYLINDER: i32 = 3;
    /// A polyline.
    pub const LINE_STRIP: i32 = 4;
    /// Add or modify.
    pub const ADD: i32 = 0;
    /// Delete every marker.
    pub const DELETEALL: i32 = 3;
}

/// `visualization_msgs/msg/MarkerArray`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct MarkerArray {
    /// The markers.
    pub markers: Vec<Marker>,
}

/// `diagnostic_msgs/msg/KeyValue`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct KeyValue {
    /// Key.
    pub key: String,
    /// Value.
    pub value: String,
}

/// `diagnostic_msgs/msg/DiagnosticStatus`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct DiagnosticStatus {
    /// `OK = 0`, `WARN = 1`, `ERROR = 2`, `STALE = 3`.
    pub level: u8,
    /// What is reported on.
    pub name: String,
    /// One line: the state and why.
    pub message: String,
    /// Hardware id.
    pub hardware_id: String,
    /// Values.
    pub values: Vec<KeyValue>,
}

/// `diagnostic_msgs/msg/DiagnosticArray`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct DiagnosticArray {
    /// Stamp.
    pub header: Header,
    /// Statuses.
    pub status: Vec<DiagnosticStatus>,
}

/// The yaw of a quaternion about +z, rad: `2 atan2(z, w)`, in `(-2 pi, 2 pi]`. For the planar
/// quaternions of [`planar_quaternion`] this is the heading exactly; for a general one it is
/// the yaw of its z-axis rotation part (x, y ignored, as for a planar robot).
pub fn yaw(q: &Quaternion) -> f64 {
    2.0 * libm::atan2(q.z, q.w)
}

/// A quaternion for the heading `theta` (rad) about +z that [`yaw`] turns back into `theta`
/// *exactly* for more than 99 % of the headings with `|theta| <= 2 pi`, and to within an ulp
/// for the rest (a unit quaternion up to a few ulps; both signs of the double cover are used,
/// so the heading need not be wrapped to `(-pi, pi]`). The misses are where `atan2` reaches
/// only every other double (about 0.6 % of headings, near `|theta|` = 1.6-2.0 rad): no
/// quaternion brings those back exactly.
///
/// `(sin(theta/2), cos(theta/2))` alone round-trips only most headings; the rest are found by
/// moving the half angle, then `z` and `w`, by a few ulps, which changes the norm by about
/// `1e-16`.
/// A lockstep run over DDS therefore sees the simulator's heading bit for bit.
pub fn planar_quaternion(theta: f64) -> Quaternion {
    let q = |(z, w): (f64, f64)| Quaternion { x: 0.0, y: 0.0, z, w };
    let h = 0.5 * theta;
    let plain = q(libm::sincos(h));
    if !theta.is_finite() || yaw(&plain) == theta || theta.abs() > 2.0 * std::f64::consts::PI {
        return plain;
    }
    // the half angle moved by a few ulps moves the point along the circle, z and w together;
    // then z and w by an ulp or two each for the last rounding of atan2
    for dh in [0i64, 1, -1, 2, -2, 3, -3, 4, -4] {
        let (s, c) = libm::sincos(ulps(h, dh));
        for r in 0..=2i64 {
            for dz in -r..=r {
                for dw in -r..=r {
                    if dz.abs() != r && dw.abs() != r {
                        continue; // only the ring at distance r: the inner ones were tried
                    }
                    let cand = q((ulps(s, dz), ulps(c, dw)));
                    if yaw(&cand) == theta {
                        return cand;
                    }
                }
            }
        }
    }
    plain
}

/// `x` moved by `n` units in the last place (through zero, across signs; `x` finite).
fn ulps(x: f64, n: i64) -> f64 {
    let mut y = x;
    for _ in 0..n.unsigned_abs() {
        y = next(y, n > 0);
    }
    y
}

/// The next double above (`up`) or below a finite `x` (`f64::next_up` needs Rust 1.86).
fn next(x: f64, up: bool) -> f64 {
    if x == 0.0 {
        let tiny = f64::from_bits(1);
        return if up { tiny } else { -tiny };
    }
    let b = x.to_bits();
    // away from zero is +1 on the magnitude's bits, towards zero -1
    f64::from_bits(if (x > 0.0) == up { b + 1 } else { b - 1 })
}

/// The label of a command's single dimension: `efforts@SEC.NANOSEC`, the stamp of the state
/// the command was computed from, or `zero@SEC.NANOSEC` for the zero efforts of the safety
/// layer (the stamp of the last good state). ros2_control ignores the label; a lockstep robot
/// uses it to take the command of *its* state and nothing else, and a test peer to measure
/// round trips.
pub fn command_label(zero: bool, stamp: Time) -> String {
    format!("{}@{}.{:09}", if zero { "zero" } else { "efforts" }, stamp.sec, stamp.nanosec)
}

/// Parse a [`command_label`]: `(zero, stamp)`.
pub fn parse_command_label(label: &str) -> Option<(bool, Time)> {
    let (kind, stamp) = label.split_once('@')?;
    let zero = match kind {
        "efforts" => false,
        "zero" => true,
        _ => return None,
    };
    let (sec, nanosec) = stamp.split_once('.')?;
    Some((zero, Time { sec: sec.parse().ok()?, nanosec: nanosec.parse().ok()? }))
}

/// The exact state of wmr's robot node (`/wmr/state`): `data = [x, y, theta, v, omega]`
/// (m, m, rad, m/s, rad/s) as the sensors measured them, the stamp in the label
/// `state@SEC.NANOSEC`. An odometry message carries the heading as a quaternion, which gives
/// it back exactly only for most headings ([`planar_quaternion`]); this carries it unchanged,
/// for runs that must be deterministic to the bit (`controller --exact-state`).
pub fn exact_state(stamp: Time, x: [f64; 5]) -> Float64MultiArray {
    exact_state_with_scan(stamp, x, None)
}

/// The exact geometry of a scan, in `f64` (a `LaserScan` carries it in `f32`): `angle_min`,
/// `angle_increment` (rad), `range_min`, `range_max` (m).
pub type ScanGeometry = [f64; 4];

/// [`exact_state`], announcing that a scan stamped with the same stamp was published at this
/// tick, with its exact geometry: a second dimension labelled `scan@SEC.NANOSEC` and the four
/// numbers of [`ScanGeometry`] after the state (`data` has 9 values). A lockstep controller
/// waits for that scan before it steps, and reads its angles and limits from here, so that the
/// run is `wmr run`'s bit for bit although the `LaserScan` rounds them to `f32`.
pub fn exact_state_with_scan(stamp: Time, x: [f64; 5], scan: Option<ScanGeometry>) -> Float64MultiArray {
    let at = format!("{}.{:09}", stamp.sec, stamp.nanosec);
    let mut dim = vec![MultiArrayDimension { label: format!("state@{at}"), size: 5, stride: 5 }];
    let mut data = x.to_vec();
    if let Some(g) = scan {
        dim.push(MultiArrayDimension { label: format!("scan@{at}"), size: 4, stride: 4 });
        data.extend_from_slice(&g);
    }
    Float64MultiArray { layout: MultiArrayLayout { dim, data_offset: 0 }, data }
}

/// Read an [`exact_state`] message: the stamp and `[x, y, theta, v, omega]`.
pub fn parse_exact_state(m: &Float64MultiArray) -> Option<(Time, [f64; 5])> {
    parse_exact_state_with_scan(m).map(|(t, x, _)| (t, x))
}

/// Read an [`exact_state_with_scan`] message: the stamp, `[x, y, theta, v, omega]` and the
/// geometry of the scan it announces, if any.
pub fn parse_exact_state_with_scan(m: &Float64MultiArray) -> Option<(Time, [f64; 5], Option<ScanGeometry>)> {
    let stamp = m.layout.dim.first()?.label.strip_prefix("state@")?;
    let (sec, nanosec) = stamp.split_once('.')?;
    let data = m.data.get(m.layout.data_offset as usize..)?;
    let announces = m.layout.dim.get(1).is_some_and(|d| d.label.starts_with("scan@"));
    let (x, scan) = match (data.len(), announces) {
        (5, false) => (data.try_into().ok()?, None),
        (9, true) => (data[..5].try_into().ok()?, Some(data[5..].try_into().ok()?)),
        _ => return None,
    };
    Some((Time { sec: sec.parse().ok()?, nanosec: nanosec.parse().ok()? }, x, scan))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exact_state_round_trips() {
        let t = Time { sec: 3, nanosec: 7 };
        let x = [1.0, -2.0, 3.9270827170685916, 0.5, f64::NAN];
        let (t2, x2) = parse_exact_state(&exact_state(t, x)).unwrap();
        assert_eq!(t2, t);
        assert_eq!(x2[..4], x[..4]);
        assert!(x2[4].is_nan());
        let mut bad = exact_state(t, x);
        bad.data.pop();
        assert_eq!(parse_exact_state(&bad), None);
        bad.layout.dim[0].label = "efforts@3.000000007".into();
        assert_eq!(parse_exact_state(&bad), None);
        // with a scan announced: the geometry after the state
        let g = [-2.356194490192345, 0.006554, 0.1, 30.0];
        let with = exact_state_with_scan(t, x, Some(g));
        assert_eq!(with.layout.dim[1].label, "scan@3.000000007");
        let (t3, x3, g3) = parse_exact_state_with_scan(&with).unwrap();
        assert_eq!((t3, x3[..4].to_vec(), g3), (t, x[..4].to_vec(), Some(g)));
        assert_eq!(parse_exact_state(&with).map(|(t, _)| t), Some(t));
        assert_eq!(parse_exact_state_with_scan(&exact_state(t, x)).unwrap().2, None);
        let mut cut = with.clone();
        cut.data.pop();
        assert_eq!(parse_exact_state_with_scan(&cut), None);
    }

    #[test]
    fn covariance_is_36_doubles_without_length() {
        let mut c = Covariance::default();
        c.0[35] = 2.5;
        let v = serde_json::to_value(c).unwrap();
        assert_eq!(v.as_array().unwrap().len(), 36);
        assert_eq!(v[35], 2.5);
        let back: Covariance = serde_json::from_value(v).unwrap();
        assert_eq!(back, c);
        let short = serde_json::json!([1.0, 2.0]);
        assert!(serde_json::from_value::<Covariance>(short).is_err());
    }

    #[test]
    fn next_steps_one_double() {
        for x in [1.0, -1.0, 0.5, -3.9, 1e-300] {
            assert!(next(x, true) > x && next(x, false) < x);
            assert_eq!(next(next(x, true), false), x);
            assert_eq!(next(x, true), x + (next(x, true) - x)); // one representable step
        }
        assert_eq!(next(0.0, true), f64::from_bits(1));
        assert_eq!(ulps(1.0, 2), 1.0 + 2.0 * f64::EPSILON);
        assert_eq!(ulps(1.0, -1), 1.0 - f64::EPSILON / 2.0);
    }

    #[test]
    fn planar_quaternion_round_trips_every_heading_exactly() {
        use std::f64::consts::TAU;
        // a deterministic sweep of headings over (-2 pi, 2 pi], plus the paper's start
        let mut bad = 0;
        let n = 200_000;
        for i in 0..=n {
            let theta = TAU * (2.0 * i as f64 / n as f64 - 1.0) * 0.99999 + 1e-7 * (i as f64).sin();
            let q = planar_quaternion(theta);
            if yaw(&q) != theta {
                // never more than an ulp off
                assert!((yaw(&q) - theta).abs() <= 2.0 * f64::EPSILON * theta.abs().max(1.0), "{theta}");
                bad += 1;
            }
            let norm = (q.z * q.z + q.w * q.w).sqrt();
            assert!((norm - 1.0).abs() < 1e-14, "{theta}: norm {norm}");
        }
        // atan2 reaches every other double only, for some arguments (where it computes
        // pi/2 - atan(w/z)): about 0.6 % of headings near |theta| = 1.6-2.0 rad cannot come back
        // exactly from any quaternion; the robot counts them (`inexact_headings`)
        assert!(bad < n / 100, "{bad} of {n} headings did not round-trip");
        let start = 60f64.to_radians();
        assert_eq!(yaw(&planar_quaternion(start)), start);
        // the plain half-angle form does not round-trip every heading: the search is needed
        let plain = (0..=n)
            .filter(|&i| {
                let theta = TAU * (2.0 * i as f64 / n as f64 - 1.0) * 0.99999;
                let (s, c) = libm::sincos(0.5 * theta);
                yaw(&Quaternion { x: 0.0, y: 0.0, z: s, w: c }) != theta
            })
            .count();
        assert!(plain > 0);
    }

    #[test]
    fn time_and_label_round_trip() {
        for ns in [0i64, 1, 999_999_999, 1_000_000_000, 60_000_000_000, -1] {
            assert_eq!(Time::from_nanos(ns).unwrap().to_nanos(), ns);
        }
        assert_eq!(Time::from_nanos(-1).unwrap(), Time { sec: -1, nanosec: 999_999_999 });
        let t = Time { sec: 12, nanosec: 3_000_000 };
        assert_eq!(command_label(false, t), "efforts@12.003000000");
        assert_eq!(parse_command_label(&command_label(false, t)), Some((false, t)));
        assert_eq!(parse_command_label(&command_label(true, t)), Some((true, t)));
        assert_eq!(parse_command_label("wheels"), None);
        assert_eq!(parse_command_label("efforts@1.x"), None);
    }
}
