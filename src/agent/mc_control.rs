//! On-policy Monte Carlo control (Sutton and Barto, section 5.4): the epsilon-soft policy of
//! the table acts for a whole episode; at its end every visited `(state, action)` moves
//! toward the return that followed it: its first visit only (first-visit MC) or every visit,
//! by a constant step `alpha` or by the running average of its returns (`1 / N(s, a)`).
//!
//! Why the episode is kept: a return is known only once the episode is over. The episode is
//! part of the agent's state, so a checkpoint taken mid-episode resumes it.

use serde::{Deserialize, Serialize};

use super::best::BestActions;
use super::memory::{Memory, RuleMemory};
use super::spec::{AgentSpec, Section, SectionConfig};
use super::td::{Rule, TdAgent, Transition};
use super::{AgentSections, QTable};
use crate::env::Rng;
use crate::key_type::KeyType;

pub const SPEC: AgentSpec = AgentSpec {
    section: Some(Section {
        name: "mc",
        keys: &[
            ("first_visit", KeyType::Bool),
            ("sample_average", KeyType::Bool),
        ],
    }),
    ..AgentSpec::tabular("mc_control", "Monte Carlo control", &McControl)
};

pub struct McControl;

/// A `mc_control` agent's choices (its constant step, when not averaging, is `agent.alpha`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct McConfig {
    /// Learn from each `(state, action)`'s first visit in an episode only (else every visit).
    #[serde(default = "default_true")]
    pub first_visit: bool,
    /// Average every return seen (a step of `1 / N(s, a)`) instead of a constant `alpha`.
    #[serde(default)]
    pub sample_average: bool,
}

fn default_true() -> bool {
    true
}

impl Default for McConfig {
    fn default() -> Self {
        McConfig {
            first_visit: true,
            sample_average: false,
        }
    }
}

impl SectionConfig for McConfig {}

impl Rule for McControl {
    /// Nothing is learned before the episode ends: the step is kept.
    #[inline]
    fn learn(
        &self,
        agent: &mut TdAgent,
        (s, a, r, _): Transition,
        _a2: usize,
        _terminated: bool,
        _alpha: f64,
        _epsilon: f64,
        _rng: &mut Rng,
    ) {
        if let Some((mc, _, _)) = agent.memory_mut::<McState>() {
            mc.episode.push((s, a, r));
        }
    }

    fn end_episode(&self, agent: &mut TdAgent, alpha: f64) {
        let gamma = agent.gamma;
        if let Some((mc, q, best)) = agent.memory_mut::<McState>() {
            mc.learn(q, best, gamma, alpha);
        }
    }

    /// First-visit, constant-alpha until its section says otherwise.
    fn new_memory(&self, q: &QTable) -> Option<Memory> {
        let cells = q.n_states() * q.n_actions();
        Some(Memory::new(McState::new(true, false, cells)))
    }

    fn load_memory(
        &self,
        key: &str,
        value: serde_json::Value,
    ) -> Option<serde_json::Result<Memory>> {
        (key == McState::KEY).then(|| Memory::load::<McState>(value))
    }

    fn configure(&self, agent: &mut TdAgent, sections: &AgentSections) {
        let mc = sections.mc.clone().unwrap_or_default();
        let cells = agent.q.n_states() * agent.q.n_actions();
        let memory = McState::new(mc.first_visit, mc.sample_average, cells);
        agent.set_memory(Memory::new(memory));
    }
}

/// Monte Carlo control's own state beside the table.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct McState {
    /// Each `(state, action)` learns from its first visit in an episode only.
    pub first_visit: bool,
    /// The step is `1 / N(s, a)` (the average of all returns seen) instead of `alpha`.
    pub sample_average: bool,
    /// This episode's `(state, action, reward)` so far.
    pub episode: Vec<(usize, usize, f64)>,
    /// Returns averaged into each `(state, action)`, row-major; empty without
    /// `sample_average`.
    pub counts: Vec<u32>,
}

/// Saved beside the table as `"mc"`.
impl RuleMemory for McState {
    const KEY: &'static str = "mc";

    fn fits(&self, q: &QTable) -> bool {
        self.is_consistent(q)
    }
}

impl McState {
    pub fn new(first_visit: bool, sample_average: bool, cells: usize) -> McState {
        McState {
            first_visit,
            sample_average,
            episode: Vec::new(),
            counts: if sample_average {
                vec![0; cells]
            } else {
                Vec::new()
            },
        }
    }

    fn is_consistent(&self, q: &QTable) -> bool {
        let cells = q.n_states() * q.n_actions();
        (!self.sample_average || self.counts.len() == cells)
            && self
                .episode
                .iter()
                .all(|&(s, a, r)| s < q.n_states() && a < q.n_actions() && r.is_finite())
    }

    /// The end of an episode: the returns, from the last step back, each folded into its
    /// `(state, action)`.
    pub fn learn(&mut self, q: &mut QTable, best: &mut BestActions, gamma: f64, alpha: f64) {
        let n_actions = q.n_actions();
        let episode = std::mem::take(&mut self.episode);
        // The first time each (state, action) was taken, for first-visit MC.
        let mut first = std::collections::HashMap::new();
        if self.first_visit {
            for (t, &(s, a, _)) in episode.iter().enumerate() {
                first.entry(s * n_actions + a).or_insert(t);
            }
        }
        let mut g = 0.0;
        for (t, &(s, a, r)) in episode.iter().enumerate().rev() {
            g = gamma * g + r;
            let cell = s * n_actions + a;
            if self.first_visit && first.get(&cell) != Some(&t) {
                continue;
            }
            let step = if self.sample_average {
                self.counts[cell] = self.counts[cell].saturating_add(1);
                1.0 / f64::from(self.counts[cell])
            } else {
                alpha
            };
            best.nudge(q, s, a, g, step);
        }
        self.episode = episode;
        self.episode.clear();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(first_visit: bool) -> QTable {
        let mut q = QTable::new(2, 2, 0.0);
        let mut best = BestActions::of(&q);
        let mut mc = McState::new(first_visit, true, 4);
        mc.episode = vec![(0, 0, 1.0), (1, 1, 0.0), (0, 0, 2.0)];
        mc.learn(&mut q, &mut best, 1.0, 0.5);
        assert!(mc.episode.is_empty());
        q
    }

    #[test]
    fn first_visit_learns_from_the_first_return_and_every_visit_averages_them_all() {
        // Returns from the end: step 2 sees 2, step 1 sees 2, step 0 sees 3.
        let first = run(true);
        assert_eq!((first.get(0, 0), first.get(1, 1)), (3.0, 2.0));
        let every = run(false);
        assert_eq!((every.get(0, 0), every.get(1, 1)), (2.5, 2.0));
    }

    #[test]
    fn an_agent_saved_mid_episode_reads_back_with_its_episode_under_its_key() {
        use crate::agent::{AgentKind, TdAgent};
        use rand::SeedableRng;
        let mut agent = TdAgent::new(AgentKind::McControl, 3, 2, 0.0, 1.0, false);
        let mut rng = crate::env::Rng::seed_from_u64(0);
        agent.learn((0, 1, 1.0, 2), 0, false, 0.1, 0.1, &mut rng);
        let text = serde_json::to_string(&agent).unwrap();
        assert!(text.contains(r#""mc":{"first_visit":true"#), "{text}");
        let back: TdAgent = serde_json::from_str(&text).unwrap();
        assert_eq!(back, agent);
        assert!(back.is_consistent());
        // A key no rule of this kind keeps is refused, not dropped.
        let bad = text.replace(r#""mc":"#, r#""mcx":"#);
        assert!(serde_json::from_str::<TdAgent>(&bad).is_err());
    }
}
