"""What every scripts/*_table.py does the same way with its output: the markdown table written to
OUT/table.md and printed, and a quiet end when the printout is piped to `head`."""

import os
import signal


def quiet_pipe():
    """Restores SIGPIPE's default action, so `SCRIPT ... | head` ends without a BrokenPipeError."""
    signal.signal(signal.SIGPIPE, signal.SIG_DFL)


def write_table(out, lines, shown=None):
    """Writes `lines` as OUT/table.md (OUT is made if missing) and prints the first `shown` of
    them (all of them by default)."""
    os.makedirs(out, exist_ok=True)
    with open(os.path.join(out, "table.md"), "w", encoding="utf-8") as f:
        f.write("\n".join(lines) + "\n")
    print("\n".join(lines if shown is None else lines[:shown]))
