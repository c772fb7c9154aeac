#!/usr/bin/env python3
"""Runs a Walker Lab plan (`walker-lab sweep --plan FILE`, `walker-lab report --plan FILE`) on a
Ray cluster: each unfinished run is one Ray task that runs `walker-lab run-job` on a worker.

    bash scripts/ray.sh scripts/ray_sweep.py PLAN [--address HOST:PORT] [--bin PATH]

- The binary reaches the workers in Ray's runtime environment (a working dir holding it and the
  plan), so the cluster's nodes need only Python with the same Ray (a homogeneous Linux x86-64
  cluster: the binary is built for the driver's machine).
- Without a shared filesystem (the default) a task runs into a scratch directory on its node and
  returns the run's directory packed; the driver unpacks it where a local run would have left
  it (the run's `out` below the plan's directory). While a run goes, each checkpoint it writes
  is sent to a small actor beside the driver, so a task retried after its node died continues
  from the last checkpoint; the driver also writes it into the run's directory, so that if the
  driver itself stops, running it again continues the runs from there. With `--shared`, the plan's directory is on a filesystem every node
  mounts at the same path: tasks write there directly and resume from what is there.
- A run already finished (the same settings; `walker-lab run-job PLAN --status`) is not run
  again, and one the driver holds a checkpoint of continues from it, as local sweeps do.
- A run that fails is reported by name with the end of its stderr; the others go on; the exit
  status is then 1. A task whose node or worker dies is submitted again (`--max-retries`, by the
  driver, with the run's last checkpoint).
- Afterwards the same `walker-lab sweep ...` or `walker-lab report ...` command, run without
  `--plan`, renders from the collected runs exactly as from a local run.

Progress goes to stderr: runs finished / running / waiting / failed, with an ETA; `--json`
prints one JSON object per event on stdout, the summary last.
"""

import argparse
import io
import json
import os
import shutil
import subprocess
import sys
import tarfile
import tempfile
import time

import ray
from ray.util.scheduling_strategies import NodeAffinitySchedulingStrategy

CHECKPOINT = "checkpoint.json"
STDERR_TAIL = 4000


def pack(run_dir):
    """The run's directory as a .tar.gz, its checkpoint first: a run's other files only grow
    between checkpoints, so read after it they hold at least what the checkpoint marks."""
    names = sorted(os.listdir(run_dir), key=lambda n: (n != CHECKPOINT, n))
    buf = io.BytesIO()
    with tarfile.open(fileobj=buf, mode="w:gz") as tar:
        for name in names:
            path = os.path.join(run_dir, name)
            if os.path.isfile(path) and not name.endswith(".tmp"):
                with open(path, "rb") as f:
                    data = f.read()
                info = tarfile.TarInfo(name)
                info.size = len(data)
                info.mtime = int(os.path.getmtime(path))
                tar.addfile(info, io.BytesIO(data))
    return buf.getvalue()


def unpack(data, run_dir):
    """Writes a packed run directory to `run_dir`, replacing what was there whole."""
    parent = os.path.dirname(os.path.abspath(run_dir))
    os.makedirs(parent, exist_ok=True)
    staging = tempfile.mkdtemp(prefix=".incoming-", dir=parent)
    with tarfile.open(fileobj=io.BytesIO(data), mode="r:gz") as tar:
        for member in tar.getmembers():
            if not member.isfile() or os.path.basename(member.name) != member.name:
                raise ValueError(f"a packed run holds {member.name!r}, not a plain file")
            with open(os.path.join(staging, member.name), "wb") as f:
                f.write(tar.extractfile(member).read())
    old = None
    if os.path.exists(run_dir):
        old = run_dir.rstrip("/") + ".old-" + str(os.getpid())
        os.rename(run_dir, old)
    os.rename(staging, run_dir)
    if old:
        shutil.rmtree(old)


@ray.remote(num_cpus=0)
class Coordinator:
    """Beside the driver: the last checkpoint of each running run, and who runs what."""

    def __init__(self):
        self.packs = {}
        self.checkpoints = {}
        self.started = {}
        self.ended = set()

    def store(self, index, data):
        self.packs[index] = data
        self.checkpoints[index] = self.checkpoints.get(index, 0) + 1

    def latest(self, index):
        return self.packs.get(index)

    def start(self, index, node):
        self.started[index] = (node, time.time())
        self.ended.discard(index)

    def end(self, index):
        self.ended.add(index)

    def status(self):
        return {i: {"node": n, "since": t, "checkpoints": self.checkpoints.get(i, 0)}
                for i, (n, t) in self.started.items() if i not in self.ended}

    def forget(self, index):
        self.packs.pop(index, None)


def die_with_parent():
    """In the child: SIGKILL when the task's worker process dies (a node lost mid-run)."""
    try:
        import ctypes
        import signal

        ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG
    except OSError:
        pass


def run_one(index, out, threads, shared_plan, coordinator, poll_seconds, earlier):
    """One planned run on this worker, continued from `earlier` (a packed checkpointed run
    directory) if given; returns its directory packed (none with a shared plan). It never waits
    on Ray (`ray.get`): a task blocked there gives up its CPU, and another run would start on it."""
    node = ray.get_runtime_context().get_node_id()
    coordinator.start.remote(index, node)
    binary = os.path.abspath("walker-lab")
    scratch = tempfile.mkdtemp(prefix="walker-lab-run-")
    try:
        if shared_plan:
            run_dir = None
            cmd = [binary, "run-job", shared_plan, "--index", str(index), "--threads", str(threads)]
        else:
            run_dir = os.path.join(scratch, "root", out)
            if earlier:
                unpack(earlier, run_dir)
            cmd = [binary, "run-job", os.path.abspath("plan.jsonl"), "--index", str(index),
                   "--out-root", os.path.join(scratch, "root"), "--threads", str(threads)]
        started = time.time()
        err_path = os.path.join(scratch, "stderr.txt")
        with open(err_path, "wb") as err:
            proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=err, preexec_fn=die_with_parent)
            seen = None
            while proc.poll() is None:
                time.sleep(poll_seconds)
                if run_dir is None:
                    continue
                try:
                    stamp = os.stat(os.path.join(run_dir, CHECKPOINT)).st_mtime_ns
                except FileNotFoundError:
                    continue
                if stamp != seen:
                    seen = stamp
                    coordinator.store.remote(index, pack(run_dir))
        with open(err_path, "rb") as f:
            stderr = f.read().decode("utf-8", "replace")
        if proc.returncode != 0:
            raise RuntimeError(f"walker-lab exited with status {proc.returncode}; its stderr ends:\n{stderr[-STDERR_TAIL:]}")
        return {
            "index": index,
            "node": node,
            "seconds": time.time() - started,
            "resumed": "resuming from its checkpoint" in stderr,
            "pack": pack(run_dir) if run_dir else None,
        }
    finally:
        coordinator.end.remote(index)
        shutil.rmtree(scratch, ignore_errors=True)


def status(binary, plan, root):
    """`walker-lab run-job PLAN --status --json`: each run's state, and the plan checked."""
    cmd = [binary, "run-job", plan, "--status", "--json"]
    if root:
        cmd += ["--out-root", root]
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode != 0:
        sys.exit(f"ray_sweep: {' '.join(cmd)} failed:\n{p.stderr.strip()}")
    return [json.loads(line) for line in p.stdout.splitlines() if '"index"' in line]


def minutes(seconds):
    seconds = int(round(seconds))
    return f"{seconds // 60}m{seconds % 60:02d}s"


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("plan", help="the plan file (walker-lab sweep/report --plan)")
    ap.add_argument("--address", default=os.environ.get("RAY_ADDRESS", "auto"),
                    help="the cluster's head, HOST:PORT (default: $RAY_ADDRESS, else auto: the cluster on this node); 'local' starts Ray in this process")
    ap.add_argument("--bin", default="target/release/walker-lab", help="the walker-lab binary the workers run (default: %(default)s)")
    ap.add_argument("--cpus-per-run", type=int, default=1, help="CPUs each run reserves, and its threads (same bits for any number; default 1)")
    ap.add_argument("--max-retries", type=int, default=3, help="how often a run whose task is lost (its worker or node died) is submitted again, from its last checkpoint (default 3)")
    ap.add_argument("--shared", action="store_true", help="the plan's directory is on a filesystem every node mounts at the same path")
    ap.add_argument("--progress-seconds", type=float, default=10.0, help="a progress line at least this often (default 10)")
    ap.add_argument("--poll-seconds", type=float, default=1.0, help="how often a task looks for a new checkpoint to send (default 1)")
    ap.add_argument("--json", action="store_true", help="one JSON object per event on stdout, the summary last")
    a = ap.parse_args()

    if a.cpus_per_run < 1:
        sys.exit(f"ray_sweep: --cpus-per-run {a.cpus_per_run}: give at least 1")
    if a.max_retries < 0:
        sys.exit(f"ray_sweep: --max-retries {a.max_retries}: give 0 or more")
    for flag, value in (("--progress-seconds", a.progress_seconds), ("--poll-seconds", a.poll_seconds)):
        if not value > 0:
            sys.exit(f"ray_sweep: {flag} {value}: give a positive number of seconds")
    binary = os.path.abspath(a.bin)
    if not os.access(binary, os.X_OK):
        sys.exit(f"ray_sweep: --bin {a.bin}: no such executable (cargo build --release builds target/release/walker-lab)")
    plan = os.path.abspath(a.plan)
    if not os.path.isfile(plan):
        sys.exit(f"ray_sweep: {a.plan}: no such plan file (walker-lab sweep ... --plan FILE writes one)")
    root = os.path.dirname(plan)
    runs = status(binary, plan, None)
    todo = [r for r in runs if r["state"] != "finished"]

    def say(event, text):
        if a.json:
            print(json.dumps(event), flush=True)
        print(f"[ray_sweep] {text}", file=sys.stderr, flush=True)

    if not todo:
        say({"summary": "ray-sweep", "runs": len(runs), "finished": len(runs), "ran": 0, "failed": []},
            f"all {len(runs)} runs of {a.plan} are finished; nothing to run")
        return 0

    staging = tempfile.mkdtemp(prefix="walker-lab-ray-")
    shutil.copy2(binary, os.path.join(staging, "walker-lab"))
    shutil.copy2(plan, os.path.join(staging, "plan.jsonl"))
    init = {"runtime_env": {"working_dir": staging}, "log_to_driver": False}
    try:
        if a.address == "local":
            # "local" asks Ray for a new cluster in this process explicitly: without an address
            # it would join the last cluster started on this node (/tmp/ray/ray_current_cluster),
            # even a dead one.
            ray.init(address="local", **init)
        else:
            ray.init(address=a.address, **init)
    except Exception as e:  # no cluster there, or its token refused
        shutil.rmtree(staging, ignore_errors=True)
        sys.exit(f"ray_sweep: --address {a.address}: cannot connect to a Ray cluster there: {e}")
    here = ray.get_runtime_context().get_node_id()
    nodes = [n for n in ray.nodes() if n["Alive"]]
    cpus = int(ray.cluster_resources().get("CPU", 0))
    if cpus < a.cpus_per_run:
        sys.exit(f"ray_sweep: --cpus-per-run {a.cpus_per_run}: the cluster has {cpus} CPUs")
    slots = cpus // a.cpus_per_run
    say({"event": "start", "runs": len(runs), "to_run": len(todo), "nodes": [n["NodeID"] for n in nodes], "driver_node": here, "cpus": cpus},
        f"{len(todo)} of {len(runs)} runs to do on {len(nodes)} nodes ({cpus} CPUs, {a.cpus_per_run} per run); the driver is on node {here}")

    coordinator = Coordinator.options(scheduling_strategy=NodeAffinitySchedulingStrategy(node_id=here, soft=False)).remote()
    # Retries are the driver's, not Ray's own: a retried task must start from the run's latest
    # checkpoint, which Ray's retry (the same arguments again) would not hand it.
    task = ray.remote(run_one).options(num_cpus=a.cpus_per_run, max_retries=0)
    shared_plan = plan if a.shared else None
    refs = {}

    def submit(r, attempt, earlier):
        out = os.path.relpath(r["out"], root)
        ref = task.remote(r["index"], out, a.cpus_per_run, shared_plan, coordinator, a.poll_seconds, earlier)
        refs[ref] = (r, attempt)

    for r in todo:
        # A run checkpointed here (an interrupted local or earlier sweep) continues from it.
        submit(r, 0, pack(r["out"]) if r["state"] == "checkpointed" and not a.shared else None)
    t0 = time.time()
    done, failed, durations, announced, saved = [], [], [], {}, {}
    out_of = {r["index"]: r["out"] for r in todo}

    def progress():
        st = ray.get(coordinator.status.remote())
        finished_ix = {r["index"] for r in done} | {r["index"] for r, _ in failed}
        running = [i for i in st if i not in finished_ix]
        for i in running:
            # Each new checkpoint is kept on the driver's disk too, where a local run keeps its
            # own: if the driver stops, ray_sweep.py run again continues the run from it.
            if not a.shared and st[i]["checkpoints"] > saved.get(i, 0):
                data = ray.get(coordinator.latest.remote(i))
                if data:
                    unpack(data, out_of[i])
                saved[i] = st[i]["checkpoints"]
            key = (i, st[i]["node"], st[i]["checkpoints"])
            if announced.get(i) != key:
                announced[i] = key
                name = next(r["name"] for r in todo if r["index"] == i)
                say({"event": "running", "index": i, "name": name, "node": st[i]["node"], "checkpoints": st[i]["checkpoints"]},
                    f"{name}: running on node {st[i]['node']}, {st[i]['checkpoints']} checkpoints received")
        left = len(todo) - len(done) - len(failed)
        waiting = left - len(running)
        eta = "–"
        if durations:
            eta = minutes(sum(durations) / len(durations) * left / slots)
        say({"event": "progress", "finished": len(done), "running": len(running), "waiting": waiting, "failed": len(failed), "elapsed": time.time() - t0},
            f"{len(done)}/{len(todo)} finished, {len(running)} running, {waiting} waiting, {len(failed)} failed; {minutes(time.time() - t0)} so far, ETA {eta}")

    last = 0.0
    while refs:
        ready, _ = ray.wait(list(refs), num_returns=1, timeout=min(a.progress_seconds, 2.0))
        for ref in ready:
            r, attempt = refs.pop(ref)
            try:
                got = ray.get(ref)
            except ray.exceptions.RayTaskError as e:  # the run failed: walker-lab's stderr
                cause = getattr(e, "cause", None) or e
                failed.append((r, str(cause)))
                say({"event": "failed", "index": r["index"], "name": r["name"], "error": str(cause)},
                    f"FAILED {r['name']}: {cause}")
                continue
            except ray.exceptions.RayError as e:  # its worker or node died: again, from its last checkpoint
                if attempt < a.max_retries:
                    earlier = None if a.shared else ray.get(coordinator.latest.remote(r["index"]))
                    coordinator.end.remote(r["index"])
                    submit(r, attempt + 1, earlier)
                    say({"event": "retry", "index": r["index"], "name": r["name"], "attempt": attempt + 1, "error": type(e).__name__},
                        f"{r['name']}: its task was lost ({type(e).__name__}); retry {attempt + 1} of {a.max_retries}"
                        + (", from its last checkpoint" if earlier or a.shared else ""))
                    continue
                cause = f"its task was lost {attempt + 1} times, the last: {type(e).__name__}: {e}"
                failed.append((r, cause))
                say({"event": "failed", "index": r["index"], "name": r["name"], "error": str(cause)},
                    f"FAILED {r['name']}: {cause}")
                continue
            if got["pack"] is not None:
                unpack(got["pack"], r["out"])
            ray.get(coordinator.forget.remote(r["index"]))
            durations.append(got["seconds"])
            done.append(r)
            how = ", resumed from its last checkpoint" if got["resumed"] else ""
            say({"event": "finished", "index": r["index"], "name": r["name"], "node": got["node"], "seconds": got["seconds"], "resumed": got["resumed"]},
                f"{r['name']}: finished on node {got['node']} in {got['seconds']:.1f} s{how}")
        if ready or time.time() - last >= a.progress_seconds:
            progress()
            last = time.time()
    shutil.rmtree(staging, ignore_errors=True)
    wall = time.time() - t0
    say({"summary": "ray-sweep", "runs": len(runs), "ran": len(done), "failed": [r["name"] for r, _ in failed], "seconds": wall},
        f"{len(done)} runs finished in {minutes(wall)}, {len(failed)} failed"
        + ("" if failed else f"; render with the command that wrote {a.plan}, without --plan"))
    for r, why in failed:
        print(f"[ray_sweep] failed: {r['name']} (index {r['index']}): {why}", file=sys.stderr)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
