//! Running a sweep's runs in parallel: each a normal run on its own worker, `jobs` at a time.
//! A stop (a signal) closes every run in progress as a quit closes one, with its checkpoint,
//! and starts no more; the same code then finishes the sweep from its folder: a run whose
//! summary says it ended is read back, a run with a checkpoint is resumed, the rest start.

use std::collections::HashMap;
use std::path::Path;
use std::sync::{Arc, Mutex};

use anyhow::{Context, Result, anyhow};
use rayon::prelude::*;

use super::spec::{RunSpec, SweepSpec};
use super::table::RunRow;
use crate::io::{FolderLock, RunDir};
use crate::train::checkpoint::Checkpoint;
use crate::train::{self, Event, Quitter, StopFlag, Summary};

/// Stops a sweep from another thread: every run in progress is quit, and no new run starts.
#[derive(Clone, Debug, Default)]
pub struct SweepStop {
    flag: StopFlag,
    running: Arc<Mutex<HashMap<usize, Quitter>>>,
}

impl SweepStop {
    pub fn stop(&self) {
        self.flag.raise();
        for q in self.running().values() {
            q.quit();
        }
    }

    pub fn stopped(&self) -> bool {
        self.flag.raised()
    }

    fn running(&self) -> std::sync::MutexGuard<'_, HashMap<usize, Quitter>> {
        self.running.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// Follows run `index`; a stop that came just before is passed on at once.
    fn enter(&self, index: usize, quitter: Quitter) {
        self.running().insert(index, quitter.clone());
        if self.stopped() {
            quitter.quit();
        }
    }

    fn leave(&self, index: usize) {
        self.running().remove(&index);
    }
}

/// How one run of the grid ended.
#[derive(Clone, Debug)]
pub enum Outcome {
    Done(Box<RunRow>),
    /// Stopped before its end (or never started): a resume of the sweep finishes it.
    Unfinished,
}

/// How a run's folder is taken up.
enum Start {
    /// It ended already (a sweep being finished): its summary is its row.
    Ended(Box<Summary>),
    Fresh(RunDir),
    Resume(Box<Checkpoint>, RunDir),
}

/// Files a run writes: what a run killed before its first checkpoint left, cleared before it
/// starts again. Anything else in its folder is refused, not removed.
const RUN_FILES: [&str; 8] = [
    "config.toml",
    "metrics.csv",
    "events.csv",
    "eval.csv",
    "summary.json",
    "qtable.npy",
    "model.json",
    "checkpoint.json",
];

fn take_up(dir: &Path) -> Result<Start> {
    let lock = FolderLock::take(dir)?;
    let summary = std::fs::read(dir.join("summary.json"))
        .ok()
        .and_then(|b| serde_json::from_slice::<Summary>(&b).ok());
    if let Some(s) = summary
        && !s.cut_short()
    {
        return Ok(Start::Ended(Box::new(s)));
    }
    if dir.join("checkpoint.json").exists() {
        let ckp = Checkpoint::load(dir)?;
        let run = RunDir::resume(dir, &ckp.files, lock)?;
        return Ok(Start::Resume(Box::new(ckp), run));
    }
    // Killed before its first checkpoint: nothing to take up, so it starts again.
    if let Ok(entries) = std::fs::read_dir(dir) {
        for e in entries.flatten() {
            let name = e.file_name().to_string_lossy().to_string();
            let ours = RUN_FILES.contains(&name.as_str()) || crate::io::is_unfinished_write(&name);
            if ours && e.file_type().is_ok_and(|t| t.is_file()) {
                let _ = std::fs::remove_file(e.path());
            }
        }
    }
    drop(lock);
    Ok(Start::Fresh(RunDir::create(dir)?))
}

/// Trains one run of the grid into its folder under `sweep_dir` (or takes up what an
/// interrupted sweep left there); gives its row, or says it did not finish.
pub fn run_one(
    spec: &SweepSpec,
    run: &RunSpec,
    sweep_dir: &Path,
    stop: &SweepStop,
) -> Result<Outcome> {
    if stop.stopped() {
        return Ok(Outcome::Unfinished);
    }
    let handle =
        match take_up(&sweep_dir.join(&run.dir)).with_context(|| format!("run {}", run.dir))? {
            Start::Ended(s) => return Ok(Outcome::Done(Box::new(RunRow::new(run, &s)))),
            Start::Fresh(folder) => train::spawn(spec.config_for(run, sweep_dir)?, folder)?,
            Start::Resume(ckp, folder) => train::spawn_resumed(*ckp, folder, None, None)?,
        };
    stop.enter(run.index, handle.quitter());
    let mut summary = None;
    let mut failure = None;
    for event in train::polled(&handle.events) {
        match event {
            Event::Finished(s) => summary = Some(*s),
            Event::Failed(msg) => failure = Some(msg),
            _ => {}
        }
    }
    let joined = handle
        .thread
        .join()
        .map_err(|_| anyhow!("run {} stopped on a panic", run.dir));
    stop.leave(run.index);
    joined?.with_context(|| format!("run {}", run.dir))?;
    if let Some(msg) = failure {
        return Err(anyhow!("run {}: {msg}", run.dir));
    }
    let s = summary.with_context(|| format!("run {} ended without a summary", run.dir))?;
    if s.cut_short() {
        return Ok(Outcome::Unfinished);
    }
    Ok(Outcome::Done(Box::new(RunRow::new(run, &s))))
}

/// Runs `runs` on `jobs` threads; `done` hears of each finished run (with the count so far).
/// Outcomes come back in grid order whatever order the runs finish in.
pub fn run_all(
    spec: &SweepSpec,
    runs: &[RunSpec],
    sweep_dir: &Path,
    jobs: usize,
    done: &(dyn Fn(&RunRow, usize) + Sync),
    stop: &SweepStop,
) -> Result<Vec<Outcome>> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs.max(1))
        .build()
        .context("cannot start the sweep's threads")?;
    let finished = Mutex::new(0usize);
    pool.install(|| {
        runs.par_iter()
            .map(|run| {
                let outcome = run_one(spec, run, sweep_dir, stop)?;
                if let Outcome::Done(row) = &outcome {
                    let mut n = finished.lock().unwrap_or_else(|e| e.into_inner());
                    *n += 1;
                    done(row, *n);
                }
                Ok(outcome)
            })
            .collect::<Result<Vec<Outcome>>>()
    })
}
