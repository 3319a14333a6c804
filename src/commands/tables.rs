//! `rltui export` and `rltui eval --load`: saved tables, and the run they belong to.

use anyhow::Result;

use super::train::load_run;
use crate::cli::{EvalArgs, ExportArgs, RunChoice};
use crate::stdout_error;
use rltui::config::{self, Overrides, Source};
use rltui::saved;

pub(crate) fn run_export(args: ExportArgs) -> Result<()> {
    let to = rltui::io::table_file::Format::parse(&args.to)?;
    let (file, run) = table_and_run(&args.file, &args.run, Overrides::default())?;
    let out = saved::export(
        &file,
        to,
        args.out.as_deref(),
        run.as_ref().map(|(c, l)| (c, l.as_str())),
    )?;
    say!("rltui: wrote {}", out.display());
    Ok(())
}

/// The table `path` names and the run it is for: the one `--preset`/`--config` gives, else
/// the run folder it is (or sits in), else none (a `.json` table says itself).
pub(crate) fn table_and_run(
    path: &std::path::Path,
    run: &RunChoice,
    overrides: Overrides,
) -> Result<(std::path::PathBuf, Option<(config::RunConfig, String)>)> {
    if !path.exists() {
        anyhow::bail!(
            "{} does not exist; give a run folder (runs/NAME) or a saved table (.npy, .csv, .json)",
            path.display()
        );
    }
    let beside = saved::run_beside(path);
    if beside.is_none()
        && let Some((table, program)) = saved::program_beside(path)
    {
        // A program's run (`rltui run`): its environment, from what the program declared.
        if let Some(given) = load_run(run, overrides.clone())? {
            return Ok((table, Some(given)));
        }
        let mut config = saved::config_of_program(&program, &table)?;
        config.train.seed = overrides.seed.unwrap_or(config.train.seed);
        let label = format!(
            "{} (as the program {} declared)",
            config.env.id, program.name
        );
        return Ok((table, Some((config, label))));
    }
    let file = match (&beside, path.is_dir()) {
        (Some((table, _)), _) => table.clone(),
        (None, true) => anyhow::bail!(
            "{} holds no qtable.npy or model.json with its config.toml; give a run folder or a \
             table file",
            path.display()
        ),
        (None, false) => path.to_path_buf(),
    };
    if let Some(given) = load_run(run, overrides.clone())? {
        return Ok((file, Some(given)));
    }
    let Some((_, config_file)) = beside else {
        return Ok((file, None));
    };
    let config = config::load(Source::File(&config_file), &overrides)?;
    Ok((
        file,
        Some((config, format!("the run in {}", config_file.display()))),
    ))
}

pub(crate) fn run_eval(args: EvalArgs) -> Result<()> {
    let overrides = Overrides {
        seed: args.seed,
        ..Default::default()
    };
    let (file, run) = table_and_run(&args.load, &args.run, overrides)?;
    let (config, label) = match (run, saved::meta_of(&file)) {
        (Some(run), _) => run,
        (None, Some(meta)) => {
            let mut config = saved::config_of_meta(&meta, &file)?;
            config.train.seed = args.seed.unwrap_or(config.train.seed);
            (config, format!("{} (as {} says)", meta.env, file.display()))
        }
        (None, None) => anyhow::bail!(
            "{} does not say which run it is for (no config.toml beside it); add --preset NAME \
             (see `rltui presets`) or --config FILE",
            file.display()
        ),
    };
    let result = saved::eval(&config, &label, &file, args.episodes)?;
    let line = format!(
        "eval of {} on {}: {} episodes, mean return {:.3} ± {:.3}, mean length {:.1}, success {:.3}{}",
        args.load.display(),
        label,
        result.episodes,
        result.mean_return,
        result.std_return,
        result.mean_length,
        result.success_rate,
        result
            .penalties_per_episode
            .map(|p| format!(", penalties/episode {p:.2}"))
            .unwrap_or_default()
    );
    // The result is what eval is for: on stdout (`eval --load X > f`), unless --json puts
    // the JSON there, when the line goes to stderr.
    if args.json {
        say!("{line}");
        out!("{}", serde_json::to_string(&result)?)?;
    } else {
        out!("{line}")?;
    }
    Ok(())
}
