"""wmr.Controller and wmr.Plant close the paper's loop from Python and end where `wmr run
paper` ends, bit for bit; bad input gets zero torque and a status."""

import csv
import math

import numpy as np
import pytest

import wmr


def close_loop(scenario, law=None, array=False):
    c, p = wmr.Controller(scenario, law), wmr.Plant(scenario)
    n = round(60.0 / c.period) if scenario == "paper" else None
    last = None
    for k in range(n + 1):
        t = k * c.period
        m = p.measure()
        tau = tuple(c.step_array(t, np.array(m))) if array else c.step(t, *m)
        assert c.status == "ok", (k, c.diagnostics["message"])
        last = (t, m, tau)
        if k < n:
            p.step(*tau)
    return c, p, last


@pytest.mark.parametrize("law", [None, "pd"])
def test_paper_loop_ends_at_the_run_bit_for_bit(law):
    c, p, (t, m, tau) = close_loop("paper", law)
    row = {k: v[-1] for k, v in wmr.run("paper", law=law).trajectory.items()}
    assert t == row["t"]
    assert m == (row["x"], row["y"], row["theta"], row["v"], row["omega"])
    assert tau == (row["tau_r"], row["tau_l"])
    d = c.diagnostics
    assert (d["eso_v"], d["eso_f_omega"]) == (row["eso_v"], row["eso_f_omega"])
    assert (d["reference"]["x"], d["v_r"]) == (row["x_ref"], row["v_r"])
    assert d["steps"] == 60001 and d["t"] == 60.0


def test_array_variant_ends_at_the_cli_final_row(cli, tmp_path):
    _, _, (t, m, tau) = close_loop("paper", array=True)
    cli("run", "paper", "--out", "out", "-q", check=0)
    with open(tmp_path / "out" / "trajectory.csv", newline="") as f:
        last = list(csv.DictReader(f))[-1]
    # the CSV holds shortest round-trip decimals: float() gives the same doubles back
    assert float(last["t"]) == t
    assert tuple(float(last[k]) for k in ("x", "y", "theta", "v", "omega")) == m
    assert (float(last["tau_r"]), float(last["tau_l"])) == tau


def test_bad_input_gives_zero_torque_and_a_status():
    c = wmr.Controller("paper")
    assert c.status == "not_started"
    m = (1.0, 1.5, 1.0, 0.3, 0.1)
    assert c.step(0.0, 1.0, math.nan, 1.0, 0.3, 0.1) == (0.0, 0.0)
    assert c.status == "non_finite_measurement"
    assert c.step(math.inf, *m) == (0.0, 0.0) and c.status == "non_finite_time"
    first = c.step(0.0, *m)
    assert c.status == "ok" and first != (0.0, 0.0)
    assert c.step(0.0, *m) == (0.0, 0.0) and c.status == "time_not_increasing"
    assert "not later" in c.diagnostics["message"]
    assert c.step(-1.0, *m) == (0.0, 0.0) and c.status == "time_not_increasing"
    assert c.step(0.01, *m) == (0.0, 0.0) and c.status == "time_skipped"
    assert c.step(0.011, *m) != (0.0, 0.0) and c.status == "ok"
    with pytest.raises(ValueError, match="has 4 values"):
        c.step_array(0.012, [1.0, 2.0, 3.0, 4.0])
    c.reset()
    assert c.status == "not_started"
    assert c.step(0.0, *m) == first
    p = wmr.Plant("paper")
    with pytest.raises(ValueError, match="finite"):
        p.step(math.nan, 0.0)
    assert p.t == 0.0
    p.measure()
    p.step(0.0, 0.0)
    assert p.t == p.period
    p.reset()
    assert p.t == 0.0 and p.state == p.measure()


def test_law_and_scenario_errors():
    with pytest.raises(ValueError):
        wmr.Controller("paper", law="no-such-law")
    with pytest.raises(wmr.ScenarioError):
        wmr.Controller(wmr.loads("[robot]\nmass = 10.0\n").to_toml().replace("mass = 10.0", "mass = -1.0"))
    c = wmr.Controller(wmr.load("complex"))
    p = wmr.Plant("complex")
    c.step(0.0, *p.measure())
    d = c.diagnostics
    assert d["known_obstacles"] == len(wmr.load("complex").to_dict()["obstacles"])
    assert 0.0 < d["clearance"] < math.inf


JACKAL_VELOCITY = {
    "robot.mass": 17.0,
    "robot.inertia": 0.4,
    "robot.com_offset": 0.0,
    "robot.half_track": 0.1875,
    "robot.wheel_radius": 0.098,
    "robot.torque_limit": 8.0,
    "robot.drive": "velocity",
    "robot.command_rate": 20.0,
}


def test_velocity_driven_loop_returns_v_omega_and_ends_at_the_run_bit_for_bit():
    # issue 24: the controller steps at the command rate and returns (v, omega); the plant's
    # wheel loop runs every simulation step with the command held
    s = wmr.load("paper", JACKAL_VELOCITY)
    c, p = wmr.Controller(s, "enhanced"), wmr.Plant(s)
    assert (c.drive, c.period, p.period) == ("velocity", 0.05, 0.001)
    every = round(c.period / p.period)
    with pytest.raises(ValueError, match="takes velocity commands"):
        c.step(0.0, *p.measure())
    with pytest.raises(ValueError, match="call step_velocity"):
        p.step(0.0, 0.0)
    n = 60_000
    nu = None
    for k in range(n + 1):
        m = p.measure()
        if k % every == 0:
            nu = c.step_velocity(p.t, *m)
            assert c.status == "ok", (k, c.diagnostics["message"])
        if k < n:
            tau = p.step_velocity(*nu)
            assert all(abs(x) <= 8.0 for x in tau)
    row = {k: v[-1] for k, v in wmr.run(s, law="enhanced").trajectory.items()}
    assert p.state == (row["x"], row["y"], row["theta"], row["v"], row["omega"])
    assert nu == (row["v_r"], row["omega_r"])
    assert math.hypot(row["x"] - row["x_ref"], row["y"] - row["y_ref"]) < 0.01
    # a torque-driven scenario refuses the velocity calls
    c, p = wmr.Controller("paper"), wmr.Plant("paper")
    assert c.drive == "torque"
    with pytest.raises(ValueError, match="takes wheel torques"):
        c.step_velocity(0.0, *p.measure())
    with pytest.raises(ValueError, match="call step"):
        p.step_velocity(0.0, 0.0)
