//! Work on saved Q-tables without training: `rltui export` converts between the three file
//! formats, `rltui eval --load` runs a run's evaluation block on a table from disk (rltui's
//! own, or one a Python script saved with `numpy.save`).

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};

use crate::agent::QTable;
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

/// The table a path names and the run it belongs to, when no `--preset` or `--config` says:
/// a run folder (its `qtable.npy`, or `model.json`, and its `config.toml`), or a table with
/// its run's `config.toml` beside it. `None`: neither (a bare table).
pub fn run_beside(path: &Path) -> Option<(PathBuf, PathBuf)> {
    let (table, dir) = if path.is_dir() {
        let table = ["qtable.npy", crate::train::MODEL_FILE]
            .iter()
            .map(|name| path.join(name))
            .find(|p| p.is_file())?;
        (table, path.to_path_buf())
    } else {
        let dir = path
            .parent()
            .filter(|d| !d.as_os_str().is_empty())
            .unwrap_or(Path::new("."));
        (path.to_path_buf(), dir.to_path_buf())
    };
    let config = dir.join("config.toml");
    config.is_file().then_some((table, config))
}

/// A program's run folder (`rltui run`): its `qtable.npy` and its `program.json`, for a path
/// that is the folder or the table in it, where no `config.toml` is there.
pub fn program_beside(path: &Path) -> Option<(PathBuf, crate::external::ProgramFile)> {
    let dir = if path.is_dir() {
        path.to_path_buf()
    } else {
        path.parent()
            .filter(|d| !d.as_os_str().is_empty())
            .unwrap_or(Path::new("."))
            .to_path_buf()
    };
    let text = std::fs::read_to_string(dir.join(crate::external::PROGRAM_FILE)).ok()?;
    let file = serde_json::from_str(&text).ok()?;
    let table = if path.is_dir() {
        dir.join("qtable.npy")
    } else {
        path.to_path_buf()
    };
    table.is_file().then_some((table, file))
}

/// A run to evaluate a program's table in: its environment with every other setting at its
/// default, where rltui knows the environment and the table is one of its states.
pub fn config_of_program(file: &crate::external::ProgramFile, table: &Path) -> Result<RunConfig> {
    let Some(env) = file.env.as_deref().filter(|_| file.env_known) else {
        bail!(
            "{} is the table of a program whose environment rltui does not know ({}); give              --preset NAME or --config FILE to say which run it fits",
            table.display(),
            file.env.as_deref().unwrap_or("none declared")
        );
    };
    let made = crate::env::make(env, &Default::default())?;
    if made.spec().n_states().is_none() || file.table_shape.len() != 2 {
        bail!(
            "{} has shape {:?}: a program's table is evaluated on its own only for a tabular              environment (a table of discretised {env} needs its bins: give --config FILE with              a [discretize] section)",
            table.display(),
            file.table_shape
        );
    }
    let meta = TableMeta {
        rltui_version: env!("CARGO_PKG_VERSION").to_string(),
        env: env.to_string(),
        kwargs: Default::default(),
        discretize: None,
        action_names: Vec::new(),
        shape: file.table_shape.clone(),
    };
    config_of_meta(&meta, table)
}

/// A run to evaluate a `.json` table in, made from what the table says it is for: its
/// environment, kwargs and bins, with every other setting at its default.
pub fn config_of_meta(meta: &TableMeta, file: &Path) -> Result<RunConfig> {
    use crate::discretize::Mode;
    let mut doc = toml::Table::new();
    let mut env = toml::Table::new();
    env.insert("id".into(), meta.env.clone().into());
    let kwargs: toml::Table = toml::Table::try_from(&meta.kwargs)
        .with_context(|| format!("{}: its kwargs cannot be a config", file.display()))?;
    env.insert("kwargs".into(), kwargs.into());
    doc.insert("env".into(), env.into());
    let mut agent = toml::Table::new();
    agent.insert("kind".into(), "q_learning".into());
    doc.insert("agent".into(), agent.into());
    // A config needs a budget; this one only evaluates.
    let mut train = toml::Table::new();
    train.insert("episodes".into(), 1.into());
    doc.insert("train".into(), train.into());
    if let Some(d) = &meta.discretize {
        let mut t = toml::Table::new();
        let floats = |v: &[f64]| toml::Value::Array(v.iter().map(|x| (*x).into()).collect());
        let counts = toml::Value::Array(d.counts.iter().map(|c| (*c as i64).into()).collect());
        let mode = match d.mode {
            Mode::Bins => "bins",
            Mode::Edges => "edges",
            Mode::Round => "round",
        };
        t.insert("mode".into(), mode.into());
        match d.mode {
            Mode::Bins => drop(t.insert("bins".into(), counts)),
            Mode::Edges => drop(t.insert("edges".into(), counts)),
            Mode::Round => drop(t.insert("step".into(), floats(&d.step))),
        }
        t.insert("low".into(), floats(&d.low));
        t.insert("high".into(), floats(&d.high));
        doc.insert("discretize".into(), t.into());
    }
    let text = toml::to_string(&doc).context("cannot describe the table's run")?;
    let origin = format!("{}'s own metadata", file.display());
    Ok(crate::config::load(
        crate::config::Source::Text {
            text: &text,
            origin: &origin,
        },
        &crate::config::Overrides::default(),
    )?)
}

/// What a `.json` table says of itself, if `file` is one.
pub fn meta_of(file: &Path) -> Option<TableMeta> {
    if Format::of_path(file).ok() != Some(Format::Json) {
        return None;
    }
    table_file::read(file).ok()?.meta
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
        uniform: false,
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
