//! What a run with a model agent needs besides the agent: its features fitted on observations
//! drawn from the environment, and a grid over two observation dimensions on which the screen
//! shows the model (the table of a model run).

use anyhow::{Result, bail};
use rand::{RngExt, SeedableRng};

use crate::agent::model::{ModelAgent, ModelInputs};
use crate::agent::{Family, QTable};
use crate::config::{FitFrom, RunConfig};
use crate::env::{Env, Obs, Rng, Space};
use crate::features::RbfFeatures;

const FEATURE_SALT: u64 = 0xFEA7_0E55;
/// Cells per shown dimension of the model's grid.
const GRID: usize = 24;

/// A model agent ready to train, and the grid it is shown on.
pub struct ModelRun {
    pub agent: ModelAgent,
    pub grid: Grid,
}

/// Builds the config's model agent by its kind. Agents that read features have them fitted
/// here first, on observations drawn from `env` (which is reset) or from the space. The
/// screen's grid spans the fitted observations, or for an agent without features, typical
/// observations of random episodes where the space gives no extent (velocities).
pub fn build(config: &RunConfig, env: &mut dyn Env) -> Result<ModelRun> {
    let spec = env.spec().clone();
    let agent = config.agent.kind.spec();
    let Family::Model(kind) = agent.family else {
        bail!("{} learns no model of observations", agent.name);
    };
    let mut rng = Rng::seed_from_u64(config.train.seed ^ FEATURE_SALT);
    let Space::Box { low, high } = &spec.observation_space else {
        bail!("{} has no continuous observations", spec.id);
    };
    let (features, fitted_on) = if agent.uses_features {
        let (features, samples) = fit_features(config, env, low, high, &mut rng)?;
        (Some(features), Some(samples))
    } else {
        (None, None)
    };
    let model = kind
        .build(ModelInputs {
            obs_dims: low.len(),
            n_actions: spec.n_actions(),
            gamma: config.agent.gamma,
            lr: config.agent.alpha.initial(),
            sections: &config.sections,
            features,
            rng: &mut rng,
        })
        .map_err(|e| anyhow::anyhow!(e))?;
    let samples = match fitted_on {
        Some(samples) => samples,
        None => {
            let mut probe = config.make_env()?;
            sample_episodes(probe.as_mut(), 5_000, &mut rng)
        }
    };
    let grid = Grid::over(&samples, low, high, [0, 1.min(low.len() - 1)]);
    Ok(ModelRun { agent: model, grid })
}

/// RBF features fitted on the space's uniform draws or on random episodes' observations
/// (`features.fit`; absent: the space where it is bounded), and the observations they were
/// fitted on.
fn fit_features(
    config: &RunConfig,
    env: &mut dyn Env,
    low: &[f32],
    high: &[f32],
    rng: &mut Rng,
) -> Result<(RbfFeatures, Vec<Vec<f64>>)> {
    let f = config.features_or_default();
    let bounded = crate::config::space_is_bounded(low, high);
    let from = f.fit.unwrap_or(if bounded {
        FitFrom::Space
    } else {
        FitFrom::Episodes
    });
    let samples = match from {
        FitFrom::Space => sample_space(low, high, f.samples as usize, rng),
        FitFrom::Episodes => sample_episodes(env, f.samples as usize, rng),
    };
    let Some(features) = RbfFeatures::fit(&samples, &f.union(), rng) else {
        bail!("no observations to fit the features on");
    };
    Ok((features, samples))
}

/// Uniform draws from the box, in float32 as Gymnasium's `Box.sample()` gives them.
fn sample_space(low: &[f32], high: &[f32], n: usize, rng: &mut Rng) -> Vec<Vec<f64>> {
    (0..n)
        .map(|_| {
            low.iter()
                .zip(high)
                .map(|(&l, &h)| {
                    let u: f64 = rng.random();
                    (l as f64 + u * (h as f64 - l as f64)) as f32 as f64
                })
                .collect()
        })
        .collect()
}

/// Observations of a uniformly random policy's episodes.
fn sample_episodes(env: &mut dyn Env, n: usize, rng: &mut Rng) -> Vec<Vec<f64>> {
    let n_actions = env.spec().n_actions();
    let mut out = Vec::with_capacity(n);
    let mut obs = env.reset(Some(rng.random()));
    while out.len() < n {
        out.push(as_f64(&obs));
        let step = env.step(rng.random_range(0..n_actions));
        obs = if step.done() {
            env.reset(None)
        } else {
            step.obs
        };
    }
    out
}

/// An observation as the model reads it.
pub fn as_f64(obs: &Obs) -> Vec<f64> {
    let mut buf = Vec::with_capacity(crate::env::MAX_OBS_DIM);
    fill(&mut buf, obs);
    buf
}

/// An observation into a model's `f64` buffer (the training loop reuses one).
pub fn fill(buf: &mut Vec<f64>, obs: &Obs) {
    buf.clear();
    match obs {
        Obs::Box(b) => buf.extend(b.iter().map(|v| *v as f64)),
        Obs::Discrete(s) => buf.push(*s as f64),
    }
}

/// Evaluation episodes of a model agent: greedy, or with `epsilon` exploration drawn from
/// the evaluation's own generator.
pub fn evaluate_model(
    env: &mut dyn Env,
    model: &mut ModelAgent,
    episodes: u64,
    max_steps: u64,
    seed: u64,
    epsilon: f64,
    stop: &crate::train::StopFlag,
) -> crate::train::EvalResult {
    let n = model.n_actions();
    let mut obs_buf = Vec::with_capacity(crate::env::MAX_OBS_DIM);
    crate::train::eval::evaluate_with(env, episodes, max_steps, seed, stop, |obs, rng| {
        if epsilon > 0.0 && rng.random::<f64>() < epsilon {
            rng.random_range(0..n)
        } else {
            fill(&mut obs_buf, obs);
            model.greedy(&obs_buf)
        }
    })
}

/// Where the screen evaluates the model: `GRID` cells over each of two chosen dimensions
/// (between the fitted observations' extremes), every other dimension held at the mean.
#[derive(Clone, Debug, PartialEq)]
pub struct Grid {
    /// Cell centres per dimension: `GRID` of them for a shown dimension, one otherwise.
    pub centres: Vec<Vec<f64>>,
}

impl Grid {
    fn over(samples: &[Vec<f64>], low: &[f32], high: &[f32], shown: [usize; 2]) -> Grid {
        let dims = low.len();
        let centres = (0..dims)
            .map(|d| {
                let values = samples.iter().map(|s| s[d]);
                if shown.contains(&d) {
                    let (mut lo, mut hi) = (low[d] as f64, high[d] as f64);
                    if !crate::config::space_is_bounded(&[low[d]], &[high[d]]) {
                        lo = values.clone().fold(f64::INFINITY, f64::min);
                        hi = values.fold(f64::NEG_INFINITY, f64::max);
                    }
                    if hi.partial_cmp(&lo) != Some(std::cmp::Ordering::Greater) {
                        hi = lo + 1.0;
                    }
                    let w = (hi - lo) / GRID as f64;
                    (0..GRID).map(|i| lo + (i as f64 + 0.5) * w).collect()
                } else {
                    let n = samples.len().max(1) as f64;
                    vec![values.sum::<f64>() / n]
                }
            })
            .collect();
        Grid { centres }
    }

    /// Cells per dimension, the shape of [`Grid::table`] without its action axis.
    pub fn shape(&self) -> Vec<usize> {
        self.centres.iter().map(Vec::len).collect()
    }

    /// The model's values at every cell centre, as a table the heatmap reads like a Q-table.
    pub fn table(&self, agent: &mut ModelAgent) -> QTable {
        let shape = self.shape();
        let n_states: usize = shape.iter().product();
        let n_actions = agent.n_actions();
        let mut values = vec![0.0; n_states * n_actions];
        let mut obs = vec![0.0; shape.len()];
        for (cell, out) in values.chunks_exact_mut(n_actions).enumerate() {
            let mut rest = cell;
            for d in (0..shape.len()).rev() {
                obs[d] = self.centres[d][rest % shape[d]];
                rest /= shape[d];
            }
            agent.values(&obs, out);
        }
        QTable::from_values(n_states, n_actions, values).expect("the grid's shape")
    }
}
