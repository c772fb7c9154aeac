"""The table scripts over stored runs take Gymnasium's verdict from the scorer's own file, not from a
restated threshold: `solve_runs.gymnasium_solved`, `gait_speed_table.stored_policies` (which
`fold_table.py`, `kick_table.py` and `limit_table.py` read their policies through) and
`stop_margin_table.stops`, on run folders made here; and `table_io.write_table`, which they write
their tables with. No env is stepped and no package is needed:
`python3 tests/scripts/tables_test.py`."""

import contextlib
import io
import json
import os
import sys
import tempfile

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..")
sys.path.insert(0, os.path.join(ROOT, "scripts"))
import gait_speed_table  # noqa: E402
import solve_runs  # noqa: E402
import stop_margin_table  # noqa: E402
import table_io  # noqa: E402


def make_run(d, weights, gym, ours_mean=305.0, ours_solved=True):
    """A stopped `--solved-in both` run folder with its best policy (`weights` tells policies apart)
    and `gym` as its gymnasium.json (None: none written)."""
    os.makedirs(d)
    json.dump({"policy": {"params": weights}, "config": {"hip_limit_penalty": 0.05}},
              open(os.path.join(d, "best-policy.json"), "w"))
    summary = {"seed": 1, "env_steps": 1, "env_steps_per_second": 1.0, "stopped_solved": True,
               "gymnasium_checks": [{"mean": 303.0, "wall_seconds": 50.0, "solved": True}],
               "best": {"at": {"mean": 301.0}, "eval": {"episodes": 100, "mean": ours_mean}, "solved": ours_solved}}
    json.dump(summary, open(os.path.join(d, "summary.json"), "w"))
    if gym is not None:
        json.dump(gym, open(os.path.join(d, "gymnasium.json"), "w"))


def refused(f, *args):
    """The message `f(*args)` exits with (it must exit)."""
    try:
        with contextlib.redirect_stderr(io.StringIO()):
            f(*args)
    except SystemExit as e:
        return str(e)
    raise AssertionError(f"{f.__name__}{args} did not refuse")


def main():
    with tempfile.TemporaryDirectory() as t:
        run = lambda name: os.path.join(t, name)  # noqa: E731
        # A 50-episode score of 309: above 300, and not solved (too few episodes), by its scorer.
        make_run(run("short"), "a", {"result": {"episodes": 50, "mean": 309.0}, "solved": False})
        make_run(run("held"), "b", {"result": {"episodes": 100, "mean": 301.0}, "solved": True})
        make_run(run("twin"), "b", {"result": {"episodes": 100, "mean": 301.0}, "solved": True})  # held's policy again
        make_run(run("unscored"), "c", {"result": {"episodes": 100, "mean": 310.0}})  # from before the verdict
        make_run(run("nofile"), "d", None)
        make_run(run("portmiss"), "e", {"result": {"episodes": 100, "mean": 304.0}, "solved": True},
                 ours_mean=300.2, ours_solved=False)  # wl train's verdict: not solved

        with contextlib.redirect_stderr(io.StringIO()) as err:
            todo = gait_speed_table.stored_policies([run("short"), run("held"), run("twin")])
        assert [os.path.basename(r) for r, _, _, _ in todo] == ["short", "held"], todo
        assert [test["solved"] for _, _, test, _ in todo] == [False, True], todo
        assert "twin: the same policy as a run above, left out" in err.getvalue(), err.getvalue()
        assert todo[0][3] == {"hip_limit_penalty": 0.05}, todo[0][3]
        # A score without a verdict, and a run given by name without its files, are refused by name.
        msg = refused(gait_speed_table.stored_policies, [run("unscored")])
        assert "unscored/gymnasium.json" in msg and '"solved"' in msg, msg
        msg = refused(gait_speed_table.stored_policies, [run("nofile")])
        assert "nofile: needs best-policy.json and gymnasium.json" in msg, msg

        r = solve_runs.read_run(run("short"))
        assert r["ours_ok"] and not r["gym_ok"], r
        assert "unscored/gymnasium.json" in refused(solve_runs.read_run, run("unscored"))

        rows = stop_margin_table.stops([run("short"), run("held"), run("portmiss"), run("nofile")])
        assert [(r["port_missed"], r["gymnasium_missed"]) for r in rows] == [(False, True), (False, False), (True, False)], rows
        assert [r["test_gymnasium"] for r in rows] == [309.0, 301.0, 304.0], rows

        # A table lands whole in OUT/table.md (OUT made), and the first `shown` lines are printed.
        out = os.path.join(t, "tables", "x")
        with contextlib.redirect_stdout(io.StringIO()) as printed:
            table_io.write_table(out, ["| a |", "|---|", "| 1 |"], shown=2)
        assert open(os.path.join(out, "table.md"), encoding="utf-8").read() == "| a |\n|---|\n| 1 |\n"
        assert printed.getvalue() == "| a |\n|---|\n", printed.getvalue()
    print("tables: ok")


if __name__ == "__main__":
    main()
