//! The agent a run trains: a table (the tabular agents) or a model of the observations.

use std::borrow::Cow;

use serde::{Deserialize, Serialize};

use crate::agent::model::ModelAgent;
use crate::agent::{QTable, TdAgent};
use crate::param::Param;

/// Untagged, so a checkpoint written before model agents existed still reads as a table.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Learner {
    Table(TdAgent),
    Model(Box<ModelAgent>),
}

impl Learner {
    pub fn gamma(&self) -> f64 {
        match self {
            Learner::Table(t) => t.gamma,
            Learner::Model(m) => m.gamma(),
        }
    }

    pub fn set_gamma(&mut self, gamma: f64) -> f64 {
        match self {
            Learner::Table(t) => std::mem::replace(&mut t.gamma, gamma),
            Learner::Model(m) => {
                let old = m.gamma();
                m.set_gamma(gamma);
                old
            }
        }
    }

    /// The model agent's own parameters with their values: what the panel lists after the
    /// schedules' and the discount.
    pub fn own_params(&self) -> Vec<(Param, f64)> {
        match self {
            Learner::Model(m) => m.live(),
            Learner::Table(_) => vec![],
        }
    }

    /// Sets one of the agent's own parameters; gives the old value and the one applied (a
    /// batch is kept within the replay buffer), or `None` if this agent has no such parameter.
    pub fn set_own(&mut self, param: Param, value: f64) -> Option<(f64, f64)> {
        match self {
            Learner::Model(m) => m.set_live(param, value),
            Learner::Table(_) => None,
        }
    }

    /// The tabular agent, if this is one.
    pub fn table_agent(&self) -> Option<&TdAgent> {
        match self {
            Learner::Table(t) => Some(t),
            Learner::Model(_) => None,
        }
    }

    /// The Q-table of a tabular agent.
    pub fn q_table(&self) -> Option<Cow<'_, QTable>> {
        self.table_agent().map(TdAgent::q_table)
    }

    /// Whether every learned value is finite (what a checkpoint may hold).
    pub fn all_finite(&self) -> bool {
        match self {
            Learner::Table(t) => t.q_table().all_finite(),
            Learner::Model(m) => m.is_consistent(),
        }
    }

    /// Whether the parts fit each other (a checkpoint read from disk might not).
    pub fn is_consistent(&self) -> bool {
        match self {
            Learner::Table(t) => t.is_consistent(),
            Learner::Model(m) => m.is_consistent(),
        }
    }
}
