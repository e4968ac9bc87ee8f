#!/usr/bin/env bash
# Build the simulator for the browser and the playground page, on any machine with rustup:
#   scripts/build-wasm.sh [OUT_DIR]        (default: target/playground)
# leaves OUT_DIR/wmr_wasm.wasm (crates/wasm for wasm32-unknown-unknown: the core and the
# simulation loop, plain extern "C" exports, no imports) and OUT_DIR/index.html (the page, the
# module inlined as base64: open it from disk).
#
# The same nested build runs by itself when the wmr-playground crate is built (its build.rs),
# in the same target folder (<target>/wmr-playground-wasm), so the two share one cache.
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)
out=${1:-target/playground}
target=${CARGO_TARGET_DIR:-$root/target}

if command -v rustup >/dev/null && ! rustup target list --installed | grep -qx wasm32-unknown-unknown; then
  rustup target add wasm32-unknown-unknown
fi
# a lean module: no debug info, no symbol names (the exports keep theirs)
CARGO_PROFILE_RELEASE_DEBUG=false CARGO_PROFILE_RELEASE_STRIP=true \
  cargo build --release --locked --target wasm32-unknown-unknown -p wmr-wasm --target-dir "$target/wmr-playground-wasm"
mkdir -p "$out"
cp "$target/wmr-playground-wasm/wasm32-unknown-unknown/release/wmr_wasm.wasm" "$out/wmr_wasm.wasm"
wasm=$(cd "$out" && pwd)/wmr_wasm.wasm
# the page, with exactly this module inlined
WMR_PLAYGROUND_WASM=$wasm WMR_PLAYGROUND_STRICT=1 cargo run --release -q -p wmr-playground --example playground -- "$out"
echo "wmr_wasm.wasm: $(wc -c <"$wasm") bytes; index.html: $(wc -c <"$out/index.html") bytes"
