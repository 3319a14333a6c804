//! Q-learning (Watkins): bootstrap on the best next action, whatever the policy does next.

/// `r + gamma * max Q[s2]`, with no bootstrap past a terminal state (a truncated one still
/// bootstraps: the episode was cut, the state goes on). `best_next` is `max Q[s2]`.
#[inline(always)]
pub fn target(r: f64, best_next: f64, terminated: bool, gamma: f64) -> f64 {
    if terminated { r } else { r + gamma * best_next }
}
