#!/usr/bin/env bash
# Plays every stop's policy of PPO tuned on 361-410 (docs/solve/confirm/rule.txt) on the selection
# seeds 1,000,100-1,000,199 in our port and in Gymnasium's env, one JSON line per run into OUT
# (default docs/solve/confirm/scores.jsonl); a run already in OUT is skipped. From the repository's
# root, with target/release/walker-lab and the Gymnasium venv (`bash scripts/gymnasium.sh -c ''`).
#   bash docs/solve/confirm/score.sh [OUT]
set -euo pipefail
out=${1:-docs/solve/confirm/scores.jsonl}
touch "$out"
for d in docs/solve/ppo64/ppo64/*/ docs/solve/ppo64/more/*/ docs/solve/streak/runs/*/; do
  d=${d%/}
  # The policy the rule without a streak stopped with (solve_runs.first_stop_policy); none if no
  # check solved.
  file=$(python3 -c 'import sys; sys.path.insert(0, "scripts"); from solve_runs import first_stop_policy; print(first_stop_policy(sys.argv[1]))' "$d")
  [[ -n "$file" ]] || continue
  grep -q "\"run\":\"$d\"" "$out" && continue
  port=$(./target/release/walker-lab eval --policy "$file" --first-seed 1000100 --episodes 100 --json | tail -1)
  gym=$(target/gymnasium-venv/bin/python scripts/gymnasium_eval.py --policy "$file" --first-seed 1000100 \
    --episodes 100 --workers 2 --json | tail -1)
  printf '{"run":"%s","policy":"%s","port":%s,"gymnasium":%s}\n' "$d" "$file" "$port" "$gym" >> "$out"
  echo "$d: done" >&2
done
