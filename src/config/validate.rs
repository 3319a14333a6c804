//! Range and compatibility checks, each naming the key and the fix.

use super::*;

pub(crate) fn check_schedule_range(
    key: &str,
    spec: &ScheduleSpec,
    ok: impl Fn(f64) -> bool,
    range: &str,
) -> Result<(), ConfigError> {
    for (field, v) in spec.extremes() {
        // A subnormal value (1e-320) passes `> 0` but is no rate: refused with the range.
        if !ok(v) || (v != 0.0 && v.abs() < f64::MIN_POSITIVE) {
            let at = if matches!(spec, ScheduleSpec::Constant { .. }) {
                key.to_string()
            } else {
                format!("{key}.{field}")
            };
            // Tiny and huge values in exponent form, not three hundred digits.
            let shown = if v != 0.0 && !(1e-4..1e9).contains(&v.abs()) {
                format!("{v:e}")
            } else {
                v.to_string()
            };
            return err(format!(
                "`{at}` is {shown}, outside {range}; choose a value in {range}"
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
    /// What a model agent needs of the environment and of `[features]`, and what a tabular
    /// agent must not be given.
    pub(super) fn check_model_agent(&self, spec: &EnvSpec) -> Result<(), ConfigError> {
        let kind = self.agent.kind;
        let agent = kind.spec();
        for (i, c) in self.train.changes.iter().enumerate() {
            let Some(owner) = Param::from_name(&c.key).and_then(AgentKind::owner_of) else {
                continue;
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
        if !agent.uses_features && self.features.is_some() {
            let users: Vec<&str> = AgentKind::ALL
                .iter()
                .filter(|k| k.spec().uses_features)
                .map(|k| k.name())
                .collect();
            return err(format!(
                "`[features]` is for the {} agents, not {}: remove the [features] section",
                users.join(" and "),
                kind.name()
            ));
        }
        for section in self.sections.present() {
            let owner = AgentKind::owner_of_section(section);
            if owner != Some(kind) {
                let owner = owner.map_or("", AgentKind::name);
                return err(format!(
                    "`[{section}]` is for the {owner} agent, not {}: remove the [{section}] section, \
                     or set agent.kind = \"{owner}\"",
                    kind.name()
                ));
            }
        }
        self.sections.check().map_err(ConfigError::Invalid)?;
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
        if !agent.uses_features {
            return Ok(());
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
        if let Some(problem) = a.q_init.problem() {
            return err(problem);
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
}
