#!/usr/bin/env bash
# The time to solve (issue 16 §1): `walker-lab train --until-solved` on several fresh seeds, one
# run after another on every core, then the median and the spread of the wall-clock from start to
# the solving policy, with training and evaluation seconds apart and the policy's score on the
# held-out test block (2,000,000+) in our port and, when its venv is there, in Gymnasium's own
# Box2D env. With target/sb3-venv present, SB3 is timed in the same invocation and its time for
# the same env steps is printed beside ours.
#   bash scripts/solve_bench.sh [--algo a2c] [--preset tuned] [--eval-every 200] [--threads N]
#                               [--out target/solve] [--set JSON --name NAME]
#                               [--physics JSON --name NAME] [--held-out-first-seed 2000000]
#                               [--solved-in both] [--stop-margin POINTS --name NAME] [--eval-stop likely --name NAME] [--no-sb3]
#                               [--stop-streak N --name NAME] [--bin PATH] SEED...
# --set changes the preset (as `wl train --set`; --name labels its runs' directories), for the
# preset search (docs/LEARNING.md, *Less compute per solve*), which scores on the selection seeds
# (--held-out-first-seed 1000000) and leaves the test block alone.
# --physics trains under other physics (as `wl train --physics`, e.g. domain randomisation; the
# evaluations stay on the nominal port) and also needs --name. --no-sb3 skips SB3's timing (about a
# minute per invocation), which a search, ranked on env steps, does not use. --solved-in both
# stops each run at the first policy that solves on the selection seeds in both envs (as
# `wl train --solved-in both`; it needs the Gymnasium venv, made here if missing). --bin runs
# that copy of walker-lab instead of building one, so a long search is not rebuilt from a work
# tree that changes under it. --stop-margin asks each stop for that many points above 300 (as
# `wl train --stop-margin`) and also needs --name. --eval-stop likely lets evaluations and checks
# give up once a solving mean is unlikely (`wl train --eval-stop`) and also needs --name.
# --stop-streak N stops a run only after N evaluations in a row met the stop's rule (as `wl train
# --stop-streak`) and also needs --name.
# A seed whose run finished is not run again (delete its directory to re-run it).
set -euo pipefail
cd "$(dirname "$0")/.."
algo=a2c preset=tuned every=200 threads=$(nproc) out=target/solve seeds=() set="" physics="" name="" held=2000000 nosb3="" bin="" solvedin=port margin="" evalstop="" streak=""
while (($#)); do
  case "$1" in
    --algo) algo=$2; shift 2 ;;
    --preset) preset=$2; shift 2 ;;
    --eval-every) every=$2; shift 2 ;;
    --threads) threads=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    --set) set=$2; shift 2 ;;
    --physics) physics=$2; shift 2 ;;
    --name) name=$2; shift 2 ;;
    --held-out-first-seed) held=$2; shift 2 ;;
    --no-sb3) nosb3=1; shift ;;
    --solved-in) solvedin=$2; shift 2 ;;
    --stop-margin) margin=$2; shift 2 ;;
    --eval-stop) evalstop=$2; shift 2 ;;
    --stop-streak) streak=$2; shift 2 ;;
    --bin) bin=$2; shift 2 ;;
    -*) echo "solve_bench: unknown flag $1" >&2; exit 2 ;;
    *) [[ "$1" =~ ^[0-9]+$ ]] || { echo "solve_bench: a seed must be a whole number, got $1" >&2; exit 2; }
       seeds+=("$1"); shift ;;
  esac
done
((${#seeds[@]})) || { echo "usage: bash scripts/solve_bench.sh [--algo A] [--preset P] [--eval-every N] [--threads N] [--out DIR] [--set JSON --name NAME] [--held-out-first-seed S] [--solved-in both] [--stop-margin POINTS --name NAME] [--eval-stop likely --name NAME] [--stop-streak N --name NAME] [--no-sb3] [--bin PATH] SEED..." >&2; exit 2; }
[[ "$solvedin" == port || "$solvedin" == both ]] || { echo "solve_bench: --solved-in takes port or both, got $solvedin" >&2; exit 2; }
[[ "$held" =~ ^[0-9]+$ ]] || { echo "solve_bench: --held-out-first-seed must be a whole number, got $held" >&2; exit 2; }
[[ -z "$set" || -n "$name" ]] || { echo "solve_bench: --set needs --name (its runs' directories are named by it)" >&2; exit 2; }
[[ -z "$physics" || -n "$name" ]] || { echo "solve_bench: --physics needs --name (its runs' directories are named by it)" >&2; exit 2; }
[[ -z "$margin" || -n "$name" ]] || { echo "solve_bench: --stop-margin needs --name (its runs' directories are named by it)" >&2; exit 2; }
[[ -z "$evalstop" || -n "$name" ]] || { echo "solve_bench: --eval-stop needs --name (its runs' directories are named by it)" >&2; exit 2; }
[[ -z "$streak" || -n "$name" ]] || { echo "solve_bench: --stop-streak needs --name (its runs' directories are named by it)" >&2; exit 2; }
[[ -z "$name" || "$name" =~ ^[A-Za-z0-9._-]+$ ]] || { echo "solve_bench: --name takes letters, digits, '.', '_' and '-', got $name" >&2; exit 2; }
tag="$algo-$preset${name:+-$name}"
if [[ $solvedin == both ]]; then
  tag="$tag-both"
  bash scripts/gymnasium.sh -c '' # makes the venv the runs' checks play in, if it is missing
fi
if [[ -n "$bin" ]]; then
  [[ -x "$bin" ]] || { echo "solve_bench: --bin $bin is not an executable file" >&2; exit 2; }
  wl=$bin
else
  cargo build --release --quiet
  wl=target/release/walker-lab
fi
mkdir -p "$out"
for seed in "${seeds[@]}"; do
  dir="$out/$tag-$seed"
  if [[ -f "$dir/summary.json" ]]; then echo "seed $seed: done before ($dir)" >&2; continue; fi
  rm -rf "$dir"
  echo "seed $seed: training until solved ($algo $preset, evaluation every $every iterations, $threads threads)" >&2
  "$wl" train --algo "$algo" --preset "$preset" --seed "$seed" --eval-every "$every" --eval-episodes 100 \
    --until-solved --solved-in "$solvedin" --test-first-seed "$held" --threads "$threads" ${set:+--set "$set"} ${physics:+--physics "$physics"} ${margin:+--stop-margin "$margin"} ${evalstop:+--eval-stop "$evalstop"} ${streak:+--stop-streak "$streak"} --out "$dir" > "$dir.log" 2>&1 \
    || { echo "seed $seed failed: see $dir.log" >&2; exit 1; }
done
gym=""
if [[ -x target/gymnasium-venv/bin/python ]]; then gym=1; fi
sb3=""
if [[ -z "$nosb3" && -x target/sb3-venv/bin/python ]]; then
  sb3=$(bash scripts/sb3.sh scripts/sb3_speed.py 16384 --json | python3 -c "import json,sys; print(json.dumps({r['algo']: r['steps_per_cpu_second'] for r in map(json.loads, sys.stdin)}))")
fi
dirs=()
for seed in "${seeds[@]}"; do dirs+=("$out/$tag-$seed"); done
for d in "${dirs[@]}"; do
  if [[ -n "$gym" && -f "$d/best-policy.json" && ! -f "$d/gymnasium.json" ]]; then
    bash scripts/gymnasium.sh scripts/gymnasium_eval.py --policy "$d/best-policy.json" --first-seed "$held" --episodes 100 --workers "$threads" --json \
      | tail -1 > "$d/gymnasium.json" || rm -f "$d/gymnasium.json"
  fi
done
changed=$set
if [[ -n "$physics" ]]; then changed="${changed:+$changed, }trained under $physics"; fi
if [[ -n "$margin" ]]; then changed="${changed:+$changed, }stopping $margin points above 300"; fi
if [[ -n "$evalstop" ]]; then changed="${changed:+$changed, }evaluations giving up by the $evalstop rule"; fi
if [[ -n "$streak" ]]; then changed="${changed:+$changed, }stopping after $streak solving evaluations in a row"; fi
python3 - "$algo" "$preset" "$threads" "$sb3" "$held" "$changed" "$solvedin" "$margin" "${dirs[@]}" <<'EOF'
import json, os, statistics, sys
sys.path.insert(0, "scripts")
from solve_runs import read_run  # one rule for what a run reached, shared with the pooled figures
algo, preset, threads, sb3, held, changed, solvedin, margin = sys.argv[1:9]
block = "test block" if held == "2000000" else f"seeds {int(held):,}+"
rows = []
print(f"time to solve, {algo} {preset}{' with ' + changed if changed else ''}, {threads} threads, on {os.uname().nodename} ({os.cpu_count()} cores)"
      + ("; a run stops once a policy solves the selection seeds in both envs (the periodic evaluation s include the checks in Gymnasium's env)" if solvedin == "both" else ""))
print(f"| seed | stopped solved (selection seeds) | env steps | wall-clock to the solving policy, s | of which training s | periodic evaluation s | {block}, our port | {block}, Gymnasium | solved in both |")
print("|---|---|---|---|---|---|---|---|---|")
both = ours_solved = 0
for d in sys.argv[9:]:
    r = read_run(d, margin)
    s, wall, best, ours_ok, g, gym_ok = r["summary"], r["wall"], r["ours"], r["ours_ok"], r["gym"], r["gym_ok"]
    rows.append((s, wall))
    ours = f"{best['mean']:.1f} ({'solved' if ours_ok else 'not solved'})" if best else "–"
    gtxt = f"{g['result']['mean']:.1f} ({'solved' if gym_ok else 'not solved'})" if g else "–"
    both += ours_ok and gym_ok
    ours_solved += ours_ok
    print(f"| {s['seed']} | {'yes' if s.get('stopped_solved') else 'no'} | {s['env_steps']:,} | "
          f"{'–' if wall is None else round(wall, 1)} | {s['train_seconds']:.1f} | {s.get('eval_seconds', 0):.1f} | "
          f"{ours} | {gtxt} | {'yes' if ours_ok and gym_ok else 'no'} |")
print(f"solved on the {block} in our port: {ours_solved} of {len(rows)}; in both envs: {both} of {len(rows)}")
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
