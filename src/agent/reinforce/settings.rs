//! `[reinforce]`: a REINFORCE agent's own settings, their defaults and their checks.

use serde::{Deserialize, Serialize};

use crate::agent::spec::SectionConfig;

/// A REINFORCE agent's own settings (its policy's learning rate is `agent.alpha`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReinforceConfig {
    /// Steps each sampled action is held for (one decision).
    #[serde(default = "one")]
    pub hold: i64,
    /// Learning rate of the state-value baseline.
    #[serde(default = "default_baseline_alpha")]
    pub baseline_alpha: f64,
    /// Scale each episode's advantages to zero mean and unit deviation.
    #[serde(default)]
    pub normalize: bool,
    /// What the returns are measured against.
    #[serde(default, skip_serializing_if = "Baseline::is_learned")]
    pub baseline: Baseline,
}

/// REINFORCE's baseline.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Baseline {
    /// A linear state-value estimate on the features, learned at `baseline_alpha`.
    #[default]
    Learned,
    /// The mean of the returns of the episodes before (report 004's "mean of the total
    /// cumulative rewards over time"), the same for every state.
    RunningMean,
}

impl Baseline {
    fn is_learned(&self) -> bool {
        *self == Baseline::Learned
    }
}

fn default_baseline_alpha() -> f64 {
    0.01
}

impl Default for ReinforceConfig {
    fn default() -> Self {
        ReinforceConfig {
            hold: 1,
            baseline_alpha: default_baseline_alpha(),
            normalize: false,
            baseline: Baseline::Learned,
        }
    }
}

fn one() -> i64 {
    1
}

impl SectionConfig for ReinforceConfig {
    fn check(&self) -> Result<(), String> {
        if !(1..=1000).contains(&self.hold) {
            return Err(format!(
                "`reinforce.hold` is {}; hold each action for 1 to 1000 steps",
                self.hold
            ));
        }
        if !(self.baseline_alpha > 0.0 && self.baseline_alpha <= 1.0) {
            return Err(format!(
                "`reinforce.baseline_alpha` is {}, outside (0, 1]",
                self.baseline_alpha
            ));
        }
        Ok(())
    }
}
