"""Stable-Baselines3's PPO and A2C on Gymnasium's own BipedalWalker-v3, one torch thread: the
speed beside `walker-lab bench --only train`, measured on the same host by scripts/figures.sh.
SB3's defaults (PPO: 2048 steps × 10 epochs × minibatch 64; A2C: 5 steps per update; 64-64
tanh networks), one env, CPU; env steps per CPU-second of the whole `learn` (collection in
Box2D and the updates).

    bash scripts/sb3.sh scripts/sb3_speed.py [STEPS] [--json]
"""
import json
import sys
import time

import gymnasium as gym
import stable_baselines3 as sb3
import torch

torch.set_num_threads(1)
args = [a for a in sys.argv[1:] if not a.startswith("--")]
steps = int(args[0]) if args else 16_384
for name, algo in (("ppo", sb3.PPO), ("a2c", sb3.A2C)):
    model = algo("MlpPolicy", gym.make("BipedalWalker-v3"), seed=0, device="cpu", verbose=0)
    wall, cpu = time.perf_counter(), time.process_time()
    model.learn(total_timesteps=steps)
    cpu, wall = time.process_time() - cpu, time.perf_counter() - wall
    done = model.num_timesteps
    result = {"bench": "sb3_train", "algo": name, "steps": done, "steps_per_cpu_second": done / cpu,
              "steps_per_second": done / wall, "sb3": sb3.__version__, "torch": torch.__version__}
    if "--json" in sys.argv:
        print(json.dumps(result))
    else:
        print(f"SB3 {sb3.__version__} {name}: {done} env steps, {done / cpu:.0f} per CPU-second, {done / wall:.0f} per wall second")
