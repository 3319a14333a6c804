//! Q-learning (Watkins): bootstrap on the best next action, whatever the policy does next.

use super::QTable;

/// `Q[s,a] += alpha * (r + gamma * max Q[s2] - Q[s,a])`, with no bootstrap past a terminal
/// state (a truncated one still bootstraps: the episode was cut, the state goes on).
#[inline]
pub fn update(
    q: &mut QTable,
    (s, a, r, s2): (usize, usize, f64, usize),
    terminated: bool,
    alpha: f64,
    gamma: f64,
) {
    let target = if terminated { r } else { r + gamma * q.max(s2) };
    q.nudge(s, a, target, alpha);
}
