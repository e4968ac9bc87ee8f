"""The cost of one `wmr.Controller.step` (and `step_array`) from Python, with timeit, on the
paper's closed loop (docs/embedding.md). Usage: python step_cost.py [repeats]"""

import sys
import timeit

import numpy as np

import wmr


def measurements(n):
    c, p = wmr.Controller("paper"), wmr.Plant("paper")
    out = []
    for k in range(n):
        m = p.measure()
        out.append((k * c.period, m))
        p.step(*c.step(k * c.period, *m))
    return out


def main():
    repeats = int(sys.argv[1]) if len(sys.argv) > 1 else 5
    seq = measurements(1000)
    arrays = [(t, np.array(m)) for t, m in seq]

    def run_step():
        c = wmr.Controller("paper")
        for t, m in seq:
            c.step(t, *m)

    def run_array():
        c = wmr.Controller("paper")
        for t, m in arrays:
            c.step_array(t, m)

    def build():
        wmr.Controller("paper")

    base = min(timeit.repeat(build, number=1, repeat=repeats))
    for name, f in (("step", run_step), ("step_array", run_array)):
        best = min(timeit.repeat(f, number=1, repeat=repeats)) - base
        print(f"Controller.{name}: {best / len(seq) * 1e9:.0f} ns per step (best of {repeats}, 1000 steps)")


if __name__ == "__main__":
    main()
