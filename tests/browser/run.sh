#!/usr/bin/env bash
# Browser tests: the playground page and the run report's replay in real headless Chromium,
# driven by playwright-core (tests/browser/test.mjs, node's test runner).
#
# Needs: chromium (Debian: `apt-get install -y --no-install-recommends chromium`), node and npm,
# and the wasm32-unknown-unknown rustup target. Builds `wmr` and the playground page, installs
# playwright-core from the committed package-lock.json (`npm ci`; its own browser download is
# not used), and runs the tests. Screenshots are left in $OUT/screens (default
# target/browser-tests/screens).
set -euo pipefail
cd "$(dirname "$0")/../.."
root=$(pwd)
target=${CARGO_TARGET_DIR:-$root/target}
OUT=${OUT:-$target/browser-tests}
rm -rf "$OUT" && mkdir -p "$OUT"

# the page must embed the module: fail the build rather than write a page without it
export WMR_PLAYGROUND_STRICT=1
cargo build --release -p wmr-cli
WMR=$target/release/wmr
if "$WMR" playground --help >/dev/null 2>&1; then
  "$WMR" playground --out "$OUT/page"
else
  # until the CLI has the subcommand: the same function through the crate's example
  cargo run --release -q -p wmr-playground --example playground -- "$OUT/page"
fi
PAGE=$OUT/page/index.html
test -s "$PAGE"
echo "playground page: $(wc -c <"$PAGE") bytes"

(cd tests/browser && npm ci --no-audit --no-fund --loglevel=error)
CHROMIUM=${CHROMIUM:-$(command -v chromium || echo /usr/bin/chromium)}
WMR=$WMR PAGE=$PAGE OUT=$OUT CHROMIUM=$CHROMIUM node --test --test-concurrency=1 tests/browser/test.mjs
