#!/usr/bin/env bash
# The polish screen (docs/solve/polish/rule.txt): for every stopped run in RUNS (solve_bench.sh's
# run folders with the checkpoint.json they stopped with; docs/solve/steps3m/control holds them
# without it: re-run a seed by its command to get it back), trains 409,600 more env steps from the
# stop as the run would have gone on (`continue`) and with the learning rates ramped to 0
# (`anneal`), keeps both policies in docs/solve/polish/policies/, and plays the stop's policy and
# both on the development seeds 1000-1099 in our port and in Gymnasium's env, one JSON line per
# policy into OUT (default docs/solve/polish/scores.jsonl); a line already there is not played
# again. From the repository's root, with the Gymnasium venv (`bash scripts/gymnasium.sh -c ''`):
#   cargo build --release --example polish && bash docs/solve/polish/score.sh RUNS [OUT]
set -euo pipefail
runs=${1:?usage: bash docs/solve/polish/score.sh RUNS [OUT]}
out=${2:-docs/solve/polish/scores.jsonl}
steps=409600
mkdir -p docs/solve/polish/policies
touch "$out"
for d in "$runs"/*/; do
  d=${d%/}
  read -r seed stopped < <(python3 -c 'import json, sys; s = json.load(open(sys.argv[1])); print(s["seed"], bool(s.get("stopped_solved")))' "$d/summary.json")
  [[ "$stopped" == True ]] || continue
  for arm in stop continue anneal; do
    grep -q "\"seed\":$seed,\"arm\":\"$arm\"" "$out" && continue
    policy=$d/best-policy.json
    if [[ "$arm" != stop ]]; then
      policy=docs/solve/polish/policies/$seed-$arm.json
      [[ -s "$policy" ]] || ./target/release/examples/polish "$d/checkpoint.json" "$steps" "$arm" "$policy" >&2
    fi
    port=$(./target/release/walker-lab eval --policy "$policy" --first-seed 1000 --episodes 100 --json | tail -1)
    gym=$(target/gymnasium-venv/bin/python scripts/gymnasium_eval.py --policy "$policy" --first-seed 1000 \
      --episodes 100 --workers 2 --json | tail -1)
    printf '{"seed":%s,"arm":"%s","policy":"%s","port":%s,"gymnasium":%s}\n' "$seed" "$arm" "$policy" "$port" "$gym" >> "$out"
    echo "$seed $arm: done" >&2
  done
done
