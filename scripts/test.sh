#!/usr/bin/env bash
# Sets everything up and runs every test: formatting, clippy, native tests (including the wgpu
# render test on lavapipe), wasm tests in Node, the Node smoke test of the nodejs package, the
# Gymnasium scorer against the CLI in Box2D's own env (a pinned venv from PyPI, made on first
# use), the scripts that pool the time-to-solve runs and tabulate stored ones (tests/scripts/), the static site
# scripts/build-site.sh writes (tests/node/site.mjs), and the playground end to end in headless
# Chromium, on its WebGL2 and its WebGPU path, then every other
# tests/browser/*.mjs, against that site (dist/) served by a static server that sends the COOP/COEP
# headers (scripts/static_server.py), and one that does not (tests/browser/workers.mjs).
#
# Then scripts/ray_sweep.py on a two-node Ray cluster started on this machine
# (tests/ray/cluster_test.py; Ray is added to the Gymnasium venv on first use).
#
# `--slow` runs only the slow learning checks instead (the `#[ignore]`d tests: e.g. tuned PPO
# lifting its return well above random within 400k env steps; a few minutes on 2 cores).
# `--ray` runs only the Ray cluster test (about two minutes, and a minute more to install Ray).
set -euo pipefail
cd "$(dirname "$0")/.."
# Each step's header gives the minutes since the script started (setup included), so a slow
# CI run shows where its time went.
clock() { printf '%d:%02d' $((SECONDS / 60)) $((SECONDS % 60)); }
step() { printf '\n== %s  [%s]\n' "$*" "$(clock)"; }
ray_test() {
  step "Ray: scripts/ray_sweep.py on a two-node cluster (the bits of a local sweep; a node killed mid-run)"
  bash scripts/ray.sh tests/ray/cluster_test.py "$1"
}
if [[ "${1:-}" == "--ray" ]]; then
  export PATH="$HOME/.cargo/bin:$PATH"
  cargo build --release --bin walker-lab
  ray_test target/release/walker-lab
  echo
  echo "ray test passed"
  exit 0
fi
if [[ "${1:-}" == "--slow" ]]; then
  export PATH="$HOME/.cargo/bin:$PATH"
  printf "\n== cargo test -- --ignored (the slow learning checks)\n"
  # print_golden is ignored too, but it only prints; skip it.
  cargo test -- --ignored --skip print_golden
  echo
  echo "slow tests passed"
  exit 0
fi
bash scripts/setup.sh --browser
export PATH="$HOME/.cargo/bin:$PATH"
# Mesa's Vulkan loader (the render test) complains without one; give it a private directory.
export XDG_RUNTIME_DIR="${XDG_RUNTIME_DIR:-/tmp/xdg-runtime-$(id -u)}"
mkdir -p "$XDG_RUNTIME_DIR" && chmod 700 "$XDG_RUNTIME_DIR"

step "cargo fmt --check"
cargo fmt --all -- --check
step "the README's Speed table is the one docs/figures.json renders (scripts/figures.sh measures it)"
python3 scripts/figures.py check docs/figures.json README.md
step "scripts/solve_runs.py (the README's pooled time-to-solve figures) on run folders made by its test"
python3 tests/scripts/solve_runs_test.py
step "the table scripts over stored runs read each test block's verdict from its file (tests/scripts/tables_test.py)"
python3 tests/scripts/tables_test.py
step "scripts/streak_table.py and solve_runs.py's streak: a --stop-streak run stops where its streak completed (tests/scripts/streak_table_test.py)"
python3 tests/scripts/streak_table_test.py
step "scripts/pair_table.py: two arms on the same seeds, their counts and discordant pairs (tests/scripts/pair_table_test.py)"
python3 tests/scripts/pair_table_test.py
step "cargo clippy --all-targets -- -D warnings"
cargo clippy --all-targets -- -D warnings
step "cargo test"
cargo test
step "wasm tests in Node: wasm-pack test --node --release, for tests/wasm.rs alone"
# This is the command `wasm-pack test --node --release` runs (wasm-pack 0.15: its test step sets
# this runner and WASM_BINDGEN_TEST_ONLY_NODE, then calls cargo test), with --test wasm added.
# wasm-pack itself cannot be told to build one test target: its build step runs
# `cargo build --tests`, which compiles every test target for wasm32 (the native-only ones too,
# each linking the crate with LTO) whatever is passed after it: 14.5 min instead of ~5.
# --release: the wasm tests share their dependencies' build with the nodejs package below
# (a dev build of wgpu and naga for wasm32 took 13 of CI's 50 minutes; this saves about 9).
CARGO_TARGET_WASM32_UNKNOWN_UNKNOWN_RUNNER=wasm-bindgen-test-runner WASM_BINDGEN_TEST_ONLY_NODE=1 \
  cargo test --release --target wasm32-unknown-unknown --test wasm
step "Node: the nodejs package (WalkerEnv from JavaScript)"
wasm-pack build --target nodejs --release --out-dir target/pkg-node --no-pack
node tests/node/smoke.mjs target/pkg-node
step "Node: the page's saved-run record (www/store.js) reads back as written"
# www/ is ES modules without a package.json of its own (the site ships none): the flag quiets
# Node's note that it had to look.
node --disable-warning=MODULE_TYPELESS_PACKAGE_JSON tests/node/store.mjs
step "Node: the page's redraw throttle (www/throttle.js) runs marked work at most once per interval"
node --disable-warning=MODULE_TYPELESS_PACKAGE_JSON tests/node/throttle.mjs
step "Node: a checkpoint from the native CLI resumes in the wasm build to the same bits"
node tests/node/checkpoint.mjs target/pkg-node target/debug/walker-lab
step "Node: a run's envs shared across worker threads over SharedArrayBuffers give the bits of one"
node tests/node/shards.mjs target/pkg-node target/debug/walker-lab
step "Gymnasium: scripts/gymnasium_eval.py against wl act and wl eval, in Box2D's own env"
# The pinned venv is made on first use (scripts/gymnasium.sh); target/debug/walker-lab is the
# binary cargo test built for tests/cli.rs.
bash scripts/gymnasium.sh tests/gymnasium/eval_test.py target/debug/walker-lab
# target/debug/walker-lab again: the binary tests/cli.rs ran.
ray_test target/debug/walker-lab
step "the static site: scripts/build-site.sh writes dist/, tests/node/site.mjs checks it"
bash scripts/build-site.sh dist
node tests/node/site.mjs dist
step "browser: the playground in headless Chromium (dist/ served as a host would, cross-origin isolating)"
port=${TEST_PORT:-8799}
url="http://127.0.0.1:$port/"
# And beside it a plain server (no headers, as GitHub Pages), where the page's service worker
# isolates it (tests/browser/workers.mjs).
plain_url="http://127.0.0.1:$((port + 1))/"
servers=()
trap 'kill "${servers[@]}" 2>/dev/null || true' EXIT
# The servers must be ours: another one on the port (a developer's, serving another tree) would
# answer the wait loop and the tests would run against the wrong page.
serve() { # PORT LOG [--plain]
  python3 scripts/static_server.py dist "$1" "${@:3}" > "$2" 2>&1 &
  servers+=($!)
  local pid=$!
  for _ in $(seq 1 600); do
    kill -0 "$pid" 2>/dev/null || { cat "$2"; echo "the static server on port $1 stopped (is the port taken? TEST_PORT=... picks another)"; exit 1; }
    python3 -c "import sys, urllib.request; urllib.request.urlopen(sys.argv[1])" "http://127.0.0.1:$1/" 2>/dev/null && break
    sleep 1
  done
  sleep 0.5
  kill -0 "$pid" 2>/dev/null || { cat "$2"; echo "the static server on port $1 stopped (is the port taken?)"; exit 1; }
}
serve "$port" target/serve.log
serve "$((port + 1))" target/serve-plain.log --plain
# Both GPU paths of the wgpu renderer: WebGL2 (the fallback) and WebGPU.
node tests/browser/playground.mjs "$url" webgl2
node tests/browser/playground.mjs "$url" webgpu
# Every other browser test, in sorted order, with the page's URL: a new file here runs without
# an edit to this script.
for file in tests/browser/*.mjs; do
  [[ "$file" == tests/browser/playground.mjs ]] && continue
  step "browser: $file"
  node "$file" "$url" "$plain_url"
done
step "browser: a 2-minute soak (six runs; memory must stay flat; the 30-minute one is scripts/soak_browser.mjs)"
node scripts/soak_browser.mjs "$url" --minutes 2

echo
echo "all tests passed in $(clock)"
