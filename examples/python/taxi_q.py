"""Report 001's Taxi loop (the "Q-learning from scratch" tutorial) with rltui watching.

Plain numpy over real Gymnasium; the lines marked `# rltui` are all it takes:

    rltui run -- python examples/python/taxi_q.py              # the screen
    rltui run --headless -- python examples/python/taxi_q.py   # a run folder, no screen
    python examples/python/taxi_q.py                           # as before: no rltui

On the screen, space pauses the loop, the arrows change alpha, gamma or epsilon (the loop
reads them live), s saves the Q-table as qtable.npy, q stops the loop cleanly.
"""
import argparse
import random
import sys
import time

import gymnasium as gym
import numpy as np

import rltui  # rltui

# Gymnasium 1.4 refuses Taxi-v3 as deprecated; v4's default dynamics are v3's.
TAXI = "Taxi-v4" if "Taxi-v4" in gym.registry else "Taxi-v3"


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--episodes", type=int, default=10_000)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--returns", help="write each episode's return here, one per line")
    ap.add_argument("--table", help="save the final Q-table here (numpy .npy)")
    ap.add_argument("--plain", action="store_true",
                    help="the tutorial's loop alone, without rltui's lines (what the cost "
                         "benchmark, scripts/bench_run_cost.py, compares with)")
    args = ap.parse_args()

    # The tutorial's raw env: no 200-step time limit.
    env = gym.make(TAXI).unwrapped
    if args.plain:
        params = {"alpha": 0.1, "gamma": 0.6, "epsilon": 0.1}
    else:
        env = rltui.wrap(env, params={"alpha": 0.1, "gamma": 0.6, "epsilon": 0.1},  # rltui
                         name="taxi-tutorial", episodes=args.episodes)              # rltui
        params = env.monitor.params
    random.seed(args.seed)
    env.action_space.seed(args.seed)
    env.reset(seed=args.seed)

    q_table = np.zeros([env.observation_space.n, env.action_space.n])
    if not args.plain:
        env.monitor.table(q_table)  # rltui: the heatmap, and `s` saves it
    returns = []
    started = time.perf_counter()
    for i in range(1, args.episodes + 1):
        alpha, gamma, epsilon = params["alpha"], params["gamma"], params["epsilon"]
        state, info = env.reset()
        done, ret = False, 0
        while not done:
            if random.uniform(0, 1) < epsilon:
                action = env.action_space.sample()
            else:
                action = np.argmax(q_table[state])
            next_state, reward, terminated, truncated, info = env.step(action)
            done = terminated or truncated
            old_value = q_table[state, action]
            next_max = np.max(q_table[next_state])
            q_table[state, action] = (1 - alpha) * old_value + alpha * (reward + gamma * next_max)
            state = next_state
            ret += reward
        returns.append(ret)
        if not args.plain:
            for name in env.monitor.changed:  # rltui: what the keys changed, logged by the loop
                print(f"episode {i}: now {name} = {params[name]} (from episode {i + 1} on)", flush=True)
            if env.monitor.should_stop:  # rltui: q asks the loop to stop
                print(f"stopped after episode {i}, as asked", flush=True)
                break
        if i % 1000 == 0:
            print(f"episode {i}: mean return of the last 1000 {np.mean(returns[-1000:]):.2f}", flush=True)
    wall = time.perf_counter() - started
    print(f"trained {len(returns)} episodes in {wall:.3f} s", file=sys.stderr, flush=True)
    if args.returns:
        with open(args.returns, "w") as f:
            f.writelines(f"{r!r}\n" for r in returns)
    if args.table:
        np.save(args.table, q_table)
    if not args.plain:
        env.close()


if __name__ == "__main__":
    main()
