//! `summary.json`: the figures scripts read after a run. Key names are stable.

use serde::{Deserialize, Serialize};

use super::eval::EvalResult;

/// A number JSON could not hold (serde_json writes an infinite or NaN mean as `null`), read
/// back as NaN: a summary of a run whose returns overflowed is still a summary.
pub fn nan_if_null<'de, D: serde::Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    Option::<f64>::deserialize(d).map(|v| v.unwrap_or(f64::NAN))
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    pub preset: Option<String>,
    pub env: String,
    pub agent: String,
    pub seed: u64,
    /// Training episodes finished.
    pub episodes: u64,
    /// Training environment steps.
    pub steps: u64,
    /// Training wall time (evaluations and checkpoint writes excluded).
    #[serde(deserialize_with = "nan_if_null")]
    pub wall_s: f64,
    #[serde(deserialize_with = "nan_if_null")]
    pub steps_per_s: f64,
    pub train_mean_return_last100: Option<f64>,
    /// Why training ended: `budget`, `stop_mean`, `stop_eval`, `quit`, `planned` or
    /// `non_finite`.
    pub stopped: String,
    /// With `stopped = "non_finite"` (or a screen that paused on it): what turned
    /// non-finite and which parameter to change.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fault: Option<String>,
    pub eval: Option<EvalResult>,
    /// Wall time of the final evaluation (with `eval.steps`, the figure a loop that times
    /// training and testing together is compared with).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub eval_wall_s: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub planning: Option<PlanningSummary>,
    pub run_dir: String,
}

impl Summary {
    /// Whether a stop (a quit, a signal) cut the run short, in training or in its final
    /// evaluation: a resume has something left to do.
    pub fn cut_short(&self) -> bool {
        self.stopped == "quit" || self.eval.as_ref().is_some_and(|e| e.stopped)
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PlanningSummary {
    /// V at the start, averaged over the reset distribution.
    #[serde(deserialize_with = "nan_if_null")]
    pub v_start: f64,
    pub iterations: u64,
    pub sweeps: u64,
    pub converged: bool,
    pub wall_s: f64,
}
