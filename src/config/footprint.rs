//! What a run will take before it starts: memory and the size of the files it saves, from
//! its settings alone, checked against `limits.memory_gib` and `limits.files_gib`.
//!
//! Why estimate instead of catching the failure: each setting is bounded on its own, but
//! their product is not (`bins = 99` on CartPole's four dimensions is 96 million states; a
//! DQN at every maximum is gigabytes), and such a run either takes the machine or dies on an
//! allocation after training, with nothing saved. The figures count what is proportional to
//! the settings (tables, weights, the replay buffer, the windows, and the text of a save);
//! the streamed CSV files grow with the budget chosen, and a full disk ends them cleanly.

use super::{ConfigError, Counts, RunConfig};
use crate::agent::Family;
use crate::agent::model::{JSON_NUMBER, ModelNeeds, mul};
use crate::env::EnvSpec;

/// One part of the estimate, for the message.
#[derive(Clone, Debug, PartialEq)]
pub struct Part {
    pub what: String,
    pub memory: u64,
    pub files: u64,
}

#[derive(Clone, Debug, Default, PartialEq)]
pub struct Footprint {
    pub parts: Vec<Part>,
}

impl Footprint {
    pub fn memory(&self) -> u64 {
        self.parts.iter().fold(0, |t, p| t.saturating_add(p.memory))
    }

    pub fn files(&self) -> u64 {
        self.parts.iter().fold(0, |t, p| t.saturating_add(p.files))
    }

    fn add(&mut self, what: String, memory: u64, files: u64) {
        self.parts.push(Part {
            what,
            memory,
            files,
        });
    }

    /// The largest part by the measure `of`, to name in a refusal.
    fn largest(&self, of: impl Fn(&Part) -> u64) -> Option<&Part> {
        self.parts.iter().max_by_key(|p| of(p))
    }
}

/// The run's footprint from its settings and its environment.
pub fn estimate(config: &RunConfig, spec: &EnvSpec) -> Result<Footprint, ConfigError> {
    let mut f = Footprint::default();
    let actions = spec.n_actions() as u64;
    let kind = config.agent.kind;
    // The window of `train.stop_window` returns fills as episodes come: at most the
    // episodes of the budget.
    let returns = match (config.train.episodes, config.train.steps) {
        (Some(e), _) => e.min(config.train.stop_window),
        (None, Some(s)) => s.min(config.train.stop_window),
        (None, None) => config.train.stop_window,
    };
    let window = returns.saturating_mul(8);
    f.add(
        format!("the stop window ({returns} returns)"),
        window,
        mul(&[returns, JSON_NUMBER]),
    );
    if let Family::Model(model) = kind.spec().family {
        let dims = spec.observation_space.dim() as u64;
        let features = if kind.spec().uses_features {
            rbf(&mut f, config, dims, actions);
            feature_count(config)
        } else {
            0
        };
        let episode_limit = match config.env.max_episode_steps {
            Some(0) => None,
            Some(n) => Some(u64::from(n)),
            None => spec.max_episode_steps.map(u64::from),
        };
        let need = ModelNeeds {
            obs_dims: dims,
            n_actions: actions,
            sections: &config.sections,
            features,
            episode_limit,
        };
        for cost in model.footprint(&need) {
            f.add(cost.what, cost.memory, cost.files);
        }
        return Ok(f);
    }
    let states = match config.discretizer(spec)? {
        Some(d) => d.n_states(),
        None => spec.n_states().unwrap_or(1),
    } as u64;
    let cells = states.saturating_mul(actions);
    let tables = kind.spec().tables;
    // A table, its visit counts, the copy the screen draws and the buffer a save encodes
    // into; on disk `qtable.npy` and the checkpoint's text of every table.
    let bytes = mul(&[cells, 8]);
    let text = mul(&[cells, tables + 1, JSON_NUMBER]);
    f.add(
        format!("the Q-table ({states} states x {actions} actions)"),
        mul(&[bytes, tables + 3]).saturating_add(text),
        bytes.saturating_add(text),
    );
    Ok(f)
}

fn feature_count(config: &RunConfig) -> u64 {
    let features = config.features.clone().unwrap_or_default();
    match &features.components {
        Counts::All(n) => mul(&[(*n).max(0) as u64, features.gammas.len() as u64]),
        Counts::Each(v) => v.iter().map(|n| (*n).max(0) as u64).sum(),
    }
}

/// RBF features (each a row of `dims` weights and an offset) and a weight per feature and
/// action; REINFORCE adds its baseline's weights.
fn rbf(f: &mut Footprint, config: &RunConfig, dims: u64, actions: u64) {
    let features = feature_count(config);
    let sampler = mul(&[features, dims + 1]);
    let weights = mul(&[features.saturating_add(1), actions + 1]);
    let numbers = sampler.saturating_add(weights);
    // In memory, and once more as the text of a save; on disk in model.json and the
    // checkpoint.
    f.add(
        format!("the features ({features} RBF features x {actions} actions)"),
        mul(&[numbers, 8]).saturating_add(mul(&[numbers, JSON_NUMBER])),
        mul(&[numbers, 2, JSON_NUMBER]),
    );
}

/// Bytes in GiB or MiB, as the message gives them.
pub fn size(bytes: u64) -> String {
    let gib = bytes as f64 / (1u64 << 30) as f64;
    if gib >= 1.0 {
        format!("{gib:.1} GiB")
    } else {
        format!("{:.0} MiB", (bytes as f64 / (1u64 << 20) as f64).max(1.0))
    }
}

/// Refuses a run whose estimate passes either limit, naming the estimate, its largest part
/// and the key that raises the limit.
pub fn check(config: &RunConfig, spec: &EnvSpec) -> Result<Footprint, ConfigError> {
    let f = estimate(config, spec)?;
    let limits = &config.limits;
    for (name, total, limit, key, of) in [
        (
            "of memory",
            f.memory(),
            limits.memory_gib,
            "limits.memory_gib",
            (|p: &Part| p.memory) as fn(&Part) -> u64,
        ),
        (
            "in saved files",
            f.files(),
            limits.files_gib,
            "limits.files_gib",
            |p: &Part| p.files,
        ),
    ] {
        let allowed = limit * (1u64 << 30) as f64;
        if total as f64 > allowed {
            let part = f.largest(of).map(|p| p.what.clone()).unwrap_or_default();
            let need = (total as f64 / (1u64 << 30) as f64).ceil().max(1.0);
            return Err(ConfigError::TooLarge(format!(
                "this run would take up to about {} {name}, mostly {part}, beyond `{key}` = {limit}; \
                 make it smaller, or raise the limit with --set {key}={need}",
                size(total)
            )));
        }
    }
    Ok(f)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::{Overrides, Source, load};

    /// The preset's footprint; loading it checks the limits already.
    fn footprint(preset: &str, sets: &[&str]) -> Result<Footprint, ConfigError> {
        let overrides = Overrides {
            sets: sets.iter().map(|s| s.to_string()).collect(),
            ..Default::default()
        };
        let config = load(Source::Preset(preset), &overrides)?;
        let env = config.make_env()?;
        estimate(&config, env.spec())
    }

    #[test]
    fn every_preset_fits_the_default_limits() {
        for name in crate::presets::names() {
            let f = footprint(name, &[]).unwrap_or_else(|e| panic!("{name}: {e}"));
            assert!(f.memory() < 1 << 30, "{name}: {}", size(f.memory()));
        }
    }

    #[test]
    fn a_table_of_ninety_six_million_states_is_refused_with_its_size() {
        let e = footprint("cartpole_q", &["discretize.bins=99"]).unwrap_err();
        assert!(matches!(e, ConfigError::TooLarge(_)), "{e:?}");
        let e = e.to_string();
        assert!(e.contains("96059601 states x 2 actions"), "{e}");
        assert!(e.contains("limits.memory_gib"), "{e}");
        let raised = footprint(
            "cartpole_q",
            &[
                "discretize.bins=99",
                "limits.memory_gib=64",
                "limits.files_gib=64",
            ],
        );
        assert!(raised.is_ok());
    }
}
