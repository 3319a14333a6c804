//! Agents that learn a model of observations instead of a table: one interface for the
//! worker ([`Model`]), one for what builds, loads and sizes them ([`ModelKind`], in the
//! agent's spec), whatever the model is. Each model agent's file implements both.

use std::fmt;

use super::AgentSections;
pub use super::ModelAgent;
use crate::env::Rng;
use crate::features::RbfFeatures;
use crate::param::Param;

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

/// A learner on observations: what the training loop, the evaluation and the screen call.
pub trait Model: Send + fmt::Debug {
    fn n_actions(&self) -> usize;
    /// Length of the observations the model reads.
    fn obs_dims(&self) -> usize;
    fn gamma(&self) -> f64;
    fn set_gamma(&mut self, gamma: f64);
    /// The first action of an episode.
    fn start(&mut self, obs: &[f64], explore: &Explore, rng: &mut Rng) -> usize;
    /// Learns from a transition and gives the next action, with the loss of the update if
    /// one was made.
    fn step(&mut self, tr: &Transition, explore: &Explore, rng: &mut Rng) -> (usize, Option<f64>);
    /// An episode ended; gives the loss of an update made now.
    fn end_episode(&mut self, _explore: &Explore) -> Option<f64> {
        None
    }
    /// The action a greedy evaluation takes.
    fn greedy(&mut self, obs: &[f64]) -> usize;
    /// One value per action at `obs` (Q for value-based agents), for the heatmap.
    fn values(&mut self, obs: &[f64], out: &mut [f64]);
    /// Whether the parameters fit each other and are finite (a checkpoint might not).
    fn is_consistent(&self) -> bool;
    /// Its live parameters ([`super::AgentSpec::live`]) with their values.
    fn live(&self) -> Vec<(Param, f64)> {
        Vec::new()
    }
    /// Sets one of its live parameters; gives the old value and the one applied, or `None`
    /// if it has no such parameter.
    fn set_live(&mut self, _param: Param, _value: f64) -> Option<(f64, f64)> {
        None
    }
}

/// What a model agent's spec knows of its models: how one is built for a run and how much
/// it takes. (Its saved form is the model type's own serde form, under the type's name.)
pub trait ModelKind: Sync {
    /// A new model for a run.
    fn build(&self, inputs: ModelInputs) -> Result<ModelAgent, String>;
    /// What it takes beyond the features, for the estimate made before a run starts.
    fn footprint(&self, _need: &ModelNeeds) -> Vec<Cost> {
        Vec::new()
    }
}

/// What a model is built from.
pub struct ModelInputs<'a> {
    pub obs_dims: usize,
    pub n_actions: usize,
    pub gamma: f64,
    /// The learning rate's first value (`agent.alpha`).
    pub lr: f64,
    pub sections: &'a AgentSections,
    /// The fitted features, for an agent whose spec reads them.
    pub features: Option<RbfFeatures>,
    /// The run's generator for its initial weights.
    pub rng: &'a mut Rng,
}

/// What the size of a model depends on.
pub struct ModelNeeds<'a> {
    pub obs_dims: u64,
    pub n_actions: u64,
    pub sections: &'a AgentSections,
    /// Features over all kernel widths (0 when the agent reads none).
    pub features: u64,
    /// The longest an episode can be, if it is bounded.
    pub episode_limit: Option<u64>,
}

/// One part of a footprint: what it is, its bytes in memory and in the files a save writes.
#[derive(Clone, Debug, PartialEq)]
pub struct Cost {
    pub what: String,
    pub memory: u64,
    pub files: u64,
}

/// Bytes of a number in a saved JSON file (a checkpoint, `model.json`): shortest round-trip
/// text and a comma. A table not yet learned writes `0.0,`; this is the figure of one that
/// has.
pub const JSON_NUMBER: u64 = 20;

/// The product, saturating: sizes of settings at their maxima overflow.
pub fn mul(xs: &[u64]) -> u64 {
    xs.iter().fold(1u64, |t, x| t.saturating_mul(*x))
}
