//! What the rest of the program knows of an agent kind, declared in the agent's own file as
//! its `SPEC`: its names, its family (and with it how it learns or plans), what the screen
//! says about it, which parameters it takes while it runs, and which config section is its.
//! The worker, the config checks and the screen ask this; none of them names a kind.
//!
//! Why data and not a trait on the kind: most of what differs between agents is a label or a
//! yes/no, and a `const` row reads like Gymnasium's `register` call. What is behaviour (a
//! tabular rule, a planner) is a function or a trait object inside the row.

use super::model::ModelKind;
use super::planning::Plan;
use super::td::Rule;
use crate::env::TabularModel;
use crate::key_type::KeyType;
use crate::param::Param;

/// Solves an environment's model: `(model, gamma, theta, max_iterations, stop)`.
pub type Solve = fn(&TabularModel, f64, f64, u64, &dyn Fn() -> bool) -> Plan;

/// How an agent comes by its values.
#[derive(Clone, Copy)]
pub enum Family {
    /// A table learned from episodes, by its rule.
    Tabular(&'static dyn Rule),
    /// A table computed from the environment's transition model.
    Planner(Solve),
    /// A model of the observations (features or a network), built and sized by
    /// its kind.
    Model(&'static dyn ModelKind),
}

/// A parameter the agent takes while it runs, beyond the learning rate, the discount and
/// (where it explores by epsilon) epsilon.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LiveParam {
    pub param: Param,
    /// Its label in the screen's panel.
    pub label: &'static str,
    /// What the panel says beside it.
    pub note: Note,
}

/// The words beside a live parameter.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Note {
    Fixed(&'static str),
    /// The value of a config key (a unit the run chose, say), or `default` where it is unset.
    Key {
        key: &'static str,
        default: &'static str,
    },
}

/// An agent's own config section (`[dqn]`): its name and its keys with what each holds. The
/// type that reads it is registered beside the kind in `agent/mod.rs`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Section {
    pub name: &'static str,
    pub keys: &'static [(&'static str, KeyType)],
}

/// The type of an agent's section: its defaults are what an absent section means, and its
/// checks name the key at fault and the fix, in one line.
pub trait SectionConfig: Default {
    fn check(&self) -> Result<(), String> {
        Ok(())
    }
}

/// One agent kind's row.
#[derive(Clone, Copy)]
pub struct AgentSpec {
    /// Its name in a config's `agent.kind` (and in files): `q_learning`.
    pub name: &'static str,
    /// Its name for people: `Q-learning`.
    pub title: &'static str,
    pub family: Family,
    /// Whether an epsilon schedule drives its exploration (REINFORCE's softmax explores by
    /// itself): the panel lists epsilon only then.
    pub explores: bool,
    /// The learning rate's label: `alpha` for tables, `lr` for models.
    pub rate_label: &'static str,
    /// Parameters of its own it takes while running.
    pub live: &'static [LiveParam],
    /// The heatmap's title for its values, and what its value mode shows.
    pub heat: (&'static str, &'static str),
    /// Its own config section (`[dqn]`), if it has one.
    pub section: Option<Section>,
    /// Whether it reads `[features]` (RBF features of the observations).
    pub uses_features: bool,
    /// Tables it keeps while learning, for the memory estimate (Double Q keeps two).
    pub tables: u64,
}

impl AgentSpec {
    /// A tabular learner's row with the usual labels; the rest is set with struct update.
    pub const fn tabular(name: &'static str, title: &'static str, rule: &'static dyn Rule) -> Self {
        AgentSpec {
            name,
            title,
            family: Family::Tabular(rule),
            explores: true,
            rate_label: "alpha",
            live: &[],
            heat: ("Q-table", "max Q"),
            section: None,
            uses_features: false,
            tables: 1,
        }
    }

    /// A planner's row.
    pub const fn planner(name: &'static str, title: &'static str, solve: Solve) -> Self {
        AgentSpec {
            family: Family::Planner(solve),
            ..Self::tabular(name, title, &super::random::Random)
        }
    }

    /// A model agent's row: its learning rate is `lr`.
    pub const fn model(
        name: &'static str,
        title: &'static str,
        heat: (&'static str, &'static str),
        kind: &'static dyn ModelKind,
    ) -> Self {
        AgentSpec {
            family: Family::Model(kind),
            rate_label: "lr",
            heat,
            ..Self::tabular(name, title, &super::random::Random)
        }
    }

    /// The tabular rule, if the agent learns a table from episodes.
    pub fn rule(&self) -> Option<&'static dyn Rule> {
        match self.family {
            Family::Tabular(rule) => Some(rule),
            _ => None,
        }
    }
}
