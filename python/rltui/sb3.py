"""Stable-Baselines3 on rltui's screen: ``model.learn(..., callback=RltuiCallback())``.

Episodes come from SB3's ``Monitor`` info (wrap the env in ``stable_baselines3.common.monitor
.Monitor``, as ``make_vec_env`` does); the learning rate, DQN's exploration rate and the loss
when SB3 has logged one go with each. ``learning_rate`` and, for DQN, ``exploration_rate`` are
steerable: a change replaces SB3's schedule with that constant and sets the optimizer's rate
at once, so the next update uses it.
"""

from stable_baselines3.common.callbacks import BaseCallback

from . import Monitor

try:
    from stable_baselines3.common.utils import get_schedule_fn as _schedule
except ImportError:  # pragma: no cover - very old SB3
    def _schedule(value):
        return lambda _progress: value


def _optimizers(policy):
    """The policy's optimizers: DQN's and PPO's one, SAC's and TD3's actor's and critic's."""
    found = [getattr(policy, "optimizer", None)]
    found += [getattr(getattr(policy, part, None), "optimizer", None) for part in ("actor", "critic")]
    out = []
    for opt in found:
        if opt is not None and all(opt is not o for o in out):
            out.append(opt)
    return out


class RltuiCallback(BaseCallback):
    """Reports SB3's episodes to ``rltui run`` and applies the changes made by key.

    params: more settings to declare (yours to read from ``self.monitor.params``).
    steps: send observations for the environment panel (only when the screen wants one).
    """

    def __init__(self, name=None, params=None, steps=True, verbose=0):
        super().__init__(verbose)
        self._name = name
        self._extra = dict(params or {})
        self._steps = steps
        self.monitor = None

    # SB3 calls these.

    def _on_training_start(self):
        model = self.model
        env_id = None
        try:
            spec = self.training_env.get_attr("spec")[0]
            env_id = spec.id if spec is not None else None
        except Exception:
            env_id = None
        params = {"learning_rate": (self._lr(), 0.0, 1.0)}
        if hasattr(model, "exploration_rate"):
            params["exploration_rate"] = (self._eps(), 0.0, 1.0)
        params.update(self._extra)
        self.monitor = Monitor(env=env_id, params=params,
                               name=self._name or type(model).__name__,
                               on_change=self._apply, apply="step")

    def _on_step(self):
        mon = self.monitor
        if mon._gate and self._steps:
            obs = self.locals.get("new_obs")
            rewards = self.locals.get("rewards")
            dones = self.locals.get("dones")
            mon.step(obs=obs[0] if obs is not None else None,
                     reward=rewards[0] if rewards is not None else None,
                     done=bool(dones[0]) if dones is not None else False)
        for info in self.locals.get("infos", ()):
            ep = info.get("episode")
            if ep is None:
                continue
            # SB3's own schedules move them: the panel shows where they are now.
            lr = self._lr()
            mon.params["learning_rate"] = lr
            metrics = {"alpha": lr}
            if hasattr(self.model, "exploration_rate"):
                eps = self._eps()
                mon.params["exploration_rate"] = eps
                metrics["epsilon"] = eps
            loss = self.logger.name_to_value.get("train/loss") if self.logger else None
            if loss is not None:
                metrics["loss"] = loss
            mon.episode(ep["r"], ep["l"], **metrics)
        return not mon.should_stop

    def _on_training_end(self):
        if self.monitor is not None:
            self.monitor.close()

    # Inside.

    def _lr(self):
        opts = _optimizers(self.model.policy)
        if opts:
            return float(opts[0].param_groups[0]["lr"])
        return float(self.model.lr_schedule(self.model._current_progress_remaining))

    def _eps(self):
        """DQN's exploration rate now (before its first step, where its schedule starts)."""
        model = self.model
        if model.num_timesteps == 0 and hasattr(model, "exploration_schedule"):
            return float(model.exploration_schedule(1.0))
        return float(model.exploration_rate)

    def _apply(self, name, old, new):
        model = self.model
        if name == "learning_rate":
            model.learning_rate = new
            model.lr_schedule = _schedule(new)
            for opt in _optimizers(model.policy):
                for group in opt.param_groups:
                    group["lr"] = new
        elif name == "exploration_rate" and hasattr(model, "exploration_rate"):
            model.exploration_rate = new
            model.exploration_schedule = _schedule(new)
        if self.verbose:
            print("rltui: {} {} -> {} at step {}".format(name, old, new, model.num_timesteps), flush=True)
