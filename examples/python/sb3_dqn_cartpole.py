"""Stable-Baselines3's DQN on CartPole-v1 with rltui watching: one callback.

    rltui run -- python examples/python/sb3_dqn_cartpole.py

On the screen the arrows change `learning_rate` and `exploration_rate`; the change replaces
SB3's schedule and reaches its optimizer at the next update. Without rltui it runs as before.
"""
import argparse
import os

import gymnasium as gym
from stable_baselines3 import DQN
from stable_baselines3.common.monitor import Monitor

from rltui.sb3 import RltuiCallback


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--timesteps", type=int, default=50_000)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--monitor-dir", default=os.environ.get("RLTUI_RUN_DIR", "."),
                    help="where SB3's monitor.csv goes (default: the rltui run folder)")
    ap.add_argument("--log-updates", action="store_true",
                    help="print the optimizer's learning rate at every update")
    args = ap.parse_args()

    env = Monitor(gym.make("CartPole-v1"), os.path.join(args.monitor_dir, "monitor.csv"))
    model = DQN("MlpPolicy", env, learning_rate=1e-3, buffer_size=20_000, learning_starts=500,
                batch_size=64, train_freq=4, target_update_interval=500,
                exploration_fraction=0.3, exploration_final_eps=0.05, seed=args.seed, verbose=0)
    if args.log_updates:
        train = model.train

        def logged(gradient_steps, batch_size=100):
            train(gradient_steps, batch_size)
            lr = model.policy.optimizer.param_groups[0]["lr"]
            print(f"update at step {model.num_timesteps}: lr {lr}", flush=True)

        model.train = logged
    model.learn(total_timesteps=args.timesteps, callback=RltuiCallback(verbose=1))
    env.close()


if __name__ == "__main__":
    main()
