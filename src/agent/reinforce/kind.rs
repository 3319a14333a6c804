//! REINFORCE as the training layer sees it: a [`Model`] to step, and a [`ModelKind`] that
//! builds one from `[reinforce]` and sizes its episode before a run starts.

use super::{Baseline, Reinforce, RunningMean};
use crate::agent::ModelAgent;
use crate::agent::model::{
    Cost, Explore, JSON_NUMBER, Model, ModelInputs, ModelKind, ModelNeeds, Transition, mul,
};
use crate::env::Rng;
use crate::param::Param;

pub struct ReinforceKind;

impl ModelKind for ReinforceKind {
    /// A uniform policy and a zero baseline on the run's fitted features.
    fn build(&self, inputs: ModelInputs) -> Result<ModelAgent, String> {
        let features = inputs.features.ok_or("reinforce needs fitted features")?;
        let r = inputs.sections.reinforce.clone().unwrap_or_default();
        let mut agent = Reinforce::new(
            features,
            inputs.n_actions,
            inputs.gamma,
            r.hold as u32,
            r.baseline_alpha,
        );
        agent.normalize = r.normalize;
        if r.baseline == Baseline::RunningMean {
            agent.running = Some(RunningMean::default());
        }
        Ok(ModelAgent::Reinforce(Box::new(agent)))
    }

    /// Every decision of an episode is kept until its end (its features, action and
    /// reward), in memory and in a checkpoint taken mid-episode: the time limit bounds it.
    /// An episode without a limit cannot be estimated and is not counted.
    fn footprint(&self, need: &ModelNeeds) -> Vec<Cost> {
        let Some(limit) = need.episode_limit else {
            return Vec::new();
        };
        let hold = need
            .sections
            .reinforce
            .as_ref()
            .map_or(1, |r| r.hold.max(1) as u64);
        let decisions = limit.div_ceil(hold);
        let each = need.features.saturating_add(3);
        vec![Cost {
            what: format!(
                "an episode's decisions (up to {decisions}, env.max_episode_steps = {limit})"
            ),
            memory: mul(&[decisions, each, 8]),
            files: mul(&[decisions, each, JSON_NUMBER]),
        }]
    }
}

impl Model for Reinforce {
    fn n_actions(&self) -> usize {
        Reinforce::n_actions(self)
    }
    fn obs_dims(&self) -> usize {
        Reinforce::obs_dims(self)
    }
    fn gamma(&self) -> f64 {
        self.gamma
    }
    fn set_gamma(&mut self, gamma: f64) {
        self.gamma = gamma;
    }
    /// The softmax explores by itself: no epsilon.
    fn start(&mut self, obs: &[f64], _explore: &Explore, rng: &mut Rng) -> usize {
        Reinforce::start(self, obs, rng)
    }
    fn step(&mut self, tr: &Transition, explore: &Explore, rng: &mut Rng) -> (usize, Option<f64>) {
        (Reinforce::step(self, tr, explore, rng), None)
    }
    fn end_episode(&mut self, explore: &Explore) -> Option<f64> {
        Reinforce::end_episode(self, explore)
    }
    fn greedy(&mut self, obs: &[f64]) -> usize {
        Reinforce::greedy(self, obs)
    }
    fn values(&mut self, obs: &[f64], out: &mut [f64]) {
        Reinforce::values(self, obs, out);
    }
    fn is_consistent(&self) -> bool {
        Reinforce::is_consistent(self)
    }
    fn live(&self) -> Vec<(Param, f64)> {
        vec![(Param::BaselineAlpha, self.baseline_alpha)]
    }
    fn set_live(&mut self, param: Param, value: f64) -> Option<(f64, f64)> {
        (param == Param::BaselineAlpha)
            .then(|| (std::mem::replace(&mut self.baseline_alpha, value), value))
    }
}
