#!/usr/bin/env python3
"""Update time per iteration of `wl train` runs, side by side, from their metrics.jsonl: the mean
of `timings.update` over windows of iterations, and the largest window's. Given two runs, also
the first episode at which their episodes.csv differ (where their bits part).

The subnormal check of issue 14 (PPO `paper`, λ 0.95, seed 1, whose update slowed 20× from
iteration ~280 on an Intel host before subnormals were flushed):

    wl train --algo ppo --preset paper --lambda 0.95 --seed 1 --iterations 300 \\
        --eval-episodes 0 --threads 1 --out runs/l95
    python3 scripts/update_times.py runs/l95 [runs/l95-other-build]
"""
import json
import sys
from pathlib import Path

WINDOW = 20


def updates(run: Path) -> list[float]:
    lines = (run / "metrics.jsonl").read_text().splitlines()
    return [json.loads(line)["timings"]["update"] for line in lines if line]


def main(runs: list[str]) -> None:
    if not runs:
        sys.exit(__doc__)
    times = {r: updates(Path(r)) for r in runs}
    n = max(len(t) for t in times.values())
    print("iterations  " + "  ".join(f"{r:>24}" for r in runs) + "   (mean update seconds per iteration)")
    for start in range(0, n, WINDOW):
        cells = []
        for r in runs:
            w = times[r][start:start + WINDOW]
            cells.append(f"{sum(w) / len(w):24.3f}" if w else " " * 24)
        print(f"{start:4d}–{min(start + WINDOW, n) - 1:<5d}  " + "  ".join(cells))
    for r in runs:
        t = times[r]
        worst = max(sum(t[i:i + WINDOW]) / len(t[i:i + WINDOW]) for i in range(0, len(t), WINDOW))
        print(f"{r}: {len(t)} iterations, {sum(t):.1f} s of updates, worst window {worst:.3f} s an iteration")
    if len(runs) == 2:
        a, b = ((Path(r) / "episodes.csv").read_text().splitlines() for r in runs)
        first = next((i for i, (x, y) in enumerate(zip(a, b)) if x != y), None)
        if first is None:
            print(f"episodes.csv: the same {min(len(a), len(b)) - 1} episodes")
        else:
            print(f"episodes.csv: the first {first - 1} episodes agree; they part at {a[first]!r} / {b[first]!r}")


if __name__ == "__main__":
    main(sys.argv[1:])
