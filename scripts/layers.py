#!/usr/bin/env python3
"""The layering of docs/architecture.md, checked against the code.

1. Crates: every dependency of a wmr crate (`cargo metadata`, all kinds) goes to a crate of a
   lower layer, never sideways or up.
2. Files: inside each crate, no two source files import each other in a loop (an import is any
   `crate::m`, `super::m` or `self::m` path outside comments and string literals).

    scripts/layers.py [ROOT]     check (this checkout, or ROOT), print the layers, exit 1 on a violation

Needs python3 and cargo; nothing else.
"""
import json
import os
import re
import subprocess
import sys

ROOT = os.path.abspath(sys.argv[1]) if len(sys.argv) > 1 else os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

# (layer, crates): a crate may depend on crates of lower layers only
LAYERS = [
    (1, ["wmr-core"]),
    (2, ["wmr-nav"]),
    (3, ["wmr-scenario"]),
    (4, ["wmr-sim"]),
    (5, ["wmr-sweep", "wmr-record"]),
    (6, ["wmr-report"]),
    (7, ["wmr-wasm", "wmr-ffi", "wmr-ros2", "wmr-python", "wmr-fuzz"]),
    (8, ["wmr-playground"]),
    (9, ["wmr-cli", "wmr-bench"]),
]
# crates outside the main workspace, read by their manifests
EXTRA = ["python/rust/Cargo.toml", "firmware/Cargo.toml", "fuzz/Cargo.toml"]
LAYER = {c: n for n, cs in LAYERS for c in cs}
LAYER["wmr-firmware"] = 2  # the core alone, on a microcontroller


def packages():
    out = []
    for manifest in ["Cargo.toml"] + EXTRA:
        path = os.path.join(ROOT, manifest)
        if not os.path.exists(path):
            continue
        meta = subprocess.run(
            ["cargo", "metadata", "--no-deps", "--format-version", "1", "--manifest-path", path],
            capture_output=True, text=True, check=True,
        )
        for p in json.loads(meta.stdout)["packages"]:
            if p["name"] not in [q["name"] for q in out]:
                out.append(p)
    return out


def check_crates(pkgs):
    bad = []
    for p in pkgs:
        name = p["name"]
        if name not in LAYER:
            bad.append(f"{name}: not in the layer table of scripts/layers.py (docs/architecture.md)")
            continue
        for d in p["dependencies"]:
            dep = d["name"]
            if dep.startswith("wmr-") and dep in LAYER and LAYER[dep] >= LAYER[name]:
                bad.append(f"{name} (layer {LAYER[name]}) depends on {dep} (layer {LAYER[dep]})")
    return bad


def code_only(text):
    """The text with comments, string and character literals blanked out."""
    out, i, n = [], 0, len(text)
    while i < n:
        c = text[i]
        if text.startswith("//", i):
            j = text.find("\n", i)
            i = n if j < 0 else j
        elif text.startswith("/*", i):
            j = text.find("*/", i + 2)
            i = n if j < 0 else j + 2
        elif c == "r" and re.match(r'r#*"', text[i:]) and not (i and (text[i - 1].isalnum() or text[i - 1] == "_")):
            hashes = re.match(r'r(#*)"', text[i:]).group(1)
            j = text.find('"' + hashes, i + 2 + len(hashes))
            i = n if j < 0 else j + 1 + len(hashes)
            out.append('""')
        elif c == '"':
            j = i + 1
            while j < n and text[j] != '"':
                j += 2 if text[j] == "\\" else 1
            i = j + 1
            out.append('""')
        elif c == "'" and re.match(r"'(\\.|[^'\\\n])'", text[i:]):
            i += len(re.match(r"'(\\.|[^'\\\n])'", text[i:]).group(0))
            out.append("' '")
        else:
            out.append(c)
            i += 1
    return "".join(out)


PATH = re.compile(r"\b(crate|super|self)::((?:[a-z_][a-z0-9_]*::)*[a-z_][a-z0-9_]*|\{[^;]*?\})")


def module_files(src):
    """module path ('a::b') -> file, for every .rs file under src/."""
    files = {}
    for dirpath, _, names in os.walk(src):
        for n in names:
            if not n.endswith(".rs"):
                continue
            f = os.path.join(dirpath, n)
            rel = os.path.relpath(f, src)[:-3].split(os.sep)
            if rel[-1] in ("lib", "main") and len(rel) == 1:
                mod = ""
            elif rel[-1] == "mod":
                mod = "::".join(rel[:-1])
            else:
                mod = "::".join(rel)
            files[mod] = f
    return files


def resolve(files, base, parts):
    """The file of the longest module prefix of `parts` below `base`."""
    for k in range(len(parts), 0, -1):
        m = "::".join(base + parts[:k])
        if m in files:
            return files[m]
    return None


def check_files(src):
    files = module_files(src)
    edges = {f: set() for f in files.values()}
    for mod, f in files.items():
        text = code_only(open(f, encoding="utf-8").read())
        here = mod.split("::") if mod else []
        # a file's own module path (a mod.rs or a foo.rs that has children)
        for m in PATH.finditer(text):
            head, rest = m.group(1), m.group(2)
            if head == "crate":
                base = []
            elif head == "super":
                base = here[:-1]
            else:
                base = here
            groups = [rest]
            if rest.startswith("{"):
                groups = [g.strip() for g in rest[1:-1].split(",")]
            for g in groups:
                parts = [p for p in re.split(r"::|\{", g) if re.fullmatch(r"[a-z_][a-z0-9_]*", p or "")]
                t = resolve(files, base, parts) if parts else None
                if t and t != f:
                    edges[f].add(t)
    # Tarjan's strongly connected components
    index, low, on, stack, out = {}, {}, set(), [], []
    counter = [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in edges[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(os.path.relpath(c, ROOT) for c in comp))

    sys.setrecursionlimit(10000)
    for v in edges:
        if v not in index:
            visit(v)
    n_edges = sum(len(e) for e in edges.values())
    return out, len(files), n_edges


def main():
    pkgs = packages()
    problems = check_crates(pkgs)
    total_files = total_edges = 0
    for p in pkgs:
        src = os.path.join(os.path.dirname(p["manifest_path"]), "src")
        if os.path.isdir(src):
            loops, nf, ne = check_files(src)
            total_files += nf
            total_edges += ne
            for loop in loops:
                problems.append(f"{p['name']}: files that import each other in a loop: {', '.join(loop)}")
    for n, cs in LAYERS:
        print(f"layer {n}: {', '.join(cs)}")
    print(f"{len(pkgs)} crates, {total_files} source files, {total_edges} imports between files")
    if problems:
        for m in problems:
            print("layers: " + m, file=sys.stderr)
        return 1
    print("layers: every crate depends only on lower layers; no import loop between files")
    return 0


if __name__ == "__main__":
    sys.exit(main())
