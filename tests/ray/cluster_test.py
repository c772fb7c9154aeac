#!/usr/bin/env python3
"""scripts/ray_sweep.py on a real Ray cluster of two nodes on this machine (issue 17 §3).

    bash scripts/ray.sh tests/ray/cluster_test.py target/debug/walker-lab

1. A head node and a worker node, each `ray start` in its own processes with one CPU, on a free
   port with a token of their own; at the end only this cluster's processes are stopped (not
   `ray stop`, which would end every Ray on the machine).
2. A tiny plan (PPO `paper`, λ 0.9 and 0.95 × 2 seeds × 2 iterations) runs through
   ray_sweep.py; every run's policies, metrics and result are the same bits as the same plan run
   locally by `walker-lab sweep` (timings aside); the sweep command then renders from the
   collected runs, reusing all four; a second ray_sweep.py has nothing to run. The same plan with
   `--shared`, one run's walker-lab killed: that run is reported failed by name, the others
   finish; run again, only it runs; all four are the local bits.
3. A plan of two longer runs, one per node: once the worker node's run has sent a checkpoint,
   the worker node is killed (its raylet and workers, SIGKILL). The plan still completes: that
   run is submitted again, goes to the head node, continues from its last checkpoint, and ends with the same
   bits as the uninterrupted local run.
4. The same plan on the head node alone, the driver killed part-way: the runs went one at a time
   (no task lends its CPU to another), and ray_sweep.py run again continues the one that had
   started from the checkpoints it had written into its directory, to the same bits.

Prints the figures the README's *Scaling out* gives: the tiny plan's wall-clock locally and on
the cluster, the overhead per task, and the node-kill run's times.
"""

import json
import os
import re
import secrets
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
SWEEP = os.path.join(ROOT, "scripts", "ray_sweep.py")
RAY = os.path.join(os.path.dirname(sys.executable), "ray")

TINY = ["sweep", "--algo", "ppo", "--preset", "paper", "--values", "0.9,0.95", "--seeds", "2",
        "--iterations", "2", "--eval-every", "1", "--eval-episodes", "2"]
# Two runs long enough to be killed part-way, checkpointing every 3 iterations.
LONG = ["sweep", "--algo", "ppo", "--preset", "paper", "--values", "0.9,0.95", "--seeds", "1",
        "--iterations", "24", "--eval-every", "8", "--eval-episodes", "2", "--checkpoint-every", "3"]


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def run(cmd, env=None, check=True):
    p = subprocess.run(cmd, capture_output=True, text=True, env=env)
    if check and p.returncode != 0:
        sys.exit(f"FAIL: {' '.join(cmd)} exited {p.returncode}\n{p.stdout[-3000:]}\n{p.stderr[-3000:]}")
    return p


def timeless(value):
    """A JSON value without its timings (keys naming seconds or a rate), which differ run to run."""
    if isinstance(value, dict):
        return {k: timeless(v) for k, v in value.items() if "second" not in k and k not in ("sps", "wall_time", "timings")}
    if isinstance(value, list):
        return [timeless(v) for v in value]
    return value


def same_run(a, b, what):
    """Two run directories hold the same bits, timings aside."""
    for name in ("policy.json", "best-policy.json"):
        with open(os.path.join(a, name), "rb") as f, open(os.path.join(b, name), "rb") as g:
            if f.read() != g.read():
                sys.exit(f"FAIL: {what}: {name} differs between {a} and {b}")
    with open(os.path.join(a, "metrics.jsonl")) as f, open(os.path.join(b, "metrics.jsonl")) as g:
        ma = [timeless(json.loads(x)) for x in f]
        mb = [timeless(json.loads(x)) for x in g]
    if ma != mb or not ma:
        sys.exit(f"FAIL: {what}: metrics.jsonl differs between {a} and {b} ({len(ma)} and {len(mb)} lines)")
    with open(os.path.join(a, "result.json")) as f, open(os.path.join(b, "result.json")) as g:
        ra, rb = timeless(json.load(f)), timeless(json.load(g))
    if ra != rb:
        sys.exit(f"FAIL: {what}: result.json differs between {a} and {b}")


def run_dirs(root):
    out = []
    for value in sorted(os.listdir(os.path.join(root, "runs"))):
        for seed in sorted(os.listdir(os.path.join(root, "runs", value))):
            out.append(os.path.join("runs", value, seed))
    return out


class Cluster:
    """A head node and a worker node started by `ray start`, one CPU each, on the loopback."""

    def __init__(self, tmp):
        self.env = dict(os.environ)
        token = os.path.join(tmp, "auth_token")
        with open(token, "w") as f:
            f.write(secrets.token_hex(32))
        os.chmod(token, 0o600)
        # Ray 2.61 authenticates with a token by default; this cluster's is its own.
        self.env["RAY_AUTH_TOKEN_PATH"] = token
        self.env.pop("RAY_ADDRESS", None)
        self.port = free_port()
        self.address = f"127.0.0.1:{self.port}"

    def ray(self, *args, check=True):
        return run([RAY, *args], env=self.env, check=check)

    def start(self):
        common = ["--num-cpus", "1", "--node-ip-address", "127.0.0.1", "--disable-usage-stats"]
        t = time.time()
        self.ray("start", "--head", "--port", str(self.port), "--include-dashboard=false",
                 "--dashboard-agent-listen-port", str(free_port()), *common)
        self.ray("start", "--address", self.address, "--dashboard-agent-listen-port", str(free_port()), *common)
        self.started_in = time.time() - t

    def stop(self):
        """Ends this cluster's processes only (`ray stop` would end every Ray on the machine): those
        that name its GCS port, and everything under them."""
        procs = processes()
        named = [p for p, _, args in procs if p != os.getpid() and re.search(rf"(:|gcs_server_port=|--port[= ]){self.port}\b", args)]
        ours = with_descendants(procs, named)
        signal_all(ours, signal.SIGTERM)
        time.sleep(1)
        signal_all(ours, signal.SIGKILL)
        for _ in range(50):  # until they are gone (a killed process takes a moment to be reaped)
            if not any(alive(p) for p in ours):
                break
            time.sleep(0.1)

    def kill_node(self, node_id):
        """SIGKILL the node's raylet and every process under it (its workers and their children)."""
        procs = processes()
        raylets = [p for p, _, args in procs if "raylet" in args.split()[0] and f"--node_id={node_id}" in args]
        if len(raylets) != 1:
            sys.exit(f"FAIL: found {len(raylets)} raylets of node {node_id}")
        doomed = with_descendants(procs, raylets)
        signal_all(doomed, signal.SIGKILL)
        return len(doomed)


def processes():
    """Every process as (pid, parent pid, command line)."""
    ps = subprocess.run(["ps", "-eo", "pid=,ppid=,args="], capture_output=True, text=True).stdout
    rows = (line.split(None, 2) for line in ps.splitlines())
    return [(int(r[0]), int(r[1]), r[2]) for r in rows if len(r) == 3]


def with_descendants(procs, roots):
    """The pids of `roots` and of every process under them."""
    out, frontier = set(roots), list(roots)
    while frontier:
        parent = frontier.pop()
        for p, pp, _ in procs:
            if pp == parent and p not in out:
                out.add(p)
                frontier.append(p)
    return out


def signal_all(pids, sig):
    for p in pids:
        try:
            os.kill(p, sig)
        except ProcessLookupError:
            pass


def alive(pid):
    """Running, not a zombie waiting to be reaped."""
    try:
        with open(f"/proc/{pid}/status") as f:
            return "zombie" not in f.read()
    except FileNotFoundError:
        return False


def events(stdout):
    return [json.loads(line) for line in stdout.splitlines() if line.startswith("{")]


def main():
    if len(sys.argv) != 2:
        sys.exit("usage: cluster_test.py WALKER_LAB_BINARY")
    binary = os.path.abspath(sys.argv[1])
    t_all = time.time()
    tmp = tempfile.mkdtemp(prefix="wl-ray-")
    cluster = Cluster(tmp)
    try:
        local, remote = os.path.join(tmp, "local"), os.path.join(tmp, "ray")
        t = time.time()
        run([binary, *TINY, "--out", local, "--threads", "2"])
        local_seconds = time.time() - t
        run([binary, *TINY, "--out", remote, "--plan", os.path.join(remote, "plan.jsonl")])

        cluster.start()
        sweep = [sys.executable, SWEEP, "--address", cluster.address, "--bin", binary, "--json"]
        t = time.time()
        p = run([*sweep, os.path.join(remote, "plan.jsonl")], env=cluster.env)
        ray_seconds = time.time() - t
        ev = events(p.stdout)
        summary = ev[-1]
        if summary.get("ran") != 4 or summary.get("failed"):
            sys.exit(f"FAIL: the tiny plan: {summary}\n{p.stderr[-3000:]}")
        start = next(e for e in ev if e.get("event") == "start")
        nodes_used = {e["node"] for e in ev if e.get("event") == "finished"}
        if len(start["nodes"]) != 2:
            sys.exit(f"FAIL: the cluster has {len(start['nodes'])} nodes, not 2")
        task_seconds = [e["seconds"] for e in ev if e.get("event") == "finished"]
        dirs = run_dirs(local)
        if dirs != run_dirs(remote) or len(dirs) != 4:
            sys.exit(f"FAIL: runs {run_dirs(remote)} on the cluster, {dirs} locally")
        for d in dirs:
            same_run(os.path.join(local, d), os.path.join(remote, d), d)
        print(f"ok: the tiny plan's 4 runs on the cluster ({len(nodes_used)} nodes used) are the local runs' bits")

        # --address local: a Ray of the driver's own, whatever RAY_ADDRESS or the last cluster
        # started on this node say (here RAY_ADDRESS names a port nothing listens on).
        alone = os.path.join(tmp, "alone")
        run([binary, *TINY, "--out", alone, "--plan", os.path.join(alone, "plan.jsonl")])
        dead = dict(cluster.env, RAY_ADDRESS=f"127.0.0.1:{free_port()}")
        cmd = [sys.executable, SWEEP, "--address", "local", "--bin", binary, "--json", os.path.join(alone, "plan.jsonl")]
        try:  # a driver that joins a dead cluster retries for ever: give it five minutes
            p = subprocess.run(cmd, capture_output=True, text=True, env=dead, timeout=300)
        except subprocess.TimeoutExpired as e:
            sys.exit(f"FAIL: --address local still waiting after {e.timeout} s")
        if p.returncode != 0 or not events(p.stdout) or events(p.stdout)[-1].get("ran") != 4:
            sys.exit(f"FAIL: --address local: {p.stdout[-2000:]}\n{p.stderr[-3000:]}")
        for d in dirs:
            same_run(os.path.join(local, d), os.path.join(alone, d), d)
        print("ok: --address local runs the plan on a Ray of its own (RAY_ADDRESS pointing nowhere), to the local runs' bits")

        # The sweep renders from the collected runs: all four reused.
        r = run([binary, *TINY, "--out", remote])
        if r.stderr.count("(already done)") != 4:
            sys.exit(f"FAIL: rendering re-ran runs:\n{r.stderr}")
        with open(os.path.join(local, "sweep.json")) as f, open(os.path.join(remote, "sweep.json")) as g:
            if timeless(json.load(f)) != timeless(json.load(g)):
                sys.exit("FAIL: sweep.json rendered from the cluster's runs differs from the local one")
        again = run([*sweep, os.path.join(remote, "plan.jsonl")], env=cluster.env)
        if events(again.stdout)[-1].get("ran") != 0:
            sys.exit(f"FAIL: a second ray_sweep.py ran finished runs again: {again.stdout}")
        print("ok: walker-lab sweep renders from them (4 reused, sweep.json as local); a second ray_sweep.py runs nothing")

        # On the shared filesystem (both nodes are this machine), with one run's walker-lab killed
        # (as the OOM killer would): that run is reported failed by name, the others finish, and
        # ray_sweep.py run again does only that one.
        shared = os.path.join(tmp, "shared")
        run([binary, *TINY, "--out", shared, "--plan", os.path.join(shared, "plan.jsonl")])
        proc = subprocess.Popen([*sweep, "--shared", os.path.join(shared, "plan.jsonl")],
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=cluster.env)
        target = "--index 1 "
        killed_pid, deadline = None, time.time() + 60
        while killed_pid is None and proc.poll() is None and time.time() < deadline:
            for pid, _, args in processes():
                if "run-job" in args and shared in args and target in args + " ":
                    os.kill(pid, signal.SIGKILL)
                    killed_pid = pid
                    break
            time.sleep(0.05)
        out, err = proc.communicate()
        ev = events(out)
        bad = [e for e in ev if e.get("event") == "failed"]
        if killed_pid is None or proc.returncode != 1 or len(bad) != 1 or ev[-1].get("ran") != 3:
            sys.exit(f"FAIL: one killed run of the shared plan: exit {proc.returncode}, {bad}, {ev[-1:]}\n{err[-3000:]}")
        if bad[0]["name"] != "lambda=0.9/seed2" or "status -9" not in bad[0]["error"] or "failed: lambda=0.9/seed2" not in err:
            sys.exit(f"FAIL: the failed run is not reported by name with its exit status: {bad[0]}\n{err[-2000:]}")
        p = run([*sweep, "--shared", os.path.join(shared, "plan.jsonl")], env=cluster.env)
        ev = events(p.stdout)
        if ev[-1].get("ran") != 1 or ev[-1].get("failed"):
            sys.exit(f"FAIL: the shared plan run again: {ev[-1]}")
        for d in dirs:
            same_run(os.path.join(local, d), os.path.join(shared, d), d)
        print("ok: with --shared and one run's walker-lab killed, that run is reported failed by name and the others "
              "finish; run again, ray_sweep.py does only that run; all four are the local runs' bits")

        # Kill the worker node while its run is part-way.
        killref, killed = os.path.join(tmp, "killref"), os.path.join(tmp, "killed")
        t = time.time()
        run([binary, *LONG, "--out", killref, "--threads", "2"])
        long_local = time.time() - t
        run([binary, *LONG, "--out", killed, "--plan", os.path.join(killed, "plan.jsonl")])
        t = time.time()
        proc = subprocess.Popen([*sweep, "--progress-seconds", "1", "--poll-seconds", "0.5", os.path.join(killed, "plan.jsonl")],
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=cluster.env)
        driver_node, victim, out_lines = None, None, []
        for line in proc.stdout:
            out_lines.append(line)
            if not line.startswith("{"):
                continue
            e = json.loads(line)
            if e.get("event") == "start":
                driver_node = e["driver_node"]
            if victim is None and e.get("event") == "running" and e["node"] != driver_node and e["checkpoints"] >= 1:
                victim = e
                n = cluster.kill_node(e["node"])
                killed_at = time.time() - t
                print(f"killed the worker node ({n} processes) {killed_at:.1f} s in, while {e['name']} ran there "
                      f"with {e['checkpoints']} checkpoints sent")
        err = proc.stderr.read()
        proc.wait()
        kill_seconds = time.time() - t
        if proc.returncode != 0:
            sys.exit(f"FAIL: the plan did not complete after the node was killed (exit {proc.returncode}):\n{err[-4000:]}")
        if victim is None:
            sys.exit(f"FAIL: no run on the worker node sent a checkpoint before finishing:\n{''.join(out_lines)}\n{err[-3000:]}")
        ev = events("".join(out_lines))
        fin = {e["name"]: e for e in ev if e.get("event") == "finished"}
        again = fin.get(victim["name"])
        if again is None or not again["resumed"] or again["node"] == victim["node"]:
            sys.exit(f"FAIL: {victim['name']} was not resumed elsewhere from its checkpoint: {again}\n{err[-3000:]}")
        if ev[-1].get("ran") != 2 or ev[-1].get("failed"):
            sys.exit(f"FAIL: the node-kill plan: {ev[-1]}")
        for d in run_dirs(killref):
            same_run(os.path.join(killref, d), os.path.join(killed, d), d)
        print(f"ok: the plan completed; {victim['name']} resumed on the head node from its checkpoint, "
              "and both runs are the uninterrupted local runs' bits")

        # The driver's own seconds run from its first submission to the last result; before them
        # it checks the plan, connects and uploads the binary. Per task, what Ray adds around the
        # walker-lab process (scheduling, the worker's start, packing and unpacking) is the
        # driver's seconds on 2 CPUs less the processes' own, shared among the 4 tasks.
        driving = summary["seconds"]
        # Kill the driver part-way, on the head node alone now (one CPU): the runs went one at a
        # time (a task never gives its CPU to another), and ray_sweep.py run again continues the
        # one that had started from the checkpoints the driver had written into its directory.
        driverless = os.path.join(tmp, "driverless")
        run([binary, *LONG, "--out", driverless, "--plan", os.path.join(driverless, "plan.jsonl")])
        proc = subprocess.Popen([*sweep, "--progress-seconds", "1", "--poll-seconds", "0.5", os.path.join(driverless, "plan.jsonl")],
                                stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True, env=cluster.env)
        most_running, sent = 0, 0
        for line in proc.stdout:
            if line.startswith("{"):
                e = json.loads(line)
                if e.get("event") == "progress":
                    most_running = max(most_running, e["running"])
                if e.get("event") == "running" and e["checkpoints"] >= 2:
                    sent = e["checkpoints"]
                    proc.kill()
                    break
        proc.wait()
        if most_running > 1:
            sys.exit(f"FAIL: {most_running} runs at once on a cluster of one CPU")
        status = run([binary, "run-job", os.path.join(driverless, "plan.jsonl"), "--status"]).stdout
        if "1 checkpointed, 1 new" not in status:
            sys.exit(f"FAIL: after the driver was killed, not one run checkpointed and one new:\n{status}")
        p = run([*sweep, os.path.join(driverless, "plan.jsonl")], env=cluster.env)
        ev = events(p.stdout)
        resumed = [e for e in ev if e.get("event") == "finished" and e["resumed"]]
        if ev[-1].get("ran") != 2 or len(resumed) != 1:
            sys.exit(f"FAIL: ray_sweep.py after its driver was killed: {ev[-1]}, {len(resumed)} resumed\n{p.stderr[-3000:]}")
        for d in run_dirs(killref):
            same_run(os.path.join(killref, d), os.path.join(driverless, d), d)
        print(f"ok: with the driver killed part-way (one run at a time on the one CPU left, {sent} checkpoints sent), "
              "ray_sweep.py run again resumes that run from the checkpoints it had kept, and both are the local runs' bits")

        per_task = (driving * 2 - sum(task_seconds)) / 4
        print(f"figures: cluster start {cluster.started_in:.1f} s (2 nodes, 1 CPU each); the tiny plan (4 runs): "
              f"locally (walker-lab sweep --threads 2) {local_seconds:.1f} s, on the cluster {ray_seconds:.1f} s "
              f"({ray_seconds - driving:.1f} s to check the plan, connect and upload the binary, then {driving:.1f} s "
              f"for the runs: {4 / driving * 60:.0f} runs a minute; each run's walker-lab {min(task_seconds):.1f}-"
              f"{max(task_seconds):.1f} s on its worker, and {per_task:.1f} s of Ray around it per task); "
              f"the long plan (2 runs) locally {long_local:.1f} s, on the cluster with the worker node killed {kill_seconds:.1f} s")
        print(f"ray cluster test passed in {time.time() - t_all:.0f} s")
    finally:
        cluster.stop()
        shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    main()
