//! Agents: what acts in an environment and learns from it. They see state indices and action
//! counts only, never the channel or the screen.

mod best;
pub mod double_q;
pub mod dqn;
pub mod expected_sarsa;
pub mod linear_rbf;
pub mod mc_control;
pub mod model;
pub mod nn;
pub mod planning;
mod policy_iteration;
pub mod q_learning;
pub mod qtable;
pub mod random;
pub mod reinforce;
pub mod sarsa;
pub mod spec;
mod td;
mod value_iteration;

use serde::{Deserialize, Serialize};

pub use qtable::{Fault, QTable};
pub use spec::{AgentSpec, Family, LiveParam, Note};
pub use td::rule as td_rule;
pub use td::{Rule, TdAgent, Transition as TdTransition};

use crate::param::Param;

/// The one registration list: each line is a kind's variant and the module whose `SPEC`
/// describes it ([`AgentSpec`]). The enum, its names and every question about a kind are
/// made from this list; adding an agent is its file and one line here.
macro_rules! agents {
    ($($(#[$doc:meta])* $kind:ident => $module:ident,)*) => {
        /// The agents a config can name (`agent.kind`), serialized by their spec's name.
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
        pub enum AgentKind {
            $($(#[$doc])* $kind,)*
        }

        impl AgentKind {
            pub const ALL: &'static [AgentKind] = &[$(AgentKind::$kind,)*];

            /// The kind's row, from its own file.
            pub const fn spec(self) -> &'static AgentSpec {
                match self {
                    $(AgentKind::$kind => &$module::SPEC,)*
                }
            }
        }
    };
}

agents! {
    Random => random,
    QLearning => q_learning,
    Sarsa => sarsa,
    ExpectedSarsa => expected_sarsa,
    DoubleQ => double_q,
    McControl => mc_control,
    PolicyIteration => policy_iteration,
    ValueIteration => value_iteration,
    RbfQ => linear_rbf,
    Dqn => dqn,
    Reinforce => reinforce,
}

impl AgentKind {
    /// The name of every kind, in [`Self::ALL`]'s order (what a config's `agent.kind` takes).
    pub const NAMES: [&'static str; Self::ALL.len()] = {
        let mut names = [""; Self::ALL.len()];
        let mut i = 0;
        while i < names.len() {
            names[i] = Self::ALL[i].name();
            i += 1;
        }
        names
    };

    /// The config name (`q_learning`, ...).
    pub const fn name(self) -> &'static str {
        self.spec().name
    }

    /// A name for people (`Q-learning`, ...).
    pub fn title(self) -> &'static str {
        self.spec().title
    }

    pub fn parse(name: &str) -> Option<AgentKind> {
        Self::ALL.iter().copied().find(|k| k.name() == name)
    }

    /// Agents that learn a model of the observations instead of a table.
    pub fn is_model(self) -> bool {
        matches!(self.spec().family, Family::Model)
    }

    /// Planners solve the environment's model instead of learning from episodes.
    pub fn is_planning(self) -> bool {
        matches!(self.spec().family, Family::Planner(_))
    }

    /// Acts uniformly at random whatever its table says (the random baseline).
    pub fn acts_uniformly(self) -> bool {
        self.spec().rule().is_some_and(|r| r.uniform())
    }

    /// The kind whose own parameter `param` is (DQN's batch, say), if it is one kind's.
    pub fn owner_of(param: Param) -> Option<AgentKind> {
        Self::ALL
            .iter()
            .copied()
            .find(|k| k.spec().live.iter().any(|l| l.param == param))
    }

    /// The kind whose own config section `section` is (`dqn`, `mc`, ...).
    pub fn owner_of_section(section: &str) -> Option<AgentKind> {
        Self::ALL
            .iter()
            .copied()
            .find(|k| k.spec().section == Some(section))
    }
}

impl Serialize for AgentKind {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.name())
    }
}

impl<'de> Deserialize<'de> for AgentKind {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let name = String::deserialize(d)?;
        AgentKind::parse(&name)
            .ok_or_else(|| serde::de::Error::unknown_variant(&name, &AgentKind::NAMES))
    }
}
