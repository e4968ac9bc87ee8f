//! Recordings read back with the `mcap` crate's reader: byte-identical reruns, the bytes
//! `mcap::Writer` writes for the same records, one message per recorded row on every per-row
//! channel, values equal to the rows to the last bit, log times from the simulation clock,
//! decimation, moving obstacles, and the static scene.

use std::collections::BTreeMap;

use wmr_record::{nanos, topics, write_options, write_rows, McapOptions, McapSink, LIBRARY};
use wmr_scenario::{load, Scenario};
use wmr_sim::{Row, Simulation, Sink};

fn scenario(name: &str, sets: &[&str]) -> Scenario {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    load::load(name, &sets, None).unwrap().scenario
}

/// Run `s`, streaming into a recording and keeping the rows.
fn record(s: &Scenario, options: &McapOptions) -> (Vec<u8>, Vec<Row>) {
    struct Keep(Vec<Row>);
    impl Sink for Keep {
        fn row(&mut self, row: &Row) -> std::io::Result<()> {
            self.0.push(*row);
            Ok(())
        }
    }
    let mut sim = Simulation::new(s);
    let mut sink = McapSink::new(Vec::new(), &sim.scenario, options).unwrap();
    let mut keep = Keep(Vec::new());
    sim.run(&mut wmr_sim::sink::Tee(&mut sink, &mut keep)).unwrap();
    (sink.into_inner().unwrap(), keep.0)
}

struct Read {
    /// topic -> (schema name, schema encoding, message encoding)
    channels: BTreeMap<String, (String, String, String)>,
    /// topic -> (log time ns, JSON)
    messages: BTreeMap<String, Vec<(u64, serde_json::Value)>>,
    /// topic -> message texts
    texts: BTreeMap<String, Vec<String>>,
}

/// The number at `path` (keys in the order they appear) in a message's JSON text, parsed
/// exactly (serde_json's default float parsing may be one ulp off; `str::parse` is not).
fn number(text: &str, path: &[&str]) -> f64 {
    let mut rest = text;
    for key in path {
        let k = format!("\"{key}\":");
        let at = rest.find(&k).unwrap_or_else(|| panic!("no {key} in {text}"));
        rest = &rest[at + k.len()..];
    }
    let end = rest.find([',', '}']).unwrap();
    rest[..end].parse().unwrap()
}

fn read(bytes: &[u8]) -> Read {
    let mut channels = BTreeMap::new();
    let mut messages: BTreeMap<String, Vec<(u64, serde_json::Value)>> = BTreeMap::new();
    let mut texts: BTreeMap<String, Vec<String>> = BTreeMap::new();
    for m in mcap::MessageStream::new(bytes).unwrap() {
        let m = m.unwrap();
        let schema = m.channel.schema.as_ref().unwrap();
        channels.insert(
            m.channel.topic.clone(),
            (schema.name.clone(), schema.encoding.clone(), m.channel.message_encoding.clone()),
        );
        assert_eq!(m.log_time, m.publish_time);
        let v: serde_json::Value = serde_json::from_slice(&m.data).unwrap();
        messages.entry(m.channel.topic.clone()).or_default().push((m.log_time, v));
        texts.entry(m.channel.topic.clone()).or_default().push(String::from_utf8(m.data.to_vec()).unwrap());
    }
    Read { channels, messages, texts }
}

fn header_library(bytes: &[u8]) -> String {
    for r in mcap::read::LinearReader::new(bytes).unwrap() {
        if let mcap::records::Record::Header(h) = r.unwrap() {
            return h.library;
        }
    }
    panic!("no header")
}

#[test]
fn reruns_are_byte_identical_and_the_library_is_fixed() {
    let s = scenario("paper", &["simulation.duration=3.0"]);
    let (a, rows) = record(&s, &McapOptions::default());
    let (b, _) = record(&s, &McapOptions::default());
    assert!(a == b, "two runs of the same scenario gave different recordings");
    assert_eq!(header_library(&a), LIBRARY);
    // the same rows written after the run give the same bytes as streaming them
    let c = write_rows(Vec::new(), &Simulation::new(&s).scenario, rows, &McapOptions::default()).unwrap();
    assert!(a == c);
}

/// Every record of `bytes` written again, in the same order, through `mcap::Writer` with the
/// options `McapSink` reproduces.
fn rewritten_by_mcap_writer(bytes: &[u8]) -> Vec<u8> {
    use mcap::records::Record;
    let library = header_library(bytes);
    let mut w = write_options(&library).create(mcap::write::NoSeek::new(Vec::new())).unwrap();
    let mut data_section = true;
    for r in mcap::read::ChunkFlattener::new(bytes).unwrap() {
        match r.unwrap() {
            Record::Schema { header, data } if data_section => {
                assert_eq!(w.add_schema(&header.name, &header.encoding, &data).unwrap(), header.id);
            }
            Record::Channel(c) if data_section => {
                assert_eq!(w.add_channel(c.schema_id, &c.topic, &c.message_encoding, &c.metadata).unwrap(), c.id);
            }
            Record::Metadata(m) => w.write_metadata(&m).unwrap(),
            Record::Message { header, data } => w.write_to_known_channel(&header, &data).unwrap(),
            Record::DataEnd(_) => data_section = false,
            _ => {}
        }
    }
    w.finish().unwrap();
    w.into_inner().into_inner()
}

#[test]
fn the_bytes_mcap_writer_writes_for_the_same_records() {
    // the paper for 30 s (over a hundred chunks), and complex with a moving obstacle
    let paper = scenario("paper", &["simulation.duration=30.0"]);
    let complex = scenario("complex", &["simulation.duration=2.0", "obstacles[0].velocity=[0.1, -0.05]"]);
    for (s, every) in [(&paper, 1), (&paper, 7), (&complex, 1)] {
        let (bytes, _) = record(s, &McapOptions { every });
        let again = rewritten_by_mcap_writer(&bytes);
        assert_eq!(again.len(), bytes.len(), "{} every {every}", s.name);
        assert!(again == bytes, "{} every {every}: mcap::Writer wrote other bytes", s.name);
    }
    // and the summary is what the indexed reader expects
    let (bytes, rows) = record(&paper, &McapOptions::default());
    let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
    assert!(summary.chunk_indexes.len() > 100);
    let stats = summary.stats.clone().unwrap();
    assert_eq!(stats.message_start_time, 0);
    assert_eq!(stats.message_end_time, nanos(rows.last().unwrap().t));
    let id = summary.channels.values().find(|c| c.topic == "/wmr/error").unwrap().id;
    assert_eq!(stats.channel_message_counts[&id], rows.len() as u64);
    // messages read through the chunk and message indexes: those of one chunk, in time order
    let index = &summary.chunk_indexes[50];
    let n = summary.read_message_indexes(&bytes, index).unwrap().values().map(Vec::len).sum::<usize>();
    assert!(n > 100, "{n} messages in chunk 50");
}

#[test]
fn every_row_on_every_per_row_channel_with_the_rows_values() {
    let s = scenario("paper", &["simulation.duration=2.0"]);
    let (bytes, rows) = record(&s, &McapOptions::default());
    assert_eq!(rows.len(), 2001);
    let r = read(&bytes);
    for (topic, (schema, enc, msg_enc)) in &r.channels {
        assert_eq!(enc, "jsonschema", "{topic}");
        assert_eq!(msg_enc, "json", "{topic}");
        let expected = match topic.as_str() {
            topics::TF => "foxglove.FrameTransform",
            topics::ROBOT_POSE | topics::REFERENCE_POSE => "foxglove.PoseInFrame",
            t if t.starts_with("/wmr/obstacles") || t.ends_with("/path") || t.ends_with("/footprint") => {
                "foxglove.SceneUpdate"
            }
            t => topics::GROUPS.iter().find(|g| g.topic == t).unwrap_or_else(|| panic!("{t}")).schema_name,
        };
        assert_eq!(schema, expected, "{topic}");
    }
    // 4 per-row structured topics but no obstacle transforms (the paper's obstacle is static),
    // 8 groups, 6 scene topics
    assert_eq!(r.channels.len(), 3 + 8 + 6);
    assert!(!r.channels.contains_key(topics::OBSTACLES_TF));
    for topic in [topics::TF, topics::ROBOT_POSE, topics::REFERENCE_POSE] {
        let m = &r.messages[topic];
        assert_eq!(m.len(), rows.len(), "{topic}");
        for (i, (t, _)) in m.iter().enumerate() {
            assert_eq!(*t, i as u64 * 1_000_000, "{topic}: log time of row {i}");
        }
    }
    for g in topics::GROUPS {
        let m = &r.messages[g.topic];
        assert_eq!(m.len(), rows.len(), "{}", g.topic);
        for ((row, (t, msg)), text) in rows.iter().zip(m).zip(&r.texts[g.topic]) {
            assert_eq!(*t, nanos(row.t));
            assert_eq!(msg.as_object().unwrap().len(), g.fields.len());
            for f in g.fields {
                let want = row.values()[topics::column_index(f.column).unwrap()];
                let got = number(text, &[f.column]);
                assert!(got.to_bits() == want.to_bits(), "{}.{} at t = {}: {got} != {want}", g.topic, f.column, row.t);
            }
        }
    }
    // the poses are the rows' (x, y, theta) and (x_ref, y_ref, theta_ref)
    for ((row, (_, p)), text) in rows.iter().zip(&r.messages[topics::ROBOT_POSE]).zip(&r.texts[topics::ROBOT_POSE]) {
        assert_eq!(p["frame_id"], "world");
        assert_eq!(number(text, &["pose", "position", "x"]), row.x);
        assert_eq!(number(text, &["pose", "position", "y"]), row.y);
        let (qz, qw) = (number(text, &["orientation", "z"]), number(text, &["orientation", "w"]));
        let yaw = 2.0 * qz.atan2(qw);
        assert!(wmr_core::math::wrap_angle(yaw - row.theta).abs() < 1e-12);
    }
    for ((row, (_, tf)), text) in rows.iter().zip(&r.messages[topics::TF]).zip(&r.texts[topics::TF]) {
        assert_eq!((tf["parent_frame_id"].as_str(), tf["child_frame_id"].as_str()), (Some("world"), Some("robot")));
        assert_eq!(number(text, &["translation", "x"]), row.x);
        assert_eq!(number(text, &["translation", "y"]), row.y);
        let ns = nanos(row.t);
        assert_eq!(
            tf["timestamp"]["sec"].as_u64().unwrap() * 1_000_000_000 + tf["timestamp"]["nsec"].as_u64().unwrap(),
            ns
        );
    }
    for (row, text) in rows.iter().zip(&r.texts[topics::REFERENCE_POSE]) {
        assert_eq!(number(text, &["pose", "position", "x"]), row.x_ref);
        assert_eq!(number(text, &["pose", "position", "y"]), row.y_ref);
    }
    // the scene: once each, at the start
    for topic in [topics::OBSTACLES, topics::AVOIDANCE, topics::DETECTION, topics::ROBOT_FOOTPRINT] {
        let m = &r.messages[topic];
        assert_eq!(m.len(), 1, "{topic}");
        assert_eq!(m[0].0, 0);
    }
    let path = &r.messages[topics::ROBOT_PATH];
    assert_eq!(path.len(), 1);
    assert_eq!(path[0].0, 0, "the path is stamped at the start so that it shows from there");
    let pts = path[0].1["entities"][0]["lines"][0]["points"].as_array().unwrap();
    assert_eq!(pts.len(), rows.len(), "2001 rows fit under PATH_POINTS: every row is a point");
    assert_eq!(number(&r.texts[topics::ROBOT_PATH][0], &["points", "x"]), rows[0].x);
}

#[test]
fn regions_are_at_d_s_and_d_d_from_the_paper_obstacle() {
    let s = scenario("paper", &["simulation.duration=0.01"]);
    let (bytes, _) = record(&s, &McapOptions::default());
    let r = read(&bytes);
    // the paper's obstacle: centre (3.0, 1.8), radius 0.2, d_s = 0.3, d_d = 0.6 (SPEC S5)
    for (topic, radius) in [(topics::OBSTACLES, 0.2), (topics::AVOIDANCE, 0.5), (topics::DETECTION, 0.8)] {
        let e = &r.messages[topic][0].1["entities"][0];
        assert_eq!(e["frame_id"], "world");
        let outline = e["lines"][0]["points"].as_array().unwrap();
        assert_eq!(outline.len(), wmr_record::scene::TURN_POINTS);
        for p in outline {
            let d = (p["x"].as_f64().unwrap() - 3.0).hypot(p["y"].as_f64().unwrap() - 1.8);
            assert!((d - radius).abs() < 1e-12, "{topic}: {d}");
        }
        let fill = &e["triangles"][0];
        let alpha = fill["color"]["a"].as_f64().unwrap();
        if topic == topics::OBSTACLES {
            assert_eq!(alpha, 1.0);
        } else {
            assert!(alpha > 0.0 && alpha < 1.0, "{topic}: translucent");
        }
    }
}

#[test]
fn decimation_keeps_every_nth_row_and_the_last() {
    let s = scenario("paper", &["simulation.duration=1.0"]);
    let (bytes, rows) = record(&s, &McapOptions { every: 7 });
    assert_eq!(rows.len(), 1001);
    let r = read(&bytes);
    let want: Vec<u64> = (0..1001).filter(|k| k % 7 == 0 || *k == 1000).map(|k| k * 1_000_000).collect();
    for topic in [topics::TF, "/wmr/error"] {
        let got: Vec<u64> = r.messages[topic].iter().map(|m| m.0).collect();
        assert_eq!(got, want, "{topic}");
    }
}

#[test]
fn every_obstacle_kind_and_moving_obstacles() {
    // complex: circles, rectangles, polygons and a wall; the first circle made to drift
    let s = scenario("complex", &["simulation.duration=0.5", "obstacles[0].velocity=[0.1, -0.05]"]);
    let (bytes, rows) = record(&s, &McapOptions::default());
    let r = read(&bytes);
    let n = s.obstacles.len();
    for topic in [topics::OBSTACLES, topics::AVOIDANCE, topics::DETECTION] {
        let entities = r.messages[topic][0].1["entities"].as_array().unwrap().clone();
        assert_eq!(entities.len(), n, "{topic}");
        for (i, e) in entities.iter().enumerate() {
            assert_eq!(e["frame_id"], if i == 0 { "obstacle_0" } else { "world" });
            assert_eq!(e["frame_locked"], i == 0);
            assert!(!e["triangles"].as_array().unwrap().is_empty(), "{topic} {i}: filled");
        }
    }
    let tfs = &r.messages[topics::OBSTACLES_TF];
    assert_eq!(tfs.len(), rows.len());
    for ((row, (_, m)), text) in rows.iter().zip(tfs).zip(&r.texts[topics::OBSTACLES_TF]) {
        let tf = &m["transforms"][0];
        assert_eq!(tf["child_frame_id"], "obstacle_0");
        assert_eq!(number(text, &["translation", "x"]), 0.1 * row.t);
        assert_eq!(number(text, &["translation", "y"]), -0.05 * row.t);
    }
}

#[test]
fn values_that_are_not_finite_are_null() {
    let mut s = scenario("paper", &["simulation.duration=0.01"]);
    s.obstacles.clear();
    let (bytes, rows) = record(&s, &McapOptions::default());
    assert!(rows[0].clearance.is_infinite());
    let r = read(&bytes);
    assert!(r.messages["/wmr/avoidance"].iter().all(|m| m.1["clearance"].is_null() && m.1["distance"].is_null()));
    assert!(r.messages["/wmr/avoidance"].iter().all(|m| m.1["potential"] == 0.0));
    assert!(r.messages[topics::OBSTACLES][0].1["entities"].as_array().unwrap().is_empty());
}

/// A lidar run: one `foxglove.LaserScan` per scan on `/wmr/scan`, at the scan's time, in the
/// world frame at the sensor's true pose, the ranges those the sink was handed (as `f32`, `null`
/// where not finite), and every message valid against the schema's required fields; without a
/// lidar there is no such channel (and `the_bytes_mcap_writer_writes_for_the_same_records`
/// still holds with one).
#[test]
fn lidar_scans_are_laser_scans() {
    struct Scans(Vec<(f64, Vec<f32>, [f64; 3])>);
    impl Sink for Scans {
        fn row(&mut self, _row: &Row) -> std::io::Result<()> {
            Ok(())
        }
        fn scan(&mut self, scan: &wmr_nav::scan::Scan<'_>, pose: [f64; 3]) -> std::io::Result<()> {
            self.0.push((scan.time, scan.ranges.to_vec(), pose));
            Ok(())
        }
    }
    let text = format!(
        "{}\n[sensors.lidar]\nbeams = 90\nmount = [0.1, 0.0, 10.0]\nrange_max = 3.0\n",
        wmr_scenario::shipped::find("complex").unwrap().text
    );
    let s = load::from_str(&text, "complex-lidar", &["simulation.duration=2.0".to_string()]).unwrap().scenario;
    assert!(s.sensors.lidar.is_some());
    let mut sim = Simulation::new(&s);
    let mut sink = McapSink::new(Vec::new(), &sim.scenario, &McapOptions::default()).unwrap();
    let mut keep = Scans(Vec::new());
    sim.run(&mut wmr_sim::sink::Tee(&mut sink, &mut keep)).unwrap();
    let bytes = sink.into_inner().unwrap();
    let got = read(&bytes);
    assert_eq!(got.channels[topics::SCAN], ("foxglove.LaserScan".into(), "jsonschema".into(), "json".into()));
    let msgs = &got.messages[topics::SCAN];
    assert_eq!(msgs.len(), 41);
    assert_eq!(msgs.len(), keep.0.len());
    let schema: serde_json::Value =
        serde_json::from_str(wmr_record::foxglove::schema("foxglove.LaserScan").unwrap()).unwrap();
    let required: Vec<&str> = schema["required"].as_array().unwrap().iter().map(|v| v.as_str().unwrap()).collect();
    let mut nulls = 0;
    for ((ns, m), (t, ranges, pose)) in msgs.iter().zip(&keep.0) {
        assert_eq!(*ns, nanos(*t));
        for k in &required {
            assert!(m.get(*k).is_some(), "no {k}");
        }
        assert_eq!(m["frame_id"], "world");
        let (x, y) = (m["pose"]["position"]["x"].as_f64().unwrap(), m["pose"]["position"]["y"].as_f64().unwrap());
        let (st, ct) = pose[2].sin_cos();
        assert!((x - (pose[0] + 0.1 * ct)).abs() < 1e-12 && (y - (pose[1] + 0.1 * st)).abs() < 1e-12);
        let yaw = 2.0
            * m["pose"]["orientation"]["z"].as_f64().unwrap().atan2(m["pose"]["orientation"]["w"].as_f64().unwrap());
        let d = (yaw - pose[2] - 10f64.to_radians()).rem_euclid(std::f64::consts::TAU);
        // (the angle between them, either way round)
        assert!(d.min(std::f64::consts::TAU - d) < 1e-9, "{yaw} {pose:?}");
        let start = m["start_angle"].as_f64().unwrap();
        let end = m["end_angle"].as_f64().unwrap();
        assert!((start + 135f64.to_radians()).abs() < 1e-12 && (end - 135f64.to_radians()).abs() < 1e-12);
        let rs = m["ranges"].as_array().unwrap();
        assert_eq!(rs.len(), 90);
        for (v, r) in rs.iter().zip(ranges) {
            if r.is_finite() {
                assert_eq!(v.as_f64().unwrap() as f32, *r);
            } else {
                assert!(v.is_null());
                nulls += 1;
            }
        }
        assert_eq!(m["intensities"], serde_json::json!([]));
    }
    // at 3 m, many beams see nothing (+inf), and 1 % drop out (NaN): both null
    assert!(nulls > 0);
    // the controller does not see through this lidar: its model is not recorded
    assert!(!got.channels.contains_key(topics::CONTROLLER_MAP) && !got.channels.contains_key(topics::CONTROLLER_PATH));
    let no_lidar = record(&scenario("complex", &["simulation.duration=1.0"]), &McapOptions::default()).0;
    assert!(!read(&no_lidar).channels.contains_key(topics::SCAN));
}

/// Standard base64 (RFC 4648, padded) back to bytes.
fn unbase64(text: &str) -> Vec<u8> {
    use base64::Engine as _;
    base64::engine::general_purpose::STANDARD.decode(text).expect("padded standard base64")
}

/// A run seeing through its lidar (`scenarios/narrow.toml`, 3 s): `/wmr/controller/map` is a
/// `foxglove.Grid` at `BELIEF_RATE` (the first scan at or after each 0.5 s), in the world frame,
/// whose occupied cells are exactly the cells of the points the controller's map held at that
/// tick, and `/wmr/controller/path` the goal planner's path then; a lidar that the controller
/// does not see through (`lidar_scans_are_laser_scans`'s) records neither.
#[test]
fn the_controllers_local_map_and_plan_at_two_hertz() {
    type Snapshot = (f64, std::collections::BTreeSet<(i64, i64)>, Vec<[f64; 2]>, f64);
    struct Beliefs(Vec<Snapshot>);
    impl Sink for Beliefs {
        fn row(&mut self, _row: &Row) -> std::io::Result<()> {
            Ok(())
        }
        fn belief(&mut self, b: &wmr_sim::Belief<'_>) -> std::io::Result<()> {
            let h = b.map.params().cell;
            let cells = b.map.stored().map(|(p, _)| ((p[0] / h).floor() as i64, (p[1] / h).floor() as i64)).collect();
            self.0.push((b.time, cells, b.path.to_vec(), h));
            Ok(())
        }
    }
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenarios/narrow.toml");
    let s = load::load(path, &["simulation.duration=3.0".to_string()], None).unwrap().scenario;
    let mut sim = Simulation::new(&s);
    let mut sink = McapSink::new(Vec::new(), &sim.scenario, &McapOptions::default()).unwrap();
    let mut keep = Beliefs(Vec::new());
    sim.run(&mut wmr_sim::sink::Tee(&mut sink, &mut keep)).unwrap();
    let got = read(&sink.into_inner().unwrap());
    assert_eq!(got.channels[topics::CONTROLLER_MAP], ("foxglove.Grid".into(), "jsonschema".into(), "json".into()));
    assert_eq!(
        got.channels[topics::CONTROLLER_PATH],
        ("foxglove.SceneUpdate".into(), "jsonschema".into(), "json".into())
    );
    // the sink was offered one belief per scan (20 Hz over 3 s: 61); 2 Hz of them are recorded
    assert_eq!(keep.0.len(), 61);
    let maps = &got.messages[topics::CONTROLLER_MAP];
    let plans = &got.messages[topics::CONTROLLER_PATH];
    let times: Vec<u64> = maps.iter().map(|(ns, _)| *ns).collect();
    assert_eq!(times, (0..=6).map(|k| k * 500_000_000).collect::<Vec<u64>>());
    assert_eq!(plans.iter().map(|(ns, _)| *ns).collect::<Vec<_>>(), times);
    let schema: serde_json::Value =
        serde_json::from_str(wmr_record::foxglove::schema("foxglove.Grid").unwrap()).unwrap();
    let required: Vec<&str> = schema["required"].as_array().unwrap().iter().map(|v| v.as_str().unwrap()).collect();
    let mut occupied_total = 0;
    for ((ns, m), (_, plan)) in maps.iter().zip(plans) {
        let (t, cells, path, h) = keep.0.iter().find(|b| nanos(b.0) == *ns).expect("a belief at the message's time");
        assert_eq!(nanos(*t), *ns);
        for k in &required {
            assert!(m.get(*k).is_some(), "no {k}");
        }
        assert_eq!(m["frame_id"], "world");
        assert_eq!((m["cell_size"]["x"].as_f64().unwrap(), m["cell_size"]["y"].as_f64().unwrap()), (*h, *h));
        assert_eq!(m["cell_stride"], 1);
        assert_eq!(m["fields"], serde_json::json!([{"name": "occupied", "offset": 0, "type": 1}]));
        let nx = m["column_count"].as_u64().unwrap() as usize;
        assert_eq!(m["row_stride"].as_u64().unwrap() as usize, nx);
        let data = unbase64(m["data"].as_str().unwrap());
        assert_eq!(data.len() % nx, 0);
        let (x0, y0) = (m["pose"]["position"]["x"].as_f64().unwrap(), m["pose"]["position"]["y"].as_f64().unwrap());
        let (k0, l0) = ((x0 / h).round() as i64, (y0 / h).round() as i64);
        assert!((x0 - k0 as f64 * h).abs() < 1e-9 && (y0 - l0 as f64 * h).abs() < 1e-9, "on the map's cell lattice");
        assert_eq!(m["pose"]["orientation"], serde_json::json!({"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}));
        let mut drawn = std::collections::BTreeSet::new();
        for (i, v) in data.iter().enumerate() {
            match v {
                0 => {}
                100 => {
                    drawn.insert((k0 + (i % nx) as i64, l0 + (i / nx) as i64));
                }
                _ => panic!("cell value {v}"),
            }
        }
        assert_eq!(&drawn, cells, "at {ns} ns the grid's occupied cells are the map's");
        occupied_total += drawn.len();
        let (e,) = (&plan["entities"][0],);
        assert_eq!(e["id"], "controller/path");
        let pts = e["lines"][0]["points"].as_array().unwrap();
        assert_eq!(pts.len(), path.len());
        for (q, p) in pts.iter().zip(path) {
            // (serde_json's float parsing may be an ulp off the printed shortest digits)
            let (x, y) = (q["x"].as_f64().unwrap(), q["y"].as_f64().unwrap());
            assert!((x - p[0]).abs() < 1e-12 && (y - p[1]).abs() < 1e-12, "{q} vs {p:?}");
        }
    }
    // the map saw the field (hundreds of points from the first scan on) and the goal planner planned
    assert!(occupied_total > 7 * 100, "{occupied_total}");
    assert!(plans.iter().skip(1).all(|(_, p)| p["entities"][0]["lines"][0]["points"].as_array().unwrap().len() >= 2));
}
