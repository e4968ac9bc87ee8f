//! # wmr-record: recordings that robotics tools open
//!
//! [`McapSink`] is a [`Sink`] like `wmr_sim::CsvSink`: the simulator streams its logged rows
//! into it, and it writes an [MCAP](https://mcap.dev) file that Foxglove and Lichtblick open
//! as they open a ROS 2 recording: JSON messages whose schemas (schema encoding `jsonschema`)
//! are Foxglove's well-known types, so the 3D panel draws the robot, the reference, the
//! obstacles and their regions, and the plot panel plots every column of `trajectory.csv`, each
//! as its own series (topics in [`topics`], what each panel shows in `docs/recordings.md`).
//!
//! ```
//! use wmr_record::{McapOptions, McapSink};
//! use wmr_sim::{load, Simulation};
//! let mut scenario = load::from_shipped("paper").unwrap();
//! scenario.simulation.duration = 0.5;
//! let mut sim = Simulation::new(&scenario);
//! let mut sink = McapSink::new(Vec::new(), &sim.scenario, &McapOptions::default()).unwrap();
//! sim.run(&mut sink).unwrap();
//! let bytes = sink.into_inner().unwrap();
//! assert_eq!(&bytes[..5], b"\x89MCAP");
//! ```
//!
//! ## Why a crate of its own
//! The `mcap` crate and its dependencies (binrw, enumset, crc32fast ...) stay out of
//! `wmr-sim`, which the browser playground compiles to WebAssembly (`crates/wasm`): only the
//! CLI and the Python module depend on this crate. A cargo feature of `wmr-sim` would do the
//! same for the wasm build, but features are unified across a workspace build, and a crate says
//! in its manifest what it drags in.
//!
//! ## Determinism
//! Log and publish times are the simulation clock (`t_k` in ns, [`nanos`]), never wall time;
//! the header's `library` is [`LIBRARY`] (not the `mcap` crate's version); channels are added
//! in a fixed order; numbers are printed in their shortest round-trip form (the same digits as
//! `trajectory.csv`). The same rows give the same bytes. Chunks are not compressed: the `mcap`
//! crate compresses only through C libraries (zstd, lz4), which wmr does not build.

use std::collections::BTreeMap;
use std::io::{self, Write};

use mcap::records::{MessageHeader, Metadata};
use mcap::write::NoSeek;
use mcap::{WriteOptions, Writer};
use serde::Serialize;
use wmr_sim::{Row, Scenario, Sink};

pub mod foxglove;
pub mod scene;
pub mod topics;

use foxglove::{Color, FrameTransform, FrameTransforms, Pose, PoseInFrame, Quaternion, SceneUpdate, Time, Vector3};
use scene::{Layer, ROBOT, WORLD};

/// The MCAP header's `library`: fixed, so that a rerun is byte-identical whatever the version
/// of the `mcap` crate.
pub const LIBRARY: &str = "wmr";

/// The file name `wmr run --mcap` writes beside the other outputs.
pub const FILE_NAME: &str = "run.mcap";

/// Most points kept for each of the two paths (robot, reference); longer runs keep every
/// second, fourth ... row, evenly spaced.
pub const PATH_POINTS: usize = 4096;

/// How a recording is made.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct McapOptions {
    /// Record every `every`-th row offered (1: every logged row; the last row is always
    /// recorded). 0 is taken as 1.
    pub every: u64,
}

impl Default for McapOptions {
    fn default() -> Self {
        Self { every: 1 }
    }
}

/// The log time of a row at `t` (s): the simulation clock in ns, rounded (`t_k = k Ts` is a
/// whole number of ns for any step that is). Not finite or negative: 0.
pub fn nanos(t: f64) -> u64 {
    if t.is_finite() && t > 0.0 {
        (t * 1e9).round() as u64
    } else {
        0
    }
}

fn mcap_err(e: mcap::McapError) -> io::Error {
    match e {
        mcap::McapError::Io(e) => e,
        e => io::Error::other(e),
    }
}

/// Channel ids, added in this order.
struct Channels {
    tf: u16,
    obstacles_tf: Option<u16>,
    robot_pose: u16,
    reference_pose: u16,
    scalars: [u16; 25],
    robot_path: u16,
    reference_path: u16,
}

/// Points of a path, at most [`PATH_POINTS`], evenly spaced over the rows offered.
#[derive(Default)]
struct PathKeeper {
    points: Vec<[f64; 2]>,
    stride: u64,
    seen: u64,
    last: Option<[f64; 2]>,
}

impl PathKeeper {
    fn offer(&mut self, p: [f64; 2]) {
        if !(p[0].is_finite() && p[1].is_finite()) {
            return;
        }
        let stride = self.stride.max(1);
        if self.seen % stride == 0 {
            self.points.push(p);
            self.last = None;
            if self.points.len() == PATH_POINTS {
                // keep the points at multiples of the doubled stride
                let mut i = 0;
                self.points.retain(|_| {
                    i += 1;
                    i % 2 == 1
                });
                self.stride = 2 * stride;
            }
        } else {
            self.last = Some(p);
        }
        self.seen += 1;
    }

    /// The kept points and the last one offered.
    fn finish(&mut self) -> &[[f64; 2]] {
        if let Some(p) = self.last.take() {
            self.points.push(p);
        }
        &self.points
    }
}

/// Writes the rows it is given as an MCAP recording (see the crate's documentation).
///
/// Per recorded row, at its log time: `/wmr/tf`, `/wmr/robot/pose`, `/wmr/reference/pose`,
/// `/wmr/obstacles/tf` (only with moving obstacles) and the 25 scalar topics of
/// [`topics::SCALARS`]. Once, at the first row's time: the obstacles, their regions and the
/// robot's footprint. Once, at the end but stamped at the first row's time so that they show
/// from the start: the paths of the robot and of the reference. A row whose pose is not finite
/// (a diverging run) has no transform or pose messages; a value that is not finite is `null`
/// on its scalar topic.
///
/// Call [`finish`](Sink::finish) (the simulator does) or [`into_inner`](Self::into_inner): the
/// file is complete only then, and their result says whether it could be written.
pub struct McapSink<W: Write> {
    out: Writer<NoSeek<W>>,
    channels: Channels,
    /// The static scene, written (stamped) at the first recorded row.
    scene: Vec<(u16, SceneUpdate)>,
    /// Frame and velocity (m/s) of each moving obstacle.
    moving: Vec<(String, [f64; 2])>,
    every: u64,
    offered: u64,
    recorded: u32,
    last: Option<Row>,
    start: Option<u64>,
    robot_path: PathKeeper,
    reference_path: PathKeeper,
    buf: Vec<u8>,
    num: ryu::Buffer,
    done: bool,
}

impl<W: Write> McapSink<W> {
    /// A recording of `scenario` (resolved: `Simulation::scenario`) into `out`. Writes the
    /// header, schemas, channels and a `wmr` metadata record (scenario name, its resolved
    /// TOML, `every`) at once.
    pub fn new(out: W, scenario: &Scenario, options: &McapOptions) -> io::Result<Self> {
        let opts = WriteOptions::new().library(LIBRARY).profile("").compression(None).disable_seeking(true);
        let mut out = opts.create(NoSeek::new(out)).map_err(mcap_err)?;
        let none = BTreeMap::new();
        let schema = |out: &mut Writer<NoSeek<W>>, name: &str| -> io::Result<u16> {
            let text = foxglove::schema(name).unwrap_or(topics::SCALAR_SCHEMA);
            out.add_schema(name, "jsonschema", text.as_bytes()).map_err(mcap_err)
        };
        let transform = schema(&mut out, "foxglove.FrameTransform")?;
        let pose = schema(&mut out, "foxglove.PoseInFrame")?;
        let update = schema(&mut out, "foxglove.SceneUpdate")?;
        let scalar = schema(&mut out, topics::SCALAR_SCHEMA_NAME)?;
        let moving: Vec<(String, [f64; 2])> = (scenario.obstacles.iter().enumerate())
            .filter(|(_, o)| o.velocity() != [0.0; 2])
            .map(|(i, o)| (scene::obstacle_frame(i), o.velocity()))
            .collect();
        let transforms = if moving.is_empty() { None } else { Some(schema(&mut out, "foxglove.FrameTransforms")?) };
        let channel = |out: &mut Writer<NoSeek<W>>, schema: u16, topic: &str, meta: &BTreeMap<String, String>| {
            out.add_channel(schema, topic, "json", meta).map_err(mcap_err)
        };
        let tf = channel(&mut out, transform, topics::TF, &none)?;
        let obstacles_tf = match transforms {
            Some(s) => Some(channel(&mut out, s, topics::OBSTACLES_TF, &none)?),
            None => None,
        };
        let robot_pose = channel(&mut out, pose, topics::ROBOT_POSE, &none)?;
        let reference_pose = channel(&mut out, pose, topics::REFERENCE_POSE, &none)?;
        let mut scalars = [0u16; 25];
        for (id, s) in scalars.iter_mut().zip(topics::SCALARS) {
            let meta = BTreeMap::from([("column".to_string(), s.column.to_string()), ("unit".into(), s.unit.into())]);
            *id = channel(&mut out, scalar, s.topic, &meta)?;
        }
        let mut scene_messages = Vec::new();
        let stamp = Time::default();
        for (topic, layer) in [
            (topics::DETECTION, Layer::Detection),
            (topics::AVOIDANCE, Layer::Avoidance),
            (topics::OBSTACLES, Layer::Body),
        ] {
            let id = channel(&mut out, update, topic, &none)?;
            scene_messages.push((id, scene::obstacles(scenario, layer, stamp)));
        }
        let footprint = channel(&mut out, update, topics::ROBOT_FOOTPRINT, &none)?;
        scene_messages.push((footprint, scene::robot(scenario, stamp)));
        let reference_path = channel(&mut out, update, topics::REFERENCE_PATH, &none)?;
        let robot_path = channel(&mut out, update, topics::ROBOT_PATH, &none)?;
        let every = options.every.max(1);
        let metadata = BTreeMap::from([
            ("scenario".to_string(), scenario.name.clone()),
            ("scenario_toml".into(), scenario.to_toml()),
            ("record_every".into(), every.to_string()),
            ("wmr_version".into(), env!("CARGO_PKG_VERSION").into()),
        ]);
        out.write_metadata(&Metadata { name: "wmr".into(), metadata }).map_err(mcap_err)?;
        Ok(Self {
            out,
            channels: Channels { tf, obstacles_tf, robot_pose, reference_pose, scalars, robot_path, reference_path },
            scene: scene_messages,
            moving,
            every,
            offered: 0,
            recorded: 0,
            last: None,
            start: None,
            robot_path: PathKeeper::default(),
            reference_path: PathKeeper::default(),
            buf: Vec::with_capacity(512),
            num: ryu::Buffer::new(),
            done: false,
        })
    }

    /// Finish the file (if [`finish`](Sink::finish) was not called) and return the writer.
    pub fn into_inner(mut self) -> io::Result<W> {
        self.close()?;
        Ok(self.out.into_inner().into_inner())
    }

    /// The static scene, at the first recorded row's time `ns`.
    fn start(&mut self, ns: u64) -> io::Result<()> {
        self.start = Some(ns);
        let stamp = Time::from_nanos(ns);
        for (id, mut update) in std::mem::take(&mut self.scene) {
            for e in &mut update.entities {
                e.timestamp = stamp;
            }
            put_json(&mut self.out, &mut self.buf, id, 0, ns, &update)?;
        }
        Ok(())
    }

    fn record(&mut self, row: &Row) -> io::Result<()> {
        let ns = nanos(row.t);
        if self.start.is_none() {
            self.start(ns)?;
        }
        let seq = self.recorded;
        let timestamp = Time::from_nanos(ns);
        let c = &self.channels;
        let (tf, robot_pose, reference_pose, obstacles_tf, scalars) =
            (c.tf, c.robot_pose, c.reference_pose, c.obstacles_tf, c.scalars);
        if row.x.is_finite() && row.y.is_finite() && row.theta.is_finite() {
            let msg = FrameTransform {
                timestamp,
                parent_frame_id: WORLD,
                child_frame_id: ROBOT,
                translation: Vector3::new(row.x, row.y, 0.0),
                rotation: Quaternion::yaw(row.theta),
            };
            put_json(&mut self.out, &mut self.buf, tf, seq, ns, &msg)?;
            let msg = PoseInFrame { timestamp, frame_id: WORLD, pose: Pose::planar(row.x, row.y, 0.0, row.theta) };
            put_json(&mut self.out, &mut self.buf, robot_pose, seq, ns, &msg)?;
        }
        if let Some(id) = obstacles_tf {
            let t = row.t;
            let transforms = (self.moving.iter())
                .map(|(frame, v)| FrameTransform {
                    timestamp,
                    parent_frame_id: WORLD,
                    child_frame_id: frame,
                    translation: Vector3::new(v[0] * t, v[1] * t, 0.0),
                    rotation: Quaternion::IDENTITY,
                })
                .collect();
            put_json(&mut self.out, &mut self.buf, id, seq, ns, &FrameTransforms { transforms })?;
        }
        if row.x_ref.is_finite() && row.y_ref.is_finite() && row.theta_ref.is_finite() {
            let pose = Pose::planar(row.x_ref, row.y_ref, 0.0, row.theta_ref);
            let msg = PoseInFrame { timestamp, frame_id: WORLD, pose };
            put_json(&mut self.out, &mut self.buf, reference_pose, seq, ns, &msg)?;
        }
        let values = row.values();
        for (id, v) in scalars.into_iter().zip(&values[1..]) {
            self.buf.clear();
            self.buf.extend_from_slice(b"{\"value\":");
            let text = if v.is_finite() { self.num.format_finite(*v) } else { "null" };
            self.buf.extend_from_slice(text.as_bytes());
            self.buf.push(b'}');
            put(&mut self.out, &self.buf, id, seq, ns)?;
        }
        self.recorded = self.recorded.wrapping_add(1);
        Ok(())
    }

    /// The last row, the paths and the summary (once).
    fn close(&mut self) -> io::Result<()> {
        if self.done {
            return Ok(());
        }
        self.done = true;
        if let Some(r) = self.last.take() {
            self.record(&r)?;
        }
        let ns = match self.start {
            Some(ns) => ns,
            None => {
                self.start(0)?;
                0
            }
        };
        let stamp = Time::from_nanos(ns);
        let robot = scene::path("robot/path", self.robot_path.finish(), Color::rgb8(31, 119, 180, 1.0), stamp);
        let reference = scene::path("reference/path", self.reference_path.finish(), Color::rgb8(0, 0, 0, 0.8), stamp);
        let (r, p) = (self.channels.reference_path, self.channels.robot_path);
        put_json(&mut self.out, &mut self.buf, r, 0, ns, &reference)?;
        put_json(&mut self.out, &mut self.buf, p, 0, ns, &robot)?;
        self.out.finish().map_err(mcap_err)?;
        Ok(())
    }
}

/// Write one message of `data` on `channel_id` at `ns` (log and publish time).
fn put<W: Write>(out: &mut Writer<NoSeek<W>>, data: &[u8], channel_id: u16, sequence: u32, ns: u64) -> io::Result<()> {
    let header = MessageHeader { channel_id, sequence, log_time: ns, publish_time: ns };
    out.write_to_known_channel(&header, data).map_err(mcap_err)
}

/// Write `msg` as JSON (through the reused buffer `buf`).
fn put_json<W: Write, T: Serialize>(
    out: &mut Writer<NoSeek<W>>,
    buf: &mut Vec<u8>,
    channel_id: u16,
    sequence: u32,
    ns: u64,
    msg: &T,
) -> io::Result<()> {
    buf.clear();
    serde_json::to_writer(&mut *buf, msg).map_err(io::Error::other)?;
    put(out, buf, channel_id, sequence, ns)
}

impl<W: Write> Sink for McapSink<W> {
    fn row(&mut self, row: &Row) -> io::Result<()> {
        self.robot_path.offer([row.x, row.y]);
        self.reference_path.offer([row.x_ref, row.y_ref]);
        if self.offered % self.every == 0 {
            self.last = None;
            self.record(row)?;
        } else {
            self.last = Some(*row);
        }
        self.offered += 1;
        Ok(())
    }

    fn finish(&mut self) -> io::Result<()> {
        self.close()
    }
}

/// Record `rows` of `scenario` into `out` and return it (finished): what [`McapSink`] writes
/// when the simulator streams the same rows.
pub fn write_rows<W: Write>(
    out: W,
    scenario: &Scenario,
    rows: impl IntoIterator<Item = Row>,
    options: &McapOptions,
) -> io::Result<W> {
    let mut sink = McapSink::new(out, scenario, options)?;
    for r in rows {
        sink.row(&r)?;
    }
    sink.into_inner()
}
