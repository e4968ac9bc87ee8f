"""No reference leaks: resident memory is flat between 100 and 1,000 short runs, and Python
objects do not pile up."""

import gc
import os

import pytest

import wmr


def rss_bytes():
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")


def one(i, base):
    s = base.copy().set("robot.mass", 10.0 + (i % 7) * 0.1)
    r = wmr.run(s, law="pd" if i % 3 == 0 else None)
    assert r.trajectory["x"].shape == (501,)
    _ = r.summary["final_e_x"], r.scenario.to_toml(), repr(r)
    if i % 10 == 0:
        try:
            s.set("robot.mass", -1.0)
        except wmr.ScenarioError as e:
            _ = e.diagnostics
    if i % 50 == 0:
        wmr.compare(s, ["paper", "pd"], trajectories=True)


@pytest.mark.skipif(not os.path.exists("/proc/self/statm"), reason="reads /proc")
def test_resident_memory_is_flat_over_1000_runs():
    base = wmr.load("paper", **{"simulation.duration": 0.5})
    for i in range(100):
        one(i, base)
    gc.collect()
    rss_100, objects_100 = rss_bytes(), len(gc.get_objects())
    for i in range(100, 1000):
        one(i, base)
    gc.collect()
    rss_1000, objects_1000 = rss_bytes(), len(gc.get_objects())
    # one leaked trajectory is 501 x 26 x 8 B = 104 kB: 900 of them would be 94 MB
    grown = rss_1000 - rss_100
    assert grown < 2 * 2**20, f"resident memory grew by {grown / 2**20:.2f} MiB from run 100 to run 1000"
    assert objects_1000 - objects_100 < 200, (objects_100, objects_1000)
