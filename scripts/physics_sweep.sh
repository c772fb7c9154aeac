#!/usr/bin/env bash
# Measures the fidelity checks and speed for a grid of physics settings (docs/PHYSICS.md).
# Usage: scripts/physics_sweep.sh [episodes] > sweep.jsonl
set -euo pipefail
cd "$(dirname "$0")/.."
episodes=${1:-50}
cargo build --release -q
bin=target/release/walker-lab
for sub in 4 8 16 32; do
  for pgs in 1 4; do
    for warm in true false; do
      for slop in 0.0 0.0349; do
        for touch in 0.021 0.03; do
          $bin check --json --episodes "$episodes" --physics \
            "{\"substeps\":$sub,\"pgs_iterations\":$pgs,\"warmstart_joints\":$warm,\"limit_slop\":$slop,\"touch_distance\":$touch}"
        done
      done
    done
  done
done
for variant in '{"contact_skin":0.0,"touch_distance":0.005}' '{"terrain_polyline":false}' '{"geometric_mean_friction":false}' '{"motor_factor":1000}' '{"motor_factor":1e7}'; do
  $bin check --json --episodes "$episodes" --physics "$variant"
done
