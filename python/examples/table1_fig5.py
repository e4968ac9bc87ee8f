"""Table I and Fig. 5 of the paper, from Python.

Table I: the PD baseline against the paper's ESO-based law on the `table1` scenario (the
paper's world with velocity noise, so that jitter shows), with the paper's printed numbers
beside ours. Fig. 5: the path of the robot under the paper's law, the reference line and the
obstacle with its avoidance and detection regions.

    python examples/table1_fig5.py [--out DIR] [--no-plot]

matplotlib is optional: without it the table is printed and the figure skipped.
"""

import argparse
import math
import os
import sys

import wmr

# The paper's Table I: |e_x| (m), |e_y| (m), e_theta (rad), jitter (the paper gives Yes/No).
PAPER_TABLE1 = {"pd": ("PD", 0.447, 0.446, 3.14, "Yes"), "paper": ("This paper", 0.400, 0.400, 3.14, "No")}


def table1():
    """Run Table I with wmr.compare and return (markdown, columns)."""
    c = wmr.compare("table1", ["pd", "paper"])
    lines = [
        "| | e_x (m) | e_y (m) | e_theta (rad) | Jitter |",
        "|---|---:|---:|---:|---:|",
    ]
    for i, law in enumerate(c["law"]):
        name, ex, ey, et, jit = PAPER_TABLE1[law]
        lines.append(f"| {name} (paper) | {ex:.3f} | {ey:.3f} | {et:.2f} | {jit} |")
        lines.append(
            f"| {name} (wmr, `{law}`) | {abs(c['final_e_x'][i]):.3f} | {abs(c['final_e_y'][i]):.3f} "
            f"| {c['final_abs_e_theta'][i]:.2f} | {c['jitter'][i]:.3f} N m/s |"
        )
    return "\n".join(lines) + "\n", c


def obstacle_patches(scenario, ax, patches):
    """Draw every round obstacle of a scenario with its avoidance and detection circles."""
    for ob in scenario.to_dict()["obstacles"]:
        if ob["kind"] != "circle":
            continue
        (cx, cy), r = ob["center"], ob["radius"]
        ax.add_patch(patches.Circle((cx, cy), r, color="0.3", label="obstacle"))
        ax.add_patch(
            patches.Circle((cx, cy), r + ob["safe_distance"], fill=False, ls="--", color="tab:red", label="avoidance region ($d_s$)")
        )
        ax.add_patch(
            patches.Circle((cx, cy), r + ob["detection_distance"], fill=False, ls=":", color="tab:orange", label="detection region ($d_d$)")
        )


def fig5(out_dir):
    """Plot Fig. 5 into out_dir/fig5_path.png (and .svg); return the file names."""
    import matplotlib

    if "MPLBACKEND" not in os.environ:
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib import patches

    r = wmr.run("paper")
    tr = r.trajectory
    fig, ax = plt.subplots(figsize=(6.4, 6.0))
    ax.plot(tr["x_ref"], tr["y_ref"], color="tab:blue", ls="--", lw=1.2, label="reference $z_r(t)$")
    ax.plot(tr["x"], tr["y"], color="k", lw=1.5, label="robot (P0)")
    ax.plot(tr["x"][0], tr["y"][0], "o", color="k", ms=5, label="start")
    obstacle_patches(r.scenario, ax, patches)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title("Fig. 5: path under the paper's law (wmr `paper`)")
    ax.grid(True, lw=0.3)
    handles, labels = ax.get_legend_handles_labels()
    seen = {}
    for h, l in zip(handles, labels):
        seen.setdefault(l, h)
    ax.legend(seen.values(), seen.keys(), loc="upper left", fontsize=8)
    files = []
    for ext in ("png", "svg"):
        path = os.path.join(out_dir, f"fig5_path.{ext}")
        fig.savefig(path, dpi=150, bbox_inches="tight")
        files.append(path)
    plt.close(fig)
    s = r.summary
    print(
        f"Fig. 5: min clearance {s['min_clearance']:.4f} m, collided {s['collided']}, "
        f"final e_x {s['final_e_x']:.4f} m, e_y {s['final_e_y']:.4f} m"
    )
    return files


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=os.path.join("out", "python-table1-fig5"), help="folder for the figures")
    ap.add_argument("--no-plot", action="store_true", help="print Table I only")
    args = ap.parse_args(argv)

    md, c = table1()
    print("Table I (final errors: means over the last 5 s; wmr's signed values are negative)\n")
    print(md)
    assert all(math.isfinite(x) for x in c["jitter"])

    if args.no_plot:
        return 0
    try:
        import matplotlib  # noqa: F401
    except ImportError:
        print("matplotlib is not installed: skipping Fig. 5 (pip install matplotlib)")
        return 0
    os.makedirs(args.out, exist_ok=True)
    with open(os.path.join(args.out, "table1.md"), "w", encoding="utf-8") as f:
        f.write(md)
    for path in fig5(args.out):
        print("wrote", path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
