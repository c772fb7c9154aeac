"""Gymnasium's BipedalWalker-v3 under uniform random actions, one thread: the reference speed
beside `walker-lab bench --only env`, measured on the same host.

    bash scripts/gymnasium.sh scripts/gymnasium_speed.py [STEPS] [--json]
"""
import json
import sys
import time

import gymnasium as gym
import numpy as np

args = [a for a in sys.argv[1:] if not a.startswith("--")]
steps = int(args[0]) if args else 50_000
env = gym.make("BipedalWalker-v3")
rng = np.random.default_rng(0)
env.reset(seed=0)
wall, cpu = time.perf_counter(), time.process_time()
for _ in range(steps):
    _, _, terminated, truncated, _ = env.step(rng.uniform(-1, 1, 4).astype(np.float32))
    if terminated or truncated:
        env.reset()
cpu, wall = time.process_time() - cpu, time.perf_counter() - wall
if "--json" in sys.argv:
    print(json.dumps({"bench": "gymnasium_env", "steps": steps, "steps_per_cpu_second": steps / cpu,
                      "steps_per_second": steps / wall, "gymnasium": gym.__version__}))
else:
    print(f"gymnasium BipedalWalker-v3: {steps} steps, {steps / cpu:.0f} per CPU-second, {steps / wall:.0f} per wall second")
