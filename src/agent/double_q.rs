//! Double Q-learning (van Hasselt): two tables, each updated toward the other's estimate of
//! its own best action, which removes Q-learning's maximisation bias.

use super::QTable;

/// Updates `a_table` using `b_table`'s value of `a_table`'s greedy action in `s2`.
#[inline]
pub fn update(
    a_table: &mut QTable,
    b_table: &QTable,
    (s, a, r, s2): (usize, usize, f64, usize),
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
