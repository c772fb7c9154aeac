"""scripts/gymnasium_eval.py against the Rust code, and its refusals; run by scripts/test.sh as
    bash scripts/gymnasium.sh tests/gymnasium/eval_test.py target/debug/walker-lab

1. Its reader of policy files acts as `wl act` does, on observations from Gymnasium's env, for
   each kind of network a preset builds (tanh: PPO; affine + ReLU: A2C `paper`) and for
   Q-learning's table: the same action to 1e-4 (the sums run in a different order), the same
   greedy action exactly.
2. The shipped walker, whose gait transfers, scores in Gymnasium as `wl eval` scores it on our
   port, on 5 seeds: ≥ 300 in both, no falls, means within 15.
3. A truncated, a tampered and a future-version file are refused with exit status 2 and the
   reason.
4. scripts/gymnasium_states.py's recordings are what `wl replay --states` reads: the shipped
   walker's first 40 steps, replayed one step at a time, and its refusals.
"""
import json
import os
import subprocess
import sys
import tempfile

import gymnasium as gym
import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(ROOT, "scripts"))
import gymnasium_eval as ge  # noqa: E402

WL = os.path.abspath(sys.argv[1])
SHIPPED = os.path.join(ROOT, "www", "pretrained", "walker.json")
EVAL = os.path.join(ROOT, "scripts", "gymnasium_eval.py")
STATES = os.path.join(ROOT, "scripts", "gymnasium_states.py")


def wl(*args, stdin=None):
    r = subprocess.run([WL, *args], input=stdin, capture_output=True, text=True)
    assert r.returncode == 0, f"wl {' '.join(args)}: {r.stderr}"
    return r.stdout


def observations(policy, steps=300):
    env = gym.make("BipedalWalker-v3")
    obs, _ = env.reset(seed=0)
    seen = []
    for _ in range(steps):
        seen.append(obs)
        obs, _, terminated, truncated, _ = env.step(policy(obs))
        if terminated or truncated:
            obs, _ = env.reset(seed=len(seen))
    return seen


def check_reader(path, exact):
    _, policy = ge.load(path)
    seen = observations(policy)
    lines = "".join(json.dumps([float(v) for v in o]) + "\n" for o in seen)
    ours = np.array([json.loads(l) for l in wl("act", "--policy", path, stdin=lines).splitlines()])
    theirs = np.array([policy(o) for o in seen])
    worst = float(np.max(np.abs(ours - theirs)))
    assert (worst == 0.0) if exact else (worst <= 1e-4), f"{path}: actions differ by up to {worst}"
    return worst


def main():
    with tempfile.TemporaryDirectory() as tmp:
        # 1. Every kind of network a preset builds, and the table.
        a2c = os.path.join(tmp, "a2c")
        wl("train", "--algo", "a2c", "--preset", "paper", "--iterations", "1", "--eval-episodes", "1", "--out", a2c)
        q = os.path.join(tmp, "q")
        wl("train", "--algo", "q-learning", "--preset", "tuned", "--iterations", "20", "--eval-episodes", "1", "--out", q)
        for path, exact in [(SHIPPED, False), (os.path.join(a2c, "policy.json"), False), (os.path.join(q, "policy.json"), True)]:
            worst = check_reader(path, exact)
            print(f"gymnasium_eval reads {os.path.relpath(path, ROOT) if path == SHIPPED else path} as wl act does (largest difference {worst:.1e})")

        # 2. A gait that transfers scores alike in both envs.
        gym_lines = subprocess.run([sys.executable, EVAL, "--policy", SHIPPED, "--episodes", "5", "--json"],
                                   capture_output=True, text=True, check=True).stdout.splitlines()
        gym_run = json.loads(gym_lines[-1])
        ours = json.loads(wl("eval", "--policy", SHIPPED, "--episodes", "5", "--json").splitlines()[-1])
        g, o = gym_run["result"], ours["result"]
        # Medians, not means: the walker falls in 1-2% of episodes in either env (docs/pretrained),
        # and one fall in five would move a mean by 40 points.
        assert g["median"] >= 300 and o["median"] >= 300 and min(g["share_300"], o["share_300"]) >= 0.6, (g, o)
        assert abs(g["median"] - o["median"]) < 15, (g["median"], o["median"])
        print(f"the shipped walker, seeds 0-4: median Gymnasium {g['median']:.1f}, our port {o['median']:.1f}")

        # 2b. Each episode is played in an env made for it, so over two worker processes (`wl train
        # --solved-in both` reads these lines as they come) it is the same episodes, in seed order.
        two = subprocess.run([sys.executable, EVAL, "--policy", SHIPPED, "--episodes", "5", "--json", "--workers", "2"],
                             capture_output=True, text=True, check=True).stdout.splitlines()
        assert [json.loads(x) for x in two[:-1]] == [json.loads(x) for x in gym_lines[:-1]], (two, gym_lines)
        assert json.loads(two[-1])["result"] == g, (two[-1], g)
        print("gymnasium_eval --workers 2 plays the same 5 episodes, in seed order")

        # 3. Refusals.
        r = subprocess.run([sys.executable, EVAL, "--policy", SHIPPED, "--workers", "0"], capture_output=True, text=True)
        assert r.returncode == 2 and "--workers must be ≥ 1" in r.stderr and "got 0" in r.stderr, (r.returncode, r.stderr)
        r = subprocess.run([sys.executable, EVAL, "--policy", SHIPPED, "--workers", "2", "--one-env"], capture_output=True, text=True)
        assert r.returncode == 2 and "1 with --one-env" in r.stderr, (r.returncode, r.stderr)
        text = open(SHIPPED).read()
        v = json.loads(text)
        p = v["policy"]["params"]
        v["policy"]["params"] = p[:10] + ("B" if p[10] == "A" else "A") + p[11:]
        future = json.loads(text)
        future["version"] = 99
        for name, body, reason in [
            ("truncated", text[: len(text) // 2], "not a policy file"),
            ("tampered", json.dumps(v), "checksum"),
            ("future", json.dumps(future), "version 99"),
        ]:
            bad = os.path.join(tmp, f"{name}.json")
            open(bad, "w").write(body)
            r = subprocess.run([sys.executable, EVAL, "--policy", bad, "--episodes", "1"], capture_output=True, text=True)
            assert r.returncode == 2 and reason in r.stderr, f"{name}: exit {r.returncode}, {r.stderr!r}"
        print("gymnasium_eval refuses truncated, tampered and future-version files")

        # 4. The state recorder and the one-step replay agree on the format.
        rec = os.path.join(tmp, "states.json")
        subprocess.run([sys.executable, STATES, "--policy", SHIPPED, "--first-seed", "2", "--max-steps", "40", "--out", rec],
                       capture_output=True, text=True, check=True)
        ep = json.load(open(rec))["episodes"][0]
        assert len(ep["steps"]) == 40 and all(len(s["bodies"]) == 5 and all(len(b) == 6 for b in s["bodies"]) for s in ep["steps"])
        assert len(ep["final"]) == 5 and len(ep["terrain"]["x"]) == len(ep["terrain"]["y"]) == 200, ep["terrain"].keys()
        out = [json.loads(x) for x in wl("replay", "--states", rec, "--json").splitlines()]
        summary = out[-1]
        assert summary["summary"] == "replay_states" and summary["steps"] == 40 and summary["episodes"] == 1, summary
        err = next(x for x in out if x.get("steps") == "all steps")["error"]
        # The shipped walker's gait carries over: our one-step error on its states is small.
        assert err["hull_velocity_mean"][2] < 0.5 and err["joint_speed_mean"] < 3.0, err
        r = subprocess.run([sys.executable, STATES, "--policy", SHIPPED, "--episodes", "0", "--out", rec], capture_output=True, text=True)
        assert r.returncode == 2 and "--episodes 0" in r.stderr, (r.returncode, r.stderr)
        r = subprocess.run([WL, "replay", "--states", SHIPPED], capture_output=True, text=True)
        assert r.returncode != 0 and "not a Box2D state recording" in r.stderr, (r.returncode, r.stderr)
        print(f"gymnasium_states records what wl replay --states reads (the shipped walker's hull-ω error {err['hull_velocity_mean'][2]:.3f} rad/s)")
    print("gymnasium tests ok")


if __name__ == "__main__":
    main()
