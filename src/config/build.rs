//! The build stage: what a valid config makes (its environment, discretiser, TOML text).

use super::*;

impl RunConfig {
    /// The value at a dotted key (`dqn.target_unit`) as the config file would read it, if
    /// the config sets it: what the screen shows of a setting it knows only by its key.
    pub fn value_at(&self, key: &str) -> Option<String> {
        let mut v = toml::Value::try_from(self).ok()?;
        for part in key.split('.') {
            v = v.get(part)?.clone();
        }
        Some(match v {
            toml::Value::String(s) => s,
            other => other.to_string(),
        })
    }

    /// The environment's constructor arguments, in the environment layer's form.
    pub fn env_kwargs(&self) -> Result<env::Kwargs, ConfigError> {
        let json = serde_json::to_value(&self.env.kwargs)
            .map_err(|e| ConfigError::Invalid(format!("`env.kwargs`: {e}")))?;
        Ok(json.as_object().cloned().unwrap_or_default())
    }

    /// Makes this run's environment, time limit applied.
    pub fn make_env(&self) -> Result<Box<dyn env::Env>, ConfigError> {
        let mut e = env::make(&self.env.id, &self.env_kwargs()?)
            .map_err(|e| ConfigError::Env(e.to_string()))?;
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
                    ConfigError::Invalid(format!(
                        "`discretize` for {} ({}): {problem}",
                        spec.obs_names.get(dim).unwrap_or(&"?"),
                        spec.id
                    ))
                }
                other => ConfigError::Invalid(format!("`discretize`: {other}")),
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
