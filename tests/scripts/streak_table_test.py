"""scripts/streak_table.py and the streak in scripts/solve_runs.py: a run with `--stop-streak 2`
stopped at the check that completed its streak, never at a solving check before it, and today's
rule inside it is its first solving check (stdlib only: `python3 tests/scripts/streak_table_test.py`)."""

import json
import os
import subprocess
import sys
import tempfile

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..")
sys.path.insert(0, os.path.join(ROOT, "scripts"))
import solve_runs  # noqa: E402
import streak_table  # noqa: E402


def make_run(top, seed, checks, streak_wall, ours_mean, gym_mean, first=None):
    """A folder as `solve_bench.sh --stop-streak 2 --solved-in both` leaves it. `checks`: the
    checks' (wall-clock, solved, mean); `streak_wall`: when the streak completed (None: never);
    `first`: the first stop's test-block means (our port, Gymnasium), as first_stop.sh scores them."""
    d = os.path.join(top, f"ppo-tuned-streak2-both-{seed}")
    os.makedirs(d)
    json.dump({"options": {"stop_streak": 2}}, open(os.path.join(d, "run.json"), "w"))
    summary = {"seed": seed, "env_steps": 2_000_000, "train_seconds": 50.0,
               "gymnasium_checks": [{"wall_seconds": w, "seconds": 5.0, "solved": ok, "mean": m, "global_step": 100_000 * (i + 1),
                                     "iteration": i} for i, (w, ok, m) in enumerate(checks)],
               # Each check follows an evaluation of the same iteration; training took a third of its wall-clock.
               "evaluations": [{"iteration": i, "train_seconds": w / 3} for i, (w, _, _) in enumerate(checks)],
               "env_steps_per_second": 40_000.0,
               "best": {"eval": {"episodes": 100, "mean": ours_mean}, "solved": ours_mean >= 300}}
    if streak_wall is not None:
        summary["streak_met_wall_seconds"] = streak_wall
        summary["stopped_solved"] = True
    json.dump(summary, open(os.path.join(d, "summary.json"), "w"))
    json.dump({"result": {"mean": gym_mean}, "solved": gym_mean >= 300}, open(os.path.join(d, "gymnasium.json"), "w"))
    if first is not None:
        json.dump({"result": {"episodes": 100, "mean": first[0]}}, open(os.path.join(d, "first-stop-port.json"), "w"))
        json.dump({"result": {"mean": first[1]}, "solved": first[1] >= 300},
                  open(os.path.join(d, "first-stop-gymnasium.json"), "w"))
    return d


def table(*dirs):
    return subprocess.run([sys.executable, os.path.join(ROOT, "scripts", "streak_table.py"), *dirs],
                          capture_output=True, text=True)


def main():
    with tempfile.TemporaryDirectory() as t:
        # 1: today's stop at 60 s missed Gymnasium's block; the streak's, at 90 s, held.
        a = make_run(t, 1, [(60.0, True, 303.0), (90.0, True, 306.0)], 90.0, 310.0, 305.0, first=(305.0, 295.0))
        # 2: both held; today's at 50 s, the streak's at 130 s, past the budget.
        b = make_run(t, 2, [(50.0, True, 304.0), (70.0, False, 290.0), (110.0, True, 308.0), (130.0, True, 311.0)], 130.0, 312.0, 311.0,
                     first=(306.0, 304.0))
        # 3: its last check solved but the budget ended before a second: no stop.
        c = make_run(t, 3, [(40.0, False, 280.0), (140.0, True, 301.0)], None, 301.0, 301.0, first=(299.0, 301.0))
        assert [solve_runs.read_run(d)["wall"] for d in (a, b, c)] == [90.0, 130.0, None]
        o = table(a, b, c)
        assert o.returncode == 0, o.stderr
        lines = o.stdout.splitlines()
        assert lines[2] == "| 1 | 100,000, 60.0 s | 305.0 / 295.0 | 2,000,000, 90.0 s | **310.0 / 305.0** |", lines
        assert lines[4] == "| 3 | 200,000, 140.0 s | 299.0 / 301.0 | no stop | – |", lines
        assert lines[5].startswith("today's rule (the first solving check): held both test blocks on 1 of 3"), lines
        assert ", within 120 s on 1 (" in lines[5], lines
        assert lines[6].startswith("the streak: held both test blocks on 2 of 3") and ", within 120 s on 1 (" in lines[6], lines
        assert lines[7] == "held within 120 s by one rule only: today's [2], the streak's [1]", lines
        # Seed 1's one later check scored above its first solving one, seed 2's some each way; seed 3 had none after it.
        assert lines[8] == ("later checks in Gymnasium's env against the first solving one: all below it on 0 []; "
                            "all above it on 1 [1]; some each way on 1 [2]"), lines
        assert streak_table.later_checks({"gymnasium_checks": [{"solved": False, "mean": 350.0}, {"solved": True, "mean": 305.0},
                                                               {"solved": False, "mean": 299.0}]}) == "below"
        assert streak_table.later_checks({"gymnasium_checks": []}) is None
        # solve_runs --first-stop pools the first stops, of which only seed 2's held both blocks...
        o = subprocess.run([sys.executable, os.path.join(ROOT, "scripts", "solve_runs.py"), "--first-stop", t],
                           capture_output=True, text=True)
        assert o.returncode == 0, o.stderr
        lines = o.stdout.splitlines()
        assert lines[0].startswith("stopped and held both test blocks: 1 of 3 seeds"), lines
        # ...seed 2's at 50 s, after 100,000 env steps and 16.7 s of training, with its one check.
        assert lines[2] == "wall-clock to the solving policy: median 50.0 s (50.0-50.0); env steps: median 100,000 (100,000-100,000)", lines
        assert lines[3].startswith("of that wall-clock: training median 16.7 s") and "checks in Gymnasium's env 5.0 s" in lines[3], lines
        # A first stop not yet scored is refused by name, with the command that scores it.
        os.remove(os.path.join(c, "first-stop-gymnasium.json"))
        o = table(a, c)
        assert o.returncode != 0 and "first-stop-gymnasium.json is missing" in o.stderr and "first_stop.sh" in o.stderr, o.stderr
    print("streak_table_test: ok")


if __name__ == "__main__":
    main()
