"""Record a policy's episodes in Gymnasium's own Box2D env, state by state, for `wl replay --states`.

The open-loop replay (`wl replay --trace`) drifts away from Box2D within a second, because a
walker's dynamics amplify any difference; from then on it compares two different walks. This
records, for every step of an episode, the full state Box2D started the step from -- each of the
five bodies' origin, angle, centre-of-mass velocity and angular velocity -- with the action the
policy took and Box2D's contact flags after it, and the terrain the episode ran on. `wl replay
--states FILE` then puts our port in each of Box2D's states in turn, takes the same action for one
step and compares where it ends with where Box2D ended: the one-step error of our physics on the
states a gait actually visits, falls included.

    bash scripts/gymnasium.sh scripts/gymnasium_states.py --policy POLICY --first-seed 1000 \
        --episodes 5 --out target/states.json

The policy is read by `gymnasium_eval.py`'s independent reader and played deterministically; each
episode runs in an env made for it (see `gymnasium_eval.fresh_episode`). Exit status 2 with a
message naming the problem for a bad policy file or argument.
"""
import argparse
import json
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import gymnasium_eval  # noqa: E402  (the policy reader)

FORMAT = "walker-lab-box2d-states"
VERSION = 1


def body_state(b):
    """[x, y, angle, vx, vy, w]: origin, angle, centre-of-mass velocity, angular velocity."""
    p, v = b.position, b.linearVelocity
    return [float(p[0]), float(p[1]), float(b.angle), float(v[0]), float(v[1]), float(b.angularVelocity)]


def bodies(u):
    # Our order: hull, then leg -1 (thigh, shin), then leg +1 (thigh, shin); Gymnasium's `legs`
    # list is [thigh -1, shin -1, thigh +1, shin +1].
    return [body_state(b) for b in [u.hull] + list(u.legs)]


def terrain(u):
    """The ground polyline and the obstacle polygons the episode's bodies collide with."""
    import Box2D

    obstacles = []
    for t in u.terrain:
        for f in t.fixtures:
            if isinstance(f.shape, Box2D.b2PolygonShape):
                vs = [list(map(float, t.transform * v)) for v in f.shape.vertices]
                if len(vs) != 4:
                    raise ValueError(f"an obstacle with {len(vs)} vertices (the port's are quads)")
                obstacles.append(vs)
    return {"x": [float(x) for x in u.terrain_x], "y": [float(y) for y in u.terrain_y], "obstacles": obstacles}


def record(policy, seed, hardcore, max_steps=None, continuous=True):
    import gymnasium as gym

    env = gym.make("BipedalWalker-v3", hardcore=hardcore)
    try:
        obs, _ = env.reset(seed=seed)
        u = env.unwrapped
        # Box2D's time-of-impact handling (on in Gymnasium): off only to measure what it does.
        u.world.continuousPhysics = continuous
        ep = {"seed": seed, "terrain": terrain(u), "steps": []}
        ret = 0.0
        while True:
            before = bodies(u)
            action = [float(a) for a in policy(obs)]
            obs, reward, terminated, truncated, _ = env.step(action)
            ret += float(reward)
            ep["steps"].append({
                "bodies": before,
                "action": action,
                "contacts": [bool(u.legs[1].ground_contact), bool(u.legs[3].ground_contact)],
            })
            if terminated or truncated or len(ep["steps"]) == max_steps:
                ep["final"] = bodies(u)
                ep["return"] = ret
                ep["fell"] = bool(terminated) and float(reward) == gymnasium_eval.FALL_REWARD
                return ep
    finally:
        env.close()


def recording(policy_path, episodes, hardcore, continuous=True):
    """The file `wl replay --states` reads (`env::state_replay::Recording`)."""
    import gymnasium

    return {"format": FORMAT, "version": VERSION, "gymnasium": gymnasium.__version__, "policy": policy_path,
            "hardcore": hardcore, "continuous": continuous, "episodes": episodes}


def rounded(v, digits):
    if isinstance(v, float):
        return float(f"{v:.{digits}g}")
    if isinstance(v, list):
        return [rounded(x, digits) for x in v]
    if isinstance(v, dict):
        return {k: rounded(x, digits) for k, x in v.items()}
    return v


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--policy", required=True, help="a policy file written by `wl train` or the page")
    ap.add_argument("--episodes", type=int, default=1, help="episodes, on seeds first-seed.. (default 1)")
    ap.add_argument("--first-seed", type=int, default=0, help="first seed (default 0)")
    ap.add_argument("--hardcore", action="store_true", help="hardcore terrain")
    ap.add_argument("--max-steps", type=int, help="end each episode's recording after this many steps")
    ap.add_argument("--digits", type=int, help="round every number to this many significant digits (for a small fixture)")
    ap.add_argument("--no-continuous", action="store_true",
                    help="turn off Box2D's continuous collision (time-of-impact sub-steps), which Gymnasium leaves on")
    ap.add_argument("--out", required=True, help="where to write the recording (JSON)")
    a = ap.parse_args()
    if a.episodes < 1:
        print(f"--episodes {a.episodes}: give at least 1", file=sys.stderr)
        return 2
    if a.first_seed < 0:
        print(f"--first-seed {a.first_seed}: seeds are not negative", file=sys.stderr)
        return 2
    for flag, v in (("--max-steps", a.max_steps), ("--digits", a.digits)):
        if v is not None and v < 1:
            print(f"{flag} {v}: give at least 1", file=sys.stderr)
            return 2
    try:
        meta, policy = gymnasium_eval.load(a.policy)
    except gymnasium_eval.PolicyError as e:
        print(f"{a.policy}: {e}", file=sys.stderr)
        return 2
    eps = [record(policy, s, a.hardcore, a.max_steps, not a.no_continuous)
           for s in range(a.first_seed, a.first_seed + a.episodes)]
    if a.digits:
        eps = rounded(eps, a.digits)
    out = recording(a.policy, eps, a.hardcore, not a.no_continuous)
    with open(a.out, "w", encoding="utf-8") as f:
        json.dump(out, f)
    for e in eps:
        end = "fell" if e["fell"] else ("cut at --max-steps" if len(e["steps"]) == a.max_steps else "did not fall")
        print(f"seed {e['seed']}: {len(e['steps'])} steps, return {e['return']:.1f}, {end}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
