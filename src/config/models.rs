//! `[features]`: the RBF features of the agents that read them (their own sections are in
//! their files under `src/agent/`).

use super::*;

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
