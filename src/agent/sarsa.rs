//! SARSA: bootstrap on the action the policy actually takes next (on-policy).

use super::QTable;

/// `r + gamma * Q[s2,a2]`; no bootstrap past a terminal state.
#[inline(always)]
pub fn target(
    q: &QTable,
    (_, _, r, s2): (usize, usize, f64, usize),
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
