#!/usr/bin/env python3
"""The README's speed and size figures: collected from one run of the benchmarks, and rendered.

    python3 scripts/figures.py collect RAW.jsonl docs/figures.json   # adds the host, commit, date
    python3 scripts/figures.py render docs/figures.json README.md    # rewrites the Speed tables
    python3 scripts/figures.py check docs/figures.json README.md     # exit 1 if they differ

`scripts/figures.sh` runs the benchmarks and both steps. The README's tables sit between
`<!-- figures:begin -->` and `<!-- figures:end -->` and are never edited by hand.
"""

import datetime
import json
import os
import platform
import re
import statistics
import subprocess
import sys

BEGIN, END = "<!-- figures:begin -->", "<!-- figures:end -->"
LOOPS = [(a, p) for a in ("ppo", "a2c", "q-learning") for p in ("paper", "tuned")]


def run(cmd):
    try:
        return subprocess.run(cmd, capture_output=True, text=True, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return None


def host():
    model, flags = "unknown", ""
    for line in open("/proc/cpuinfo"):
        if line.startswith("model name") and model == "unknown":
            model = line.split(":", 1)[1].strip()
        if line.startswith("flags") and not flags:
            flags = line.split(":", 1)[1]
    simd = [f for f in ("avx512f", "avx2", "fma") if f" {f} " in f" {flags} "]
    mhz = run(["bash", "-c", "grep -m1 'cpu MHz' /proc/cpuinfo | cut -d: -f2"])
    return {
        "cpu": model,
        "cores": os.cpu_count(),
        "mhz": round(float(mhz)) if mhz else None,
        "simd": simd,
        "os": platform.platform(),
        "rustc": run(["rustc", "--version"]),
        "node": run(["node", "--version"]),
        "chromium": run(["chromium", "--version"]),
    }


def collect(raw, out):
    lines = [json.loads(l) for l in open(raw) if l.strip().startswith("{")]
    commit = run(["git", "rev-parse", "--short", "HEAD"])
    dirty = bool(run(["git", "status", "--porcelain", "--untracked-files=no"]))
    data = {
        "date": datetime.date.today().isoformat(),
        "commit": (commit or "?") + (" (with uncommitted changes)" if dirty else ""),
        "host": host(),
        "command": "bash scripts/figures.sh",
        "results": lines,
    }
    with open(out, "w") as f:
        json.dump(data, f, indent=1)
        f.write("\n")


def pick(results, bench, **match):
    return [r for r in results if r.get("bench") == bench and all(r.get(k) == v for k, v in match.items())]


def runs_by_loop(lines, key):
    """Per (algo, preset): the best and median of its runs and how many there were. One line may
    itself be the best and median of --repeat runs (its `repeats`, `median_<key>`)."""
    out = {}
    for x in lines:
        out.setdefault((x["algo"], x["preset"]), []).append(x)
    res = {}
    for loop, xs in out.items():
        if len(xs) == 1:
            x = xs[0]
            res[loop] = {"best": x[key], "median": x.get("median_" + key, x[key]), "runs": x.get("repeats", 1)}
        else:
            v = [x[key] for x in xs]
            res[loop] = {"best": max(v), "median": statistics.median(v), "runs": len(v)}
    return res


def fmt(x, digits=0):
    return "—" if x is None else f"{x:,.{digits}f}"


def render_tables(d):
    r = d["results"]
    h = d["host"]
    cpu = f"{h['cpu']}, {h['cores']} cores" + (f", {'/'.join(h['simd'])}" if h["simd"] else "")
    out = [
        f"Measured by `bash scripts/figures.sh` on **{cpu}** ({d['date']}, commit {d['commit']}; {h['rustc']}, "
        f"Node {h['node']}, {h['chromium']}). The data: `docs/figures.json`. One thread per figure unless it says otherwise.",
        "",
        "| what | ours | beside it |",
        "|---|---|---|",
    ]
    env = [x["steps_per_second"] for x in pick(r, "env")]
    gym = pick(r, "gymnasium_env")
    wasm_env = pick(r, "bench_wasm") or [x for x in r if x.get("summary") == "bench_wasm"]
    if env:
        reset = statistics.median(x["reset_ms"] for x in pick(r, "env"))
        beside = f"Gymnasium {gym[0]['gymnasium']}'s Box2D env on this host: {fmt(gym[0]['steps_per_cpu_second'])} steps per CPU-second" if gym else "Gymnasium's env: not timed (no venv)"
        out.append(
            f"| env, random actions, native | {fmt(max(env))} steps/s (median of {len(env)}: {fmt(statistics.median(env))}); reset {reset:.3f} ms | {beside} |"
        )
    if wasm_env:
        w = wasm_env[0]["steps_per_second"]
        out.append(f"| env in wasm (Node {wasm_env[0].get('node', '')}, SIMD128) | {fmt(w)} steps/s | {100 * w / max(env):.0f}% of native |" if env else f"| env in wasm | {fmt(w)} steps/s | |")
    native = runs_by_loop(pick(r, "train"), "env_steps_per_second")
    wasm = runs_by_loop(pick(r, "wasm_train"), "env_steps_per_second")
    browser = {(x["algo"], x["preset"]): x for x in pick(r, "browser_train")}
    sb3 = {x["algo"]: x for x in pick(r, "sb3_train")}
    for a, p in LOOPS:
        n = native.get((a, p))
        if not n:
            continue
        # Single wasm runs (figures.json before 2026-12-24) are set against native's best; runs
        # in rounds against native's runs of the same rounds, median to median.
        rounds = (a, p) in wasm and wasm[(a, p)]["runs"] > 1
        base = n["median"] if rounds else n["best"]
        against = "native's median" if rounds else "native's best"
        cells = [f"{fmt(n['best'])} env steps/s native (best of {n['runs']}; median {fmt(n['median'])})"]
        if (a, p) in wasm:
            w = wasm[(a, p)]
            if rounds:
                cells.append(f"wasm in Node {fmt(w['median'])} (median of {w['runs']}, {100 * w['median'] / base:.0f}% of {against}; "
                             f"best {fmt(w['best'])}, {100 * w['best'] / n['best']:.0f}% of native's best)")
            else:
                cells.append(f"wasm in Node {fmt(w['best'])} ({100 * w['best'] / base:.0f}%)")
        if (a, p) in browser:
            b = browser[(a, p)]["sps"]
            cells.append(f"Chromium, one worker {fmt(b)} ({100 * b / base:.0f}%{' of ' + against if rounds else ''})")
        if p == "paper" and a in sb3:
            x = sb3[a]
            cells.append(f"SB3 {x['sb3']} {a.upper()} with its defaults (torch, 1 thread, Gymnasium's env): "
                         f"{fmt(x['steps_per_cpu_second'])} per CPU-second, ours {n['best'] / x['steps_per_cpu_second']:.0f}×")
        out.append(f"| training loop, {a} `{p}` | {cells[0]} | {'; '.join(cells[1:])} |")
    mlp = pick(r, "mlp")
    if mlp:
        m = mlp[0]
        gemm = {x["what"]: x["gmacs"] for x in pick(r, "gemm")}
        wide = gemm.get("forward 128→128")
        narrow = [v for k, v in gemm.items() if re.search(r"→[14]\b", k) or "128×4" in k]
        out.append(
            f"| MLP {m['net']}, minibatch {m['batch']}, forward + backward | {fmt(m['samples_per_second_forward_backward'])} samples/s; "
            f"forward {m['forward_gmacs']:.1f}, backward {m['backward_gmacs']:.1f} GMAC/s | 128×128 products {fmt(wide, 1)} GMAC/s; "
            f"narrow layers {min(narrow):.1f}–{max(narrow):.1f} |"
        )
    size = pick(r, "wasm_size")
    if size:
        s = size[0]
        out.append(f"| the page's wasm, with the wgpu renderer | {s['bytes'] / 1e6:.2f} MB, **{s['gzip_bytes'] / 1e6:.2f} MB gzipped** | target ≤ 2 MB gzipped |")
    ff = pick(r, "browser_first_frame")
    if ff:
        out.append(f"| page: first frame after navigation (headless Chromium, {ff[0]['renderer']} on SwiftShader) | {fmt(ff[0]['ms'])} ms (best of 3) | target ≤ 2 s |")
    fps = pick(r, "browser_fps")
    if fps:
        sps = [x.get("envStepsPerSecond") for x in fps]
        beside = "target ≥ 30 fps with six runs, 60 with one"
        if any(v for v in sps):
            beside = "all runs together: " + " / ".join(fmt(v) if v else "–" for v in sps) + " env steps/s; " + beside
        when = f" ({fps[0]['measured']})" if fps[0].get("measured") else ""
        out.append("| page frame rate" + when + ": " + " / ".join(x["what"] for x in fps) + " | " + " / ".join("no answer in a minute" if x.get("unresponsive") else f"{x['fps']:.1f}" for x in fps) + f" fps | {beside} |")
    return "\n".join(out)


def render(data_file, readme, check=False):
    d = json.load(open(data_file))
    text = open(readme).read()
    if BEGIN not in text or END not in text:
        sys.exit(f"{readme}: no {BEGIN} … {END} block")
    head, rest = text.split(BEGIN, 1)
    _, tail = rest.split(END, 1)
    new = f"{head}{BEGIN}\n{render_tables(d)}\n{END}{tail}"
    if check:
        if new != text:
            sys.exit(f"{readme}'s figures differ from {data_file}: run python3 scripts/figures.py render {data_file} {readme}")
        return
    with open(readme, "w") as f:
        f.write(new)


def main():
    if len(sys.argv) != 4 or sys.argv[1] not in ("collect", "render", "check"):
        sys.exit(__doc__)
    cmd, a, b = sys.argv[1:]
    if cmd == "collect":
        collect(a, b)
    else:
        render(a, b, check=cmd == "check")


if __name__ == "__main__":
    main()
