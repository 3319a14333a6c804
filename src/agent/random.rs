//! The random baseline: uniform actions whatever the table says, and nothing learned. What
//! every learning curve is read against.

use super::spec::AgentSpec;
use super::td::{Rule, TdAgent, Transition};
use crate::env::Rng;

pub const SPEC: AgentSpec = AgentSpec::tabular("random", "random", &Random);

pub struct Random;

impl Rule for Random {
    fn learn(
        &self,
        _agent: &mut TdAgent,
        _tr: Transition,
        _a2: usize,
        _terminated: bool,
        _alpha: f64,
        _epsilon: f64,
        _rng: &mut Rng,
    ) {
    }

    fn uniform(&self) -> bool {
        true
    }
}
