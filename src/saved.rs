//! Work on saved Q-tables without training: `rltui export` converts between the three file
//! formats, `rltui eval --load` runs a run's evaluation block on a table from disk (rltui's
//! own, or one a Python script saved with `numpy.save`).

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};

use crate::agent::{AgentKind, QTable};
use crate::config::RunConfig;
use crate::env::Env;
use crate::io::table_file::{self, Format, LoadedTable, TableContext, TableMeta};
use crate::train::{EvalResult, Policy, StateMap, evaluate};

/// A run's environment and table mapping, and what its tables must fit.
fn context_of_run(
    config: &RunConfig,
    label: &str,
) -> Result<(TableContext, Box<dyn Env>, StateMap)> {
    let env = config.make_env()?;
    let map = StateMap::for_run(config, env.spec())?;
    Ok((map.table_context(env.spec(), label), env, map))
}

/// What a `.json` table says it belongs to.
fn context_of_meta(meta: &TableMeta, file: &Path) -> Result<TableContext> {
    let env = crate::env::make(&meta.env, &meta.kwargs)
        .with_context(|| format!("{} names an environment rltui cannot make", file.display()))?;
    let map = match &meta.discretize {
        Some(d) => StateMap::Bins(d.build().map_err(|e| {
            anyhow::anyhow!("{}: its discretisation is invalid: {e}", file.display())
        })?),
        None => StateMap::Identity {
            n_states: env.spec().n_states().unwrap_or(1),
        },
    };
    Ok(map.table_context(env.spec(), &format!("{}'s own metadata", file.display())))
}

/// Reads `file` and checks it against `ctx`.
fn load_for(file: &Path, ctx: &TableContext) -> Result<QTable> {
    let loaded = table_file::read(file)?;
    table_file::fit(&loaded, ctx).with_context(|| format!("{}", file.display()))
}

/// Converts `input` to `to`, written to `out` (default: the input's name with the new
/// extension). The run the table belongs to comes from `run` (a preset or config) or, for a
/// `.json` table, from the file itself. Returns the path written.
pub fn export(
    input: &Path,
    to: Format,
    out: Option<&Path>,
    run: Option<(&RunConfig, &str)>,
) -> Result<PathBuf> {
    let loaded: LoadedTable = table_file::read(input)?;
    let ctx = match (run, &loaded.meta) {
        (Some((config, label)), _) => context_of_run(config, label)?.0,
        (None, Some(meta)) => context_of_meta(meta, input)?,
        (None, None) => bail!(
            "{} is a .{} table, which does not say which environment and bins it is for; \
             add --preset NAME or --config FILE",
            input.display(),
            loaded.format.extension()
        ),
    };
    let q = table_file::fit(&loaded, &ctx).with_context(|| format!("{}", input.display()))?;
    let out = match out {
        Some(p) => p.to_path_buf(),
        None => input.with_extension(to.extension()),
    };
    if Format::of_path(&out).ok() != Some(to) {
        bail!(
            "{} does not end in .{}; name the output after its format",
            out.display(),
            to.extension()
        );
    }
    let same = |a: &Path, b: &Path| match (a.canonicalize(), b.canonicalize()) {
        (Ok(a), Ok(b)) => a == b,
        _ => false,
    };
    if same(input, &out) {
        bail!(
            "{} would overwrite its own input; give another name with -o",
            out.display()
        );
    }
    table_file::write(&out, &q, to, &ctx)?;
    Ok(out)
}

/// Runs the evaluation block of `config` (its episodes unless `episodes` is given) with the
/// greedy policy of the table in `file`.
pub fn eval(
    config: &RunConfig,
    label: &str,
    file: &Path,
    episodes: Option<u64>,
) -> Result<EvalResult> {
    let episodes_n = episodes.unwrap_or(config.eval.episodes);
    if config.agent.kind.is_model() {
        return eval_model(config, label, file, episodes_n);
    }
    let (ctx, _, map) = context_of_run(config, label)?;
    let mut env = config.make_eval_env()?;
    let q = load_for(file, &ctx)?;
    let policy = Policy {
        kind: AgentKind::QLearning,
        q: &q,
        epsilon: config.eval.epsilon,
    };
    let episodes = episodes_n;
    if episodes == 0 {
        bail!("nothing to evaluate: give --episodes 1 or more (or set eval.episodes)");
    }
    Ok(evaluate(
        env.as_mut(),
        &map,
        &policy,
        episodes,
        config.eval.max_steps,
        config.eval.seed_for(config.train.seed),
        // No run to close: the default signal dispositions end the process.
        &crate::train::StopFlag::never(),
    ))
}

/// [`eval`] of a model agent's saved parameters (`model.json`).
fn eval_model(config: &RunConfig, label: &str, file: &Path, episodes: u64) -> Result<EvalResult> {
    use crate::agent::model::ModelAgent;
    if episodes == 0 {
        bail!("nothing to evaluate: give --episodes 1 or more (or set eval.episodes)");
    }
    let mut env = config.make_eval_env()?;
    let text =
        std::fs::read_to_string(file).with_context(|| format!("cannot read {}", file.display()))?;
    let mut model: ModelAgent = serde_json::from_str(&text).map_err(|e| {
        anyhow::anyhow!(
            "{} is not a saved rltui model ({e}); runs of {} save theirs as model.json",
            file.display(),
            config.agent.kind.name()
        )
    })?;
    let spec = env.spec().clone();
    if !model.is_consistent() {
        bail!(
            "{} is damaged: its parameters do not fit each other",
            file.display()
        );
    }
    if model.n_actions() != spec.n_actions() || model.obs_dims() != spec.observation_space.dim() {
        bail!(
            "{} is a model for {} actions and {}-dimensional observations, but {label} runs {} ({} actions, {} dimensions)",
            file.display(),
            model.n_actions(),
            model.obs_dims(),
            spec.id,
            spec.n_actions(),
            spec.observation_space.dim()
        );
    }
    Ok(crate::train::model_run::evaluate_model(
        env.as_mut(),
        &mut model,
        episodes,
        config.eval.max_steps,
        config.eval.seed_for(config.train.seed),
        config.eval.epsilon,
        &crate::train::StopFlag::never(),
    ))
}
