//! `[dqn]`: a DQN agent's own settings, their defaults and their checks (each names the key
//! at fault and the range it takes).

use serde::{Deserialize, Serialize};

use super::{Loss, Period};
use crate::agent::spec::SectionConfig;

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
    #[serde(default = "one_i64")]
    pub train_every: i64,
    /// Minibatch updates each time it trains (Stable-Baselines3's `gradient_steps`).
    #[serde(default = "one_i64")]
    pub gradient_steps: i64,
    /// Gradients are scaled down to this global norm when longer (PyTorch's
    /// `clip_grad_norm_`); none by default.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_grad_norm: Option<f64>,
    /// The target network is copied from the online one every this many `target_unit`s.
    #[serde(default = "default_target_every")]
    pub target_every: i64,
    #[serde(default = "default_target_unit")]
    pub target_unit: Period,
    #[serde(default = "default_loss")]
    pub loss: Loss,
}

fn default_hidden() -> Vec<i64> {
    vec![128, 128]
}
fn default_batch() -> i64 {
    64
}
fn default_replay() -> i64 {
    10_000
}
fn default_warmup() -> i64 {
    1_000
}
fn one_i64() -> i64 {
    1
}
fn default_target_every() -> i64 {
    10
}
fn default_target_unit() -> Period {
    Period::Episodes
}
fn default_loss() -> Loss {
    Loss::Huber
}

impl Default for DqnConfig {
    fn default() -> Self {
        DqnConfig {
            hidden: default_hidden(),
            batch: default_batch(),
            replay: default_replay(),
            warmup: default_warmup(),
            train_every: one_i64(),
            gradient_steps: one_i64(),
            max_grad_norm: None,
            target_every: default_target_every(),
            target_unit: default_target_unit(),
            loss: default_loss(),
        }
    }
}

impl SectionConfig for DqnConfig {
    /// The settings in range, and a buffer that holds a batch.
    fn check(&self) -> Result<(), String> {
        if self.hidden.is_empty() || self.hidden.len() > 8 {
            return Err(
                "`dqn.hidden` needs 1 to 8 hidden layer widths, such as [128, 128]".to_string(),
            );
        }
        if let Some(w) = self.hidden.iter().find(|w| !(1..=4096).contains(*w)) {
            return Err(format!(
                "`dqn.hidden` holds {w}; every layer width must be between 1 and 4096"
            ));
        }
        let range = |key: &str, v: i64, lo: i64, hi: i64| -> Result<(), String> {
            if (lo..=hi).contains(&v) {
                Ok(())
            } else {
                Err(format!(
                    "`dqn.{key}` is {v}; give a value between {lo} and {hi}"
                ))
            }
        };
        range("batch", self.batch, 1, 65_536)?;
        range("replay", self.replay, 1, 10_000_000)?;
        range("warmup", self.warmup, 0, i64::MAX)?;
        range("train_every", self.train_every, 1, 1_000_000)?;
        range("gradient_steps", self.gradient_steps, 1, 10_000)?;
        if let Some(n) = self.max_grad_norm
            && !(n.is_finite() && n > 0.0)
        {
            return Err(format!(
                "`dqn.max_grad_norm` is {n}; give a positive number (or leave it out: no clipping)"
            ));
        }
        range("target_every", self.target_every, 1, i64::MAX)?;
        if self.replay < self.batch {
            return Err(format!(
                "`dqn.replay` ({}) is smaller than `dqn.batch` ({}): the buffer must hold a batch",
                self.replay, self.batch
            ));
        }
        Ok(())
    }
}
