#!/usr/bin/env bash
# Issue 24's measurements (docs/velocity.md, "Measured"): a Jackal-sized robot (17 kg, wheel
# radius 0.098 m, track 0.375 m, 8 N m per wheel) under the enhanced law, taking (v, omega) at
# 20 Hz through its own wheel-speed loop, beside the same robot driven by wheel torques:
#
#  1. the hand-made worlds (paper, complex, corridor): collisions, avoidance violations, final
#     and RMS errors, for torque drive, velocity drive with the observer's correction and with
#     the plain command;
#  2. the observer against the plain command on the paper world, with and without a disturbance
#     (constant 1.5 N plus 3 sin(0.5 t) N on the forward channel) and a 30 % mass error (the
#     robot 22.1 kg, the controller told 17 kg): final error, RMS over the run and from 30 s on;
#  3. issue 11's random worlds (sweeps/velocity-clutter-{velocity,torque}.toml) at the densities
#     0.10-0.25 with `wmr study`: success, collisions, violations per drive; then the same with
#     the Jackal's box footprint (sweeps/velocity-clutter-box-{torque,velocity}.toml).
#
#   scripts/velocity-bench.sh [WMR_BINARY]
#   EPISODES=1000 THREADS=2 OUT=out/velocity-bench scripts/velocity-bench.sh
#
# EPISODES (default: the sweep files' 1000) sets the episodes per density; SKIP_STUDY=1 runs
# parts 1 and 2 only. Prints markdown tables; everything run is left under OUT.
set -euo pipefail
cd "$(dirname "$0")/.."
wmr="${1:-${CARGO_TARGET_DIR:-$PWD/target}/release/wmr}"
out="${OUT:-out/velocity-bench}"
threads="${THREADS:-2}"
mkdir -p "$out"

jackal=(--set robot.mass=17.0 --set robot.inertia=0.4 --set robot.com_offset=0.0 --set robot.half_track=0.1875
    --set robot.wheel_radius=0.098 --set robot.torque_limit=8.0)
velocity=(--set robot.drive=velocity --set robot.command_rate=20.0)
heavy=(--set nominal.mass=17.0 --set nominal.inertia=0.4 --set robot.mass=22.1 --set robot.inertia=0.52)
push=(--set 'disturbance.v=[{ kind = "constant", value = 1.5 }, { kind = "sine", amplitude = 3.0, angular_frequency = 0.5 }]')

# one line of numbers from a run's folder: final and RMS errors (m), RMS from `late` s on
row() {
    python3 - "$1" "$2" "$3" <<'PY'
import csv, json, math, sys
d, label, late = sys.argv[1], sys.argv[2], float(sys.argv[3])
s = json.load(open(f"{d}/summary.json"))
e = [(float(r["e_x"]), float(r["e_y"])) for r in csv.DictReader(open(f"{d}/trajectory.csv")) if float(r["t"]) >= late]
rms_late = math.sqrt(sum(x * x + y * y for x, y in e) / max(len(e), 1))
clr = s.get("min_clearance")
print(f"| {label} | {s['status']} | {s['collided']} | {s['avoidance_violated']} | "
      f"{'-' if clr is None else f'{clr:.3f}'} | {math.hypot(s['final_e_x'], s['final_e_y']):.2e} | "
      f"{math.hypot(s['rms_e_x'], s['rms_e_y']):.4f} | {rms_late:.2e} |")
PY
}

run() { # folder, label, args...
    local dir="$out/$1" label="$2"
    shift 2
    "$wmr" run -q --out "$dir" "$@" >/dev/null || true
    row "$dir" "$label" "${LATE:-30}"
}

echo "## Hand-made worlds (enhanced law; RMS late: from 30 s on)"
echo
echo "| world / drive | status | collided | violated | min clearance (m) | final (m) | RMS (m) | RMS late (m) |"
echo "|---|---|---|---|---|---|---|---|"
for world in paper complex corridor; do
    run "$world-torque" "$world, torque" "$world" --law enhanced "${jackal[@]}"
    run "$world-observer" "$world, velocity, observer" "$world" --law enhanced "${jackal[@]}" "${velocity[@]}"
    run "$world-plain" "$world, velocity, plain" "$world" --law enhanced "${jackal[@]}" "${velocity[@]}" \
        --set controller.velocity.correction=plain
done
echo
echo "## Observer against the plain command (paper world, velocity drive at 20 Hz)"
echo
echo "| case / correction | status | collided | violated | min clearance (m) | final (m) | RMS (m) | RMS late (m) |"
echo "|---|---|---|---|---|---|---|---|"
for case in nominal push heavy both; do
    case "$case" in
        nominal) extra=() ;;
        push) extra=("${push[@]}") ;;
        heavy) extra=("${heavy[@]}") ;;
        both) extra=("${push[@]}" "${heavy[@]}") ;;
    esac
    for c in observer plain; do
        run "obs-$case-$c" "$case, $c" paper --law enhanced "${jackal[@]}" "${velocity[@]}" \
            --set controller.velocity.correction=$c ${extra[@]+"${extra[@]}"}
    done
    run "obs-$case-torque" "$case, torque-driven" paper --law enhanced "${jackal[@]}" ${extra[@]+"${extra[@]}"}
done
echo

if [ "${SKIP_STUDY:-0}" = 1 ]; then
    exit 0
fi
echo "## Random worlds (wmr study, densities 0.10-0.25)"
echo
for drive in torque velocity box-torque box-velocity; do
    file="sweeps/velocity-clutter-$drive.toml"
    if [ -n "${EPISODES:-}" ]; then
        mkdir -p "$out/sweeps"
        sed "s/^episodes = .*/episodes = $EPISODES/" "$file" >"$out/sweeps/velocity-clutter-$drive.toml"
        file="$out/sweeps/velocity-clutter-$drive.toml"
    fi
    "$wmr" study "$file" --densities 0.1,0.15,0.2,0.25 --threads "$threads" --out "$out/study-$drive" >/dev/null
    for d in "$out/study-$drive"/density-*; do
        python3 - "$d/aggregate.json" "$drive" "$(basename "$d")" <<'PY'
import json, sys
agg = json.load(open(sys.argv[1]))
rows = agg["laws"] if isinstance(agg, dict) and "laws" in agg else agg
for r in rows:
    keys = ("episodes", "success_rate", "collisions", "avoidance_violations", "diverged", "invalid")
    print(f"{sys.argv[2]} {sys.argv[3]} {r.get('law')}: " + ", ".join(f"{k} {r.get(k)}" for k in keys))
PY
    done
done
