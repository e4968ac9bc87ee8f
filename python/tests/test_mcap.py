"""`wmr run paper --mcap` read with the PyPI `mcap` reader (issue 16): every channel's schema
name and encodings, every message valid against its schema (the files committed in
crates/record/schemas/), one message per logged tick on every per-tick channel, at the
simulation clock, with the values of trajectory.csv to the last printed digit (every column is
a field of one of eight group topics); reruns and `Result.to_mcap` give the same bytes."""

import csv
import hashlib
import json
import math
from collections import Counter
from pathlib import Path

import jsonschema
import jsonschema_rs
import pytest
from mcap.reader import make_reader

import wmr

REPO = Path(__file__).resolve().parents[2]
SCHEMAS = REPO / "crates" / "record" / "schemas"

# topic -> schema name; every column of trajectory.csv but t is a field of one group topic
STRUCTURED = {
    "/wmr/tf": "foxglove.FrameTransform",
    "/wmr/robot/pose": "foxglove.PoseInFrame",
    "/wmr/reference/pose": "foxglove.PoseInFrame",
}
SCENE = {
    "/wmr/obstacles": "foxglove.SceneUpdate",
    "/wmr/obstacles/avoidance": "foxglove.SceneUpdate",
    "/wmr/obstacles/detection": "foxglove.SceneUpdate",
    "/wmr/robot/footprint": "foxglove.SceneUpdate",
    "/wmr/robot/path": "foxglove.SceneUpdate",
    "/wmr/reference/path": "foxglove.SceneUpdate",
}
# topic -> (schema name, fields in the order the messages print them)
GROUPS = {
    "/wmr/state": ("wmr.State", ["x", "y", "theta", "v", "omega"]),
    "/wmr/reference": ("wmr.Reference", ["x_ref", "y_ref", "theta_ref"]),
    "/wmr/error": ("wmr.Error", ["e_x", "e_y", "e_theta", "e_heading"]),
    "/wmr/command": ("wmr.Command", ["v_r", "omega_r"]),
    "/wmr/torque": ("wmr.Torque", ["tau_r", "tau_l"]),
    "/wmr/observer": ("wmr.Observer", ["eso_v", "eso_omega", "eso_f_v", "eso_f_omega"]),
    "/wmr/lumped": ("wmr.Lumped", ["f_v", "f_omega"]),
    "/wmr/avoidance": ("wmr.Avoidance", ["clearance", "distance", "potential"]),
}


def schema_file(name):
    if name.startswith("wmr."):
        return SCHEMAS / "wmr" / f"{name}.json"
    return SCHEMAS / "foxglove" / (name.removeprefix("foxglove.") + ".json")


@pytest.fixture(scope="module")
def paper(wmr_bin, tmp_path_factory):
    """`wmr run paper --mcap` twice: (folder of the first run, folder of the second)."""
    import subprocess

    dirs = []
    for name in ("a", "b"):
        d = tmp_path_factory.mktemp(f"paper-mcap-{name}")
        p = subprocess.run([str(wmr_bin), "run", "paper", "--out", str(d), "--mcap", "-q"], capture_output=True, text=True)
        assert p.returncode == 0, p.stderr
        dirs.append(d)
    return dirs


def read_csv_text(path):
    with open(path, newline="") as f:
        rows = csv.reader(f)
        header = next(rows)
        return header, list(rows)


def test_every_column_but_t_is_in_one_group():
    fields = [f for _, group in GROUPS.values() for f in group]
    assert sorted(fields) == sorted(wmr.COLUMNS[1:])


def test_channels_schemas_and_encodings(paper):
    with open(paper[0] / "run.mcap", "rb") as f:
        reader = make_reader(f)
        assert reader.get_header().library == "wmr"
        summary = reader.get_summary()
    topics = {}
    for ch in summary.channels.values():
        schema = summary.schemas[ch.schema_id]
        assert ch.message_encoding == "json", ch.topic
        assert schema.encoding == "jsonschema", ch.topic
        # the schema in the file is the one committed in the repository, byte for byte
        assert schema.data == schema_file(schema.name).read_bytes(), ch.topic
        topics[ch.topic] = schema.name
        if ch.topic in GROUPS:
            # the channel's metadata gives each field's SI unit
            assert sorted(ch.metadata) == sorted(GROUPS[ch.topic][1]), ch.topic
            assert ch.metadata.get("tau_r", "N m") == "N m" and ch.metadata.get("v", "m/s") == "m/s"
            # the schema: an object of exactly these fields, each a number or null
            s = json.loads(schema.data)
            assert s["required"] == GROUPS[ch.topic][1] and s["additionalProperties"] is False
            assert all(p["type"] == ["number", "null"] for p in s["properties"].values())
    expected = {**STRUCTURED, **SCENE, **{t: name for t, (name, _) in GROUPS.items()}}
    # the paper's obstacle is static: no /wmr/obstacles/tf
    assert topics == expected


def test_every_message_is_valid_and_equals_trajectory_csv(paper):
    header, rows = read_csv_text(paper[0] / "trajectory.csv")
    assert tuple(header) == wmr.COLUMNS
    assert len(rows) == 60001
    col = {name: i for i, name in enumerate(header)}
    ns = [int(round(float(r[0]) * 1e9)) for r in rows]
    validators = {}
    counts = Counter()
    cols = {topic: [col[f] for f in fields] for topic, (_, fields) in GROUPS.items()}
    keys = {topic: [f'"{f}":'.encode() for f in fields] for topic, (_, fields) in GROUPS.items()}
    with open(paper[0] / "run.mcap", "rb") as f:
        reader = make_reader(f)
        stats = reader.get_summary().statistics
        # in file order: each topic's messages are in time order
        for schema, channel, message in reader.iter_messages(log_time_order=False):
            if schema.id not in validators:
                s = json.loads(schema.data)
                # the schema is a valid JSON Schema (checked by jsonschema); the messages are
                # checked by jsonschema-rs, a compiled validator of the same drafts: jsonschema
                # took some 40 s for the 660 000 messages, jsonschema-rs takes 2 s
                jsonschema.validators.validator_for(s).check_schema(s)
                validators[schema.id] = jsonschema_rs.validator_for(s)
            msg = json.loads(message.data)
            v = validators[schema.id]
            if not v.is_valid(msg):
                v.validate(msg)  # raises, with the reason
            topic = channel.topic
            k = counts[topic]
            counts[topic] += 1
            assert message.publish_time == message.log_time
            if topic in SCENE:
                assert message.log_time == 0, topic
                continue
            row = rows[k]
            assert message.log_time == ns[k], f"{topic} message {k}"
            if topic in GROUPS:
                # the same digits as trajectory.csv, null where it has inf or NaN
                texts = [row[i] for i in cols[topic]]
                values = [t.encode() if math.isfinite(float(t)) else b"null" for t in texts]
                want = b"{" + b",".join(k + v for k, v in zip(keys[topic], values)) + b"}"
                assert message.data == want, f"{topic} at t = {row[0]}"
                continue
            stamp = msg["timestamp"]
            assert stamp["sec"] * 10**9 + stamp["nsec"] == ns[k]
            if topic == "/wmr/tf":
                assert (msg["parent_frame_id"], msg["child_frame_id"]) == ("world", "robot")
                p, q = msg["translation"], msg["rotation"]
                x, y, th = (float(row[col[c]]) for c in ("x", "y", "theta"))
            else:
                assert msg["frame_id"] == "world"
                p, q = msg["pose"]["position"], msg["pose"]["orientation"]
                names = ("x", "y", "theta") if topic == "/wmr/robot/pose" else ("x_ref", "y_ref", "theta_ref")
                x, y, th = (float(row[col[c]]) for c in names)
            assert (p["x"], p["y"], p["z"]) == (x, y, 0.0), f"{topic} at t = {row[0]}"
            assert q["x"] == 0.0 and q["y"] == 0.0
            assert abs(q["z"] - math.sin(th / 2)) < 1e-15 and abs(q["w"] - math.cos(th / 2)) < 1e-15
    for topic in [*STRUCTURED, *GROUPS]:
        assert counts[topic] == len(rows), topic
    for topic in SCENE:
        assert counts[topic] == 1, topic
    assert sum(stats.channel_message_counts.values()) == sum(counts.values())
    # the validators are not vacuous: a field of the wrong type, a missing or an extra field,
    # a negative stamp fail
    by_name = {json.loads(s.data)["title"]: validators[s.id] for s in reader_schemas(paper[0])}
    error = {"e_x": 0.1, "e_y": None, "e_theta": 0.0, "e_heading": -1.5}
    assert by_name["wmr.Error"].is_valid(error)
    for bad in [{**error, "e_x": "0.1"}, {k: v for k, v in error.items() if k != "e_y"}, {**error, "t": 1.0}]:
        assert not by_name["wmr.Error"].is_valid(bad), bad
    pose = {"timestamp": {"sec": -1, "nsec": 0}, "frame_id": "world",
            "pose": {"position": {"x": 0, "y": 0, "z": 0}, "orientation": {"x": 0, "y": 0, "z": 0, "w": 1}}}
    assert not by_name["foxglove.PoseInFrame"].is_valid(pose)
    assert by_name["foxglove.PoseInFrame"].is_valid({**pose, "timestamp": {"sec": 1, "nsec": 0}})


def reader_schemas(folder):
    with open(folder / "run.mcap", "rb") as f:
        return list(make_reader(f).get_summary().schemas.values())


def test_the_scene_shows_the_paper_world(paper):
    with open(paper[0] / "run.mcap", "rb") as f:
        scene = {
            ch.topic: json.loads(m.data)
            for _, ch, m in make_reader(f).iter_messages(topics=list(SCENE))
        }
    # the obstacle: centre (3.0, 1.8), radius 0.2; its regions at d_s = 0.3 and d_d = 0.6 from the surface
    for topic, radius in [("/wmr/obstacles", 0.2), ("/wmr/obstacles/avoidance", 0.5), ("/wmr/obstacles/detection", 0.8)]:
        (e,) = scene[topic]["entities"]
        assert e["frame_id"] == "world" and e["id"].startswith("obstacle/0")
        pts = e["lines"][0]["points"]
        assert all(abs(math.hypot(p["x"] - 3.0, p["y"] - 1.8) - radius) < 1e-12 for p in pts), topic
        alpha = e["triangles"][0]["color"]["a"]
        assert (alpha == 1.0) if topic == "/wmr/obstacles" else (0.0 < alpha < 1.0), topic
    (robot,) = scene["/wmr/robot/footprint"]["entities"]
    assert robot["frame_id"] == "robot" and robot["frame_locked"] is True
    assert robot["cylinders"][0]["size"]["x"] == 2 * 0.25
    # the whole path, evenly thinned to at most 4096 points, from the first row to the last
    _, rows = read_csv_text(paper[0] / "trajectory.csv")
    path = scene["/wmr/robot/path"]["entities"][0]["lines"][0]["points"]
    assert 2048 <= len(path) <= 4097
    assert (path[0]["x"], path[0]["y"]) == (float(rows[0][1]), float(rows[0][2]))
    assert (path[-1]["x"], path[-1]["y"]) == (float(rows[-1][1]), float(rows[-1][2]))


def test_the_layout_shows_topics_the_recording_has(paper, narrow):
    """docs/recordings-layout.json names only topics of a recording (the paper's, or a lidar
    run's: the scans, the local map and the planned path), shows every scene topic of both, and
    plots fields of the group topics (`/wmr/error.e_x`)."""
    layout = json.loads((REPO / "docs" / "recordings-layout.json").read_text())

    def topics_of(folder):
        with open(folder / "run.mcap", "rb") as f:
            return {ch.topic for ch in make_reader(f).get_summary().channels.values()}

    paper_topics, lidar_topics = topics_of(paper[0]), topics_of(narrow)
    topics = paper_topics | lidar_topics
    panels = layout["configById"]
    three_d = [c for k, c in panels.items() if k.startswith("3D!")]
    assert three_d and all(set(c["topics"]) <= topics for c in three_d)
    # the lidar run's own topics are in the 3D panel, so Foxglove draws what the robot saw and
    # believed beside the truth
    lidar_only = lidar_topics - paper_topics
    assert {"/wmr/scan", "/wmr/controller/map", "/wmr/controller/path"} <= lidar_only, lidar_only
    assert all(lidar_only <= set(c["topics"]) for c in three_d), lidar_only
    plotted = [p["value"] for k, c in panels.items() if k.startswith("Plot!") for p in c["paths"]]
    series = [v for v in plotted if not v.replace(".", "", 1).isdigit()]
    assert series, plotted
    for v in series:
        topic, _, field = v.partition(".")
        assert topic in GROUPS and field in GROUPS[topic][1], v
    # every column is plotted somewhere, but the reference pose and the robot's position
    plotted_fields = {v.partition(".")[2] for v in series}
    assert set(wmr.COLUMNS[1:]) - plotted_fields <= {"x", "y", "theta", "x_ref", "y_ref", "theta_ref"}
    # every panel the layout tree or a tab places has a configuration, and every one is placed
    def leaves(node):
        if isinstance(node, str):
            yield node
        elif node:
            yield from leaves(node["first"])
            yield from leaves(node["second"])

    placed = list(leaves(layout["layout"]))
    for k in list(placed):
        if k.startswith("Tab!"):
            placed += [p for tab in panels[k]["tabs"] for p in leaves(tab["layout"])]
    assert sorted(placed) == sorted(panels)


def sha256(path):
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def test_reruns_and_to_mcap_are_byte_identical(paper, tmp_path):
    assert sha256(paper[0] / "run.mcap") == sha256(paper[1] / "run.mcap")
    out = tmp_path / "py.mcap"
    wmr.run("paper").to_mcap(out)
    assert sha256(out) == sha256(paper[0] / "run.mcap")
    assert not list(tmp_path.glob("*.tmp")), "written atomically: no temporary file left"


def test_to_mcap_decimates_and_reports_misuse(tmp_path):
    short = wmr.load("paper", simulation__duration=1.0)
    r = wmr.run(short)
    out = tmp_path / "every7.mcap"
    r.to_mcap(out, every=7)
    with open(out, "rb") as f:
        times = [m.log_time for _, _, m in make_reader(f).iter_messages(topics=["/wmr/error"])]
    assert times == [k * 10**6 for k in range(1001) if k % 7 == 0 or k == 1000]
    with pytest.raises(ValueError, match="every"):
        r.to_mcap(out, every=0)
    with pytest.raises(ValueError, match="trajectory=False"):
        wmr.run(short, trajectory=False).to_mcap(out)
    with pytest.raises(OSError, match="cannot write"):
        r.to_mcap(tmp_path / "no-such-folder" / "x.mcap")


def test_run_without_mcap_writes_no_recording(cli, tmp_path):
    cli("run", "paper", "--set", "simulation.duration=0.5", "--out", "o", "-q", check=0)
    assert not (tmp_path / "o" / "run.mcap").exists()
    p = cli("run", "paper", "--mcap-every", "5", "--out", "o", "-q")
    assert p.returncode == 2 and "--mcap" in p.stderr


@pytest.fixture(scope="module")
def narrow(wmr_bin, tmp_path_factory):
    """`wmr run scenarios/narrow.toml --mcap` for 2 s: the folder of a lidar run (nothing known
    but scans), whose recording has the scans, the local map and the planned path."""
    import subprocess

    d = tmp_path_factory.mktemp("narrow-mcap")
    p = subprocess.run(
        [str(wmr_bin), "run", str(REPO / "scenarios" / "narrow.toml"), "--out", str(d), "--mcap", "-q",
         "--set", "simulation.duration=2.0"],
        capture_output=True, text=True,
    )
    assert p.returncode == 0, p.stderr
    return d


def test_a_lidar_run_records_the_controllers_local_map(narrow):
    """`wmr run scenarios/narrow.toml --mcap` (nothing known but scans): `/wmr/controller/map`
    is a valid `foxglove.Grid` at 2 Hz in the world frame whose base64 cells are 0 or 100 on the
    map's 5 cm lattice, every occupied cell within a point's disc of a true obstacle's surface
    (the map holds lidar returns), and `/wmr/controller/path` the planner's line strip; every
    message is valid against its schema."""
    import base64

    d = narrow
    scenario = wmr.load(str(REPO / "scenarios" / "narrow.toml")).to_dict()
    circles = [(o["center"], o["radius"]) for o in scenario["obstacles"]]
    validators, maps, plans, scans = {}, [], [], 0
    with open(d / "run.mcap", "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        topics = {ch.topic: summary.schemas[ch.schema_id].name for ch in summary.channels.values()}
        assert topics["/wmr/controller/map"] == "foxglove.Grid"
        assert topics["/wmr/controller/path"] == "foxglove.SceneUpdate"
        for schema, channel, message in reader.iter_messages(log_time_order=False):
            if schema.id not in validators:
                s = json.loads(schema.data)
                assert schema.data == schema_file(schema.name).read_bytes(), schema.name
                jsonschema.validators.validator_for(s).check_schema(s)
                validators[schema.id] = jsonschema_rs.validator_for(s)
            msg = json.loads(message.data)
            if not validators[schema.id].is_valid(msg):
                validators[schema.id].validate(msg)
            if channel.topic == "/wmr/controller/map":
                maps.append((message.log_time, msg))
            elif channel.topic == "/wmr/controller/path":
                plans.append((message.log_time, msg))
            elif channel.topic == "/wmr/scan":
                scans += 1
    assert scans == 41
    assert [t for t, _ in maps] == [k * 500_000_000 for k in range(5)]
    assert [t for t, _ in plans] == [t for t, _ in maps]
    occupied, gaps = 0, []
    for _, m in maps:
        assert m["frame_id"] == "world" and m["cell_stride"] == 1
        assert m["fields"] == [{"name": "occupied", "offset": 0, "type": 1}]
        h, nx = m["cell_size"]["x"], m["column_count"]
        assert h == m["cell_size"]["y"] == 0.05 and m["row_stride"] == nx
        cells = base64.b64decode(m["data"], validate=True)
        assert len(cells) % nx == 0 and set(cells) <= {0, 100}
        x0, y0 = m["pose"]["position"]["x"], m["pose"]["position"]["y"]
        assert abs(x0 / h - round(x0 / h)) < 1e-9 and abs(y0 / h - round(y0 / h)) < 1e-9
        for i, c in enumerate(cells):
            if c:
                occupied += 1
                # the cell's centre is within half a diagonal of a return, which lies on a
                # cylinder's surface to the lidar's noise and the measured pose's error
                cx, cy = x0 + (i % nx + 0.5) * h, y0 + (i // nx + 0.5) * h
                gap = min(abs(math.hypot(cx - c0[0], cy - c0[1]) - r) for c0, r in circles)
                assert gap < 0.1, (cx, cy, gap)
                gaps.append(gap)
    assert occupied > 5 * 200, occupied
    assert sorted(gaps)[len(gaps) // 2] < h * math.sqrt(0.5), "most cells lie on a surface"
    for _, pl in plans:
        (e,) = pl["entities"]
        assert e["id"] == "controller/path" and e["frame_id"] == "world"
        assert len(e["lines"][0]["points"]) >= 2
