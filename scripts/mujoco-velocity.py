#!/usr/bin/env python3
"""The velocity-driven robot on MuJoCo against wmr's own plant (issue 24 item 3; docs/mujoco.md,
"A velocity-driven robot"): paper-traction, and the Jackal-sized robot of docs/velocity.md on the
paper and complex worlds, under `enhanced`, each torque-driven and velocity-driven (20 Hz, the
wheel loop's defaults) with the loop fed by the wheels' encoders and by the rolling speeds.
Prints a markdown table. Needs the package with its MuJoCo extra (pip install './python[mujoco]').

    python scripts/mujoco-velocity.py
"""

import math
import time

import wmr
import wmr.mujoco as wm

JACKAL = {
    "robot.mass": 17.0, "robot.inertia": 0.4, "robot.com_offset": 0.0, "robot.half_track": 0.1875,
    "robot.wheel_radius": 0.098, "robot.torque_limit": 8.0,
}
VELOCITY = {"robot.drive": "velocity", "robot.command_rate": 20.0}
CASES = [("paper-traction", {}, "paper-traction"), ("paper", JACKAL, "paper, Jackal"), ("complex", JACKAL, "complex, Jackal")]

print("| world, robot | drive (wheel speeds) | final, wmr (m) | final, MuJoCo (m) | final states apart (m) "
      "| min clearance wmr / MuJoCo (m) | time in detection wmr / MuJoCo (s) | collided / violated | peak slip (m/s) "
      "| resets | MuJoCo run CPU (s) |")
print("|---|---|---:|---:|---:|---|---|---|---:|---:|---:|")
for world, sets, label in CASES:
    for drive, extra, wheel_speeds in (("torque", {}, None), ("velocity", VELOCITY, "encoders"), ("velocity", VELOCITY, "rolling")):
        s = wmr.load(world, {**sets, **extra})
        c0 = time.process_time()
        mj = wm.run(s, "enhanced") if wheel_speeds is None else wm.run(s, "enhanced", wheel_speeds=wheel_speeds)
        cpu = time.process_time() - c0
        o, m = wmr.run(s, law="enhanced").summary, mj.summary
        apart = math.hypot(m["final_e_x"] - o["final_e_x"], m["final_e_y"] - o["final_e_y"])
        flags = "/".join("yes" if o[k] or m[k] else "no" for k in ("collided", "avoidance_violated"))
        print(f"| {label} | {drive}{'' if wheel_speeds is None else f' ({wheel_speeds})'} "
              f"| {math.hypot(o['final_e_x'], o['final_e_y']):.2e} | {math.hypot(m['final_e_x'], m['final_e_y']):.2e} "
              f"| {apart:.1e} | {o['min_clearance']:.4f} / {m['min_clearance']:.4f} "
              f"| {o['time_in_detection']:.3f} / {m['time_in_detection']:.3f} | {flags} | {mj.mujoco['max_slip']:.1e} "
              f"| {mj.mujoco['resets']} | {cpu:.1f} |", flush=True)
