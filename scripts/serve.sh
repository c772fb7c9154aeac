#!/usr/bin/env bash
# Sets everything up, builds the static site (scripts/build-site.sh: the page and its wasm package
# in dist/) and serves dist/ with a static server, as any host would, that also sends the COOP/COEP
# headers which let a run share its envs across workers (scripts/static_server.py; `--plain` leaves
# them out, as GitHub Pages does, and the page's service worker adds them instead).
# Usage: scripts/serve.sh [PORT] [--plain]   (default 8080)
set -euo pipefail
cd "$(dirname "$0")/.."
plain=()
args=()
for a in "$@"; do if [[ $a == --plain ]]; then plain=(--plain); else args+=("$a"); fi; done
port=${args[0]:-${PORT:-8080}}
bash scripts/build-site.sh dist
echo "Walker Lab: http://127.0.0.1:$port/"
exec python3 scripts/static_server.py dist "$port" "${plain[@]}"
