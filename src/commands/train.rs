//! `rltui` / `rltui train`: a run on the screen or headless, and `--resume`.

use anyhow::Result;

use crate::cli::{RunChoice, TrainArgs};
use crate::stdout_error;
use rltui::config::{self, Overrides, Source};
use rltui::io::RunDir;
use rltui::{headless, train, tui};

pub(crate) fn run_train(args: TrainArgs) -> Result<()> {
    if let Some(dir) = &args.resume {
        return run_resume(&args, dir);
    }
    let overrides = Overrides {
        seed: args.seed,
        episodes: args.episodes,
        out: args.out.clone(),
        ..Default::default()
    };
    let mut run = args.run.clone();
    if args.tensorboard {
        run.sets.push("output.tensorboard=true".into());
    }
    let Some((config, _)) = load_run(&run, overrides)? else {
        anyhow::bail!("say what to train: --preset NAME (see `rltui presets`) or --config FILE")
    };
    if !args.headless {
        tui::terminal::check()?;
    }
    let dir = match &config.output.dir {
        Some(d) => std::path::PathBuf::from(d),
        None => RunDir::default_path(&config.name()),
    };
    let run = RunDir::create(&dir)?;
    let summary = if args.headless {
        headless::follow(armed(train::spawn(config, run)?)?)?
    } else {
        tui::run(config, run, args.pace)?
    };
    ended(&args, &summary)
}

pub(crate) fn run_resume(args: &TrainArgs, dir: &std::path::Path) -> Result<()> {
    if rltui::sweep::is_sweep_dir(dir) {
        anyhow::bail!(
            "{} is a sweep folder; finish it with `rltui sweep --resume {}`",
            dir.display(),
            dir.display()
        );
    }
    use rltui::train::{Budget, checkpoint::Checkpoint};
    // The folder's owner first: a checkpoint read before another resume took it would be
    // out of date by the time this one wrote.
    let lock = rltui::io::FolderLock::existing(dir)?;
    let ckp = Checkpoint::load(dir)?;
    let done = ckp.episodes;
    // A run whose budget is spent but whose summary is missing, damaged or cut short (stopped
    // in its final test) resumes into that test, and trains nothing.
    let finished = std::fs::read_to_string(dir.join("summary.json"))
        .ok()
        .and_then(|t| serde_json::from_str::<rltui::train::Summary>(&t).ok())
        .is_some_and(|s| !s.cut_short());
    let budget = match (args.episodes, ckp.budget) {
        _ if args.steps.is_some() => {
            let n = args.steps.unwrap_or(0);
            if n <= ckp.steps {
                anyhow::bail!(
                    "{} has trained {} steps already; give --steps above that to train on",
                    dir.display(),
                    ckp.steps
                );
            }
            Some(Budget::Steps(n))
        }
        (Some(n), _) if n <= done => anyhow::bail!(
            "{} has trained {done} episodes already; give --episodes above {done} to train on",
            dir.display()
        ),
        (Some(n), _) => Some(Budget::Episodes(n)),
        (None, Budget::Episodes(n)) if done >= n && finished => anyhow::bail!(
            "{} finished its budget of {n} episodes; give --episodes above {done} to train on",
            dir.display()
        ),
        (None, Budget::Steps(n)) if ckp.steps >= n && finished => anyhow::bail!(
            "{} finished its budget of {n} steps; give --steps above {} to train on",
            dir.display(),
            ckp.steps
        ),
        (None, _) => None,
    };
    if !args.headless {
        tui::terminal::check()?;
    }
    let run = RunDir::resume(dir, &ckp.files, lock)?;
    let summary = if args.headless {
        headless::follow(armed(train::spawn_resumed(ckp, run, budget, None)?)?)?
    } else {
        let left = match budget.unwrap_or(ckp.budget) {
            Budget::Episodes(n) => Budget::Episodes(n.saturating_sub(ckp.episodes)),
            Budget::Steps(n) => Budget::Steps(n.saturating_sub(ckp.steps)),
            Budget::None => Budget::None,
        };
        let pace = tui::start_pace(args.pace, &ckp.config, left);
        tui::watch(|| train::spawn_resumed(ckp, run, budget, Some(pace)))?
    };
    ended(args, &summary)
}

/// What every run says at its end: the summary on stderr (and stdout with `--json`), then
/// the exit a signal or non-finite values call for.
fn ended(args: &TrainArgs, summary: &train::Summary) -> Result<()> {
    say!("{}", headless::describe(summary));
    if args.json {
        out!("{}", serde_json::to_string(summary)?)?;
    }
    if let Some(sig) = rltui::signals::received() {
        return Err(rltui::signals::interrupted(sig, &summary.run_dir).into());
    }
    stopped_on_numbers(summary)
}

/// The worker, with SIGTERM, SIGHUP and SIGINT turned into a clean stop of its run.
pub(crate) fn armed(handle: train::Handle) -> Result<train::Handle> {
    rltui::signals::arm(handle.quitter())?;
    Ok(handle)
}

/// A run that stopped because its values stopped being numbers is a failure, whatever its
/// files say: the exit code tells scripts so.
pub(crate) fn stopped_on_numbers(summary: &train::Summary) -> Result<()> {
    match (&summary.fault, summary.stopped) {
        (Some(fault), train::StopReason::NonFinite) => anyhow::bail!("training stopped: {fault}"),
        _ => Ok(()),
    }
}

/// Loads the run a preset or config names (`None` when neither is given), with its label.
pub(crate) fn load_run(
    run: &RunChoice,
    mut overrides: Overrides,
) -> Result<Option<(config::RunConfig, String)>> {
    overrides.sets = run.sets.clone();
    Ok(match (&run.preset, &run.config) {
        (Some(name), None) => Some((
            config::load(Source::Preset(name), &overrides)?,
            format!("preset {name}"),
        )),
        (None, Some(path)) => {
            let mut config = config::load(Source::File(path), &overrides)?;
            // A run folder's own config.toml names that folder: run again from it, the run
            // goes to a new folder (unless --out says where), not over the one it came from.
            if overrides.out.is_none() && names_its_own_folder(&config, path) {
                config.output.dir = None;
            }
            Some((config, format!("config {}", path.display())))
        }
        (None, None) if !run.sets.is_empty() => {
            anyhow::bail!("--set needs a run to change: add --preset NAME or --config FILE")
        }
        _ => None,
    })
}

/// Whether `config`'s `output.dir` is the folder its file `path` sits in: a run folder's saved
/// config.toml.
fn names_its_own_folder(config: &config::RunConfig, path: &std::path::Path) -> bool {
    let Some(dir) = config.output.dir.as_deref() else {
        return false;
    };
    let parent = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(std::path::Path::new("."));
    match (std::fs::canonicalize(dir), std::fs::canonicalize(parent)) {
        (Ok(a), Ok(b)) => a == b,
        _ => false,
    }
}
