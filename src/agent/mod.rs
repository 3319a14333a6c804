//! Agents: what acts in an environment and learns from it. They see state indices and action
//! counts only, never the channel or the screen.

mod best;
mod double_q;
pub mod dqn;
mod expected_sarsa;
pub mod linear_rbf;
pub mod mc_control;
pub mod model;
pub mod nn;
pub mod planning;
mod q_learning;
pub mod qtable;
pub mod reinforce;
mod sarsa;
mod td;

use serde::{Deserialize, Serialize};

pub use qtable::{Fault, QTable};
pub use td::TdAgent;
pub use td::rule as td_rule;

/// The agents a config can name (`agent.kind`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum AgentKind {
    Random,
    QLearning,
    Sarsa,
    ExpectedSarsa,
    DoubleQ,
    /// On-policy Monte Carlo control: epsilon-soft, learning from whole episodes' returns.
    McControl,
    PolicyIteration,
    ValueIteration,
    /// Q-learning with a linear model per action on RBF features of the observation.
    RbfQ,
    /// Deep Q-learning: an MLP, a replay buffer and a target network.
    Dqn,
    /// REINFORCE with a learned baseline, a softmax policy on RBF features.
    Reinforce,
}

impl AgentKind {
    /// The name of every kind, in [`Self::ALL`]'s order (what a config's `agent.kind` takes).
    pub const NAMES: [&'static str; 11] = {
        let mut names = [""; 11];
        let mut i = 0;
        while i < names.len() {
            names[i] = Self::ALL[i].name();
            i += 1;
        }
        names
    };

    pub const ALL: [AgentKind; 11] = [
        AgentKind::Random,
        AgentKind::QLearning,
        AgentKind::Sarsa,
        AgentKind::ExpectedSarsa,
        AgentKind::DoubleQ,
        AgentKind::McControl,
        AgentKind::PolicyIteration,
        AgentKind::ValueIteration,
        AgentKind::RbfQ,
        AgentKind::Dqn,
        AgentKind::Reinforce,
    ];

    /// The config name (`q_learning`, ...).
    pub const fn name(self) -> &'static str {
        match self {
            AgentKind::Random => "random",
            AgentKind::QLearning => "q_learning",
            AgentKind::Sarsa => "sarsa",
            AgentKind::ExpectedSarsa => "expected_sarsa",
            AgentKind::DoubleQ => "double_q",
            AgentKind::McControl => "mc_control",
            AgentKind::PolicyIteration => "policy_iteration",
            AgentKind::ValueIteration => "value_iteration",
            AgentKind::RbfQ => "rbf_q",
            AgentKind::Dqn => "dqn",
            AgentKind::Reinforce => "reinforce",
        }
    }

    /// A name for people (`Q-learning`, ...).
    pub fn title(self) -> &'static str {
        match self {
            AgentKind::Random => "random",
            AgentKind::QLearning => "Q-learning",
            AgentKind::Sarsa => "SARSA",
            AgentKind::ExpectedSarsa => "Expected SARSA",
            AgentKind::DoubleQ => "Double Q-learning",
            AgentKind::McControl => "Monte Carlo control",
            AgentKind::PolicyIteration => "policy iteration",
            AgentKind::ValueIteration => "value iteration",
            AgentKind::RbfQ => "Q-learning on RBF features",
            AgentKind::Dqn => "DQN",
            AgentKind::Reinforce => "REINFORCE with baseline",
        }
    }

    pub fn parse(name: &str) -> Option<AgentKind> {
        Self::ALL.into_iter().find(|k| k.name() == name)
    }

    /// Agents that learn a model of the observations instead of a table.
    pub fn is_model(self) -> bool {
        matches!(
            self,
            AgentKind::RbfQ | AgentKind::Dqn | AgentKind::Reinforce
        )
    }

    /// Planners solve the environment's model instead of learning from episodes.
    pub fn is_planning(self) -> bool {
        matches!(self, AgentKind::PolicyIteration | AgentKind::ValueIteration)
    }
}
