"""Makes the event files and monitor file in tests/fixtures/tensorboard/ with the real writers,
and beside each the scalars it holds (expected.json), which tests/cli_watch.rs reads back.

Run once, by hand, with a Python that has torch, tensorboardX and stable-baselines3:

    python tests/python/tb_fixtures.py tests/fixtures/tensorboard

The files are committed; CI reads them without Python.
"""

import glob
import json
import math
import os
import shutil
import sys

import numpy as np


def f32(x):
    return float(np.float32(x))


def curves(step):
    """The scalars of one step: a rising return, a decaying epsilon, a falling loss."""
    ret = -200.0 + 150.0 * (1.0 - math.exp(-step / 30.0)) + 7.0 * math.sin(step)
    eps = max(0.05, 0.995**step)
    loss = 1.0 / (1.0 + step) + 0.01 * math.cos(step * 0.7)
    return {"charts/episodic_return": ret, "charts/epsilon": eps, "losses/td_loss": loss}


def rename(folder):
    # Neutral names (no host of this machine), still sorted as the writers started them.
    for i, path in enumerate(sorted(glob.glob(os.path.join(folder, "events.out.tfevents.*")))):
        os.rename(path, os.path.join(folder, f"events.out.tfevents.{1765800000 + i}.fixture"))


def torch_writer(out, expected, name, **style):
    """PyTorch's writer: `simple_value` by default; `new_style=True` writes TensorFlow 2's
    tensor form (a float32 tensor), with `double_precision=True` a float64 one."""
    from torch.utils.tensorboard import SummaryWriter

    folder = os.path.join(out, name)
    w = SummaryWriter(folder)
    w.add_text("config", "made by tests/python/tb_fixtures.py", 0)
    double = style.get("double_precision", False)
    for step in range(0, 6000, 100):
        for tag, v in curves(step // 100).items():
            w.add_scalar(tag, v, step, **style)
            expected.setdefault(name, {}).setdefault(tag, []).append(
                [step, float(v) if double else f32(v)]
            )
        if step % 1000 == 0:
            w.add_histogram("weights", np.random.default_rng(step).normal(size=100), step)
    w.close()
    rename(folder)


def tensorboardx_writer(out, expected):
    from tensorboardX import SummaryWriter

    folder = os.path.join(out, "tbx")
    w = SummaryWriter(folder)
    for step in range(50):
        for tag, v in curves(step).items():
            w.add_scalar(tag, v, step)
            expected.setdefault("tbx", {}).setdefault(tag, []).append([step, f32(v)])
    w.add_text("notes", "not a scalar", 49)
    w.close()
    rename(folder)


def sb3_monitor(out, expected):
    import gymnasium as gym
    from stable_baselines3.common.monitor import Monitor

    folder = os.path.join(out, "sb3")
    os.makedirs(folder, exist_ok=True)
    env = Monitor(gym.make("CartPole-v1"), os.path.join(folder, "monitor.csv"))
    rng = np.random.default_rng(0)
    steps = 0
    env.reset(seed=0)
    runs = expected.setdefault("sb3/monitor.csv", {})
    for _ in range(20):
        done = False
        ret, length = 0.0, 0
        while not done:
            _, r, term, trunc, _ = env.step(int(rng.integers(2)))
            ret += r
            length += 1
            done = term or trunc
        steps += length
        runs.setdefault("episode/return", []).append([steps, ret])
        runs.setdefault("episode/length", []).append([steps, float(length)])
        env.reset()
    env.close()


def sb3_tensorboard(out, expected):
    """Stable-Baselines3's own TensorBoard log (a short DQN), its scalars as TensorBoard's
    EventAccumulator reads them."""
    from stable_baselines3 import DQN
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    folder = os.path.join(out, "sb3_dqn")
    model = DQN("MlpPolicy", "CartPole-v1", learning_starts=200, seed=0, verbose=0,
                tensorboard_log=folder)
    model.learn(3000, tb_log_name="run")
    run = os.path.join(folder, "run_1")
    rename(run)
    acc = EventAccumulator(run, size_guidance={"scalars": 0})
    acc.Reload()
    expected["sb3_dqn/run_1"] = {
        tag: [[e.step, e.value] for e in acc.Scalars(tag)] for tag in acc.Tags()["scalars"]
    }


def main():
    out = sys.argv[1]
    shutil.rmtree(out, ignore_errors=True)
    os.makedirs(out)
    expected = {}
    torch_writer(out, expected, "torch")
    torch_writer(out, expected, "torch_tensor", new_style=True)
    torch_writer(out, expected, "torch_double", new_style=True, double_precision=True)
    tensorboardx_writer(out, expected)
    sb3_monitor(out, expected)
    sb3_tensorboard(out, expected)
    with open(os.path.join(out, "expected.json"), "w") as f:
        json.dump(expected, f, indent=1, sort_keys=True)


if __name__ == "__main__":
    main()
