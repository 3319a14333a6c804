//! The model agents' sections: `[reinforce]`, `[dqn]` and `[features]`.

use super::*;

/// A REINFORCE agent's own settings (its policy's learning rate is `agent.alpha`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReinforceConfig {
    /// Steps each sampled action is held for (one decision).
    #[serde(default = "default_one")]
    pub hold: i64,
    /// Learning rate of the state-value baseline.
    #[serde(default = "default_baseline_alpha")]
    pub baseline_alpha: f64,
    /// Scale each episode's advantages to zero mean and unit deviation.
    #[serde(default)]
    pub normalize: bool,
}

pub(super) fn default_baseline_alpha() -> f64 {
    0.01
}

impl Default for ReinforceConfig {
    fn default() -> Self {
        ReinforceConfig {
            hold: 1,
            baseline_alpha: default_baseline_alpha(),
            normalize: false,
        }
    }
}

/// A DQN agent's own settings (its learning rate is `agent.alpha`, its exploration
/// `agent.epsilon`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DqnConfig {
    /// Hidden layer widths (ReLU).
    #[serde(default = "default_hidden")]
    pub hidden: Vec<i64>,
    #[serde(default = "default_batch")]
    pub batch: i64,
    /// Transitions the replay buffer keeps.
    #[serde(default = "default_replay")]
    pub replay: i64,
    /// Steps before learning starts.
    #[serde(default = "default_warmup")]
    pub warmup: i64,
    /// Steps between updates.
    #[serde(default = "default_one")]
    pub train_every: i64,
    /// Minibatch updates each time it trains (Stable-Baselines3's `gradient_steps`).
    #[serde(default = "default_one")]
    pub gradient_steps: i64,
    /// Gradients are scaled down to this global norm when longer (PyTorch's
    /// `clip_grad_norm_`); none by default.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_grad_norm: Option<f64>,
    /// The target network is copied from the online one every this many `target_unit`s.
    #[serde(default = "default_target_every")]
    pub target_every: i64,
    #[serde(default = "default_target_unit")]
    pub target_unit: crate::agent::dqn::Period,
    #[serde(default = "default_loss")]
    pub loss: crate::agent::dqn::Loss,
}

pub(super) fn default_hidden() -> Vec<i64> {
    vec![128, 128]
}
pub(super) fn default_batch() -> i64 {
    64
}
pub(super) fn default_replay() -> i64 {
    10_000
}
pub(super) fn default_warmup() -> i64 {
    1_000
}
pub(super) fn default_one() -> i64 {
    1
}
pub(super) fn default_target_every() -> i64 {
    10
}
pub(super) fn default_target_unit() -> crate::agent::dqn::Period {
    crate::agent::dqn::Period::Episodes
}
pub(super) fn default_loss() -> crate::agent::dqn::Loss {
    crate::agent::dqn::Loss::Huber
}

impl Default for DqnConfig {
    fn default() -> Self {
        DqnConfig {
            hidden: default_hidden(),
            batch: default_batch(),
            replay: default_replay(),
            warmup: default_warmup(),
            train_every: default_one(),
            gradient_steps: default_one(),
            max_grad_norm: None,
            target_every: default_target_every(),
            target_unit: default_target_unit(),
            loss: default_loss(),
        }
    }
}

/// Random-Fourier RBF features after a standard scaler, as scikit-learn's `StandardScaler`,
/// `FeatureUnion` and `RBFSampler` build them.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FeaturesConfig {
    /// Kernel widths, one sampler each.
    #[serde(default = "default_rbf_gammas")]
    pub gammas: Vec<f64>,
    /// Features per sampler: one count for all, or one per gamma.
    #[serde(default = "default_rbf_components")]
    pub components: Counts,
    /// Observations the scaler is fitted on.
    #[serde(default = "default_fit_samples")]
    pub samples: u64,
    /// Where those observations come from: `space` (uniform over the observation space, as
    /// the reports' `observation_space.sample()`) or `episodes` (a random policy's episodes,
    /// for spaces with unbounded dimensions); absent: `space` when it is bounded.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fit: Option<FitFrom>,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FitFrom {
    Space,
    Episodes,
}

pub(super) fn default_rbf_gammas() -> Vec<f64> {
    vec![5.0, 2.0, 1.0, 0.5]
}
pub(super) fn default_rbf_components() -> Counts {
    Counts::All(100)
}
pub(super) fn default_fit_samples() -> u64 {
    10_000
}

impl Default for FeaturesConfig {
    fn default() -> Self {
        FeaturesConfig {
            gammas: default_rbf_gammas(),
            components: default_rbf_components(),
            samples: default_fit_samples(),
            fit: None,
        }
    }
}

impl FeaturesConfig {
    /// `(components, gamma)` per sampler.
    pub fn union(&self) -> Vec<(usize, f64)> {
        self.gammas
            .iter()
            .enumerate()
            .map(|(i, &g)| {
                let n = match &self.components {
                    Counts::All(n) => *n,
                    Counts::Each(v) => v.get(i).copied().unwrap_or(0),
                };
                (n.max(0) as usize, g)
            })
            .collect()
    }
}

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

pub(super) fn default_true() -> bool {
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
