#!/usr/bin/env bash
# The paper's closed loop on an emulated Cortex-M4F (firmware/, docs/firmware.md):
#
#   scripts/firmware.sh [--json] [--pieces]
#
# Installs what it needs if missing (the thumbv7em-none-eabihf target, QEMU's qemu-system-arm,
# the GNU Arm toolchain whose libgcc provides the f64 add and multiply), builds the firmware,
# runs all 60 001 ticks on QEMU's mps2-an386 board under `timeout`, and compares the final
# state with the native simulator's (`wmr run paper`, last row of trajectory.csv, parsed
# exactly) bit for bit. It also checks that the control step has no panic path: a build whose
# panic handler is an undefined symbol must link, and the same build with a deliberate panic
# path must not (so the check is known to bite).
#
# Prints a summary, or with --json one JSON object: ticks, x_bits .. omega_bits (hex), identical,
# flash_bytes, ram_bytes (.data + .bss), stack_peak_bytes, control_instructions_mean/max,
# plant_instructions_mean. --pieces also runs the build that measures each piece of the control
# step and prints their means (to stderr with --json). Exits non-zero if the state is not
# identical, a check fails, or a budget is exceeded: control step <= 15 000 instructions mean
# and <= 20 000 max, flash < 64 KiB, RAM (.data + .bss + stack peak) < 8 KiB, QEMU < 60 s.
set -euo pipefail
cd "$(dirname "$0")/.."
root="$PWD"
json=0
pieces=0
for arg in "$@"; do
  case "$arg" in
    --json) json=1 ;;
    --pieces) pieces=1 ;;
    *) echo "usage: scripts/firmware.sh [--json] [--pieces]" >&2; exit 2 ;;
  esac
done
# progress and details go to stderr when stdout is the JSON object
say() { if [ "$json" = 1 ]; then echo "firmware: $*" >&2; else echo "firmware: $*"; fi; }
fail() { echo "firmware: FAILED: $*" >&2; exit 1; }

# ---- tools -----------------------------------------------------------------------------------
target=thumbv7em-none-eabihf
if ! rustup target list --installed | grep -qx "$target"; then
  rustup target add "$target" >&2
fi
missing=()
command -v qemu-system-arm >/dev/null || missing+=(qemu-system-arm)
command -v arm-none-eabi-gcc >/dev/null || missing+=(gcc-arm-none-eabi)
command -v python3 >/dev/null || missing+=(python3)
if [ "${#missing[@]}" -gt 0 ]; then
  say "installing ${missing[*]}"
  apt-get update -qq >&2
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi

# the firmware has its own lock file: its libm must be the simulator's (same f64 functions)
libm_of() { grep -A1 '^name = "libm"$' "$1" | sed -n 's/^version = "\(.*\)"$/\1/p'; }
[ "$(libm_of Cargo.lock)" = "$(libm_of firmware/Cargo.lock)" ] ||
  fail "libm $(libm_of firmware/Cargo.lock) in firmware/Cargo.lock, $(libm_of Cargo.lock) in Cargo.lock"

host_target="${CARGO_TARGET_DIR:-$root/target}"
fw_target="$host_target/firmware"
elf="$fw_target/$target/release/wmr-firmware"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
fw_cargo() { (cd firmware && cargo build --release --quiet --target-dir "$fw_target" "$@"); }
# its own workspace, so the root's `cargo fmt --all --check` does not see it
(cd firmware && cargo fmt --check) || fail "firmware/ is not formatted (cd firmware && cargo fmt)"

# ---- no panic path: the panic-never build links, the canary does not --------------------------
say "building with --features panic-never (the panic handler is an undefined symbol)"
if ! fw_cargo --features panic-never 2> "$tmp/never.log"; then
  cat "$tmp/never.log" >&2
  fail "the firmware links a panicking branch (see the linker error above)"
fi
say "building with --features panic-never,panic-canary (a panic path that must be found)"
if fw_cargo --features panic-never,panic-canary 2> "$tmp/canary.log"; then
  fail "the panic-never check did not catch the deliberate panic path: the check is not working"
fi
grep -q "ERROR(wmr-firmware panic-never)" "$tmp/canary.log" ||
  { cat "$tmp/canary.log" >&2; fail "the canary build failed for another reason than its panic path"; }

# ---- the firmware on QEMU ------------------------------------------------------------------------
say "building the firmware"
fw_cargo
# semihosting output on QEMU's standard output; -icount shift=0: one instruction per virtual ns
qemu=(qemu-system-arm -machine mps2-an386 -cpu cortex-m4 -nographic -monitor none -serial none
  -chardev stdio,id=semihost -semihosting-config enable=on,target=native,chardev=semihost
  -icount shift=0 -kernel)
say "running 60 001 ticks on qemu-system-arm -machine mps2-an386 -cpu cortex-m4 -icount shift=0"
t0=$(date +%s.%N)
if ! timeout 300 "${qemu[@]}" "$elf" > "$tmp/fw.out" 2> "$tmp/fw.err"; then
  cat "$tmp/fw.out" "$tmp/fw.err" >&2
  fail "the firmware did not exit with success under QEMU (timeout 300 s)"
fi
t1=$(date +%s.%N)
wall=$(python3 -c "print(f'{$t1 - $t0:.1f}')")
grep -qx done "$tmp/fw.out" || { cat "$tmp/fw.out" >&2; fail "the firmware's output is incomplete"; }

pieces_out=/dev/null
if [ "$pieces" = 1 ]; then
  say "building and running the per-piece measurement (--features pieces)"
  fw_cargo --features pieces
  timeout 600 "${qemu[@]}" "$elf" > "$tmp/pieces.out"
  pieces_out="$tmp/pieces.out"
  fw_cargo # leave the measured build in place
fi

# ---- the native reference: wmr run paper ------------------------------------------------------------
wmr="$host_target/release/wmr"
say "native reference: wmr run paper"
cargo build --release --quiet -p wmr-cli
"$wmr" run paper --out "$tmp/paper" -q

# ---- compare, measure, report -------------------------------------------------------------------------
python3 - "$tmp/fw.out" "$tmp/paper/trajectory.csv" "$elf" "$json" "$wall" "$pieces_out" <<'PY'
import json, struct, sys

fw_out, csv_path, elf_path, as_json, wall, pieces_out = sys.argv[1:7]
as_json, wall = as_json == "1", float(wall)
err = sys.stderr if as_json else sys.stdout

fw = {}
for line in open(fw_out):
    parts = line.split()
    if len(parts) == 2:
        fw[parts[0]] = parts[1]

# the native state at the last tick: trajectory.csv holds shortest round-trip decimals, which
# Python parses to the exact f64
with open(csv_path) as f:
    header = f.readline().strip().split(",")
    last = None
    for last in f:
        pass
row = dict(zip(header, last.strip().split(",")))
names = ["x", "y", "theta", "v", "omega"]
native = {n: struct.unpack("<Q", struct.pack("<d", float(row[n])))[0] for n in names}
firmware = {n: int(fw[n + "_bits"], 16) for n in names}
identical = all(native[n] == firmware[n] for n in names)

# sizes from the ELF's section headers (ELF32, little endian)
data = open(elf_path, "rb").read()
shoff, = struct.unpack_from("<I", data, 0x20)
shentsize, shnum, shstrndx = struct.unpack_from("<HHH", data, 0x2E)
def section(i):
    return struct.unpack_from("<IIIIIIIIII", data, shoff + i * shentsize)
strtab = section(shstrndx)
SHF_ALLOC, SHT_PROGBITS, RAM = 0x2, 1, (0x20000000, 0x20400000)
flash = ram = 0
sections = {}
for i in range(shnum):
    name_off, typ, flags, addr, off, size = section(i)[:6]
    name = data[strtab[4] + name_off:].split(b"\0", 1)[0].decode()
    if not flags & SHF_ALLOC:
        continue
    sections[name] = size
    if typ == SHT_PROGBITS:
        flash += size          # loaded into flash (.data as its initial image)
    if RAM[0] <= addr < RAM[1]:
        ram += size            # .data, .bss, .uninit

ticks = int(fw["ticks"])
control_mean = int(fw["control_instructions_sum"]) / int(fw["control_ticks"])
control_max = int(fw["control_instructions_max"])
plant_mean = int(fw["plant_instructions_sum"]) / int(fw["plant_ticks"])
stack = int(fw["stack_peak_bytes"])
report = {
    "ticks": ticks,
    "x_bits": fw["x_bits"], "y_bits": fw["y_bits"], "theta_bits": fw["theta_bits"],
    "v_bits": fw["v_bits"], "omega_bits": fw["omega_bits"],
    "identical": identical,
    "flash_bytes": flash,
    "ram_bytes": ram,
    "stack_peak_bytes": stack,
    "control_instructions_mean": round(control_mean, 1),
    "control_instructions_max": control_max,
    "plant_instructions_mean": round(plant_mean, 1),
}

checks = [
    (ticks == 60001, f"ticks {ticks}, want 60001"),
    (identical, "final state differs from the native simulator's: "
        + ", ".join(f"{n} {firmware[n]:#018x} vs {native[n]:#018x}" for n in names if native[n] != firmware[n])),
    (control_mean <= 15000, f"control step {control_mean:.0f} instructions mean > 15 000"),
    (control_max <= 20000, f"control step {control_max} instructions max > 20 000"),
    (flash < 64 * 1024, f"flash {flash} B >= 64 KiB"),
    (ram + stack < 8 * 1024, f"RAM {ram} B + stack {stack} B >= 8 KiB"),
    (wall < 60, f"QEMU took {wall} s >= 60 s"),
    (abs(int(fw["meter_check_1000_nops"]) - 1000) <= 8,
        f"the instruction meter reads {fw['meter_check_1000_nops']} for 1 000 nops"),
]

print(f"firmware: QEMU wall time {wall} s; sections {sections}; "
      f"meter: {fw['meter_instructions_per_count']} instructions per SysTick count, "
      f"1 000 nops read as {fw['meter_check_1000_nops']}; control max tick {control_max}, "
      f"plant max {fw['plant_instructions_max']}", file=err)
if pieces_out != "/dev/null":
    p = {}
    for line in open(pieces_out):
        parts = line.split()
        if len(parts) == 2 and (parts[0].startswith("piece_") or parts[0].startswith("op_")):
            p[parts[0]] = int(parts[1])
    ticks_p = int(fw["control_ticks"])
    for key, v in p.items():
        if key.endswith("_sum"):
            name = key[len("piece_"):-len("_sum")]
            print(f"firmware: piece {name:<12} mean {v / ticks_p:8.0f}  max {p['piece_' + name + '_max']:6d} instructions", file=err)
        elif key.startswith("op_"):
            print(f"firmware: op    {key[3:]:<12} {v:8d} instructions", file=err)

if as_json:
    print(json.dumps(report))
else:
    for k, v in report.items():
        print(f"  {k}: {v}")
failed = [why for ok, why in checks if not ok]
for why in failed:
    print(f"firmware: FAILED: {why}", file=sys.stderr)
sys.exit(1 if failed else 0)
PY
