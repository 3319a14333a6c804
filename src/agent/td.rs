//! The tabular learners behind one struct: the same table, the same epsilon-greedy policy, a
//! different [`Rule`] per kind, each in its agent's own file (`q_learning.rs`, ...).

use std::borrow::Cow;

use rand::RngExt;

use serde::ser::SerializeStruct;

use super::best::BestActions;
use super::coin::{Coin, uniform_action};
use super::memory::Memory;
use super::{AgentKind, AgentSections, QTable, q_learning, sarsa};
use crate::env::Rng;

/// One transition as a table sees it: `(state, action, reward, next state)`.
pub type Transition = (usize, usize, f64, usize);

/// How a tabular agent learns: what one transition and the end of an episode do to its
/// tables. Each tabular agent's file implements it on a unit type and names it in its spec.
pub trait Rule: Sync {
    /// Learns from one transition. `a2` is the next action (SARSA's bootstrap); `epsilon`
    /// is the policy's (Expected SARSA's expectation); `rng` picks Double Q's table.
    #[allow(clippy::too_many_arguments)]
    fn learn(
        &self,
        agent: &mut TdAgent,
        tr: Transition,
        a2: usize,
        terminated: bool,
        alpha: f64,
        epsilon: f64,
        rng: &mut Rng,
    );

    /// The end of an episode (Monte Carlo control learns here; the TD rules have learned).
    fn end_episode(&self, _agent: &mut TdAgent, _alpha: f64) {}

    /// Keeps a second table (Double Q).
    fn two_tables(&self) -> bool {
        false
    }

    /// Acts uniformly at random whatever the table says (the random baseline).
    fn uniform(&self) -> bool {
        false
    }

    /// What it keeps beside the table from the start (Monte Carlo control's episode), if
    /// anything.
    fn new_memory(&self, _q: &QTable) -> Option<Memory> {
        None
    }

    /// Its memory read back from a saved agent: the value under `key`, if it is its key.
    fn load_memory(
        &self,
        _key: &str,
        _value: serde_json::Value,
    ) -> Option<serde_json::Result<Memory>> {
        None
    }

    /// Takes the rule's choices from its config section, if it has one.
    fn configure(&self, _agent: &mut TdAgent, _sections: &AgentSections) {}

    /// The loop compiled for it ([`rule`]): a rule with a loop of its own is stepped there
    /// with nothing of the others in it; every other rule is called through this trait.
    fn fast_path(&self) -> u8 {
        rule::ANY
    }
}

/// A tabular learner: a table, its greedy actions and the kind whose [`Rule`] updates it.
#[derive(Clone, Debug, PartialEq, serde::Deserialize)]
#[serde(try_from = "Stored")]
pub struct TdAgent {
    kind: AgentKind,
    pub(super) q: QTable,
    /// Double Q-learning's second table.
    pub(super) q2: Option<QTable>,
    /// Times each state was acted in, for visit-count schedules.
    visits: Vec<u32>,
    track_visits: bool,
    pub gamma: f64,
    /// What the rule keeps beside the table (Monte Carlo control's episode), saved under
    /// its own key.
    #[serde(skip)]
    pub(super) memory: Option<Memory>,
    /// The greedy action of each row of `q` (empty for Double Q, whose greedy action is on
    /// the sum of two tables). Derived from `q`, so not saved.
    #[serde(skip)]
    pub(super) best: BestActions,
    /// The rule acts uniformly (the random baseline). Derived from the kind, so not saved.
    #[serde(skip)]
    uniform: bool,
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
    /// The rule's memory, under its key.
    #[serde(flatten)]
    rest: serde_json::Map<String, serde_json::Value>,
}

impl TryFrom<Stored> for TdAgent {
    type Error = String;

    fn try_from(s: Stored) -> Result<Self, String> {
        let mut memory = None;
        for (key, value) in s.rest {
            let loaded = rule_of(s.kind).and_then(|r| r.load_memory(&key, value));
            match loaded {
                Some(Ok(m)) => memory = Some(m),
                Some(Err(e)) => return Err(format!("`{key}`: {e}")),
                None => return Err(format!("unknown field `{key}` in a table agent")),
            }
        }
        Ok(TdAgent {
            // A table that does not fill its shape gets no greedy actions; `is_consistent`
            // then refuses the agent.
            best: if s.q2.is_none() && s.q.is_consistent() {
                BestActions::of(&s.q)
            } else {
                BestActions::default()
            },
            uniform: rule_of(s.kind).is_some_and(|r| r.uniform()),
            kind: s.kind,
            q: s.q,
            q2: s.q2,
            visits: s.visits,
            track_visits: s.track_visits,
            gamma: s.gamma,
            memory,
        })
    }
}

/// The table and its counts, then the rule's memory under its own key; the greedy actions
/// are derived, so not saved.
impl serde::Serialize for TdAgent {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut st = s.serialize_struct("TdAgent", 6 + usize::from(self.memory.is_some()))?;
        st.serialize_field("kind", &self.kind)?;
        st.serialize_field("q", &self.q)?;
        st.serialize_field("q2", &self.q2)?;
        st.serialize_field("visits", &self.visits)?;
        st.serialize_field("track_visits", &self.track_visits)?;
        st.serialize_field("gamma", &self.gamma)?;
        if let Some(m) = &self.memory {
            let text = m.0.to_json().map_err(serde::ser::Error::custom)?;
            let raw = serde_json::value::RawValue::from_string(text)
                .map_err(serde::ser::Error::custom)?;
            st.serialize_field(m.0.key(), &raw)?;
        }
        st.end()
    }
}

impl TdAgent {
    /// # Panics
    /// If `kind` is not a tabular learner: planners are built from a model by
    /// [`super::planning`], models by the training layer.
    pub fn new(
        kind: AgentKind,
        n_states: usize,
        n_actions: usize,
        q_init: f64,
        gamma: f64,
        track_visits: bool,
    ) -> Self {
        Self::starting_at(
            kind,
            QTable::new(n_states, n_actions, q_init),
            gamma,
            track_visits,
        )
    }

    /// A learner whose table (both tables, for Double Q) starts as `q`: `agent.q_init`'s
    /// uniform draws.
    ///
    /// # Panics
    /// As [`TdAgent::new`].
    pub fn starting_at(kind: AgentKind, q: QTable, gamma: f64, track_visits: bool) -> Self {
        let rule = rule_of(kind).expect("planners and model agents are not tabular learners");
        let n_states = q.n_states();
        let double = rule.two_tables();
        TdAgent {
            kind,
            uniform: rule.uniform(),
            best: if double {
                BestActions::default()
            } else {
                BestActions::of(&q)
            },
            q2: double.then(|| q.clone()),
            memory: rule.new_memory(&q),
            q,
            visits: if track_visits {
                vec![0; n_states]
            } else {
                Vec::new()
            },
            track_visits,
            gamma,
        }
    }

    /// The rule's memory as its own type, with the table and its greedy actions beside it.
    pub(super) fn memory_mut<M: 'static>(
        &mut self,
    ) -> Option<(&mut M, &mut QTable, &mut BestActions)> {
        let memory = self.memory.as_mut()?.get_mut::<M>()?;
        Some((memory, &mut self.q, &mut self.best))
    }

    /// Gives the rule's memory a new value (a choice read from its section).
    pub(super) fn set_memory(&mut self, memory: Memory) {
        self.memory = Some(memory);
    }

    /// The rule's choices from its section of the config (Monte Carlo control's first- or
    /// every-visit rule, say).
    pub fn configured(mut self, sections: &AgentSections) -> Self {
        if let Some(rule) = rule_of(self.kind) {
            rule.configure(&mut self, sections);
        }
        self
    }

    /// The end of an episode, as the rule has it.
    #[inline]
    pub fn end_episode(&mut self, alpha: f64) {
        if let Some(rule) = rule_of(self.kind) {
            rule.end_episode(self, alpha);
        }
    }

    /// An agent that acts greedily on a given table (planners' results, loaded tables).
    pub fn from_table(kind: AgentKind, q: QTable, gamma: f64) -> Self {
        TdAgent {
            kind,
            uniform: rule_of(kind).is_some_and(|r| r.uniform()),
            best: BestActions::of(&q),
            q,
            q2: None,
            visits: Vec::new(),
            track_visits: false,
            gamma,
            memory: None,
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
            && self.memory.as_ref().is_none_or(|m| m.0.fits(q))
            && (self.q2.is_some() || self.best.fits(q))
            && self.gamma.is_finite()
    }

    pub fn kind(&self) -> AgentKind {
        self.kind
    }

    /// Starts every state's visit count again (for schedules that count visits per episode).
    pub fn forget_visits(&mut self) {
        self.visits.fill(0);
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
        if self.uniform || rng.random::<f64>() < epsilon {
            uniform_action(rng, n)
        } else {
            self.greedy(s)
        }
    }

    /// The greedy action (Double Q: on the sum of both tables), first on ties.
    #[inline]
    pub fn greedy(&self, s: usize) -> usize {
        match &self.q2 {
            None => self.best.get(&self.q, s),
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

    /// Learns from one transition, by the kind's rule (see [`Rule::learn`]). A table given
    /// by a planner learns nothing.
    #[inline]
    #[allow(clippy::too_many_arguments)]
    pub fn learn(
        &mut self,
        tr: Transition,
        a2: usize,
        terminated: bool,
        alpha: f64,
        epsilon: f64,
        rng: &mut Rng,
    ) {
        if let Some(rule) = rule_of(self.kind) {
            rule.learn(self, tr, a2, terminated, alpha, epsilon, rng);
        }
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
        debug_assert!(
            RULE == rule::ANY || Some(RULE) == rule_of(self.kind).map(|r| r.fast_path()),
            "the loop was built for another rule"
        );
        match RULE {
            rule::Q_LEARNING => q_learning::step(self, tr, terminated, alpha, epsilon, rng),
            rule::SARSA => sarsa::step(self, tr, terminated, alpha, epsilon, rng),
            _ => {
                self.learn(tr, 0, terminated, alpha, epsilon, rng);
                self.act(tr.3, epsilon, rng)
            }
        }
    }

    /// [`Self::step`] for the lean loop: no visits are counted (the agent keeps none) and
    /// the explore-or-not draw is [`Coin`]'s integer compare. Same draws, same table.
    ///
    /// `N` is the table's width when the loop is compiled for it ([`Self::narrow`]; 0 when
    /// not): its rows are then fixed-size arrays.
    #[inline(always)]
    pub fn step_lean<const RULE: u8, const N: usize>(
        &mut self,
        tr: (usize, usize, f64, usize),
        terminated: bool,
        alpha: f64,
        coin: Coin,
        rng: &mut Rng,
    ) -> usize {
        debug_assert!(!self.track_visits && !self.uniform && self.q2.is_none());
        debug_assert!(N == 0 || self.narrow(N));
        match RULE {
            rule::Q_LEARNING if N > 0 => {
                let best = q_learning::update_narrow::<N>(self, tr, terminated, alpha);
                coin.choose(best, N, rng)
            }
            rule::SARSA if N > 0 => {
                let a2 = coin.choose(super::qtable::argmax(self.q.row_n::<N>(tr.3)), N, rng);
                sarsa::update(self, tr, a2, terminated, alpha);
                a2
            }
            rule::Q_LEARNING => {
                let best = q_learning::update(self, tr, terminated, alpha);
                coin.choose(best, self.q.n_actions(), rng)
            }
            rule::SARSA => {
                let a2 = coin.choose(self.best.get(&self.q, tr.3), self.q.n_actions(), rng);
                sarsa::update(self, tr, a2, terminated, alpha);
                a2
            }
            _ => unreachable!("the lean loop is built for Q-learning and SARSA only"),
        }
    }

    /// Whether [`Self::step_lean`] serves this agent: Q-learning or SARSA on one table,
    /// counting no visits.
    pub fn lean(&self) -> bool {
        !self.track_visits
            && !self.uniform
            && self.q2.is_none()
            && matches!(self.rule(), rule::Q_LEARNING | rule::SARSA)
    }

    /// Whether the lean loop may treat this agent's rows as arrays of `n` values: its table
    /// is `n` actions wide and keeps no greedy actions ([`super::best::SCAN_ALWAYS`]).
    pub fn narrow(&self, n: usize) -> bool {
        n > 0 && self.q.n_actions() == n && n <= super::best::SCAN_ALWAYS
    }

    /// [`Self::step_lean`] for an environment whose type fixes its action count (`width`,
    /// a constant once the loop is compiled for the type, so only one arm is left of the
    /// match): narrow tables get the fixed-size rows. The caller checks the width once with
    /// [`Self::assert_width`].
    #[inline(always)]
    pub fn step_lean_for<const RULE: u8>(
        &mut self,
        width: Option<usize>,
        tr: (usize, usize, f64, usize),
        terminated: bool,
        alpha: f64,
        coin: Coin,
        rng: &mut Rng,
    ) -> usize {
        match width {
            Some(2) => self.step_lean::<RULE, 2>(tr, terminated, alpha, coin, rng),
            Some(3) => self.step_lean::<RULE, 3>(tr, terminated, alpha, coin, rng),
            Some(4) => self.step_lean::<RULE, 4>(tr, terminated, alpha, coin, rng),
            _ => self.step_lean::<RULE, 0>(tr, terminated, alpha, coin, rng),
        }
    }

    /// Checks, once before a stretch of [`Self::step_lean_for`], that the environment's
    /// fixed width is this table's.
    ///
    /// # Panics
    /// If it is not (the table is built for the environment, so never in a run).
    pub fn assert_width(&self, width: Option<usize>) {
        if let Some(n) = width {
            assert_eq!(
                self.q.n_actions(),
                n,
                "a table built for another environment"
            );
        }
    }

    /// The [`rule`] to build the training loop for.
    pub fn rule(&self) -> u8 {
        rule_of(self.kind).map_or(rule::ANY, |r| r.fast_path())
    }

    /// Epsilon-greedy given the greedy action already known.
    #[inline(always)]
    pub(super) fn choose(&mut self, s: usize, greedy: usize, epsilon: f64, rng: &mut Rng) -> usize {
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

/// The tabular rule of a kind, if it learns a table from episodes.
#[inline(always)]
fn rule_of(kind: AgentKind) -> Option<&'static dyn Rule> {
    kind.spec().rule()
}

/// Which update rule a training loop is compiled for (`TdAgent::step::<RULE>`): Q-learning
/// and SARSA, the rules most runs use, have loops of their own.
pub mod rule {
    pub const Q_LEARNING: u8 = 0;
    pub const SARSA: u8 = 1;
    /// Any kind, matched on every step.
    pub const ANY: u8 = 2;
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
