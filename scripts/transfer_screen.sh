#!/usr/bin/env bash
# Issue 13's screen: does a physics or observation setting make the gait transfer to Gymnasium's
# own Box2D env? Trains a tuned preset (PPO, or ALGO=a2c) with each setting on screening seeds,
# two runs at a time (one core each), and scores every run's best policy on a development block
# of seeds in both envs.
#   [ALGO=a2c] bash scripts/transfer_screen.sh OUT STEPS SEED... -- NAME=PHYSICS_JSON ...
# e.g. bash scripts/transfer_screen.sh target/screen 1500000 21 22 -- plain='{}' box2d_flags='{"box2d_contact_flags":true}'
# Seeds: screening uses its own training seeds (not the report's 1-3, nor the fresh ones kept for
# the final runs) and scores on the development block 1000-1049; the test block is left alone.
set -euo pipefail
cd "$(dirname "$0")/.."
out=$1 steps=$2
shift 2
seeds=()
while [[ $1 != -- ]]; do seeds+=("$1"); shift; done
shift
wl=./target/release/walker-lab
algo=${ALGO:-ppo}
# Periodic evaluation every ~100k env steps, as in the report: 25 PPO iterations, 800 A2C ones.
every=$([[ $algo == a2c ]] && echo 800 || echo 25)
cargo build --release --quiet  # a stale binary would miss new settings
dev_first=1000 dev_n=50
jobs=()
for v in "$@"; do for s in "${seeds[@]}"; do jobs+=("${v%%=*} $s ${v#*=}"); done; done
run() {
  local name=$1 seed=$2 physics=$3 dir="$out/$1/seed$2"
  mkdir -p "$dir"
  if [[ ! -f $dir/best-policy.json ]]; then
    "$wl" train --algo "$algo" --preset tuned --steps "$steps" --seed "$seed" --physics "$physics" \
      --eval-every $every --eval-episodes 100 --threads 1 --out "$dir" --json > "$dir/train.jsonl" 2> "$dir/train.log"
  fi
  "$wl" eval --policy "$dir/best-policy.json" --first-seed $dev_first --episodes $dev_n --threads 1 --json \
    | tail -1 > "$dir/port.json"
  bash scripts/gymnasium.sh scripts/gymnasium_eval.py --policy "$dir/best-policy.json" \
    --first-seed $dev_first --episodes $dev_n --json | tail -1 > "$dir/gymnasium.json"
}
for ((i = 0; i < ${#jobs[@]}; i += 2)); do
  run ${jobs[i]} &
  if ((i + 1 < ${#jobs[@]})); then run ${jobs[i + 1]} & fi
  wait
done
printf '| setting | seed | our port: mean ± sd, ≥ 300 | Gymnasium: mean ± sd, ≥ 300, fell |\n|---|---|---|---|\n' > "$out/table.md"
for j in "${jobs[@]}"; do
  set -- $j
  python3 - "$out/$1/seed$2" "$1" "$2" >> "$out/table.md" <<'PY'
import json, sys
d, name, seed = sys.argv[1:]
p = json.load(open(f"{d}/port.json"))["result"]
g = json.load(open(f"{d}/gymnasium.json"))["result"]
print(f"| {name} | {seed} | {p['mean']:.1f} ± {p['std']:.1f}, {100*p['share_300']:.0f}% | "
      f"{g['mean']:.1f} ± {g['std']:.1f}, {100*g['share_300']:.0f}%, {100*g['share_fell']:.0f}% |")
PY
done
cat "$out/table.md"
