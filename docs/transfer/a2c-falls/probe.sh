#!/usr/bin/env bash
# Seven A2C policies (five that fall in Box2D, two that do not) under single changes of the port,
# on the development block 1000-1049: mean and share fallen per policy (docs/PHYSICS.md, Transfer).
wl=${WL:-target/release/walker-lab}  # run from the repository root after cargo build --release
declare -A P=( [f102]=docs/report/runs-2026-12-18/a2c-tuned-fresh/lambda=0.9/seed102 [f2s107]=docs/report/runs-2026-12-18/a2c-tuned-fresh2-solvers/lambda=0.9/seed107 [a1]=docs/report/runs-2026-12-18/a2c-tuned/lambda=0.9/seed1 [f2_107]=docs/report/runs-2026-12-18/a2c-tuned-fresh2/lambda=0.9/seed107 [f2_109]=docs/report/runs-2026-12-18/a2c-tuned-fresh2/lambda=0.9/seed109 [f101]=docs/report/runs-2026-12-18/a2c-tuned-fresh/lambda=0.9/seed101 [f103]=docs/report/runs-2026-12-18/a2c-tuned-fresh/lambda=0.9/seed103 )
V=( '{}' '{"box2d_contact_flags":true}' '{"randomize":{"friction":[0.5,0.5]}}' '{"randomize":{"torque":[0.8,0.8]}}' '{"randomize":{"density":[1.25,1.25]}}' '{"contact_skin":0.0,"touch_distance":0.011}' '{"substeps":2,"pgs_iterations":24}' '{"motor_factor":1000}' '{"limit_slop":0.0349}' '{"terrain_polyline":false}' )
for v in "${V[@]}"; do
  line="$v:"
  for n in f102 f2s107 a1 f2_107 f2_109 f101 f103; do
    r=$($wl eval --policy ${P[$n]}/best-policy.json --physics "$v" --first-seed 1000 --episodes 50 --threads 1 --json 2>/dev/null | tail -1 | python3 -c "import json,sys; r=json.load(sys.stdin)['result']; print('%.0f/%.0f%%'%(r['mean'],100*r['share_fell']))")
    line="$line $n=$r"
  done
  echo "$line"
done
