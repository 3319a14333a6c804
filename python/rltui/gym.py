"""A Gymnasium wrapper that reports to rltui by itself, in the spirit of
``RecordEpisodeStatistics``: a plain loop needs two added lines.

    env = rltui.wrap(gym.make("Taxi-v3"), params={"alpha": 0.1, "epsilon": 0.1})
    alpha = env.monitor.params["alpha"]        # live
    env.metrics["epsilon"] = epsilon           # reported with the episode's end
"""

import gymnasium as gym

from . import Monitor


class RltuiWrapper(gym.Wrapper):
    def __init__(self, env, monitor=None, **monitor_kwargs):
        super().__init__(env)
        if monitor is None:
            spec = getattr(env, "spec", None)
            monitor_kwargs.setdefault("env", spec.id if spec is not None else None)
            monitor = Monitor(**monitor_kwargs)
        self.monitor = monitor
        #: Metrics sent with each episode's end (epsilon, loss, ...): set them as they change.
        self.metrics = {}
        self._ret = 0.0
        self._len = 0

    def reset(self, **kwargs):
        obs, info = self.env.reset(**kwargs)
        self._ret = 0.0
        self._len = 0
        mon = self.monitor
        if mon._gate:
            mon.step(obs, None, None, False, 0.0, 0)
        return obs, info

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        self._ret += reward
        self._len += 1
        mon = self.monitor
        if mon._gate:
            mon.step(obs, action, reward, terminated or truncated, self._ret, self._len)
        if terminated or truncated:
            mon.episode(self._ret, self._len, **self.metrics)
        return obs, reward, terminated, truncated, info

    def close(self):
        self.monitor.close()
        return super().close()
