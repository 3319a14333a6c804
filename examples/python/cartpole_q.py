"""Report 002's CartPole Q-learning (6 bins per dimension) with rltui watching.

Plain numpy over real Gymnasium; the lines marked `# rltui` are what rltui adds. This one
uses the Monitor itself, not the wrapper: the loop reports its steps and episodes.

    rltui run -- python examples/python/cartpole_q.py

Settings as the report's Table 5: alpha 0.1, gamma 0.99, epsilon 1.0 decaying by 0.995 an
episode to 0.01, 2000 episodes, then 200 greedy test episodes. The arrows change alpha,
gamma and the decay (epsilon itself is the loop's, reported with each episode).
"""
import argparse

import gymnasium as gym
import numpy as np

import rltui  # rltui

BINS = 6
LOW = np.array([-2.4, -3.0, -0.418, -3.5])
HIGH = np.array([2.4, 3.0, 0.418, 3.5])


def discretize(obs):
    ratios = (np.clip(obs, LOW, HIGH) - LOW) / (HIGH - LOW)
    return tuple(np.minimum((ratios * BINS).astype(int), BINS - 1))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--episodes", type=int, default=2000)
    ap.add_argument("--test-episodes", type=int, default=200)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()

    env = gym.make("CartPole-v1")
    rng = np.random.default_rng(args.seed)
    mon = rltui.Monitor(env="CartPole-v1", name="cartpole-q", episodes=args.episodes,  # rltui
                        params={"alpha": 0.1, "gamma": 0.99, "decay": (0.995, 0.9, 1.0)})
    p = mon.params
    q = np.zeros((BINS,) * 4 + (env.action_space.n,))
    mon.table(q)  # rltui: the heatmap (pole angle against its velocity), and `s` saves it
    epsilon = 1.0
    for episode in range(args.episodes):
        obs, _ = env.reset(seed=args.seed + episode)
        s, done, ret, t = discretize(obs), False, 0.0, 0
        while not done:
            a = int(rng.integers(2)) if rng.random() < epsilon else int(np.argmax(q[s]))
            obs, r, terminated, truncated, _ = env.step(a)
            s2 = discretize(obs)
            target = r + (0.0 if terminated else p["gamma"] * np.max(q[s2]))
            q[s + (a,)] += p["alpha"] * (target - q[s + (a,)])
            s, done, ret, t = s2, terminated or truncated, ret + r, t + 1
            mon.step(obs=obs, action=a, reward=r, done=done, ret=ret, t=t)  # rltui
        mon.episode(ret, t, epsilon=epsilon, success=float(truncated and not terminated))  # rltui
        epsilon = max(0.01, epsilon * p["decay"])
        if mon.should_stop:  # rltui
            break
    test = []
    for i in range(args.test_episodes):
        obs, _ = env.reset(seed=10_000 + i)
        done, ret = False, 0.0
        while not done:
            obs, r, terminated, truncated, _ = env.step(int(np.argmax(q[discretize(obs)])))
            done, ret = terminated or truncated, ret + r
        test.append(ret)
    print(f"test: {len(test)} greedy episodes, mean return {np.mean(test):.1f}", flush=True)
    mon.close()  # rltui: the final table goes into the run folder


if __name__ == "__main__":
    main()
