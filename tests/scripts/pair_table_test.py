"""scripts/pair_table.py: two arms on the same seeds set side by side, their counts, the discordant
pairs with their exact McNemar p, and its refusals (stdlib only: `python3 tests/scripts/pair_table_test.py`)."""

import os
import subprocess
import sys
import tempfile

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..")
sys.path.insert(0, os.path.join(ROOT, "scripts"))
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import pair_table  # noqa: E402
from solve_runs_test import make_run  # noqa: E402


def table(*args):
    return subprocess.run([sys.executable, os.path.join(ROOT, "scripts", "pair_table.py"), *args],
                          capture_output=True, text=True)


def main():
    # McNemar, exact: 5 against 0 discordant pairs is p = 2/32; equal counts are p = 1.
    assert abs(pair_table.mcnemar(5, 0) - 0.0625) < 1e-12 and pair_table.mcnemar(0, 5) == pair_table.mcnemar(5, 0)
    assert pair_table.mcnemar(3, 3) == 1.0 and pair_table.mcnemar(0, 0) == 1.0
    with tempfile.TemporaryDirectory() as t:
        arm, control = os.path.join(t, "arm"), os.path.join(t, "control")
        make_run(arm, 1, 80.0, 305.0, 302.0)        # held in time
        make_run(control, 1, 150.0, 310.0, 310.0)   # held, late
        make_run(arm, 2, None, 299.0, 250.0)        # no stop
        make_run(control, 2, 60.0, 306.0, 305.0)    # held in time
        make_run(arm, 3, 70.0, 305.0, 299.9)        # stopped, missed Gymnasium's block
        make_run(control, 3, 90.0, 303.0, 301.0)    # held in time
        o = table(arm, control, "--arm", "fast anneal", "--control", "preset")
        assert o.returncode == 0, o.stderr
        lines = o.stdout.splitlines()
        assert lines[0].startswith("| seed | fast anneal: stop (env steps, wall-clock) |") and "| preset: stop |" in lines[0], lines
        assert lines[2] == "| 1 | 1,000,000, 80.0 s | **305.0 / 302.0** | 1,000,000, 150.0 s | **310.0 / 310.0** |", lines
        assert lines[3] == "| 2 | no stop | – | 1,000,000, 60.0 s | **306.0 / 305.0** |", lines
        assert lines[4] == "| 3 | 1,000,000, 70.0 s | 305.0 / 299.9 | 1,000,000, 90.0 s | **303.0 / 301.0** |", lines
        assert lines[5].startswith("fast anneal: held both test blocks on 1 of 3 (") and ", within 120 s on 1 (" in lines[5], lines
        assert lines[6].startswith("preset: held both test blocks on 3 of 3 (") and ", within 120 s on 2 (" in lines[6], lines
        assert lines[7] == "held within 120 s by one arm only: fast anneal [1], preset [2, 3] (exact McNemar p = 1.00)", lines
        # Seed 1 held both blocks in both arms (the arm's past 120 s no matter), 2 and 3 only in the preset.
        assert lines[8] == "held both test blocks by one arm only: fast anneal none, preset [2, 3] (exact McNemar p = 0.50)", lines
        # A second block in other folders pools in by a comma-separated list.
        arm2, control2 = os.path.join(t, "arm2"), os.path.join(t, "control2")
        make_run(arm2, 4, 50.0, 308.0, 306.0)
        make_run(control2, 4, 100.0, 298.0, 301.0)
        o = table(f"{arm},{arm2}", f"{control},{control2}")
        assert o.returncode == 0, o.stderr
        lines = o.stdout.splitlines()
        assert lines[6].startswith("the arm: held both test blocks on 2 of 4 ("), lines
        assert lines[8] == "held within 120 s by one arm only: the arm [1, 4], the control [2, 3] (exact McNemar p = 1.00)", lines
        # Arms on different seeds are refused, naming the seeds in one only.
        make_run(control, 4, 60.0, 306.0, 305.0)
        o = table(arm, control)
        assert o.returncode != 0 and "different seeds (4 in one only)" in o.stderr, o.stderr
        # The same seed in two pooled folders is refused too.
        o = table(f"{arm},{arm2}", f"{control},{control2}")
        assert o.returncode != 0 and "seed 4 is in both" in o.stderr, o.stderr
        o = table(arm)
        assert o.returncode != 0 and "usage" in o.stderr, o.stderr
        o = table(arm, control, "--bogus")
        assert o.returncode != 0 and "unknown flag --bogus" in o.stderr, o.stderr
    print("pair_table_test: ok")


if __name__ == "__main__":
    main()
