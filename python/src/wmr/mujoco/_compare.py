"""Both plants on one scenario: wmr's own simulator and MuJoCo, side by side (docs/mujoco.md)."""

from __future__ import annotations

import json
import math
import os
import tempfile
from pathlib import Path
from typing import Any, Dict, List, Optional, Sequence, Union

#: The S9 metrics of the table, in order.
METRICS = (
    "status",
    "final_e_x",
    "final_e_y",
    "final_abs_e_theta",
    "rms_e_x",
    "rms_e_y",
    "rms_e_theta",
    "max_e_xy",
    "min_clearance",
    "collided",
    "avoidance_violated",
    "time_in_detection",
    "jitter",
    "max_abs_tau",
    "effort",
    "eso_rms_error_v",
    "eso_rms_error_omega",
    "steps",
)
#: MuJoCo's own facts in the table.
FACTS = ("max_slip", "max_lateral_speed", "max_rim_speed", "contact_losses", "obstacle_contact_ticks", "resets")


def _atomic(path: Path, data: Union[str, bytes]) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.")
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data.encode() if isinstance(data, str) else data)
        os.replace(tmp, path)
    except BaseException:
        os.unlink(tmp)
        raise


def _text(v: Any) -> str:
    if v is None:
        return "-"
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        if not math.isfinite(v):
            return str(v)
        return f"{v:.4g}" if abs(v) >= 1e-3 or v == 0 else f"{v:.3e}"
    return str(v)


def _diff(a: Any, b: Any) -> str:
    if isinstance(a, bool) or isinstance(b, bool) or not isinstance(a, (int, float)) or not isinstance(b, (int, float)):
        return ""
    return _text(float(b) - float(a))


def compare(
    scenario: Any = "paper-traction",
    laws: Optional[Sequence[Optional[str]]] = None,
    *,
    out: Optional[Union[str, os.PathLike]] = None,
    figure: bool = True,
    **params: Any,
) -> Dict[str, Any]:
    """Run ``scenario`` under each law on wmr's plant (``wmr.run``) and on MuJoCo
    (:func:`wmr.mujoco.run`), and return (and with ``out``, write) the comparison.

    ``laws``: law presets (None: the scenario's own controller); default ``[None, "enhanced"]``.
    ``params``: the MuJoCo model's parameters. Returns a dict ``rows`` (one dict per law: the S9
    metrics of both plants and MuJoCo's facts), ``runs`` (law -> (wmr Result, MujocoResult)) and
    ``files``. With ``out``, writes ``comparison.md``, ``comparison.csv``, ``comparison.json``,
    ``model.xml`` and (with matplotlib) ``comparison.png``/``.svg``: the paths of both plants
    over the obstacles, and the errors, wheel torques and wheel slip against time. Every file is
    written atomically.
    """
    import wmr  # noqa: PLC0415

    from ._run import _scenario, run  # noqa: PLC0415

    s = _scenario(scenario)
    laws = [None, "enhanced"] if laws is None else list(laws)
    rows: List[Dict[str, Any]] = []
    runs: Dict[Optional[str], Any] = {}
    for law in laws:
        own = wmr.run(s, law=law)
        mj = run(s, law=law, **params)
        runs[law] = (own, mj)
        rows.append(
            {
                "law": law or s.to_dict()["controller"]["law"],
                "wmr": {k: own.summary.get(k) for k in METRICS},
                "mujoco": {k: mj.summary.get(k) for k in METRICS},
                "facts": {k: mj.mujoco[k] for k in FACTS},
            }
        )
    result: Dict[str, Any] = {"scenario": s.name, "rows": rows, "runs": runs, "files": []}
    if out is None:
        return result
    out = Path(out)
    files = []
    md = [f"# {s.name}: wmr's plant against MuJoCo", ""]
    md.append("S9 metrics of both plants under the same controller (`wmr.Controller`), and MuJoCo's own facts.")
    md.append("")
    for row in rows:
        md.append(f"## law `{row['law']}`")
        md.append("")
        md.append("| metric | wmr | MuJoCo | MuJoCo - wmr |")
        md.append("|---|---:|---:|---:|")
        for k in METRICS:
            a, b = row["wmr"][k], row["mujoco"][k]
            md.append(f"| `{k}` | {_text(a)} | {_text(b)} | {_diff(a, b)} |")
        for k in FACTS:
            md.append(f"| MuJoCo `{k}` | | {_text(row['facts'][k])} | |")
        md.append("")
    _atomic(out / "comparison.md", "\n".join(md))
    csv = ["law,metric,wmr,mujoco"]
    for row in rows:
        for k in METRICS:
            csv.append(f"{row['law']},{k},{_text(row['wmr'][k])},{_text(row['mujoco'][k])}")
        for k in FACTS:
            csv.append(f"{row['law']},mujoco.{k},,{_text(row['facts'][k])}")
    _atomic(out / "comparison.csv", "\n".join(csv) + "\n")
    _atomic(out / "comparison.json", json.dumps({"scenario": s.name, "rows": rows}, indent=2, default=str) + "\n")
    first_mj = next(iter(runs.values()))[1]
    _atomic(out / "model.xml", first_mj.plant.xml)
    files += [out / n for n in ("comparison.md", "comparison.csv", "comparison.json", "model.xml")]
    if figure:
        files += _figure(s, runs, out)
    result["files"] = [str(f) for f in files]
    return result


def _figure(s, runs, out: Path) -> List[Path]:
    try:
        import matplotlib  # noqa: PLC0415

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt  # noqa: PLC0415
        from matplotlib.patches import Circle, Polygon  # noqa: PLC0415
    except ImportError:
        return []
    import io  # noqa: PLC0415

    import numpy as np  # noqa: PLC0415

    sd = s.to_dict()
    fig = plt.figure(figsize=(13, 10), constrained_layout=True)
    gs = fig.add_gridspec(5, 2, width_ratios=[1.1, 1])
    ax = fig.add_subplot(gs[:, 0])
    for o in sd.get("obstacles", []):
        kind = o["kind"]
        style = dict(facecolor="0.6", edgecolor="0.3")
        if kind == "circle":
            ax.add_patch(Circle(o["center"], max(o["radius"], 0.01), **style))
            for rad, ls in ((o["radius"] + o["safe_distance"], "--"), (o["radius"] + o["detection_distance"], ":")):
                ax.add_patch(Circle(o["center"], rad, fill=False, ls=ls, ec="0.5"))
        elif kind == "polygon":
            ax.add_patch(Polygon(o["vertices"], closed=True, **style))
        elif kind == "rectangle":
            (cx, cy), (w, h) = o["center"], o["size"]
            a = math.radians(o.get("rotation_deg", 0.0))
            pts = [
                (cx + px * math.cos(a) - py * math.sin(a), cy + px * math.sin(a) + py * math.cos(a))
                for px, py in ((-w / 2, -h / 2), (w / 2, -h / 2), (w / 2, h / 2), (-w / 2, h / 2))
            ]
            ax.add_patch(Polygon(pts, closed=True, **style))
        elif kind == "segment":
            (ax0, ay0), (bx, by) = o["start"], o["end"]
            ax.plot([ax0, bx], [ay0, by], color="0.4", lw=max(2.0, 72 * o.get("thickness", 0.0)))
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    first = True
    axes = [fig.add_subplot(gs[i, 1]) for i in range(5)]
    for j, (law, (own, mj)) in enumerate(runs.items()):
        col = colors[j % len(colors)]
        name = law or sd["controller"]["law"]
        a, b = own.trajectory, mj.trajectory
        if first:
            ax.plot(a["x_ref"], a["y_ref"], color="k", lw=0.8, ls="--", label="reference")
            first = False
        ax.plot(a["x"], a["y"], color=col, lw=2.2, alpha=0.45, label=f"{name}: wmr")
        ax.plot(b["x"], b["y"], color=col, lw=1.0, ls="-", label=f"{name}: MuJoCo")
        axes[0].plot(a["t"], np.hypot(a["e_x"], a["e_y"]), color=col, lw=2.2, alpha=0.45)
        axes[0].plot(b["t"], np.hypot(b["e_x"], b["e_y"]), color=col, lw=1.0)
        axes[1].plot(a["t"], np.abs(a["e_theta"]), color=col, lw=2.2, alpha=0.45)
        axes[1].plot(b["t"], np.abs(b["e_theta"]), color=col, lw=1.0)
        axes[2].plot(a["t"], a["tau_r"], color=col, lw=2.2, alpha=0.45)
        axes[2].plot(b["t"], b["tau_r"], color=col, lw=1.0)
        k = min(len(a["t"]), len(b["t"]))
        gap = np.hypot(b["x"][:k] - a["x"][:k], b["y"][:k] - a["y"][:k])
        axes[3].semilogy(a["t"][:k], np.maximum(gap, 1e-9), color=col, lw=1.0)
        sl = mj.mujoco["slip"]
        axes[4].semilogy(sl["t"], np.maximum(np.maximum(sl["right"], sl["left"]), 1e-9), color=col, lw=1.0, label=name)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(f"{s.name}: paths (thick: wmr's plant, thin: MuJoCo)")
    ax.legend(loc="best", fontsize=8)
    for axi, lab in zip(axes, ("|e_xy| (m)", "|e_theta| (rad)", "tau_r (N m)", "|P0 MuJoCo - P0 wmr| (m)", "wheel slip (m/s)")):
        axi.set_ylabel(lab)
        axi.grid(alpha=0.3)
    axes[-1].set_xlabel("t (s)")
    axes[-1].legend(fontsize=8)
    files = []
    for ext in ("png", "svg"):
        buf = io.BytesIO()
        fig.savefig(buf, format=ext, dpi=110, metadata={"Date": None} if ext == "svg" else None)
        _atomic(out / f"comparison.{ext}", buf.getvalue())
        files.append(out / f"comparison.{ext}")
    plt.close(fig)
    return files
