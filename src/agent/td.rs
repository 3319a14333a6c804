//! The temporal-difference agents (and the random baseline) behind one struct: the same table,
//! the same epsilon-greedy policy, a different update rule per kind.

use std::borrow::Cow;

use rand::RngExt;

use super::best::BestActions;
use super::mc_control::McState;
use super::{AgentKind, QTable, double_q, expected_sarsa, q_learning, sarsa};
use crate::env::Rng;

/// A tabular learner. The kind is matched on every update; the branch always goes the same
/// way, so it costs nothing next to a generic per kind, and one type keeps the worker simple.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(from = "Stored")]
pub struct TdAgent {
    kind: AgentKind,
    q: QTable,
    /// Double Q-learning's second table.
    q2: Option<QTable>,
    /// Times each state was acted in, for visit-count schedules.
    visits: Vec<u32>,
    track_visits: bool,
    pub gamma: f64,
    /// Monte Carlo control's episode and counts (absent for the TD rules).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    mc: Option<Box<McState>>,
    /// The greedy action of each row of `q` (empty for Double Q, whose greedy action is on
    /// the sum of two tables). Derived from `q`, so not saved.
    #[serde(skip)]
    best: BestActions,
}

/// What a checkpoint holds of an agent; the greedy actions are rebuilt from the table.
#[derive(serde::Deserialize)]
struct Stored {
    kind: AgentKind,
    q: QTable,
    q2: Option<QTable>,
    visits: Vec<u32>,
    track_visits: bool,
    gamma: f64,
    #[serde(default)]
    mc: Option<Box<McState>>,
}

impl From<Stored> for TdAgent {
    fn from(s: Stored) -> Self {
        TdAgent {
            // A table that does not fill its shape gets no greedy actions; `is_consistent`
            // then refuses the agent.
            best: if s.q2.is_none() && s.q.is_consistent() {
                BestActions::of(&s.q)
            } else {
                BestActions::default()
            },
            kind: s.kind,
            q: s.q,
            q2: s.q2,
            visits: s.visits,
            track_visits: s.track_visits,
            gamma: s.gamma,
            mc: s.mc,
        }
    }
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
        assert!(
            !kind.is_planning() && !kind.is_model(),
            "planners and model agents are not TD agents"
        );
        let q = QTable::new(n_states, n_actions, q_init);
        let double = kind == AgentKind::DoubleQ;
        TdAgent {
            kind,
            best: if double {
                BestActions::default()
            } else {
                BestActions::of(&q)
            },
            q2: double.then(|| QTable::new(n_states, n_actions, q_init)),
            q,
            visits: if track_visits {
                vec![0; n_states]
            } else {
                Vec::new()
            },
            track_visits,
            gamma,
            mc: (kind == AgentKind::McControl)
                .then(|| Box::new(McState::new(true, false, n_states * n_actions))),
        }
    }

    /// Monte Carlo control's choices: first-visit or every-visit, and a constant step or the
    /// average of the returns.
    pub fn with_mc(mut self, first_visit: bool, sample_average: bool) -> Self {
        if self.kind == AgentKind::McControl {
            let cells = self.q.n_states() * self.q.n_actions();
            self.mc = Some(Box::new(McState::new(first_visit, sample_average, cells)));
        }
        self
    }

    /// The end of an episode: Monte Carlo control learns from its returns; the TD rules have
    /// learned already.
    #[inline]
    pub fn end_episode(&mut self, alpha: f64) {
        if let Some(mc) = self.mc.as_mut() {
            mc.learn(&mut self.q, &mut self.best, self.gamma, alpha);
        }
    }

    /// An agent that acts greedily on a given table (planners' results, loaded tables).
    pub fn from_table(kind: AgentKind, q: QTable, gamma: f64) -> Self {
        TdAgent {
            kind,
            best: BestActions::of(&q),
            q,
            q2: None,
            visits: Vec::new(),
            track_visits: false,
            gamma,
            mc: None,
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
            && self.mc.as_ref().is_none_or(|mc| mc.is_consistent(q))
            && (self.q2.is_some() || self.best.fits(q))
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
            uniform_action(rng, n)
        } else {
            self.greedy(s)
        }
    }

    /// The greedy action (Double Q: on the sum of both tables), first on ties.
    #[inline]
    pub fn greedy(&self, s: usize) -> usize {
        match &self.q2 {
            None => self.best.get(s),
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
        let (s, a, r, s2) = tr;
        let target = match self.kind {
            AgentKind::QLearning => {
                let best_next = self.q.get(s2, self.best.get(s2));
                q_learning::target(r, best_next, terminated, gamma)
            }
            AgentKind::Sarsa => sarsa::target(&self.q, tr, a2, terminated, gamma),
            AgentKind::ExpectedSarsa => {
                let greedy = self.best.get(s2);
                expected_sarsa::target(&self.q, tr, greedy, terminated, gamma, epsilon)
            }
            AgentKind::DoubleQ => {
                let q2 = self.q2.as_mut().expect("double Q has two tables");
                if rng.random::<bool>() {
                    double_q::update(&mut self.q, q2, tr, terminated, alpha, gamma);
                } else {
                    double_q::update(q2, &self.q, tr, terminated, alpha, gamma);
                }
                return;
            }
            AgentKind::McControl => {
                if let Some(mc) = self.mc.as_mut() {
                    mc.episode.push((s, a, r));
                }
                return;
            }
            AgentKind::Random
            | AgentKind::PolicyIteration
            | AgentKind::ValueIteration
            | AgentKind::RbfQ
            | AgentKind::Dqn
            | AgentKind::Reinforce => return,
        };
        self.best.nudge(&mut self.q, s, a, target, alpha);
    }

    /// One training step after a transition: learns from it and returns the next action,
    /// in the order the reports' loops use (SARSA picks the next action first, the others
    /// update first).
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    pub fn step<const RULE: u8>(
        &mut self,
        tr: (usize, usize, f64, usize),
        terminated: bool,
        alpha: f64,
        epsilon: f64,
        rng: &mut Rng,
    ) -> usize {
        let (s, a, r, s2) = tr;
        let kind = match RULE {
            rule::Q_LEARNING => AgentKind::QLearning,
            rule::SARSA => AgentKind::Sarsa,
            _ => self.kind,
        };
        debug_assert_eq!(kind, self.kind, "the loop was built for another rule");
        match kind {
            AgentKind::QLearning => {
                // The next state's greedy action is read before the update and taken from
                // the update itself when it touched that row, so no load waits on a store.
                let next_best = self.best.get(s2);
                let best_next = self.q.get(s2, next_best);
                let target = q_learning::target(r, best_next, terminated, self.gamma);
                let updated = self.best.nudge(&mut self.q, s, a, target, alpha);
                let best = if s == s2 { updated } else { next_best };
                self.choose(s2, best, epsilon, rng)
            }
            AgentKind::Sarsa => {
                let a2 = self.act(s2, epsilon, rng);
                let target = sarsa::target(&self.q, tr, a2, terminated, self.gamma);
                self.best.nudge(&mut self.q, s, a, target, alpha);
                a2
            }
            _ => {
                self.learn(tr, 0, terminated, alpha, epsilon, rng);
                self.act(s2, epsilon, rng)
            }
        }
    }

    /// The [`rule`] to build the training loop for: the common rules get a loop of their own
    /// with nothing of the others in it.
    pub fn rule(&self) -> u8 {
        match self.kind {
            AgentKind::QLearning => rule::Q_LEARNING,
            AgentKind::Sarsa => rule::SARSA,
            _ => rule::ANY,
        }
    }

    /// Epsilon-greedy given the greedy action already known.
    #[inline(always)]
    fn choose(&mut self, s: usize, greedy: usize, epsilon: f64, rng: &mut Rng) -> usize {
        if self.track_visits {
            self.visits[s] = self.visits[s].saturating_add(1);
        }
        if rng.random::<f64>() < epsilon {
            uniform_action(rng, self.q.n_actions())
        } else {
            greedy
        }
    }

    /// The first update either table refused as non-finite since the last call.
    pub fn take_fault(&mut self) -> Option<super::qtable::Fault> {
        let first = self.q.take_fault();
        let second = self.q2.as_mut().and_then(QTable::take_fault);
        first.or(second)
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

/// Which update rule a training loop is compiled for (`TdAgent::step::<RULE>`).
pub mod rule {
    pub const Q_LEARNING: u8 = 0;
    pub const SARSA: u8 = 1;
    /// Any kind, matched on every step.
    pub const ANY: u8 = 2;
}

/// A uniform action, drawn as `rng.random_range(0..n)` draws it. rand keeps that call out of
/// line; given the caller's generator itself, the generator's address escapes and the whole
/// training loop keeps it in memory. Given a copy, only this rare path pays.
#[inline(always)]
fn uniform_action(rng: &mut Rng, n: usize) -> usize {
    let mut copy = rng.clone();
    let a = copy.random_range(0..n);
    *rng = copy;
    a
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
