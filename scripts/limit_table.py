"""Gaits that lean on a joint limit: for each stored solve run's policy, the share of steps each
hip spends at its upper limit, in our port (`wl eval --json`, its `at_limit`) and in Gymnasium's
Box2D env (the joint angles of Gymnasium's own observations), beside the policy's score on
Gymnasium's test block (the run's committed `gymnasium.json`).

    bash scripts/gymnasium.sh scripts/limit_table.py --out docs/transfer/limits \
        [--episodes 10] [--first-seed 1000] [--threshold 0.6] [--workers N] [RUN_DIR ...]

RUN_DIR defaults to every directory under docs/solve holding both best-policy.json and gymnasium.json.
The episodes are development seeds (1000..), neither a run's selection seeds (1,000,000..) nor its
test block (2,000,000..). --workers scores that many runs at once (default 1; each run is one
process in our port and one in Gymnasium's env, so the table is the same for any count).
Writes OUT/table.md and OUT/table.json.
"""
import argparse
import concurrent.futures
import json
import os
import subprocess
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import gymnasium_eval  # noqa: E402
from gait_speed_table import ROOT, WL, checked_args, stored_policies  # noqa: E402
from table_io import quiet_pipe, write_table  # noqa: E402

# Box2D's joint limits (Gymnasium's bipedal_walker.py) and the margin that counts as at a limit
# (`env::episodes::AT_LIMIT`); observation slots of the hip angles and the knee angles (+1).
HIP_LIMITS, KNEE_LIMITS, AT_LIMIT = (-0.8, 1.1), (-1.6, -0.1), 0.005
HIPS, KNEES = (4, 9), (6, 11)


def port_shares(policy, seeds):
    cmd = [WL, "eval", "--policy", policy, "--episodes", str(len(seeds)), "--first-seed", str(seeds[0]),
           "--threads", "1", "--json"]
    out = subprocess.run(cmd, capture_output=True, text=True, check=True).stdout
    s = json.loads(out.splitlines()[-1])
    upper = {name: lo_hi[1] for name, lo_hi in zip(s["joints"], s["at_limit"])}
    return {"hip_upper": [upper["hip 0"], upper["hip 1"]], "knee_upper": [upper["knee 0"], upper["knee 1"]],
            "mean": s["result"]["mean"]}


def box2d_shares(policy_path, seeds):
    import gymnasium as gym

    _, policy = gymnasium_eval.load(policy_path)
    hips, knees, steps, rets = [0, 0], [0, 0], 0, []
    for seed in seeds:
        env = gym.make("BipedalWalker-v3")
        try:
            obs, _ = env.reset(seed=seed)
            ret = 0.0
            while True:
                obs, reward, terminated, truncated, _ = env.step(policy(obs))
                ret += float(reward)
                steps += 1
                for side in range(2):
                    hips[side] += obs[HIPS[side]] >= HIP_LIMITS[1] - AT_LIMIT
                    knees[side] += obs[KNEES[side]] - 1.0 >= KNEE_LIMITS[1] - AT_LIMIT
                if terminated or truncated:
                    break
            rets.append(ret)
        finally:
            env.close()
    return {"hip_upper": [h / steps for h in hips], "knee_upper": [k / steps for k in knees],
            "mean": sum(rets) / len(rets)}


def score_run(policy, seeds):
    return port_shares(policy, seeds), box2d_shares(policy, seeds)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", required=True)
    ap.add_argument("--episodes", type=int, default=10)
    ap.add_argument("--first-seed", type=int, default=1000)
    ap.add_argument("--threshold", type=float, default=0.6,
                    help="a hip at its upper limit on at least this share of steps leans on it (default 0.6)")
    ap.add_argument("--workers", type=int, default=1, help="runs scored at once (default 1)")
    ap.add_argument("runs", nargs="*", help="run directories (default: every one under docs/solve)")
    a = checked_args(ap)
    if not 0.0 < a.threshold <= 1.0:
        sys.exit(f"--threshold {a.threshold}: give a share in (0, 1]")
    seeds = list(range(a.first_seed, a.first_seed + a.episodes))
    os.makedirs(a.out, exist_ok=True)
    # The same policy stored by two runs (a cadence that stopped at the same step) counts once.
    todo = [(run, policy, test) for run, policy, test, _ in stored_policies(a.runs)]
    rows = []
    with concurrent.futures.ProcessPoolExecutor(max_workers=a.workers) as pool:
        # map keeps the runs' order, so the table does not depend on --workers.
        for (run, _, test), (port, box2d) in zip(todo, pool.map(score_run, [p for _, p, _ in todo],
                                                                 [seeds] * len(todo))):
            rows.append({"run": os.path.relpath(run, ROOT), "port": port, "box2d": box2d,
                         "test_gymnasium_mean": test["mean"], "test_gymnasium_solved": test["solved"]})
            print(f"{rows[-1]['run']}: port hips {[round(x, 3) for x in port['hip_upper']]}, Box2D hips "
                  f"{[round(float(x), 3) for x in box2d['hip_upper']]}, Gymnasium test {test['mean']:.1f}", file=sys.stderr)
    leans = lambda r: max(r["port"]["hip_upper"]) >= a.threshold  # noqa: E731
    walks = [r for r in rows if r["test_gymnasium_mean"] > 0]
    groups = {"leans": [r for r in walks if leans(r)], "free": [r for r in walks if not leans(r)]}
    counts = {k: {"runs": len(v), "solved_gymnasium": sum(r["test_gymnasium_solved"] for r in v)}
              for k, v in groups.items()}
    with open(os.path.join(a.out, "table.json"), "w", encoding="utf-8") as f:
        json.dump({"episodes": a.episodes, "first_seed": a.first_seed, "at_limit": AT_LIMIT,
                   "threshold": a.threshold, "counts": counts, "rows": rows}, f, indent=1)
    pct = lambda v: " / ".join(f"{100 * x:.0f}%" for x in v)  # noqa: E731
    lines = ["| run | hips at upper limit, port (hip 0 / hip 1) | the same in Box2D | "
             "dev mean, port / Box2D | Gymnasium test block |", "|---|---|---|---|---|"]
    for r in sorted(rows, key=lambda r: -max(r["port"]["hip_upper"])):
        lines.append(f"| {r['run'].removeprefix('docs/solve/')} | {pct(r['port']['hip_upper'])} | "
                     f"{pct(r['box2d']['hip_upper'])} | {r['port']['mean']:.1f} / {r['box2d']['mean']:.1f} | "
                     f"{r['test_gymnasium_mean']:.1f}{' (solved)' if r['test_gymnasium_solved'] else ''} |")
    t = round(100 * a.threshold)
    lines += ["", f"Of the {len(walks)} policies with a positive Gymnasium test mean: a hip at its upper limit on "
              f"≥ {t}% of the steps in our port, {counts['leans']['runs']}, of which "
              f"{counts['leans']['solved_gymnasium']} solved Gymnasium's test block; the others, "
              f"{counts['free']['runs']}, of which {counts['free']['solved_gymnasium']}."]
    write_table(a.out, lines)


if __name__ == "__main__":
    quiet_pipe()
    main()
