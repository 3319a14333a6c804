//! The hot path, alone: the step loops every training step goes through, compiled for the
//! concrete environment and update rule.

use super::*;

/// Runs the episode `ep` for at most `max_steps` steps (starting it if needed); returns whether
/// it ended. This is the loop every training step goes through.
#[inline(never)]
pub(super) fn advance<E: Env, const RULE: u8>(
    env: &mut E,
    t: &mut Trainer,
    ep: &mut Episode,
    seed: Option<u64>,
    max_steps: u64,
) -> bool {
    let Learner::Table(agent) = &mut t.learner else {
        unreachable!("model agents train in advance_model");
    };
    let dynamic = t.dynamic;
    let mut eps = t.epsilon.value();
    let mut alpha = t.alpha.value();
    if !ep.active {
        let obs = env.reset(seed);
        ep.s = t.map.index(&obs);
        if dynamic {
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
        let a2 = agent.step::<RULE>(
            (s, a, step.reward, s2),
            step.terminated,
            alpha,
            eps,
            &mut rng,
        );
        s = s2;
        a = a2;
        if step.done() {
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
            t.loss.0 += l;
            t.loss.1 += 1;
            t.progress_loss.0 += l;
            t.progress_loss.1 += 1;
            t.curve_loss.0 += l;
            t.curve_loss.1 += 1;
        }
        a = a2;
        std::mem::swap(&mut obs, &mut next);
        ep.obs = step.obs;
        if step.done() {
            if let Some(l) = agent.end_episode(&explore) {
                t.loss.0 += l;
                t.loss.1 += 1;
                t.progress_loss.0 += l;
                t.progress_loss.1 += 1;
                t.curve_loss.0 += l;
                t.curve_loss.1 += 1;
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
