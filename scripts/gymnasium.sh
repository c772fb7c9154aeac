#!/usr/bin/env bash
# Runs a Python script with Gymnasium's own Box2D BipedalWalker-v3 at hand, in a pinned venv
# that this script makes on first use (target/gymnasium-venv; ~150 MB from PyPI, under a minute)
# and reuses after. Nothing else in Walker Lab needs Python.
#   bash scripts/gymnasium.sh scripts/gymnasium_eval.py --policy www/pretrained/walker.json
set -euo pipefail
cd "$(dirname "$0")/.."
venv=target/gymnasium-venv
# pygame only because the box2d package imports it; the versions are the ones measured with.
pins=(gymnasium==1.4.0 Box2D==2.3.10 numpy==2.4.6 pygame==2.6.1)
stamp="$venv/.pins"
if [[ ! -x "$venv/bin/python" || "$(cat "$stamp" 2>/dev/null)" != "${pins[*]}" ]]; then
  echo "[gymnasium] making $venv (${pins[*]})" >&2
  rm -rf "$venv"
  python3 -m venv "$venv"
  "$venv/bin/pip" install --quiet --disable-pip-version-check "${pins[@]}"
  echo "${pins[*]}" > "$stamp"
fi
exec "$venv/bin/python" "$@"
