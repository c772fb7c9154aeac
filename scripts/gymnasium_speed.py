"""Gymnasium's BipedalWalker-v3 under uniform random actions, one thread: the reference speed
beside `walker-lab bench --only env`, measured on the same host.

    pip install gymnasium==1.4.0 box2d pygame && python3 scripts/gymnasium_speed.py [STEPS]
"""
import sys
import time

import gymnasium as gym
import numpy as np

steps = int(sys.argv[1]) if len(sys.argv) > 1 else 50_000
env = gym.make("BipedalWalker-v3")
rng = np.random.default_rng(0)
env.reset(seed=0)
wall, cpu = time.perf_counter(), time.process_time()
for _ in range(steps):
    _, _, terminated, truncated, _ = env.step(rng.uniform(-1, 1, 4).astype(np.float32))
    if terminated or truncated:
        env.reset()
cpu, wall = time.process_time() - cpu, time.perf_counter() - wall
print(f"gymnasium BipedalWalker-v3: {steps} steps, {steps / cpu:.0f} per CPU-second, {steps / wall:.0f} per wall second")
