#!/usr/bin/env bash
# Runs a Python script with Stable-Baselines3 (torch, CPU) and Gymnasium's Box2D env at hand, in
# a pinned venv that this script makes on first use (target/sb3-venv). PyPI's torch brings its
# CUDA libraries: about 4 GB and a few minutes, so only scripts/figures.sh --sb3 asks for it.
# Nothing else in Walker Lab needs it.
#   bash scripts/sb3.sh scripts/sb3_speed.py
set -euo pipefail
cd "$(dirname "$0")/.."
venv=target/sb3-venv
# The versions measured with.
pins=(stable-baselines3==2.9.2 torch==2.15.0 gymnasium==1.4.0 Box2D==2.3.10 numpy==2.4.6 pygame==2.6.1)
stamp="$venv/.pins"
if [[ ! -x "$venv/bin/python" || "$(cat "$stamp" 2>/dev/null)" != "${pins[*]}" ]]; then
  echo "[sb3] making $venv (${pins[*]}; about 4 GB)" >&2
  rm -rf "$venv"
  python3 -m venv "$venv"
  "$venv/bin/pip" install --quiet --disable-pip-version-check "${pins[@]}"
  echo "${pins[*]}" > "$stamp"
fi
exec "$venv/bin/python" "$@"
