#!/usr/bin/env bash
# Sets everything up, builds the static site (scripts/build-site.sh: the page and its wasm package
# in dist/) and serves dist/ with a plain static server, as any host would.
# Usage: scripts/serve.sh [PORT]   (default 8080)
set -euo pipefail
cd "$(dirname "$0")/.."
port=${1:-${PORT:-8080}}
bash scripts/build-site.sh dist
echo "Walker Lab: http://127.0.0.1:$port/"
exec python3 -m http.server "$port" --bind 127.0.0.1 --directory dist
