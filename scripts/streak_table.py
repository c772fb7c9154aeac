"""Two stops of each run side by side: the one it made (`wl train --stop-streak N`, read as
`solve_runs.read_run` reads every run) and the one today's rule would have made inside it, at its
first solving check in Gymnasium's env (scored by `scripts/first_stop.sh` into
first-stop-port.json and first-stop-gymnasium.json).

    python3 scripts/streak_table.py RUN_DIR...

Prints a markdown table, seed by seed, then for each rule how many stops held both test blocks
and how many within 120 s, with 95% Wilson intervals, and the seeds on which only one of the two
held within 120 s. No Python packages are needed.
"""

import sys

from solve_runs import BUDGET_SECONDS, held, read_first_stop, read_run, wilson
from table_io import quiet_pipe


def cell(wall, steps, ours, gym, held):
    if wall is None:
        return "no stop", "–"
    mark = "**" if held else ""
    return f"{steps:,}, {wall:.1f} s", f"{mark}{ours:.1f} / {gym:.1f}{mark}"


def later_checks(summary):
    """How the checks in Gymnasium's env after the first solving one scored against it: "below"
    (all of them), "above" (all), "both", or None when there was no solving check or none after it."""
    checks = summary.get("gymnasium_checks") or []
    first = next((k for k, c in enumerate(checks) if c["solved"]), None)
    if first is None or first + 1 == len(checks):
        return None
    later = [c["mean"] for c in checks[first + 1:]]
    if all(m < checks[first]["mean"] for m in later):
        return "below"
    if all(m > checks[first]["mean"] for m in later):
        return "above"
    return "both"


def main():
    quiet_pipe()
    dirs = sys.argv[1:]
    if not dirs or dirs[0].startswith("-"):
        sys.exit("usage: python3 scripts/streak_table.py RUN_DIR...")
    print("| seed | today's rule: stop (env steps, wall-clock) | today's rule: test blocks, our port / Gymnasium | the streak: stop | the streak: test blocks |")
    print("|---|---|---|---|---|")
    counts = {"today": [0, 0], "streak": [0, 0]}
    only = {"today": [], "streak": []}
    after = {"below": [], "above": [], "both": []}
    for d in dirs:
        r = read_run(d)
        s = r["summary"]
        f = read_first_stop(d)
        today = (f["wall"], f["summary"]["env_steps"], f["ours"].get("mean"),
                 f["gym"]["result"]["mean"] if f["gym"] else float("nan"), held(f))
        streak = (r["wall"], s["env_steps"], r["ours"].get("mean"), r["gym"]["result"]["mean"] if r["gym"] else float("nan"), held(r))
        quick = {}
        for name, (wall, _, _, _, ok) in (("today", today), ("streak", streak)):
            counts[name][0] += ok
            quick[name] = ok and wall <= BUDGET_SECONDS
            counts[name][1] += quick[name]
        way = later_checks(s)
        if way:
            after[way].append(s["seed"])
        if quick["today"] != quick["streak"]:
            only["today" if quick["today"] else "streak"].append(s["seed"])
        print(f"| {s['seed']} | " + " | ".join(cell(*today)) + " | " + " | ".join(cell(*streak)) + " |")
    n = len(dirs)
    for name, label in (("today", "today's rule (the first solving check)"), ("streak", "the streak")):
        n_held, quick = counts[name]
        (a, b), (c, e) = wilson(n_held, n), wilson(quick, n)
        print(f"{label}: held both test blocks on {n_held} of {n} ({a:.0f}-{b:.0f}%), within {BUDGET_SECONDS:.0f} s on {quick} ({c:.0f}-{e:.0f}%)")
    print(f"held within {BUDGET_SECONDS:.0f} s by one rule only: today's {only['today'] or 'none'}, the streak's {only['streak'] or 'none'}")
    print("later checks in Gymnasium's env against the first solving one: "
          + "; ".join(f"all {w} it on {len(v)} {v}" if w != "both" else f"some each way on {len(v)} {v}" for w, v in after.items()))


if __name__ == "__main__":
    main()
