//! Expected SARSA: bootstrap on the expected value of the next state under the
//! epsilon-greedy policy, which removes SARSA's sampling noise.

use super::QTable;
use super::spec::AgentSpec;
use super::td::{Rule, TdAgent, Transition};
use crate::env::Rng;

pub const SPEC: AgentSpec = AgentSpec::tabular("expected_sarsa", "Expected SARSA", &ExpectedSarsa);

pub struct ExpectedSarsa;

impl Rule for ExpectedSarsa {
    #[inline]
    fn learn(
        &self,
        agent: &mut TdAgent,
        tr: Transition,
        _a2: usize,
        terminated: bool,
        alpha: f64,
        epsilon: f64,
        _rng: &mut Rng,
    ) {
        let greedy = agent.best.get(&agent.q, tr.3);
        let t = target(&agent.q, tr, greedy, terminated, agent.gamma, epsilon);
        agent.best.nudge(&mut agent.q, tr.0, tr.1, t, alpha);
    }
}

/// The expectation of `Q[s2, .]` under epsilon-greedy: `(1 - eps) * Q[s2, greedy] + eps *
/// mean(Q[s2, .])`, given the greedy action.
#[inline]
pub fn expected_value(q: &QTable, s2: usize, greedy: usize, epsilon: f64) -> f64 {
    let row = q.row(s2);
    let mean = row.iter().sum::<f64>() / row.len() as f64;
    (1.0 - epsilon) * row[greedy] + epsilon * mean
}

/// `r + gamma * E[Q[s2, .]]`; no bootstrap past a terminal state.
#[inline]
pub fn target(
    q: &QTable,
    (_, _, r, s2): Transition,
    greedy: usize,
    terminated: bool,
    gamma: f64,
    epsilon: f64,
) -> f64 {
    if terminated {
        r
    } else {
        r + gamma * expected_value(q, s2, greedy, epsilon)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn expectation_blends_greedy_and_uniform() {
        let q = QTable::from_values(1, 2, vec![1.0, 3.0]).unwrap();
        assert_eq!(expected_value(&q, 0, 1, 0.0), 3.0);
        assert_eq!(expected_value(&q, 0, 1, 1.0), 2.0);
        assert_eq!(expected_value(&q, 0, 1, 0.5), 2.5);
    }
}
