"""The time of a 60 s `paper` run from Python against the CLI, the same work on both sides.

    python examples/speed_vs_cli.py --wmr target/release/wmr [--rounds 5] [--repeats 7]

Each round runs `wmr bench paper --json` (the CLI times the closed loop with `Instant` around
`Simulation::run`: without logging, and logging every tick to a CSV file) and then times from
Python, around the whole call, `wmr.run("paper", trajectory=False)` (the same loop, no logging)
and `wmr.run("paper")` (every tick kept as NumPy arrays). Rounds alternate so that drift in
the machine's load hits both sides alike; the medians over all rounds are printed, with the
ratio Python / CLI.
"""

import argparse
import json
import statistics
import subprocess
import time

import wmr


def cli_bench(wmr_bin, repeats):
    out = subprocess.run(
        [wmr_bin, "bench", "paper", "--json", "--repeats", str(repeats), "--episodes", "2"],
        capture_output=True, text=True, check=True,
    ).stdout
    r = json.loads(out)
    ticks = r["ticks"]
    return [ticks / x for x in r["no_logging"]["runs"]], [ticks / x for x in r["csv_logging"]["runs"]]


def py_times(repeats, trajectory):
    s = wmr.load("paper")
    wmr.run(s, trajectory=trajectory)  # warm-up, as the CLI's bench does
    out = []
    for _ in range(repeats):
        t = time.perf_counter()
        wmr.run(s, trajectory=trajectory)
        out.append(time.perf_counter() - t)
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--wmr", required=True, help="the wmr CLI binary")
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--repeats", type=int, default=7)
    a = ap.parse_args()
    cli_plain, cli_csv, py_plain, py_numpy = [], [], [], []
    for i in range(a.rounds):
        p, c = cli_bench(a.wmr, a.repeats)
        cli_plain += p
        cli_csv += c
        py_plain += py_times(a.repeats, False)
        py_numpy += py_times(a.repeats, True)
        print(f"round {i + 1}: CLI loop {statistics.median(p):.4f} s, Python loop {statistics.median(py_plain[-a.repeats:]):.4f} s")
    m = statistics.median
    print(f"\n60 s paper run, medians of {len(cli_plain)} runs each:")
    print(f"  CLI (wmr bench), loop without logging:        {m(cli_plain):.4f} s")
    print(f"  Python wmr.run(trajectory=False), whole call: {m(py_plain):.4f} s   ratio {m(py_plain) / m(cli_plain):.3f}")
    print(f"  CLI (wmr bench), loop logging every tick to CSV: {m(cli_csv):.4f} s")
    print(f"  Python wmr.run(), every tick as NumPy arrays:    {m(py_numpy):.4f} s   ratio {m(py_numpy) / m(cli_csv):.3f}")
    print(f"  min: CLI {min(cli_plain):.4f} s, Python {min(py_plain):.4f} s (ratio {min(py_plain) / min(cli_plain):.3f})")


if __name__ == "__main__":
    main()
