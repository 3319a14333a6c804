"""A CleanRL-style DQN (one file, settings beside the algorithm, as CleanRL's dqn.py) on
CartPole-v1, with rltui watching. The lines marked `# rltui` are what rltui adds.

    rltui run -- python examples/python/cleanrl_dqn.py

The arrows change the learning rate (it reaches Adam at once), the discount and the final
epsilon of the linear schedule; q stops the loop cleanly.
"""
import argparse
import random
import time

import gymnasium as gym
import numpy as np
import torch
import torch.nn as nn
import torch.nn.functional as F

import rltui  # rltui


def parse_args():
    p = argparse.ArgumentParser()
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--total-timesteps", type=int, default=100_000)
    p.add_argument("--learning-rate", type=float, default=2.5e-4)
    p.add_argument("--buffer-size", type=int, default=10_000)
    p.add_argument("--gamma", type=float, default=0.99)
    p.add_argument("--target-network-frequency", type=int, default=500)
    p.add_argument("--batch-size", type=int, default=128)
    p.add_argument("--start-e", type=float, default=1.0)
    p.add_argument("--end-e", type=float, default=0.05)
    p.add_argument("--exploration-fraction", type=float, default=0.5)
    p.add_argument("--learning-starts", type=int, default=10_000)
    p.add_argument("--train-frequency", type=int, default=10)
    return p.parse_args()


class QNetwork(nn.Module):
    def __init__(self, env):
        super().__init__()
        self.network = nn.Sequential(
            nn.Linear(int(np.prod(env.observation_space.shape)), 120), nn.ReLU(),
            nn.Linear(120, 84), nn.ReLU(),
            nn.Linear(84, env.action_space.n),
        )

    def forward(self, x):
        return self.network(x)


def linear_schedule(start_e, end_e, duration, t):
    slope = (end_e - start_e) / duration
    return max(slope * t + start_e, end_e)


def main():
    args = parse_args()
    random.seed(args.seed)
    np.random.seed(args.seed)
    torch.manual_seed(args.seed)
    torch.set_num_threads(1)
    env = gym.wrappers.RecordEpisodeStatistics(gym.make("CartPole-v1"))
    env.action_space.seed(args.seed)

    q_network = QNetwork(env)
    optimizer = torch.optim.Adam(q_network.parameters(), lr=args.learning_rate)
    target_network = QNetwork(env)
    target_network.load_state_dict(q_network.state_dict())

    def on_change(name, old, new):  # rltui: a learning rate changed by key reaches Adam now
        if name == "learning_rate":
            for group in optimizer.param_groups:
                group["lr"] = new
        print(f"{name}: {old} -> {new}", flush=True)

    mon = rltui.Monitor(env="CartPole-v1", name="cleanrl-dqn", on_change=on_change,  # rltui
                        params={"learning_rate": args.learning_rate, "gamma": args.gamma,
                                "end_e": (args.end_e, 0.0, 1.0)})
    p = mon.params

    obs_dim = int(np.prod(env.observation_space.shape))
    buf_obs = np.zeros((args.buffer_size, obs_dim), np.float32)
    buf_next = np.zeros_like(buf_obs)
    buf_act = np.zeros(args.buffer_size, np.int64)
    buf_rew = np.zeros(args.buffer_size, np.float32)
    buf_done = np.zeros(args.buffer_size, np.float32)
    size = 0
    loss_value = None

    start_time = time.time()
    obs, _ = env.reset(seed=args.seed)
    for global_step in range(args.total_timesteps):
        epsilon = linear_schedule(args.start_e, p["end_e"],
                                  args.exploration_fraction * args.total_timesteps, global_step)
        if random.random() < epsilon:
            action = env.action_space.sample()
        else:
            with torch.no_grad():
                action = int(torch.argmax(q_network(torch.as_tensor(obs)[None]), dim=1)[0])
        next_obs, reward, terminated, truncated, info = env.step(action)
        mon.step(obs=next_obs, action=action, reward=reward, done=terminated or truncated)  # rltui
        i = global_step % args.buffer_size
        buf_obs[i], buf_next[i], buf_act[i] = obs, next_obs, action
        buf_rew[i], buf_done[i] = reward, float(terminated)
        size = min(size + 1, args.buffer_size)
        obs = next_obs
        if terminated or truncated:
            ep = info["episode"]
            metrics = {"epsilon": epsilon, "success": float(truncated and not terminated)}
            if loss_value is not None:
                metrics["loss"] = loss_value
            mon.episode(float(ep["r"]), int(ep["l"]), **metrics)  # rltui
            obs, _ = env.reset()
            if mon.should_stop:  # rltui
                print(f"stopped at step {global_step}, as asked", flush=True)
                break

        if global_step > args.learning_starts and global_step % args.train_frequency == 0:
            idx = np.random.randint(0, size, args.batch_size)
            with torch.no_grad():
                target_max, _ = target_network(torch.as_tensor(buf_next[idx])).max(dim=1)
                td_target = torch.as_tensor(buf_rew[idx]) + p["gamma"] * target_max * (
                    1 - torch.as_tensor(buf_done[idx]))
            old_val = q_network(torch.as_tensor(buf_obs[idx])).gather(
                1, torch.as_tensor(buf_act[idx])[:, None]).squeeze()
            loss = F.mse_loss(td_target, old_val)
            loss_value = float(loss)
            optimizer.zero_grad()
            loss.backward()
            optimizer.step()
        if global_step % args.target_network_frequency == 0:
            target_network.load_state_dict(q_network.state_dict())
    print(f"SPS: {int(global_step / (time.time() - start_time))}", flush=True)
    mon.close()
    env.close()


if __name__ == "__main__":
    main()
