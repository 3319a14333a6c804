"""Q-learning on RBF features with scikit-learn, the reports' loop (StandardScaler fitted on
observation_space.sample(), a FeatureUnion of RBFSamplers, one SGDRegressor per action).

    python benches/python/rbf_q.py --env MountainCar-v0 --episodes 300 --train-limit 1000

Prints one JSON line: training steps/s and the last-100 and evaluation returns, to compare
with `rltui --preset mountaincar_rbf_q --headless --json`.
"""
import argparse
import json
import time

import gymnasium as gym
import numpy as np
from sklearn.kernel_approximation import RBFSampler
from sklearn.linear_model import SGDRegressor
from sklearn.pipeline import FeatureUnion
from sklearn.preprocessing import StandardScaler


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--env", default="MountainCar-v0")
    ap.add_argument("--episodes", type=int, default=300)
    ap.add_argument("--train-limit", type=int, default=None)
    ap.add_argument("--eval-limit", type=int, default=None)
    ap.add_argument("--components", type=int, default=100)
    ap.add_argument("--lr", type=float, default=0.01)
    ap.add_argument("--gamma", type=float, default=0.99)
    ap.add_argument("--eval-episodes", type=int, default=100)
    ap.add_argument("--eval-epsilon", type=float, default=0.05)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    np.random.seed(args.seed)
    kw = {} if args.train_limit is None else {"max_episode_steps": args.train_limit}
    env = gym.make(args.env, **kw)
    env.observation_space.seed(args.seed)
    env.action_space.seed(args.seed)
    samples = np.array([env.observation_space.sample() for _ in range(10000)])
    scaler = StandardScaler().fit(samples)
    union = FeatureUnion([
        (f"rbf{g}", RBFSampler(gamma=g, n_components=args.components, random_state=args.seed + i))
        for i, g in enumerate([5.0, 2.0, 1.0, 0.5])
    ])
    union.fit(scaler.transform(samples))
    feat = lambda s: union.transform(scaler.transform([s]))
    n = env.action_space.n
    obs0, _ = env.reset(seed=args.seed)
    models = []
    for _ in range(n):
        m = SGDRegressor(learning_rate="constant", eta0=args.lr)
        m.partial_fit(feat(obs0), [0])
        models.append(m)
    predict_x = lambda x: np.array([m.predict(x)[0] for m in models])
    predict = lambda s: predict_x(feat(s))

    returns, steps = [], 0
    t0 = time.perf_counter()
    for ep in range(args.episodes):
        eps = 0.1 * 0.97 ** ep
        s, _ = env.reset()
        x = feat(s)  # each observation featurised once
        done, total = False, 0.0
        while not done:
            a = env.action_space.sample() if np.random.random() < eps else int(np.argmax(predict_x(x)))
            s2, r, term, trunc, _ = env.step(a)
            x2 = feat(s2)
            target = r if term else r + args.gamma * np.max(predict_x(x2))
            models[a].partial_fit(x, [target])
            s, x, total, steps, done = s2, x2, total + r, steps + 1, term or trunc
        returns.append(total)
    wall = time.perf_counter() - t0
    kw = {} if args.eval_limit is None else {"max_episode_steps": args.eval_limit}
    eval_env = gym.make(args.env, **kw)
    ev = []
    for e in range(args.eval_episodes):
        s, _ = eval_env.reset(seed=10_000 + e)
        done, total = False, 0.0
        while not done:
            a = (eval_env.action_space.sample() if np.random.random() < args.eval_epsilon
                 else int(np.argmax(predict(s))))
            s, r, term, trunc, _ = eval_env.step(a)
            total, done = total + r, term or trunc
        ev.append(total)
    print(json.dumps({"env": args.env, "episodes": args.episodes, "steps": steps, "wall_s": wall,
                      "steps_per_s": steps / wall,
                      "train_mean_return_last100": float(np.mean(returns[-100:])),
                      "eval_mean_return": float(np.mean(ev))}))


if __name__ == "__main__":
    main()
