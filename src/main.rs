//! rltui's entry point: parse, dispatch, and turn every error into one line and exit code 2.

mod cli;

use std::io::IsTerminal;
use std::process::ExitCode;

use anyhow::Result;
use clap::{CommandFactory, Parser};

use cli::{
    BenchArgs, Cli, Command, EvalArgs, ExportArgs, MergeArgs, PlotArgs, RunChoice, SweepArgs,
    SweepCommand, TrainArgs, WatchArgs,
};
use rltui::bench::{self, BenchOptions};
use rltui::config::{self, Overrides, Source};
use rltui::io::RunDir;
use rltui::sweep::{self, Base, Manifest, Shard, SweepSpec};
use rltui::{env, headless, presets, saved, train, tui};

/// `eprintln!` that never panics: after a hang-up stderr is a dead terminal, and a panic here
/// would end the process before the run has closed.
macro_rules! say {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stderr(), $($t)*);
    }};
}

/// `println!` that returns its failure instead of panicking: a closed pipe (`| head`) as
/// [`ClosedStdout`], which ends the program quietly, anything else (a full disk) as a
/// one-line error.
macro_rules! out {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        let mut o = std::io::stdout().lock();
        writeln!(o, $($t)*).and_then(|_| o.flush()).map_err(stdout_error)
    }};
}

/// [`out!`] without the newline.
macro_rules! out_raw {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        let mut o = std::io::stdout().lock();
        write!(o, $($t)*).and_then(|_| o.flush()).map_err(stdout_error)
    }};
}

/// Whoever read stdout has gone (`rltui presets | head -1`): nothing is wrong, nothing is said.
#[derive(Debug, thiserror::Error)]
#[error("stdout was closed")]
struct ClosedStdout;

fn stdout_error(e: std::io::Error) -> anyhow::Error {
    if e.kind() == std::io::ErrorKind::BrokenPipe {
        ClosedStdout.into()
    } else {
        anyhow::anyhow!("cannot write to stdout: {e}")
    }
}

fn main() -> ExitCode {
    rltui::train::panics::install();
    rltui::signals::survive_file_size_limit();
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => return command_line_error(e),
    };
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) if e.downcast_ref::<ClosedStdout>().is_some() => ExitCode::SUCCESS,
        Err(e) => {
            say!("rltui: {e:#}");
            match e.downcast_ref::<rltui::signals::Interrupted>() {
                Some(i) => ExitCode::from(i.code),
                None => ExitCode::from(2),
            }
        }
    }
}

/// Help and the version as clap prints them; a wrong command line as one line, exit 2.
fn command_line_error(e: clap::Error) -> ExitCode {
    use clap::error::ErrorKind;
    if matches!(
        e.kind(),
        ErrorKind::DisplayHelp
            | ErrorKind::DisplayVersion
            | ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand
    ) {
        let _ = e.print();
        return ExitCode::SUCCESS;
    }
    let text = e.render().to_string();
    let first = text.lines().next().unwrap_or_default();
    let first = first.strip_prefix("error: ").unwrap_or(first);
    // clap's suggestion ("a similar argument exists: '--preset'") is kept on the line.
    let tip = text
        .lines()
        .find_map(|l| l.trim().strip_prefix("tip: "))
        .map(|t| format!(" ({t})"))
        .unwrap_or_default();
    say!("rltui: {first}{tip}; see `rltui --help`");
    ExitCode::from(2)
}

fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Some(Command::Bench(args)) => run_bench(args),
        Some(Command::Train(args)) => run_train(args),
        Some(Command::Presets) => {
            // Wrapped to a terminal's width; one line each for a pipe (grep, cut).
            let width = std::io::stdout()
                .is_terminal()
                .then(|| ratatui::crossterm::terminal::size().ok())
                .flatten()
                .map(|(w, _)| w as usize);
            for name in presets::names().into_iter().chain(presets::sweep_names()) {
                out_raw!("{}", presets::listing(name, width))?;
            }
            Ok(())
        }
        Some(Command::Sweep(args)) => run_sweep(args),
        Some(Command::Plot(args)) => run_plot(args),
        Some(Command::Watch(args)) => run_watch(args),
        Some(Command::Export(args)) => run_export(args),
        Some(Command::Eval(args)) => run_eval(args),
        Some(Command::Envs) => {
            for id in env::known_ids() {
                out!("{id}")?;
            }
            Ok(())
        }
        // `rltui` alone shows the help; any flag without a run (`rltui --headless`) is an
        // error naming what is missing.
        None if std::env::args_os().len() <= 1 => {
            Cli::command().print_help()?;
            Ok(())
        }
        None => run_train(cli.train),
    }
}

fn run_tui_bench(args: BenchArgs) -> Result<()> {
    let presets: Vec<String> = if args.presets.is_empty() {
        ["mountaincar_q", "cartpole_q", "taxi_q"]
            .iter()
            .map(|s| s.to_string())
            .collect()
    } else {
        args.presets
    };
    let repeats = (args.repeats as usize).min(5);
    let mut results = Vec::new();
    for p in &presets {
        results.push(bench::bench_tui(p, args.episodes, repeats)?);
    }
    if args.json {
        out!("{}", serde_json::to_string(&results)?)?;
    } else {
        out!(
            "{:<16} {:>10} {:>12} {:>12} {:>7} {:>14}",
            "preset",
            "episodes",
            "headless/s",
            "screen/s",
            "ratio",
            "frame 200x60"
        )?;
        for r in &results {
            out!(
                "{:<16} {:>10} {:>12} {:>12} {:>7.2} {:>11.2} ms",
                r.preset,
                r.episodes,
                rltui::fmt::human(r.headless_steps_per_s),
                rltui::fmt::human(r.tui_steps_per_s),
                r.ratio,
                r.frame_ms_200x60
            )?;
        }
    }
    Ok(())
}

fn run_train_bench(args: BenchArgs) -> Result<()> {
    let presets: Vec<String> = if args.presets.is_empty() {
        bench::DEFAULT_TRAIN_PRESETS
            .iter()
            .map(|s| s.to_string())
            .collect()
    } else {
        args.presets
    };
    for p in &presets {
        config::load(Source::Preset(p), &Overrides::default())?;
    }
    let mut results = Vec::new();
    for p in &presets {
        if !args.json {
            eprint!("training {p}...\r");
        }
        results.push(bench::bench_training(p, args.repeats as usize)?);
    }
    if args.json {
        out!("{}", serde_json::to_string(&results)?)?;
    } else {
        eprint!("{:40}\r", "");
        out_raw!("{}", bench::format_train_table(&results))?;
    }
    Ok(())
}

fn run_resume(args: &TrainArgs, dir: &std::path::Path) -> Result<()> {
    use rltui::train::{Budget, checkpoint::Checkpoint};
    // The folder's owner first: a checkpoint read before another resume took it would be
    // out of date by the time this one wrote.
    let lock = rltui::io::FolderLock::existing(dir)?;
    let ckp = Checkpoint::load(dir)?;
    let done = ckp.episodes;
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
        (None, Budget::Episodes(n)) if done >= n => anyhow::bail!(
            "{} finished its budget of {n} episodes; give --episodes above {done} to train on",
            dir.display()
        ),
        (None, Budget::Steps(n)) if ckp.steps >= n => anyhow::bail!(
            "{} finished its budget of {n} steps; give --episodes above {done} to train on",
            dir.display()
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
    say!("{}", headless::describe(&summary));
    if args.json {
        out!("{}", serde_json::to_string(&summary)?)?;
    }
    if let Some(sig) = rltui::signals::received() {
        return Err(rltui::signals::interrupted(sig, &summary.run_dir).into());
    }
    stopped_on_numbers(&summary)
}

/// The worker, with SIGTERM, SIGHUP and SIGINT turned into a clean stop of its run.
fn armed(handle: train::Handle) -> Result<train::Handle> {
    rltui::signals::arm(handle.quitter())?;
    Ok(handle)
}

/// A run that stopped because its values stopped being numbers is a failure, whatever its
/// files say: the exit code tells scripts so.
fn stopped_on_numbers(summary: &train::Summary) -> Result<()> {
    match (&summary.fault, summary.stopped.as_str()) {
        (Some(fault), "non_finite") => anyhow::bail!("training stopped: {fault}"),
        _ => Ok(()),
    }
}

fn run_train(args: TrainArgs) -> Result<()> {
    if let Some(dir) = &args.resume {
        return run_resume(&args, dir);
    }
    let overrides = Overrides {
        seed: args.seed,
        episodes: args.episodes,
        out: args.out.clone(),
        ..Default::default()
    };
    let Some((config, _)) = load_run(&args.run, overrides)? else {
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
    say!("{}", headless::describe(&summary));
    if args.json {
        out!("{}", serde_json::to_string(&summary)?)?;
    }
    if let Some(sig) = rltui::signals::received() {
        return Err(rltui::signals::interrupted(sig, &summary.run_dir).into());
    }
    stopped_on_numbers(&summary)
}

/// Loads the run a preset or config names (`None` when neither is given), with its label.
fn load_run(
    run: &RunChoice,
    mut overrides: Overrides,
) -> Result<Option<(config::RunConfig, String)>> {
    overrides.sets = run.sets.clone();
    Ok(match (&run.preset, &run.config) {
        (Some(name), None) => Some((
            config::load(Source::Preset(name), &overrides)?,
            format!("preset {name}"),
        )),
        (None, Some(path)) => Some((
            config::load(Source::File(path), &overrides)?,
            format!("config {}", path.display()),
        )),
        (None, None) if !run.sets.is_empty() => {
            anyhow::bail!("--set needs a run to change: add --preset NAME or --config FILE")
        }
        _ => None,
    })
}

fn run_sweep(args: SweepArgs) -> Result<()> {
    if let Some(SweepCommand::Merge(m)) = args.command {
        return run_merge(m);
    }
    if let Some(dir) = &args.resume {
        return resume_sweep(&args, dir);
    }
    let mut spec = match (&args.run.preset, &args.run.config) {
        (Some(name), None) => match sweep::from_preset(name) {
            Some(spec) => spec?,
            None => {
                if presets::find(name).is_none() {
                    // Let the config loader name the closest preset.
                    config::load(Source::Preset(name), &Overrides::default())?;
                }
                SweepSpec {
                    name: format!("{name}-sweep"),
                    base: Base::Preset(name.clone()),
                    sets: vec![],
                    episodes: None,
                    axes: vec![],
                    seeds: 1,
                    first_seed: 0,
                }
            }
        },
        (None, Some(path)) => SweepSpec {
            name: format!(
                "{}-sweep",
                path.file_stem()
                    .map_or("config".into(), |s| s.to_string_lossy())
            ),
            base: Base::Config(path.clone()),
            sets: vec![],
            episodes: None,
            axes: vec![],
            seeds: 1,
            first_seed: 0,
        },
        _ => anyhow::bail!(
            "say what to sweep: --preset NAME (a sweep preset such as cartpole_epsilon, or a run preset with --vary KEY=V1,V2) or --config FILE with --vary"
        ),
    };
    spec.sets.extend(args.run.sets.iter().cloned());
    for text in &args.vary {
        let axis = sweep::parse_vary(text)?;
        match spec.axes.iter_mut().find(|a| a.key == axis.key) {
            Some(a) => *a = axis,
            None => spec.axes.push(axis),
        }
    }
    if let Some(n) = args.seeds {
        spec.seeds = n;
    }
    if let Some(s) = args.seed {
        spec.first_seed = s;
    }
    spec.episodes = args.episodes;
    let shard = args.shard.as_deref().map(Shard::parse).transpose()?;
    spec.check()?;
    let dir = match &args.out {
        Some(d) => d.clone(),
        None => {
            let name = match shard {
                Some(s) => format!("{}-shard{}of{}", spec.name, s.k, s.n),
                None => spec.name.clone(),
            };
            RunDir::default_path(&name)
        }
    };
    let manifest = Manifest {
        sweep: spec.clone(),
        shard,
    };
    if manifest.runs().is_empty() {
        anyhow::bail!(
            "shard {} has no runs: the grid has only {} (use fewer shards)",
            args.shard.as_deref().unwrap_or_default(),
            spec.run_count()
        );
    }
    let lock = sweep::prepare(&manifest, &dir)?;
    sweep_in(&args, &manifest, &dir, lock)
}

/// `rltui sweep --resume DIR`: the sweep DIR holds, finished.
fn resume_sweep(args: &SweepArgs, dir: &std::path::Path) -> Result<()> {
    let given = args.run.preset.is_some()
        || args.run.config.is_some()
        || !args.run.sets.is_empty()
        || !args.vary.is_empty()
        || args.seeds.is_some()
        || args.seed.is_some()
        || args.episodes.is_some()
        || args.shard.is_some()
        || args.out.is_some();
    if given {
        anyhow::bail!(
            "--resume takes the sweep as its folder holds it; give only --resume DIR (with \
             --jobs, --json or --headless)"
        );
    }
    let (manifest, lock) = sweep::reopen(dir)?;
    sweep_in(args, &manifest, dir, lock)
}

/// Runs (or finishes) the sweep of `manifest` in `dir`, which `_lock` holds; a signal closes
/// every run in progress and leaves the sweep to be finished.
fn sweep_in(
    args: &SweepArgs,
    manifest: &Manifest,
    dir: &std::path::Path,
    _lock: rltui::io::FolderLock,
) -> Result<()> {
    let spec = &manifest.sweep;
    let jobs = args.jobs.map_or_else(
        || std::thread::available_parallelism().map_or(1, |n| n.get()),
        |j| j as usize,
    );
    let total = manifest.runs().len();
    let stop = sweep::SweepStop::default();
    let on_signal = stop.clone();
    rltui::signals::arm_with(move || on_signal.stop())?;
    say!(
        "rltui: sweep {} · {total} runs on {jobs} threads → {}",
        spec.name,
        dir.display()
    );
    let finished = if args.headless || !std::io::stdout().is_terminal() {
        let progress = sweep::report::Progress::new(spec, total);
        sweep::run_sweep(manifest, dir, jobs, &|row, n| progress.done(row, n), &stop)
    } else {
        sweep_on_screen(manifest, dir, jobs, &stop)
    };
    let finished = match (finished, rltui::signals::received()) {
        (Err(e), Some(sig)) if e.downcast_ref::<sweep::Stopped>().is_some() => {
            return Err(rltui::signals::Interrupted {
                code: (128 + sig).clamp(0, 255) as u8,
                message: format!("stopped by {}; {e}", rltui::signals::name(sig)),
            }
            .into());
        }
        (result, _) => result?,
    };
    say!("{}", sweep::report::describe(&finished));
    if args.json {
        out!("{}", sweep::report::json(&finished, spec))?;
    }
    Ok(())
}

fn run_watch(args: WatchArgs) -> Result<()> {
    rltui::watch::run(rltui::watch::screen_for(&args.dirs)?, None)
}

fn run_plot(args: PlotArgs) -> Result<()> {
    let dirs: Vec<&std::path::Path> = args.dirs.iter().map(|d| d.as_path()).collect();
    rltui::plot::plot(&dirs, &args.out)?;
    say!("plot: {}", args.out.display());
    Ok(())
}

/// Runs the sweep on its own threads while the screen follows its folder; leaving the screen
/// early lets the sweep finish with progress lines on stderr.
fn sweep_on_screen(
    manifest: &Manifest,
    dir: &std::path::Path,
    jobs: usize,
    stop: &sweep::SweepStop,
) -> Result<sweep::Finished> {
    let (tx, rx) = crossbeam_channel::unbounded();
    let (m, d) = (manifest.clone(), dir.to_path_buf());
    let total = manifest.runs().len();
    let left = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    let left_in_thread = left.clone();
    let stop = stop.clone();
    let sweeper = std::thread::spawn(move || {
        let progress = sweep::report::Progress::new(&m.sweep, total);
        let result = sweep::run_sweep(
            &m,
            &d,
            jobs,
            &|row, n| {
                if left_in_thread.load(std::sync::atomic::Ordering::Relaxed) {
                    progress.done(row, n);
                }
            },
            &stop,
        );
        let _ = tx.send(match &result {
            Ok(f) => format!(
                "finished: {} runs in {:.1} s · q leaves",
                f.rows.len(),
                f.wall_s
            ),
            Err(e) => format!("failed: {e:#}"),
        });
        result
    });
    let shown = rltui::watch::run(Box::new(rltui::watch::SweepWatch::of_sweep(dir)?), Some(rx));
    left.store(true, std::sync::atomic::Ordering::Relaxed);
    if !sweeper.is_finished() {
        say!("rltui: the sweep goes on without the screen (ctrl-c stops it)");
    }
    let finished = sweeper
        .join()
        .map_err(|_| anyhow::anyhow!("the sweep stopped on a panic"))??;
    shown?;
    Ok(finished)
}

fn run_merge(args: MergeArgs) -> Result<()> {
    let dirs: Vec<&std::path::Path> = args.dirs.iter().map(|d| d.as_path()).collect();
    let finished = sweep::merge(&dirs, &args.out)?;
    let spec = Manifest::read(&args.out)?.sweep;
    say!("{}", sweep::report::describe(&finished));
    if args.json {
        out!("{}", sweep::report::json(&finished, &spec))?;
    }
    Ok(())
}

fn run_export(args: ExportArgs) -> Result<()> {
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
fn table_and_run(
    path: &std::path::Path,
    run: &RunChoice,
    overrides: Overrides,
) -> Result<(std::path::PathBuf, Option<(config::RunConfig, String)>)> {
    let beside = saved::run_beside(path);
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

fn run_eval(args: EvalArgs) -> Result<()> {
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
    say!(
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
    if args.json {
        out!("{}", serde_json::to_string(&result)?)?;
    }
    Ok(())
}

fn run_bench(args: BenchArgs) -> Result<()> {
    if let Some(name) = &args.sweep {
        let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
        let r = bench::bench_sweep(name, cores.max(2), (args.repeats as usize).clamp(1, 5))?;
        if args.json {
            out!("{}", serde_json::to_string(&r)?)?;
        } else {
            out!(
                "sweep {}: {} runs · 1 job {:.2} s · {} jobs {:.2} s · speed-up {:.2}x (medians of {})",
                r.sweep,
                r.runs,
                r.one_job_s,
                r.jobs,
                r.many_jobs_s,
                r.speedup,
                r.repeats
            )?;
        }
        return Ok(());
    }
    if args.train {
        return run_train_bench(args);
    }
    if args.tui {
        return run_tui_bench(args);
    }
    let ids: Vec<String> = if args.envs.is_empty() {
        bench::DEFAULT_ENVS.iter().map(|s| s.to_string()).collect()
    } else {
        args.envs
    };
    // Check every id before measuring anything.
    for id in &ids {
        env::EnvId::parse(id)?;
    }
    let opts = BenchOptions {
        seconds: args.seconds,
        repeats: args.repeats as usize,
        seed: 0,
    };
    let mut results = Vec::new();
    for id in &ids {
        if !args.json {
            eprint!("measuring {id}...\r");
        }
        results.push(bench::bench_env(id, &opts)?);
    }
    if args.json {
        let map: serde_json::Map<String, serde_json::Value> = results
            .iter()
            .map(|r| (r.env.clone(), serde_json::json!(r.steps_per_s_median)))
            .collect();
        out!("{}", serde_json::Value::Object(map))?;
    } else {
        eprint!("{:40}\r", "");
        out_raw!("{}", bench::format_table(&results))?;
    }
    Ok(())
}
