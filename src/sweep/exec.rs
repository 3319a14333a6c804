//! Running a sweep's runs in parallel: each a normal run on its own worker, `jobs` at a time.

use std::path::Path;
use std::sync::Mutex;

use anyhow::{Context, Result, anyhow};
use rayon::prelude::*;

use super::spec::{RunSpec, SweepSpec};
use super::table::RunRow;
use crate::io::RunDir;
use crate::train::{self, Event};

/// Trains one run of the grid into its folder under `sweep_dir`; gives its row.
pub fn run_one(spec: &SweepSpec, run: &RunSpec, sweep_dir: &Path) -> Result<RunRow> {
    let config = spec.config_for(run, sweep_dir)?;
    let folder = RunDir::create(&sweep_dir.join(&run.dir))?;
    let handle = train::spawn(config, folder)?;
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
        .map_err(|_| anyhow!("run {} stopped on a panic", run.dir))?;
    joined.with_context(|| format!("run {}", run.dir))?;
    if let Some(msg) = failure {
        return Err(anyhow!("run {}: {msg}", run.dir));
    }
    let s = summary.with_context(|| format!("run {} ended without a summary", run.dir))?;
    Ok(RunRow::new(run, &s))
}

/// Runs `runs` on `jobs` threads; `done` hears of each finished run (with the count so far).
/// Rows come back in grid order whatever order the runs finish in.
pub fn run_all(
    spec: &SweepSpec,
    runs: &[RunSpec],
    sweep_dir: &Path,
    jobs: usize,
    done: &(dyn Fn(&RunRow, usize) + Sync),
) -> Result<Vec<RunRow>> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs.max(1))
        .build()
        .context("cannot start the sweep's threads")?;
    let finished = Mutex::new(0usize);
    let mut rows = pool.install(|| {
        runs.par_iter()
            .map(|run| {
                let row = run_one(spec, run, sweep_dir)?;
                let mut n = finished.lock().unwrap_or_else(|e| e.into_inner());
                *n += 1;
                done(&row, *n);
                Ok(row)
            })
            .collect::<Result<Vec<RunRow>>>()
    })?;
    rows.sort_by_key(|r| r.index);
    Ok(rows)
}
