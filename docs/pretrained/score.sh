#!/usr/bin/env bash
# Plays each candidate of docs/pretrained/rule.txt on one block of seeds in our port and in
# Gymnasium's Box2D env, and writes one JSON line per candidate and env to OUT:
#   bash docs/pretrained/score.sh FIRST_SEED OUT [NAME=POLICY ...]
# With no NAME=POLICY, the rule's candidates. Needs target/release/walker-lab and the venv
# (`bash scripts/gymnasium.sh -c ''`). From the repository's root.
set -euo pipefail
first=$1 out=$2
shift 2
R=docs/report/runs
if [ $# -eq 0 ]; then
  set -- \
    shipped-a2c-fresh-101=docs/report/runs-2026-12-18/a2c-tuned-fresh/lambda=0.9/seed101/best-policy.json \
    ppo-fresh-101=$R/ppo-tuned-fresh/lambda=0.95/seed101/best-policy.json \
    ppo-fresh-102=$R/ppo-tuned-fresh/lambda=0.95/seed102/best-policy.json \
    ppo-fresh-104=$R/ppo-tuned-fresh/lambda=0.95/seed104/best-policy.json \
    ppo-fresh-105=$R/ppo-tuned-fresh/lambda=0.95/seed105/best-policy.json \
    ppo-fresh-solvers-102=$R/ppo-tuned-fresh-solvers/lambda=0.95/seed102/best-policy.json \
    ppo-fresh-solvers-103=$R/ppo-tuned-fresh-solvers/lambda=0.95/seed103/best-policy.json \
    a2c-fresh-104=$R/a2c-tuned-fresh/lambda=0.9/seed104/best-policy.json \
    a2c-fresh2-solvers-106=$R/a2c-tuned-fresh2-solvers/lambda=0.9/seed106/best-policy.json
fi
: > "$out"
for c in "$@"; do
  name=${c%%=*} policy=${c#*=}
  port=$(./target/release/walker-lab eval --policy "$policy" --first-seed "$first" --episodes 100 --json | tail -1)
  gym=$(target/gymnasium-venv/bin/python scripts/gymnasium_eval.py --policy "$policy" --first-seed "$first" \
    --episodes 100 --workers 2 --json | tail -1)
  printf '{"name":"%s","policy":"%s","first_seed":%s,"port":%s,"gymnasium":%s}\n' \
    "$name" "$policy" "$first" "$port" "$gym" >> "$out"
  echo "$name: done" >&2
done
