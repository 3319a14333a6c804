//! Checkpoints: the whole training state in one file, `checkpoint.json` in the run folder,
//! so `rltui train --resume RUN_DIR` goes on as if the run had never stopped.
//!
//! Why everything: a resumed run must give the uninterrupted run's `qtable.npy` byte for byte
//! and its `metrics.csv` but for wall-clock time. That takes the tables, the schedules'
//! positions, every counter, both random generators (the agent's and the environment's), the
//! episode in progress if there is one, the partly filled metrics row, and how long each
//! streamed file was when the checkpoint was taken (a resume cuts them back to that, dropping
//! rows written after it by a run that was then killed). The file is written atomically, so a
//! kill during a save leaves the previous checkpoint.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use serde::{Deserialize, Serialize};

use super::Learner;
use super::protocol::Budget;
use super::stats::{Chunk, EvalFigures, LossSum, Rolling};
use crate::config::RunConfig;
use crate::env::{EnvState, Rng};
use crate::io::FileLengths;
use crate::schedule::Schedule;

pub const FILE: &str = "checkpoint.json";
const FORMAT: u32 = 1;

/// An episode caught in the middle.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EpisodeState {
    pub s: usize,
    pub a: usize,
    pub ret: f64,
    pub len: u64,
    pub env_state: EnvState,
    /// The time limit's counter.
    pub elapsed: u64,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Checkpoint {
    pub format: u32,
    pub rltui_version: String,
    /// The run's configuration as it stands (with any change made from the screen).
    pub config: RunConfig,
    pub episodes: u64,
    pub steps: u64,
    pub budget: Budget,
    pub agent: Learner,
    pub alpha: Schedule,
    pub epsilon: Schedule,
    pub rng: Rng,
    pub env_rng: Rng,
    pub episode: Option<EpisodeState>,
    pub last100: Rolling,
    pub stop_window: Rolling,
    pub row_chunk: Chunk,
    /// A model agent's loss sum and count in the metrics row being filled.
    #[serde(default)]
    pub loss: LossSum,
    pub pending_eval: Option<EvalFigures>,
    pub next_eval: u64,
    pub next_change: usize,
    /// The changes made from the screen so far (`config.toml` lists them under
    /// `train.changes`): a resumed run keeps listing them. Left out where there are none, so
    /// a run nobody steered writes the checkpoint it always wrote.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub key_changes: Vec<crate::config::ScheduledChange>,
    pub last_success: bool,
    /// Training seconds so far, and the wall-clock seconds since the run began.
    pub train_s: f64,
    pub wall_s: f64,
    /// How long `metrics.csv`, `events.csv` and `eval.csv` were.
    pub files: FileLengths,
}

/// A run's configuration as steered: its own changes, then those made by key (each at the
/// episode it took effect at; at one episode the config's own first, as the run applied
/// them), and the budget as it stands. What the run's `config.toml` says, so that it replays
/// the run.
pub fn as_steered(
    config: &RunConfig,
    key_changes: &[crate::config::ScheduledChange],
    budget: Budget,
) -> RunConfig {
    let mut config = config.clone();
    config.train.changes.extend(key_changes.iter().cloned());
    config.train.changes.sort_by_key(|c| c.episode);
    match budget {
        Budget::Episodes(e) => config.train.episodes = Some(e),
        Budget::Steps(s) => config.train.steps = Some(s),
        Budget::None => {}
    }
    config
}

impl Checkpoint {
    pub fn new_format() -> (u32, String) {
        (FORMAT, env!("CARGO_PKG_VERSION").to_string())
    }

    /// Writes the checkpoint into `dir` atomically. A table holding NaN or infinity is not
    /// written: the previous checkpoint, the last good one, stays.
    pub fn save(&self, dir: &Path) -> Result<PathBuf> {
        if !self.agent.all_finite() {
            bail!("the agent's values hold NaN or infinities; the last good checkpoint is kept");
        }
        let path = dir.join(FILE);
        let mut text = serde_json::to_string(self).context("cannot encode the checkpoint")?;
        text.push('\n');
        crate::io::write_atomic(&path, text.as_bytes())?;
        Ok(path)
    }

    /// Reads `dir/checkpoint.json`, refusing files that are not a checkpoint of this format.
    pub fn load(dir: &Path) -> Result<Checkpoint> {
        let path = dir.join(FILE);
        if !dir.is_dir() {
            bail!("{} is not a run folder", dir.display());
        }
        let bytes = std::fs::read(&path).map_err(|e| {
            anyhow::anyhow!(
                "{} has no checkpoint to resume from ({e}); runs save one every \
                 train.checkpoint_every episodes, on `s` and on quit",
                dir.display()
            )
        })?;
        let ckp = Checkpoint::decode(&bytes, &path)?;
        ckp.fits_its_files(dir)
            .map_err(|e| anyhow::anyhow!("{} is not a valid checkpoint: {e}", path.display()))?;
        ckp.config_unedited(dir)?;
        Ok(ckp)
    }

    /// A resume goes on with the checkpoint's settings and writes them back to
    /// `config.toml`; an edit made to that file since would be undone without a word, so it
    /// is refused, naming the keys that differ.
    fn config_unedited(&self, dir: &Path) -> Result<()> {
        let file = dir.join("config.toml");
        let Ok(text) = std::fs::read_to_string(&file) else {
            return Ok(());
        };
        let on_disk: toml::Table = toml::from_str(&text).map_err(|e| {
            anyhow::anyhow!(
                "{} is damaged ({}); put back the file the run wrote to resume it",
                file.display(),
                e.message()
            )
        })?;
        let steered = as_steered(&self.config, &self.key_changes, self.budget);
        let ours: toml::Table =
            toml::from_str(&steered.to_toml()).context("cannot read the checkpoint's config")?;
        // The run's own writes after the checkpoint (a change made by key, a budget raised,
        // then a kill) are no edit: the resume goes back to the checkpoint, before them.
        let on_disk = without_later_steering(on_disk, &ours);
        let mut keys = Vec::new();
        differing(&on_disk, &ours, "", &mut keys);
        if keys.is_empty() {
            return Ok(());
        }
        let shown = keys.iter().take(3).cloned().collect::<Vec<_>>().join(", ");
        let more = if keys.len() > 3 { ", ..." } else { "" };
        bail!(
            "{} was edited after the checkpoint ({shown}{more}); a resume goes on with the \
             run's own settings and would undo that: put the file back, or start a new run \
             with --config {}",
            file.display(),
            file.display()
        )
    }

    /// The last row of `metrics.csv` the checkpoint kept must be where its counters say
    /// training was: a checkpoint edited by hand (or taken from another run) is refused, not
    /// continued from the wrong place.
    fn fits_its_files(&self, dir: &Path) -> Result<()> {
        use std::io::{Read, Seek, SeekFrom};
        let Ok(mut file) = std::fs::File::open(dir.join("metrics.csv")) else {
            // A missing file: the resume names it.
            return Ok(());
        };
        let end = self.files.metrics;
        if file.metadata()?.len() < end || end == 0 {
            return Ok(());
        }
        let start = end.saturating_sub(64 * 1024);
        let mut tail = vec![0u8; (end - start) as usize];
        file.seek(SeekFrom::Start(start))?;
        file.read_exact(&mut tail)?;
        let tail = String::from_utf8_lossy(&tail);
        if !tail.ends_with('\n') {
            bail!("metrics.csv does not end a row at the {end} bytes it records");
        }
        let last = tail
            .trim_end_matches('\n')
            .rsplit('\n')
            .next()
            .unwrap_or_default();
        let rowed = self.episodes - self.row_chunk.episodes;
        match crate::io::parse_metrics_line(last) {
            Some(row) if row.episode != rowed || row.steps > self.steps => bail!(
                "metrics.csv's last row is episode {} after {} steps, but the checkpoint is at \
                 episode {rowed} (and {} steps)",
                row.episode,
                row.steps,
                self.steps
            ),
            None if rowed > 0 => bail!(
                "metrics.csv holds no row where the checkpoint says episode {rowed} was written"
            ),
            _ => Ok(()),
        }
    }

    /// A checkpoint from the bytes of `path`, refused unless every part fits the others and
    /// the run it says it is (nothing a resume does with it can then fail halfway).
    pub fn decode(bytes: &[u8], path: &Path) -> Result<Checkpoint> {
        let value: serde_json::Value = serde_json::from_slice(bytes).map_err(|e| {
            anyhow::anyhow!(
                "{} is damaged or cut short ({e}); it cannot be resumed",
                path.display()
            )
        })?;
        // Whole JSON (just read): only a key written twice can fail here.
        crate::io::check_no_duplicate_keys(bytes)
            .map_err(|e| anyhow::anyhow!("{} is not a valid checkpoint: {e}", path.display()))?;
        match value.get("format").and_then(|f| f.as_u64()) {
            Some(f) if f == FORMAT as u64 => {}
            Some(f) => bail!(
                "{} is checkpoint format {f}; this rltui reads format {FORMAT}",
                path.display()
            ),
            None => bail!("{} is not an rltui checkpoint", path.display()),
        }
        let ckp: Checkpoint = serde_json::from_value(value)
            .map_err(|e| anyhow::anyhow!("{} is not a valid checkpoint: {e}", path.display()))?;
        ckp.config
            .validate()
            .map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
        if !ckp.agent.is_consistent() {
            bail!(
                "{} is not a valid checkpoint: {}",
                path.display(),
                match ckp.agent {
                    Learner::Table(_) => "its tables do not fill their shapes",
                    Learner::Model(_) => "its model's parts do not fit each other",
                }
            );
        }
        ckp.fits_its_run()
            .map_err(|e| anyhow::anyhow!("{} is not a valid checkpoint: {e}", path.display()))?;
        Ok(ckp)
    }

    /// Counters that must agree: every episode takes at least one step, and the windows and
    /// the row being filled hold no more episodes than were trained.
    fn counters_fit(&self) -> Result<()> {
        // No run reaches a count past i64::MAX (what --episodes and --steps are held to): one
        // there is an edit, and would wrap a few steps later.
        let most = i64::MAX as u64;
        for (name, n) in [("steps", self.steps), ("episodes", self.episodes)] {
            if n > most {
                bail!("its `{name}` is {n}, more than a run can reach (at most {most})");
            }
        }
        let in_progress = self.episode.as_ref().map_or(0, |e| e.len);
        if self.steps < self.episodes || self.steps < in_progress {
            bail!(
                "its `steps` ({}) is fewer than its episodes ({}) take",
                self.steps,
                self.episodes
            );
        }
        let counts = [
            ("row_chunk.episodes", self.row_chunk.episodes),
            ("last100", self.last100.len() as u64),
            ("stop_window", self.stop_window.len() as u64),
        ];
        for (name, n) in counts {
            if n > self.episodes {
                bail!(
                    "its `{name}` holds {n} episodes, more than the {} trained",
                    self.episodes
                );
            }
        }
        Ok(())
    }

    /// The checks a resume relies on beyond the parts' own shapes: times it can turn into
    /// durations, windows it can push to, and an episode in progress that its environment can
    /// take up (a state it accepts, a table row and an action that exist).
    fn fits_its_run(&self) -> Result<()> {
        for (name, secs) in [("train_s", self.train_s), ("wall_s", self.wall_s)] {
            if !(0.0..1e15).contains(&secs) {
                bail!("its `{name}` is {secs}, not a duration");
            }
        }
        if !self.last100.fits() || !self.stop_window.fits() {
            bail!("its rolling windows hold more than they can");
        }
        self.counters_fit()?;
        for (name, rng) in [("rng", &self.rng), ("env_rng", &self.env_rng)] {
            use rand::Rng as _;
            let mut probe = rng.clone();
            if (0..4).all(|_| probe.next_u64() == 0) {
                bail!("its `{name}` state is all zeros, which no seeded generator reaches");
            }
        }
        let range = |v: f64, lo_open: bool| v <= 1.0 && if lo_open { v > 0.0 } else { v >= 0.0 };
        for (name, schedule, lo_open, shown) in [
            ("alpha", &self.alpha, true, "(0, 1]"),
            ("epsilon", &self.epsilon, false, "[0, 1]"),
        ] {
            crate::config::check_schedule_range(
                name,
                schedule.spec(),
                |v| range(v, lo_open),
                shown,
            )
            .map_err(|e| anyhow::anyhow!("its schedule: {e}"))?;
            let top = schedule
                .spec()
                .extremes()
                .iter()
                .fold(0f64, |m, (_, v)| m.max(*v));
            let now = schedule.value();
            if !(now >= 0.0 && now <= top) {
                bail!(
                    "its `{name}.current` is {now}, outside what its schedule gives (0 to {top})"
                );
            }
        }
        let gamma = self.agent.gamma();
        if !(0.0..=1.0).contains(&gamma) {
            bail!("its agent's `gamma` is {gamma}, outside [0, 1]");
        }
        let Some(e) = &self.episode else {
            return Ok(());
        };
        let kwargs = self.config.env_kwargs()?;
        let mut env = crate::env::make(&self.config.env.id, &kwargs)?;
        env.set_state(&e.env_state)
            .map_err(|err| anyhow::anyhow!("its episode in progress: {err}"))?;
        if e.a >= env.spec().n_actions() {
            bail!(
                "its episode in progress takes action {}, which does not exist",
                e.a
            );
        }
        if let Some(q) = self.agent.q_table()
            && e.s >= q.n_states()
        {
            bail!(
                "its episode in progress is in state {}, past the table",
                e.s
            );
        }
        Ok(())
    }
}

/// `on_disk` without what the run itself wrote into it after the checkpoint: changes made by
/// key past the ones the checkpoint knows (they come last: no later change has an earlier
/// episode), and the budget as raised since.
fn without_later_steering(mut on_disk: toml::Table, ours: &toml::Table) -> toml::Table {
    let theirs = ours.get("train").and_then(toml::Value::as_table);
    let known = theirs
        .and_then(|t| t.get("changes"))
        .and_then(toml::Value::as_array)
        .map_or(0, Vec::len);
    if let Some(train) = on_disk.get_mut("train").and_then(toml::Value::as_table_mut) {
        if let Some(changes) = train.get_mut("changes").and_then(toml::Value::as_array_mut) {
            changes.truncate(known);
        }
        if known == 0 && theirs.is_none_or(|t| !t.contains_key("changes")) {
            train.remove("changes");
        }
        // A budget the run raised since (never one lowered: that is an edit).
        for key in ["episodes", "steps"] {
            let ours = theirs
                .and_then(|t| t.get(key))
                .and_then(toml::Value::as_integer);
            let disk = train.get(key).and_then(toml::Value::as_integer);
            if let (Some(o), Some(d)) = (ours, disk)
                && d > o
            {
                train.insert(key.to_string(), toml::Value::Integer(o));
            }
        }
    }
    on_disk
}

/// The dotted keys where two TOML tables differ (a key in one only counts).
fn differing(a: &toml::Table, b: &toml::Table, prefix: &str, out: &mut Vec<String>) {
    let keys: std::collections::BTreeSet<&String> = a.keys().chain(b.keys()).collect();
    for k in keys {
        let name = format!("{prefix}{k}");
        match (a.get(k), b.get(k)) {
            (Some(toml::Value::Table(x)), Some(toml::Value::Table(y))) => {
                differing(x, y, &format!("{name}."), out)
            }
            (x, y) if x != y => out.push(name),
            _ => {}
        }
    }
}

/// Floats that may be infinite or NaN (a chunk's min and max while it is empty), written as
/// text when they are: JSON has no literal for them.
pub mod any_f64 {
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    #[derive(Serialize, Deserialize)]
    #[serde(untagged)]
    enum Repr {
        Number(f64),
        Text(String),
    }

    pub fn serialize<S: Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
        if v.is_finite() {
            Repr::Number(*v).serialize(s)
        } else {
            Repr::Text(v.to_string()).serialize(s)
        }
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        match Repr::deserialize(d)? {
            Repr::Number(v) => Ok(v),
            Repr::Text(t) => t
                .parse()
                .map_err(|_| serde::de::Error::custom(format!("`{t}` is not a number"))),
        }
    }
}
