//! The run configuration: a TOML schema, presets embedded in the binary, dotted `--set`
//! overrides, and validation that names the key at fault and the fix.
//!
//! Every key is checked against one schema table before serde sees the document, so an
//! unknown key gets the closest valid name and a wrong type names the key and what it wants,
//! each in one line (serde's own messages are multi-line and name neither).

use std::path::Path;

use serde::{Deserialize, Serialize};
use toml::Value;

use crate::agent::{AgentKind, AgentSections};
use crate::discretize::{Discretizer, Mode};
use crate::env::{self, EnvSpec, closest};
use crate::param::Param;
use crate::schedule::{ScheduleSpec, Unit};

/// Everything a run needs, fully resolved: the `config.toml` written into the run folder.
///
/// No `deny_unknown_fields` here: serde does not support it beside `flatten`, and every
/// document is checked key by key against the schema before serde sees it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunConfig {
    /// The preset this came from, if any (names the run folder and the summary).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub preset: Option<String>,
    /// One line: what the experiment is and which report's setting it reproduces.
    #[serde(default)]
    pub description: String,
    pub env: EnvConfig,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub discretize: Option<DiscretizeConfig>,
    pub agent: AgentConfig,
    /// Features of a model agent (`rbf_q`); absent: the defaults of the reports.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub features: Option<FeaturesConfig>,
    /// The agent's own section (`[dqn]`, `[mc]`, ...), as its file declares it; absent: the
    /// defaults.
    #[serde(flatten)]
    pub sections: AgentSections,
    #[serde(default)]
    pub train: TrainConfig,
    #[serde(default)]
    pub eval: EvalConfig,
    #[serde(default)]
    pub output: OutputConfig,
    /// The screen's settings (nothing here changes what a run learns).
    #[serde(default, skip_serializing_if = "TuiConfig::is_default")]
    pub tui: TuiConfig,
    /// How much memory and disk a run may take (checked before it starts).
    #[serde(default, skip_serializing_if = "LimitsConfig::is_default")]
    pub limits: LimitsConfig,
}

/// The most a run may take, in GiB: a run estimated beyond either is refused before it
/// starts, with the estimate. Why defaults this low: every preset takes a few MB, and a
/// setting one digit too long (`bins = 99` on four dimensions) otherwise takes the machine.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LimitsConfig {
    #[serde(default = "default_limit_gib")]
    pub memory_gib: f64,
    #[serde(default = "default_limit_gib")]
    pub files_gib: f64,
}

fn default_limit_gib() -> f64 {
    2.0
}

impl Default for LimitsConfig {
    fn default() -> Self {
        LimitsConfig {
            memory_gib: default_limit_gib(),
            files_gib: default_limit_gib(),
        }
    }
}

impl LimitsConfig {
    fn is_default(&self) -> bool {
        *self == LimitsConfig::default()
    }
}

#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TuiConfig {
    /// The pace a screen trains at from the start: `"max"`, episodes per second (`200`), or
    /// steps per second (`"8steps"`); absent: the budget stretched to about 30 seconds.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pace: Option<crate::pace::PaceSetting>,
}

impl TuiConfig {
    fn is_default(&self) -> bool {
        *self == TuiConfig::default()
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EnvConfig {
    pub id: String,
    /// The time limit: a number of steps, or 0 for none. Absent: the env id's own.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_episode_steps: Option<u32>,
    /// Gymnasium constructor arguments (`is_slippery`, `map_name`, ...).
    #[serde(default, skip_serializing_if = "toml::Table::is_empty")]
    pub kwargs: toml::Table,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DiscretizeConfig {
    #[serde(default)]
    pub mode: Mode,
    /// Bins per dimension (mode `bins`): one number for all, or one per dimension.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bins: Option<Counts>,
    /// Evenly spaced edges per dimension (mode `edges`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub edges: Option<Counts>,
    /// Bounds per dimension; absent: the observation space's (which must then be finite).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub low: Option<Vec<f64>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub high: Option<Vec<f64>>,
    /// Rounding step per dimension (mode `round`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub step: Option<Vec<f64>>,
}

/// One count for every dimension, or one per dimension.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Counts {
    All(i64),
    Each(Vec<i64>),
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AgentConfig {
    pub kind: AgentKind,
    /// Learning rate: a number, or a schedule table.
    #[serde(default = "default_alpha", with = "schedule_value")]
    pub alpha: ScheduleSpec,
    #[serde(default = "default_gamma")]
    pub gamma: f64,
    /// Exploration rate: a number, or a schedule table.
    #[serde(default = "default_epsilon", with = "schedule_value")]
    pub epsilon: ScheduleSpec,
    /// What a learned table starts at: a number, or uniform(low, high) from the run's seed.
    #[serde(default)]
    pub q_init: QInit,
    /// Planners: stop when no value changes by more than this.
    #[serde(default = "default_theta")]
    pub theta: f64,
    /// Planners: at most this many sweeps (value iteration) or improvements (policy iteration).
    #[serde(default = "default_max_iterations")]
    pub max_iterations: u64,
}

fn default_alpha() -> ScheduleSpec {
    ScheduleSpec::constant(0.1)
}
fn default_epsilon() -> ScheduleSpec {
    ScheduleSpec::constant(0.1)
}
fn default_gamma() -> f64 {
    0.99
}
fn default_theta() -> f64 {
    1e-10
}
fn default_max_iterations() -> u64 {
    100_000
}

/// A schedule written as a plain number (a constant) or as a table with a `kind`.
mod schedule_value {
    use super::*;
    use serde::{Deserializer, Serializer};

    pub fn serialize<S: Serializer>(spec: &ScheduleSpec, s: S) -> Result<S::Ok, S::Error> {
        match spec {
            ScheduleSpec::Constant { value } => s.serialize_f64(*value),
            other => other.serialize(s),
        }
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<ScheduleSpec, D::Error> {
        #[derive(Deserialize)]
        #[serde(untagged)]
        enum Raw {
            Number(f64),
            Table(ScheduleSpec),
        }
        Ok(match Raw::deserialize(d)? {
            Raw::Number(value) => ScheduleSpec::Constant { value },
            Raw::Table(spec) => spec,
        })
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrainConfig {
    /// Budget in episodes.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub episodes: Option<u64>,
    /// Budget in environment steps (a run stops mid-episode when it is spent).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub steps: Option<u64>,
    #[serde(default)]
    pub seed: u64,
    /// Stop early once the mean return of the last `stop_window` episodes reaches this.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stop_mean: Option<f64>,
    #[serde(default = "default_stop_window")]
    pub stop_window: u64,
    /// Stop early once a periodic evaluation (`eval.every`) scores this mean return: the
    /// "solved" rule of Stable-Baselines3's `StopTrainingOnRewardThreshold`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stop_eval: Option<f64>,
    /// Parameter changes to apply at given episodes: what a screen session recorded in
    /// `events.csv`, replayed, so the same seed and changes give the same run.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub changes: Vec<ScheduledChange>,
    /// Write `checkpoint.json` every this many episodes (0: only on `s`, on quit and at the
    /// end), for `rltui train --resume`.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub checkpoint_every: u64,
}

fn is_zero(n: &u64) -> bool {
    *n == 0
}

/// `{ episode = 1834, key = "alpha", value = 0.2 }`: set a parameter when `episode` episodes
/// are done.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScheduledChange {
    pub episode: u64,
    pub key: String,
    pub value: f64,
}

fn default_stop_window() -> u64 {
    100
}

impl Default for TrainConfig {
    fn default() -> Self {
        TrainConfig {
            episodes: None,
            steps: None,
            seed: 0,
            stop_mean: None,
            stop_window: default_stop_window(),
            stop_eval: None,
            changes: Vec::new(),
            checkpoint_every: 0,
        }
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EvalConfig {
    /// Greedy episodes after training.
    #[serde(default = "default_eval_episodes")]
    pub episodes: u64,
    /// Exploration during evaluation (0: greedy).
    #[serde(default)]
    pub epsilon: f64,
    /// Seed of the evaluation episodes; absent: the training seed plus 1,000,003.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seed: Option<u64>,
    /// Evaluate during training every this many episodes (or steps, with a step budget);
    /// 0: never.
    #[serde(default)]
    pub every: u64,
    /// Episodes per evaluation during training; absent: `episodes`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub periodic_episodes: Option<u64>,
    /// An evaluation episode stops here and counts as a failure, so a looping greedy policy
    /// never hangs a run.
    #[serde(default = "default_eval_max_steps")]
    pub max_steps: u64,
    /// The time limit of evaluation episodes when it differs from training's (a report that
    /// trains MountainCar with 1000 steps and tests at the standard 200); 0: none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_episode_steps: Option<u32>,
}

fn default_eval_episodes() -> u64 {
    100
}
fn default_eval_max_steps() -> u64 {
    10_000
}

impl Default for EvalConfig {
    fn default() -> Self {
        EvalConfig {
            episodes: default_eval_episodes(),
            epsilon: 0.0,
            seed: None,
            every: 0,
            periodic_episodes: None,
            max_steps: default_eval_max_steps(),
            max_episode_steps: None,
        }
    }
}

impl EvalConfig {
    /// The seed evaluation episodes use, apart from training's.
    pub fn seed_for(&self, train_seed: u64) -> u64 {
        self.seed.unwrap_or(train_seed.wrapping_add(1_000_003))
    }
}

/// Whether uniform draws from these bounds look like observations: CartPole's velocities are
/// "bounded" by float32's largest value, which no episode comes near.
pub fn space_is_bounded(low: &[f32], high: &[f32]) -> bool {
    low.iter()
        .chain(high)
        .all(|v| v.is_finite() && v.abs() <= 1e6)
}

#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutputConfig {
    /// The run folder; absent: `runs/<preset>-<timestamp>`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dir: Option<String>,
    /// Episodes per `metrics.csv` row; 0: one row per episode up to 10,000 episodes, then
    /// windows that keep the file near 10,000 rows (a row costs about a microsecond to write,
    /// which is a hundred fast steps).
    #[serde(default)]
    pub metrics_every: u64,
    /// Also write a TensorBoard event file (`tb/` in the run folder) with CleanRL's and
    /// Stable-Baselines3's tag names.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub tensorboard: bool,
}

/// A configuration problem: one line naming the key, what is wrong, and the fix. The kinds
/// are what a caller may treat apart (a sweep skips a run that is too large; a file that
/// cannot be read is not the config's fault); each says itself in that one line.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ConfigError {
    /// A preset that does not exist or a file that cannot be read.
    #[error("{0}")]
    Source(String),
    /// Text that is not TOML.
    #[error("{origin}:{line}:{col}: {message}; fix the TOML syntax there")]
    Syntax {
        origin: String,
        line: usize,
        col: usize,
        message: String,
    },
    /// A key no config takes; `hint` names the nearest valid ones.
    #[error("unknown key `{key}`{hint}")]
    UnknownKey { key: String, hint: String },
    /// The environment refused its id or its arguments.
    #[error("{0}")]
    Env(String),
    /// A run whose estimate passes `limits.memory_gib` or `limits.files_gib`.
    #[error("{0}")]
    TooLarge(String),
    /// A value of the wrong type or out of range, or settings that do not go together.
    #[error("{0}")]
    Invalid(String),
}

fn err<T>(msg: impl Into<String>) -> Result<T, ConfigError> {
    Err(ConfigError::Invalid(msg.into()))
}

mod build;
pub mod footprint;
mod load;
mod models;
mod q_init;
mod schema;
#[cfg(test)]
mod tests;
mod validate;

pub use load::{Overrides, Source, apply_set, load, parse_toml};
pub use models::{FeaturesConfig, FitFrom};
pub use q_init::QInit;
use schema::*;
pub(crate) use validate::check_schedule_range;
