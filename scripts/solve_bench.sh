#!/usr/bin/env bash
# The time to solve (issue 16 §1): `walker-lab train --until-solved` on several fresh seeds, one
# run after another on every core, then the median and the spread of the wall-clock from start to
# the solving policy, with training and evaluation seconds apart and the policy's score on the
# held-out test block (2,000,000+) in our port and, when its venv is there, in Gymnasium's own
# Box2D env. With target/sb3-venv present, SB3 is timed in the same invocation and its time for
# the same env steps is printed beside ours.
#   bash scripts/solve_bench.sh [--algo a2c] [--preset tuned] [--eval-every 200] [--threads N]
#                               [--out target/solve] SEED...
# A seed whose run finished is not run again (delete its directory to re-run it).
set -euo pipefail
cd "$(dirname "$0")/.."
algo=a2c preset=tuned every=200 threads=$(nproc) out=target/solve seeds=()
while (($#)); do
  case "$1" in
    --algo) algo=$2; shift 2 ;;
    --preset) preset=$2; shift 2 ;;
    --eval-every) every=$2; shift 2 ;;
    --threads) threads=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    -*) echo "solve_bench: unknown flag $1" >&2; exit 2 ;;
    *) [[ "$1" =~ ^[0-9]+$ ]] || { echo "solve_bench: a seed must be a whole number, got $1" >&2; exit 2; }
       seeds+=("$1"); shift ;;
  esac
done
((${#seeds[@]})) || { echo "usage: bash scripts/solve_bench.sh [--algo A] [--preset P] [--eval-every N] [--threads N] [--out DIR] SEED..." >&2; exit 2; }
cargo build --release --quiet
mkdir -p "$out"
wl=target/release/walker-lab
for seed in "${seeds[@]}"; do
  dir="$out/$algo-$preset-$seed"
  if [[ -f "$dir/summary.json" ]]; then echo "seed $seed: done before ($dir)" >&2; continue; fi
  rm -rf "$dir"
  echo "seed $seed: training until solved ($algo $preset, evaluation every $every iterations, $threads threads)" >&2
  "$wl" train --algo "$algo" --preset "$preset" --seed "$seed" --eval-every "$every" --eval-episodes 100 \
    --until-solved --test-first-seed 2000000 --threads "$threads" --out "$dir" > "$dir.log" 2>&1 \
    || { echo "seed $seed failed: see $dir.log" >&2; exit 1; }
done
gym=""
if [[ -x target/gymnasium-venv/bin/python ]]; then gym=1; fi
sb3=""
if [[ -x target/sb3-venv/bin/python ]]; then
  sb3=$(bash scripts/sb3.sh scripts/sb3_speed.py 16384 --json | python3 -c "import json,sys; print(json.dumps({r['algo']: r['steps_per_cpu_second'] for r in map(json.loads, sys.stdin)}))")
fi
dirs=()
for seed in "${seeds[@]}"; do dirs+=("$out/$algo-$preset-$seed"); done
for d in "${dirs[@]}"; do
  if [[ -n "$gym" && -f "$d/best-policy.json" && ! -f "$d/gymnasium.json" ]]; then
    bash scripts/gymnasium.sh scripts/gymnasium_eval.py --policy "$d/best-policy.json" --first-seed 2000000 --episodes 100 --json \
      | tail -1 > "$d/gymnasium.json" || rm -f "$d/gymnasium.json"
  fi
done
python3 - "$algo" "$preset" "$threads" "$sb3" "${dirs[@]}" <<'EOF'
import json, os, statistics, sys
algo, preset, threads, sb3 = sys.argv[1:5]
rows = []
print(f"time to solve, {algo} {preset}, {threads} threads, on {os.uname().nodename} ({os.cpu_count()} cores)")
print("| seed | stopped solved (selection seeds) | env steps | wall-clock to the solving policy, s | of which training s | periodic evaluation s | test block, our port | test block, Gymnasium | solved in both |")
print("|---|---|---|---|---|---|---|---|---|")
both = ours_solved = 0
for d in sys.argv[5:]:
    s = json.load(open(os.path.join(d, "summary.json")))
    best = (s.get("best") or {}).get("eval") or {}
    g = None
    gp = os.path.join(d, "gymnasium.json")
    if os.path.exists(gp) and os.path.getsize(gp) > 0:
        g = json.load(open(gp))
    wall = s.get("first_eval_300_wall_seconds")
    rows.append((s, wall))
    ours_ok = best.get("episodes", 0) >= 100 and best.get("mean", float("-inf")) >= 300  # the one rule, as `wl eval`
    ours = f"{best['mean']:.1f} ({'solved' if ours_ok else 'not solved'})" if best else "–"
    gym_ok = bool(g and g.get("solved"))
    gtxt = f"{g['result']['mean']:.1f} ({'solved' if gym_ok else 'not solved'})" if g else "–"
    both += ours_ok and gym_ok
    ours_solved += ours_ok
    print(f"| {s['seed']} | {'yes' if s.get('stopped_solved') else 'no'} | {s['env_steps']:,} | "
          f"{'–' if wall is None else round(wall, 1)} | {s['train_seconds']:.1f} | {s.get('eval_seconds', 0):.1f} | "
          f"{ours} | {gtxt} | {'yes' if ours_ok and gym_ok else 'no'} |")
print(f"solved on the test block in our port: {ours_solved} of {len(rows)}; in both envs: {both} of {len(rows)}")
walls = [w for _, w in rows if w is not None]
if walls:
    print(f"stopped solved {len(walls)} of {len(rows)}; wall-clock to the solving policy: median {statistics.median(walls):.1f} s, "
          f"min {min(walls):.1f}, max {max(walls):.1f}")
    steps = statistics.median([s["env_steps"] for s, w in rows if w is not None])
    if sb3:
        rate = json.loads(sb3).get(algo)
        if rate:
            print(f"SB3 (measured now, 1 thread, its defaults) at {rate:.0f} env steps per CPU-second would take "
                  f"{steps / rate / 60:.1f} min for the median run's {steps:,.0f} env steps")
else:
    print(f"solved 0 of {len(rows)}")
EOF
