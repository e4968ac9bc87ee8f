"""Seeing through MuJoCo's rays: the same worlds on both plants, each with its own lidar
(``python -m wmr.mujoco lidar-bench``; docs/mujoco.md, "A lidar from MuJoCo's rays")."""

from __future__ import annotations

import os
import re
import tempfile
import time
from collections import Counter
from pathlib import Path
from typing import Any, Dict, List, Optional, Sequence

#: The world sets of issue 22: the navigation benchmark's narrow worlds and issue 13's clutter.
SWEEPS = ("sweeps/mujoco-narrow.toml", "sweeps/mujoco-lidar-clutter.toml")


def _with_episodes(path: Path, episodes: Optional[int], tmp: Path) -> Path:
    """The sweep file with its first ``episodes`` episodes only (its base made absolute)."""
    if episodes is None:
        return path
    text = path.read_text()
    text, n = re.subn(r"(?m)^episodes\s*=\s*\d+", f"episodes = {int(episodes)}", text)
    if n != 1:
        raise ValueError(f"{path}: no `episodes = N` line to change")
    m = re.search(r'(?m)^base\s*=\s*"([^"]+)"', text)
    if m and (path.parent / m.group(1)).exists():
        text = text[: m.start(1)] + str((path.parent / m.group(1)).resolve()) + text[m.end(1):]
    out = tmp / path.name
    out.write_text(text)
    return out


def _wmr_side(path: Path, law: str, threads: Optional[int]) -> Dict[str, Any]:
    import wmr  # noqa: PLC0415

    t0 = time.perf_counter()
    res = wmr.sweep(str(path), threads=threads)
    e = res["episodes"]
    rows = [i for i, lw in enumerate(e["law"]) if lw == law]
    success = [bool(e["success"][i]) for i in rows]
    collided = [bool(e["collided"][i]) for i in rows]
    failures = Counter(_outcome(e, i) for i in rows)
    return {
        "episodes": len(rows),
        "successes": sum(success),
        "collision_episodes": sum(collided),
        "outcomes": dict(failures),
        "per_episode": [{"episode": int(e["episode"][i]), "success": s, "collided": c} for i, s, c in zip(rows, success, collided)],
        "wall_seconds": time.perf_counter() - t0,
    }


def _outcome(e: Dict[str, Any], i: int) -> str:
    if bool(e["success"][i]):
        return "success"
    for key in ("collided", "timeout"):
        col = e.get(key)
        if col is not None and bool(col[i]) is True:
            return key
    return str(e["status"][i]) if e["status"][i] != "completed" and e["status"][i] != "reached_goal" else "other"


def bench(
    sweeps: Sequence[str] = SWEEPS,
    episodes: Optional[int] = None,
    law: str = "enhanced",
    *,
    processes: Optional[int] = None,
    threads: Optional[int] = None,
    root: Optional[Path] = None,
    **params: Any,
) -> Dict[str, Any]:
    """Each sweep's worlds under ``law`` on MuJoCo (the scans from MuJoCo's rays, ``Lidar``) and
    on wmr's own plant (``wmr.sweep``: wmr's lidar), judged by the sweep's ``[success]``.

    ``episodes``: the first N episodes of each (default: all). Returns ``rows``, one per sweep:
    ``sweep``, ``episodes``, ``mujoco`` (``successes``, ``contact_episodes``: episodes with a
    footprint-obstacle contact in MuJoCo, ``contact_ticks``, ``resets``, ``outcomes``,
    ``scans``, ``wall_seconds``) and ``wmr`` (``successes``, ``collision_episodes``,
    ``outcomes``, ``wall_seconds``), and ``episodes`` (per world, both plants' outcomes).
    """
    from ._run import sweep as mj_sweep  # noqa: PLC0415

    root = Path(root) if root is not None else Path.cwd()
    rows: List[Dict[str, Any]] = []
    with tempfile.TemporaryDirectory() as tmp:
        for name in sweeps:
            path = _with_episodes((root / name).resolve(), episodes, Path(tmp))
            t0 = time.perf_counter()
            mj = mj_sweep(str(path), law, processes=processes, **params)
            mj_wall = time.perf_counter() - t0
            ran = [e for e in mj["episodes"] if e["mujoco"] is not None]
            ours = _wmr_side(path, law, threads)
            per = []
            for e, w in zip(mj["episodes"], ours["per_episode"]):
                per.append({
                    "episode": e["episode"],
                    "mujoco": e["failure"] or "success",
                    "mujoco_contact_ticks": e["mujoco"]["obstacle_contact_ticks"] if e["mujoco"] else None,
                    "wmr_success": w["success"],
                    "wmr_collided": w["collided"],
                    "error": e["error"],
                })
            rows.append({
                "sweep": name,
                "episodes": len(mj["episodes"]),
                "mujoco": {
                    "successes": mj["successes"],
                    "contact_episodes": mj["contact_episodes"],
                    "contact_ticks": sum(e["mujoco"]["obstacle_contact_ticks"] for e in ran),
                    "resets": mj["resets"],
                    "outcomes": dict(Counter(e["failure"] or "success" for e in mj["episodes"])),
                    "scans": sum(e["mujoco"].get("scans", 0) for e in ran),
                    "max_slip": max((e["mujoco"]["max_slip"] for e in ran), default=0.0),
                    "wall_seconds": mj_wall,
                },
                "wmr": {k: v for k, v in ours.items() if k != "per_episode"},
                "per_episode": per,
            })
    return {"law": law, "rows": rows, "processes": processes or os.cpu_count()}


def table(res: Dict[str, Any]) -> str:
    """The Markdown table of :func:`bench`'s rows."""
    out = [
        f"law `{res['law']}`; MuJoCo: scans from `mj_multiRay` against the obstacle geoms; wmr: its own plant and lidar",
        "",
        "| worlds | N | MuJoCo: success | MuJoCo: worlds with a contact (ticks) | MuJoCo: other outcomes | resets | wmr: success | wmr: collisions | wmr: other outcomes |",
        "|---|---:|---:|---:|---|---:|---:|---:|---|",
    ]
    for r in res["rows"]:
        mj, w = r["mujoco"], r["wmr"]
        n = r["episodes"]
        other_mj = ", ".join(f"{k} {v}" for k, v in sorted(mj["outcomes"].items()) if k != "success") or "-"
        other_w = ", ".join(f"{k} {v}" for k, v in sorted(w["outcomes"].items()) if k != "success") or "-"
        out.append(
            f"| `{r['sweep']}` | {n} | {mj['successes']} ({100 * mj['successes'] / max(n, 1):.0f} %) | "
            f"{mj['contact_episodes']} ({mj['contact_ticks']}) | {other_mj} | {mj['resets']} | "
            f"{w['successes']} ({100 * w['successes'] / max(w['episodes'], 1):.0f} %) | {w['collision_episodes']} | {other_w} |"
        )
    return "\n".join(out) + "\n"
