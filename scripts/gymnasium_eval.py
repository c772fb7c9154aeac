"""Score a Walker Lab policy file in Gymnasium's own Box2D BipedalWalker-v3.

An independent reader of the policy-file format (numpy only, nothing from the Rust code): the
versioned JSON with its FNV-1a checksum, the observation normaliser, every layer type a preset
uses (linear, tanh, relu, the study's eval-mode batch norm `affine`, `batch_norm` in eval mode)
and Q-learning's sparse table. It plays the policy's deterministic action (the Gaussian's mean,
or the table's greedy action) on the given seeds and prints the same summary as `wl eval`.

    bash scripts/gymnasium.sh scripts/gymnasium_eval.py --policy www/pretrained/walker.json --episodes 100

(`scripts/gymnasium.sh` makes the pinned venv on first use: gymnasium 1.4.0, Box2D, numpy.)
Exit status 2 with a message naming the problem for a missing, corrupt or mismatched file.
"""
import argparse
import base64
import json
import math
import struct
import sys

import numpy as np

FORMAT = "walker-lab-policy"
VERSION = 1
OBS_DIM, ACT_DIM = 24, 4
SOLVED_RETURN, SOLVED_EPISODES = 300.0, 100  # Gymnasium's reward_threshold, over 100 episodes
FALL_REWARD = -100.0
BN_EPS = 1e-5  # PyTorch's BatchNorm1d default, the study's eval-mode "affine" layer


class PolicyError(Exception):
    pass


def fnv1a_hex(data: bytes) -> str:
    h = 0xCBF29CE484222325
    for b in data:
        h = ((h ^ b) * 0x100000001B3) & 0xFFFFFFFFFFFFFFFF
    return f"{h:016x}"


def b64(text, what):
    try:
        return base64.b64decode(text, validate=True)
    except Exception as e:  # binascii.Error, TypeError
        raise PolicyError(f"{what} is not valid base64 ({e})")


def f32s(data: bytes, what):
    if len(data) % 4:
        raise PolicyError(f"{what} is not a whole number of f32 values (truncated?)")
    return np.frombuffer(data, dtype="<f4").astype(np.float32)


class GaussianMean:
    """The Gaussian policy's mean action: normalise, then the network."""

    def __init__(self, p):
        params = b64(p["params"], "params")
        buffers = b64(p["buffers"], "buffers")
        if fnv1a_hex(params + buffers) != p["checksum"]:
            raise PolicyError("the weights do not match their checksum (corrupt file)")
        params, buffers = f32s(params, "params"), f32s(buffers, "buffers")
        if not (np.all(np.isfinite(params)) and np.all(np.isfinite(buffers))):
            raise PolicyError("non-finite weights")
        # The normaliser's mean, divisor and clip, worked out once (in f64, as the Rust side
        # does) rather than on every step: the same arithmetic, so the same actions.
        self.norm = None
        if p.get("obs_norm") is not None:
            n = p["obs_norm"]
            st = n["stats"]
            mean, m2, count = np.asarray(st["mean"], dtype=np.float64), np.asarray(st["m2"], dtype=np.float64), st["count"]
            var = m2 / (count - 1.0) if count >= 2 else np.ones(OBS_DIM)
            self.norm = (mean, np.sqrt(var) + 1e-8, np.float32(n["clip"]))
        width, at, bat, self.layers = p["inputs"], 0, 0, []
        if width != OBS_DIM:
            raise PolicyError(f"the network takes {width} inputs, not the {OBS_DIM} observations")
        for i, layer in enumerate(p["layers"]):
            kind = layer["type"]
            if kind == "linear":
                n_in, n_out = layer["inputs"], layer["outputs"]
                if n_in != width:
                    raise PolicyError(f"layer {i}: linear layer expects {n_in} inputs but receives {width}")
                w = params[at : at + n_in * n_out].reshape(n_in, n_out)  # input-major
                b = params[at + n_in * n_out : at + n_in * n_out + n_out]
                at += n_in * n_out + n_out
                self.layers.append(("linear", w, b))
                width = n_out
            elif kind in ("tanh", "relu"):
                self.layers.append((kind,))
            elif kind in ("affine", "batch_norm"):
                f = layer["features"]
                if f != width:
                    raise PolicyError(f"layer {i}: normalisation layer has {f} features but receives {width}")
                gamma, beta = params[at : at + f], params[at + f : at + 2 * f]
                at += 2 * f
                if kind == "affine":
                    scale = np.float32(1.0 / math.sqrt(1.0 + BN_EPS))
                    self.layers.append(("affine", gamma, beta, scale))
                else:
                    mean, var = buffers[bat : bat + f], buffers[bat + f : bat + 2 * f]
                    bat += 2 * f
                    self.layers.append(("batch_norm", gamma, beta, mean, var, np.float32(layer["eps"])))
            else:
                raise PolicyError(f"layer {i}: unknown layer type {kind!r}")
        if at != len(params) or bat != len(buffers):
            raise PolicyError(
                f"{len(params)} weights for a network that has {at} (truncated or mismatched)"
            )
        if width != ACT_DIM or len(p["log_std"]) != ACT_DIM:
            raise PolicyError(f"the network must map {OBS_DIM} observations to {ACT_DIM} actions")

    def __call__(self, obs):
        x = np.asarray(obs, dtype=np.float32)
        if self.norm is not None:
            mean, denom, clip = self.norm
            z = (x.astype(np.float64) - mean) / denom
            x = np.clip(z.astype(np.float32), -clip, clip)
        for layer in self.layers:
            kind = layer[0]
            if kind == "linear":
                x = x @ layer[1] + layer[2]
            elif kind == "tanh":
                x = np.tanh(x)
            elif kind == "relu":
                x = np.maximum(x, np.float32(0))
            elif kind == "affine":
                _, gamma, beta, scale = layer
                x = gamma * (x * scale) + beta
            else:
                _, gamma, beta, mean, var, eps = layer
                x = gamma * ((x - mean) / np.sqrt(var + eps)) + beta
        return x.astype(np.float32)


class GreedyTable:
    """Q-learning's greedy action: the sparse table, unset entries counting as 0, ties to the
    lowest action index (numpy's argmax over the study's dense rows)."""

    def __init__(self, p):
        data = b64(p["table"], "table")
        if fnv1a_hex(data) != p["checksum"]:
            raise PolicyError("the Q-table does not match its checksum (corrupt file)")
        d = p["discretizer"]
        self.features, self.levels, self.actions = d["features"], d["levels"], p["actions"]
        if self.levels < 2 or self.levels**ACT_DIM != self.actions:
            raise PolicyError("the action count does not match the levels")
        self.rows, at = {}, 0
        for _ in range(p["rows"]):
            if at + 20 > len(data):
                raise PolicyError("the Q-table is truncated")
            key = int.from_bytes(data[at : at + 16], "little")
            (count,) = struct.unpack_from("<I", data, at + 16)
            at += 20
            if at + 6 * count > len(data):
                raise PolicyError("the Q-table is truncated")
            self.rows[key] = [struct.unpack_from("<Hf", data, at + 6 * k) for k in range(count)]
            at += 6 * count
        if at != len(data):
            raise PolicyError("trailing bytes after the Q-table")

    def key(self, obs):
        key = 0
        for f in self.features:
            bits = (f["bins"] - 1).bit_length()
            x = (float(np.float32(obs[f["index"]])) - f["low"]) / (f["high"] - f["low"]) * f["bins"]
            b = 0 if math.isnan(x) else min(max(math.floor(x), 0), f["bins"] - 1)
            key = (key << bits) | b
        return key

    def best(self, key):
        row = self.rows.get(key)
        if not row:
            return 0
        best = max(row, key=lambda e: e[1])  # the first of equal maxima, as the dense argmax
        if len(row) == self.actions:
            return best[0]
        first_unset = next((i for i, (a, _) in enumerate(row) if a != i), len(row))
        if best[1] > 0:
            return best[0]
        if best[1] == 0:
            return min(best[0], first_unset)
        return first_unset

    def __call__(self, obs):
        index, a = self.best(self.key(obs)), np.zeros(ACT_DIM, dtype=np.float32)
        for j in reversed(range(ACT_DIM)):
            a[j] = -1.0 + 2.0 * (index % self.levels) / (self.levels - 1)
            index //= self.levels
        return a


def load(path):
    try:
        text = open(path, encoding="utf-8").read()
    except OSError as e:
        raise PolicyError(f"{path}: {e.strerror}")
    try:
        f = json.loads(text)
    except json.JSONDecodeError as e:
        raise PolicyError(f"not a policy file (invalid JSON: {e})")
    if not isinstance(f, dict) or f.get("format") != FORMAT:
        raise PolicyError(f'not a policy file: "format" is not "{FORMAT}"')
    if f.get("version") != VERSION:
        raise PolicyError(f"policy file version {f.get('version')} is not supported (this reads version {VERSION})")
    try:
        p = f["policy"]
        kind = p["kind"]
        act = {"gaussian": GaussianMean, "tabular": GreedyTable}.get(kind)
        if act is None:
            raise PolicyError(f"unknown policy kind {kind!r}")
        if (kind == "tabular") != (f["algo"] == "q-learning"):
            raise PolicyError(f"the policy does not match its algorithm ({f['algo']})")
        return f, act(p)
    except (KeyError, TypeError) as e:
        raise PolicyError(f"a field is missing or mistyped: {e}")


def episode(env, policy, seed):
    obs, _ = env.reset(seed=seed)
    ret, length = 0.0, 0
    while True:
        obs, reward, terminated, truncated, _ = env.step(policy(obs))
        ret += float(reward)
        length += 1
        if terminated or truncated:
            fell = bool(terminated) and float(reward) == FALL_REWARD
            x = float(env.unwrapped.hull.position[0])  # metres: the world is in them, pixels are SCALE each
            end = "fell" if fell else ("finished" if terminated else "time limit")
            return {"seed": seed, "return": ret, "length": length, "final_x": x, "fell": fell, "end": end}


_worker = None  # (hardcore, policy) of a --workers process


def _start_worker(path, hardcore):
    global _worker
    _worker = (hardcore, load(path)[1])


def _play(seed):
    return fresh_episode(*_worker, seed)


def fresh_episode(hardcore, policy, seed):
    """Seed `seed`'s episode in an env made for it alone. Box2D keeps state in its world across
    Gymnasium's resets (its contact and broad-phase bookkeeping), so in one env reused for every
    seed an episode depends on the episodes played before it; in a fresh env it depends only on
    its seed, and any number of workers plays the same episodes."""
    import gymnasium as gym

    env = gym.make("BipedalWalker-v3", hardcore=hardcore)
    try:
        return episode(env, policy, seed)
    finally:
        env.close()


def episodes(path, policy, hardcore, seeds, workers, one_env):
    """The episodes on `seeds`, in seed order, as they finish: each in its own env (in this
    process, or shared out over `workers` processes), or with `one_env` all in one env."""
    if one_env:
        import gymnasium as gym

        env = gym.make("BipedalWalker-v3", hardcore=hardcore)
        for s in seeds:
            yield episode(env, policy, s)
        return
    if workers == 1:
        for s in seeds:
            yield fresh_episode(hardcore, policy, s)
        return
    import multiprocessing

    with multiprocessing.get_context("fork").Pool(workers, _start_worker, (path, hardcore)) as pool:
        yield from pool.imap(_play, seeds)


def summary(eps):
    rets = sorted(e["return"] for e in eps)
    n = len(rets)
    mean = sum(rets) / n
    median = rets[n // 2] if n % 2 else 0.5 * (rets[n // 2 - 1] + rets[n // 2])
    return {
        "episodes": n,
        "mean": mean,
        "median": median,
        "std": math.sqrt(sum((r - mean) ** 2 for r in rets) / n),  # as `wl eval`: over n
        "min": rets[0],
        "max": rets[-1],
        "share_300": sum(r >= SOLVED_RETURN for r in rets) / n,
        "share_fell": sum(e["fell"] for e in eps) / n,
        "mean_length": sum(e["length"] for e in eps) / n,
    }


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--policy", required=True, help="a policy file written by `wl train` or the page")
    ap.add_argument("--episodes", type=int, default=100, help="episodes, on seeds first-seed.. (default 100)")
    ap.add_argument("--first-seed", type=int, default=0, help="first seed (default 0)")
    ap.add_argument("--hardcore", action="store_true", help="hardcore terrain whatever the policy was trained on")
    ap.add_argument("--json", action="store_true",
                    help="one JSON object per episode, printed as each finishes in seed order, the summary last")
    ap.add_argument("--workers", type=int, default=1,
                    help="processes to play the episodes on (default 1; the same episodes for any number)")
    ap.add_argument("--one-env", action="store_true",
                    help="play every episode in one env, reset between them, as this script did before "
                         "2026-12-23 (then an episode also depends on those before it); only with --workers 1")
    a = ap.parse_args()
    if a.episodes < 1 or a.first_seed < 0:
        print(f"error: --episodes must be ≥ 1 and --first-seed ≥ 0, got {a.episodes} and {a.first_seed}", file=sys.stderr)
        sys.exit(2)
    if a.workers < 1 or (a.one_env and a.workers != 1):
        print(f"error: --workers must be ≥ 1 (and 1 with --one-env), got {a.workers}", file=sys.stderr)
        sys.exit(2)
    try:
        file, policy = load(a.policy)
    except PolicyError as e:
        print(f"error: {a.policy}: {e}", file=sys.stderr)
        sys.exit(2)
    import gymnasium as gym  # after the file checks, so a bad file is refused without the env

    hardcore = a.hardcore or bool(file.get("env", {}).get("hardcore", False))
    seeds = range(a.first_seed, a.first_seed + a.episodes)
    eps = []
    # With --json each episode goes out as it finishes, so a caller can stop the evaluation once it
    # has seen enough (`wl train --solved-in both` does, once the mean can no longer reach 300).
    for e in episodes(a.policy, policy, hardcore, seeds, a.workers, a.one_env):
        eps.append(e)
        if a.json:
            print(json.dumps(e), flush=True)
    s = summary(eps)
    solved = s["episodes"] >= SOLVED_EPISODES and s["mean"] >= SOLVED_RETURN
    if a.json:
        out = {"summary": "gymnasium-eval", "env": f"gymnasium {gym.__version__} BipedalWalker-v3",
               "policy": a.policy, "algo": file["algo"], "hardcore": hardcore, "result": s, "solved": solved}
        print(json.dumps(out))
    else:
        for e in eps:
            print(f"seed {e['seed']:>5}  return {e['return']:>8.2f}  length {e['length']:>4}  "
                  f"final x {e['final_x']:>6.2f} m  {e['end']}")
        verdict = "solved" if solved else "not solved (needs mean ≥ 300 over ≥ 100 episodes)"
        print(
            f"{file['algo']} policy ({file['trained_steps']} steps trained), {s['episodes']} episodes"
            f"{' on hardcore terrain' if hardcore else ''} in Gymnasium {gym.__version__}'s BipedalWalker-v3: "
            f"mean {s['mean']:.1f} ± {s['std']:.1f}, median {s['median']:.1f}, ≥ 300 {100 * s['share_300']:.0f}%, "
            f"fell {100 * s['share_fell']:.0f}%, mean length {s['mean_length']:.0f} — {verdict}"
        )


if __name__ == "__main__":
    main()
