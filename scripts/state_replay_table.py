"""The one-step replay table: our port's error on Box2D's own states, per physics setting.

Records each policy's episodes on the development seeds in Gymnasium's env, state by state
(`gymnasium_states.py`; skipped when the recording is there), then replays every recording with
`wl replay --states --json` under each setting, and the teleport's floor once, and writes the
table of mean one-step errors (hull velocity x, y, angular; joint speeds; joint angles) with each
policy's hull-ω error beside it.

    bash scripts/gymnasium.sh scripts/state_replay_table.py --out docs/transfer/one-step \
        [--states-dir target/states] [--episodes 10] [--first-seed 1000] \
        [--policy NAME=POLICY_FILE ...] [--physics NAME=JSON ...]

Writes OUT/table.md and OUT/table.json; the recordings (several MB each) stay in --states-dir.
"""
import argparse
import json
import os
import subprocess
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from table_io import quiet_pipe, write_table  # noqa: E402
import gymnasium_eval  # noqa: E402
import gymnasium_states  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
WL = os.path.join(ROOT, "target", "release", "walker-lab")

# Two gaits that fall in Box2D, two that carry over, one PPO gait that falls (docs/PHYSICS.md).
POLICIES = [
    ("a2c-227 (falls)", "docs/solve/both/a2c-tuned-both-227/best-policy.json"),
    ("a2c-fresh-102 (falls)", "docs/report/runs-2026-12-18/a2c-tuned-fresh/lambda=0.9/seed102/best-policy.json"),
    ("ppo-fresh-104 (falls)", "docs/report/runs-2026-12-18/ppo-tuned-fresh/lambda=0.95/seed104/best-policy.json"),
    ("a2c-fresh-101 (carries over)", "docs/report/runs-2026-12-18/a2c-tuned-fresh/lambda=0.9/seed101/best-policy.json"),
    ("a2c-216 (carries over)", "docs/solve/chunked/a2c-tuned-216/best-policy.json"),
]
SLOP = '"limit_slop":0.0349'
PHYSICS = [
    ("default", "{}"),
    ("Box2D's angular slop (limit_slop 0.0349)", "{" + SLOP + "}"),
    ("limit_slop 0.02", '{"limit_slop":0.02}'),
    ("limit_slop 0.05", '{"limit_slop":0.05}'),
    ("slop, one coarse step × 32", "{" + SLOP + ',"substeps":1,"pgs_iterations":32}'),
    ("slop, 2 substeps × 24", "{" + SLOP + ',"substeps":2,"pgs_iterations":24}'),
    ("slop, 8 substeps × 6", "{" + SLOP + ',"substeps":8,"pgs_iterations":6}'),
    ("slop, motor factor 1e3", "{" + SLOP + ',"motor_factor":1000}'),
    ("slop, ground 10 Hz ζ 2", "{" + SLOP + ',"contact_hz":10,"contact_damping":2}'),
    ("slop, ground ζ 1", "{" + SLOP + ',"contact_damping":1}'),
    ("slop, no skin", "{" + SLOP + ',"contact_skin":0}'),
    ("slop, skin 0.005", "{" + SLOP + ',"contact_skin":0.005}'),
    ("slop, 0 relax iterations", "{" + SLOP + ',"stabilization_iterations":0}'),
    ("slop, 4 relax iterations", "{" + SLOP + ',"stabilization_iterations":4}'),
    ("slop, 4 relax, skin 0.005", "{" + SLOP + ',"stabilization_iterations":4,"contact_skin":0.005}'),
]


def replay(path, physics, floor=False):
    cmd = [WL, "replay", "--states", path, "--worst", "0", "--json", "--physics", physics] + (["--floor"] if floor else [])
    out = subprocess.run(cmd, capture_output=True, text=True, check=True).stdout
    for line in out.splitlines():
        j = json.loads(line)
        if j.get("steps") == "all steps":
            return j["error"]
    raise RuntimeError(f"{cmd}: no summary")


def row(name, errors):
    n = len(errors)
    mean = lambda f: sum(f(e) for e in errors) / n  # noqa: E731
    return {
        "setting": name,
        "hull_vx": mean(lambda e: e["hull_velocity_mean"][0]),
        "hull_vy": mean(lambda e: e["hull_velocity_mean"][1]),
        "hull_w": mean(lambda e: e["hull_velocity_mean"][2]),
        "joint_speed": mean(lambda e: e["joint_speed_mean"]),
        "joint_angle": mean(lambda e: e["joint_angle_mean"]),
        "hull_w_per_policy": [e["hull_velocity_mean"][2] for e in errors],
    }


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", required=True)
    ap.add_argument("--states-dir", default=os.path.join(ROOT, "target", "states"))
    ap.add_argument("--episodes", type=int, default=10)
    ap.add_argument("--first-seed", type=int, default=1000)
    ap.add_argument("--policy", action="append", default=[], help="NAME=POLICY_FILE (default: the five of the table)")
    ap.add_argument("--physics", action="append", default=[], help="NAME=JSON (default: the settings of the table)")
    a = ap.parse_args()
    split = lambda items: [tuple(s.split("=", 1)) for s in items]  # noqa: E731
    policies = split(a.policy) or POLICIES
    physics = split(a.physics) or PHYSICS
    if not os.path.exists(WL):
        sys.exit(f"{WL} is missing: run `cargo build --release` first")
    os.makedirs(a.states_dir, exist_ok=True)
    os.makedirs(a.out, exist_ok=True)
    recordings = []
    for name, policy in policies:
        path = os.path.join(a.states_dir, f"{name.split()[0]}-{a.first_seed}-{a.episodes}.json")
        if not os.path.exists(path):
            _, pol = gymnasium_eval.load(os.path.join(ROOT, policy))
            eps = [gymnasium_states.record(pol, s, False) for s in range(a.first_seed, a.first_seed + a.episodes)]
            rec = gymnasium_states.recording(policy, eps, False)
            with open(path, "w", encoding="utf-8") as f:
                json.dump(rec, f)
        with open(path, encoding="utf-8") as f:
            eps = json.load(f)["episodes"]
        fell = sum(e["fell"] for e in eps)
        recordings.append((name, path, fell, sum(len(e["steps"]) for e in eps)))
        print(f"{name}: {path}, {fell} of {len(eps)} fell in Box2D", file=sys.stderr)
    rows = [row(name, [replay(p, ph) for _, p, _, _ in recordings]) for name, ph in physics]
    rows.append(row("floor: our own episodes, default physics (--floor)", [replay(p, "{}", True) for _, p, _, _ in recordings]))
    with open(os.path.join(a.out, "table.json"), "w", encoding="utf-8") as f:
        json.dump({"policies": [{"name": n, "recording": os.path.relpath(p, ROOT), "fell": fell, "steps": steps}
                                for n, p, fell, steps in recordings],
                   "episodes": a.episodes, "first_seed": a.first_seed, "rows": rows}, f, indent=1)
    head = "| port physics | hull vx m/s | hull vy m/s | hull ω rad/s | joint speed rad/s | joint angle rad | hull ω per policy: " + \
        ", ".join(n for n, *_ in recordings) + " |"
    lines = [head, "|" + "---|" * 7]
    for r in rows:
        per = " / ".join(f"{w:.3f}" for w in r["hull_w_per_policy"])
        lines.append(f"| {r['setting']} | {r['hull_vx']:.4f} | {r['hull_vy']:.4f} | {r['hull_w']:.4f} | "
                     f"{r['joint_speed']:.4f} | {r['joint_angle']:.5f} | {per} |")
    write_table(a.out, lines)


if __name__ == "__main__":
    quiet_pipe()
    main()
