#!/usr/bin/env python3
"""The preset search's evidence table (issue 16 §3, docs/LEARNING.md *Less compute per solve*).

Reads the run directories that `bash scripts/solve_bench.sh ... --set JSON --name NAME` wrote
(each with summary.json, run.json, and gymnasium.json when Gymnasium scored its best policy;
runs whose run.json names another evaluation rule than the bound, --eval-stop likely, are a variant of their own;
metrics.jsonl or last-metrics.json for the final entropy) and prints one markdown row per variant:
how many seeds solved on the selection seeds in our port and in both envs, the solving runs'
env steps, the multiply-adds per env step of the variant's networks and to its median solve,
and each seed's best score in both envs.

    python3 scripts/search_table.py DIR            # the table
    python3 scripts/search_table.py DIR --keep OUT  # and copy each run's small files to OUT

Multiply-adds per env step count the networks' dense layers only: acting is one forward pass of
the actor and of the critic per env step; an update is a forward and a backward pass (twice a
forward's work) of both per sample, once for A2C and `epochs` times for PPO.
"""
import json
import os
import shutil
import statistics
import sys

from table_io import quiet_pipe


def dense_macs(net, inputs, outputs):
    dims = [inputs] + list(net["hidden"]) + [outputs]
    return sum(a * b for a, b in zip(dims, dims[1:]))


def macs_per_step(algo, cfg):
    forward = dense_macs(cfg["actor"], 24, 4) + dense_macs(cfg["critic"], 24, 1)
    passes = 1 if algo == "a2c" else cfg["epochs"]
    return forward * (1 + 3 * passes)


def last_metrics(run):
    kept = os.path.join(run, "last-metrics.json")
    if os.path.exists(kept):
        return json.load(open(kept))
    line = None
    path = os.path.join(run, "metrics.jsonl")
    if os.path.exists(path):
        with open(path) as f:
            for line in f:
                pass
    return json.loads(line) if line else {}


def read(run):
    s = json.load(open(os.path.join(run, "summary.json")))
    r = json.load(open(os.path.join(run, "run.json")))
    g = None
    gp = os.path.join(run, "gymnasium.json")
    if os.path.exists(gp) and os.path.getsize(gp) > 0:
        g = json.load(open(gp))
    best = (s.get("best") or {}).get("eval") or {}
    return {
        "seed": s["seed"],
        "algo": s["algo"],
        "config": r["config"],
        "solved": bool(s.get("stopped_solved")),
        "steps": s["env_steps"],
        "port": best.get("mean"),
        "gym": g["result"]["mean"] if g else None,
        "gym_solved": bool(g and g.get("solved")),
        "entropy": last_metrics(run).get("entropy"),
        # How its evaluations gave up (`wl train --eval-stop`), from run.json's options; runs
        # written before run.json kept them say nothing (they are named by --name instead).
        "eval_stop": (r.get("options") or {}).get("eval_stop", "bound") if "options" in r else None,
    }


def main():
    args = sys.argv[1:]
    if not args or args[0].startswith("-"):
        sys.exit("usage: search_table.py DIR [--keep OUT]")
    root, keep = args[0], None
    if "--keep" in args:
        keep = args[args.index("--keep") + 1]
    variants = {}
    for d in sorted(os.listdir(root)):
        run = os.path.join(root, d)
        if not os.path.isfile(os.path.join(run, "summary.json")):
            continue
        name, one = d.rsplit("-", 1)[0], read(run)
        # Runs under another evaluation rule are another variant, whatever their directory says.
        if one["eval_stop"] not in (None, "bound"):
            name += f" (--eval-stop {one['eval_stop']})"
        variants.setdefault(name, []).append(one)
        if keep:
            out = os.path.join(keep, d)
            os.makedirs(out, exist_ok=True)
            for f in ("summary.json", "run.json", "gymnasium.json"):
                if os.path.exists(os.path.join(run, f)):
                    shutil.copy(os.path.join(run, f), out)
            with open(os.path.join(out, "last-metrics.json"), "w") as f:
                json.dump(last_metrics(run), f)
    def fmt(x, spec=".1f"):
        return "–" if x is None else format(x, spec)

    def join(xs):
        return ", ".join(xs) or "–"

    print("| variant | seeds | solved in our port | and in Gymnasium too | solving runs' env steps | MACs per env step | GMACs to the median solve | best score, our port | best score, Gymnasium | entropy at the end |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for name, runs in variants.items():
        runs.sort(key=lambda r: r["seed"])
        per_step = macs_per_step(runs[0]["algo"], runs[0]["config"])
        solved = [r for r in runs if r["solved"]]
        both = [r for r in solved if r["gym_solved"]]
        median = statistics.median([r["steps"] for r in solved]) if solved else None
        cells = [
            name,
            join(str(r["seed"]) for r in runs),
            f"{len(solved)} of {len(runs)}",
            str(len(both)),
            join(fmt(r["steps"] / 1e6, ".2f") + "M" for r in solved),
            f"{per_step:,}",
            fmt(None if median is None else median * per_step / 1e9, ".0f"),
            join(fmt(r["port"]) for r in runs),
            join(fmt(r["gym"]) for r in runs),
            join(fmt(r["entropy"], ".2f") for r in runs),
        ]
        print("| " + " | ".join(cells) + " |")
    # What a gait's final entropy says about its transfer: of the runs whose best policy walks in
    # our port (≥ 250), how many lost at most 16 points in Gymnasium's env, by the final entropy.
    walking = [r for runs in variants.values() for r in runs if r["port"] is not None and r["port"] >= 250 and r["gym"] is not None and r["entropy"] is not None]
    for label, keep in (("≥ 1.5", lambda e: e >= 1.5), ("< 1.5", lambda e: e < 1.5)):
        xs = [r["port"] - r["gym"] for r in walking if keep(r["entropy"])]
        if xs:
            print(f"entropy at the end {label}: {sum(x <= 16 for x in xs)} of {len(xs)} walking gaits lost at most 16 points "
                  f"in Gymnasium (median loss {statistics.median(xs):.1f})")

if __name__ == "__main__":
    quiet_pipe()
    main()
