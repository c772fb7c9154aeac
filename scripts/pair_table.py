"""Two arms of a time-to-solve test side by side, seed by seed: the runs `scripts/solve_bench.sh`
left in ARM_DIR and in CONTROL_DIR, each read by `solve_runs.read_run` (the one reading of a run).

    python3 scripts/pair_table.py ARM_DIR[,ARM_DIR...] CONTROL_DIR[,CONTROL_DIR...] [--arm NAME] [--control NAME]

A comma-separated list pools several folders into one arm (blocks of seeds run on different
days), as `solve_runs.pool` pools them. The two arms must hold the same seeds, one run folder each
(one with a `summary.json`). Prints a
markdown table (bold: the stop held both test blocks), then for each arm how many stops held both
test blocks and how many within 120 s, with 95% Wilson intervals, and the seeds on which only one
arm held within 120 s with the exact two-sided McNemar p of those discordant pairs, and the same
for the seeds on which only one arm held both test blocks at all. No Python
packages are needed.
"""

import math
import sys

from solve_runs import BUDGET_SECONDS, held, pool, wilson
from streak_table import cell
from table_io import quiet_pipe


def quick(r):
    return held(r) and r["wall"] <= BUDGET_SECONDS


def mcnemar(b, c):
    """The exact two-sided McNemar p of b and c discordant pairs (a binomial test at one half)."""
    n = b + c
    if n == 0:
        return 1.0
    tail = sum(math.comb(n, k) for k in range(min(b, c) + 1)) / 2 ** n
    return min(1.0, 2 * tail)


def cells(r):
    gym = r["gym"]["result"]["mean"] if r["gym"] else float("nan")
    return cell(r["wall"], r["summary"]["env_steps"], r["ours"].get("mean", float("nan")), gym, held(r))


def by_seed(tops):
    return {r["summary"]["seed"]: r for r in pool(tops.split(","))}


def main():
    quiet_pipe()
    args, names = [], {"--arm": "the arm", "--control": "the control"}
    argv = sys.argv[1:]
    while argv:
        a = argv.pop(0)
        if a in names:
            if not argv:
                sys.exit(f"pair_table: {a} needs a name")
            names[a] = argv.pop(0)
        elif a.startswith("-"):
            sys.exit(f"pair_table: unknown flag {a}")
        else:
            args.append(a)
    if len(args) != 2:
        sys.exit("usage: python3 scripts/pair_table.py ARM_DIR[,ARM_DIR...] CONTROL_DIR[,CONTROL_DIR...] [--arm NAME] [--control NAME]")
    arm, control = (by_seed(d) for d in args)
    if set(arm) != set(control):
        only = sorted(set(arm) ^ set(control))
        sys.exit(f"pair_table: the two folders hold different seeds ({', '.join(map(str, only))} in one only); pair the same seeds")
    a_name, c_name = names["--arm"], names["--control"]
    print(f"| seed | {a_name}: stop (env steps, wall-clock) | {a_name}: test blocks, our port / Gymnasium "
          f"| {c_name}: stop | {c_name}: test blocks |")
    print("|---|---|---|---|---|")
    seeds = sorted(arm)
    for seed in seeds:
        print(f"| {seed} | " + " | ".join(cells(arm[seed])) + " | " + " | ".join(cells(control[seed])) + " |")
    n = len(seeds)
    for name, runs in ((a_name, arm), (c_name, control)):
        h, q = sum(held(runs[s]) for s in seeds), sum(quick(runs[s]) for s in seeds)
        (lo, hi), (qlo, qhi) = wilson(h, n), wilson(q, n)
        print(f"{name}: held both test blocks on {h} of {n} ({lo:.0f}-{hi:.0f}%), "
              f"within {BUDGET_SECONDS:.0f} s on {q} ({qlo:.0f}-{qhi:.0f}%)")
    for what, ok in ((f"held within {BUDGET_SECONDS:.0f} s", quick), ("held both test blocks", held)):
        only_a = [s for s in seeds if ok(arm[s]) and not ok(control[s])]
        only_c = [s for s in seeds if ok(control[s]) and not ok(arm[s])]
        print(f"{what} by one arm only: {a_name} {only_a or 'none'}, {c_name} {only_c or 'none'} "
              f"(exact McNemar p = {mcnemar(len(only_a), len(only_c)):.2f})")


if __name__ == "__main__":
    main()
