//! Double Q-learning (van Hasselt): two tables, each updated toward the other's estimate of
//! its own best action, which removes Q-learning's maximisation bias.

use rand::RngExt;

use super::QTable;
use super::spec::AgentSpec;
use super::td::{Rule, TdAgent, Transition};
use crate::env::Rng;

pub const SPEC: AgentSpec = AgentSpec {
    tables: 2,
    ..AgentSpec::tabular("double_q", "Double Q-learning", &DoubleQ)
};

pub struct DoubleQ;

impl Rule for DoubleQ {
    /// A fair coin picks the table that moves.
    #[inline]
    fn learn(
        &self,
        agent: &mut TdAgent,
        tr: Transition,
        _a2: usize,
        terminated: bool,
        alpha: f64,
        _epsilon: f64,
        rng: &mut Rng,
    ) {
        let gamma = agent.gamma;
        let q2 = agent.q2.as_mut().expect("double Q has two tables");
        if rng.random::<bool>() {
            update(&mut agent.q, q2, tr, terminated, alpha, gamma);
        } else {
            update(q2, &agent.q, tr, terminated, alpha, gamma);
        }
    }

    fn two_tables(&self) -> bool {
        true
    }
}

/// Updates `a_table` using `b_table`'s value of `a_table`'s greedy action in `s2`.
#[inline]
pub fn update(
    a_table: &mut QTable,
    b_table: &QTable,
    (s, a, r, s2): Transition,
    terminated: bool,
    alpha: f64,
    gamma: f64,
) {
    let target = if terminated {
        r
    } else {
        r + gamma * b_table.get(s2, a_table.argmax(s2))
    };
    a_table.nudge(s, a, target, alpha);
}
