//! The run configuration: a TOML schema, presets embedded in the binary, dotted `--set`
//! overrides, and validation that names the key at fault and the fix.
//!
//! Every key is checked against one schema table before serde sees the document, so an
//! unknown key gets the closest valid name and a wrong type names the key and what it wants,
//! each in one line (serde's own messages are multi-line and name neither).

use std::path::Path;

use serde::{Deserialize, Serialize};
use toml::Value;

use crate::agent::AgentKind;
use crate::discretize::{Discretizer, Mode};
use crate::env::{self, EnvSpec, closest};
use crate::param::Param;
use crate::schedule::{ScheduleSpec, Unit};

/// Everything a run needs, fully resolved: the `config.toml` written into the run folder.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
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
    /// A `reinforce` agent's action hold and baseline learning rate; absent: the defaults.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reinforce: Option<ReinforceConfig>,
    /// The network, replay and target of a `dqn` agent; absent: the defaults.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dqn: Option<DqnConfig>,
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
    /// Initial value of every table entry.
    #[serde(default)]
    pub q_init: f64,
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

fn default_baseline_alpha() -> f64 {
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
fn default_one() -> i64 {
    1
}
fn default_target_every() -> i64 {
    10
}
fn default_target_unit() -> crate::agent::dqn::Period {
    crate::agent::dqn::Period::Episodes
}
fn default_loss() -> crate::agent::dqn::Loss {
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

fn default_rbf_gammas() -> Vec<f64> {
    vec![5.0, 2.0, 1.0, 0.5]
}
fn default_rbf_components() -> Counts {
    Counts::All(100)
}
fn default_fit_samples() -> u64 {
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
}

/// A configuration problem: one line naming the key, what is wrong, and the fix.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{0}")]
pub struct ConfigError(pub String);

fn err<T>(msg: impl Into<String>) -> Result<T, ConfigError> {
    Err(ConfigError(msg.into()))
}

// ---------------------------------------------------------------------------------- schema

#[derive(Clone, Copy, Debug, PartialEq)]
enum Ty {
    Float,
    Int,
    Bool,
    Str,
    FloatList,
    /// One integer or a list of them.
    Counts,
    /// A number, or a table of schedule keys.
    Schedule,
    /// Any table (checked by the environment itself).
    AnyTable,
    /// A list of `{ episode, key, value }` tables.
    Changes,
    /// `"max"`, a positive number, or `"<n>steps"`.
    Pace,
    /// One number for every dimension, or a list of one per dimension.
    Floats,
    Choice(&'static [&'static str]),
}

const AGENT_KINDS: &[&str] = &[
    "random",
    "q_learning",
    "sarsa",
    "expected_sarsa",
    "double_q",
    "policy_iteration",
    "value_iteration",
    "rbf_q",
    "dqn",
    "reinforce",
];
const SCHEDULE_KINDS: &[&str] = &["constant", "exponential", "linear", "window", "visits"];

/// Every key a config may hold, with its type.
const SCHEMA: &[(&str, Ty)] = &[
    ("preset", Ty::Str),
    ("description", Ty::Str),
    ("env.id", Ty::Str),
    ("env.max_episode_steps", Ty::Int),
    ("env.kwargs", Ty::AnyTable),
    ("discretize.mode", Ty::Choice(&["bins", "edges", "round"])),
    ("discretize.bins", Ty::Counts),
    ("discretize.edges", Ty::Counts),
    ("discretize.low", Ty::Floats),
    ("discretize.high", Ty::Floats),
    ("discretize.step", Ty::Floats),
    ("agent.kind", Ty::Choice(AGENT_KINDS)),
    ("agent.alpha", Ty::Schedule),
    ("agent.gamma", Ty::Float),
    ("agent.epsilon", Ty::Schedule),
    ("agent.q_init", Ty::Float),
    ("agent.theta", Ty::Float),
    ("agent.max_iterations", Ty::Int),
    ("features.gammas", Ty::FloatList),
    ("features.components", Ty::Counts),
    ("features.samples", Ty::Int),
    ("features.fit", Ty::Choice(&["space", "episodes"])),
    ("reinforce.hold", Ty::Int),
    ("reinforce.baseline_alpha", Ty::Float),
    ("reinforce.normalize", Ty::Bool),
    ("dqn.hidden", Ty::Counts),
    ("dqn.batch", Ty::Int),
    ("dqn.replay", Ty::Int),
    ("dqn.warmup", Ty::Int),
    ("dqn.train_every", Ty::Int),
    ("dqn.gradient_steps", Ty::Int),
    ("dqn.max_grad_norm", Ty::Float),
    ("dqn.target_every", Ty::Int),
    ("dqn.target_unit", Ty::Choice(&["episodes", "steps"])),
    ("dqn.loss", Ty::Choice(&["huber", "mse"])),
    ("train.episodes", Ty::Int),
    ("train.steps", Ty::Int),
    ("train.seed", Ty::Int),
    ("train.stop_mean", Ty::Float),
    ("train.stop_eval", Ty::Float),
    ("train.stop_window", Ty::Int),
    ("train.changes", Ty::Changes),
    ("train.checkpoint_every", Ty::Int),
    ("eval.episodes", Ty::Int),
    ("eval.epsilon", Ty::Float),
    ("eval.seed", Ty::Int),
    ("eval.every", Ty::Int),
    ("eval.periodic_episodes", Ty::Int),
    ("eval.max_steps", Ty::Int),
    ("eval.max_episode_steps", Ty::Int),
    ("output.dir", Ty::Str),
    ("output.metrics_every", Ty::Int),
    ("tui.pace", Ty::Pace),
    ("limits.memory_gib", Ty::Float),
    ("limits.files_gib", Ty::Float),
];

/// The keys of a schedule table, with their types.
const SCHEDULE_KEYS: &[(&str, Ty)] = &[
    ("kind", Ty::Choice(SCHEDULE_KINDS)),
    ("value", Ty::Float),
    ("start", Ty::Float),
    ("end", Ty::Float),
    ("decay", Ty::Float),
    ("min", Ty::Float),
    ("over", Ty::Int),
    ("unit", Ty::Choice(&["episodes", "steps"])),
    ("from", Ty::Int),
    ("to", Ty::Int),
    ("n0", Ty::Float),
];

/// Which schedule keys each kind takes (besides `kind`).
fn schedule_fields(kind: &str) -> &'static [&'static str] {
    match kind {
        "constant" => &["value"],
        "exponential" => &["start", "decay", "min"],
        "linear" => &["start", "end", "over", "unit"],
        "window" => &["start", "end", "from", "to"],
        _ => &["n0", "min"],
    }
}

/// Every valid dotted key, for suggestions.
fn all_keys() -> Vec<String> {
    let mut keys: Vec<String> = SCHEMA.iter().map(|(k, _)| k.to_string()).collect();
    for base in ["agent.alpha", "agent.epsilon"] {
        keys.extend(SCHEDULE_KEYS.iter().map(|(k, _)| format!("{base}.{k}")));
    }
    keys
}

fn leaf_type(path: &str) -> Option<Ty> {
    if let Some((_, ty)) = SCHEMA.iter().find(|(k, _)| *k == path) {
        return Some(*ty);
    }
    for base in ["agent.alpha.", "agent.epsilon."] {
        if let Some(rest) = path.strip_prefix(base) {
            return SCHEDULE_KEYS
                .iter()
                .find(|(k, _)| *k == rest)
                .map(|(_, t)| *t);
        }
    }
    None
}

fn is_section(path: &str) -> bool {
    SCHEMA
        .iter()
        .any(|(k, _)| k.starts_with(&format!("{path}.")))
}

fn unknown_key(path: &str) -> ConfigError {
    let keys = all_keys();
    let (parent, _) = path.rsplit_once('.').unwrap_or(("", path));
    // Suggest among the siblings first, then among every key.
    let siblings: Vec<&str> = keys
        .iter()
        .map(String::as_str)
        .filter(|k| k.rsplit_once('.').map_or("", |(p, _)| p) == parent)
        .collect();
    let all: Vec<&str> = keys.iter().map(String::as_str).collect();
    let hint = closest(path, &siblings)
        .or_else(|| closest(path, &all))
        .map(|c| format!(" (did you mean `{c}`?)"))
        .unwrap_or_else(|| {
            if siblings.is_empty() {
                String::new()
            } else {
                format!("; valid keys here: {}", siblings.join(", "))
            }
        });
    ConfigError(format!("unknown key `{path}`{hint}"))
}

fn describe(v: &Value) -> String {
    match v {
        Value::String(s) => format!("the string \"{s}\""),
        Value::Integer(i) => format!("the integer {i}"),
        Value::Float(f) => format!("the number {f}"),
        Value::Boolean(b) => format!("the boolean {b}"),
        Value::Datetime(d) => format!("the date {d}"),
        Value::Array(_) => "a list".to_string(),
        Value::Table(_) => "a table".to_string(),
    }
}

/// Checks a value against its type, turning integers into floats where numbers are wanted.
fn check_leaf(path: &str, ty: Ty, v: &mut Value) -> Result<(), ConfigError> {
    let wrong = |want: &str, v: &Value| {
        err(format!(
            "`{path}` must be {want}, got {}; fix it in the config or with --set {path}=...",
            describe(v)
        ))
    };
    match ty {
        Ty::Float => match v {
            Value::Integer(i) => *v = Value::Float(*i as f64),
            Value::Float(_) => {}
            other => return wrong("a number", other),
        },
        Ty::Bool => {
            if !v.is_bool() {
                return wrong("true or false", v);
            }
        }
        Ty::Int => {
            match v {
                Value::Integer(i) if *i >= 0 => {}
                Value::Integer(i) => {
                    return err(format!("`{path}` must be zero or more, got {i}"));
                }
                // `1e3` is a whole number written as a float: taken as 1000 (exactly, below 2^53).
                Value::Float(f)
                    if f.fract() == 0.0 && (0.0..=9_007_199_254_740_992.0).contains(f) =>
                {
                    *v = Value::Integer(*f as i64);
                }
                Value::Float(f) if f.is_finite() && f.fract() == 0.0 && *f > 0.0 => {
                    return err(format!(
                        "`{path}` is {f:e}, too large to be a whole number exactly; give it as an \
                     integer below {}",
                        i64::MAX
                    ));
                }
                other => return wrong("a whole number", other),
            }
            // Time limits are counted in 32 bits (Gymnasium's are small numbers).
            if let Some(i) = v.as_integer()
                && path.ends_with("max_episode_steps")
                && i > i64::from(u32::MAX)
            {
                return err(format!(
                    "`{path}` is {i}, more steps than an episode can count; give a limit up \
                     to {}, or 0 for none",
                    u32::MAX
                ));
            }
        }
        Ty::Str => {
            if !v.is_str() {
                return wrong("a string (in quotes)", v);
            }
        }
        Ty::FloatList => match v {
            Value::Array(items) => {
                for item in items.iter_mut() {
                    match item {
                        Value::Integer(i) => *item = Value::Float(*i as f64),
                        Value::Float(_) => {}
                        other => return wrong("a list of numbers", &other.clone()),
                    }
                }
            }
            other => return wrong("a list of numbers such as [-1.2, 0.6]", other),
        },
        // One number stands for every dimension: a list of one, checked as a list.
        Ty::Floats => {
            if v.is_integer() || v.is_float() {
                *v = Value::Array(vec![v.clone()]);
            }
            if !v.is_array() {
                return wrong(
                    "a number for every dimension or a list of one per dimension, such as \
                     [0.1, 0.01]",
                    v,
                );
            }
            return check_leaf(path, Ty::FloatList, v);
        }
        Ty::Counts => match v {
            Value::Integer(_) => {}
            Value::Array(items) if items.iter().all(Value::is_integer) => {}
            other => return wrong("a whole number or a list of them such as [20, 20]", other),
        },
        Ty::Changes => {
            let example = "[{ episode = 100, key = \"alpha\", value = 0.2 }]";
            let Value::Array(items) = v else {
                return wrong(&format!("a list such as {example}"), v);
            };
            for (i, item) in items.iter_mut().enumerate() {
                let Value::Table(t) = item else {
                    return err(format!("`{path}[{i}]` must be a table such as {example}"));
                };
                for k in t.keys() {
                    if !["episode", "key", "value"].contains(&k.as_str()) {
                        return err(format!(
                            "`{path}[{i}].{k}` is not a field; a change has episode, key and value"
                        ));
                    }
                }
                match t.get("episode") {
                    Some(Value::Integer(e)) if *e >= 0 => {}
                    _ => return err(format!("`{path}[{i}].episode` must be a whole number")),
                }
                match t.get("key").and_then(Value::as_str) {
                    Some(k) if Param::from_name(k).is_some() => {}
                    given => {
                        let names: Vec<&str> = Param::ALL.iter().map(|p| p.name()).collect();
                        let hint = given
                            .and_then(|k| closest(k, &names))
                            .map(|c| format!(" (did you mean \"{c}\"?)"))
                            .unwrap_or_default();
                        return err(format!(
                            "`{path}[{i}].key` must be one of {}{hint}",
                            names.join(", ")
                        ));
                    }
                }
                match t.get_mut("value") {
                    Some(Value::Integer(x)) => {
                        let f = *x as f64;
                        t.insert("value".into(), Value::Float(f));
                    }
                    Some(Value::Float(_)) => {}
                    _ => return err(format!("`{path}[{i}].value` must be a number")),
                }
            }
        }
        Ty::Pace => {
            let text = match v {
                Value::Integer(i) => i.to_string(),
                Value::Float(f) => f.to_string(),
                Value::String(s) => s.clone(),
                other => {
                    return wrong(
                        "\"max\", episodes per second such as 200, or \"8steps\"",
                        other,
                    );
                }
            };
            if let Err(e) = text.parse::<crate::pace::Pace>() {
                return err(format!("`{path}`: {e}"));
            }
            if let Value::Integer(i) = v {
                *v = Value::Float(*i as f64);
            }
        }
        Ty::AnyTable => {
            if !v.is_table() {
                return wrong("a table such as { is_slippery = false }", v);
            }
        }
        Ty::Choice(options) => match v.as_str() {
            Some(s) if options.contains(&s) => {}
            Some(s) => {
                let hint = closest(s, options)
                    .map(|c| format!(" (did you mean `{c}`?)"))
                    .unwrap_or_default();
                return err(format!(
                    "`{path}` cannot be \"{s}\"{hint}; choose one of: {}",
                    options.join(", ")
                ));
            }
            None => return wrong(&format!("one of: {}", options.join(", ")), v),
        },
        Ty::Schedule => match v {
            Value::Integer(i) => *v = Value::Float(*i as f64),
            Value::Float(_) => {}
            Value::Table(t) => check_schedule(path, t)?,
            other => return wrong("a number or a schedule table", other),
        },
    }
    Ok(())
}

fn check_schedule(path: &str, t: &mut toml::Table) -> Result<(), ConfigError> {
    for (key, value) in t.iter_mut() {
        let full = format!("{path}.{key}");
        let ty = leaf_type(&full).ok_or_else(|| unknown_key(&full))?;
        check_leaf(&full, ty, value)?;
    }
    let Some(kind) = t.get("kind").and_then(Value::as_str) else {
        return err(format!(
            "`{path}` needs a `kind`: one of {}",
            SCHEDULE_KINDS.join(", ")
        ));
    };
    let allowed = schedule_fields(kind);
    for key in t.keys().filter(|k| *k != "kind") {
        if !allowed.contains(&key.as_str()) {
            return err(format!(
                "`{path}.{key}` does not belong to a {kind} schedule, which takes: {}",
                allowed.join(", ")
            ));
        }
    }
    for key in allowed {
        let optional = matches!((kind, *key), ("linear", "unit") | ("visits", "min"));
        if !optional && !t.contains_key(*key) {
            return err(format!(
                "`{path}` is a {kind} schedule and needs `{key}` (it takes: {})",
                allowed.join(", ")
            ));
        }
    }
    Ok(())
}

/// Walks a document against the schema, normalising numbers on the way.
fn check_table(prefix: &str, t: &mut toml::Table) -> Result<(), ConfigError> {
    for (key, value) in t.iter_mut() {
        let path = if prefix.is_empty() {
            key.clone()
        } else {
            format!("{prefix}.{key}")
        };
        if let Some(ty) = leaf_type(&path) {
            check_leaf(&path, ty, value)?;
        } else if is_section(&path) {
            match value {
                Value::Table(inner) => check_table(&path, inner)?,
                other => {
                    return err(format!(
                        "`{path}` must be a section ([{path}]), got {}",
                        describe(other)
                    ));
                }
            }
        } else {
            return Err(unknown_key(&path));
        }
    }
    Ok(())
}

// ---------------------------------------------------------------------------------- loading

/// Where a config comes from, for messages.
pub enum Source<'a> {
    Preset(&'a str),
    File(&'a Path),
    /// TOML text already in memory, named `origin` in errors (what the fuzzer feeds).
    Text {
        text: &'a str,
        origin: &'a str,
    },
}

/// Parses TOML text, turning a syntax error into one line with line and column.
pub fn parse_toml(text: &str, origin: &str) -> Result<toml::Table, ConfigError> {
    toml::from_str::<toml::Table>(text).map_err(|e| {
        let (line, col) = e.span().map(|s| line_col(text, s.start)).unwrap_or((1, 1));
        let msg = e.message().lines().next().unwrap_or("invalid TOML").trim();
        ConfigError(format!(
            "{origin}:{line}:{col}: {msg}; fix the TOML syntax there"
        ))
    })
}

fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, col)
}

/// Parses a `--set` value as TOML (`0.2`, `true`, `[20, 20]`, `"x"`), or as a bare string.
fn parse_set_value(raw: &str) -> Value {
    toml::from_str::<toml::Table>(&format!("v = {raw}"))
        .ok()
        .and_then(|mut t| t.remove("v"))
        .unwrap_or_else(|| Value::String(raw.to_string()))
}

/// Applies `key=value` with a dotted key, creating sections as needed.
pub fn apply_set(doc: &mut toml::Table, assignment: &str) -> Result<(), ConfigError> {
    let Some((key, raw)) = assignment.split_once('=') else {
        return err(format!(
            "--set `{assignment}` needs the form key=value, for example --set agent.alpha=0.2"
        ));
    };
    let key = key.trim();
    // One key a --set: what followed a line break was dropped once, silently.
    if assignment.contains(['\n', '\r']) {
        return err(format!(
            "--set `{}` holds a line break; give each key its own --set, for example --set \
             agent.alpha=0.2 --set agent.gamma=0.5",
            assignment.escape_debug()
        ));
    }
    let parts: Vec<&str> = key.split('.').collect();
    if parts.iter().any(|p| p.is_empty()) {
        return err(format!(
            "--set key `{key}` is not a dotted key such as agent.alpha"
        ));
    }
    let under_kwargs = key.starts_with("env.kwargs.");
    if !under_kwargs && leaf_type(key).is_none() {
        return Err(unknown_key(key));
    }
    let mut table = doc;
    for part in &parts[..parts.len() - 1] {
        let entry = table
            .entry(part.to_string())
            .or_insert_with(|| Value::Table(toml::Table::new()));
        // A number where a schedule table is being filled in becomes a table.
        if !entry.is_table() {
            *entry = Value::Table(toml::Table::new());
        }
        table = entry.as_table_mut().expect("just made a table");
    }
    let last = parts[parts.len() - 1].to_string();
    table.insert(last, parse_set_value(raw.trim()));
    Ok(())
}

/// The flags that shape a run, as the command line gives them.
#[derive(Clone, Debug, Default)]
pub struct Overrides {
    pub sets: Vec<String>,
    pub seed: Option<u64>,
    pub episodes: Option<u64>,
    pub out: Option<String>,
}

/// Loads a preset or a file, applies overrides, checks everything, and resolves defaults.
pub fn load(source: Source, overrides: &Overrides) -> Result<RunConfig, ConfigError> {
    let (mut doc, preset) = match source {
        Source::Preset(name) => {
            let text = crate::presets::find(name).ok_or_else(|| {
                if crate::presets::find_sweep(name).is_some() {
                    return ConfigError(format!(
                        "`{name}` is a sweep preset; run it with `rltui sweep --preset {name}`"
                    ));
                }
                let names = crate::presets::names();
                let hint = closest(name, &names)
                    .map(|c| format!(" (did you mean `{c}`?)"))
                    .unwrap_or_default();
                ConfigError(format!(
                    "unknown preset `{name}`{hint}; known presets: {} (list them with `rltui presets`)",
                    names.join(", ")
                ))
            })?;
            (
                parse_toml(text, &format!("preset {name}"))?,
                Some(name.to_string()),
            )
        }
        Source::File(path) => {
            let text = std::fs::read_to_string(path).map_err(|e| {
                ConfigError(format!(
                    "cannot read config file {}: {e}; check the path",
                    path.display()
                ))
            })?;
            (parse_toml(&text, &path.display().to_string())?, None)
        }
        Source::Text { text, origin } => (parse_toml(text, origin)?, None),
    };
    check_table("", &mut doc)?;
    // A budget given on the command line replaces the file's, whichever kind each is: a
    // preset trained on episodes runs on steps with `--set train.steps=N`, and the reverse.
    let given = |key: &str| {
        overrides
            .sets
            .iter()
            .any(|s| s.split_once('=').is_some_and(|(k, _)| k.trim() == key))
    };
    let cli_episodes = overrides.episodes.is_some() || given("train.episodes");
    let cli_steps = given("train.steps");
    if cli_episodes != cli_steps
        && let Some(Value::Table(train)) = doc.get_mut("train")
    {
        train.remove(if cli_episodes { "steps" } else { "episodes" });
    }
    for s in &overrides.sets {
        apply_set(&mut doc, s)?;
    }
    // A config holds whole numbers as TOML's 64-bit signed integers: a flag's value past
    // that is said to be too large, never wrapped into a negative one.
    let whole = |flag: &str, n: u64| -> Result<Value, ConfigError> {
        i64::try_from(n).map(Value::Integer).or_else(|_| {
            err(format!(
                "{flag} {n} is too large; the largest a run takes is {}",
                i64::MAX
            ))
        })
    };
    if let Some(seed) = overrides.seed {
        doc_set(&mut doc, "train", "seed", whole("--seed", seed)?);
    }
    if let Some(episodes) = overrides.episodes {
        doc_set(
            &mut doc,
            "train",
            "episodes",
            whole("--episodes", episodes)?,
        );
    }
    if let Some(out) = &overrides.out {
        doc_set(&mut doc, "output", "dir", Value::String(out.clone()));
    }
    check_table("", &mut doc)?;
    for section in ["env", "agent"] {
        if !doc.contains_key(section) {
            return err(format!("the config has no [{section}] section; add one"));
        }
    }
    if doc.get("env").and_then(|e| e.get("id")).is_none() {
        return err("the config needs `env.id`, for example id = \"MountainCar-v0\"");
    }
    if doc.get("agent").and_then(|e| e.get("kind")).is_none() {
        return err(format!(
            "the config needs `agent.kind`: one of {}",
            AGENT_KINDS.join(", ")
        ));
    }
    let mut config: RunConfig = Value::Table(doc)
        .try_into()
        .map_err(|e: toml::de::Error| ConfigError(e.message().replace('\n', " ")))?;
    if preset.is_some() {
        config.preset = preset;
    }
    config.train.changes.sort_by_key(|c| c.episode);
    config.validate()?;
    // What the settings add up to, before anything is made of them.
    let env = config.make_env()?;
    crate::footprint::check(&config, env.spec())?;
    Ok(config)
}

fn doc_set(doc: &mut toml::Table, section: &str, key: &str, value: Value) {
    let entry = doc
        .entry(section.to_string())
        .or_insert_with(|| Value::Table(toml::Table::new()));
    if let Some(t) = entry.as_table_mut() {
        t.insert(key.to_string(), value);
    }
}

// ---------------------------------------------------------------------------------- checks

pub(crate) fn check_schedule_range(
    key: &str,
    spec: &ScheduleSpec,
    ok: impl Fn(f64) -> bool,
    range: &str,
) -> Result<(), ConfigError> {
    for (field, v) in spec.extremes() {
        if !ok(v) {
            let at = if matches!(spec, ScheduleSpec::Constant { .. }) {
                key.to_string()
            } else {
                format!("{key}.{field}")
            };
            return err(format!(
                "`{at}` is {v}, outside {range}; choose a value in {range}"
            ));
        }
    }
    match spec {
        ScheduleSpec::Exponential { decay, .. } if !(*decay > 0.0 && *decay <= 1.0) => {
            err(format!(
                "`{key}.decay` is {decay}, outside (0, 1]; a decay such as 0.995 shrinks it each episode"
            ))
        }
        ScheduleSpec::Window { from, to, .. } if from >= to => err(format!(
            "`{key}.from` ({from}) must be below `{key}.to` ({to})"
        )),
        ScheduleSpec::Linear { over: 0, .. } => err(format!("`{key}.over` must be at least 1")),
        ScheduleSpec::Visits { n0, .. } if !(*n0 > 0.0 && n0.is_finite()) => {
            err(format!("`{key}.n0` must be a positive number, got {n0}"))
        }
        _ => Ok(()),
    }
}

impl RunConfig {
    /// The environment's constructor arguments, in the environment layer's form.
    pub fn env_kwargs(&self) -> Result<env::Kwargs, ConfigError> {
        let json = serde_json::to_value(&self.env.kwargs)
            .map_err(|e| ConfigError(format!("`env.kwargs`: {e}")))?;
        Ok(json.as_object().cloned().unwrap_or_default())
    }

    /// Makes this run's environment, time limit applied.
    pub fn make_env(&self) -> Result<Box<dyn env::Env>, ConfigError> {
        let mut e = env::make(&self.env.id, &self.env_kwargs()?)
            .map_err(|e| ConfigError(format!("{e}")))?;
        if let Some(limit) = self.env.max_episode_steps {
            e.set_max_episode_steps((limit > 0).then_some(limit));
        }
        Ok(e)
    }

    /// The discretiser for this run's observations, if it has one.
    pub fn discretizer(&self, spec: &EnvSpec) -> Result<Option<Discretizer>, ConfigError> {
        let Some(d) = &self.discretize else {
            return Ok(None);
        };
        let dims = spec.observation_space.dim();
        let (space_low, space_high) = match &spec.observation_space {
            env::Space::Box { low, high } => (low.clone(), high.clone()),
            env::Space::Discrete(_) => unreachable!("checked by validate"),
        };
        let bounds = |given: &Option<Vec<f64>>, space: &[f32], name: &str| {
            let v: Vec<f64> = match given {
                // One value stands for every dimension.
                Some(v) if v.len() == 1 => vec![v[0]; dims],
                Some(v) => v.clone(),
                None => space.iter().map(|x| *x as f64).collect(),
            };
            if v.len() != dims {
                return err(format!(
                    "`discretize.{name}` has {} values but {} observations have {dims} dimensions ({})",
                    v.len(),
                    spec.id,
                    spec.obs_names.join(", ")
                ));
            }
            if let Some(i) = v.iter().position(|x| !x.is_finite()) {
                return err(format!(
                    "`discretize.{name}` for {} ({}) is unbounded; give finite `discretize.low` and `discretize.high`",
                    spec.obs_names[i], spec.id
                ));
            }
            Ok(v)
        };
        let low = bounds(&d.low, &space_low, "low")?;
        let high = bounds(&d.high, &space_high, "high")?;
        let counts = |c: &Option<Counts>, name: &str| -> Result<Vec<usize>, ConfigError> {
            let v: Vec<i64> = match c {
                Some(Counts::All(n)) => vec![*n; dims],
                Some(Counts::Each(v)) => v.clone(),
                None => {
                    return err(format!(
                        "`discretize.{name}` is missing: give a count such as {name} = 20"
                    ));
                }
            };
            if v.len() != dims {
                return err(format!(
                    "`discretize.{name}` has {} values but {} observations have {dims} dimensions",
                    v.len(),
                    spec.id
                ));
            }
            let min = if name == "edges" { 2 } else { 1 };
            if let Some(n) = v.iter().find(|n| **n < min) {
                return err(format!(
                    "`discretize.{name}` must be at least {min}, got {n}"
                ));
            }
            Ok(v.iter().map(|n| *n as usize).collect())
        };
        let (count_v, steps) = match d.mode {
            Mode::Bins => (counts(&d.bins, "bins")?, Vec::new()),
            Mode::Edges => (counts(&d.edges, "edges")?, Vec::new()),
            Mode::Round => {
                let Some(step) = &d.step else {
                    return err(
                        "`discretize.step` is missing for mode \"round\": give one step per dimension, such as step = [0.1, 0.01]",
                    );
                };
                let step = if step.len() == 1 {
                    &vec![step[0]; dims]
                } else {
                    step
                };
                if step.len() != dims {
                    return err(format!(
                        "`discretize.step` has {} values but {} observations have {dims} dimensions",
                        step.len(),
                        spec.id
                    ));
                }
                (Vec::new(), step.clone())
            }
        };
        Discretizer::new(d.mode, &count_v, &low, &high, &steps)
            .map(Some)
            .map_err(|e| match e {
                crate::discretize::DiscretizeError::Dimension { dim, problem } => {
                    ConfigError(format!(
                        "`discretize` for {} ({}): {problem}",
                        spec.obs_names.get(dim).unwrap_or(&"?"),
                        spec.id
                    ))
                }
                other => ConfigError(format!("`discretize`: {other}")),
            })
    }

    /// Makes the environment evaluation episodes run in: this run's, with `eval`'s own time
    /// limit if it has one.
    pub fn make_eval_env(&self) -> Result<Box<dyn env::Env>, ConfigError> {
        let mut e = self.make_env()?;
        if let Some(limit) = self.eval.max_episode_steps {
            e.set_max_episode_steps((limit > 0).then_some(limit));
        }
        Ok(e)
    }

    /// The features of a model agent: the config's, or the defaults.
    pub fn features_or_default(&self) -> FeaturesConfig {
        self.features.clone().unwrap_or_default()
    }

    /// What a model agent needs of the environment and of `[features]`, and what a tabular
    /// agent must not be given.
    fn check_model_agent(&self, spec: &EnvSpec) -> Result<(), ConfigError> {
        let kind = self.agent.kind;
        for (i, c) in self.train.changes.iter().enumerate() {
            let owner = match Param::from_name(&c.key) {
                Some(Param::Batch | Param::TargetEvery) => AgentKind::Dqn,
                Some(Param::BaselineAlpha) => AgentKind::Reinforce,
                _ => continue,
            };
            if kind != owner {
                return err(format!(
                    "`train.changes[{i}].key` \"{}\" is a parameter of the {} agent, not {}: remove that change",
                    c.key,
                    owner.name(),
                    kind.name()
                ));
            }
        }
        if !matches!(kind, AgentKind::RbfQ | AgentKind::Reinforce) && self.features.is_some() {
            return err(format!(
                "`[features]` is for the rbf_q and reinforce agents, not {}: remove the [features] section",
                kind.name()
            ));
        }
        if kind != AgentKind::Reinforce && self.reinforce.is_some() {
            return err(format!(
                "`[reinforce]` is for the reinforce agent, not {}: remove the [reinforce] section",
                kind.name()
            ));
        }
        if let Some(r) = &self.reinforce {
            if !(1..=1000).contains(&r.hold) {
                return err(format!(
                    "`reinforce.hold` is {}; hold each action for 1 to 1000 steps",
                    r.hold
                ));
            }
            if !(r.baseline_alpha > 0.0 && r.baseline_alpha <= 1.0) {
                return err(format!(
                    "`reinforce.baseline_alpha` is {}, outside (0, 1]",
                    r.baseline_alpha
                ));
            }
        }
        if kind != AgentKind::Dqn && self.dqn.is_some() {
            return err(format!(
                "`[dqn]` is for the dqn agent, not {}: remove the [dqn] section",
                kind.name()
            ));
        }
        if !kind.is_model() {
            return Ok(());
        }
        if spec.is_tabular() {
            return err(format!(
                "{} learns from continuous observations, but {} has {} discrete states: use a tabular agent such as q_learning",
                kind.name(),
                spec.id,
                spec.n_states().unwrap_or(0)
            ));
        }
        if self.discretize.is_some() {
            return err(format!(
                "{} reads the observations themselves: remove the [discretize] section (its features are set in [features])",
                kind.name()
            ));
        }
        if kind == AgentKind::Dqn {
            return self.check_dqn();
        }
        let f = self.features_or_default();
        if f.gammas.is_empty() {
            return err(
                "`features.gammas` is empty: give at least one kernel width, such as [5.0, 2.0, 1.0, 0.5]",
            );
        }
        if let Some(g) = f.gammas.iter().find(|g| !(**g > 0.0 && g.is_finite())) {
            return err(format!(
                "`features.gammas` holds {g}; every kernel width must be a positive number"
            ));
        }
        match &f.components {
            Counts::Each(v) if v.len() != f.gammas.len() => {
                return err(format!(
                    "`features.components` has {} counts for {} gammas: give one count, or one per gamma",
                    v.len(),
                    f.gammas.len()
                ));
            }
            Counts::All(n) if *n < 1 || *n > 100_000 => {
                return err(format!(
                    "`features.components` is {n}; give between 1 and 100000 features per gamma"
                ));
            }
            Counts::Each(v) => {
                if let Some(n) = v.iter().find(|n| **n < 1 || **n > 100_000) {
                    return err(format!(
                        "`features.components` holds {n}; give between 1 and 100000 features per gamma"
                    ));
                }
            }
            _ => {}
        }
        if f.samples < 2 || f.samples > 10_000_000 {
            return err(format!(
                "`features.samples` is {}; fit the scaler on between 2 and 10000000 observations",
                f.samples
            ));
        }
        if f.fit == Some(FitFrom::Space)
            && let env::Space::Box { low, high } = &spec.observation_space
            && let Some(i) = (0..low.len()).find(|&i| !space_is_bounded(&low[i..=i], &high[i..=i]))
        {
            return err(format!(
                "`features.fit` is \"space\" but {}'s {} is unbounded: use fit = \"episodes\"",
                spec.id, spec.obs_names[i]
            ));
        }
        Ok(())
    }

    /// The `[dqn]` settings in range.
    fn check_dqn(&self) -> Result<(), ConfigError> {
        let d = self.dqn.clone().unwrap_or_default();
        if d.hidden.is_empty() || d.hidden.len() > 8 {
            return err("`dqn.hidden` needs 1 to 8 hidden layer widths, such as [128, 128]");
        }
        if let Some(w) = d.hidden.iter().find(|w| !(1..=4096).contains(*w)) {
            return err(format!(
                "`dqn.hidden` holds {w}; every layer width must be between 1 and 4096"
            ));
        }
        let range = |key: &str, v: i64, lo: i64, hi: i64| -> Result<(), ConfigError> {
            if (lo..=hi).contains(&v) {
                Ok(())
            } else {
                err(format!(
                    "`dqn.{key}` is {v}; give a value between {lo} and {hi}"
                ))
            }
        };
        range("batch", d.batch, 1, 65_536)?;
        range("replay", d.replay, 1, 10_000_000)?;
        range("warmup", d.warmup, 0, i64::MAX)?;
        range("train_every", d.train_every, 1, 1_000_000)?;
        range("gradient_steps", d.gradient_steps, 1, 10_000)?;
        if let Some(n) = d.max_grad_norm
            && !(n.is_finite() && n > 0.0)
        {
            return err(format!(
                "`dqn.max_grad_norm` is {n}; give a positive number (or leave it out: no clipping)"
            ));
        }
        range("target_every", d.target_every, 1, i64::MAX)?;
        if d.replay < d.batch {
            return err(format!(
                "`dqn.replay` ({}) is smaller than `dqn.batch` ({}): the buffer must hold a batch",
                d.replay, d.batch
            ));
        }
        Ok(())
    }

    /// Range and compatibility checks, each with the key and the fix.
    pub fn validate(&self) -> Result<(), ConfigError> {
        if self.train.stop_eval.is_some() && self.eval.every == 0 {
            return err(
                "`train.stop_eval` stops on a periodic evaluation, but there is none: set `eval.every` too",
            );
        }
        let a = &self.agent;
        check_schedule_range("agent.alpha", &a.alpha, |v| v > 0.0 && v <= 1.0, "(0, 1]")?;
        check_schedule_range(
            "agent.epsilon",
            &a.epsilon,
            |v| (0.0..=1.0).contains(&v),
            "[0, 1]",
        )?;
        if !(0.0..=1.0).contains(&a.gamma) {
            return err(format!(
                "`agent.gamma` is {}, outside [0, 1]; a discount such as 0.99",
                a.gamma
            ));
        }
        if !a.q_init.is_finite() {
            return err("`agent.q_init` must be a finite number");
        }
        if !(a.theta > 0.0 && a.theta.is_finite()) {
            return err(format!(
                "`agent.theta` must be a small positive number, got {}",
                a.theta
            ));
        }
        for (key, v) in [
            ("limits.memory_gib", self.limits.memory_gib),
            ("limits.files_gib", self.limits.files_gib),
        ] {
            if !(v > 0.0 && v.is_finite()) {
                return err(format!(
                    "`{key}` is {v}; give the most the run may take in GiB, such as 8"
                ));
            }
        }
        if !(0.0..=1.0).contains(&self.eval.epsilon) {
            return err(format!(
                "`eval.epsilon` is {}, outside [0, 1]",
                self.eval.epsilon
            ));
        }
        if self.eval.max_steps == 0 {
            return err("`eval.max_steps` must be at least 1");
        }
        if self.eval.periodic_episodes == Some(0) {
            return err("`eval.periodic_episodes` must be at least 1");
        }
        if self.train.stop_window == 0 {
            return err("`train.stop_window` must be at least 1");
        }
        let planning = a.kind.is_planning();
        if !planning {
            match (self.train.episodes, self.train.steps) {
                (None, None) => {
                    return err(
                        "no training budget: set `train.episodes` (or `train.steps`), for example --episodes 1000",
                    );
                }
                (Some(_), Some(_)) => {
                    return err("set `train.episodes` or `train.steps`, not both");
                }
                (Some(0), _) => {
                    return err("`train.episodes` is 0; train for at least one episode");
                }
                (_, Some(0)) => return err("`train.steps` is 0; train for at least one step"),
                _ => {}
            }
        }
        let env = self.make_env()?;
        let spec = env.spec();
        self.check_model_agent(spec)?;
        match (spec.is_tabular(), &self.discretize) {
            (true, Some(_)) => {
                return err(format!(
                    "{} already has discrete states ({} of them); remove the [discretize] section",
                    spec.id,
                    spec.n_states().unwrap_or(0)
                ));
            }
            (false, None) if !planning && !a.kind.is_model() => {
                return err(format!(
                    "{} has continuous observations ({}); add a [discretize] section with bins, low and high for the tabular agent {}",
                    spec.id,
                    spec.obs_names.join(", "),
                    a.kind.name()
                ));
            }
            _ => {}
        }
        if planning && env.model().is_none() {
            return err(format!(
                "{} needs a transition model, which {} has not; use a learning agent such as q_learning",
                a.kind.name(),
                spec.id
            ));
        }
        self.discretizer(spec)?;
        if let ScheduleSpec::Linear {
            unit: Unit::Steps, ..
        } = a.epsilon
            && planning
        {
            return err("planners do not explore: remove `agent.epsilon`");
        }
        Ok(())
    }

    /// The run's name: its preset, or the config file's agent and env.
    pub fn name(&self) -> String {
        self.preset
            .clone()
            .unwrap_or_else(|| format!("{}-{}", self.agent.kind.name(), self.env.id))
    }

    /// The resolved config as TOML, for `config.toml`.
    pub fn to_toml(&self) -> String {
        toml::to_string_pretty(self).unwrap_or_else(|e| format!("# could not write config: {e}\n"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn from_text(text: &str, sets: &[&str]) -> Result<RunConfig, ConfigError> {
        let dir = std::env::temp_dir().join(format!("rltui-config-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join(format!("{}.toml", text.len()));
        std::fs::write(&path, text).unwrap();
        let overrides = Overrides {
            sets: sets.iter().map(|s| s.to_string()).collect(),
            ..Default::default()
        };
        load(Source::File(&path), &overrides)
    }

    const TAXI: &str =
        "[env]\nid = \"Taxi-v3\"\n[agent]\nkind = \"q_learning\"\n[train]\nepisodes = 10\n";

    #[test]
    fn a_minimal_config_resolves_defaults_and_round_trips() {
        let c = from_text(TAXI, &[]).unwrap();
        assert_eq!(c.agent.alpha, ScheduleSpec::constant(0.1));
        assert_eq!(c.eval.episodes, 100);
        let again: RunConfig = toml::from_str(&c.to_toml()).unwrap();
        assert_eq!(again, c);
    }

    #[test]
    fn set_overrides_numbers_schedules_and_kwargs() {
        let c = from_text(
            TAXI,
            &[
                "agent.alpha=0.2",
                "agent.epsilon.kind=\"exponential\"",
                "agent.epsilon.start=1",
                "agent.epsilon.decay=0.99",
                "agent.epsilon.min=0.01",
                "env.max_episode_steps=0",
            ],
        )
        .unwrap();
        assert_eq!(c.agent.alpha, ScheduleSpec::constant(0.2));
        assert_eq!(
            c.agent.epsilon,
            ScheduleSpec::Exponential {
                start: 1.0,
                decay: 0.99,
                min: 0.01
            }
        );
        assert_eq!(c.env.max_episode_steps, Some(0));
        assert!(c.make_env().unwrap().spec().max_episode_steps.is_none());
        // Bare words are strings.
        let c = from_text(TAXI, &["agent.kind=sarsa"]).unwrap();
        assert_eq!(c.agent.kind, AgentKind::Sarsa);
    }

    fn fails(text: &str, sets: &[&str], needle: &str) {
        let e = from_text(text, sets).unwrap_err().0;
        assert!(e.contains(needle), "`{e}` lacks `{needle}`");
        assert!(!e.contains('\n'), "multi-line: {e}");
    }

    #[test]
    fn bad_input_names_the_key_and_the_fix() {
        fails(
            TAXI,
            &["agent.alpah=0.2"],
            "unknown key `agent.alpah` (did you mean `agent.alpha`?)",
        );
        fails(
            TAXI,
            &["agent.alpha=1.5"],
            "`agent.alpha` is 1.5, outside (0, 1]",
        );
        fails(TAXI, &["agent.alpha=0"], "outside (0, 1]");
        fails(
            TAXI,
            &["agent.gamma=1.01"],
            "`agent.gamma` is 1.01, outside [0, 1]",
        );
        fails(
            TAXI,
            &["agent.gamma=\"high\""],
            "`agent.gamma` must be a number, got the string \"high\"",
        );
        fails(TAXI, &["train.episodes=0"], "`train.episodes` is 0");
        fails(
            TAXI,
            &["agent.kind=qlearning"],
            "did you mean `q_learning`?",
        );
        fails(
            TAXI,
            &["agent.kind=value_iteration", "env.id=\"CartPole-v1\""],
            "needs a transition model",
        );
        fails(
            "[env]\nid = \"CartPole-v1\"\n[agent]\nkind = \"q_learning\"\n[train]\nepisodes = 5\n",
            &[],
            "has continuous observations",
        );
        fails(
            &format!("{TAXI}[discretize]\nbins = 3\n"),
            &[],
            "already has discrete states",
        );
        let cp = "[env]\nid = \"CartPole-v1\"\n[agent]\nkind = \"q_learning\"\n[train]\nepisodes = 5\n[discretize]\nbins = 6\nlow = [-2.4, -3, -0.418, -3.5]\nhigh = [2.4, 3, 0.418, 3.5]\n";
        assert!(from_text(cp, &[]).is_ok());
        fails(
            cp,
            &["discretize.bins=0"],
            "`discretize.bins` must be at least 1",
        );
        fails(
            cp,
            &["discretize.low=[2.4, -3, -0.418, -3.5]"],
            "low must be below high",
        );
        fails(
            cp,
            &[
                "agent.epsilon.kind=\"exponential\"",
                "agent.epsilon.start=1",
                "agent.epsilon.min=0",
                "agent.epsilon.decay=1.5",
            ],
            "`agent.epsilon.decay` is 1.5, outside (0, 1]",
        );
        fails(cp, &["agent.epsilon.kind=\"exponential\""], "needs `start`");
        fails("[env]\nid = \"Taxi-v3\"\n[agent\nkind = 1\n", &[], ":3:7:");
        fails(
            TAXI,
            &["env.id=\"Taxi-v9\""],
            "unknown environment id `Taxi-v9`",
        );
        fails(TAXI, &["env.kwargs.is_rainy=true"], "is_rainy");
        fails(TAXI, &["nonsense"], "needs the form key=value");
    }
}
