//! DQN as the training layer sees it: a [`Model`] to step, and a [`ModelKind`] that builds
//! one from `[dqn]`, reads one back and sizes it before a run starts.

use super::{Dqn, DqnConfig, DqnParams};
use crate::agent::model::{
    Cost, Explore, JSON_NUMBER, Model, ModelInputs, ModelKind, ModelNeeds, ModelAgent, Transition,
    mul,
};
use crate::env::Rng;
use crate::param::Param;

pub struct DqnKind;

impl ModelKind for DqnKind {
    /// The config's network, its weights drawn from the run's generator.
    fn build(&self, inputs: ModelInputs) -> Result<ModelAgent, String> {
        let d = inputs.sections.dqn.clone().unwrap_or_default();
        let params = DqnParams {
            hidden: d.hidden.iter().map(|w| *w as usize).collect(),
            batch: d.batch as usize,
            replay: d.replay as usize,
            warmup: d.warmup as u64,
            train_every: d.train_every as u64,
            gradient_steps: d.gradient_steps as u64,
            max_grad_norm: d.max_grad_norm.map(|n| n as f32),
            target_every: d.target_every as u64,
            target_unit: d.target_unit,
            loss: d.loss,
            gamma: inputs.gamma,
        };
        Ok(ModelAgent::Dqn(Box::new(Dqn::new(
            inputs.obs_dims,
            inputs.n_actions,
            params,
            inputs.lr,
            inputs.rng,
        ))))
    }

    /// The network (weights, gradients, Adam's two moments, the target copy), the batch's
    /// activations and the replay buffer; a save writes the weights of both networks.
    fn footprint(&self, need: &ModelNeeds) -> Vec<Cost> {
        let d: DqnConfig = need.sections.dqn.clone().unwrap_or_default();
        let mut widths = vec![need.obs_dims];
        widths.extend(d.hidden.iter().map(|w| (*w).max(0) as u64));
        widths.push(need.n_actions);
        let params = widths.windows(2).fold(0u64, |t, w| {
            t.saturating_add(mul(&[w[0], w[1]]).saturating_add(w[1]))
        });
        let units: u64 = widths.iter().sum();
        let batch = (d.batch.max(0) as u64).saturating_mul(units);
        let replay = d.replay.max(0) as u64;
        // Two observations, a reward, an action and a done flag per transition.
        let row = need.obs_dims * 2 * 4 + 4 + 8 + 1;
        vec![
            Cost {
                what: format!("the network ({params} weights)"),
                memory: mul(&[params, 5, 4])
                    .saturating_add(mul(&[batch, 3, 4]))
                    .saturating_add(mul(&[params, 2, JSON_NUMBER])),
                files: mul(&[params, 3, JSON_NUMBER]),
            },
            Cost {
                what: format!("the replay buffer ({replay} transitions)"),
                memory: mul(&[replay, row]),
                files: 0,
            },
        ]
    }
}

impl Model for Dqn {
    fn n_actions(&self) -> usize {
        Dqn::n_actions(self)
    }
    fn obs_dims(&self) -> usize {
        Dqn::obs_dims(self)
    }
    fn gamma(&self) -> f64 {
        Dqn::gamma(self)
    }
    fn set_gamma(&mut self, gamma: f64) {
        Dqn::set_gamma(self, gamma);
    }
    fn start(&mut self, obs: &[f64], explore: &Explore, rng: &mut Rng) -> usize {
        self.act(obs, explore, rng)
    }
    fn step(&mut self, tr: &Transition, explore: &Explore, rng: &mut Rng) -> (usize, Option<f64>) {
        Dqn::step(self, tr, explore, rng)
    }
    /// The target network may follow; no update is made at an episode's end.
    fn end_episode(&mut self, _explore: &Explore) -> Option<f64> {
        Dqn::end_episode(self);
        None
    }
    fn greedy(&mut self, obs: &[f64]) -> usize {
        Dqn::greedy(self, obs)
    }
    fn values(&mut self, obs: &[f64], out: &mut [f64]) {
        Dqn::values(self, obs, out);
    }
    fn is_consistent(&self) -> bool {
        Dqn::is_consistent(self)
    }
    fn live(&self) -> Vec<(Param, f64)> {
        vec![
            (Param::Batch, self.params.batch as f64),
            (Param::TargetEvery, self.params.target_every as f64),
        ]
    }
    /// A batch is kept within the replay buffer.
    fn set_live(&mut self, param: Param, value: f64) -> Option<(f64, f64)> {
        match param {
            Param::Batch => {
                let old = self.set_batch(value.round() as usize);
                Some((old as f64, self.params.batch as f64))
            }
            Param::TargetEvery => {
                let old = self.set_target_every(value.round() as u64);
                Some((old as f64, self.params.target_every as f64))
            }
            _ => None,
        }
    }
}
