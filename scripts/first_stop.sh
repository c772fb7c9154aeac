#!/usr/bin/env bash
# The stop a run made with today's rule, read from inside a run that stopped later (with `wl
# train --stop-streak N`): up to its first solving check in Gymnasium's env a run trains the
# same bits whatever the streak, so today's rule would have stopped there, with that check's
# policy (gymnasium-check-ITER.json in the run's folder). This scores that policy on the test
# block (2,000,000..2,000,099 unless given), in our port and in Gymnasium's env, into
# first-stop-port.json and first-stop-gymnasium.json beside it; a folder scored before is skipped.
#   bash scripts/first_stop.sh [--first-seed 2000000] [--bin PATH] RUN_DIR...
# Then `python3 scripts/streak_table.py RUN_DIR...` sets the two stops side by side.
set -euo pipefail
cd "$(dirname "$0")/.."
first=2000000 bin=target/release/walker-lab dirs=()
while (($#)); do
  case "$1" in
    --first-seed) first=$2; shift 2 ;;
    --bin) bin=$2; shift 2 ;;
    -*) echo "first_stop: unknown flag $1" >&2; exit 2 ;;
    *) dirs+=("$1"); shift ;;
  esac
done
((${#dirs[@]})) || { echo "usage: bash scripts/first_stop.sh [--first-seed S] [--bin PATH] RUN_DIR..." >&2; exit 2; }
[[ "$first" =~ ^[0-9]+$ ]] || { echo "first_stop: --first-seed must be a whole number, got $first" >&2; exit 2; }
[[ -x "$bin" ]] || { echo "first_stop: $bin is not an executable file (cargo build --release, or --bin)" >&2; exit 2; }
bash scripts/gymnasium.sh -c '' # the venv Gymnasium's env plays in, made if missing
for d in "${dirs[@]}"; do
  [[ -f "$d/summary.json" ]] || { echo "first_stop: $d has no summary.json (not a finished run)" >&2; exit 2; }
  policy=$(python3 -c 'import sys; sys.path.insert(0, "scripts"); from solve_runs import first_stop_policy; print(first_stop_policy(sys.argv[1]))' "$d")
  if [[ -z "$policy" ]]; then echo "$d: no check solved; today's rule would not have stopped either" >&2; continue; fi
  [[ -f "$policy" ]] || { echo "first_stop: $policy, the first solving check's policy, is missing" >&2; exit 2; }
  if [[ -s "$d/first-stop-port.json" && -s "$d/first-stop-gymnasium.json" ]]; then continue; fi
  "$bin" eval --policy "$policy" --first-seed "$first" --episodes 100 --json | tail -1 > "$d/first-stop-port.json.tmp"
  bash scripts/gymnasium.sh scripts/gymnasium_eval.py --policy "$policy" --first-seed "$first" --episodes 100 \
    --workers "$(nproc)" --json | tail -1 > "$d/first-stop-gymnasium.json.tmp"
  mv "$d/first-stop-port.json.tmp" "$d/first-stop-port.json"
  mv "$d/first-stop-gymnasium.json.tmp" "$d/first-stop-gymnasium.json"
  echo "$d: $policy scored" >&2
done
