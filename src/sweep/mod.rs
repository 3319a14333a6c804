//! `rltui sweep`: one base run trained over the Cartesian grid of some varied keys times a
//! few seeds, in parallel, each run a normal run folder; the table of results beside them.
//! Shards of a grid run anywhere (a Slurm array, GNU parallel) and merge into one folder.

mod exec;
mod merge;
pub mod report;
pub mod slurm;
pub mod spec;
pub mod table;

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use serde::{Deserialize, Serialize};

pub use exec::{Outcome, SweepStop, run_all, run_one};
pub use merge::merge;
pub use spec::{Axis, Base, RunSpec, Shard, SweepSpec, parse_vary};
pub use table::{PointRow, RunRow};

use crate::io::{FolderLock, write_atomic};

/// `sweep.toml`: the sweep a folder holds (all of it, or one shard).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    pub sweep: SweepSpec,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shard: Option<Shard>,
}

pub const MANIFEST: &str = "sweep.toml";
pub const RUNS_CSV: &str = "sweep.csv";
pub const POINTS_CSV: &str = "sweep_summary.csv";

impl Manifest {
    pub fn read(dir: &Path) -> Result<Manifest> {
        let path = dir.join(MANIFEST);
        let text = std::fs::read_to_string(&path).with_context(|| {
            format!(
                "{} is not a sweep folder (no {MANIFEST}); give the folder `rltui sweep --out` wrote",
                dir.display()
            )
        })?;
        toml::from_str(&text).with_context(|| format!("{} is damaged", path.display()))
    }

    pub fn write(&self, dir: &Path) -> Result<()> {
        let text = toml::to_string(self).context("cannot write the sweep manifest")?;
        write_atomic(&dir.join(MANIFEST), text.as_bytes())
    }

    /// The runs this folder holds (a shard's slice of the grid).
    pub fn runs(&self) -> Vec<RunSpec> {
        let mut runs = self.sweep.runs();
        if let Some(shard) = self.shard {
            runs.retain(|r| shard.takes(r.index));
        }
        runs
    }
}

/// Whether a folder holds a sweep (rather than a single run).
pub fn is_sweep_dir(dir: &Path) -> bool {
    dir.join(MANIFEST).is_file()
}

/// What a finished sweep wrote.
#[derive(Clone, Debug)]
pub struct Finished {
    pub dir: PathBuf,
    pub rows: Vec<RunRow>,
    pub points: Vec<PointRow>,
    pub wall_s: f64,
}

/// What a sweep command's `--out` folder holds of the sweep it asks for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Held {
    /// Not this sweep (nothing yet, or something else: [`prepare`] decides).
    Other,
    /// This very sweep (the same grid, seeds and shard), stopped before its end.
    Unfinished,
    /// This very sweep, finished.
    Finished,
}

/// Whether `dir` holds the sweep of `manifest` already: the same command run again, as a
/// cluster runs a requeued job, finds its own unfinished shard there and goes on with it.
/// The manifests are compared as written, so a value read back compares as it was given.
pub fn held(manifest: &Manifest, dir: &Path) -> Held {
    let Ok(there) = Manifest::read(dir) else {
        return Held::Other;
    };
    let written = |m: &Manifest| toml::to_string(m).ok();
    if written(&there).is_none() || written(&there) != written(manifest) {
        return Held::Other;
    }
    if dir.join(RUNS_CSV).exists() {
        Held::Finished
    } else {
        Held::Unfinished
    }
}

/// Creates the sweep folder (refusing one that already holds anything) and writes the
/// manifest; the lock it gives is held for as long as the sweep writes there.
pub fn prepare(manifest: &Manifest, dir: &Path) -> Result<FolderLock> {
    let lock = FolderLock::take(dir)?;
    let claimed = if dir.join(MANIFEST).exists() || dir.join(RUNS_CSV).exists() {
        Err(anyhow::anyhow!(
            "{} already holds a sweep; choose another --out folder, remove that one, or finish \
             it with `rltui sweep --resume {}`",
            dir.display(),
            dir.display()
        ))
    } else {
        crate::io::claim_empty(dir, "--out")
    };
    if let Err(e) = claimed.and_then(|()| manifest.write(dir)) {
        lock.abandon();
        return Err(e);
    }
    Ok(lock)
}

/// Writes `sweep.csv` and `sweep_summary.csv` for the rows of a finished sweep (or shard).
pub fn write_tables(spec: &SweepSpec, dir: &Path, rows: &[RunRow]) -> Result<Vec<PointRow>> {
    table::write_runs(&dir.join(RUNS_CSV), spec, rows)?;
    let points = table::summarize(spec, rows);
    table::write_points(&dir.join(POINTS_CSV), spec, &points)?;
    Ok(points)
}

/// A sweep a stop ended before every run finished: its folder holds what it did, and
/// `rltui sweep --resume` finishes it.
#[derive(Debug, thiserror::Error)]
#[error(
    "{finished} of {total} runs finished; the sweep is saved in {dir} (finish it with `rltui sweep --resume {dir}`)"
)]
pub struct Stopped {
    pub finished: usize,
    pub total: usize,
    pub dir: String,
}

/// Runs every run of `manifest` into `dir` on `jobs` threads and writes the tables; runs that
/// an interrupted sweep finished already are read back, and one it stopped is resumed. A
/// `stop` before the end gives [`Stopped`].
pub fn run_sweep(
    manifest: &Manifest,
    dir: &Path,
    jobs: usize,
    done: &(dyn Fn(&RunRow, usize) + Sync),
    stop: &SweepStop,
) -> Result<Finished> {
    let started = std::time::Instant::now();
    let runs = manifest.runs();
    let outcomes = run_all(&manifest.sweep, &runs, dir, jobs, done, stop)?;
    let rows: Vec<RunRow> = outcomes
        .into_iter()
        .filter_map(|o| match o {
            Outcome::Done(row) => Some(*row),
            Outcome::Unfinished => None,
        })
        .collect();
    if rows.len() < runs.len() {
        return Err(Stopped {
            finished: rows.len(),
            total: runs.len(),
            dir: dir.display().to_string(),
        }
        .into());
    }
    let points = write_tables(&manifest.sweep, dir, &rows)?;
    Ok(Finished {
        dir: dir.to_path_buf(),
        rows,
        points,
        wall_s: started.elapsed().as_secs_f64(),
    })
}

/// Takes up a sweep folder to finish it: its manifest, and its lock (a second process is
/// refused). A sweep that finished already is refused.
pub fn reopen(dir: &Path) -> Result<(Manifest, FolderLock)> {
    let lock = FolderLock::existing_as(dir, "the sweep folder to finish (it holds sweep.toml)")?;
    let manifest = Manifest::read(dir)?;
    if dir.join(RUNS_CSV).exists() {
        bail!(
            "{} is a finished sweep (it has {RUNS_CSV}); there is nothing to resume",
            dir.display()
        );
    }
    Ok((manifest, lock))
}

/// A sweep preset: `[sweep]` with the base `preset`, `seeds` and the `[sweep.vary]` table.
pub fn from_preset(name: &str) -> Option<Result<SweepSpec>> {
    let text = crate::presets::find_sweep(name)?;
    Some(parse_preset(name, text))
}

fn parse_preset(name: &str, text: &str) -> Result<SweepSpec> {
    #[derive(Deserialize)]
    #[serde(deny_unknown_fields)]
    struct File {
        #[allow(dead_code)]
        description: String,
        sweep: Section,
    }
    #[derive(Deserialize)]
    #[serde(deny_unknown_fields)]
    struct Section {
        preset: String,
        #[serde(default = "three")]
        seeds: u64,
        #[serde(default)]
        set: Vec<String>,
        vary: toml::Table,
    }
    fn three() -> u64 {
        3
    }
    let file: File =
        toml::from_str(text).with_context(|| format!("sweep preset {name} is damaged"))?;
    let axes = file
        .sweep
        .vary
        .into_iter()
        .map(|(key, values)| {
            let values = match values {
                toml::Value::Array(vs) => vs.iter().map(|v| v.to_string()).collect(),
                v => vec![v.to_string()],
            };
            Axis { key, values }
        })
        .collect();
    Ok(SweepSpec {
        name: name.to_string(),
        base: Base::Preset(file.sweep.preset),
        sets: file.sweep.set,
        episodes: None,
        axes,
        seeds: file.sweep.seeds,
        first_seed: 0,
    })
}

#[cfg(test)]
mod tests {
    #[test]
    fn every_sweep_preset_parses_and_checks() {
        for name in crate::presets::sweep_names() {
            let spec = super::from_preset(name).unwrap().unwrap();
            assert!(!spec.axes.is_empty(), "{name}");
            spec.check().unwrap_or_else(|e| panic!("{name}: {e:#}"));
            assert!(!crate::presets::description(name).is_empty(), "{name}");
        }
    }
}
