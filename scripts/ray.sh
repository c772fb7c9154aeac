#!/usr/bin/env bash
# Runs a Python script with Ray at hand: the Gymnasium scorer's pinned venv with Ray added
# (scripts/gymnasium.sh --ray; made on first use). Ray's own command line is beside it, in
# target/gymnasium-venv/bin/ray.
#   bash scripts/ray.sh scripts/ray_sweep.py PLAN --address HOST:PORT
exec bash "$(dirname "$0")/gymnasium.sh" --ray "$@"
