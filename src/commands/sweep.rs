//! `rltui sweep`: a grid of runs (on the screen or headless), `--resume`, and `sweep merge`.

use std::io::IsTerminal;

use anyhow::Result;

use crate::cli::{MergeArgs, SweepArgs, SweepCommand};
use crate::stdout_error;
use rltui::config::{self, Overrides, Source};
use rltui::io::RunDir;
use rltui::presets;
use rltui::sweep::{self, Base, Manifest, Shard, SweepSpec};

pub(crate) fn run_sweep(args: SweepArgs) -> Result<()> {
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
                SweepSpec::of_base(name, Base::Preset(name.clone()))
            }
        },
        (None, Some(path)) => SweepSpec::of_base(
            &path
                .file_stem()
                .map_or("config".into(), |s| s.to_string_lossy()),
            Base::Config(path.clone()),
        ),
        _ => anyhow::bail!(
            "say what to sweep: --preset NAME (a sweep preset such as cartpole_epsilon, or a run preset with --vary KEY=V1,V2) or --config FILE with --vary"
        ),
    };
    spec.sets.extend(args.run.sets.iter().cloned());
    if args.tensorboard {
        spec.sets.push("output.tensorboard=true".into());
    }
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
    if let Some(shards) = args.slurm {
        return print_study(&args, &spec, shards);
    }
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
    // The same command again (a requeued cluster job): its folder holds this sweep.
    match sweep::held(&manifest, &dir) {
        sweep::Held::Unfinished => {
            // The lock first: a second process on the folder is refused in its one line.
            let (manifest, lock) = sweep::reopen(&dir)?;
            say!(
                "rltui: {} holds this sweep, unfinished; going on with it",
                dir.display()
            );
            return sweep_in(&args, &manifest, &dir, lock);
        }
        sweep::Held::Finished => {
            say!(
                "rltui: {} holds this sweep, finished already; nothing to do",
                dir.display()
            );
            return Ok(());
        }
        sweep::Held::Other => {}
    }
    let lock = sweep::prepare(&manifest, &dir)?;
    sweep_in(&args, &manifest, &dir, lock)
}

/// `rltui sweep ... --slurm N`: the sweep as a Slurm study script on stdout.
fn print_study(args: &SweepArgs, spec: &SweepSpec, shards: u64) -> Result<()> {
    let runs = spec.run_count();
    if shards as usize > runs {
        anyhow::bail!(
            "--slurm {shards} asks for more shards than the sweep has runs ({runs}); use --slurm {runs} or fewer"
        );
    }
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| RunDir::default_path(&spec.name));
    let workdir = std::env::current_dir()
        .map_err(|e| anyhow::anyhow!("the current folder cannot be read ({e}); cd into one"))?;
    let rltui = std::env::current_exe().map_err(|e| {
        anyhow::anyhow!("rltui cannot find its own binary ({e}); run it by its full path")
    })?;
    let sweep_args = study_args(args);
    let text = sweep::slurm::script(&sweep::slurm::Study {
        name: &spec.name,
        runs,
        shards,
        cpus: args.jobs.unwrap_or(1),
        rltui: &rltui,
        workdir: &workdir,
        out: &out,
        sweep_args: &sweep_args,
    })?;
    out!("{}", text.trim_end())?;
    if std::io::stdout().is_terminal() {
        say!("rltui: save this with `> study.sh` and submit it with `bash study.sh`");
    }
    Ok(())
}

/// The arguments that give every shard the sweep this command describes (each task adds
/// `--jobs`, `--shard` and `--out`).
fn study_args(args: &SweepArgs) -> Vec<String> {
    let mut v = Vec::new();
    let mut pair = |flag: &str, value: String| {
        v.push(flag.to_string());
        v.push(value);
    };
    if let Some(p) = &args.run.preset {
        pair("--preset", p.clone());
    }
    if let Some(c) = &args.run.config {
        // Absolute, so a job started in another folder still finds it.
        let c = std::path::absolute(c).unwrap_or_else(|_| c.clone());
        pair("--config", c.to_string_lossy().into_owned());
    }
    for s in &args.run.sets {
        pair("--set", s.clone());
    }
    for x in &args.vary {
        pair("--vary", x.clone());
    }
    if let Some(n) = args.seeds {
        pair("--seeds", n.to_string());
    }
    if let Some(s) = args.seed {
        pair("--seed", s.to_string());
    }
    if let Some(e) = args.episodes {
        pair("--episodes", e.to_string());
    }
    if args.tensorboard {
        v.push("--tensorboard".into());
    }
    v
}

/// `rltui sweep --resume DIR`: the sweep DIR holds, finished.
pub(crate) fn resume_sweep(args: &SweepArgs, dir: &std::path::Path) -> Result<()> {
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
pub(crate) fn sweep_in(
    args: &SweepArgs,
    manifest: &Manifest,
    dir: &std::path::Path,
    _lock: rltui::io::FolderLock,
) -> Result<()> {
    let spec = &manifest.sweep;
    let jobs = super::jobs_or_cores(args.jobs);
    let total = manifest.runs().len();
    let stop = sweep::SweepStop::default();
    let on_signal = stop.clone();
    rltui::signals::arm_with(move || on_signal.stop())?;
    say!(
        "rltui: sweep {} · {total} run{} on {jobs} thread{} → {}",
        spec.name,
        if total == 1 { "" } else { "s" },
        if jobs == 1 { "" } else { "s" },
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

/// Runs the sweep on its own threads while the screen follows its folder; leaving the screen
/// early lets the sweep finish with progress lines on stderr.
pub(crate) fn sweep_on_screen(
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

pub(crate) fn run_merge(args: MergeArgs) -> Result<()> {
    let dirs: Vec<&std::path::Path> = args.dirs.iter().map(|d| d.as_path()).collect();
    let finished = sweep::merge(&dirs, &args.out)?;
    let spec = Manifest::read(&args.out)?.sweep;
    say!("{}", sweep::report::describe(&finished));
    if args.json {
        out!("{}", sweep::report::json(&finished, &spec))?;
    }
    Ok(())
}
