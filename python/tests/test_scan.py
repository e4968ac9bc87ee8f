"""Scans and goals from Python (docs/embedding.md, "Scans"): a lidar loop closed through
`Plant.scan` and `Controller.step(..., scan=...)` ends where `wmr run` ends, bit for bit; a bad
scan raises ValueError and leaves the controller untouched; goals are set at run time."""

import csv
import math
from pathlib import Path

import numpy as np
import pytest

import wmr
from wmr import _wmr

REPO = Path(__file__).resolve().parents[2]
JACKAL = REPO / "sweeps" / "jackal.toml"


def narrow_world():
    """The first world of the navigation benchmark's CI sweep (a cellular narrow world)."""
    s = _wmr._sweep_scenarios(str(REPO / "sweeps" / "ci-narrow.toml"), "enhanced")[0]
    assert isinstance(s, wmr.Scenario) and len(s.to_dict()["obstacles"]) > 20
    return s


def close_lidar_loop(scenario, as_float64):
    c, p = wmr.Controller(scenario), wmr.Plant(scenario)
    g = c.goal
    n = round(scenario.to_dict()["simulation"]["duration"] / c.period)
    scans, last = 0, None
    for k in range(n + 1):
        t = k * c.period
        m = p.measure()
        ranges = p.scan()
        if ranges is not None:
            scans += 1
            if as_float64:
                ranges = ranges.astype(np.float64)
        tau = c.step(t, *m, scan=ranges)
        assert c.status == "ok", (k, c.diagnostics["message"])
        last = (t, m, tau)
        x, y = p.state[:2]
        if math.hypot(x - g["x"], y - g["y"]) <= g["tolerance"]:
            break
        if k < n:
            p.step(*tau)
    return c, last, scans


@pytest.mark.parametrize("as_float64", [False, True])
def test_a_lidar_loop_ends_at_the_run_bit_for_bit(as_float64):
    s = narrow_world()
    c, (t, m, tau), scans = close_lidar_loop(s, as_float64)
    r = wmr.run(s)
    # the loop ends where the run does: at the goal, or at the duration (a timeout)
    assert r.status in ("reached_goal", "completed"), r.summary
    row = {k: v[-1] for k, v in r.trajectory.items()}
    assert t == row["t"]
    if r.status == "reached_goal":
        assert t == r.summary["time_to_goal"]
    assert m == (row["x"], row["y"], row["theta"], row["v"], row["omega"])
    assert tau == (row["tau_r"], row["tau_l"])
    d = c.diagnostics
    assert (d["eso_v"], d["eso_f_omega"], d["v_r"]) == (row["eso_v"], row["eso_f_omega"], row["v_r"])
    # one scan per 1 / rate (20 Hz) from t = 0
    assert scans == math.floor(t * 20.0 + 1e-9) + 1


def test_the_cli_ends_there_too(cli, tmp_path):
    s = narrow_world()
    path = tmp_path / "narrow.toml"
    path.write_text(s.to_toml())
    _, (t, m, tau), _ = close_lidar_loop(wmr.load(path), False)
    cli("run", path, "--out", "out", "-q", check=0)
    with open(tmp_path / "out" / "trajectory.csv", newline="") as f:
        last = list(csv.DictReader(f))[-1]
    assert float(last["t"]) == t
    assert tuple(float(last[k]) for k in ("x", "y", "theta", "v", "omega")) == m
    assert (float(last["tau_r"]), float(last["tau_l"])) == tau


def good_scan(n=720):
    return np.full(n, np.inf)


def twins(open_field=False):
    a, b = wmr.Controller(JACKAL), wmr.Controller(JACKAL)
    m = (0.0, 0.0, math.pi / 2, 0.0, 0.0)
    wall = good_scan()
    wall[300:420] = 0.4
    for c in (a, b):
        c.step(0.0, *m, scan=good_scan() if open_field else wall)
    return a, b, m, wall


def test_bad_scans_raise_and_change_nothing():
    a, b, m, wall = twins()
    before = a.diagnostics
    neg = wall.copy()
    neg[17] = -0.5
    cases = [
        (good_scan(719), "length_mismatch"),
        (good_scan(0), "length_mismatch"),
        (good_scan(4000), "length_mismatch"),
        (neg, "beam 17 has a negative range"),
        (wall[::2], "contiguous"),
    ]
    for ranges, match in cases:
        with pytest.raises(ValueError, match=match):
            a.step(0.001, *m, scan=ranges)
        assert a.diagnostics == before
    with pytest.raises(ValueError, match="from_the_future"):
        a.step(0.001, *m, scan=wall, scan_time=0.0011)
    with pytest.raises(TypeError, match="float64 or float32"):
        a.step(0.001, *m, scan=[1.0] * 720)
    with pytest.raises(TypeError, match="float64 or float32"):
        a.step(0.001, *m, scan=np.ones(720, dtype=np.int64))
    assert a.diagnostics == before
    # REP 117's NaN and infinities are fine; the twins go on in step, bit for bit
    odd = wall.copy()
    odd[:3] = [np.nan, -np.inf, np.inf]
    for k in range(1, 100):
        t = k * 0.001
        assert a.step(t, *m, scan=odd) == b.step(t, *m, scan=odd)
    assert a.diagnostics == b.diagnostics


def test_float32_and_float64_scans_are_the_same_scan():
    a, b, m, wall = twins()
    for k in range(1, 50):
        t = k * 0.001
        assert a.step(t, *m, scan=wall) == b.step(t, *m, scan=wall.astype(np.float32))


def test_a_real_sensors_geometry():
    a, b, m, wall = twins()
    assert a.lidar["angle_min"] == pytest.approx(-math.radians(135.0))
    assert a.lidar["mount"] == pytest.approx((0.12, 0.0, 0.0))
    # a 360-beam sensor over the same field of view: the old length is now refused
    a.set_lidar(-math.radians(135), math.radians(270) / 359, 0.05, 12.0, (0.12, 0.0, 0.0), math.radians(135))
    with pytest.raises(ValueError, match="720 ranges but its angles describe 360"):
        a.step(0.001, *m, scan=wall)
    a.step(0.001, *m, scan=wall[::2].copy())
    assert a.status == "ok"
    # without an angle_max any number of beams up to the controller's capacity
    a.set_lidar(0.0, 0.01, 0.05, 12.0)
    assert a.lidar["angle_max"] is None
    a.step(0.002, *m, scan=np.full(100, 3.0))
    with pytest.raises(ValueError, match="bad_range_limits"):
        a.set_lidar(0.0, 0.01, 5.0, 1.0)
        a.step(0.003, *m, scan=np.full(100, 3.0))
    paper = wmr.Controller("paper")
    assert paper.lidar is None
    with pytest.raises(ValueError, match="set_lidar"):
        paper.step(0.0, 1.0, 1.5, 1.0, 0.3, 0.1, scan=good_scan())


def test_goals_at_run_time():
    a, b, m, wall = twins(open_field=True)
    assert a.goal == {"x": 0.0, "y": 8.0, "heading": None, "tolerance": 0.1, "speed_limit": 1.0}
    with pytest.raises(ValueError, match="not finite"):
        a.set_goal(math.nan, 1.0)
    with pytest.raises(ValueError, match="not finite"):
        a.set_goal(1.0, 1.0, math.inf)
    a.set_goal(8.0, 0.0, heading=0.25)
    assert a.goal["x"] == 8.0 and a.goal["heading"] == 0.25
    # in the open: the new goal's way is east, the scenario's north
    a.step(0.001, *m, scan=good_scan())
    b.step(0.001, *m, scan=good_scan())
    assert abs(a.diagnostics["reference"]["heading"]) < 0.5
    assert abs(b.diagnostics["reference"]["heading"] - math.pi / 2) < 0.5
    a.reset()
    assert a.goal["y"] == 8.0
    with pytest.raises(ValueError, match='kind = "goal"'):
        wmr.Controller("paper").set_goal(1.0, 2.0)
    assert wmr.Controller("paper").goal is None
    with pytest.raises(ValueError, match="no lidar"):
        wmr.Plant("paper").scan()
