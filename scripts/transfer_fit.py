#!/usr/bin/env python3
"""Which port physics makes fixed policies fare as they do in Gymnasium's own Box2D env?

A cheap oracle for issue 13's transfer screen: instead of training under every candidate
setting, take policies whose gaits transfer to different degrees, score each once in Gymnasium
(cached) and then on our port under each candidate physics (`wl eval --physics`), all on the
same development seeds. A setting under which the port's scores track Gymnasium's -- the slow
gaits slow, the good ones good -- is a setting whose training signal is closer to Box2D's.

    python3 scripts/transfer_fit.py --out target/fit --policies name=path ... \
        --variants name='{"substeps":1,"pgs_iterations":32}' ...

Writes OUT/gym/NAME.json (Gymnasium summaries, cached), OUT/port/VARIANT/NAME.json (cached),
OUT/fit.json (all of them) and OUT/fit.md, a table with one row per variant: the mean absolute gap of
mean returns, their correlation, the mean gap of episode lengths, the same two for the share of
episodes that fell (Box2D's falls are what stops most gaits from carrying over), and each policy's
port mean; then, as a filter, how many of the policies that solve the block on the default port and
under each variant solve it in Box2D (with a variant named `default`).
"""

import argparse
import json
import os
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
WL = os.path.join(ROOT, "target", "release", "walker-lab")


def summary(cmd):
    out = subprocess.run(cmd, check=True, capture_output=True, text=True, cwd=ROOT).stdout
    return json.loads(out.strip().splitlines()[-1])["result"]


def cached(path, make):
    if os.path.exists(path):
        return json.load(open(path))
    result = make()
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(path, "w") as f:
        json.dump(result, f)
    return result


def corr(xs, ys):
    n = len(xs)
    mx, my = sum(xs) / n, sum(ys) / n
    sxy = sum((x - mx) * (y - my) for x, y in zip(xs, ys))
    sxx = sum((x - mx) ** 2 for x in xs)
    syy = sum((y - my) ** 2 for y in ys)
    return sxy / (sxx * syy) ** 0.5 if sxx > 0 and syy > 0 else float("nan")


def pairs(items, what):
    out = []
    for item in items:
        name, sep, value = item.partition("=")
        if not sep or not name:
            sys.exit(f"--{what} {item!r}: expected NAME=VALUE")
        out.append((name, value))
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", required=True)
    ap.add_argument("--policies", nargs="+", required=True, help="NAME=PATH of policy files")
    ap.add_argument("--variants", nargs="+", required=True, help="NAME=PHYSICS_JSON (as `wl eval --physics`)")
    ap.add_argument("--first-seed", type=int, default=1000, help="development block's first seed (default 1000)")
    ap.add_argument("--episodes", type=int, default=50)
    ap.add_argument("--threads", type=int, default=2)
    a = ap.parse_args()
    policies = pairs(a.policies, "policies")
    variants = pairs(a.variants, "variants")
    seeds = ["--first-seed", str(a.first_seed), "--episodes", str(a.episodes)]
    gym = {}
    for name, path in policies:
        gym[name] = cached(
            f"{a.out}/gym/{name}.json",
            lambda: summary(["bash", "scripts/gymnasium.sh", "scripts/gymnasium_eval.py", "--policy", path, "--json"] + seeds),
        )
        print(f"[fit] gymnasium {name}: {gym[name]['mean']:.1f}", file=sys.stderr)
    rows = []
    everything = {"first_seed": a.first_seed, "episodes": a.episodes, "policies": dict(policies), "gymnasium": gym,
                  "variants": dict(variants), "port": {}}
    for vname, physics in variants:
        port = everything["port"][vname] = {}
        for name, path in policies:
            cmd = [WL, "eval", "--policy", path, "--physics", physics, "--threads", str(a.threads), "--json"] + seeds
            port[name] = cached(f"{a.out}/port/{vname}/{name}.json", lambda: summary(cmd))
        g = [gym[n]["mean"] for n, _ in policies]
        p = [port[n]["mean"] for n, _ in policies]
        gap = sum(abs(x - y) for x, y in zip(g, p)) / len(g)
        bias = sum(x - y for x, y in zip(p, g)) / len(g)
        lgap = sum(abs(port[n]["mean_length"] - gym[n]["mean_length"]) for n, _ in policies) / len(g)
        gf = [gym[n]["share_fell"] for n, _ in policies]
        pf = [port[n]["share_fell"] for n, _ in policies]
        fgap = 100 * sum(abs(x - y) for x, y in zip(gf, pf)) / len(g)
        rows.append((vname, physics, gap, bias, corr(g, p), lgap, fgap, corr(gf, pf), p))
        print(
            f"[fit] {vname}: |gap| {gap:.1f}, bias {bias:+.1f}, r {corr(g, p):.2f}, |length gap| {lgap:.0f}, "
            f"|fell gap| {fgap:.1f} points, r(fell) {corr(gf, pf):.2f}",
            file=sys.stderr,
        )
    names = [n for n, _ in policies]
    lines = [
        "| variant | physics | mean \\|port − Gym\\| | port − Gym | r | mean \\|length gap\\| | mean \\|fell gap\\| (points) | r (fell) | "
        + " | ".join(names)
        + " |",
        "|---" * (8 + len(names)) + "|",
        "| **Gymnasium** | Box2D | — | — | — | — | — | — | " + " | ".join(f"{gym[n]['mean']:.0f}" for n in names) + " |",
    ]
    for vname, physics, gap, bias, r, lgap, fgap, rf, p in rows:
        lines.append(
            f"| {vname} | `{physics}` | {gap:.1f} | {bias:+.1f} | {r:.2f} | {lgap:.0f} | {fgap:.1f} | {rf:.2f} | "
            + " | ".join(f"{x:.0f}" for x in p)
            + " |"
        )
    with open(f"{a.out}/fit.json", "w") as f:
        json.dump(everything, f, indent=1)
    # As a filter: of the policies that solve the block on the default port (mean >= 300) and
    # under the variant too, how many solve it in Box2D.
    port = everything["port"]
    if "default" in port:
        lines += ["", "| variant | solve on the default port and under it | of those, solve in Box2D |", "|---|---|---|"]
        for vname, _ in variants:
            passed = [n for n in names if port["default"][n]["mean"] >= 300 and port[vname][n]["mean"] >= 300]
            in_box2d = sum(gym[n]["mean"] >= 300 for n in passed)
            lines.append(f"| {vname} | {len(passed)} | {in_box2d} |")
    with open(f"{a.out}/fit.md", "w") as f:
        f.write("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
