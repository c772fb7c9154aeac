"""The polish screen's table (docs/solve/polish/rule.txt) from docs/solve/polish/scores.jsonl:
for each stopped run, the stop's policy, `continue` and `anneal` on the development seeds
1000-1099, each as our port's and Gymnasium's means with the share fallen, and the lower of the two
means; then the rule's counts, and how far the lower mean moves between any two of the three
policies (100 iterations apart). `python3 docs/solve/polish/table.py [SCORES]`; no packages needed."""

import json
import os
import statistics
import sys

ARMS = ("stop", "continue", "anneal")


def main():
    path = sys.argv[1] if len(sys.argv) > 1 else os.path.join(os.path.dirname(os.path.abspath(__file__)), "scores.jsonl")
    runs = {}
    for line in open(path):
        r = json.loads(line)
        runs.setdefault(r["seed"], {})[r["arm"]] = (r["port"]["result"], r["gymnasium"]["result"])
    seeds = sorted(s for s, arms in runs.items() if all(a in arms for a in ARMS))
    if not seeds:
        sys.exit(f"{path}: no run with all of {', '.join(ARMS)} scored")
    low = {s: {a: min(runs[s][a][0]["mean"], runs[s][a][1]["mean"]) for a in ARMS} for s in seeds}
    print("| seed | " + " | ".join(f"{a}: our port / Gymnasium (fell) | {a}: lower" for a in ARMS) + " |")
    print("|---|" + "---|---|" * len(ARMS))
    for s in seeds:
        cells = []
        for a in ARMS:
            p, g = runs[s][a]
            cells += [f"{p['mean']:.1f} ({100 * p['share_fell']:.0f}%) / {g['mean']:.1f} ({100 * g['share_fell']:.0f}%)", f"{low[s][a]:.1f}"]
        print(f"| {s} | " + " | ".join(cells) + " |")
    n = len(seeds)
    for a in ARMS:
        fell = [runs[s][a][e]["share_fell"] for s in seeds for e in (0, 1)]
        print(f"{a}: lower mean median {statistics.median(low[s][a] for s in seeds):.1f}; "
              f"episodes fallen {100 * statistics.mean(fell):.1f}% (both envs); lower mean >= 300 on {sum(low[s][a] >= 300 for s in seeds)} of {n}")
    gain = [low[s]["anneal"] - low[s]["stop"] for s in seeds]
    over_stop = sum(g > 0 for g in gain)
    over_cont = sum(low[s]["anneal"] > low[s]["continue"] for s in seeds)
    print(f"anneal above stop on the lower mean: {over_stop} of {n} (median gain {statistics.median(gain):+.1f}); "
          f"above continue: {over_cont} of {n}")
    for a, b in (("stop", "continue"), ("stop", "anneal"), ("continue", "anneal")):
        moved = [abs(low[s][b] - low[s][a]) for s in seeds]
        top = max(seeds, key=lambda s: abs(low[s][b] - low[s][a]))
        print(f"lower mean moved from {a} to {b}: median {statistics.median(moved):.1f} points, most {max(moved):.1f} (seed {top})")
    worth = over_stop * 3 >= 2 * n and statistics.median(gain) >= 3 and over_cont * 2 > n
    print(f"by the rule: {'worth building' if worth else 'not built'}")


if __name__ == "__main__":
    main()
