"""scripts/solve_runs.py: its rule for a held solve, its pooled counts and intervals, and its
refusals, on run folders made here (stdlib only: `python3 tests/scripts/solve_runs_test.py`)."""

import json
import os
import subprocess
import sys
import tempfile

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..")
sys.path.insert(0, os.path.join(ROOT, "scripts"))
import solve_runs  # noqa: E402


def make_run(top, seed, wall, ours_mean, gym_mean, episodes=100, steps=1_000_000, rate=50_000.0):
    """A run folder as `solve_bench.sh --solved-in both` leaves it: `wall` None never stopped."""
    d = os.path.join(top, f"a2c-tuned-both-{seed}")
    os.makedirs(d)
    checks = [{"wall_seconds": 10.0, "seconds": 4.0, "solved": False}]
    if wall is not None:
        checks.append({"wall_seconds": wall, "seconds": 6.0, "solved": True})
    # Training to the stop takes half the wall-clock (to the end of the budget, 100 s, if none).
    summary = {"seed": seed, "env_steps": steps, "env_steps_per_second": rate, "gymnasium_checks": checks,
               "train_seconds": wall / 2 if wall is not None else 100.0,
               # As `wl train` writes it: the verdict of `algo::solved` on the test block.
               "best": {"eval": {"episodes": episodes, "mean": ours_mean}, "solved": episodes >= 100 and ours_mean >= 300}}
    json.dump(summary, open(os.path.join(d, "summary.json"), "w"))
    json.dump({"result": {"mean": gym_mean}, "solved": gym_mean >= 300}, open(os.path.join(d, "gymnasium.json"), "w"))


def pooled(*dirs):
    return subprocess.run([sys.executable, os.path.join(ROOT, "scripts", "solve_runs.py"), *dirs],
                          capture_output=True, text=True)


def main():
    with tempfile.TemporaryDirectory() as t:
        a, b = os.path.join(t, "a"), os.path.join(t, "b")
        make_run(a, 1, 80.0, 305.0, 302.0, steps=2_000_000, rate=20_000.0)  # held, within the budget; slow
        make_run(a, 2, 120.0, 301.0, 300.0, steps=3_000_000)  # held, at the budget exactly
        make_run(a, 3, 150.0, 310.0, 310.0, steps=4_000_000)  # held, over it
        make_run(b, 4, 60.0, 305.0, 299.9)                    # stopped, Gymnasium's block missed
        make_run(b, 5, None, 320.0, 320.0)                    # both blocks solved, but never stopped
        make_run(b, 6, 70.0, 330.0, 330.0, episodes=99)       # too few episodes to call solved
        runs = solve_runs.pool([a, b])
        assert [r["summary"]["seed"] for r in runs] == [1, 2, 3, 4, 5, 6]
        assert [r["wall"] for r in runs] == [80.0, 120.0, 150.0, 60.0, None, 70.0]
        assert [r["ours_ok"] and r["gym_ok"] for r in runs] == [True, True, True, False, True, False]
        o = pooled(a, b)
        assert o.returncode == 0, o.stderr
        lines = o.stdout.splitlines()
        lo, hi = solve_runs.wilson(3, 6)
        assert lines[0] == f"stopped and held both test blocks: 3 of 6 seeds (50%, Wilson 95% {lo:.0f}-{hi:.0f}%)", lines
        assert lines[1].startswith("of those, within 120 s: 2 of 6 seeds (33%"), lines
        assert lines[2] == ("wall-clock to the solving policy: median 120.0 s (80.0-150.0); "
                            "env steps: median 3,000,000 (2,000,000-4,000,000)"), lines
        # Held runs 1-3: training 40, 60, 75 s; checks 10 s each; our port's evaluations the rest
        # (30, 50, 65 s), of a summed wall-clock of 350 s.
        assert lines[3] == ("of that wall-clock: training median 60.0 s (50% of the sum), evaluations in our port "
                            "50.0 s (41%), checks in Gymnasium's env 10.0 s (9%)"), lines
        assert lines[4] == "held runs whose training alone took at most 120 s: 3 (with their evaluations: 2)", lines
        # Five runs at 50,000 env steps/s and one at 20,000: the median is 50,000 (the mean 45,000).
        assert lines[-1] == "training speed over all 6 runs: 20,000-50,000 env steps/s (median 50,000)", lines
        ends = lines[lines.index("where the runs ended:") + 1:][:6]
        assert ends == ["  stopped, held both test blocks, within 120 s: 2 (1, 2)",
                        "  stopped, held both test blocks, after 120 s: 1 (3)",
                        "  stopped, then missed a test block: 2 (4, 6)",
                        "  never stopped, yet its best policy solved both test blocks: 1 (5)",
                        "  never stopped, solved our port's test block, not Gymnasium's: 0",
                        "  never stopped, did not solve our port's test block: 0"], ends
        # Against published values (Newcombe 1998, Table I, the Wilson score interval without
        # continuity correction): 0 of 10 is 0-27.75%, and 5 of 10 is 23.66-76.34%.
        assert abs(solve_runs.wilson(0, 10)[1] - 27.75) < 0.01, solve_runs.wilson(0, 10)
        assert all(abs(x - y) < 0.01 for x, y in zip(solve_runs.wilson(5, 10), (23.66, 76.34))), solve_runs.wilson(5, 10)
        # The interval brackets the share and stays inside [0, 100] at the ends.
        assert lo < 50 < hi and solve_runs.wilson(0, 10)[0] == 0.0 and solve_runs.wilson(10, 10)[1] == 100.0
        # A seed in two folders, a missing folder and one without runs are refused by name.
        make_run(os.path.join(t, "c"), 2, 90.0, 305.0, 305.0)
        o = pooled(a, os.path.join(t, "c"))
        assert o.returncode != 0 and "seed 2 is in both" in o.stderr, o.stderr
        o = pooled(os.path.join(t, "missing"))
        assert o.returncode != 0 and "missing is not a folder" in o.stderr, o.stderr
        os.makedirs(os.path.join(t, "empty"))
        o = pooled(os.path.join(t, "empty"))
        assert o.returncode != 0 and "has no run folders" in o.stderr, o.stderr
    print("solve_runs: ok")


if __name__ == "__main__":
    main()
