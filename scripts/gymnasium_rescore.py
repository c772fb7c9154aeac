"""Score committed policies in Gymnasium's env both ways: in one env reset between episodes
(how `scripts/gymnasium_eval.py` scored before 2026-12-23, and every `gymnasium.json` taken
then) and in an env made for each episode (how it scores since). Box2D keeps state in its world
across resets, so in one env an episode also depends on the episodes before it; this measures
how far that moves a 100-episode mean, and which "solved" verdicts it changes.

    bash scripts/gymnasium.sh scripts/gymnasium_rescore.py [--workers 2] [--out FILE.md] RUN_DIR...

Each RUN_DIR holds a `best-policy.json` and the `summary.json` of its run (for our port's score
on the same block). The first seed is the run's test block (`test_first_seed`, 2,000,000).
"""
import argparse
import json
import os
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import gymnasium_eval as ge  # noqa: E402


def score(path, first, workers, one_env):
    file, policy = ge.load(path)
    hardcore = bool(file.get("env", {}).get("hardcore", False))
    eps = list(ge.episodes(path, policy, hardcore, range(first, first + 100), workers, one_env))
    return ge.summary(eps)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--out", help="also write the table to this Markdown file")
    ap.add_argument("runs", nargs="+")
    a = ap.parse_args()
    rows, lines = [], []
    for d in a.runs:
        s = json.load(open(os.path.join(d, "summary.json")))
        first = s.get("test_first_seed", 0)
        ours = ((s.get("best") or {}).get("eval") or {}).get("mean")
        path = os.path.join(d, "best-policy.json")
        t = time.time()
        one = score(path, first, 1, True)
        t_one = time.time() - t
        t = time.time()
        fresh = score(path, first, a.workers, False)
        t_fresh = time.time() - t
        rows.append((d, ours, one, fresh))
        print(f"{d}: one env {one['mean']:.1f} ({t_one:.1f} s), env per episode {fresh['mean']:.1f} "
              f"({t_fresh:.1f} s on {a.workers} workers)", file=sys.stderr, flush=True)

    def ok(x):
        return x is not None and x >= ge.SOLVED_RETURN

    lines.append("# Gymnasium's scores in one env against an env per episode")
    lines.append("")
    lines.append(f"`bash scripts/gymnasium.sh scripts/gymnasium_rescore.py {' '.join(sys.argv[1:])}` "
                 f"({time.strftime('%Y-%m-%d')}; docs/PHYSICS.md, *Box2D remembers earlier episodes*). "
                 "Each run's best policy on its test block, 100 episodes; our port's score from its summary.json.")
    lines.append("")
    lines.append("| run | our port | Gymnasium, one env | Gymnasium, env per episode | difference |")
    lines.append("|---|---|---|---|---|")
    for d, ours, one, fresh in rows:
        lines.append(
            f"| {d} | {'–' if ours is None else f'{ours:.1f}'} | {one['mean']:.1f} (fell {100 * one['share_fell']:.0f}%) | "
            f"{fresh['mean']:.1f} (fell {100 * fresh['share_fell']:.0f}%) | {fresh['mean'] - one['mean']:+.1f} |")
    diffs = [abs(f["mean"] - o["mean"]) for _, _, o, f in rows]
    both_one = sum(ok(ours) and ok(o["mean"]) for _, ours, o, _ in rows)
    both_fresh = sum(ok(ours) and ok(f["mean"]) for _, ours, _, f in rows)
    flips = sum(ok(o["mean"]) != ok(f["mean"]) for _, _, o, f in rows)
    lines.append("")
    lines.append(f"{len(rows)} policies, 100 episodes each on their test block: mean |difference| "
                 f"{sum(diffs) / len(diffs):.1f}, largest {max(diffs):.1f}; Gymnasium's verdict (mean ≥ 300) "
                 f"differs for {flips}; solved in both envs: {both_one} scored in one env, {both_fresh} with an env per episode")
    print("\n".join(lines))
    if a.out:
        open(a.out, "w").write("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
