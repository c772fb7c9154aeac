#!/usr/bin/env python3
"""The motors under load: Box2D's and ours, from the same state, under the same held actions.

Issue 13 asks whether Box2D's motor -- a velocity constraint whose impulse is clamped by
maxMotorTorque, solved with the contacts in one coarse step -- behaves like ours (rapier's motor
with a large damping factor, `motor_factor`, capped per substep) when the legs carry the hull.
The motor check (`wl check`) swings the legs in the air; this loads them.

From Gymnasium's `reset(seed=0)` (the normal fixture's terrain and start) the fixture's first
action, then one action held for STEPS steps: the knees pushing the hull up, letting it down,
the hips splitting, at several fractions of the torque cap (|a| scales the cap, the sign picks
the speed, as in both envs). Each trace is recorded in Gymnasium's own env and replayed open-loop
on our port with `wl replay --trace` under each physics setting.

    bash scripts/gymnasium.sh scripts/motor_load.py --out docs/transfer/motor-load \
        [--steps 50] [--physics name='{"substeps":1,"pgs_iterations":32}' ...]

Writes OUT/traces/PROGRAM.json (Gymnasium's traces), OUT/load.json (per program and setting,
per step, our deviation from Box2D) and OUT/load.md (the table).
"""

import argparse
import json
import os
import subprocess
import sys

import gymnasium as gym
import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
WL = os.path.join(ROOT, "target", "release", "walker-lab")
FIXTURES = os.path.join(ROOT, "tests", "fixtures", "bipedal_fixtures.json")

# name -> held action (hip 1, knee 1, hip 2, knee 2)
PROGRAMS = {
    "push up 0.2": [0.0, 0.2, 0.0, 0.2],
    "push up 0.5": [0.0, 0.5, 0.0, 0.5],
    "push up 1.0": [0.0, 1.0, 0.0, 1.0],
    "let down 0.2": [0.0, -0.2, 0.0, -0.2],
    "let down 1.0": [0.0, -1.0, 0.0, -1.0],
    "split 0.3": [0.3, 0.3, -0.3, 0.3],
    "split 1.0": [1.0, 1.0, -1.0, 1.0],
}
DEFAULT_PHYSICS = {
    "default (4 × 12)": "{}",
    "one coarse step (1 × 32)": '{"substeps":1,"pgs_iterations":32}',
    "one coarse step (1 × 180, Box2D's count)": '{"substeps":1,"pgs_iterations":180}',
    "soft motor (motor_factor 1e3)": '{"motor_factor":1000}',
}
# Deviations that count as agreeing in `wl replay` (observation units), kept in load.json.
TOL_JOINT, TOL_HULL = 0.1, 0.02


def record(program, steps):
    """Gymnasium's trace: the fixture's first action from reset(seed=0), then `program` held."""
    fixture = json.load(open(FIXTURES))[0]
    assert fixture["seed"] == 0 and not fixture["hardcore"]
    first = fixture["heuristic_trace_first_200"][0]["action"]
    env = gym.make("BipedalWalker-v3")
    env.reset(seed=0)
    trace, contacts = [], []
    for t in range(steps + 1):
        action = first if t == 0 else program
        obs, _, terminated, truncated, _ = env.step(np.array(action, dtype=np.float32))
        trace.append({"action": [float(a) for a in action], "obs": [float(o) for o in obs]})
        contacts.append([bool(obs[8] > 0.5), bool(obs[13] > 0.5)])
        if terminated or truncated:
            break
    env.close()
    return trace, contacts


def replay(path, physics):
    out = subprocess.run([WL, "replay", "--trace", path, "--physics", physics, "--json", "--all"],
                         check=True, capture_output=True, text=True, cwd=ROOT).stdout
    rows = [json.loads(line) for line in out.splitlines() if line.strip()]
    steps = [r["step"] for r in rows if "step" in r]
    summary = next(r for r in rows if r.get("summary") == "replay")
    return steps, summary["steps_within_tolerance"]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", required=True)
    ap.add_argument("--steps", type=int, default=50)
    ap.add_argument("--physics", nargs="*", default=None, metavar="NAME=JSON")
    a = ap.parse_args()
    physics = DEFAULT_PHYSICS if a.physics is None else dict(p.split("=", 1) for p in a.physics)
    if not os.path.exists(WL):
        sys.exit(f"{WL} is missing: run cargo build --release first")
    os.makedirs(os.path.join(a.out, "traces"), exist_ok=True)
    results = {}
    for name, program in PROGRAMS.items():
        trace, contacts = record(program, a.steps)
        path = os.path.join(a.out, "traces", name.replace(" ", "-") + ".json")
        with open(path, "w") as f:
            json.dump(trace, f)
        stance = sum(any(c) for c in contacts) / len(contacts)
        row = {"action": program, "box2d_steps": len(trace), "box2d_share_with_a_foot_down": stance,
               "box2d_final_joint_angles": [trace[-1]["obs"][i] for i in (4, 6, 9, 11)], "settings": {}}
        for pname, pjson in physics.items():
            steps, within = replay(path, pjson)
            worst = lambda key, n: max((s[key] for s in steps[:n]), default=float("nan"))
            row["settings"][pname] = {
                "physics": json.loads(pjson), "steps_within_tolerance": within, "compared": len(steps),
                "max_joint_angle_10": worst("joint_angle", 10), "max_joint_angle_all": worst("joint_angle", len(steps)),
                "max_joint_angle_25": worst("joint_angle", 25), "max_hull_angle_10": worst("hull_angle", 10),
                "max_hull_angle_25": worst("hull_angle", 25), "max_velocity_10": worst("velocity", 10),
            }
        results[name] = row
        print(name, {k: v["steps_within_tolerance"] for k, v in row["settings"].items()}, file=sys.stderr)
    with open(os.path.join(a.out, "load.json"), "w") as f:
        json.dump({"steps": a.steps, "tolerance": {"joint_angle": TOL_JOINT, "hull_angle": TOL_HULL},
                   "programs": results}, f, indent=1)
    names = list(physics)
    lines = [f"Held for {a.steps} steps after the fixture's first action, from Gymnasium's reset(seed=0). "
             "Per setting, our port's largest deviation from Box2D's observation (radians, as observed): "
             "|Δ joint angle| over the first 10 / 25 steps, then |Δ hull angle| over the first 25.", "",
             "| held action (hip, knee, hip, knee) | Box2D: steps, share with a foot down | "
             + " | ".join(names) + " |", "|---|---|" + "---|" * len(names)]
    for name, row in results.items():
        cells = [f"{s['max_joint_angle_10']:.2f} / {s['max_joint_angle_25']:.2f}, {s['max_hull_angle_25']:.3f}"
                 for s in (row["settings"][n] for n in names)]
        lines.append(f"| {name}: {tuple(row['action'])} | {row['box2d_steps']}, "
                     f"{100 * row['box2d_share_with_a_foot_down']:.0f}% | " + " | ".join(cells) + " |")
    with open(os.path.join(a.out, "load.md"), "w") as f:
        f.write("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
