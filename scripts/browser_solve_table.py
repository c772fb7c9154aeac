"""The table of docs/browser/README.md: each browser --solve line of the given files beside the
native run of the same algorithm and seed (NATIVE_DIR/ALGO-tuned-SEED/summary.json, by default
docs/solve/every1600, or the one NATIVE_DIR/ALGO-tuned-*-SEED of a named or `--solved-in both`
run), and the median.

Usage: python3 scripts/browser_solve_table.py [--native DIR] FILE...
  e.g. python3 scripts/browser_solve_table.py docs/browser/solve-201.txt docs/browser/solve-202-205.txt
       python3 scripts/browser_solve_table.py --native docs/solve/chunked docs/browser/solve-211-216.txt
       python3 scripts/browser_solve_table.py --native docs/solve/ppo64/ppo64 docs/browser/solve-ppo-361-362.txt
"""

import glob
import json
import os
import re
import statistics
import sys

from table_io import quiet_pipe


def native_summary(native_dir, algo, seed):
    """NATIVE_DIR/ALGO-tuned-SEED/summary.json, or else the only ALGO-tuned-*-SEED run there."""
    plain = f"{native_dir}/{algo}-tuned-{seed}/summary.json"
    if os.path.exists(plain):
        return plain
    found = glob.glob(f"{native_dir}/{algo}-tuned-*-{seed}/summary.json")
    if len(found) != 1:
        sys.exit(f"{native_dir}: want one native {algo} run of seed {seed}, found {len(found) or 'none'}: {found}")
    return found[0]


LINE = re.compile(
    r"browser solve (\w+) tuned seed (\d+), (\d+) worker\(s\): solved \(selection mean ([\d.]+)\) at ([\d,]+) env steps, (\d+) s of wall-clock"
    r" after Start \(([\d.]+) s training, ([\d.]+) s evaluation\)"
)


def main(args):
    native_dir = "docs/solve/every1600"
    if args[:1] == ["--native"]:
        if len(args) < 2:
            sys.exit("--native needs a directory")
        native_dir, args = args[1], args[2:]
    paths = args
    if not paths:
        sys.exit(__doc__)
    rows = []
    for path in paths:
        for line in open(path):
            m = LINE.search(line)
            if m:
                algo, seed, workers, mean, steps, wall, train, ev = m.groups()
                rows.append((algo, int(seed), int(workers), float(mean), int(steps.replace(",", "")), int(wall), float(train), float(ev)))
    print("| algorithm | seed | workers | env steps (native's) | selection mean (native's) | wall-clock to solved, s | training s | evaluation s | native wall-clock, s (both cores) | browser / native, training env steps/s |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for algo, seed, workers, mean, steps, wall, train, ev in sorted(rows):
        native = json.load(open(native_summary(native_dir, algo, seed)))
        same = "same" if native["first_eval_300_steps"] == steps else f"native {native['first_eval_300_steps']:,}"
        point = next(e for e in native["evaluations"] if e["global_step"] == native["first_eval_300_steps"])
        n_train = point["train_seconds"]
        ratio = (steps / train) / (steps / n_train)
        print(
            f"| {algo} | {seed} | {workers} | {steps:,} ({same}) | {mean:.1f} ({point['mean']:.1f}) | **{wall}** | {train:.1f} | {ev:.1f} "
            f"| {native['first_eval_300_wall_seconds']:.1f} | {ratio:.0%} |"
        )
    for algo, w in sorted({(r[0], r[2]) for r in rows}):
        walls = [r[5] for r in rows if (r[0], r[2]) == (algo, w)]
        print(f"\n{algo}, {w} worker(s): {len(walls)} seeds, wall-clock to solved median {statistics.median(walls):.0f} s (min {min(walls)}, max {max(walls)})")


if __name__ == "__main__":
    quiet_pipe()
    main(sys.argv[1:])
