"""``python -m wmr.mujoco``: MuJoCo as an independent plant (docs/mujoco.md).

    python -m wmr.mujoco compare [SCENARIO] [--law NAME ...] [--out DIR] [--set KEY=VALUE ...]
    python -m wmr.mujoco model SCENARIO [--out FILE]
    python -m wmr.mujoco run SCENARIO [--law NAME]
    python -m wmr.mujoco sweep FILE [--law NAME] [--processes N] [--out FILE.json]
    python -m wmr.mujoco lidar-bench [SWEEP ...] [--episodes N] [--law NAME] [--processes N] [--out FILE.json]
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import List, Optional


def _param(text: str):
    if "=" not in text:
        raise argparse.ArgumentTypeError(f"expected NAME=VALUE, got {text!r}")
    k, v = text.split("=", 1)
    try:
        val = json.loads(v)
    except json.JSONDecodeError:
        val = v
    if isinstance(val, list):
        val = tuple(val)
    return k.strip(), val


def main(argv: Optional[List[str]] = None) -> int:
    p = argparse.ArgumentParser(prog="python -m wmr.mujoco", description="wmr's controller on a MuJoCo plant")
    sub = p.add_subparsers(dest="cmd", required=True)
    c = sub.add_parser("compare", help="both plants on one scenario: a figure and a table of S9 metrics")
    c.add_argument("scenario", nargs="?", default="paper-traction", help="shipped name or file (default paper-traction)")
    c.add_argument("--law", action="append", help="law preset (repeatable; default: the scenario's own and enhanced)")
    c.add_argument("--out", help="output folder (default out/mujoco-compare-<scenario>)")
    c.add_argument("--no-figure", action="store_true", help="write the tables only")
    m = sub.add_parser("model", help="print (or write) the MJCF of a scenario")
    m.add_argument("scenario")
    m.add_argument("--out", help="write the MJCF to this file instead of printing it")
    r = sub.add_parser("run", help="run one scenario on MuJoCo and print its summary and MuJoCo's facts as JSON")
    r.add_argument("scenario")
    r.add_argument("--law")
    w = sub.add_parser("sweep", help="a sweep's episodes under one law on MuJoCo, judged by its [success]")
    w.add_argument("file", help="sweep file (as wmr sweep)")
    w.add_argument("--law", help="one of the sweep's laws (default its first)")
    w.add_argument("--processes", type=int, help="worker processes (default: one per core)")
    w.add_argument("--out", help="write every episode's summary and MuJoCo facts to this JSON file")
    w.add_argument(
        "--param", action="append", default=[], type=_param, metavar="NAME=VALUE", help="MuJoCo model parameter"
    )
    b = sub.add_parser(
        "lidar-bench", help="worlds seen through a lidar: MuJoCo's rays on MuJoCo beside wmr's lidar on wmr's plant"
    )
    b.add_argument("sweeps", nargs="*", help="sweep files (default: sweeps/mujoco-narrow.toml sweeps/mujoco-lidar-clutter.toml)")
    b.add_argument("--episodes", type=int, help="the first N episodes of each (default: all)")
    b.add_argument("--law", default="enhanced")
    b.add_argument("--processes", type=int, help="MuJoCo worker processes (default: one per core)")
    b.add_argument("--out", help="write the rows and every episode's outcome to this JSON file")
    b.add_argument(
        "--param", action="append", default=[], type=_param, metavar="NAME=VALUE", help="MuJoCo model parameter"
    )
    for q in (c, m, r):
        q.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="scenario override (as wmr run --set)")
        q.add_argument(
            "--param", action="append", default=[], type=_param, metavar="NAME=VALUE",
            help="MuJoCo model parameter (wmr.mujoco.Params), e.g. --param inertia='\"effective\"' --param caster_offset=0.4",
        )
    a = p.parse_args(argv)
    import wmr  # noqa: PLC0415

    from . import compare, model_xml, run  # noqa: PLC0415

    try:
        if a.cmd == "lidar-bench":
            from ._bench import SWEEPS, bench, table  # noqa: PLC0415

            res = bench(a.sweeps or SWEEPS, a.episodes, a.law, processes=a.processes, **dict(a.param))
            print(table(res), end="")
            if a.out:
                from ._compare import _atomic  # noqa: PLC0415

                _atomic(Path(a.out), json.dumps(res, indent=1, default=str) + "\n")
                print(f"wrote {a.out}")
            return 0
        if a.cmd == "sweep":
            from collections import Counter  # noqa: PLC0415

            from . import sweep  # noqa: PLC0415

            res = sweep(a.file, a.law, processes=a.processes, **dict(a.param))
            eps = res["episodes"]
            fails = Counter(e["failure"] for e in eps if e["failure"] is not None)
            print(f"{len(eps)} episodes on MuJoCo: {res['successes']} succeeded, "
                  f"{res['contact_episodes']} with an obstacle contact, {res['resets']} resets")
            for f, k in sorted(fails.items()):
                print(f"  {f}: {k}")
            if a.out:
                from ._compare import _atomic  # noqa: PLC0415

                _atomic(Path(a.out), json.dumps(res, indent=1, default=str) + "\n")
                print(f"wrote {a.out}")
            return 0
        s = wmr.load(a.scenario, list(a.set))
        params = dict(a.param)
        if a.cmd == "model":
            xml = model_xml(s, **params)
            if a.out:
                from ._compare import _atomic  # noqa: PLC0415

                _atomic(Path(a.out), xml)
            else:
                sys.stdout.write(xml)
            return 0
        if a.cmd == "run":
            res = run(s, a.law, **params)
            facts = {k: v for k, v in res.mujoco.items() if k != "slip"}
            print(json.dumps({"summary": res.summary, "mujoco": facts}, indent=2, default=str))
            return 0 if res.ok and res.mujoco["resets"] == 0 else 1
        laws = a.law if a.law else None
        out = Path(a.out) if a.out else Path("out") / f"mujoco-compare-{s.name}"
        res = compare(s, laws, out=out, figure=not a.no_figure, **params)
        print((out / "comparison.md").read_text())
        for f in res["files"]:
            print(f"wrote {f}")
        return 0
    except (ValueError, ImportError, OSError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
