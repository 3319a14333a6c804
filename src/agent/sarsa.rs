//! SARSA: bootstrap on the action the policy actually takes next (on-policy).

use super::QTable;
use super::spec::AgentSpec;
use super::td::{Rule, TdAgent, Transition, rule};
use crate::env::Rng;

pub const SPEC: AgentSpec = AgentSpec::tabular("sarsa", "SARSA", &Sarsa);

pub struct Sarsa;

impl Rule for Sarsa {
    #[inline(always)]
    fn learn(
        &self,
        agent: &mut TdAgent,
        tr: Transition,
        a2: usize,
        terminated: bool,
        alpha: f64,
        _epsilon: f64,
        _rng: &mut Rng,
    ) {
        update(agent, tr, a2, terminated, alpha);
    }

    fn fast_path(&self) -> u8 {
        rule::SARSA
    }
}

/// `r + gamma * Q[s2,a2]`; no bootstrap past a terminal state.
#[inline(always)]
pub fn target(
    q: &QTable,
    (_, _, r, s2): Transition,
    a2: usize,
    terminated: bool,
    gamma: f64,
) -> f64 {
    if terminated {
        r
    } else {
        r + gamma * q.get(s2, a2)
    }
}

/// The update of one transition, bootstrapping on the next action `a2`.
#[inline(always)]
pub(super) fn update(agent: &mut TdAgent, tr: Transition, a2: usize, terminated: bool, alpha: f64) {
    let t = target(&agent.q, tr, a2, terminated, agent.gamma);
    agent.best.nudge(&mut agent.q, tr.0, tr.1, t, alpha);
}

/// One step of the loop compiled for SARSA: the next action is chosen first, as the
/// reports' loops do, then the update bootstraps on it.
#[inline(always)]
pub(super) fn step(
    agent: &mut TdAgent,
    tr: Transition,
    terminated: bool,
    alpha: f64,
    epsilon: f64,
    rng: &mut Rng,
) -> usize {
    let a2 = agent.act(tr.3, epsilon, rng);
    Sarsa.learn(agent, tr, a2, terminated, alpha, epsilon, rng);
    a2
}
