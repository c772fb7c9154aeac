#!/usr/bin/env python3
"""Knees that fold: for each stored solve run's best policy, how near its joints come to their
limits in our port (`examples/limit_arrivals.rs` on development seeds), beside the policy's score on
Gymnasium's test block (the run's committed `gymnasium.json`).

    python3 scripts/fold_table.py --out docs/transfer/folds [--episodes 20] [--first-seed 1000] [--min-port-mean 290]
        [--workers N] [RUN_DIR ...]

The knee's lower limit (-1.6 rad) is a knee folded all the way, as a leg swinging through with its
foot lifted high is; its upper limit (-0.1) is a straight knee. A knee "near" a limit is within
0.05 rad of it. RUN_DIR defaults to every directory under docs/solve holding both best-policy.json
and gymnasium.json; a policy stored by two runs counts once. The episodes are development seeds
(1000.. by default). Needs no Python packages: Gymnasium's scores are the committed ones. Builds the example
first (cargo). Writes OUT/table.md and OUT/table.json.
"""
import concurrent.futures
import json
import os
import statistics
import subprocess
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from gait_speed_table import ROOT, checked_args, stored_policies, table_args  # noqa: E402
from table_io import quiet_pipe, write_table  # noqa: E402

EXAMPLE = os.path.join(ROOT, "target", "release", "examples", "limit_arrivals")
FAMILIES = [("no limit cost", lambda c: "hip_limit_penalty" not in c and "knee_limit_penalty" not in c),
            ("the hip cost alone", lambda c: "hip_limit_penalty" in c and "knee_limit_penalty" not in c),
            ("both limit costs", lambda c: "hip_limit_penalty" in c and "knee_limit_penalty" in c)]


def joints(policy, episodes, first_seed):
    out = subprocess.run([EXAMPLE, str(first_seed), str(episodes), policy], capture_output=True, text=True,
                         check=True).stdout
    return json.loads(out.strip().splitlines()[-1])


def fold(r):
    """The share of steps a knee is within 0.05 rad of its lower limit, summed over the two knees."""
    return r["port"]["near_share"][1][0] + r["port"]["near_share"][3][0]


def length(r):
    return r["port"]["steps"] / r["port"]["episodes"]


def solved(group):
    fell = [r["test_gymnasium_fell"] for r in group if r["test_gymnasium_fell"] is not None]
    return {"policies": len(group), "solved_gymnasium": sum(r["test_gymnasium_solved"] for r in group),
            "mean_fell": statistics.mean(fell) if fell else None}


def cell(s):
    fell = "–" if s["mean_fell"] is None else f"{100 * s['mean_fell']:.0f}%"
    return f"{s['solved_gymnasium']} of {s['policies']} (fell {fell})"


def main():
    ap = table_args(__doc__, 20)
    a = checked_args(ap, needs_wl=False)  # it builds and runs its own example
    # Built every time (a no-op when it is up to date), so the table never comes from a stale example.
    subprocess.run(["cargo", "build", "--release", "--quiet", "--example", "limit_arrivals"], cwd=ROOT, check=True)
    todo = stored_policies(a.runs)
    rows = []
    with concurrent.futures.ThreadPoolExecutor(max_workers=a.workers) as pool:
        for (run, _, test, c), port in zip(todo, pool.map(lambda p: joints(p, a.episodes, a.first_seed), [p for _, p, _, _ in todo])):
            rows.append({"run": os.path.relpath(run, ROOT), "port": port, "costs": c,
                         "test_gymnasium_mean": test["mean"], "test_gymnasium_fell": test.get("share_fell"),
                         "test_gymnasium_solved": test["solved"]})
    walks = [r for r in rows if r["port"]["port_mean"] >= a.min_port_mean
             and "speed_cap" not in r["costs"] and "obs_noise" not in r["costs"]]
    lines = ["**The knees' fold by the costs a policy was trained with** (policies that walk in our port, "
             "no speed cap, no observation noise)", "",
             "| trained with | policies | median share of steps a knee is near its fold (both knees summed) "
             "| solved Gymnasium's test block |", "|---|---|---|---|"]
    families = {}
    for name, test in FAMILIES:
        group = [r for r in walks if test(r["costs"])]
        families[name] = {"median_fold": statistics.median(map(fold, group)) if group else None, **solved(group)}
        med = "–" if not group else f"{families[name]['median_fold']:.3f}"
        lines.append(f"| {name} | {len(group)} | {med} | {families[name]['solved_gymnasium']} of {len(group)} |")
    both = sorted((r for r in walks if FAMILIES[2][1](r["costs"])), key=fold)
    n = len(both)
    if n < 3:
        sys.exit(f"fold_table: {n} policies trained with both limit costs walk in our port; the thirds need at least 3")
    thirds = [both[: n // 3], both[n // 3: 2 * n // 3], both[2 * n // 3:]]
    lines += ["", f"**Trained with both limit costs ({n}), by thirds of the knees' fold**", "",
              "| knees near their fold | solved Gymnasium's test block (mean share fallen there) |", "|---|---|"]
    terciles = []
    for t in thirds:
        terciles.append({"from": fold(t[0]), "to": fold(t[-1]), **solved(t)})
        lines.append(f"| {fold(t[0]):.3f}–{fold(t[-1]):.3f} | {cell(terciles[-1])} |")
    mf = statistics.median(map(fold, both))
    ml = statistics.median(map(length, both))
    corr = statistics.correlation([fold(r) for r in both], [length(r) for r in both])
    split = {}
    lines += ["", f"**The same, split at the medians of fold ({mf:.3f}) and of episode length ({ml:.0f} steps, "
              f"a shorter episode being a faster walk; their correlation over these policies: {corr:.2f})**", "",
              "| | episodes shorter than the median | not shorter |", "|---|---|---|"]
    for high in (False, True):
        row = []
        for long_ in (False, True):
            s = solved([r for r in both if (fold(r) >= mf) == high and (length(r) >= ml) == long_])
            split[f"fold_{'high' if high else 'low'}_{'long' if long_ else 'short'}"] = s
            row.append(cell(s))
        lines.append(f"| knees fold {'at least' if high else 'less than'} the median | {row[0]} | {row[1]} |")
    table = {"min_port_mean": a.min_port_mean, "families": families, "terciles_both_costs": terciles,
             "median_fold": mf, "median_length": ml, "fold_length_correlation": corr, "split_both_costs": split, "rows": rows}
    os.makedirs(a.out, exist_ok=True)
    with open(os.path.join(a.out, "table.json"), "w", encoding="utf-8") as f:
        json.dump(table, f, indent=1)
    write_table(a.out, lines)


if __name__ == "__main__":
    quiet_pipe()
    main()
