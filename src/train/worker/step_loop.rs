//! The hot path, alone: the step loops every training step goes through, compiled for the
//! concrete environment and update rule.

use super::*;
use crate::agent::Coin;

/// The loop over episodes and stretches of steps: what every training step goes through on
/// its way to [`advance`], and what happens at each episode's end.
impl Trainer {
    pub(super) fn train<E: Env>(&mut self, env: &mut E) -> Result<()> {
        let mut ep = self.resumed_ep.take().unwrap_or_default();
        if self.budget_spent() {
            // Resumed with its budget spent (stopped in its final test, or its summary lost):
            // not one step more; what is left is the test.
            self.current_ep = ep;
            self.stopped = Some(StopReason::Budget);
            return Ok(());
        }
        loop {
            if !ep.active {
                self.scheduled_changes()?;
                if !self.control.deferred.is_empty() {
                    self.apply_deferred(env)?;
                }
                self.boundary(env)?;
                if self.budget_spent() {
                    self.stopped = Some(StopReason::Budget);
                }
                if self.stopped.is_some() {
                    break;
                }
                self.alpha.begin_episode(self.episodes, self.steps);
                self.epsilon.begin_episode(self.episodes, self.steps);
            }
            let cap = self.step_cap();
            let seed = (self.episodes == 0 && !ep.active).then_some(self.config.train.seed);
            let (steps_before, watching) = (self.steps, self.pacer.pace().shows_training());
            let (episode, explored) = (self.episodes + 1, watching.then(|| self.exploring(&ep)));
            use crate::agent::td_rule as rule;
            let rule = match &self.learner {
                Learner::Table(agent) => agent.rule(),
                Learner::Model(_) => MODEL_RULE,
            };
            // The lean loop: values that change only between stretches, no visits counted.
            let lean = !self.dynamic && matches!(&self.learner, Learner::Table(a) if a.lean());
            let ended = match (rule, lean) {
                (MODEL_RULE, _) => advance_model(env, self, &mut ep, seed, cap),
                (rule::Q_LEARNING, true) => {
                    advance::<E, { rule::Q_LEARNING }, true>(env, self, &mut ep, seed, cap)
                }
                (rule::Q_LEARNING, false) => {
                    advance::<E, { rule::Q_LEARNING }, false>(env, self, &mut ep, seed, cap)
                }
                (rule::SARSA, true) => {
                    advance::<E, { rule::SARSA }, true>(env, self, &mut ep, seed, cap)
                }
                (rule::SARSA, false) => {
                    advance::<E, { rule::SARSA }, false>(env, self, &mut ep, seed, cap)
                }
                _ => advance::<E, { rule::ANY }, false>(env, self, &mut ep, seed, cap),
            };
            self.check_numbers(ended)?;
            if watching {
                self.send_live(env, &ep, episode, explored.flatten(), ended);
            }
            if ended {
                self.current_ep = ep;
                self.end_episode(&ep)?;
                let every = self.config.train.checkpoint_every;
                if every > 0 && self.episodes.is_multiple_of(every) && self.stopped.is_none() {
                    self.checkpoint(env)?;
                }
            } else {
                self.current_ep = ep;
                self.since_check.1 = CHECK_EVERY_STEPS;
            }
            if self.paced() && self.stopped.is_none() {
                let steps = self.steps - steps_before;
                self.keep_pace(env, ended as u64, steps, !ended)?;
            }
            if let Budget::Steps(total) = self.budget
                && self.steps >= total
            {
                self.stopped = Some(StopReason::Budget);
            }
            if self.config.eval.every > 0
                && matches!(self.budget, Budget::Steps(_))
                && self.steps >= self.next_eval
            {
                self.periodic_eval()?;
                self.next_eval += self.config.eval.every;
            }
            if self.stopped.is_some() {
                break;
            }
            if ep.active && self.since_check.1 >= CHECK_EVERY_STEPS {
                // A long episode: look at the commands without waiting for its end.
                self.look(env, true)?;
                if self.stopped.is_some() {
                    break;
                }
            }
        }
        Ok(())
    }

    /// Whether the budget is used up already (a resumed run that had finished).
    pub(super) fn budget_spent(&self) -> bool {
        match self.budget {
            Budget::Episodes(e) => self.episodes >= e,
            Budget::Steps(s) => self.steps >= s,
            Budget::None => false,
        }
    }

    /// How many steps the current stretch may take: up to the budget, the next step-based
    /// evaluation, or the next look at the commands.
    pub(super) fn step_cap(&self) -> u64 {
        let mut cap = self.pacer.pace().stretch().unwrap_or(CHECK_EVERY_STEPS);
        if let Budget::Steps(total) = self.budget {
            cap = cap.min(total.saturating_sub(self.steps));
            if self.config.eval.every > 0 {
                cap = cap.min(self.next_eval.saturating_sub(self.steps).max(1));
            }
        }
        cap.max(1)
    }

    pub(super) fn end_episode(&mut self, ep: &Episode) -> Result<()> {
        if self.panic_at == Some(self.episodes + 1) {
            panic!(
                "a panic injected in episode {} ({PANIC_AT_VAR})",
                self.episodes + 1
            );
        }
        self.episodes += 1;
        self.last_return = Some(ep.ret);
        let loss = std::mem::take(&mut self.losses.curve);
        self.curve.push_episode(
            self.episodes,
            ep.ret,
            self.epsilon.value(),
            self.alpha.value(),
            loss,
        );
        let success = self.last_success;
        self.returns.progress.push(ep.ret, ep.len, success);
        self.returns.row.push(ep.ret, ep.len, success);
        self.returns.last100.push(ep.ret);
        self.returns.stop_window.push(ep.ret);
        // The evaluation first: it goes on the row of the episode it follows, and the last
        // one (at the budget's end) reaches metrics.csv instead of waiting for a row that
        // never comes.
        if let Budget::Episodes(_) = self.budget
            && self.config.eval.every > 0
            && self.episodes.is_multiple_of(self.config.eval.every)
        {
            self.periodic_eval()?;
        }
        if self.returns.row.episodes >= self.metrics_every {
            self.write_row()?;
        }
        if let Budget::Episodes(total) = self.budget
            && self.episodes >= total
        {
            self.stopped = Some(StopReason::Budget);
        }
        if let Some(target) = self.config.train.stop_mean
            && self.returns.stop_window.is_full()
            && self.returns.stop_window.mean().is_some_and(|m| m >= target)
        {
            self.stopped = Some(StopReason::StopMean);
        }
        if self.control.step_once {
            self.control.step_once = false;
            self.control.paused = true;
            self.send_progress(true);
        }
        self.since_check.0 += 1;
        Ok(())
    }
}

/// Runs the episode `ep` for at most `max_steps` steps (starting it if needed); returns whether
/// it ended. This is the loop every training step goes through.
///
/// `LEAN` builds it for the common case, where epsilon and alpha are fixed for the stretch
/// (constant, or moved once an episode) and no visits are counted: nothing of the schedules
/// is on the step, and the explore draw is an integer compare ([`Coin`]).
#[inline(never)]
pub(super) fn advance<E: Env, const RULE: u8, const LEAN: bool>(
    env: &mut E,
    t: &mut Trainer,
    ep: &mut Episode,
    seed: Option<u64>,
    max_steps: u64,
) -> bool {
    let Learner::Table(agent) = &mut t.learner else {
        unreachable!("model agents train in advance_model");
    };
    let dynamic = !LEAN && t.dynamic;
    // The environment's type fixes its action count; the lean step treats narrow rows as
    // arrays of that many values.
    let width = E::fixed_actions();
    if LEAN {
        agent.assert_width(width);
    }
    let mut eps = t.epsilon.value();
    let mut alpha = t.alpha.value();
    let coin = Coin::new(eps);
    if !ep.active {
        let obs = env.reset(seed);
        ep.s = t.map.index(&obs);
        if dynamic {
            if t.epsilon.spec().counts_per_episode() || t.alpha.spec().counts_per_episode() {
                agent.forget_visits();
            }
            eps = schedule_at(&t.epsilon, agent.visits(ep.s), t.steps);
        }
        ep.a = agent.act(ep.s, eps, &mut t.rng);
        ep.ret = 0.0;
        ep.len = 0;
        ep.active = true;
    }
    let (mut s, mut a) = (ep.s, ep.a);
    let mut n = 0u64;
    // The generator and the return live in registers for the stretch: written through `t`
    // and `ep`, every table store could alias them and each step would reload them.
    let mut rng = t.rng.clone();
    let mut ret = ep.ret;
    let ended = loop {
        let step = env.step(a);
        n += 1;
        ret += step.reward;
        let s2 = t.map.index(&step.obs);
        if dynamic {
            let steps = t.steps + n;
            eps = schedule_at(&t.epsilon, agent.visits(s2), steps);
            alpha = schedule_at(&t.alpha, agent.visits(s), steps);
        }
        let tr = (s, a, step.reward, s2);
        let a2 = if LEAN {
            agent.step_lean_for::<RULE>(width, tr, step.terminated, alpha, coin, &mut rng)
        } else {
            agent.step::<RULE>(tr, step.terminated, alpha, eps, &mut rng)
        };
        s = s2;
        a = a2;
        if step.done() {
            agent.end_episode(alpha);
            t.last_success = t.spec.success.judge(&step);
            break true;
        }
        if n >= max_steps {
            break false;
        }
    };
    t.rng = rng;
    ep.ret = ret;
    ep.s = s;
    ep.a = a;
    close_stretch(t, ep, n, ended)
}

/// After a stretch of `n` steps: the counters, and whether the episode is still open.
#[inline]
pub(super) fn close_stretch(t: &mut Trainer, ep: &mut Episode, n: u64, ended: bool) -> bool {
    ep.len += n;
    t.steps += n;
    t.since_check.1 += n;
    if ended {
        ep.active = false;
    }
    ended
}

/// A schedule's value for a state with `visits` visits at total step `steps`.
#[inline]
pub(super) fn schedule_at(s: &Schedule, visits: u32, steps: u64) -> f64 {
    if s.spec().per_visit() {
        s.at_visits(visits)
    } else {
        s.at_step(steps)
    }
}

/// [`advance`] for a model agent: the same episode bookkeeping, the agent reading the
/// observation itself.
#[inline(never)]
pub(super) fn advance_model<E: Env>(
    env: &mut E,
    t: &mut Trainer,
    ep: &mut Episode,
    seed: Option<u64>,
    max_steps: u64,
) -> bool {
    let Learner::Model(agent) = &mut t.learner else {
        unreachable!("table agents train in advance");
    };
    let mut explore = Explore {
        epsilon: t.epsilon.value(),
        alpha: t.alpha.value(),
    };
    let mut obs = Vec::with_capacity(crate::env::MAX_OBS_DIM);
    let mut next = Vec::with_capacity(crate::env::MAX_OBS_DIM);
    model_run::fill(&mut obs, &ep.obs);
    if !ep.active {
        ep.obs = env.reset(seed);
        model_run::fill(&mut obs, &ep.obs);
        if t.dynamic {
            explore.epsilon = schedule_at(&t.epsilon, 0, t.steps);
        }
        ep.a = agent.start(&obs, &explore, &mut t.rng);
        ep.ret = 0.0;
        ep.len = 0;
        ep.active = true;
    }
    let mut a = ep.a;
    let mut n = 0u64;
    let ended = loop {
        let step = env.step(a);
        n += 1;
        ep.ret += step.reward;
        model_run::fill(&mut next, &step.obs);
        if t.dynamic {
            let steps = t.steps + n;
            explore.epsilon = schedule_at(&t.epsilon, 0, steps);
            explore.alpha = schedule_at(&t.alpha, 0, steps);
        }
        let tr = Transition {
            obs: &obs,
            action: a,
            reward: step.reward,
            next: &next,
            terminated: step.terminated,
        };
        let (a2, loss) = agent.step(&tr, &explore, &mut t.rng);
        if let Some(l) = loss {
            t.losses.add(l);
        }
        a = a2;
        std::mem::swap(&mut obs, &mut next);
        ep.obs = step.obs;
        if step.done() {
            if let Some(l) = agent.end_episode(&explore) {
                t.losses.add(l);
            }
            t.last_success = t.spec.success.judge(&step);
            break true;
        }
        // A model's step takes microseconds (a DQN's, with its updates, far more), so a
        // stretch of steps can take many seconds: a stop is looked for at every one.
        if n >= max_steps || t.stop.raised() {
            break false;
        }
    };
    ep.a = a;
    close_stretch(t, ep, n, ended)
}
