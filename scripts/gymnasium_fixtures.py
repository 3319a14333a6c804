#!/usr/bin/env python3
"""Makes the Gymnasium fixtures in tests/fixtures/gymnasium again from the real Gymnasium 1.4.0.

Each trajectory keeps its recipe (the environment, its kwargs and time limit, how it starts,
and the actions taken, which were chosen by the policy its `note` describes); everything
Gymnasium computes from that recipe (every observation, internal state, reward, flag and
Taxi action mask) is computed again here. Transition tables are read from `env.unwrapped.P`.

    python3 -m venv .venv-fixtures && .venv-fixtures/bin/pip install gymnasium==1.4.0 numpy
    .venv-fixtures/bin/python scripts/gymnasium_fixtures.py --check   # compare, change nothing
    .venv-fixtures/bin/python scripts/gymnasium_fixtures.py --write   # rewrite the files

`--check` exits 1 naming the first value that differs; `cargo test --test gym_parity` then
replays the files against rltui's environments.
"""

import argparse
import glob
import hashlib
import json
import os
import re
import sys

import gymnasium as gym
import numpy as np

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")
DIR = os.path.join(ROOT, "tests", "fixtures", "gymnasium")
TOY = ("Taxi", "FrozenLake", "CliffWalking")


def make(record):
    kwargs = dict(record["kwargs"])
    limit = record.get("max_episode_steps")
    env = gym.make(record["env"], max_episode_steps=limit, **kwargs) if limit else gym.make(
        record["env"], **kwargs
    )
    return env


def state_of(env, toy):
    u = env.unwrapped
    return int(u.s) if toy else [float(x) for x in np.asarray(u.state, dtype=np.float64)]


def obs_of(obs, toy):
    return int(obs) if toy else [float(x) for x in np.asarray(obs, dtype=np.float32)]


def start(env, record, toy):
    """Resets as the recipe says: `reset(seed=N)` from the note, else the recorded state."""
    m = re.search(r"reset\(seed=(\d+)\)", record["note"])
    obs, info = env.reset(seed=int(m.group(1)) if m else 0)
    if not m:
        u = env.unwrapped
        if toy:
            u.s = int(record["start_state"])
            obs = u.s
        else:
            u.state = np.array(record["start_state"], dtype=np.float64)
            obs = u._get_ob() if hasattr(u, "_get_ob") else np.array(u.state, dtype=np.float32)
        if "action_mask" in info:
            info = {"action_mask": u.action_mask(u.s)}
    return obs, info


def replay_cards(record):
    """A card game's episode: Gymnasium's own Blackjack, its `draw_card` fed the recorded
    cards in order (numpy's draws cannot be had any other way)."""
    import gymnasium.envs.toy_text.blackjack as bj

    deck = list(record["cards"])
    original = bj.draw_card
    bj.draw_card = lambda np_random: deck.pop(0)
    try:
        env = gym.make(record["env"], **record["kwargs"])
        obs, _ = env.reset(seed=0)
        out = dict(record)
        out["start_obs"] = [int(x) for x in obs]
        steps = []
        for s in record["steps"]:
            obs, reward, terminated, truncated, _ = env.step(s["action"])
            steps.append({
                "action": s["action"],
                "obs": [int(x) for x in obs],
                "reward": float(reward),
                "terminated": bool(terminated),
                "truncated": bool(truncated),
            })
        out["steps"] = steps
        out["player"] = [int(c) for c in env.unwrapped.player]
        out["dealer"] = [int(c) for c in env.unwrapped.dealer]
        if deck:
            raise SystemExit(f"{record['id']}: {len(deck)} recorded cards were not drawn")
        return out
    finally:
        bj.draw_card = original


def replay(record):
    if "cards" in record:
        return replay_cards(record)
    toy = record["env"].startswith(TOY)
    env = make(record)
    obs, info = start(env, record, toy)
    out = dict(record)
    out["start_state"] = state_of(env, toy)
    out["start_obs"] = obs_of(obs, toy)
    if "start_action_mask" in record:
        out["start_action_mask"] = [int(x) for x in info["action_mask"]]
    steps = []
    for s in record["steps"]:
        obs, reward, terminated, truncated, info = env.step(s["action"])
        step = {
            "action": s["action"],
            "obs": obs_of(obs, toy),
            "state": state_of(env, toy),
            "reward": int(reward) if toy and float(reward).is_integer() and isinstance(s["reward"], int) else float(reward),
            "terminated": bool(terminated),
            "truncated": bool(truncated),
        }
        if "action_mask" in s:
            step["action_mask"] = [int(x) for x in info["action_mask"]]
        steps.append(step)
    out["steps"] = steps
    return out


def table(record):
    env = gym.make(record["env"], **record["kwargs"])
    u = env.unwrapped
    out = dict(record)
    out["P"] = [
        [[[float(p), int(s2), r if isinstance(r, int) else float(r), bool(d)] for (p, s2, r, d) in u.P[s][a]]
         for a in range(u.action_space.n)]
        for s in range(u.observation_space.n)
    ]
    out["initial_state_distrib"] = [float(x) for x in np.asarray(u.initial_state_distrib)]
    return out


def first_difference(a, b, path=""):
    if type(a) is not type(b) and not (isinstance(a, (int, float)) and isinstance(b, (int, float))):
        return f"{path}: {a!r} != {b!r}"
    if isinstance(a, dict):
        for k in sorted(set(a) | set(b)):
            d = first_difference(a.get(k), b.get(k), f"{path}.{k}")
            if d:
                return d
    elif isinstance(a, list):
        if len(a) != len(b):
            return f"{path}: {len(a)} items != {len(b)}"
        for i, (x, y) in enumerate(zip(a, b)):
            d = first_difference(x, y, f"{path}[{i}]")
            if d:
                return d
    elif a != b:
        return f"{path}: {a!r} != {b!r}"
    return None


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    mode = ap.add_mutually_exclusive_group(required=True)
    mode.add_argument("--check", action="store_true")
    mode.add_argument("--write", action="store_true")
    args = ap.parse_args()
    if gym.__version__ != "1.4.0":
        sys.exit(f"the fixtures are Gymnasium 1.4.0's; this is {gym.__version__}")
    manifest_path = os.path.join(DIR, "MANIFEST.json")
    manifest = json.load(open(manifest_path))
    failed = False
    for path in sorted(glob.glob(os.path.join(DIR, "*.json*"))):
        name = os.path.basename(path)
        if name == "MANIFEST.json":
            continue
        if name.endswith(".traj.jsonl"):
            old = [json.loads(l) for l in open(path) if l.strip()]
            new = [replay(r) for r in old]
            text = "".join(json.dumps(r, separators=(",", ":")) + "\n" for r in new)
        else:
            old = json.load(open(path))
            new = table(old)
            text = json.dumps(new, separators=(",", ":")) + "\n"
        diff = first_difference(old, new, name)
        if args.check:
            print(f"{name}: {'differs at ' + diff if diff else 'same'}")
            failed |= diff is not None
            continue
        with open(path, "w") as f:
            f.write(text)
        entry = manifest["files"].setdefault(name, {})
        entry["sha256"] = hashlib.sha256(text.encode()).hexdigest()
        if name.endswith(".traj.jsonl"):
            entry["kind"] = "trajectories"
            entry["envs"] = sorted({r["env"] for r in new})
            entry["trajectories"] = len(new)
            entry["steps"] = sum(len(r["steps"]) for r in new)
            entry["terminated"] = sum(r["steps"][-1]["terminated"] for r in new if r["steps"])
            entry["truncated"] = sum(r["steps"][-1]["truncated"] for r in new if r["steps"])
        print(f"wrote {name}")
    if args.write:
        manifest["versions"]["gymnasium"] = gym.__version__
        manifest["versions"]["numpy"] = np.__version__
        with open(manifest_path, "w") as f:
            json.dump(manifest, f, indent=1, sort_keys=True)
            f.write("\n")
    sys.exit(1 if failed else 0)


if __name__ == "__main__":
    main()
