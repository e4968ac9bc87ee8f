"""The Python package gives what the CLI gives: the same trajectory to the last printed digit,
the same summary, the same scenarios after overrides, and the same error messages."""

import csv
import json
import warnings

import numpy as np
import pytest

import wmr


def read_csv(path):
    with open(path, newline="") as f:
        rows = csv.reader(f)
        header = next(rows)
        cols = list(zip(*rows))
    return header, {h: np.array([float(x) for x in c]) for h, c in zip(header, cols)}


def assert_same_floats(name, a, b):
    """Bit-for-bit up to NaN payloads: same values, same NaNs, same signs of zero."""
    assert a.dtype == np.float64 and b.dtype == np.float64, name
    assert a.shape == b.shape, f"{name}: {a.shape} != {b.shape}"
    nan = np.isnan(a)
    assert np.array_equal(nan, np.isnan(b)), f"{name}: NaN at different rows"
    diff = np.flatnonzero((a[~nan] != b[~nan]) | (np.signbit(a[~nan]) != np.signbit(b[~nan])))
    assert diff.size == 0, f"{name}: {diff.size} rows differ, first at {diff[0]}: {a[~nan][diff[0]]!r} vs {b[~nan][diff[0]]!r}"


def metrics_of(summary):
    return {k: v for k, v in summary.items() if k not in ("wall_seconds", "scenario", "wmr_version")}


def run_cli_and_python(cli, tmp_path, args, scenario, law=None):
    out = tmp_path / "out"
    cmd = ["run", *args, "--out", out, "-q"]
    if law:
        cmd += ["--law", law]
    cli(*cmd, check=0)
    header, expected = read_csv(out / "trajectory.csv")
    r = wmr.run(scenario, law=law)
    return header, expected, r, json.loads((out / "summary.json").read_text())


def test_paper_trajectory_equals_the_cli_csv_to_the_last_digit(cli, tmp_path):
    header, expected, r, summary_json = run_cli_and_python(cli, tmp_path, ["paper"], "paper")
    assert tuple(header) == wmr.COLUMNS
    assert list(r.trajectory) == list(wmr.COLUMNS)
    assert len(expected["t"]) == 60001
    for name in header:
        assert_same_floats(name, r.trajectory[name], expected[name])
    assert metrics_of(r.summary) == metrics_of(summary_json)


def test_overridden_run_under_a_law_equals_the_cli(cli, tmp_path):
    sets = ["simulation.duration=8.0", "robot.mass=12.5", "obstacles[0].center=[2.0, 1.2]"]
    args = ["paper"] + [a for s in sets for a in ("--set", s)]
    s = wmr.load("paper", {"simulation.duration": 8.0, "robot.mass": 12.5}).set("obstacles[0].center", [2.0, 1.2])
    assert s.overrides == sets
    header, expected, r, summary_json = run_cli_and_python(cli, tmp_path, args, s, law="pd")
    for name in header:
        assert_same_floats(name, r.trajectory[name], expected[name])
    assert metrics_of(r.summary) == metrics_of(summary_json)
    assert r.scenario.to_toml() == (tmp_path / "out" / "scenario.toml").read_text()


def test_noisy_scenario_from_a_file_equals_the_cli(cli, tmp_path):
    path = tmp_path / "noisy.toml"
    path.write_text('name = "noisy"\n[simulation]\nduration = 3.0\nseed = 7\n[sensors]\nnoise_std_v = 0.01\n')
    header, expected, r, _ = run_cli_and_python(cli, tmp_path, [path], str(path))
    for name in header:
        assert_same_floats(name, r.trajectory[name], expected[name])


@pytest.mark.parametrize(
    "sets, kwargs",
    [
        (["robot.mass=12.5"], {"robot__mass": 12.5}),
        (["robot.mass=12.5", "controller.law=pd"], {"robot.mass": 12.5, "controller.law": "pd"}),
        (["obstacles[0].radius=0.3", "sensors.noise_std_v=0.01"], {"obstacles[0].radius": 0.3, "sensors.noise_std_v": 0.01}),
        (["simulation.seed=42", "controller.kinematic.heading=forward"], {"simulation__seed": 42, "controller__kinematic__heading": "forward"}),
        (["disturbance.v.offset=true"], None),
    ],
)
def test_overrides_give_the_scenario_the_cli_shows(cli, sets, kwargs):
    args = [a for s in sets for a in ("--set", s)]
    p = cli("show", "paper", *args)
    if kwargs is None:
        # an override the CLI refuses: Python refuses it with the same message
        assert p.returncode == 2
        with pytest.raises(wmr.ScenarioError) as e:
            wmr.load("paper", sets)
        assert str(e.value) + "\n" == p.stderr
        return
    assert p.returncode == 0, p.stderr
    assert wmr.load("paper", **kwargs).to_toml() == p.stdout
    assert wmr.load("paper", sets).to_toml() == p.stdout
    s = wmr.load("paper")
    for text in sets:
        key, value = text.split("=", 1)
        s.set(key, value)  # a str is the text after `=`, as on the command line
    assert s.to_toml() == p.stdout


ERROR_CASES = {
    "unknown key": ({"robot.mas": 3}, ["robot.mas=3"]),
    "bad value": ({"robot.mass": -1.5}, ["robot.mass=-1.5"]),
    "wrong type": ({"robot.mass": "heavy"}, ["robot.mass=heavy"]),
    "bad index": ({"obstacles[3].radius": 0.1}, ["obstacles[3].radius=0.1"]),
    "two errors": ({"robot.inertia": 0.0, "observer.beta01": -2.0}, ["robot.inertia=0.0", "observer.beta01=-2.0"]),
    "non-finite": ({"robot.mass": float("nan")}, ["robot.mass=nan"]),
}


@pytest.mark.parametrize("case", sorted(ERROR_CASES))
def test_override_errors_have_the_cli_message(cli, case):
    overrides, sets = ERROR_CASES[case]
    p = cli("show", "paper", *[a for s in sets for a in ("--set", s)])
    assert p.returncode == 2
    with pytest.raises(wmr.ScenarioError) as e:
        wmr.load("paper", **overrides)
    assert isinstance(e.value, ValueError)
    assert str(e.value) + "\n" == p.stderr
    assert e.value.origin == "paper"
    assert any(d["severity"] == "error" for d in e.value.diagnostics)


def test_set_errors_have_the_cli_message_and_change_nothing(cli):
    p = cli("show", "paper", "--set", "robot.mass=12.0", "--set", "robot.mass=-1.5")
    s = wmr.load("paper", robot__mass=12.0)
    before = s.to_toml()
    with pytest.raises(wmr.ScenarioError) as e:
        s.set("robot.mass", -1.5)
    assert str(e.value) + "\n" == p.stderr
    assert s.to_toml() == before and s.overrides == ["robot.mass=12.0"]


def test_unknown_scenario_and_bad_files_have_the_cli_message(cli, tmp_path):
    p = cli("show", "papr")
    with pytest.raises(wmr.ScenarioError) as e:
        wmr.load("papr")
    assert str(e.value) + "\n" == p.stderr

    cases = {
        "syntax.toml": "name = \"x\"\n[robot\nmass = 3\n",
        "unknown.toml": "[robot]\nmas = 3.0\n[simulaton]\nduration = 1.0\n",
        "invalid.toml": "[robot]\nmass = 0.0\n[simulation]\nstep = 0.003\n",
    }
    for name, text in cases.items():
        (tmp_path / name).write_text(text)
        p = cli("show", name)
        assert p.returncode == 2, name
        with pytest.raises(wmr.ScenarioError) as e:
            wmr.load(tmp_path / name)
        # the CLI ran in tmp_path with a relative path; the message names the path as given
        assert str(e.value).replace(str(tmp_path / name), name) + "\n" == p.stderr, name
        with pytest.raises(wmr.ScenarioError) as e:
            wmr.loads(text, origin=name)
        assert str(e.value) + "\n" == p.stderr, name
    p = cli("show", "missing.toml")
    with pytest.raises(wmr.ScenarioError) as e:
        wmr.load("missing.toml")
    assert str(e.value) + "\n" == p.stderr


def test_unknown_law_has_the_cli_message(cli):
    p = cli("run", "paper", "--law", "enhancd", "-q")
    assert p.returncode == 2
    with pytest.raises(ValueError) as e:
        wmr.run("paper", law="enhancd")
    assert "error: " + str(e.value) + "\n" == p.stderr


def test_warnings_are_the_cli_warnings(cli):
    sets = ["controller.kinematic_law=kanayama", "controller.kinematic.circulation_gain=1.0"]
    p = cli("show", "paper", *[a for s in sets for a in ("--set", s)], check=0)
    assert p.stderr.startswith("warning: ")
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        s = wmr.load("paper", sets)
    assert [str(x.message) + "\n" for x in w] == [p.stderr]
    assert all(issubclass(x.category, wmr.ScenarioWarning) for x in w)
    assert s.warnings == [p.stderr.rstrip("\n")]


def test_table1_compare_equals_the_cli(cli, tmp_path):
    cli("compare", "table1", "--out", tmp_path / "cmp", check=0)
    with open(tmp_path / "cmp" / "compare.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    c = wmr.compare("table1")
    assert c["law"] == [r["law"] for r in rows] == ["pd", "paper"]
    for key in ("final_e_x", "final_e_y", "final_abs_e_theta", "jitter", "effort", "max_abs_tau", "min_clearance"):
        assert [float(r[key]) for r in rows] == c[key].tolist(), key


SWEEP = """
base = "paper"
episodes = 8
seed = 5
laws = ["paper", "pd"]
[set]
"simulation.duration" = 3.0
[[vary]]
key = "robot.mass"
dist = "normal"
mean = 11.0
std = 2.0
min = 8.0
[[vary]]
key = "obstacles[0].center[1]"
dist = "choice"
values = [1.8, 1.2, 0.6]
[random_obstacles]
count = 2
region = [[1.5, 0.5], [3.5, 2.5]]
radius = [0.1, 0.2]
"""


def test_sweep_equals_the_cli_episodes_and_aggregate(cli, tmp_path):
    (tmp_path / "s.toml").write_text(SWEEP)
    cli("sweep", "s.toml", "--out", "sw", "--threads", "2", "--set", "simulation.seed=3", check=0)
    with open(tmp_path / "sw" / "episodes.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    d = wmr.sweep(tmp_path / "s.toml", threads=1, simulation__seed=3)
    ep = d["episodes"]
    assert list(ep) == list(rows[0])
    for name, col in ep.items():
        texts = [r[name] for r in rows]
        if isinstance(col, list):
            assert col == texts, name
        elif col.dtype == np.bool_:
            assert col.tolist() == [t == "true" for t in texts], name
        else:
            expected = np.array([float(t) if t else float("nan") for t in texts])
            assert np.array_equal(col.astype(np.float64), expected, equal_nan=True), name
    aggregate = json.loads((tmp_path / "sw" / "aggregate.json").read_text())
    assert {a["law"]: a for a in aggregate["laws"]} == d["aggregate"]


def test_sweep_errors_have_the_cli_message(cli, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # the CLI runs there too: relative paths read the same
    cases = {
        "bad.toml": SWEEP.replace("episodes = 8", "episodes = 0"),
        "nobase.toml": SWEEP.replace('base = "paper"', 'base = "nowhere.toml"'),
        "nolaw.toml": SWEEP.replace('"pd"]', '"pdd"]'),
        "unknown.toml": SWEEP + "colour = 3\n",
    }
    for name, text in cases.items():
        (tmp_path / name).write_text(text)
    for name in [*cases, "missing.toml"]:
        p = cli("sweep", name, "--out", "x")
        assert p.returncode == 2, name
        with pytest.raises(ValueError) as e:
            wmr.sweep(name)
        assert "error: " + str(e.value) + "\n" == p.stderr, name
    (tmp_path / "ok.toml").write_text(SWEEP)
    p = cli("sweep", "ok.toml", "--out", "x", "--set", "robot.mass=-1.0")
    assert p.returncode == 2
    with pytest.raises(wmr.ScenarioError) as e:
        wmr.sweep("ok.toml", {"robot.mass": -1.0})
    assert str(e.value) + "\n" == p.stderr
