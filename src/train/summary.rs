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
    /// Why training ended, written as `budget`, `stop_mean`, `stop_eval`, `quit`, `planned`
    /// or `non_finite`.
    pub stopped: StopReason,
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
    /// A program of the user's that the run was (`rltui run`): its command, how it ended,
    /// its last parameters, and what went wrong on its connection.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub program: Option<ProgramSummary>,
}

/// How a program of the user's ran under `rltui run`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ProgramSummary {
    pub command: Vec<String>,
    /// Its exit status (None: killed by a signal, whose number `signal` is).
    pub exit_code: Option<i32>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub signal: Option<i32>,
    /// How it ended, in words: `exited with status 0`, `was killed by SIGTERM`.
    pub ended: String,
    /// Whether it ever spoke to rltui (a program without a Monitor never does).
    pub connected: bool,
    /// The values of its parameters when it ended (program.json keeps their order).
    pub params: std::collections::BTreeMap<String, f64>,
    /// Each fault of its connection, once, in the order met (garbage, a message too long, a
    /// table that changed shape...).
    #[serde(default)]
    pub problems: Vec<String>,
}

impl ProgramSummary {
    /// rltui's own exit status for the run, as a shell gives one: the program's, or 128 plus
    /// the signal that killed it.
    pub fn shell_status(&self) -> i32 {
        match (self.exit_code, self.signal) {
            (Some(c), _) => c,
            (None, Some(s)) => 128 + s,
            (None, None) => 1,
        }
    }
}

impl Summary {
    /// Whether a stop (a quit, a signal) cut the run short, in training or in its final
    /// evaluation: a resume has something left to do.
    pub fn cut_short(&self) -> bool {
        self.stopped == StopReason::Quit || self.eval.as_ref().is_some_and(|e| e.stopped)
    }
}

/// Why training ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StopReason {
    /// The episodes or steps asked for are done.
    Budget,
    /// The mean return of the last `train.stop_window` episodes reached `train.stop_mean`.
    StopMean,
    /// A periodic evaluation reached `train.stop_eval`.
    StopEval,
    /// A key, a signal or a sweep's stop.
    Quit,
    /// A planner solved the model.
    Planned,
    /// Values stopped being numbers (`fault` says which).
    NonFinite,
    /// A program of the user's (`rltui run`) ended on its own.
    Exited,
    /// The run folder could not be written (a full disk); `fault` says what and where the
    /// rows recorded stand.
    WriteFailed,
}

impl StopReason {
    pub fn as_str(self) -> &'static str {
        match self {
            StopReason::Budget => "budget",
            StopReason::StopMean => "stop_mean",
            StopReason::StopEval => "stop_eval",
            StopReason::Quit => "quit",
            StopReason::Planned => "planned",
            StopReason::NonFinite => "non_finite",
            StopReason::Exited => "exited",
            StopReason::WriteFailed => "write_failed",
        }
    }
}

impl std::fmt::Display for StopReason {
    fn fmt(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.write_str(self.as_str())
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
