"""Kicked gaits: for each stored solve run's best policy, the share of development episodes it falls
in our port when the hull is kicked every step (`randomize.hull_kick`), beside the share it falls in
Gymnasium's test block (the run's committed `gymnasium.json`). Our port and Box2D differ by about
0.07-0.2 m/s and 0.4 rad/s in the hull's velocities after one step; a gait that falls under kicks of
that size is one that a small difference in the physics can topple.

    python3 scripts/kick_table.py --out docs/transfer/kicks [--episodes 50] [--first-seed 1000]
        [--kick 0.05,0.1] [--kick 0.1,0.2] [--min-port-mean 290] [--workers N] [--from-table] [RUN_DIR ...]

RUN_DIR defaults to every directory under docs/solve holding both best-policy.json and gymnasium.json
(a policy stored by two runs counts once). The episodes are development seeds (1000..), neither a
run's selection seeds nor its test block, and the same for every kick, so the kicks are the only
difference. Policies that walk in our port (a development mean of at least --min-port-mean without
kicks) are binned by their share fallen under each kick, and the rank correlation (Spearman) between
that share and Gymnasium's is given beside the one without kicks; and the runs that stopped after a
passing check in Gymnasium's env, by whether their policy then held on its test block. Needs no
Python packages. Writes OUT/table.md and OUT/table.json (--from-table: from the scores already in
OUT/table.json, in a second).
"""
import argparse
import concurrent.futures
import json
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from gait_speed_table import ROOT, checked_args, port_gait, stored_policies, table_args  # noqa: E402
from table_io import quiet_pipe, write_table  # noqa: E402

# Share of kicked development episodes fallen: the bins' lower edges.
EDGES = [0.0, 0.02, 0.06, 0.12, 0.25]


def ranks(xs):
    order = sorted(range(len(xs)), key=lambda i: xs[i])
    r = [0.0] * len(xs)
    i = 0
    while i < len(order):
        j = i
        while j + 1 < len(order) and xs[order[j + 1]] == xs[order[i]]:
            j += 1
        for k in range(i, j + 1):
            r[order[k]] = (i + j) / 2
        i = j + 1
    return r


def spearman(a, b):
    ra, rb = ranks(a), ranks(b)
    ma, mb = sum(ra) / len(ra), sum(rb) / len(rb)
    cov = sum((x - ma) * (y - mb) for x, y in zip(ra, rb))
    va = sum((x - ma) ** 2 for x in ra) ** 0.5
    vb = sum((y - mb) ** 2 for y in rb) ** 0.5
    return cov / (va * vb) if va and vb else float("nan")


def kick(text):
    try:
        v, w = (float(x) for x in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"--kick {text!r}: give two numbers, m/s and rad/s, e.g. 0.05,0.1")
    if not (0 <= v <= 1 and 0 <= w <= 1):
        raise argparse.ArgumentTypeError(f"--kick {text!r}: each standard deviation must be within [0, 1]")
    return [v, w]


def score(a, kicks):
    """One row per stored policy: its development episodes in our port unkicked and under each kick."""
    todo = stored_policies(a.runs)
    settings = [None] + [json.dumps({"randomize": {"hull_kick": k}}) for k in kicks]
    jobs = [(policy, physics) for _, policy, _, _ in todo for physics in settings]
    with concurrent.futures.ThreadPoolExecutor(max_workers=a.workers) as pool:
        # map keeps the jobs' order, so the table does not depend on --workers.
        scored = list(pool.map(lambda j: port_gait(j[0], a.episodes, a.first_seed, j[1]), jobs))
    rows = []
    for i, (run, _, test, c) in enumerate(todo):
        cells = scored[i * len(settings):(i + 1) * len(settings)]
        rows.append({"run": os.path.relpath(run, ROOT), "costs": c, "port": cells[0], "kicked": cells[1:],
                     "test_gymnasium_mean": test["mean"], "test_gymnasium_fell": test.get("share_fell"),
                     "test_gymnasium_solved": test["solved"]})
    return rows


def stops_by_outcome(rows):
    """The rows whose run stopped after a passing check in Gymnasium's env (its summary.json says
    so), split by whether the policy then held on Gymnasium's test block: per kick, the median share
    of kicked episodes fallen and how many fell on 6% or more."""
    groups = {"held": [], "missed": []}
    for r in rows:
        path = os.path.join(ROOT, r["run"], "summary.json")
        if not os.path.exists(path):
            continue
        with open(path, encoding="utf-8") as f:
            s = json.load(f)
        if s.get("stopped_solved") and s.get("gymnasium_checks"):
            groups["held" if r["test_gymnasium_solved"] else "missed"].append(r)
    out = {}
    for name, g in groups.items():
        shares = [sorted(r["kicked"][k]["fell"] for r in g) for k in range(len(g[0]["kicked"]) if g else 0)]
        out[name] = {"runs": len(g), "median_fell": [x[len(x) // 2] for x in shares],
                     "at_6_percent": [sum(v >= 0.06 for v in x) for x in shares]}
    return out


def main():
    ap = table_args(__doc__, 50)
    ap.add_argument("--kick", type=kick, action="append", help="m/s,rad/s (repeatable; default 0.05,0.1 and 0.1,0.2)")
    ap.add_argument("--from-table", action="store_true",
                    help="score nothing: write the summaries again from OUT/table.json's rows")
    a = checked_args(ap)
    kicks = a.kick or [[0.05, 0.1], [0.1, 0.2]]
    os.makedirs(a.out, exist_ok=True)
    if a.from_table:
        # Only the summaries again, from the scores an earlier run wrote.
        with open(os.path.join(a.out, "table.json"), encoding="utf-8") as f:
            stored = json.load(f)
        rows, kicks = stored["rows"], stored["kicks"]
        a.episodes, a.first_seed, a.min_port_mean = stored["episodes"], stored["first_seed"], stored["min_port_mean"]
    else:
        rows = score(a, kicks)
    walks = [r for r in rows if r["port"]["mean"] >= a.min_port_mean and r["test_gymnasium_fell"] is not None]
    # The preset's kind of policy: trained with both limit costs (and no speed cap).
    both_costs = [r for r in walks if "hip_limit_penalty" in r["costs"] and "knee_limit_penalty" in r["costs"]
                  and "speed_cap" not in r["costs"]]

    def correlations(group):
        gym_fell = [r["test_gymnasium_fell"] for r in group]
        rho = {"none": spearman([r["port"]["fell"] for r in group], gym_fell)}
        for k, name in enumerate(json.dumps(x) for x in kicks):
            rho[name] = spearman([r["kicked"][k]["fell"] for r in group], gym_fell)
        return rho

    rho, rho_costs = correlations(walks), correlations(both_costs)
    bins = {}
    for k, name in enumerate(json.dumps(x) for x in kicks):
        shares = [r["kicked"][k]["fell"] for r in walks]
        bins[name] = []
        for lo, hi in zip(EDGES, EDGES[1:] + [None]):
            b = [r for r, s in zip(walks, shares) if s >= lo and (hi is None or s < hi)]
            fell = sorted(r["test_gymnasium_fell"] for r in b)
            bins[name].append({"from": lo, "to": hi, "policies": len(b),
                               "solved_gymnasium": sum(r["test_gymnasium_solved"] for r in b),
                               "median_fell": fell[len(fell) // 2] if fell else None})
    stops = stops_by_outcome(rows)
    with open(os.path.join(a.out, "table.json"), "w", encoding="utf-8") as f:
        json.dump({"episodes": a.episodes, "first_seed": a.first_seed, "min_port_mean": a.min_port_mean,
                   "kicks": kicks, "edges": EDGES, "spearman_fell": rho,
                   "spearman_fell_both_limit_costs": {"policies": len(both_costs), **rho_costs},
                   "stops": stops,
                   "bins": bins, "rows": rows}, f, indent=1)
    def said(r):
        return f"without kicks {r['none']:.2f}; " + "; ".join(
            f"kicked {k[0]:g} m/s, {k[1]:g} rad/s: {r[json.dumps(k)]:.2f}" for k in kicks)

    lines = [f"{len(walks)} stored policies that walk in our port (a mean of at least {a.min_port_mean:g} on "
             f"{a.episodes} development episodes, seeds {a.first_seed}…, without kicks). Rank correlation "
             f"(Spearman) of the share they fall in our port with the share they fall on Gymnasium's test block: "
             f"{said(rho)}. Of those, the {len(both_costs)} trained with both limit costs: {said(rho_costs)}.", ""]
    for k in kicks:
        lines += [f"**Kicked {k[0]:g} m/s and {k[1]:g} rad/s per step**", "",
                  "| share fallen in our port, kicked | policies | solved Gymnasium's test block | median share fallen there |",
                  "|---|---|---|---|"]
        for b in bins[json.dumps(k)]:
            span = f"{100 * b['from']:.0f}–{100 * b['to']:.0f}%" if b["to"] is not None else f"≥ {100 * b['from']:.0f}%"
            fell = "–" if b["median_fell"] is None else f"{100 * b['median_fell']:.0f}%"
            lines.append(f"| {span} | {b['policies']} | {b['solved_gymnasium']} | {fell} |")
        lines.append("")
    lines += [f"Runs stopped by `--solved-in both` (a check in Gymnasium's env passed), by whether their policy then "
              f"held on Gymnasium's test block: share of the kicked development episodes fallen in our port.", "",
              "| stopped runs | runs | " + " | ".join(f"kicked {k[0]:g}/{k[1]:g}: median, runs at 6% or more" for k in kicks) + " |",
              "|---|---|" + "---|" * len(kicks)]
    for name, label in [("held", "held on Gymnasium's test block"), ("missed", "missed it")]:
        g = stops[name]
        lines.append(f"| {label} | {g['runs']} | " + " | ".join(
            f"{100 * m:.0f}%, {n}" if m is not None else "–" for m, n in zip(g["median_fell"], g["at_6_percent"])) + " |")
    lines.append("")
    header = " | ".join(f"kicked {k[0]:g}/{k[1]:g}" for k in kicks)
    lines += ["One row per policy (mean, share fallen):", "",
              f"| run | costs | our port | {header} | Gymnasium test block |", "|---|---|---|" + "---|" * len(kicks) + "---|"]
    for r in rows:
        cells = " | ".join(f"{x['mean']:.1f}, {100 * x['fell']:.0f}%" for x in [r["port"]] + r["kicked"])
        fell = "" if r["test_gymnasium_fell"] is None else f", {100 * r['test_gymnasium_fell']:.0f}%"
        lines.append(f"| {r['run'].removeprefix('docs/solve/')} | {json.dumps(r['costs']) if r['costs'] else '–'} | "
                     f"{cells} | {r['test_gymnasium_mean']:.1f}{fell} |")
    write_table(a.out, lines, shown=2 + len(kicks) * (len(EDGES) + 5))


if __name__ == "__main__":
    quiet_pipe()
    main()
