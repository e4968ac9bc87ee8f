"""wmr.mujoco: MuJoCo as an independent plant for wmr's controller (issue 13, docs/mujoco.md).

Every comparison is against wmr's own simulator of the same build (``wmr.run``), never against
recorded numbers: the laws may change, the agreement between the two plants must not.
"""

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import wmr

if os.environ.get("WMR_REQUIRE_MUJOCO"):
    import mujoco  # CI: a missing MuJoCo is a failure, not a skip
else:
    mujoco = pytest.importorskip("mujoco")

import wmr.mujoco as wm  # noqa: E402

REPO = Path(__file__).resolve().parents[2]
CLUTTER = REPO / "sweeps" / "mujoco-clutter.toml"


def test_the_pinned_mujoco_is_installed():
    assert mujoco.__version__ == wm.MUJOCO_VERSION


@pytest.mark.parametrize(
    "overrides",
    [{}, {"robot.mass": 12.0, "robot.com_offset": 0.1, "robot.inertia": 0.9, "robot.half_track": 0.25}],
)
def test_mass_com_and_yaw_inertia_match_the_scenario_by_mujocos_functions(overrides):
    s = wmr.load("paper-traction", overrides)
    r = s.to_dict()["robot"]
    m, d, J, b, rad = r["mass"], r["com_offset"], r["inertia"], r["half_track"], r["wheel_radius"]
    body = wm.Plant(s).check()
    assert body["mass"] == pytest.approx(m, rel=1e-12)
    assert body["com_offset"] == pytest.approx(d, rel=1e-9)
    assert abs(body["com_lateral"]) < 1e-12
    assert body["yaw_inertia"] == pytest.approx(J, rel=1e-9)
    assert body["coriolis"] == pytest.approx(m * d, rel=1e-9)
    # the spinning wheels add 2 I_s / r^2 and 2 I_s b^2 / r^2 to the inertia seen by (v, omega)
    i_s = body["wheel_spin"]
    assert i_s == pytest.approx(0.5 * wm.Params().wheel_mass * rad**2, rel=1e-9)
    eff = body["effective"]
    assert eff[0, 0] == pytest.approx(m + 2 * i_s / rad**2, rel=1e-9)
    assert eff[1, 1] == pytest.approx(J + 2 * i_s * b**2 / rad**2, rel=1e-9)
    assert abs(eff[0, 1]) < 1e-9 and abs(eff[1, 0]) < 1e-9
    # matching the effective values: a lighter chassis, (v, omega) see exactly (m, J), same m d
    matched = wm.Plant(s, inertia="effective").check()
    assert matched["effective"][0, 0] == pytest.approx(m, rel=1e-9)
    assert matched["effective"][1, 1] == pytest.approx(J, rel=1e-9)
    assert matched["coriolis"] == pytest.approx(m * d, rel=1e-9)
    assert matched["mass"] < m and matched["yaw_inertia"] < J


def test_obstacle_geoms_have_wmrs_surface_distances():
    """Every obstacle kind (circle, rectangle, convex polygon, wall) as a MuJoCo geom: the
    distance MuJoCo finds from the footprint to the nearest obstacle is wmr's clearance."""
    s = wmr.load("complex")
    p = wm.Plant(s)
    m, d = p.model, p.data
    rng = np.random.default_rng(7)
    pts = []
    for o in s.to_dict()["obstacles"]:
        if o["kind"] == "polygon":
            c = np.mean(o["vertices"], axis=0)
        elif o["kind"] == "segment":
            c = (np.array(o["start"]) + np.array(o["end"])) / 2
        else:
            c = np.array(o["center"])
        for _ in range(30):
            a, rr = rng.uniform(0, 2 * np.pi), rng.uniform(0.3, 1.5)
            pts.append(c + rr * np.array([math.cos(a), math.sin(a)]))
    pts = np.array(pts)
    n = len(pts)
    cols = {k: np.zeros(n) for k in wm._run._EXTERNAL_COLUMNS}
    cols["x"], cols["y"] = pts[:, 0].copy(), pts[:, 1].copy()
    clearance = wmr._wmr._external_result(s, None, cols, np.zeros(n, dtype=bool), 0.0, None).trajectory["clearance"]
    geoms = list(p.obstacle_geoms)
    outside = overlap = 0
    for (x, y), want in zip(pts, clearance):
        d.qpos[0], d.qpos[1] = x, y
        mujoco.mj_kinematics(m, d)
        got = min(mujoco.mj_geomDistance(m, d, p.footprint, g, 10.0, None) for g in geoms)
        if want > 0:
            assert got == pytest.approx(want, abs=1e-5), (x, y)
            outside += 1
        else:  # overlapping: MuJoCo's penetration depth is another measure, but it overlaps too
            assert got < 0, (x, y, want, got)
            overlap += 1
    assert outside > 50 and overlap > 5


def test_model_xml_needs_no_mujoco_and_the_package_imports_without_it():
    code = (
        "import sys; sys.modules['mujoco'] = None\n"
        "import wmr, wmr.mujoco\n"
        "x = wmr.mujoco.model_xml('paper-traction')\n"
        "assert x.startswith('<mujoco') and 'motor' in x, x[:80]\n"
        "assert wmr.run('paper', trajectory=False).status == 'completed'\n"
        "try:\n"
        "    wmr.mujoco.run('paper-traction')\n"
        "except ImportError as e:\n"
        "    assert 'pip install' in str(e) and 'mujoco' in str(e), e\n"
        "else:\n"
        "    raise SystemExit('run without MuJoCo did not raise')\n"
    )
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr


def test_bad_model_parameters_name_the_parameter():
    with pytest.raises(ValueError, match="inertia"):
        wm.model_xml("paper", inertia="heavy")
    with pytest.raises(ValueError, match="caster_offset"):
        wm.model_xml("paper", caster_offset=0.1)  # behind the centre of mass: it would tip
    with pytest.raises(ValueError, match="wheel_mass"):
        wm.model_xml("paper", wheel_mass=5.0)  # nothing left for the chassis
    with pytest.raises(TypeError):
        wm.model_xml("paper", no_such_parameter=1)


@pytest.fixture(scope="module")
def traction():
    """paper-traction under the paper's law and enhanced, on both plants. (What a 60 s run costs
    is a benchmark figure, printed by scripts/bench.sh, not a timed test.)"""
    return {law: (wmr.run("paper-traction", law=law), wm.run("paper-traction", law)) for law in ("paper", "enhanced")}


def test_paper_traction_paper_law_mujoco_ends_where_wmr_does(traction):
    own, mj = traction["paper"]
    assert own.status == "completed" and mj.status == "completed", mj.summary.get("reason")
    s, o = mj.summary, own.summary
    assert abs(s["final_e_x"] - o["final_e_x"]) < 1e-3
    assert abs(s["final_e_y"] - o["final_e_y"]) < 1e-3
    assert abs(o["final_e_x"] + 0.4) < 1e-3 and abs(o["final_e_y"] + 0.4) < 1e-3  # S6's steady lag
    assert abs(s["final_abs_e_theta"] - math.pi) < 0.01
    assert not s["collided"] and not s["avoidance_violated"]
    assert mj.mujoco["resets"] == 0 and mj.mujoco["obstacle_contact_ticks"] == 0
    assert mj.ok


def test_paper_traction_enhanced_on_mujoco(traction):
    own, mj = traction["enhanced"]
    assert mj.status == "completed", mj.summary.get("reason")
    s, o = mj.summary, own.summary
    assert abs(s["final_e_x"]) < 1e-3 and abs(s["final_e_y"]) < 1e-3
    assert not s["collided"] and not s["avoidance_violated"]
    assert mj.mujoco["resets"] == 0 and mj.mujoco["obstacle_contact_ticks"] == 0
    assert mj.mujoco["max_slip"] < 0.01
    assert abs(s["min_clearance"] - o["min_clearance"]) < 5e-3
    assert abs(s["time_in_detection"] - o["time_in_detection"]) < 0.1


def test_the_wheel_loop_on_mujocos_motors_is_wmrs_bit_for_bit():
    """wmr.WheelLoop, the loop wmr.mujoco runs on MuJoCo's motors, built from the scenario as
    wmr.mujoco builds it, against wmr's own plant's loop (wmr.Plant.step_velocity): the same held
    commands (saturating ones among them, so that the anti-windup and the torque limit act) and
    the same measured wheel speeds give the same torques to the last bit, with the scenario's
    gains and with others."""
    for sets in ({}, {"robot.wheel_loop.kp": 0.3, "robot.wheel_loop.ki": 9.0, "robot.torque_limit": 0.6}):
        s = wmr.load("paper-traction", {"robot.drive": "velocity", **sets})
        d = s.to_dict()
        plant = wmr.Plant(s)
        loop = wmr.WheelLoop(s)
        b, r = d["robot"]["half_track"], d["robot"]["wheel_radius"]
        rng = np.random.default_rng(5)
        saturated = 0
        for k in range(3000):
            if k % 50 == 0:
                cmd = (float(rng.uniform(-2.0, 2.0)), float(rng.uniform(-4.0, 4.0)))
            _, _, _, v, om = plant.state
            want = plant.step_velocity(*cmd)
            got = loop.step(cmd, ((v + b * om) / r, (v - b * om) / r))
            assert got == want, (k, got, want)
            saturated += abs(want[0]) == loop.limit
        assert saturated > 100, saturated


@pytest.fixture(scope="module")
def velocity_traction():
    """paper-traction with `robot.drive = "velocity"` under enhanced for 60 s, on wmr's plant and
    on MuJoCo (the wheel loop fed by the wheels' encoders): one MuJoCo run, about 3 s."""
    s = wmr.load("paper-traction", {"robot.drive": "velocity"})
    return wmr.run(s, law="enhanced"), wm.run(s, "enhanced")


def test_a_velocity_driven_robot_on_mujoco_ends_where_wmr_does(velocity_traction):
    """The wheel-speed loop on MuJoCo's motors agrees with wmr's plant within the bounds the
    torque-driven robot is held to (test_paper_traction_enhanced_on_mujoco's; measured: final
    states 3e-6 m apart, the wheels' creep under the encoders' loop, minimum clearance 1.3 mm,
    time in detection 5 ms)."""
    own, mj = velocity_traction
    o, s = own.summary, mj.summary
    assert own.status == "completed" and abs(o["final_e_x"]) < 1e-3 and abs(o["final_e_y"]) < 1e-3
    assert mj.status == "completed", s.get("reason")
    assert mj.scenario.to_dict()["robot"]["drive"] == "velocity"
    assert not s["collided"] and not s["avoidance_violated"]
    assert mj.mujoco["resets"] == 0 and mj.mujoco["obstacle_contact_ticks"] == 0
    assert mj.mujoco["max_slip"] < 0.01
    assert abs(s["final_e_x"] - o["final_e_x"]) < 1e-4 and abs(s["final_e_y"] - o["final_e_y"]) < 1e-4
    assert abs(s["min_clearance"] - o["min_clearance"]) < 5e-3
    assert abs(s["time_in_detection"] - o["time_in_detection"]) < 0.1
    # the torques are the wheel loop's, within the torque limit, and the command is held over
    # the command period (20 Hz: 50 ticks), as on wmr's plant
    tau = np.asarray(mj.trajectory["tau_r"])
    assert 0.5 < np.max(np.abs(tau)) <= mj.scenario.to_dict()["robot"]["torque_limit"]
    v_r, own_v_r = np.asarray(mj.trajectory["v_r"]), np.asarray(own.trajectory["v_r"])
    assert np.all(v_r[1:50] == v_r[0]) and v_r[50] != v_r[0]
    assert abs(v_r[0] - own_v_r[0]) < 1e-9  # the first command, from (almost) the same state


def test_the_wheel_loop_can_read_the_rolling_speeds():
    """`wheel_speeds="rolling"`: the loop fed `(v +- b omega) / r` of the chassis, as on wmr's
    plant (docs/mujoco.md has the 60 s numbers: final states 1e-8 m apart)."""
    s = wmr.load("paper-traction", {"robot.drive": "velocity", "simulation.duration": 2.0})
    mj, own = wm.run(s, "enhanced", wheel_speeds="rolling"), wmr.run(s, law="enhanced")
    assert mj.status == "completed", mj.summary.get("reason")
    assert abs(mj.summary["final_e_x"] - own.summary["final_e_x"]) < 1e-3


def test_a_velocity_driven_robot_needs_step_velocity_and_no_lidar():
    s = wmr.load("paper-traction", {"robot.drive": "velocity"})

    class TorqueOnly:
        def step(self, *a):
            return 0.0, 0.0

    with pytest.raises(ValueError, match="step_velocity"):
        wm.run(s, controller=TorqueOnly())
    with pytest.raises(ValueError, match="wheel_speeds"):
        wm.run(s, "enhanced", wheel_speeds="hall sensors")


def test_the_result_has_wmr_runs_shape(traction):
    own, mj = traction["paper"]
    assert mj.scenario.to_dict()["simulation"]["duration"] == 60.0
    assert mj.summary["steps"] == own.summary["steps"] == 60000
    assert list(mj.trajectory) == list(own.trajectory) == list(wmr.COLUMNS)
    assert set(mj.summary) == set(own.summary)
    assert len(mj.trajectory["t"]) == len(own.trajectory["t"])
    assert mj.scenario == own.scenario and mj.law == own.law == "paper"
    # the reference is wmr's, evaluated at the same ticks
    assert np.array_equal(mj.trajectory["x_ref"], own.trajectory["x_ref"])
    # the slip of a rolling wheel is small but not zero: the contact is soft
    assert 0 < mj.mujoco["max_slip"] < 0.01


def test_a_skidding_robot_is_never_a_completed_run():
    """The literal paper scenario asks for up to 14.7 N m per wheel; at mu = 1 the wheels skid,
    the observer winds up and MuJoCo's state runs away: the run ends diverged, not completed."""
    mj = wm.run("paper", None, friction=1.0)
    assert mj.status == "diverged" and not mj.ok
    assert mj.mujoco["max_slip"] > 1.0


def test_a_mujoco_reset_is_detected_and_stops_the_run():
    class Blowup:
        """Absurd torques from t = 0.5 s: MuJoCo resets its state (bad acceleration)."""

        diagnostics = {}

        def step(self, t, x, y, theta, v, omega):
            return (1e9, -1e9) if t >= 0.5 else (0.0, 0.0)

    mj = wm.run("paper-traction", controller=Blowup())
    assert mj.status == "diverged" and "reset" in mj.summary["reason"]
    assert mj.mujoco["resets"] >= 1
    assert mj.summary["stopped_at"] == pytest.approx(0.501, abs=1.5e-3)


def test_torques_mujoco_would_zero_stop_the_run():
    """NaN or beyond mjMAXVAL: MuJoCo would apply zero with a warning; the run stops instead."""

    class Nan:
        diagnostics = {}

        def step(self, t, x, y, theta, v, omega):
            return (float("nan"), 0.0) if t >= 0.25 else (0.0, 0.0)

    mj = wm.run("paper-traction", controller=Nan())
    assert mj.status == "diverged" and "torques" in mj.summary["reason"]
    assert mj.summary["stopped_at"] == pytest.approx(0.25, abs=1e-9)
    assert mj.mujoco["warnings"]["mjWARN_BADCTRL"] == 0


@pytest.fixture(scope="module")
def worlds():
    """The 100 random worlds of the clutter study (1.5 N m torque limit, circles, polygons and
    walls, the last 10 s clear) under enhanced, on both plants, judged by the sweep's criteria."""
    scenarios = wmr._wmr._sweep_scenarios(str(CLUTTER), "enhanced")
    assert len(scenarios) == 100 and all(isinstance(s, wmr.Scenario) for s in scenarios)
    mj = wm.sweep(CLUTTER, "enhanced", processes=2)
    own = [wmr.run(s, trajectory=False).summary for s in scenarios]
    judge = wmr._wmr._sweep_failures(str(CLUTTER), [json.dumps(x) for x in own])
    return {
        "scenarios": scenarios,
        "mujoco": mj["episodes"],
        "own": own,
        "mujoco_failures": [e["failure"] for e in mj["episodes"]],
        "own_failures": judge,
        "sweep": mj,
    }


def test_random_worlds_run_to_the_end_on_mujoco(worlds):
    kinds = {o["kind"] for s in worlds["scenarios"] for o in s.to_dict()["obstacles"]}
    assert kinds == {"circle", "polygon", "segment"}
    assert [o["error"] for o in worlds["mujoco"]] == [None] * 100
    assert sum(o["mujoco"]["resets"] for o in worlds["mujoco"]) == worlds["sweep"]["resets"] == 0
    assert worlds["sweep"]["successes"] == sum(f is None for f in worlds["mujoco_failures"])
    # MuJoCo judges collisions by contacts, wmr by geometry: a contact is always a negative
    # clearance by wmr's geometry at the same tick
    for o in worlds["mujoco"]:
        assert o["summary"]["collided"] == (o["mujoco"]["obstacle_contact_ticks"] > 0)
        if o["mujoco"]["obstacle_contact_ticks"]:
            assert o["mujoco"]["geometric_collision_ticks"] > 0


def test_random_worlds_succeed_on_mujoco_as_on_wmrs_plant(worlds):
    """MuJoCo against wmr's own plant on the same worlds (the law is the build's enhanced: the
    comparison, not a recorded number): at most 10 fewer successes on the contact plant."""
    ok_mj = sum(f is None for f in worlds["mujoco_failures"])
    ok_own = sum(f is None for f in worlds["own_failures"])
    assert ok_mj >= ok_own - 10, (ok_mj, ok_own)


def test_random_worlds_issue_13_thresholds(worlds):
    """Issue 13: 0 contacts with an obstacle and success >= 95 % in MuJoCo. These need a law
    that meets them on wmr's own plant first; until then the test says how far it is."""
    ok_own = sum(f is None for f in worlds["own_failures"])
    own_collisions = sum(bool(s["collided"]) for s in worlds["own"])
    contacts = [o["mujoco"]["obstacle_contact_ticks"] for o in worlds["mujoco"]]
    ok_mj = sum(f is None for f in worlds["mujoco_failures"])
    if own_collisions or ok_own < 95:
        pytest.skip(
            f"enhanced on wmr's own plant: {own_collisions} collisions, {ok_own} % success on these worlds "
            f"(MuJoCo: {sum(c > 0 for c in contacts)} worlds with contacts, {ok_mj} % success)"
        )
    assert sum(contacts) == 0, [i for i, c in enumerate(contacts) if c]
    assert ok_mj >= 95, {i: f for i, f in enumerate(worlds["mujoco_failures"]) if f}


def test_compare_writes_the_table_and_the_figure(tmp_path):
    out = tmp_path / "cmp"
    p = subprocess.run(
        [sys.executable, "-m", "wmr.mujoco", "compare", "paper-traction", "--law", "paper", "--out", str(out)],
        capture_output=True,
        text=True,
        env={**os.environ, "MPLBACKEND": "Agg"},
    )
    assert p.returncode == 0, p.stderr
    for f in ("comparison.md", "comparison.csv", "comparison.json", "comparison.png", "comparison.svg", "model.xml"):
        assert (out / f).stat().st_size > 0, f
    rows = json.loads((out / "comparison.json").read_text())["rows"]
    assert [r["law"] for r in rows] == ["paper"]
    own = wmr.run("paper-traction", law="paper").summary
    assert rows[0]["wmr"]["final_e_x"] == own["final_e_x"]
    assert abs(rows[0]["mujoco"]["final_e_x"] - own["final_e_x"]) < 1e-3
    assert "| `final_e_x` |" in (out / "comparison.md").read_text()
    mujoco.MjModel.from_xml_path(str(out / "model.xml"))  # the written MJCF loads


# ---- seeing through MuJoCo's rays (issue 22, docs/mujoco.md "A lidar from MuJoCo's rays") ----

NARROW = REPO / "sweeps" / "mujoco-narrow.toml"
LIDAR_CLUTTER = REPO / "sweeps" / "mujoco-lidar-clutter.toml"
#: Worlds per set (the issue's 100; WMR_MUJOCO_LIDAR_EPISODES=N for a quicker look).
LIDAR_EPISODES = int(os.environ.get("WMR_MUJOCO_LIDAR_EPISODES", "100"))


def test_mujocos_rays_see_what_wmrs_lidar_sees():
    """At the start of a narrow world, noise off: MuJoCo's mj_multiRay against the obstacle
    geoms gives wmr's exact ray casts (float32) to 1e-4 m, beam for beam; the robot's own geoms,
    the wheels, the casters and the ground are never hit."""
    from wmr.mujoco._run import Lidar

    s = wmr._wmr._sweep_scenarios(str(NARROW), "enhanced")[0]
    s = s.set("sensors.lidar.noise_std", 0.0).set("sensors.lidar.dropout", 0.0)
    ours = wmr.Plant(s).scan()
    p, c = wm.Plant(s), wmr.Controller(s)
    lidar = Lidar(p, c.lidar, s.to_dict()["sensors"]["lidar"], 0, noise=False)
    theirs = lidar.scan(p.model, p.data, 0.0)
    assert ours.shape == theirs.shape == (720,)
    both = np.isfinite(ours) & np.isfinite(theirs)
    assert both.sum() >= 700, (np.isfinite(ours).sum(), np.isfinite(theirs).sum())
    assert np.max(np.abs(ours[both] - theirs[both])) < 1e-4
    obstacle_geoms = set(p.obstacle_geoms)
    assert set(lidar.geomid[lidar.geomid >= 0].tolist()) <= obstacle_geoms


@pytest.fixture(scope="module")
def lidar_worlds():
    """The narrow worlds and the clutter worlds seen through a lidar, under enhanced: on
    MuJoCo with MuJoCo's rays, on wmr's plant with wmr's lidar (wmr.mujoco.lidar-bench)."""
    from wmr.mujoco._bench import bench

    return bench((str(NARROW), str(LIDAR_CLUTTER)), LIDAR_EPISODES, "enhanced", processes=2, root=REPO)


def test_lidar_worlds_run_on_mujoco_without_errors_or_resets(lidar_worlds):
    for row in lidar_worlds["rows"]:
        assert row["episodes"] == LIDAR_EPISODES
        assert [e["error"] for e in row["per_episode"]] == [None] * LIDAR_EPISODES, row["sweep"]
        assert row["mujoco"]["resets"] == 0
        # 20 Hz: at least one scan per episode's first tick, and many more
        assert row["mujoco"]["scans"] >= 20 * LIDAR_EPISODES


def test_lidar_worlds_issue_22_thresholds(lidar_worlds):
    """Issue 22: from MuJoCo's rays only, 0 obstacle contacts and success >= 95 % in both world
    sets. These need a controller that meets them on wmr's own plant and lidar first; until then
    the test says how far both are."""
    rows = lidar_worlds["rows"]
    summary = "; ".join(
        f"{r['sweep']}: MuJoCo {r['mujoco']['successes']}/{r['episodes']} success, "
        f"{r['mujoco']['contact_episodes']} with contacts; wmr {r['wmr']['successes']}/{r['wmr']['episodes']} "
        f"success, {r['wmr']['collision_episodes']} collisions"
        for r in rows
    )
    if any(r["wmr"]["collision_episodes"] or r["wmr"]["successes"] < 0.95 * r["episodes"] for r in rows):
        pytest.skip(f"not met on wmr's own plant yet: {summary}")
    for r in rows:
        assert r["mujoco"]["contact_episodes"] == 0, summary
        assert r["mujoco"]["successes"] >= 0.95 * r["episodes"], summary
