"""Three Python programs' logs written at once, live, for tests/cli_watch.rs: PyTorch's
SummaryWriter in LOGDIR/torch, tensorboardX's in LOGDIR/tbx, and Stable-Baselines3's Monitor
(on gymnasium's CartPole-v1, random actions) in LOGDIR/sb3/monitor.csv. Each writes and
flushes a little every tenth of a second for SECONDS, then closes.

    python tests/python/live_writers.py LOGDIR SECONDS
"""

import math
import os
import sys
import time

import gymnasium as gym
import numpy as np
from stable_baselines3.common.monitor import Monitor
from tensorboardX import SummaryWriter as XWriter
from torch.utils.tensorboard import SummaryWriter as TorchWriter


def main():
    logdir, seconds = sys.argv[1], float(sys.argv[2])
    torch_w = TorchWriter(os.path.join(logdir, "torch"), flush_secs=1)
    tbx_w = XWriter(os.path.join(logdir, "tbx"), flush_secs=1)
    os.makedirs(os.path.join(logdir, "sb3"), exist_ok=True)
    env = Monitor(gym.make("CartPole-v1"), os.path.join(logdir, "sb3", "monitor.csv"))
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    start = time.time()
    step = 0
    while time.time() - start < seconds:
        ret = -200.0 + 150.0 * (1.0 - math.exp(-step / 30.0))
        for w in (torch_w, tbx_w):
            w.add_scalar("charts/episodic_return", ret, step * 100)
            w.add_scalar("charts/epsilon", max(0.05, 0.99**step), step * 100)
            w.flush()
        # One CartPole episode a tick, random actions; Monitor writes its line at the end.
        done = False
        while not done:
            _, _, term, trunc, _ = env.step(int(rng.integers(2)))
            done = term or trunc
        env.reset()
        step += 1
        time.sleep(0.1)
    torch_w.close()
    tbx_w.close()
    env.close()
    print(f"wrote {step} steps", flush=True)


if __name__ == "__main__":
    main()
