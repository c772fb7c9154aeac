#!/usr/bin/env bash
# Measures every speed and size figure of the README on this host, in one run, and writes them
# with the host's CPU model to docs/figures.json; then regenerates the README's *Speed* tables
# from that file (scripts/figures.py). Run it on a quiet machine: a training run beside it
# slows every figure down. About 14 minutes on 2 cores.
#   bash scripts/figures.sh            # everything
#   bash scripts/figures.sh --no-browser
# Gymnasium's own env is timed when its venv is there (bash scripts/gymnasium.sh makes it), and
# Stable-Baselines3's PPO and A2C when theirs is (bash scripts/sb3.sh -c '' makes it: torch,
# about 4 GB).
set -euo pipefail
cd "$(dirname "$0")/.."
browser=1
[[ ${1:-} == --no-browser ]] && browser=0
# --browser: Chromium and playwright-core, which the page's figures need.
if [[ $browser == 1 ]]; then bash scripts/setup.sh --browser > /dev/null; else bash scripts/setup.sh > /dev/null; fi
export PATH="$HOME/.cargo/bin:$PATH"
out=target/figures
mkdir -p "$out"
raw="$out/raw.jsonl"
: > "$raw"
note() { echo "[figures] $*" >&2; }
wl=./target/release/walker-lab
note "building (release, wasm for Node and for the page)"
cargo build --release --quiet
wasm-pack build --target nodejs --release --out-dir target/pkg-node --no-pack > "$out/wasm-node.log" 2>&1
wasm-pack build --target web --release --out-dir www/pkg --no-pack > "$out/wasm-web.log" 2>&1

note "env, native (3 runs)"
for _ in 1 2 3; do "$wl" bench --only env --json >> "$raw"; done
note "MLP and its kernel, native"
"$wl" bench --only mlp --json >> "$raw"
note "env in wasm under Node"
node scripts/bench_wasm.mjs target/pkg-node 200000 --json >> "$raw"
# Native and wasm loops alternate, three rounds, so that a slow minute of a shared host slows
# both; figures.py sets the median against the median and the best against the best. 100,000
# env steps per loop: this VM's speed drifts by ±15% within a minute, and 40,000 were 1–4 s.
for round in 1 2 3; do
  note "training loops, round $round of 3: native, then wasm under Node"
  "$wl" bench --only train --train-steps 100000 --json >> "$raw"
  node scripts/bench_wasm.mjs target/pkg-node 0 --train --train-steps=100000 --json >> "$raw"
done
wasm=www/pkg/walker_lab_bg.wasm
printf '{"bench":"wasm_size","bytes":%d,"gzip_bytes":%d}\n' "$(stat -c %s "$wasm")" "$(gzip -9 -c "$wasm" | wc -c)" >> "$raw"
if [[ -x target/gymnasium-venv/bin/python ]]; then
  note "Gymnasium's own env (Box2D), random actions"
  bash scripts/gymnasium.sh scripts/gymnasium_speed.py 50000 --json >> "$raw"
else
  note "no Gymnasium venv: its speed is not measured (bash scripts/gymnasium.sh -c '' makes it)"
fi
if [[ -x target/sb3-venv/bin/python ]]; then
  note "Stable-Baselines3's PPO and A2C (torch, one thread) on Gymnasium's env"
  bash scripts/sb3.sh scripts/sb3_speed.py 16384 --json >> "$raw"
else
  note "no SB3 venv: SB3 is not timed (bash scripts/sb3.sh -c '' makes it, about 4 GB)"
fi
if ((browser)); then
  port=${FIGURES_PORT:-8797}
  python3 scripts/static_server.py . "$port" > "$out/serve.log" 2>&1 &
  server=$!
  trap 'kill "$server" 2>/dev/null || true' EXIT
  for _ in $(seq 1 50); do
    python3 -c "import sys, urllib.request; urllib.request.urlopen(sys.argv[1])" "http://127.0.0.1:$port/" 2>/dev/null && break
    sleep 0.2
  done
  url="http://127.0.0.1:$port/"
  note "Chromium: training in one worker, frame rate, first frame"
  WORKERS=1 node scripts/bench_browser.mjs "$url" 20 --json >> "$raw"
  node scripts/bench_browser.mjs "$url" --fps --json >> "$raw"
  node scripts/bench_browser.mjs "$url" --first-frame --json >> "$raw"
fi
python3 scripts/figures.py collect "$raw" docs/figures.json
python3 scripts/figures.py render docs/figures.json README.md
note "wrote docs/figures.json and the README's Speed section"
