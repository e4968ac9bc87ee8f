#!/usr/bin/env bash
# scripts/ros2-check.sh [--json]: wmr-ros2 over DDS, inside a loopback-only network namespace.
#
#  (a) `controller --exact-state` + `robot --lockstep` on `paper`: the end state must equal
#      `wmr run paper`'s final row bit for bit (and once more over odometry, reported);
#  (b) `controller` against an independent DDS peer, Eclipse Cyclone DDS from PyPI playing a
#      simple robot in Python (scripts/ros2_peer.py), at 1 kHz for 10 s;
#  (c) the timeout case: the peer stops publishing; the controller must send zero efforts
#      within its timeout (3 periods) and recover when the peer resumes;
#  (d) lockstep with the lidar (sweeps/jackal.toml among three posts, to its goal) and with
#      velocity commands (`paper`, robot.drive = "velocity", --output twist): both end at
#      `wmr run`'s final row bit for bit;
#  (e) the controller seeing through a lidar against the Cyclone DDS peer publishing LaserScan
#      at 20 Hz and odometry at 1 kHz for 10 s: every scan it publishes is used (the
#      controller's `scans_used`); the scans stop for 0.3 s mid-run: zero efforts after the
#      scan timeout, efforts again when they resume;
#  (f) `--output twist` against the Cyclone DDS peer playing a velocity-driven robot (odometry
#      at 1 kHz for 10 s): it receives every Twist, at the command rate (20 Hz).
#
# The namespace has only `lo`: nothing of this traffic can leave it (checked: its interfaces
# and routes are listed, and the DDS participants are told to use 127.0.0.1 only).
# Prints one JSON object (with --json, only that). Exits non-zero when (a), (c), (d), (e), (f),
# delivery (>= 99.9 %) or discovery (< 5 s) fail; the timing figures of (b) (rate >= 990 Hz, round trip median
# < 1 ms, p99 < 5 ms) depend on the machine's load and fail the run only with
# ROS2_CHECK_STRICT=1 (their verdicts are in the JSON either way).
#
# Needs root (ip netns). Installs what is missing: iproute2 (Debian), cyclonedds (PyPI, a
# wheel) in a virtual environment ($ROS2_VENV, default a temporary one).
set -euo pipefail
cd "$(dirname "$0")/.."
JSON_ONLY=0
[[ "${1:-}" == "--json" ]] && JSON_ONLY=1
say() { if [[ $JSON_ONLY == 0 ]]; then echo "ros2-check: $*" >&2; fi; }
TARGET="${CARGO_TARGET_DIR:-$PWD/target}"
WORK="$(mktemp -d)"
NS="wmr-ros2-$$"

# ---- what it needs ----------------------------------------------------------------------------
if ! command -v ip >/dev/null; then
  say "installing iproute2"
  apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends iproute2 >/dev/null
fi
VENV="${ROS2_VENV:-$WORK/venv}"
if ! "$VENV/bin/python" -c "import cyclonedds" 2>/dev/null; then
  say "installing cyclonedds (wheel) in $VENV"
  if ! python3 -m venv "$VENV" >/dev/null 2>&1; then
    apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq python3-venv >/dev/null
    python3 -m venv "$VENV"
  fi
  "$VENV/bin/python" -m pip install --quiet --only-binary=:all: cyclonedds
fi
PY="$VENV/bin/python"
ROS2="$TARGET/release/wmr-ros2"
WMR="$TARGET/release/wmr"
# ROS2_CHECK_PREBUILT=1 (CI): use the binaries earlier steps built (`cargo test --release -p
# wmr-ros2` builds the node for its tests) instead of building them in another feature set
if [[ "${ROS2_CHECK_PREBUILT:-0}" != 1 || ! -x "$ROS2" || ! -x "$WMR" ]]; then
  cargo build --release -q -p wmr-ros2 -p wmr-cli
fi

# ---- the namespace ------------------------------------------------------------------------------
PIDS=()
cleanup() {
  for p in "${PIDS[@]}"; do kill "$p" 2>/dev/null || true; done
  ip netns del "$NS" 2>/dev/null || true
  rm -rf "$WORK"
}
trap cleanup EXIT
ip netns add "$NS"
ip netns exec "$NS" ip link set lo up
in_ns() { ip netns exec "$NS" "$@"; }
# real-time scheduling, as a robot's control loop has, when the machine allows it
SCHED="other"
RT=()
if chrt -f 20 true 2>/dev/null; then SCHED="fifo:20"; RT=(chrt -f 20); fi
NET=(--network 127.0.0.1)
export CYCLONEDDS_URI='<CycloneDDS><Domain id="any"><General><Interfaces><NetworkInterface name="lo"/></Interfaces><AllowMulticast>false</AllowMulticast></General><Discovery><Peers><Peer address="127.0.0.1"/></Peers><ParticipantIndex>auto</ParticipantIndex></Discovery></Domain></CycloneDDS>'

# ---- (a) lockstep over DDS against `wmr run paper` -------------------------------------------
say "(a) lockstep: controller + robot --lockstep on paper"
"$WMR" run paper --out "$WORK/paper" >/dev/null
t0=$SECONDS
# the lockstep robot waits for each command as long as it takes: the controller's watchdog must
# not cut in on a slow tick (a zero it sends would not be applied, but its observer would be
# told so), hence the long timeout here
# tell it so), hence the long timeout here. Twice: the state as the exact-state message (the
# heading unchanged: bit for bit by construction), then as odometry (the heading as a
# quaternion, exact for most headings only: reported, not required)
for via in exact odom; do
  flag=(); [[ $via == exact ]] && flag=(--exact-state)
  in_ns "${RT[@]}" "$ROS2" controller --scenario paper "${NET[@]}" "${flag[@]}" --state-qos reliable:100 --timeout 10 \
    --exit-after-idle 2 --max-wait 60 >"$WORK/a-$via-controller.json" 2>"$WORK/a-$via-controller.err" &
  PIDS+=($!)
  in_ns "${RT[@]}" "$ROS2" robot --scenario paper --lockstep "${NET[@]}" --state-qos reliable:100 \
    >"$WORK/a-$via-robot.json" 2>"$WORK/a-$via-robot.err"
  wait "${PIDS[-1]}" || true
done
say "(a) took $((SECONDS - t0)) s"

# ---- (b) and (c): the controller against Cyclone DDS -----------------------------------------
say "(b, c) controller against Cyclone DDS at 1 kHz for 10 s, then silence and resume"
in_ns "${RT[@]}" "$ROS2" controller --scenario paper "${NET[@]}" --exit-after-idle 1 --max-wait 60 \
  >"$WORK/b-controller.json" 2>"$WORK/b-controller.err" &
PIDS+=($!)
in_ns "${RT[@]}" "$PY" scripts/ros2_peer.py --rate 1000 --duration 10 --pause 0.1 --resume 0.5 \
  >"$WORK/b-peer.json" 2>"$WORK/b-peer.err" || { cat "$WORK/b-peer.err" >&2; exit 1; }
wait "${PIDS[-1]}" || true

# ---- (d) lockstep with the lidar and with velocity commands ----------------------------------
say "(d) lockstep: a lidar scenario and a velocity-driven one"
# sweeps/jackal.toml among three posts (crates/ros2/tests/nodes.rs has the same world)
python3 - "$WORK/jackal-posts.toml" <<'PYEOF'
import sys
text = open("sweeps/jackal.toml").read()
posts = ('obstacles = [\n  { kind = "circle", center = [0.3, 2.0], radius = 0.15 },\n  '
         '{ kind = "circle", center = [-0.5, 3.5], radius = 0.2 },\n  '
         '{ kind = "rectangle", center = [0.6, 5.0], size = [0.6, 0.3] },\n]\n')
out = text.replace("obstacles = []", posts, 1).replace("duration = 100.0", "duration = 20.0", 1)
assert out != text
open(sys.argv[1], "w").write(out)
PYEOF
"$WMR" run "$WORK/jackal-posts.toml" --law enhanced --out "$WORK/jackal" >/dev/null
VEL=(--set 'robot.drive="velocity"')
"$WMR" run paper "${VEL[@]}" --out "$WORK/paper-velocity" >/dev/null
t0=$SECONDS
in_ns "${RT[@]}" "$ROS2" controller --scenario "$WORK/jackal-posts.toml" --law enhanced "${NET[@]}" --exact-state \
  --state-qos reliable:100 --scan-qos reliable:10 --timeout 10 --exit-after-idle 2 --max-wait 60 \
  >"$WORK/d-lidar-controller.json" 2>"$WORK/d-lidar-controller.err" &
PIDS+=($!)
in_ns "${RT[@]}" "$ROS2" robot --scenario "$WORK/jackal-posts.toml" --lockstep --stop-at-goal "${NET[@]}" \
  --state-qos reliable:100 --scan-qos reliable:10 >"$WORK/d-lidar-robot.json" 2>"$WORK/d-lidar-robot.err"
wait "${PIDS[-1]}" || true
in_ns "${RT[@]}" "$ROS2" controller --scenario paper "${VEL[@]}" --output twist "${NET[@]}" --exact-state \
  --state-qos reliable:100 --timeout 10 --exit-after-idle 2 --max-wait 60 \
  >"$WORK/d-twist-controller.json" 2>"$WORK/d-twist-controller.err" &
PIDS+=($!)
in_ns "${RT[@]}" "$ROS2" robot --scenario paper "${VEL[@]}" --lockstep "${NET[@]}" --state-qos reliable:100 \
  >"$WORK/d-twist-robot.json" 2>"$WORK/d-twist-robot.err"
wait "${PIDS[-1]}" || true
say "(d) took $((SECONDS - t0)) s"

# ---- (e) scans from Cyclone DDS, (f) Twist to Cyclone DDS --------------------------------------
say "(e) controller with a lidar against Cyclone DDS: LaserScan at 20 Hz, odometry at 1 kHz, 10 s"
in_ns "${RT[@]}" "$ROS2" controller --scenario sweeps/jackal.toml "${NET[@]}" --exit-after-idle 1 --max-wait 60 \
  >"$WORK/e-controller.json" 2>"$WORK/e-controller.err" &
PIDS+=($!)
in_ns "${RT[@]}" "$PY" scripts/ros2_peer.py --rate 1000 --duration 10 --scan-rate 20 --scan-pause 0.3 \
  --pause 0 --resume 0.1 >"$WORK/e-peer.json" 2>"$WORK/e-peer.err" || { cat "$WORK/e-peer.err" >&2; exit 1; }
wait "${PIDS[-1]}" || true
say "(f) --output twist against Cyclone DDS: odometry at 1 kHz, 10 s"
in_ns "${RT[@]}" "$ROS2" controller --scenario paper "${VEL[@]}" --output twist "${NET[@]}" --exit-after-idle 1 \
  --max-wait 60 >"$WORK/f-controller.json" 2>"$WORK/f-controller.err" &
PIDS+=($!)
in_ns "${RT[@]}" "$PY" scripts/ros2_peer.py --twist --rate 1000 --duration 10 \
  >"$WORK/f-peer.json" 2>"$WORK/f-peer.err" || { cat "$WORK/f-peer.err" >&2; exit 1; }
wait "${PIDS[-1]}" || true

# ---- nothing left the namespace --------------------------------------------------------------
in_ns ip -o link show >"$WORK/links"
in_ns ip -o addr show >"$WORK/addrs"
in_ns ip route show >"$WORK/routes"
in_ns ip -s -o link show lo >"$WORK/lo-stats"

"$PY" - "$WORK" "$SCHED" "$JSON_ONLY" <<'EOF'
import csv, json, os, sys
work, sched, json_only = sys.argv[1], sys.argv[2], sys.argv[3] == "1"
def load(name):
    try:
        with open(os.path.join(work, name)) as f:
            return json.loads(f.read().strip().splitlines()[-1])
    except Exception as e:
        err = open(os.path.join(work, name.replace(".json", ".err"))).read()[-2000:]
        sys.exit(f"ros2-check: {name} has no JSON ({e}); stderr:\n{err}")
robot, ctrl_a, robot_o, ctrl_o, peer, ctrl_b = (load(n) for n in (
    "a-exact-robot.json", "a-exact-controller.json", "a-odom-robot.json", "a-odom-controller.json",
    "b-peer.json", "b-controller.json"))
d_lidar_r, d_lidar_c, d_twist_r, d_twist_c, e_peer, e_ctrl, f_peer, f_ctrl = (load(n) for n in (
    "d-lidar-robot.json", "d-lidar-controller.json", "d-twist-robot.json", "d-twist-controller.json",
    "e-peer.json", "e-controller.json", "f-peer.json", "f-controller.json"))
def last_row(run):
    with open(os.path.join(work, run, "trajectory.csv")) as f:
        return list(csv.DictReader(f))[-1]
last = last_row("paper")
keys = ["t", "x", "y", "theta", "v", "omega"]
lidar_last, twist_last = last_row("jackal"), last_row("paper-velocity")
lockstep_lidar = all(float(lidar_last[k]) == float(d_lidar_r[k]) for k in keys) and d_lidar_r["reached_goal"] \
    and d_lidar_c["scans_used"] == d_lidar_r["scans_published"] and d_lidar_c["zero_efforts_sent"] == 0
lockstep_twist = all(float(twist_last[k]) == float(d_twist_r[k]) for k in keys) and d_twist_c["zero_efforts_sent"] == 0
pause = e_peer.get("scan_pause") or {}
ages = [a for a in e_ctrl["stale_scan_first_age_ms"] if a is not None]
scans_all_used = e_ctrl["scans_used"] == e_peer["scans_published"] and e_ctrl["scans_refused"] == 0
scan_timeout_ok = bool(ages) and ages[0] <= e_ctrl["scan_timeout_s"] * 1e3 + 1.0 and pause.get("all_zero") \
    and pause.get("efforts_again")
h_ns = round(f_ctrl["period_s"] * 1e9)
twists_expected = (f_ctrl["last_stamp_ns"] - f_ctrl["origin_stamp_ns"]) // h_ns + 1
twists_sent = f_ctrl["commands_sent"] - f_ctrl["zero_efforts_sent"]
twist_all = f_peer["twists_received"] == twists_expected == twists_sent == f_ctrl["control_steps"]
twist_rate_ok = abs(f_peer["twist_rate_hz"] * f_ctrl["period_s"] - 1.0) < 0.01
# both sides print shortest round-trip decimals: equal floats are equal bits
lockstep = all(float(last[k]) == float(robot[k]) for k in keys) and robot["ticks"] == ctrl_a["stepped"]
lockstep_odom = all(float(last[k]) == float(robot_o[k]) for k in keys) and robot_o["ticks"] == ctrl_o["stepped"]
links = [l.split(":")[1].strip().split("@")[0] for l in open(os.path.join(work, "links"))]
routes = [l.strip() for l in open(os.path.join(work, "routes")) if l.strip()]
lo = open(os.path.join(work, "lo-stats")).read().split("\\")
rx = [i for i, part in enumerate(lo) if "RX:" in part]
rx_packets = int(lo[rx[0] + 1].split()[1]) if rx and len(lo) > rx[0] + 1 else None
reaction = ctrl_b["timeout_reaction_ms"]["last"]
period_ms = ctrl_b["period_s"] * 1e3
timeout_ok = (
    reaction is not None and reaction <= ctrl_b["timeout_s"] * 1e3 + period_ms
    and peer["timeout_zero_all_zero"] and peer["timeout_recovered_after_ms"] is not None
)
out = {
    "lockstep_identical": lockstep,
    "received_fraction": peer["received_fraction"],
    "rate_hz": peer["rate_hz"],
    "rtt_median_ms": peer["rtt_median_ms"],
    "rtt_p99_ms": peer["rtt_p99_ms"],
    "discovery_s": peer["discovery_s"],
    "timeout_zero_efforts": timeout_ok,
    "lockstep_lidar_identical": lockstep_lidar,
    "lockstep_twist_identical": lockstep_twist,
    "scans_published": e_peer["scans_published"],
    "scans_used": e_ctrl["scans_used"],
    "scan_timeout_zero_efforts": scan_timeout_ok,
    "twists_expected": twists_expected,
    "twists_received": f_peer["twists_received"],
    "twist_rate_hz": f_peer["twist_rate_hz"],
    "details": {
        "lockstep_final": {k: robot[k] for k in keys},
        "wmr_run_final": {k: float(last[k]) for k in keys},
        "lockstep_ticks": robot["ticks"], "lockstep_wall_s": round(robot["wall_s"], 2),
        "lockstep_ignored_commands": robot["ignored_commands"],
        "lockstep_odometry_identical": lockstep_odom,
        "lockstep_odometry_final": {k: robot_o[k] for k in keys},
        "lockstep_odometry_inexact_headings": robot_o["inexact_headings"],
        "peer_states": peer["states_published"], "peer_answered": peer["commands_answered"],
        "rtt_max_ms": peer["rtt_max_ms"],
        "timeout_ms": ctrl_b["timeout_s"] * 1e3,
        "timeout_reaction_ms": reaction,
        "timeout_zero_seen_by_peer_after_ms": peer["timeout_zero_after_ms"],
        "timeout_zero_commands": peer["timeout_zero_commands"],
        "timeout_recovered_after_ms": peer["timeout_recovered_after_ms"],
        "controller_timeouts_during_run": ctrl_b["timeouts"],
        "qos_mismatches": sum(j["qos_mismatches"] for j in (ctrl_a, ctrl_o, ctrl_b, robot, robot_o, d_lidar_r,
                                                           d_lidar_c, d_twist_r, d_twist_c, e_ctrl, f_ctrl)),
        "type_mismatches": sum(j["type_mismatches"] for j in (ctrl_a, ctrl_o, ctrl_b, robot, robot_o, d_lidar_r,
                                                             d_lidar_c, d_twist_r, d_twist_c, e_ctrl, f_ctrl)),
        "namespace_links": links, "namespace_routes": routes, "namespace_lo_rx_packets": rx_packets,
        "lockstep_lidar_final": {k: d_lidar_r[k] for k in keys},
        "lockstep_lidar_wmr_run_final": {k: float(lidar_last[k]) for k in keys},
        "lockstep_lidar_scans": d_lidar_r["scans_published"], "lockstep_lidar_wall_s": round(d_lidar_r["wall_s"], 2),
        "lockstep_twist_final": {k: d_twist_r[k] for k in keys},
        "lockstep_twist_wmr_run_final": {k: float(twist_last[k]) for k in keys},
        "lockstep_twist_commands": d_twist_r["velocity_commands"], "lockstep_twist_wall_s": round(d_twist_r["wall_s"], 2),
        "scan_peer_rtt_median_ms": e_peer["rtt_median_ms"], "scan_peer_received_fraction": e_peer["received_fraction"],
        "scans_received": e_ctrl["scans_received"], "scans_refused": e_ctrl["scans_refused"],
        "scan_timeout_first_zero_age_ms": ages[0] if ages else None,
        "scan_pause_zero_commands": pause.get("zero_commands"),
        "state_timeouts_during_scan_run": e_ctrl["timeouts"],
        "twists_sent": twists_sent, "twist_control_steps": f_ctrl["control_steps"],
        "twist_peer_states": f_peer["states_published"],
        "sched": sched, "load_avg_1m": peer["load_avg_1m"],
    },
}
hard = {
    "lockstep_identical": lockstep,
    "received_fraction >= 0.999": peer["received_fraction"] >= 0.999,
    "discovery_s < 5": peer["discovery_s"] < 5,
    "timeout_zero_efforts": timeout_ok,
    "lockstep_lidar_identical": lockstep_lidar,
    "lockstep_twist_identical": lockstep_twist,
    "every scan used": scans_all_used,
    "scan_timeout_zero_efforts": scan_timeout_ok,
    "every Twist received": twist_all,
    "twist rate within 1 %": twist_rate_ok,
    "only lo in the namespace": links == ["lo"] and all(r.startswith(("127.", "local", "::1")) for r in routes),
}
soft = {
    "rate_hz >= 990": peer["rate_hz"] >= 990,
    "rtt_median_ms < 1": peer["rtt_median_ms"] < 1,
    "rtt_p99_ms < 5": peer["rtt_p99_ms"] < 5,
}
out["pass"] = {**hard, **soft}
print(json.dumps(out, indent=None if json_only else 1))
failed = [k for k, v in hard.items() if not v]
if os.environ.get("ROS2_CHECK_STRICT") == "1":
    failed += [k for k, v in soft.items() if not v]
if failed:
    sys.exit("ros2-check: FAILED: " + ", ".join(failed))
if not json_only:
    print("ros2-check: ok" + ("" if all(soft.values()) else " (timing figures outside their targets: " +
          ", ".join(k for k, v in soft.items() if not v) + f"; load average {peer['load_avg_1m']})"), file=sys.stderr)
EOF
