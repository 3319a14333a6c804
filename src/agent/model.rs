//! Agents that learn a model of observations instead of a table: one interface for the
//! worker, whatever the model is.

use serde::{Deserialize, Serialize};

use super::dqn::Dqn;
use super::linear_rbf::LinearQ;
use super::reinforce::Reinforce;
use crate::env::Rng;

/// One transition as a model-based agent sees it: observations as `f64` vectors.
pub struct Transition<'a> {
    pub obs: &'a [f64],
    pub action: usize,
    pub reward: f64,
    pub next: &'a [f64],
    /// No bootstrap past a terminal state (a truncated one still bootstraps).
    pub terminated: bool,
}

/// The schedules' values at this step: how much to explore and how fast to learn.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Explore {
    pub epsilon: f64,
    pub alpha: f64,
}

/// A learner on observations.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum ModelAgent {
    LinearQ(Box<LinearQ>),
    Dqn(Box<Dqn>),
    Reinforce(Box<Reinforce>),
}

impl ModelAgent {
    pub fn n_actions(&self) -> usize {
        match self {
            ModelAgent::LinearQ(m) => m.n_actions(),
            ModelAgent::Dqn(m) => m.n_actions(),
            ModelAgent::Reinforce(m) => m.n_actions(),
        }
    }

    /// Length of the observations the model reads.
    pub fn obs_dims(&self) -> usize {
        match self {
            ModelAgent::LinearQ(m) => m.obs_dims(),
            ModelAgent::Dqn(m) => m.obs_dims(),
            ModelAgent::Reinforce(m) => m.obs_dims(),
        }
    }

    pub fn gamma(&self) -> f64 {
        match self {
            ModelAgent::LinearQ(m) => m.gamma,
            ModelAgent::Dqn(m) => m.gamma(),
            ModelAgent::Reinforce(m) => m.gamma,
        }
    }

    pub fn set_gamma(&mut self, gamma: f64) {
        match self {
            ModelAgent::LinearQ(m) => m.gamma = gamma,
            ModelAgent::Dqn(m) => m.set_gamma(gamma),
            ModelAgent::Reinforce(m) => m.gamma = gamma,
        }
    }

    /// The first action of an episode.
    pub fn start(&mut self, obs: &[f64], explore: &Explore, rng: &mut Rng) -> usize {
        match self {
            ModelAgent::LinearQ(m) => m.act(obs, explore, rng),
            ModelAgent::Dqn(m) => m.act(obs, explore, rng),
            ModelAgent::Reinforce(m) => m.start(obs, rng),
        }
    }

    /// Learns from a transition and gives the next action, with the loss of the update if
    /// one was made.
    pub fn step(
        &mut self,
        tr: &Transition,
        explore: &Explore,
        rng: &mut Rng,
    ) -> (usize, Option<f64>) {
        match self {
            ModelAgent::LinearQ(m) => {
                let (a, loss) = m.step(tr, explore, rng);
                (a, Some(loss))
            }
            ModelAgent::Dqn(m) => m.step(tr, explore, rng),
            ModelAgent::Reinforce(m) => (m.step(tr, explore, rng), None),
        }
    }

    /// An episode ended (DQN's target network may follow, REINFORCE learns); gives the
    /// loss of an update made now.
    pub fn end_episode(&mut self, explore: &Explore) -> Option<f64> {
        match self {
            ModelAgent::LinearQ(_) => None,
            ModelAgent::Dqn(m) => {
                m.end_episode();
                None
            }
            ModelAgent::Reinforce(m) => m.end_episode(explore),
        }
    }

    /// The action a greedy evaluation takes.
    pub fn greedy(&mut self, obs: &[f64]) -> usize {
        match self {
            ModelAgent::LinearQ(m) => m.greedy(obs),
            ModelAgent::Dqn(m) => m.greedy(obs),
            ModelAgent::Reinforce(m) => m.greedy(obs),
        }
    }

    /// One value per action at `obs` (Q for value-based agents), for the heatmap.
    pub fn values(&mut self, obs: &[f64], out: &mut [f64]) {
        match self {
            ModelAgent::LinearQ(m) => m.values(obs, out),
            ModelAgent::Dqn(m) => m.values(obs, out),
            ModelAgent::Reinforce(m) => m.values(obs, out),
        }
    }

    /// Whether the parameters fit each other and are finite (a checkpoint might not).
    pub fn is_consistent(&self) -> bool {
        match self {
            ModelAgent::LinearQ(m) => m.is_consistent(),
            ModelAgent::Dqn(m) => m.is_consistent(),
            ModelAgent::Reinforce(m) => m.is_consistent(),
        }
    }
}
