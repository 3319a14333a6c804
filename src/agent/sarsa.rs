//! SARSA: bootstrap on the action the policy actually takes next (on-policy).

use super::QTable;

/// `Q[s,a] += alpha * (r + gamma * Q[s2,a2] - Q[s,a])`; no bootstrap past a terminal state.
#[inline]
pub fn update(
    q: &mut QTable,
    (s, a, r, s2): (usize, usize, f64, usize),
    a2: usize,
    terminated: bool,
    alpha: f64,
    gamma: f64,
) {
    let target = if terminated {
        r
    } else {
        r + gamma * q.get(s2, a2)
    };
    q.nudge(s, a, target, alpha);
}
