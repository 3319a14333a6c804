//! The temporal-difference agents (and the random baseline) behind one struct: the same table,
//! the same epsilon-greedy policy, a different update rule per kind.

use std::borrow::Cow;

use rand::RngExt;

use super::qtable::argmax_max;
use super::{AgentKind, QTable, double_q, expected_sarsa, q_learning, sarsa};
use crate::env::Rng;

/// A tabular learner. The kind is matched on every update; the branch always goes the same
/// way, so it costs nothing next to a generic per kind, and one type keeps the worker simple.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TdAgent {
    kind: AgentKind,
    q: QTable,
    /// Double Q-learning's second table.
    q2: Option<QTable>,
    /// Times each state was acted in, for visit-count schedules.
    visits: Vec<u32>,
    track_visits: bool,
    pub gamma: f64,
}

impl TdAgent {
    /// # Panics
    /// If `kind` is a planner: those are built from a model by [`super::planning`].
    pub fn new(
        kind: AgentKind,
        n_states: usize,
        n_actions: usize,
        q_init: f64,
        gamma: f64,
        track_visits: bool,
    ) -> Self {
        assert!(!kind.is_planning(), "planners are not TD agents");
        TdAgent {
            kind,
            q: QTable::new(n_states, n_actions, q_init),
            q2: (kind == AgentKind::DoubleQ).then(|| QTable::new(n_states, n_actions, q_init)),
            visits: if track_visits {
                vec![0; n_states]
            } else {
                Vec::new()
            },
            track_visits,
            gamma,
        }
    }

    /// An agent that acts greedily on a given table (planners' results, loaded tables).
    pub fn from_table(kind: AgentKind, q: QTable, gamma: f64) -> Self {
        TdAgent {
            kind,
            q,
            q2: None,
            visits: Vec::new(),
            track_visits: false,
            gamma,
        }
    }

    /// Whether the tables and visit counts fit each other (an agent read from a checkpoint
    /// might not).
    pub fn is_consistent(&self) -> bool {
        let q = &self.q;
        q.is_consistent()
            && self.q2.as_ref().is_none_or(|q2| {
                q2.is_consistent()
                    && (q2.n_states(), q2.n_actions()) == (q.n_states(), q.n_actions())
            })
            && (!self.track_visits || self.visits.len() == q.n_states())
            && self.gamma.is_finite()
    }

    pub fn kind(&self) -> AgentKind {
        self.kind
    }

    /// Visits of state `s` so far (0 when not tracked).
    #[inline]
    pub fn visits(&self, s: usize) -> u32 {
        if self.track_visits { self.visits[s] } else { 0 }
    }

    /// Epsilon-greedy: a uniform action with probability `epsilon`, else the greedy one. The
    /// random baseline is always uniform. Counts the visit.
    #[inline(always)]
    pub fn act(&mut self, s: usize, epsilon: f64, rng: &mut Rng) -> usize {
        if self.track_visits {
            self.visits[s] = self.visits[s].saturating_add(1);
        }
        let n = self.q.n_actions();
        if self.kind == AgentKind::Random || rng.random::<f64>() < epsilon {
            rng.random_range(0..n)
        } else {
            self.greedy(s)
        }
    }

    /// The greedy action (Double Q: on the sum of both tables), first on ties.
    #[inline]
    pub fn greedy(&self, s: usize) -> usize {
        match &self.q2 {
            None => self.q.argmax(s),
            Some(q2) => {
                let (r1, r2) = (self.q.row(s), q2.row(s));
                let mut best = 0;
                let mut best_v = r1[0] + r2[0];
                for i in 1..r1.len() {
                    let v = r1[i] + r2[i];
                    if v > best_v {
                        best = i;
                        best_v = v;
                    }
                }
                best
            }
        }
    }

    /// Learns from one transition. `a2` is the next action (SARSA's bootstrap); `epsilon` is
    /// the policy's (Expected SARSA's expectation); `rng` picks Double Q's table.
    #[inline]
    #[allow(clippy::too_many_arguments)]
    pub fn learn(
        &mut self,
        tr: (usize, usize, f64, usize),
        a2: usize,
        terminated: bool,
        alpha: f64,
        epsilon: f64,
        rng: &mut Rng,
    ) {
        let gamma = self.gamma;
        match self.kind {
            AgentKind::QLearning => q_learning::update(&mut self.q, tr, terminated, alpha, gamma),
            AgentKind::Sarsa => sarsa::update(&mut self.q, tr, a2, terminated, alpha, gamma),
            AgentKind::ExpectedSarsa => {
                expected_sarsa::update(&mut self.q, tr, terminated, alpha, gamma, epsilon)
            }
            AgentKind::DoubleQ => {
                let q2 = self.q2.as_mut().expect("double Q has two tables");
                if rng.random::<bool>() {
                    double_q::update(&mut self.q, q2, tr, terminated, alpha, gamma);
                } else {
                    double_q::update(q2, &self.q, tr, terminated, alpha, gamma);
                }
            }
            AgentKind::Random | AgentKind::PolicyIteration | AgentKind::ValueIteration => {}
        }
    }

    /// One training step after a transition: learns from it and returns the next action,
    /// in the order the reports' loops use (SARSA picks the next action first, the others
    /// update first). Q-learning reads the next state's row once for both its bootstrap and
    /// its greedy choice; only when the update touched that very row is the choice redone.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    pub fn step(
        &mut self,
        tr: (usize, usize, f64, usize),
        terminated: bool,
        alpha: f64,
        epsilon: f64,
        rng: &mut Rng,
    ) -> usize {
        let (s, a, r, s2) = tr;
        match self.kind {
            AgentKind::QLearning => {
                let (mut best, best_v) = argmax_max(self.q.row(s2));
                let target = if terminated {
                    r
                } else {
                    r + self.gamma * best_v
                };
                self.q.nudge(s, a, target, alpha);
                if s == s2 {
                    best = self.q.argmax(s2);
                }
                self.choose(s2, best, epsilon, rng)
            }
            AgentKind::Sarsa => {
                let a2 = self.act(s2, epsilon, rng);
                self.learn(tr, a2, terminated, alpha, epsilon, rng);
                a2
            }
            _ => {
                self.learn(tr, 0, terminated, alpha, epsilon, rng);
                self.act(s2, epsilon, rng)
            }
        }
    }

    /// Epsilon-greedy given the greedy action already known.
    #[inline(always)]
    fn choose(&mut self, s: usize, greedy: usize, epsilon: f64, rng: &mut Rng) -> usize {
        if self.track_visits {
            self.visits[s] = self.visits[s].saturating_add(1);
        }
        if rng.random::<f64>() < epsilon {
            rng.random_range(0..self.q.n_actions())
        } else {
            greedy
        }
    }

    /// The table to show, save and evaluate (Double Q: the mean of its two tables).
    pub fn q_table(&self) -> Cow<'_, QTable> {
        match &self.q2 {
            None => Cow::Borrowed(&self.q),
            Some(q2) => {
                let values = self
                    .q
                    .values()
                    .iter()
                    .zip(q2.values())
                    .map(|(a, b)| (a + b) / 2.0)
                    .collect();
                Cow::Owned(
                    QTable::from_values(self.q.n_states(), self.q.n_actions(), values)
                        .expect("same shape"),
                )
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn terminal_transitions_do_not_bootstrap_truncated_ones_do() {
        let mut rng = Rng::seed_from_u64(0);
        for kind in [
            AgentKind::QLearning,
            AgentKind::Sarsa,
            AgentKind::ExpectedSarsa,
            AgentKind::DoubleQ,
        ] {
            let mut agent = TdAgent::new(kind, 2, 2, 10.0, 0.5, false);
            agent.learn((0, 0, 1.0, 1), 0, true, 1.0, 0.1, &mut rng);
            let q = agent.q_table();
            // Terminal: target is the reward alone (Double Q: one of its tables moved).
            let moved = if kind == AgentKind::DoubleQ {
                (1.0 + 10.0) / 2.0
            } else {
                1.0
            };
            assert_eq!(q.get(0, 0), moved, "{kind:?}");
            let mut agent = TdAgent::new(kind, 2, 2, 10.0, 0.5, false);
            agent.learn((0, 0, 1.0, 1), 0, false, 1.0, 0.0, &mut rng);
            let q = agent.q_table();
            let moved = if kind == AgentKind::DoubleQ {
                (6.0 + 10.0) / 2.0
            } else {
                6.0
            };
            assert_eq!(q.get(0, 0), moved, "{kind:?}");
        }
    }

    #[test]
    fn epsilon_zero_is_greedy_and_one_is_uniform() {
        let mut rng = Rng::seed_from_u64(1);
        let mut agent = TdAgent::new(AgentKind::QLearning, 1, 3, 0.0, 0.9, true);
        agent.learn((0, 2, 1.0, 0), 0, true, 1.0, 0.0, &mut rng);
        assert!((0..100).all(|_| agent.act(0, 0.0, &mut rng) == 2));
        let picks: std::collections::HashSet<usize> =
            (0..300).map(|_| agent.act(0, 1.0, &mut rng)).collect();
        assert_eq!(picks.len(), 3);
        assert_eq!(agent.visits(0), 400);
    }
}
