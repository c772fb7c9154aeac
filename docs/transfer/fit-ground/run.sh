#!/usr/bin/env bash
# The fit of docs/PHYSICS.md, *A softer ground predicts Box2D's failures*: 31 committed policies scored
# in Gymnasium (cached under OUT/gym) and on our port under each physics setting (OUT/port), on the
# development block 1000-1049. Run from the repository root after cargo build --release.
set -euo pipefail
out=${1:-target/fit-ground}
python3 scripts/transfer_fit.py --out "$out" --first-seed 1000 --episodes 50 \
  --policies \
    a2c-f-101=docs/report/runs-2026-12-18/a2c-tuned-fresh/lambda=0.9/seed101/best-policy.json \
    a2c-f-102=docs/report/runs-2026-12-18/a2c-tuned-fresh/lambda=0.9/seed102/best-policy.json \
    a2c-f-103=docs/report/runs-2026-12-18/a2c-tuned-fresh/lambda=0.9/seed103/best-policy.json \
    a2c-f-104=docs/report/runs-2026-12-18/a2c-tuned-fresh/lambda=0.9/seed104/best-policy.json \
    a2c-f-105=docs/report/runs-2026-12-18/a2c-tuned-fresh/lambda=0.9/seed105/best-policy.json \
    a2c-f2s-106=docs/report/runs-2026-12-18/a2c-tuned-fresh2-solvers/lambda=0.9/seed106/best-policy.json \
    a2c-f2s-107=docs/report/runs-2026-12-18/a2c-tuned-fresh2-solvers/lambda=0.9/seed107/best-policy.json \
    a2c-f2s-108=docs/report/runs-2026-12-18/a2c-tuned-fresh2-solvers/lambda=0.9/seed108/best-policy.json \
    a2c-f2s-109=docs/report/runs-2026-12-18/a2c-tuned-fresh2-solvers/lambda=0.9/seed109/best-policy.json \
    a2c-f2s-110=docs/report/runs-2026-12-18/a2c-tuned-fresh2-solvers/lambda=0.9/seed110/best-policy.json \
    a2c-f2-106=docs/report/runs-2026-12-18/a2c-tuned-fresh2/lambda=0.9/seed106/best-policy.json \
    a2c-f2-107=docs/report/runs-2026-12-18/a2c-tuned-fresh2/lambda=0.9/seed107/best-policy.json \
    a2c-f2-108=docs/report/runs-2026-12-18/a2c-tuned-fresh2/lambda=0.9/seed108/best-policy.json \
    a2c-f2-109=docs/report/runs-2026-12-18/a2c-tuned-fresh2/lambda=0.9/seed109/best-policy.json \
    a2c-f2-110=docs/report/runs-2026-12-18/a2c-tuned-fresh2/lambda=0.9/seed110/best-policy.json \
    a2c-1=docs/report/runs-2026-12-18/a2c-tuned/lambda=0.9/seed1/best-policy.json \
    a2c-2=docs/report/runs-2026-12-18/a2c-tuned/lambda=0.9/seed2/best-policy.json \
    a2c-3=docs/report/runs-2026-12-18/a2c-tuned/lambda=0.9/seed3/best-policy.json \
    ppo-fs-101=docs/report/runs-2026-12-18/ppo-tuned-fresh-solvers/lambda=0.95/seed101/best-policy.json \
    ppo-fs-102=docs/report/runs-2026-12-18/ppo-tuned-fresh-solvers/lambda=0.95/seed102/best-policy.json \
    ppo-fs-103=docs/report/runs-2026-12-18/ppo-tuned-fresh-solvers/lambda=0.95/seed103/best-policy.json \
    ppo-fs-104=docs/report/runs-2026-12-18/ppo-tuned-fresh-solvers/lambda=0.95/seed104/best-policy.json \
    ppo-fs-105=docs/report/runs-2026-12-18/ppo-tuned-fresh-solvers/lambda=0.95/seed105/best-policy.json \
    ppo-f-101=docs/report/runs-2026-12-18/ppo-tuned-fresh/lambda=0.95/seed101/best-policy.json \
    ppo-f-102=docs/report/runs-2026-12-18/ppo-tuned-fresh/lambda=0.95/seed102/best-policy.json \
    ppo-f-103=docs/report/runs-2026-12-18/ppo-tuned-fresh/lambda=0.95/seed103/best-policy.json \
    ppo-f-104=docs/report/runs-2026-12-18/ppo-tuned-fresh/lambda=0.95/seed104/best-policy.json \
    ppo-f-105=docs/report/runs-2026-12-18/ppo-tuned-fresh/lambda=0.95/seed105/best-policy.json \
    ppo-1=docs/report/runs-2026-12-18/ppo-tuned/lambda=0.95/seed1/best-policy.json \
    ppo-2=docs/report/runs-2026-12-18/ppo-tuned/lambda=0.95/seed2/best-policy.json \
    ppo-3=docs/report/runs-2026-12-18/ppo-tuned/lambda=0.95/seed3/best-policy.json \
  --variants \
    'default={}' \
    'hz30={"contact_hz":30}' \
    'hz15={"contact_hz":15}' \
    'hz10={"contact_hz":10}' \
    'hz7={"contact_hz":7}' \
    'hz5={"contact_hz":5}' \
    'hz120={"contact_hz":120}' \
    'hz240={"contact_hz":240}' \
    'damp1={"contact_damping":1}' \
    'hz60d05={"contact_damping":0.5}' \
    'damp30={"contact_damping":30}' \
    'hz30d1={"contact_hz":30,"contact_damping":1}' \
    'hz15d1={"contact_hz":15,"contact_damping":1}' \
    'hz10d2={"contact_hz":10,"contact_damping":2}' \
    'stab0={"stabilization_iterations":0}' \
    'stab4={"stabilization_iterations":4}' \
    'norecycle={"contact_recycling":false}' \
    'single={"substeps":1,"pgs_iterations":32}'
