"""How close to 300 a stop was, and whether its policy then held: over every stored run that
`wl train --until-solved --solved-in both` stopped (its summary.json says so and holds the checks
in Gymnasium's env), the stops binned by the selection evaluation's mean in our port and, apart,
by the passing check's mean in Gymnasium's env, with how many of their policies then missed our
port's test block, Gymnasium's, or either. Reads the committed files only (no env is stepped).

    python3 scripts/stop_margin_table.py [--edges 300,302,305] [RUN_DIR ...]

RUN_DIR defaults to every directory under docs/solve holding summary.json and gymnasium.json.
"""
import argparse
import glob
import json
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from solve_runs import read_run  # noqa: E402
from table_io import quiet_pipe  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def stops(runs):
    """Every stopped run's means at its stop and on its test blocks, with each test block's
    verdict as the run's files give it (`solve_runs.read_run`: `wl train`'s and the scorer's)."""
    runs = runs or sorted(os.path.dirname(p) for p in glob.glob(os.path.join(ROOT, "docs/solve/**/summary.json"),
                                                                 recursive=True))
    out = []
    for run in runs:
        if not os.path.exists(os.path.join(run, "gymnasium.json")):
            continue
        r = read_run(run)
        s = r["summary"]
        if not (s.get("stopped_solved") and s.get("gymnasium_checks")) or r["gym"] is None:
            continue
        out.append({"selection_port": s["best"]["at"]["mean"], "check_gymnasium": s["gymnasium_checks"][-1]["mean"],
                    "test_port": r["ours"]["mean"], "test_gymnasium": r["gym"]["result"]["mean"],
                    "port_missed": not r["ours_ok"], "gymnasium_missed": not r["gym_ok"]})
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--edges", default="300,302,305", help="the bins' lower edges (default 300,302,305)")
    ap.add_argument("runs", nargs="*")
    a = ap.parse_args()
    try:
        edges = [float(x) for x in a.edges.split(",")]
    except ValueError:
        sys.exit(f"--edges {a.edges!r}: give numbers separated by commas, e.g. 300,302,305")
    if edges != sorted(edges) or len(set(edges)) != len(edges):
        sys.exit(f"--edges {a.edges!r}: give increasing numbers")
    rows = stops(a.runs)
    print(f"{len(rows)} stopped runs")
    for key, what in [("selection_port", "the selection evaluation's mean in our port"),
                      ("check_gymnasium", "the passing check's mean in Gymnasium's env")]:
        print(f"\n| {what} | stops | then missed our port's test block | Gymnasium's | either |\n|---|---|---|---|---|")
        for lo, hi in zip(edges, edges[1:] + [None]):
            b = [r for r in rows if r[key] >= lo and (hi is None or r[key] < hi)]
            port = sum(r["port_missed"] for r in b)
            gym = sum(r["gymnasium_missed"] for r in b)
            either = sum(r["port_missed"] or r["gymnasium_missed"] for r in b)
            span = f"{lo:g}–{hi:g}" if hi is not None else f"{lo:g} and more"
            print(f"| {span} | {len(b)} | {port} | {gym} | {either} |")


if __name__ == "__main__":
    quiet_pipe()
    main()
