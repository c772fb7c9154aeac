"""The second look of docs/solve/confirm/rule.txt: each stop's 200 selection episodes (its own 100
and docs/solve/confirm/scores.jsonl's 100 more) against whether it held both test blocks.

    python3 docs/solve/confirm/table.py [docs/solve/confirm/scores.jsonl]
"""

import json
import os
import sys

sys.path.insert(0, "scripts")
from solve_runs import first_solving_check, read_run  # noqa: E402  (the one rule for what a stop held)


def main():
    path = sys.argv[1] if len(sys.argv) > 1 else "docs/solve/confirm/scores.jsonl"
    print("| seed | stop's selection, our port / Gymnasium | 100 more, our port / Gymnasium (fell) | 200, our port / Gymnasium | confirmed | held both test blocks |")
    print("|---|---|---|---|---|---|")
    counts = {}
    for line in open(path):
        row = json.loads(line)
        d = row["run"]
        r = read_run(d, first_stop=True)
        s = json.load(open(os.path.join(d, "summary.json")))
        _, check = first_solving_check(s)
        point = next(e for e in s["evaluations"] if e["iteration"] == check["iteration"])
        # A run without a streak kept the checked policy as its best: the same iteration.
        if os.path.basename(row["policy"]) == "best-policy.json":
            assert s["best"]["at"]["iteration"] == check["iteration"], d
        port, gym = row["port"]["result"], row["gymnasium"]["result"]
        p200, g200 = (point["mean"] + port["mean"]) / 2, (check["mean"] + gym["mean"]) / 2
        confirmed = p200 >= 300 and g200 >= 300
        held = r["ours_ok"] and r["gym_ok"]
        counts[(confirmed, held)] = counts.get((confirmed, held), 0) + 1
        print(f"| {s['seed']} | {point['mean']:.1f} / {check['mean']:.1f} | {port['mean']:.1f} / {gym['mean']:.1f} "
              f"({100 * port['share_fell']:.0f}% / {100 * gym['share_fell']:.0f}%) | {p200:.1f} / {g200:.1f} | "
              f"{'yes' if confirmed else 'no'} | {'yes' if held else 'no'} |")
    for confirmed in (True, False):
        print(f"{'confirmed' if confirmed else 'not confirmed'}: {counts.get((confirmed, True), 0)} held, "
              f"{counts.get((confirmed, False), 0)} missed")


if __name__ == "__main__":
    main()
