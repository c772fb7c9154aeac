"""What a time-to-solve run reached, read from the folder `scripts/solve_bench.sh` gave it, by one
rule: `solve_bench.sh`'s table reads its runs with `read_run`, and this script pools runs.

    python3 scripts/solve_runs.py [--first-stop] DIR...

Every run folder directly under each DIR (one with a `summary.json`) counts once; a seed found in
two folders is refused, so a pool is of distinct seeds. It prints how many runs stopped on a
policy that then held both test blocks (our port's and Gymnasium's, each a mean >= 300 over 100
episodes), how many of those stopped within 120 s of wall-clock, both with 95% Wilson intervals,
the median and range of those runs' wall-clock and env steps, where that wall-clock went (training,
our port's evaluations, Gymnasium's checks) and how many trained to their stop within 120 s, and
where every run ended (held in time, held late, stopped on a policy that then missed a test
block, or never stopped, by what its best policy scored). No Python packages are needed.

With --first-stop, a run made with `wl train --stop-streak N` counts where the rule without a
streak would have stopped inside it: at its first solving check in Gymnasium's env, whose policy
`scripts/first_stop.sh` scored on the test blocks (up to there the run trained the same bits). A
run without a streak is its own first stop.
"""

import glob
import json
import math
import os
import statistics
import sys

from table_io import quiet_pipe


# The budget for a solve, from pressing start to the solving policy.
BUDGET_SECONDS = 120.0


def streak_of(d):
    """The run's `--stop-streak` (1 without one), from its run.json."""
    rp = os.path.join(d, "run.json")
    return json.load(open(rp)).get("options", {}).get("stop_streak", 1) if os.path.exists(rp) else 1


def read_run(d, margin=False, first_stop=False):
    """The run in folder `d`: its summary, the wall-clock to the policy that met the stopping rule
    (None if it never stopped), and its test blocks (our port's `best.eval`, Gymnasium's
    `gymnasium.json`) with whether each solved. With `first_stop`, a streak run is read at its
    first solving check instead (`read_first_stop`)."""
    streak = streak_of(d)
    if first_stop and streak > 1:
        return read_first_stop(d)
    s = json.load(open(os.path.join(d, "summary.json")))
    best = (s.get("best") or {}).get("eval") or {}
    gp = os.path.join(d, "gymnasium.json")
    g = json.load(open(gp)) if os.path.exists(gp) and os.path.getsize(gp) > 0 else None
    checks = s.get("gymnasium_checks") or []
    # With --solved-in both, the check in Gymnasium's env that solved; else the first solving
    # evaluation; with --stop-margin, the evaluation or check that solved with the margin to spare.
    wall = (checks[-1]["wall_seconds"] if checks[-1]["solved"] else None) if checks else s.get("first_eval_300_wall_seconds")
    if margin:
        wall = s.get("margin_met_wall_seconds")
    # With --stop-streak above 1, the evaluation or check that completed the streak (a solving
    # check before it was not a stop).
    if streak > 1:
        wall = s.get("streak_met_wall_seconds")
    # `wl train` writes the one rule's verdict (`algo::solved`: a mean >= 300 over >= 100 episodes).
    ours_ok = bool((s.get("best") or {}).get("solved"))
    return {"summary": s, "wall": wall, "ours": best, "ours_ok": ours_ok, "gym": g, "gym_ok": bool(g and gymnasium_solved(g, gp))}


def first_solving_check(s):
    """Summary `s`'s first check in Gymnasium's env that solved, with its place among the checks:
    (k, check), or None. Without a streak the run stopped there; with one, the rule without a
    streak would have."""
    return next(((k, c) for k, c in enumerate(s.get("gymnasium_checks") or []) if c["solved"]), None)


def first_stop_policy(d):
    """The policy file the rule without a streak stopped with in run `d` (its first solving
    check's, `gymnasium-check-ITER.json`; a run without a streak kept it as its best policy,
    and a run stored without its check files has only that), or "" if no check solved."""
    first = first_solving_check(json.load(open(os.path.join(d, "summary.json"))))
    if first is None:
        return ""
    check = os.path.join(d, first[1]["policy"])
    return check if os.path.exists(check) or streak_of(d) > 1 else os.path.join(d, "best-policy.json")


def read_first_stop(d):
    """Where the rule without a streak would have stopped inside the streak run in `d`: its first
    solving check (wall-clock, env steps, training seconds and the checks up to it), that policy's
    test blocks from first-stop-port.json and first-stop-gymnasium.json (`scripts/first_stop.sh`).
    A run in which no check solved never stopped by either rule, and trained the same bits to the
    end: it is read as it is."""
    s = json.load(open(os.path.join(d, "summary.json")))
    first = first_solving_check(s)
    if first is None:
        return read_run(d)
    k, c = first
    checks = s["gymnasium_checks"]
    paths = [os.path.join(d, f"first-stop-{env}.json") for env in ("port", "gymnasium")]
    for p in paths:
        if not os.path.exists(p) or os.path.getsize(p) == 0:
            sys.exit(f"{p} is missing; score the first stop with bash scripts/first_stop.sh {d}")
    port, g = (json.load(open(p)) for p in paths)
    ours = port["result"]
    point = next(e for e in s["evaluations"] if e["iteration"] == c["iteration"])
    first = dict(s, env_steps=c["global_step"], train_seconds=point["train_seconds"], gymnasium_checks=checks[:k + 1],
                 stopped_solved=True)
    # `wl eval --json`'s result, judged by the one rule (`algo::solved`: a mean >= 300 over >= 100 episodes).
    ours_ok = ours["episodes"] >= 100 and ours["mean"] >= 300.0
    return {"summary": first, "wall": c["wall_seconds"], "ours": ours, "ours_ok": ours_ok, "gym": g,
            "gym_ok": gymnasium_solved(g, paths[1])}


def gymnasium_solved(doc, path):
    """The verdict of the Gymnasium score `doc` read from `path` (`scripts/gymnasium_eval.py --json`'s
    last line, as `solve_bench.sh` commits it in gymnasium.json): the scorer's own `solved`, which
    counts the episodes too, never a restated threshold. A score without one is refused by name."""
    if not isinstance(doc.get("solved"), bool):
        sys.exit(f"{path}: no \"solved\" verdict in it (scored before scripts/gymnasium_eval.py wrote one); "
                 f"score the policy again with scripts/gymnasium_eval.py --json")
    return doc["solved"]


def held(r):
    """Whether run `r` (as `read_run` reads it) stopped on a policy that then held both test blocks."""
    return r["wall"] is not None and r["ours_ok"] and r["gym_ok"]


def wilson(k, n, z=1.96):
    """The 95% Wilson score interval of k successes in n, in percent."""
    p, d = k / n, 1 + z * z / n
    c, h = (p + z * z / (2 * n)) / d, z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / d
    return max(0.0, 100 * (c - h)), min(100.0, 100 * (c + h))


def outcome(r):
    """Where a run ended, one of `OUTCOMES`."""
    if r["wall"] is not None:
        if r["ours_ok"] and r["gym_ok"]:
            return OUTCOMES[0] if r["wall"] <= BUDGET_SECONDS else OUTCOMES[1]
        return OUTCOMES[2]
    if r["ours_ok"]:
        return OUTCOMES[3] if r["gym_ok"] else OUTCOMES[4]
    return OUTCOMES[5]


OUTCOMES = [
    f"stopped, held both test blocks, within {BUDGET_SECONDS:.0f} s",
    f"stopped, held both test blocks, after {BUDGET_SECONDS:.0f} s",
    "stopped, then missed a test block",
    "never stopped, yet its best policy solved both test blocks",
    "never stopped, solved our port's test block, not Gymnasium's",
    "never stopped, did not solve our port's test block",
]


def pool(dirs, first_stop=False):
    runs, where = [], {}
    for top in dirs:
        if not os.path.isdir(top):
            sys.exit(f"solve_runs: {top} is not a folder")
        found = sorted(os.path.dirname(p) for p in glob.glob(os.path.join(top, "*", "summary.json")))
        if not found:
            sys.exit(f"solve_runs: {top} has no run folders (none with a summary.json)")
        for d in found:
            r = read_run(d, first_stop=first_stop)
            seed = r["summary"]["seed"]
            if seed in where:
                sys.exit(f"solve_runs: seed {seed} is in both {where[seed]} and {d}; pool distinct seeds")
            where[seed] = d
            runs.append(r)
    return runs


def main():
    quiet_pipe()
    args = sys.argv[1:]
    first_stop = "--first-stop" in args
    args = [a for a in args if a != "--first-stop"]
    if not args or any(a.startswith("-") for a in args):
        sys.exit("usage: python3 scripts/solve_runs.py [--first-stop] DIR...")
    runs = pool(args, first_stop)
    n = len(runs)
    held_runs = [r for r in runs if held(r)]
    quick = [r for r in held_runs if r["wall"] <= BUDGET_SECONDS]
    for label, group in [("stopped and held both test blocks", held_runs), (f"of those, within {BUDGET_SECONDS:.0f} s", quick)]:
        lo, hi = wilson(len(group), n)
        print(f"{label}: {len(group)} of {n} seeds ({100 * len(group) / n:.0f}%, Wilson 95% {lo:.0f}-{hi:.0f}%)")
    if held_runs:
        walls = [r["wall"] for r in held_runs]
        steps = [r["summary"]["env_steps"] for r in held_runs]
        print(f"wall-clock to the solving policy: median {statistics.median(walls):.1f} s ({min(walls):.1f}-{max(walls):.1f}); "
              f"env steps: median {statistics.median(steps):,.0f} ({min(steps):,}-{max(steps):,})")
        # Where their wall-clock went: training (`train_seconds`, to the stop), the checks in
        # Gymnasium's env (each check's own seconds), and the rest, our port's periodic evaluations.
        train = [r["summary"]["train_seconds"] for r in held_runs]
        gym = [sum(c["seconds"] for c in r["summary"]["gymnasium_checks"]) for r in held_runs]
        port = [w - a - g for w, a, g in zip(walls, train, gym)]
        share = lambda xs: 100 * sum(xs) / sum(walls)  # noqa: E731
        print(f"of that wall-clock: training median {statistics.median(train):.1f} s ({share(train):.0f}% of the sum), "
              f"evaluations in our port {statistics.median(port):.1f} s ({share(port):.0f}%), "
              f"checks in Gymnasium's env {statistics.median(gym):.1f} s ({share(gym):.0f}%)")
        # What evaluations cost the headline: held runs whose training alone fits the budget.
        print(f"held runs whose training alone took at most {BUDGET_SECONDS:.0f} s: "
              f"{sum(a <= BUDGET_SECONDS for a in train)} (with their evaluations: {len(quick)})")
    print("where the runs ended:")
    for o in OUTCOMES:
        seeds = [r["summary"]["seed"] for r in runs if outcome(r) == o]
        print(f"  {o}: {len(seeds)}" + (f" ({', '.join(map(str, seeds))})" if seeds else ""))
    rates = [r["summary"]["env_steps_per_second"] for r in runs]
    print(f"training speed over all {n} runs: {min(rates):,.0f}-{max(rates):,.0f} env steps/s "
          f"(median {statistics.median(rates):,.0f})")


if __name__ == "__main__":
    main()
