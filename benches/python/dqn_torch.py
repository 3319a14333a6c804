"""DQN on CartPole-v1 with PyTorch on the CPU: the network, batch, optimiser and loop of
rltui's `cartpole_dqn` preset (4-128-128-2 ReLU, Adam lr 1e-3, batch 64, replay 10,000,
warm-up 1000, one update per step, Huber loss, target network every 10 episodes).

    python benches/python/dqn_torch.py --episodes 150

Prints one JSON line with environment steps per second over the run; compare with
`rltui --preset cartpole_dqn --episodes 150 --headless --json` (its `steps_per_s`).
"""
import argparse
import json
import random
import time

import gymnasium as gym
import numpy as np
import torch
from torch import nn


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--episodes", type=int, default=150)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--threads", type=int, default=1)
    args = ap.parse_args()
    torch.set_num_threads(args.threads)
    torch.set_flush_denormal(True)
    random.seed(args.seed)
    np.random.seed(args.seed)
    torch.manual_seed(args.seed)
    env = gym.make("CartPole-v1")
    net = lambda: nn.Sequential(nn.Linear(4, 128), nn.ReLU(), nn.Linear(128, 128), nn.ReLU(),
                                nn.Linear(128, 2))
    online, target = net(), net()
    target.load_state_dict(online.state_dict())
    opt = torch.optim.Adam(online.parameters(), lr=1e-3)
    loss_fn = nn.SmoothL1Loss()
    cap, batch, warmup, gamma = 10_000, 64, 1000, 0.99
    obs_buf = np.zeros((cap, 4), np.float32)
    next_buf = np.zeros((cap, 4), np.float32)
    act_buf = np.zeros(cap, np.int64)
    rew_buf = np.zeros(cap, np.float32)
    term_buf = np.zeros(cap, np.float32)
    n = head = steps = updates = 0
    eps = 1.0
    returns = []
    t0 = time.perf_counter()
    for ep in range(args.episodes):
        s, _ = env.reset(seed=args.seed + ep)
        done, total = False, 0.0
        while not done:
            if random.random() < eps:
                a = env.action_space.sample()
            else:
                with torch.no_grad():
                    a = int(online(torch.as_tensor(s)).argmax())
            s2, r, term, trunc, _ = env.step(a)
            obs_buf[head], next_buf[head], act_buf[head] = s, s2, a
            rew_buf[head], term_buf[head] = r, float(term)
            head = (head + 1) % cap
            n = min(n + 1, cap)
            steps += 1
            if steps >= warmup and n >= batch:
                idx = np.random.randint(0, n, batch)
                x = torch.as_tensor(obs_buf[idx])
                x2 = torch.as_tensor(next_buf[idx])
                with torch.no_grad():
                    y = torch.as_tensor(rew_buf[idx]) + gamma * (
                        1 - torch.as_tensor(term_buf[idx])) * target(x2).max(1).values
                q = online(x).gather(1, torch.as_tensor(act_buf[idx]).unsqueeze(1)).squeeze(1)
                loss = loss_fn(q, y)
                opt.zero_grad()
                loss.backward()
                opt.step()
                updates += 1
            s, total, done = s2, total + r, term or trunc
        returns.append(total)
        eps = max(0.01, eps * 0.995)
        if (ep + 1) % 10 == 0:
            target.load_state_dict(online.state_dict())
    wall = time.perf_counter() - t0
    print(json.dumps({"episodes": args.episodes, "steps": steps, "updates": updates,
                      "wall_s": wall, "steps_per_s": steps / wall, "threads": args.threads,
                      "mean_return_last100": float(np.mean(returns[-100:]))}))


if __name__ == "__main__":
    main()
