#!/usr/bin/env bash
# Sets everything up, builds the wasm package for the page and serves the playground.
# Usage: scripts/serve.sh [PORT]   (default 8080)
set -euo pipefail
cd "$(dirname "$0")/.."
port=${1:-${PORT:-8080}}
bash scripts/setup.sh
export PATH="$HOME/.cargo/bin:$PATH"
wasm-pack build --target web --release --out-dir www/pkg --no-pack
echo "Walker Lab: http://127.0.0.1:$port/"
exec python3 -m http.server "$port" --bind 127.0.0.1
