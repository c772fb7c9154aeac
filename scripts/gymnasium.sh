#!/usr/bin/env bash
# Runs a Python script with Gymnasium's own Box2D BipedalWalker-v3 at hand, in a pinned venv
# that this script makes on first use (target/gymnasium-venv; ~150 MB from PyPI, under a minute)
# and reuses after. Nothing else in Walker Lab needs Python.
#   bash scripts/gymnasium.sh scripts/gymnasium_eval.py --policy www/pretrained/walker.json
# `--ray` first adds Ray (pinned; ~300 MB, under a minute) to the same venv, for
# scripts/ray_sweep.py and its test (scripts/ray.sh is this with --ray).
set -euo pipefail
cd "$(dirname "$0")/.."
venv=target/gymnasium-venv
with_ray=0
if [[ "${1:-}" == "--ray" ]]; then
  with_ray=1
  shift
fi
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
ray_pins=(ray==2.61.0)
ray_stamp="$venv/.ray-pins"
if [[ $with_ray == 1 && "$(cat "$ray_stamp" 2>/dev/null)" != "${ray_pins[*]}" ]]; then
  echo "[gymnasium] adding ${ray_pins[*]} to $venv" >&2
  "$venv/bin/pip" install --quiet --disable-pip-version-check "${ray_pins[@]}"
  echo "${ray_pins[*]}" > "$ray_stamp"
fi
exec "$venv/bin/python" "$@"
