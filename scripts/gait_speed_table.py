"""Fast gaits: for each stored solve run's best policy, how long its episodes take to finish in our
port (`wl eval --json` on development seeds), beside the policy's score on Gymnasium's test block
(the run's committed `gymnasium.json`). A gait that finishes sooner walks faster.

    python3 scripts/gait_speed_table.py --out docs/transfer/speed [--episodes 20] [--first-seed 1000]
        [--min-port-mean 290] [--workers N] [RUN_DIR ...]

RUN_DIR defaults to every directory under docs/solve holding both best-policy.json and gymnasium.json;
a policy stored by two runs counts once. The episodes are development seeds (1000..), neither a run's
selection seeds (1,000,000..) nor its test block (2,000,000..). Only policies that walk in our port
(a development mean of at least --min-port-mean) are binned. Needs no Python packages: Gymnasium's
scores are the committed ones. Writes OUT/table.md and OUT/table.json.
"""
import argparse
import concurrent.futures
import glob
import json
import os
import subprocess
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from solve_runs import gymnasium_solved  # noqa: E402
from table_io import quiet_pipe, write_table  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
WL = os.path.join(ROOT, "target", "release", "walker-lab")
# Mean episode length (steps) in our port: the bins' lower edges.
EDGES = [0, 750, 775, 800, 850, 900]


def port_gait(policy, episodes, first_seed, physics=None):
    """The policy's development episodes in our port (under `physics`, a JSON text, if given): its
    mean, mean length, mean final x and the share of episodes that fell."""
    cmd = [WL, "eval", "--policy", policy, "--episodes", str(episodes), "--first-seed", str(first_seed),
           "--threads", "1", "--json"] + (["--physics", physics] if physics else [])
    lines = subprocess.run(cmd, capture_output=True, text=True, check=True).stdout.splitlines()
    r = json.loads(lines[-1])["result"]
    fell = sum(json.loads(line)["fell"] for line in lines[:-1]) / episodes
    return {"mean": r["mean"], "mean_length": r["mean_length"], "mean_final_x": r["mean_final_x"], "fell": fell}


def costs(config):
    """Which of the learner-side costs (and the learner's observation noise) the policy was trained
    with (absent: none)."""
    c = config.get("config", config)
    return {k: c[k] for k in ("hip_limit_penalty", "knee_limit_penalty", "speed_cap", "obs_noise") if c.get(k) is not None}


def stored_policies(runs):
    """(run, policy file, Gymnasium test-block result, costs) for each run directory given, or by
    default every one under docs/solve holding a best-policy.json and its gymnasium.json; a policy
    stored by two runs counts once (its first, the others named on stderr). The result carries the
    scorer's own verdict as `solved` (`solve_runs.gymnasium_solved`)."""
    given = bool(runs)
    runs = runs or sorted(os.path.dirname(p) for p in glob.glob(
        os.path.join(ROOT, "docs/solve/**/gymnasium.json"), recursive=True))
    todo, seen = [], set()
    for run in runs:
        policy, scored = os.path.join(run, "best-policy.json"), os.path.join(run, "gymnasium.json")
        if not (os.path.exists(policy) and os.path.exists(scored)):
            if given:
                sys.exit(f"{run}: needs best-policy.json and gymnasium.json")
            continue
        with open(policy, encoding="utf-8") as f:
            file = json.load(f)
        weights = json.dumps(file["policy"], sort_keys=True)
        if weights in seen:
            print(f"{os.path.relpath(run, ROOT)}: the same policy as a run above, left out", file=sys.stderr)
            continue
        seen.add(weights)
        with open(scored, encoding="utf-8") as f:
            doc = json.load(f)
        test = dict(doc["result"], solved=gymnasium_solved(doc, scored))
        todo.append((run, policy, test, costs(file.get("config", {}))))
    return todo


def table_args(doc, episodes):
    """The arguments of a port-only table over the stored policies (this one and kick_table.py's):
    a parser to add a table's own to, then `checked_args`."""
    ap = argparse.ArgumentParser(description=doc.split("\n\n")[0])
    ap.add_argument("--out", required=True)
    ap.add_argument("--episodes", type=int, default=episodes)
    ap.add_argument("--first-seed", type=int, default=1000)
    ap.add_argument("--min-port-mean", type=float, default=290.0)
    ap.add_argument("--workers", type=int, default=1, help="policies scored at once (default 1)")
    ap.add_argument("runs", nargs="*", help="run directories (default: every one under docs/solve)")
    return ap


def checked_args(ap, needs_wl=True):
    """The arguments parsed, or an exit naming the one that cannot be used (and, with
    `needs_wl`, one if the release binary the table plays policies with is missing)."""
    a = ap.parse_args()
    if needs_wl and not os.path.exists(WL):
        sys.exit(f"{WL} is missing: run `cargo build --release` first")
    if a.episodes < 1:
        sys.exit(f"--episodes {a.episodes}: give at least 1")
    if a.workers < 1:
        sys.exit(f"--workers {a.workers}: give at least 1")
    return a


def main():
    a = checked_args(table_args(__doc__, 20))
    todo = stored_policies(a.runs)
    rows = []
    with concurrent.futures.ThreadPoolExecutor(max_workers=a.workers) as pool:
        # map keeps the runs' order, so the table does not depend on --workers.
        gaits = pool.map(lambda p: port_gait(p, a.episodes, a.first_seed), [p for _, p, _, _ in todo])
        for (run, _, test, c), port in zip(todo, gaits):
            rows.append({"run": os.path.relpath(run, ROOT), "port": port, "costs": c,
                         "test_gymnasium_mean": test["mean"], "test_gymnasium_fell": test.get("share_fell"),
                         "test_gymnasium_solved": test["solved"]})
    walks = [r for r in rows if r["port"]["mean"] >= a.min_port_mean]

    def bins(group):
        out = []
        for lo, hi in zip(EDGES, EDGES[1:] + [None]):
            b = [r for r in group if r["port"]["mean_length"] >= lo and (hi is None or r["port"]["mean_length"] < hi)]
            fell = sorted(r["test_gymnasium_fell"] for r in b if r["test_gymnasium_fell"] is not None)
            out.append({"from": lo, "to": hi, "policies": len(b),
                        "solved_gymnasium": sum(r["test_gymnasium_solved"] for r in b),
                        "median_fell": fell[len(fell) // 2] if fell else None})
        return out

    both_costs = [r for r in walks if "hip_limit_penalty" in r["costs"] and "knee_limit_penalty" in r["costs"]
                  and "speed_cap" not in r["costs"]]
    tables = {"all": bins(walks), "both_limit_costs": bins(both_costs)}
    with open(os.path.join(a.out, "table.json"), "w", encoding="utf-8") as f:
        json.dump({"episodes": a.episodes, "first_seed": a.first_seed, "min_port_mean": a.min_port_mean,
                   "edges": EDGES, "bins": tables, "rows": rows}, f, indent=1)
    lines = []
    for name, title in [("all", f"every stored policy that walks in our port ({len(walks)})"),
                        ("both_limit_costs", f"of those, trained with both limit costs ({len(both_costs)})")]:
        lines += [f"**{title}**", "",
                  "| episode length in our port (steps) | policies | solved Gymnasium's test block | median share fallen there |",
                  "|---|---|---|---|"]
        for b in tables[name]:
            span = f"{b['from']}–{b['to']}" if b["to"] else f"≥ {b['from']}"
            fell = "–" if b["median_fell"] is None else f"{100 * b['median_fell']:.0f}%"
            lines.append(f"| {span} | {b['policies']} | {b['solved_gymnasium']} | {fell} |")
        lines.append("")
    lines += [f"Policies scored on {a.episodes} development episodes (seeds {a.first_seed}…) in our port; "
              f"those with a mean of at least {a.min_port_mean:g} there are binned. One row per policy:", "",
              "| run | costs | port mean / length / final x | Gymnasium test mean (fell) |", "|---|---|---|---|"]
    for r in sorted(rows, key=lambda r: r["port"]["mean_length"]):
        p = r["port"]
        fell = "" if r["test_gymnasium_fell"] is None else f" ({100 * r['test_gymnasium_fell']:.0f}%)"
        lines.append(f"| {r['run'].removeprefix('docs/solve/')} | {json.dumps(r['costs']) if r['costs'] else '–'} | "
                     f"{p['mean']:.1f} / {p['mean_length']:.0f} / {p['mean_final_x']:.1f} | "
                     f"{r['test_gymnasium_mean']:.1f}{fell} |")
    write_table(a.out, lines, shown=2 * (len(EDGES) + 5))


if __name__ == "__main__":
    quiet_pipe()
    main()
