//! # wmr-record: recordings that robotics tools open
//!
//! [`McapSink`] is a [`Sink`] like `wmr_sim::CsvSink`: the simulator streams its logged rows
//! into it, and it writes an [MCAP](https://mcap.dev) file that Foxglove and Lichtblick open
//! as they open a ROS 2 recording: JSON messages whose schemas (schema encoding `jsonschema`)
//! are Foxglove's well-known types, so the 3D panel draws the robot, the reference, the
//! obstacles and their regions, and the plot panel plots every column of `trajectory.csv`, each
//! as its own series: the columns are fields of eight topics grouped by meaning
//! (`/wmr/error.e_x`; topics in [`topics`], what each panel shows in `docs/recordings.md`).
//!
//! ```
//! use wmr_record::{McapOptions, McapSink};
//! use wmr_scenario::load;
//! use wmr_sim::Simulation;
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
//! crate compresses only through C libraries (zstd, and lz4 through the `lz4` crate's
//! bindings to liblz4), which wmr does not build.
//!
//! ## Cost
//! A recorded row is 11 messages (transform, two poses, eight groups). Every number of the row
//! is printed once with ryu, as the CSV prints it, then copied into each message that carries
//! it; the messages are printed by hand straight into the open chunk, and the file is framed
//! by this crate's own writer, which lays out the records exactly as `mcap::Writer` does (the
//! tests compare the bytes) at a tenth of its cost per message (`file.rs` says why). Chunks and
//! the data section carry no CRC (0: "not computed", which MCAP readers accept); the summary
//! keeps its CRC. `cargo bench -p wmr-bench --bench record_write` and `examples/write_once.rs`
//! compare the cost with writing `trajectory.csv`; `docs/recordings.md` has the numbers.

use std::collections::BTreeMap;
use std::io::{self, Write};

use mcap::records::Metadata;
use serde::Serialize;
use wmr_nav::scan::Scan;
use wmr_scenario::scenario::Perception;
use wmr_scenario::Scenario;
use wmr_sim::{Belief, Row, Sink};

mod file;
pub mod foxglove;
mod json;
pub mod scene;
pub mod topics;

use file::FileWriter;
pub use file::{write_options, CHUNK_SIZE};
use foxglove::{Color, SceneUpdate, Time};
use json::{GroupFormat, Planar, RowText};
use scene::{Layer, ROBOT, WORLD};

/// The MCAP header's `library`: fixed, so that a rerun is byte-identical whatever the version
/// of the `mcap` crate.
pub const LIBRARY: &str = "wmr";

/// The file name `wmr run --mcap` writes beside the other outputs.
pub const FILE_NAME: &str = "run.mcap";

/// Most points kept for each of the two paths (robot, reference); longer runs keep every
/// second, fourth ... row, evenly spaced.
pub const PATH_POINTS: usize = 4096;

/// How often the controller's local model (its map and planned path, [`Belief`]) is recorded
/// when it sees through a lidar: at the first scan at or after each multiple of `1 / BELIEF_RATE`
/// s, Hz. A 12 m map of 5 cm cells is up to 57 600 cells (77 kB of base64) per message.
pub const BELIEF_RATE: f64 = 2.0;

/// The value of an occupied cell in `/wmr/controller/map` (a stored point in it); a cell
/// without one is 0 (free or never seen: the map does not tell them apart). The scale of
/// `nav_msgs/OccupancyGrid`, so that Foxglove's `map` and `costmap` colour modes draw it.
pub const OCCUPIED: u8 = 100;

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

/// Channel ids, added in this order.
struct Channels {
    tf: u16,
    obstacles_tf: Option<u16>,
    robot_pose: u16,
    reference_pose: u16,
    robot_path: u16,
    reference_path: u16,
    /// `/wmr/scan`, with a lidar.
    scan: Option<u16>,
    /// `/wmr/controller/map` and `/wmr/controller/path`, when the controller sees through it.
    belief: Option<(u16, u16)>,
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
/// Per recorded row, at its log time: `/wmr/tf`, `/wmr/robot/pose`, `/wmr/obstacles/tf` (only
/// with moving obstacles), `/wmr/reference/pose` and the eight group topics of
/// [`topics::GROUPS`]. Once, at the first row's time: the obstacles, their regions and the
/// robot's footprint. Once, at the end but stamped at the first row's time so that they show
/// from the start: the paths of the robot and of the reference. A row whose pose is not finite
/// (a diverging run) has no transform or pose messages; a value that is not finite is `null`
/// in its group's message.
///
/// Call [`finish`](Sink::finish) (the simulator does) or [`into_inner`](Self::into_inner): the
/// file is complete only then, and their result says whether it could be written.
pub struct McapSink<W: Write> {
    /// `None` once finished.
    out: Option<FileWriter<W>>,
    /// The finished output.
    finished: Option<W>,
    channels: Channels,
    /// Channel and message format of each group topic.
    groups: Vec<(u16, GroupFormat)>,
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
    text: RowText,
    done: bool,
    /// Scans recorded.
    scans: u32,
    /// The JSON of the last scan (reused).
    scan_text: Vec<u8>,
    /// Beliefs recorded.
    beliefs: u32,
    /// The next belief is recorded at the first scan at or after `beliefs_due / BELIEF_RATE` s.
    beliefs_due: u64,
    /// The cells of the last map message (reused).
    cells: Vec<u8>,
}

impl<W: Write> McapSink<W> {
    /// A recording of `scenario` (resolved: `Simulation::scenario`) into `out`. Writes the
    /// header, schemas, channels and a `wmr` metadata record (scenario name, its resolved
    /// TOML, `every`) at once.
    pub fn new(out: W, scenario: &Scenario, options: &McapOptions) -> io::Result<Self> {
        let mut out = FileWriter::new(out, LIBRARY)?;
        let none = BTreeMap::new();
        let schema = |out: &mut FileWriter<W>, name: &str| -> io::Result<u16> {
            let text = foxglove::schema(name).ok_or_else(|| io::Error::other(format!("no schema {name}")))?;
            out.add_schema(name, "jsonschema", text.as_bytes())
        };
        let transform = schema(&mut out, "foxglove.FrameTransform")?;
        let pose = schema(&mut out, "foxglove.PoseInFrame")?;
        let update = schema(&mut out, "foxglove.SceneUpdate")?;
        let mut group_schemas = Vec::with_capacity(topics::GROUPS.len());
        for g in &topics::GROUPS {
            group_schemas.push(out.add_schema(g.schema_name, "jsonschema", g.schema.as_bytes())?);
        }
        let moving: Vec<(String, [f64; 2])> = (scenario.obstacles.iter().enumerate())
            .filter(|(_, o)| o.velocity() != [0.0; 2])
            .map(|(i, o)| (scene::obstacle_frame(i), o.velocity()))
            .collect();
        let transforms = if moving.is_empty() { None } else { Some(schema(&mut out, "foxglove.FrameTransforms")?) };
        let channel = |out: &mut FileWriter<W>, schema: u16, topic: &str, meta: &BTreeMap<String, String>| {
            out.add_channel(schema, topic, "json", meta)
        };
        let tf = channel(&mut out, transform, topics::TF, &none)?;
        let obstacles_tf = match transforms {
            Some(s) => Some(channel(&mut out, s, topics::OBSTACLES_TF, &none)?),
            None => None,
        };
        let robot_pose = channel(&mut out, pose, topics::ROBOT_POSE, &none)?;
        let reference_pose = channel(&mut out, pose, topics::REFERENCE_POSE, &none)?;
        let mut groups = Vec::with_capacity(topics::GROUPS.len());
        for (g, schema) in topics::GROUPS.iter().zip(group_schemas) {
            // the channel's metadata: each field's SI unit
            let meta = g.fields.iter().map(|f| (f.column.to_string(), f.unit.to_string())).collect();
            let id = channel(&mut out, schema, g.topic, &meta)?;
            let fields: Option<Vec<_>> =
                g.fields.iter().map(|f| topics::column_index(f.column).map(|i| (f.column, i))).collect();
            let format = fields.and_then(GroupFormat::new);
            groups.push((id, format.ok_or_else(|| io::Error::other(format!("{}: a field is not a column", g.topic)))?));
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
        // the scans last, so that a recording without a lidar is what it always was
        let scan = match scenario.sensors.lidar {
            Some(_) => {
                let laser = schema(&mut out, "foxglove.LaserScan")?;
                Some(channel(&mut out, laser, topics::SCAN, &none)?)
            }
            None => None,
        };
        // and the controller's model after them (a recording without it is what it was)
        let belief = match (&scenario.sensors.lidar, scenario.sensors.perception) {
            (Some(_), Perception::Lidar) => {
                let grid = schema(&mut out, "foxglove.Grid")?;
                let map = channel(&mut out, grid, topics::CONTROLLER_MAP, &none)?;
                Some((map, channel(&mut out, update, topics::CONTROLLER_PATH, &none)?))
            }
            _ => None,
        };
        let every = options.every.max(1);
        let metadata = BTreeMap::from([
            ("scenario".to_string(), scenario.name.clone()),
            ("scenario_toml".into(), scenario.to_toml()),
            ("record_every".into(), every.to_string()),
            ("wmr_version".into(), env!("CARGO_PKG_VERSION").into()),
        ]);
        out.write_metadata(&Metadata { name: "wmr".into(), metadata })?;
        Ok(Self {
            out: Some(out),
            finished: None,
            channels: Channels {
                tf,
                obstacles_tf,
                robot_pose,
                reference_pose,
                robot_path,
                reference_path,
                scan,
                belief,
            },
            groups,
            scene: scene_messages,
            moving,
            every,
            offered: 0,
            recorded: 0,
            last: None,
            start: None,
            robot_path: PathKeeper::default(),
            reference_path: PathKeeper::default(),
            text: RowText::new(),
            done: false,
            scans: 0,
            scan_text: Vec::new(),
            beliefs: 0,
            beliefs_due: 0,
            cells: Vec::new(),
        })
    }

    /// Finish the file (if [`finish`](Sink::finish) was not called) and return the writer.
    pub fn into_inner(mut self) -> io::Result<W> {
        self.close()?;
        self.finished.take().ok_or_else(|| io::Error::other("the recording was not finished"))
    }

    /// The writer, until the file is finished.
    fn out(&mut self) -> io::Result<&mut FileWriter<W>> {
        self.out.as_mut().ok_or_else(|| io::Error::other("the recording is finished"))
    }

    /// The static scene, at the first recorded row's time `ns`.
    fn start(&mut self, ns: u64) -> io::Result<()> {
        self.start = Some(ns);
        let stamp = Time::from_nanos(ns);
        for (id, mut update) in std::mem::take(&mut self.scene) {
            for e in &mut update.entities {
                e.timestamp = stamp;
            }
            put_json(self.out()?, id, 0, ns, &update)?;
        }
        Ok(())
    }

    fn record(&mut self, row: &Row) -> io::Result<()> {
        let ns = nanos(row.t);
        if self.start.is_none() {
            self.start(ns)?;
        }
        let seq = self.recorded;
        let c = &self.channels;
        let out = self.out.as_mut().ok_or_else(|| io::Error::other("the recording is finished"))?;
        let mut text = self.text.print(&row.values(), json::yaw(row.theta), ns);
        const POSE: usize = json::pose_bound(WORLD.len() + ROBOT.len());
        if row.x.is_finite() && row.y.is_finite() && row.theta.is_finite() {
            let p = Planar { x: text.values[1], y: text.values[2], q: [text.extra[0], text.extra[1]] };
            let mut o = out.begin_message(c.tf, seq, ns, POSE)?;
            json::frame_transform(&mut o, &text.stamp, WORLD, ROBOT, &p);
            let len = o.len();
            out.end_message(len)?;
            let mut o = out.begin_message(c.robot_pose, seq, ns, POSE)?;
            json::pose_in_frame(&mut o, &text.stamp, WORLD, &p);
            let len = o.len();
            out.end_message(len)?;
        }
        if let Some(id) = c.obstacles_tf {
            let bound: usize =
                self.moving.iter().map(|(frame, _)| 1 + json::pose_bound(WORLD.len() + frame.len())).sum();
            let mut xy = Vec::with_capacity(48);
            let mut o = out.begin_message(id, seq, ns, 16 + bound)?;
            o.put(b"{\"transforms\":[");
            for (i, (frame, vel)) in self.moving.iter().enumerate() {
                if i > 0 {
                    o.put(b",");
                }
                // (x and y printed here, the rest of the transform from constants)
                xy.clear();
                text.push_number(&mut xy, vel[0] * row.t);
                let split = xy.len();
                text.push_number(&mut xy, vel[1] * row.t);
                let p = Planar { x: &xy[..split], y: &xy[split..], q: [b"0.0", b"1.0"] };
                json::frame_transform(&mut o, &text.stamp, WORLD, frame, &p);
            }
            o.put(b"]}");
            let len = o.len();
            out.end_message(len)?;
        }
        if row.x_ref.is_finite() && row.y_ref.is_finite() && row.theta_ref.is_finite() {
            let q = text.reference;
            let p = Planar { x: text.values[6], y: text.values[7], q: [q[0].text(), q[1].text()] };
            let mut o = out.begin_message(c.reference_pose, seq, ns, POSE)?;
            json::pose_in_frame(&mut o, &text.stamp, WORLD, &p);
            let len = o.len();
            out.end_message(len)?;
        }
        for (id, format) in &self.groups {
            let mut o = out.begin_message(*id, seq, ns, format.bound)?;
            format.write(&mut o, &text);
            let len = o.len();
            out.end_message(len)?;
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
        put_json(self.out()?, r, 0, ns, &reference)?;
        put_json(self.out()?, p, 0, ns, &robot)?;
        let out = self.out.take().ok_or_else(|| io::Error::other("the recording is finished"))?;
        self.finished = Some(out.finish()?);
        Ok(())
    }
}

/// Write `msg` as JSON on `channel_id` at `ns`: for the messages written once (the scene, the
/// paths), which serde_json prints from the structs of [`foxglove`].
fn put_json<W: Write, T: Serialize>(
    out: &mut FileWriter<W>,
    channel_id: u16,
    sequence: u32,
    ns: u64,
    msg: &T,
) -> io::Result<()> {
    let data = serde_json::to_vec(msg).map_err(io::Error::other)?;
    out.message(channel_id, sequence, ns, &data)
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

    /// `/wmr/scan`: the scan in the world frame, its origin the sensor's true pose (`pose`
    /// composed with the mount), at the scan's time; each range as its shortest `f32` text,
    /// `null` where it is not finite.
    fn scan(&mut self, scan: &Scan<'_>, pose: [f64; 3]) -> io::Result<()> {
        let Some(id) = self.channels.scan else { return Ok(()) };
        if self.done {
            return Err(io::Error::other("the recording is finished"));
        }
        let ns = nanos(scan.time);
        let (s, c) = libm::sincos(pose[2]);
        let [mx, my, myaw] = scan.mount;
        let (x, y, yaw) = (pose[0] + c * mx - s * my, pose[1] + s * mx + c * my, pose[2] + myaw);
        let end = scan.angle_min + scan.ranges.len().saturating_sub(1) as f64 * scan.angle_increment;
        let q = foxglove::Quaternion::yaw(yaw);
        let t = Time::from_nanos(ns);
        let b = &mut self.scan_text;
        b.clear();
        let mut f64s = ryu::Buffer::new();
        let mut num = |b: &mut Vec<u8>, v: f64| {
            if v.is_finite() {
                b.extend_from_slice(f64s.format_finite(v).as_bytes());
            } else {
                b.extend_from_slice(b"null");
            }
        };
        let _ = write!(
            b,
            "{{\"timestamp\":{{\"sec\":{},\"nsec\":{}}},\"frame_id\":\"{WORLD}\",\"pose\":{{\"position\":{{\"x\":",
            t.sec, t.nsec
        );
        num(b, x);
        b.extend_from_slice(b",\"y\":");
        num(b, y);
        b.extend_from_slice(b",\"z\":0.0},\"orientation\":{\"x\":0.0,\"y\":0.0,\"z\":");
        num(b, q.z);
        b.extend_from_slice(b",\"w\":");
        num(b, q.w);
        b.extend_from_slice(b"}},\"start_angle\":");
        num(b, scan.angle_min);
        b.extend_from_slice(b",\"end_angle\":");
        num(b, end);
        b.extend_from_slice(b",\"ranges\":[");
        let mut f32s = ryu::Buffer::new();
        for (i, r) in scan.ranges.iter().enumerate() {
            if i > 0 {
                b.push(b',');
            }
            if r.is_finite() {
                b.extend_from_slice(f32s.format_finite(*r).as_bytes());
            } else {
                b.extend_from_slice(b"null");
            }
        }
        b.extend_from_slice(b"],\"intensities\":[]}");
        let seq = self.scans;
        self.scans = self.scans.wrapping_add(1);
        let out = self.out.as_mut().ok_or_else(|| io::Error::other("the recording is finished"))?;
        out.message(id, seq, ns, &self.scan_text)
    }

    /// `/wmr/controller/map` and `/wmr/controller/path` at [`BELIEF_RATE`]: the map's cells
    /// (its own `cell`, addressed as it addresses them: `floor(x / cell)`) over the smallest
    /// box holding every stored point, [`OCCUPIED`] where a point is stored, 0 elsewhere (one
    /// free cell at the origin when the map is empty); the planned path as one line strip
    /// (`controller/path`, no points without a plan). Both at the tick's time.
    fn belief(&mut self, belief: &Belief<'_>) -> io::Result<()> {
        let Some((map_id, path_id)) = self.channels.belief else { return Ok(()) };
        if self.done {
            return Err(io::Error::other("the recording is finished"));
        }
        if !(belief.time.is_finite() && belief.time * BELIEF_RATE >= self.beliefs_due as f64 - 1e-9) {
            return Ok(());
        }
        self.beliefs_due = (belief.time * BELIEF_RATE + 1e-9).floor() as u64 + 1;
        let ns = nanos(belief.time);
        let stamp = Time::from_nanos(ns);
        let h = belief.map.params().cell;
        let key = |v: f64| (v / h).floor() as i64;
        let (mut lo, mut hi) = ([i64::MAX; 2], [i64::MIN; 2]);
        for (p, _) in belief.map.stored() {
            for a in 0..2 {
                lo[a] = lo[a].min(key(p[a]));
                hi[a] = hi[a].max(key(p[a]));
            }
        }
        if lo[0] > hi[0] {
            (lo, hi) = ([0; 2], [0; 2]);
        }
        // at most the map's own window of cells (a point is never farther from the robot)
        let (nx, ny) = ((hi[0] - lo[0] + 1) as usize, (hi[1] - lo[1] + 1) as usize);
        self.cells.clear();
        self.cells.resize(nx * ny, 0);
        for (p, _) in belief.map.stored() {
            let (i, j) = ((key(p[0]) - lo[0]) as usize, (key(p[1]) - lo[1]) as usize);
            self.cells[j * nx + i] = OCCUPIED;
        }
        let grid = foxglove::Grid {
            timestamp: stamp,
            frame_id: WORLD,
            pose: foxglove::Pose::at(lo[0] as f64 * h, lo[1] as f64 * h, 0.0),
            column_count: nx as u32,
            cell_size: foxglove::Vector2 { x: h, y: h },
            row_stride: nx as u32,
            cell_stride: 1,
            fields: vec![foxglove::PackedElementField { name: "occupied".into(), offset: 0, kind: foxglove::UINT8 }],
            data: foxglove::base64(&self.cells),
        };
        let seq = self.beliefs;
        self.beliefs = self.beliefs.wrapping_add(1);
        put_json(self.out()?, map_id, seq, ns, &grid)?;
        let plan = scene::path("controller/path", belief.path, Color::rgb8(44, 160, 44, 1.0), stamp);
        put_json(self.out()?, path_id, seq, ns, &plan)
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
