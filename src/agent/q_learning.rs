//! Q-learning (Watkins): bootstrap on the best next action, whatever the policy does next.

use super::qtable::{argmax, argmax_max};
use super::spec::AgentSpec;
use super::td::{Rule, TdAgent, Transition, rule};
use crate::env::Rng;

pub const SPEC: AgentSpec = AgentSpec::tabular("q_learning", "Q-learning", &QLearning);

pub struct QLearning;

impl Rule for QLearning {
    #[inline]
    fn learn(
        &self,
        agent: &mut TdAgent,
        tr: Transition,
        _a2: usize,
        terminated: bool,
        alpha: f64,
        _epsilon: f64,
        _rng: &mut Rng,
    ) {
        update(agent, tr, terminated, alpha);
    }

    fn fast_path(&self) -> u8 {
        rule::Q_LEARNING
    }
}

/// `r + gamma * max Q[s2]`, with no bootstrap past a terminal state (a truncated one still
/// bootstraps: the episode was cut, the state goes on). `best_next` is `max Q[s2]`.
#[inline(always)]
pub fn target(r: f64, best_next: f64, terminated: bool, gamma: f64) -> f64 {
    if terminated { r } else { r + gamma * best_next }
}

/// The update of one transition; gives the next state's greedy action after it. That action
/// is read before the update and taken from the update itself when it touched that row, so
/// no load waits on a store.
#[inline(always)]
pub(super) fn update(agent: &mut TdAgent, (s, a, r, s2): Transition, terminated: bool, alpha: f64) -> usize {
    let next_best = agent.best.get(&agent.q, s2);
    let best_next = agent.q.get(s2, next_best);
    let t = target(r, best_next, terminated, agent.gamma);
    let updated = agent.best.nudge(&mut agent.q, s, a, t, alpha);
    if s == s2 { updated } else { next_best }
}

/// [`update`] on a table `N` actions wide, `N` fixed when the loop is compiled (the
/// environment's action count) and narrow enough that no greedy actions are kept
/// ([`super::best::SCAN_ALWAYS`]): the bootstrap and the next greedy action are scans of
/// fixed-size rows. The greedy action is read after the update, which may have changed it.
#[inline(always)]
pub(super) fn update_narrow<const N: usize>(
    agent: &mut TdAgent,
    (s, a, r, s2): Transition,
    terminated: bool,
    alpha: f64,
) -> usize {
    let (_, best_next) = argmax_max(agent.q.row_n::<N>(s2));
    let t = target(r, best_next, terminated, agent.gamma);
    agent.q.nudge(s, a, t, alpha);
    argmax(agent.q.row_n::<N>(s2))
}

/// One step of the loop compiled for Q-learning: learns and gives the next action.
#[inline(always)]
pub(super) fn step(
    agent: &mut TdAgent,
    tr: Transition,
    terminated: bool,
    alpha: f64,
    epsilon: f64,
    rng: &mut Rng,
) -> usize {
    let best = update(agent, tr, terminated, alpha);
    agent.choose(tr.3, best, epsilon, rng)
}
