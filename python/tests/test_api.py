"""The Python API: listings, scenarios and overrides, results, compare and sweep."""

import copy
import pickle

import numpy as np
import pytest

import wmr

S9 = [
    "rms_e_x", "rms_e_y", "rms_e_theta", "max_e_xy", "final_e_x", "final_e_y", "final_abs_e_theta",
    "min_clearance", "collided", "avoidance_violated", "time_in_detection", "jitter", "max_abs_tau",
    "effort", "eso_rms_error_v", "eso_rms_error_omega", "eso_rms_error_f_v", "eso_rms_error_f_omega",
    "steps", "wall_seconds",
]
S11 = (
    "t,x,y,theta,v,omega,x_ref,y_ref,theta_ref,e_x,e_y,e_theta,v_r,omega_r,"
    "tau_r,tau_l,eso_v,eso_omega,eso_f_v,eso_f_omega,clearance"
).split(",")


def short(name="paper", **kw):
    return wmr.load(name, **{"simulation.duration": 2.0, **kw})


def test_listings():
    sc = wmr.scenarios()
    assert {"paper", "paper-pd", "table1", "complex"} <= set(sc)
    assert all(isinstance(v, str) and v for v in sc.values())
    laws = wmr.laws()
    assert list(laws)[:2] == ["paper", "pd"] and "enhanced" in laws
    assert wmr.COLUMNS[: len(S11)] == tuple(S11)
    assert isinstance(wmr.__version__, str)


def test_every_public_name_has_a_docstring():
    for name in wmr.__all__:
        obj = getattr(wmr, name)
        if callable(obj):
            assert obj.__doc__ and len(obj.__doc__) > 20, name
    for meth in ("set", "replace", "to_toml", "to_dict", "copy"):
        assert getattr(wmr.Scenario, meth).__doc__, meth


def test_run_gives_s9_metrics_and_s11_columns():
    r = wmr.run("paper")
    assert set(S9) <= set(r.summary)
    assert r.status == "completed" and r.ok and r.failure is None and r.law is None
    assert r.summary["steps"] == 60000
    assert abs(r.summary["final_e_x"] + 0.4) < 0.005 and abs(r.summary["final_e_y"] + 0.4) < 0.005
    assert list(r.trajectory) == list(wmr.COLUMNS)
    for name, a in r.trajectory.items():
        assert isinstance(a, np.ndarray) and a.dtype == np.float64 and a.shape == (60001,), name
    assert r.trajectory["t"][-1] == 60.0
    assert r.scenario.name == "paper"
    assert "60001 rows" in repr(r)


def test_run_without_trajectory_has_the_same_summary():
    a, b = wmr.run(short()), wmr.run(short(), trajectory=False)
    assert b.trajectory == {}
    ka = {k: v for k, v in a.summary.items() if k != "wall_seconds"}
    kb = {k: v for k, v in b.summary.items() if k != "wall_seconds"}
    assert ka == kb


def test_law_presets_and_result_scenario():
    r = wmr.run(short(), law="pd")
    assert r.law == "pd"
    assert r.summary["eso_rms_error_v"] is None  # no observer
    assert 'law = "pd"' in r.scenario.to_toml()
    again = wmr.run(r.scenario)  # the resolved scenario runs identically
    assert np.array_equal(again.trajectory["x"], r.trajectory["x"])
    with pytest.raises(ValueError, match="did you mean `enhanced`"):
        wmr.run("paper", law="enhancd")


def test_overrides_keywords_dicts_lists_and_set():
    a = wmr.load("paper", robot__mass=12.0)
    b = wmr.load("paper", **{"robot.mass": 12.0})
    c = wmr.load("paper", {"robot.mass": 12.0})
    d = wmr.load("paper", ["robot.mass=12.0"])
    e = wmr.load("paper").set("robot.mass", 12.0)
    assert a == b == c == d == e
    assert a.overrides == ["robot.mass=12.0"]
    assert a != wmr.load("paper")
    assert a.to_dict()["robot"]["mass"] == 12.0
    s = wmr.load("paper")
    assert s.set("robot.mass", np.float64(11.0)) is s
    s.set("simulation.seed", np.int64(3)).set("obstacles[0].center", np.array([2.5, 1.5]))
    s.set("controller.kinematic.heading", "forward").set("sensors.noise_std_v", 0.001)
    t = s.to_dict()
    assert t["robot"]["mass"] == 11.0 and t["simulation"]["seed"] == 3
    assert t["obstacles"][0]["center"] == [2.5, 1.5]
    assert t["controller"]["kinematic"]["heading"] == "forward"
    r = s.replace(robot__mass=13.0)
    assert r.to_dict()["robot"]["mass"] == 13.0 and s.to_dict()["robot"]["mass"] == 11.0
    with pytest.raises(TypeError):
        wmr.load("paper", robot__mass=object())
    with pytest.raises(TypeError):
        wmr.load("paper", "robot.mass=3")


def test_scenario_errors_are_value_errors_with_diagnostics():
    with pytest.raises(ValueError) as e:
        wmr.load("paper", robot__mass=-1.0)
    assert isinstance(e.value, wmr.ScenarioError)
    assert e.value.diagnostics[0]["key"] == "robot.mass"
    assert e.value.diagnostics[0]["set"] == "robot.mass=-1.0"
    with pytest.raises(wmr.ScenarioError, match="no shipped scenario named `papr`"):
        wmr.run("papr")


def test_loads_and_paths(tmp_path):
    text = wmr.load("paper", robot__mass=11.0).to_toml()
    s = wmr.loads(text, origin="mine")
    assert s.origin == "mine" and s.to_dict()["robot"]["mass"] == 11.0
    p = tmp_path / "mine.toml"
    p.write_text(text)
    assert wmr.load(p) == wmr.load(str(p)) == s
    assert wmr.run(p, trajectory=False).status == "completed"


def test_pickle_and_copy():
    s = wmr.load("paper", robot__mass=12.0)
    for t in (pickle.loads(pickle.dumps(s)), copy.copy(s), copy.deepcopy(s), s.copy()):
        assert t == s and t.overrides == s.overrides and t.origin == s.origin
    t = s.copy().set("robot.mass", 13.0)
    assert s.to_dict()["robot"]["mass"] == 12.0 and t.to_dict()["robot"]["mass"] == 13.0


def test_to_pandas_needs_pandas_only_when_called():
    r = wmr.run(short(), trajectory=True)
    try:
        import pandas  # noqa: F401
    except ImportError:
        with pytest.raises(ImportError, match="pandas"):
            r.to_pandas()
    else:
        df = r.to_pandas()
        assert list(df.columns) == list(wmr.COLUMNS)


def test_compare_is_a_dict_of_columns():
    c = wmr.compare([short(), short("complex")], ["paper", "pd"], trajectories=True, threads=2)
    assert c["scenario"] == ["paper", "paper", "complex", "complex"]
    assert c["law"] == ["paper", "pd", "paper", "pd"]
    for k in ("final_e_x", "jitter", "min_clearance", "final_e_xy", "stopped_at"):
        assert c[k].dtype == np.float64 and c[k].shape == (4,), k
    assert c["collided"].dtype == np.bool_ and c["steps"].dtype == np.int64
    assert c["status"] == ["completed"] * 4
    assert np.isnan(c["eso_rms_error_v"][1])  # PD: no observer
    assert len(c["trajectory"]) == 4 and c["trajectory"][0]["x"].shape == (2001,)
    # the same numbers as single runs
    one = wmr.run(short("complex"), law="pd").summary
    assert c["final_e_x"][3] == one["final_e_x"] and c["jitter"][3] == one["jitter"]
    # defaults: the scenario's [compare] laws
    assert wmr.compare(short("table1"))["law"] == ["pd", "paper"]
    assert wmr.compare(short(), "pd,paper")["law"] == ["pd", "paper"]
    with pytest.raises(ValueError, match="no control law"):
        wmr.compare("paper", ["nope"])


SWEEP = """
base = "paper"
episodes = 6
seed = 3
laws = ["paper", "pd"]
[set]
"simulation.duration" = 2.0
[[vary]]
key = "robot.mass"
dist = "uniform"
low = 8.0
high = 15.0
[[vary]]
key = "controller.kinematic.heading"
dist = "choice"
values = ["reverse", "forward"]
"""


def test_sweep_from_text_and_file(tmp_path):
    d = wmr.sweep(SWEEP, threads=2)
    assert d["base"] == "paper" and d["laws"] == ["paper", "pd"]
    ep = d["episodes"]
    assert ep["episode"].tolist() == [0, 0, 1, 1, 2, 2, 3, 3, 4, 4, 5, 5]
    assert ep["law"] == ["paper", "pd"] * 6
    assert ep["robot.mass"].dtype == np.float64 and ((8.0 <= ep["robot.mass"]) & (ep["robot.mass"] <= 15.0)).all()
    assert set(ep["controller.kinematic.heading"]) <= {'"reverse"', '"forward"'}
    assert ep["success"].dtype == np.bool_ and ep["final_e_xy"].dtype == np.float64
    assert set(d["aggregate"]) == {"paper", "pd"}
    assert d["aggregate"]["pd"]["episodes"] == 6
    # a file: the same records, whatever the thread count
    (tmp_path / "s.toml").write_text(SWEEP)
    f = wmr.sweep(tmp_path / "s.toml", threads=1)
    for k, v in d["episodes"].items():
        if isinstance(v, np.ndarray):
            assert np.array_equal(v, f["episodes"][k], equal_nan=v.dtype == np.float64), k
        else:
            assert v == f["episodes"][k], k
    with pytest.raises(ValueError, match="episodes"):
        wmr.sweep(SWEEP.replace("episodes = 6", "episodes = 0"))
    with pytest.raises(ValueError, match="no control law"):
        wmr.sweep(SWEEP.replace('"pd"]', '"pdd"]'))
    with pytest.raises(ValueError, match="not a shipped scenario"):
        wmr.sweep(SWEEP.replace('base = "paper"', 'base = "nowhere.toml"'))
    with pytest.raises(wmr.ScenarioError, match="robot.mass"):
        wmr.sweep(SWEEP, robot__mass=-1.0)
    with pytest.raises(ValueError, match="cannot read the sweep file"):
        wmr.sweep(tmp_path / "missing.toml")
    # overrides go into [set], as `wmr sweep --set`
    o = wmr.sweep(SWEEP, {"simulation.duration": 1.0}, threads=2)
    assert o["episodes"]["steps"].tolist() == [1000] * 12


def test_sweep_base_file_relative_to_the_sweep_file(tmp_path):
    (tmp_path / "sub").mkdir()
    (tmp_path / "sub" / "base.toml").write_text(wmr.load("paper", simulation__duration=1.0).to_toml())
    (tmp_path / "sub" / "s.toml").write_text('base = "base.toml"\nepisodes = 2\n')
    d = wmr.sweep(str(tmp_path / "sub" / "s.toml"))
    assert d["laws"] == ["scenario"]
    assert d["episodes"]["steps"].tolist() == [1000, 1000]
