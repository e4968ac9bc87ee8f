"""Runs release the GIL: two Python threads run episodes at the same time, and on two free cores
they finish in clearly less time than one after the other."""

import os
import resource
import threading
import time

import pytest

import wmr

CORES = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1
RUNS = 3  # per thread; a run of the 240 s scenario takes about 0.15 s on a free core


def cpu_seconds():
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime


def scenario():
    return wmr.load("paper", **{"simulation.duration": 240.0})


def work(s, runs, walls):
    for _ in range(runs):
        walls.append(wmr.run(s, trajectory=True).summary["wall_seconds"])


def serial(s):
    walls = []
    t, c = time.perf_counter(), cpu_seconds()
    work(s, 2 * RUNS, walls)
    return time.perf_counter() - t, cpu_seconds() - c, walls


def threaded(s):
    walls = []
    ts = [threading.Thread(target=work, args=(s, RUNS, walls)) for _ in range(2)]
    t, c = time.perf_counter(), cpu_seconds()
    for th in ts:
        th.start()
    for th in ts:
        th.join()
    return time.perf_counter() - t, cpu_seconds() - c, walls


def test_episodes_in_two_threads_overlap():
    """Holding the GIL, runs would follow one another and their simulated-loop times would add up
    to at most the elapsed time; released, both are in the loop at once, however busy the machine."""
    s = scenario()
    elapsed, _, walls = threaded(s)
    assert len(walls) == 2 * RUNS
    assert sum(walls) > 1.5 * elapsed, f"loop times {sum(walls):.3f} s in {elapsed:.3f} s elapsed"


def test_main_thread_runs_while_an_episode_runs():
    s = scenario()
    done = threading.Event()
    th = threading.Thread(target=lambda: (wmr.run(s, trajectory=False), done.set()))
    ticks = 0
    th.start()
    while not done.is_set():
        ticks += 1  # Python code runs here only while the run has released the GIL
        time.sleep(0.001)
    th.join()
    assert ticks > 10


@pytest.mark.skipif(CORES < 2, reason="needs two cores")
def test_two_threads_finish_in_clearly_less_time_than_one_after_the_other():
    s = scenario()
    work(s, 1, [])  # warm up
    tries = []
    deadline = time.monotonic() + 30.0
    while time.monotonic() < deadline:
        ser, _, _ = serial(s)
        par, par_cpu, _ = threaded(s)
        tries.append((par / ser, par_cpu / par))
        if par / ser < 0.8:
            return
        if par_cpu / par > 1.6:
            # the process had two cores and still did not go faster: a real failure
            break
    ratio, cores_used = min(tries)
    if cores_used <= 1.6 and all(c <= 1.6 for _, c in tries):
        pytest.skip(
            f"never had two free cores (other load on the machine): threaded/serial {[round(r, 2) for r, _ in tries]}, "
            f"cores used while threaded {[round(c, 2) for _, c in tries]}"
        )
    pytest.fail(f"threaded / serial time {ratio:.2f} with {cores_used:.2f} cores in use; tries: {tries}")
