//! One run of a log `rltui watch` follows (TensorBoard event files, a monitor file, or an
//! rltui run's `metrics.csv`): its tags, how fresh it is, and what was skipped reading it.

use std::path::PathBuf;
use std::time::{Duration, SystemTime};

use super::discover::Found;
use super::event_log::{Damage, EventFile, Poll};
use super::follow::Follower;
use super::monitor_log::MonitorFile;
use super::series::Tags;

/// Where a run's scalars come from.
#[derive(Debug)]
pub enum Source {
    Events(Vec<EventFile>),
    Monitor(MonitorFile),
    /// An rltui run folder: its rows under the tag names its event file would use.
    Rltui {
        follower: Box<Follower>,
        rows: usize,
        /// When its `metrics.csv` was last written, as of the last poll.
        modified: Option<SystemTime>,
    },
}

impl Source {
    pub fn kind(&self) -> &'static str {
        match self {
            Source::Events(_) => "TensorBoard",
            Source::Monitor(_) => "monitor.csv",
            Source::Rltui { .. } => "rltui",
        }
    }
}

/// Whether a run is being written.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Freshness {
    /// Nothing read yet.
    Waiting,
    /// Written to within the stale time.
    Live,
    /// Not written to for this long.
    Stale(Duration),
    /// An rltui run that finished (its summary is written).
    Done,
}

#[derive(Debug)]
pub struct LogRun {
    pub name: String,
    pub path: PathBuf,
    pub source: Source,
    pub tags: Tags,
    /// Bumped whenever the tags change (the screen redraws curves only then).
    pub version: u64,
}

impl LogRun {
    pub fn new(name: String, found: &Found) -> LogRun {
        let source = match found {
            Found::Events { files, .. } => {
                let mut files: Vec<EventFile> = files.iter().map(|f| EventFile::new(f)).collect();
                files.sort_by(|a, b| a.path.cmp(&b.path));
                Source::Events(files)
            }
            Found::Monitor(p) => Source::Monitor(MonitorFile::new(p)),
            Found::Rltui(dir) => Source::Rltui {
                follower: Box::new(Follower::new(dir)),
                rows: 0,
                modified: None,
            },
        };
        LogRun {
            name,
            path: found.path().to_path_buf(),
            source,
            tags: Tags::new(),
            version: 0,
        }
    }

    /// Takes the files a new walk found in this run's folder (a writer that started another).
    pub fn add_files(&mut self, found: &Found) {
        if let (Source::Events(have), Found::Events { files, .. }) = (&mut self.source, found) {
            // `have` is kept sorted by path: each file found is looked up in log time, so a
            // folder of 20,000 event files costs a walk, not 20,000 squared comparisons.
            let fresh: Vec<EventFile> = files
                .iter()
                .filter(|f| have.binary_search_by(|h| h.path.as_path().cmp(f)).is_err())
                .map(|f| EventFile::new(f))
                .collect();
            if !fresh.is_empty() {
                have.extend(fresh);
                have.sort_by(|a, b| a.path.cmp(&b.path));
            }
        }
    }

    /// Reads what the run's files gained; says whether more is waiting than one poll read.
    pub fn poll(&mut self) -> bool {
        let mut more = false;
        let mut changed = false;
        match &mut self.source {
            Source::Events(files) => {
                let mut rewritten = false;
                for f in files.iter_mut() {
                    match f.poll(&mut self.tags) {
                        Poll::Idle => {}
                        Poll::Read => changed = true,
                        Poll::More => (changed, more) = (true, true),
                        Poll::Rewritten => rewritten = true,
                    }
                }
                if rewritten {
                    // Read every file again from its start.
                    for f in files.iter_mut() {
                        *f = EventFile::new(&f.path);
                    }
                    self.tags.clear();
                    (changed, more) = (true, true);
                }
            }
            Source::Monitor(m) => match m.poll(&mut self.tags) {
                Poll::Idle => {}
                Poll::Read => changed = true,
                Poll::More => (changed, more) = (true, true),
                Poll::Rewritten => {
                    self.tags.clear();
                    (changed, more) = (true, true);
                }
            },
            Source::Rltui {
                follower,
                rows,
                modified,
            } => {
                let _ = follower.poll();
                *modified = std::fs::metadata(follower.dir().join("metrics.csv"))
                    .and_then(|m| m.modified())
                    .ok();
                let all = follower.rows();
                if all.len() < *rows {
                    self.tags.clear();
                    *rows = 0;
                }
                for r in &all[*rows..] {
                    for (tag, v) in crate::io::row_scalars(r) {
                        self.tags
                            .entry(tag.to_string())
                            .or_default()
                            .push(r.steps as f64, v);
                    }
                }
                changed = all.len() != *rows;
                *rows = all.len();
            }
        }
        if changed {
            self.version += 1;
        }
        more
    }

    /// When any of its files was last written, as of the last poll (the screen asks this
    /// for every run each time it draws: no file is looked at here).
    pub fn modified(&self) -> Option<SystemTime> {
        match &self.source {
            Source::Events(files) => files.iter().filter_map(|f| f.modified).max(),
            Source::Monitor(m) => m.modified,
            Source::Rltui { modified, .. } => *modified,
        }
    }

    pub fn freshness(&self, now: SystemTime, stale_after: Duration) -> Freshness {
        if let Source::Rltui { follower, .. } = &self.source
            && follower.status() == super::Status::Done
        {
            return Freshness::Done;
        }
        if self.tags.is_empty() {
            return Freshness::Waiting;
        }
        let Some(m) = self.modified() else {
            return Freshness::Waiting;
        };
        let quiet = now.duration_since(m).unwrap_or_default();
        if quiet > stale_after {
            Freshness::Stale(quiet)
        } else {
            Freshness::Live
        }
    }

    /// The largest step read.
    pub fn step(&self) -> Option<f64> {
        self.tags
            .values()
            .filter_map(|s| s.max_step())
            .reduce(f64::max)
    }

    /// What reading skipped, in words, or `None` where nothing was. A record cut at the end
    /// of a file is being written while the run is live; once it is stale it is said.
    pub fn skipped(&self, stale: bool) -> Option<String> {
        let mut parts = Vec::new();
        match &self.source {
            Source::Events(files) => {
                let mut d = Damage::default();
                let mut torn = 0u64;
                for f in files {
                    d.bad_checksums += f.damage.bad_checksums;
                    d.undecodable += f.damage.undecodable;
                    if let Some(at) = f.damage.unframed_at {
                        let why = f.damage.oversized.map_or(String::new(), |n| {
                            format!(
                                " (a record claims {}, longer than any real one)",
                                crate::fmt::bytes(n)
                            )
                        });
                        parts.push(format!(
                            "{} unreadable from byte {at} on{why}",
                            file_name(&f.path)
                        ));
                    }
                    if stale && f.pending > 0 {
                        torn += f.pending;
                    }
                    if let Some(e) = &f.error {
                        parts.push(e.clone());
                    }
                }
                if d.bad_checksums > 0 {
                    parts.push(plural(
                        d.bad_checksums,
                        "record with a bad checksum",
                        "records with bad checksums",
                    ));
                }
                if d.undecodable > 0 {
                    parts.push(plural(
                        d.undecodable,
                        "record not an event",
                        "records not events",
                    ));
                }
                if torn > 0 {
                    parts.push(format!("{torn} bytes of a cut last record"));
                }
            }
            Source::Monitor(m) => {
                if m.bad_lines > 0 {
                    parts.push(plural(m.bad_lines, "line not a row", "lines not rows"));
                }
                if m.bad_lengths > 0 {
                    parts.push(plural(
                        m.bad_lengths,
                        "row whose length is not a count",
                        "rows whose lengths are not counts",
                    ));
                }
                if m.long_lines > 0 {
                    parts.push(plural(m.long_lines, "line over 4 MiB", "lines over 4 MiB"));
                }
                if let Some(e) = &m.error {
                    parts.push(e.clone());
                }
            }
            Source::Rltui { .. } => {}
        }
        (!parts.is_empty()).then(|| format!("skipped {}", parts.join(", ")))
    }
}

fn file_name(p: &std::path::Path) -> String {
    p.file_name().map_or_else(
        || p.display().to_string(),
        |n| n.to_string_lossy().into_owned(),
    )
}

fn plural(n: u64, one: &str, many: &str) -> String {
    if n == 1 {
        format!("1 {one}")
    } else {
        format!("{n} {many}")
    }
}
