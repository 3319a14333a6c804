//! The encoding of a run's TensorBoard event file: the file, its name, and each metrics row
//! framed as one event from a template. [`super::TbWriter`] runs it on a thread of its own.

use std::collections::VecDeque;
use std::fs::{self, File};
use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};

use super::metrics_row::MetricsRow;
use super::tf_event::{self, Event, Value};
use super::tfrecord::{frame_in_place, push_record};

/// Bytes of records held before they are written to the file.
const OUT_BUFFER: usize = 1 << 16;
/// What the buffer may grow to before it writes itself: far past what the rows between two of
/// the run's flushes take (metrics.csv's 256 KiB buffer is flushed before it fills), so the
/// event file reaches the disk when metrics.csv does, and a stopped run's two agree.
const SPILL_AT: usize = 32 << 20;

/// The folder of the event files inside a run folder.
pub const TB_DIR: &str = "tb";

/// Episodes Stable-Baselines3's `rollout/ep_rew_mean` averages over.
const SB3_WINDOW: f64 = 100.0;

/// The scalars of every row, then those a row may hold, in the order they are written.
pub const ROW_TAGS: [&str; 8] = [
    "charts/episodic_return",
    "charts/episodic_length",
    "charts/epsilon",
    "charts/learning_rate",
    "charts/success_rate",
    "rollout/ep_rew_mean",
    "rollout/ep_len_mean",
    "rollout/exploration_rate",
];
pub const OPTIONAL_TAGS: [&str; 6] = [
    "losses/td_loss",
    "eval/mean_reward",
    "eval/mean_ep_length",
    "eval/success_rate",
    "eval/q_rmse",
    "eval/q_rmse_reachable",
];

/// A metrics row's own scalars under the tags its event would carry (but Stable-Baselines3's
/// 100-episode means, which need the rows before): how `rltui watch` shows an rltui run that
/// wrote no event file beside the logs of other programs.
pub fn row_scalars(r: &MetricsRow) -> Vec<(&'static str, f64)> {
    let mut out: Vec<(&'static str, f64)> = ROW_TAGS[..5]
        .iter()
        .copied()
        .zip([r.ret, r.length, r.epsilon, r.alpha, r.success])
        .collect();
    let optional = optional_values(r);
    out.extend(
        OPTIONAL_TAGS
            .iter()
            .zip(optional)
            .filter_map(|(t, v)| v.map(|v| (*t, v))),
    );
    out
}

/// A row's values for [`OPTIONAL_TAGS`], in their order.
fn optional_values(r: &MetricsRow) -> [Option<f64>; 6] {
    [
        r.loss,
        r.eval_return,
        r.eval_length,
        r.eval_success,
        r.q_rmse,
        r.q_rmse_reachable,
    ]
}

pub struct Encoder {
    path: PathBuf,
    file: File,
    /// Records not written to the file yet: rows are framed straight into it, and it goes
    /// to the file at the run's flushes (or past [`SPILL_AT`], which they keep it under).
    out: Vec<u8>,
    /// Bytes of whole records in the file.
    whole: u64,
    event: Vec<u8>,
    /// Seconds between the Unix epoch and the run clock's zero: a row's wall time is this
    /// plus its `wall_s`, with no clock read a row.
    pub epoch_offset: f64,
    /// [`ROW_TAGS`]' values encoded once, their floats zero, and where each float goes: a
    /// row copies it and writes its numbers in.
    template: Vec<u8>,
    slots: [usize; ROW_TAGS.len()],
    /// [`OPTIONAL_TAGS`]' encoded heads.
    heads: Vec<Vec<u8>>,
    /// The latest rows (episodes, return sum, length sum) covering the last 100 episodes,
    /// and their totals.
    recent: VecDeque<(f64, f64, f64)>,
    totals: (f64, f64, f64),
    prev_episode: u64,
}

pub fn now() -> f64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0.0, |d| d.as_secs_f64())
}

fn host() -> String {
    let mut buf = [0u8; 256];
    // SAFETY: the buffer is valid for its length; gethostname writes at most that.
    let ok = unsafe { libc::gethostname(buf.as_mut_ptr().cast(), buf.len()) } == 0;
    let end = buf.iter().position(|&b| b == 0).unwrap_or(buf.len());
    let name = String::from_utf8_lossy(&buf[..end]).to_string();
    if ok && !name.is_empty() {
        name.replace(['/', '\\'], "_")
    } else {
        "localhost".into()
    }
}

impl Encoder {
    /// A new event file in `run_dir/tb` (a resumed run starts another one: TensorBoard reads
    /// every file of the folder, and drops a step written twice), with the config as text.
    pub fn create(run_dir: &Path, config_toml: &str) -> Result<Encoder> {
        let dir = run_dir.join(TB_DIR);
        super::safe_fs::make_dirs(&dir)
            .with_context(|| format!("cannot create {}", dir.display()))?;
        // A `tb` that is a link, or a folder another user made, is not written into.
        if fs::symlink_metadata(&dir).is_ok_and(|m| !m.is_dir()) {
            anyhow::bail!(
                "{} is not a folder of rltui's (a link?); remove it and run again",
                dir.display()
            );
        }
        super::safe_fs::check_own_folder(&dir, "--out")?;
        let started = now();
        // TensorBoard reads a folder's event files in name order: a resumed run's file must
        // sort after the one before it, also within the same second.
        let latest = fs::read_dir(&dir)
            .into_iter()
            .flatten()
            .flatten()
            .filter_map(|e| {
                let name = e.file_name().to_string_lossy().to_string();
                name.strip_prefix("events.out.tfevents.")?
                    .split('.')
                    .next()?
                    .parse::<u64>()
                    .ok()
            })
            .max();
        let secs = match latest {
            Some(t) => (started as u64).max(t + 1),
            None => started as u64,
        };
        let path = dir.join(format!("events.out.tfevents.{secs}.{}.rltui", host()));
        let file = super::safe_fs::create_new(&path)
            .with_context(|| format!("cannot create {}", path.display()))?;
        let mut w = Encoder {
            path,
            file,
            out: Vec::with_capacity(OUT_BUFFER + 4096),
            whole: 0,
            event: Vec::new(),
            epoch_offset: started,
            template: Vec::new(),
            slots: [0; ROW_TAGS.len()],
            heads: OPTIONAL_TAGS
                .iter()
                .map(|t| tf_event::scalar_head(t))
                .collect(),
            recent: VecDeque::new(),
            totals: (0.0, 0.0, 0.0),
            prev_episode: 0,
        };
        for (i, tag) in ROW_TAGS.iter().enumerate() {
            w.template.extend_from_slice(&tf_event::scalar_head(tag));
            w.slots[i] = w.template.len();
            w.template.extend_from_slice(&[0; 4]);
        }
        w.write(&Event {
            wall_time: started,
            step: 0,
            file_version: Some(tf_event::FILE_VERSION.into()),
            values: vec![],
        })?;
        w.text(started, 0, "config", &format!("```\n{config_toml}\n```"))?;
        Ok(w)
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    fn write(&mut self, e: &Event) -> Result<()> {
        self.event = tf_event::encode(e);
        self.write_event()
    }

    /// Frames `self.event` as a record and writes it.
    fn write_event(&mut self) -> Result<()> {
        push_record(&mut self.out, &self.event);
        self.spill()
    }

    /// Writes the buffer to the file once it is full.
    fn spill(&mut self) -> Result<()> {
        if self.out.len() >= SPILL_AT {
            self.write_out()?;
        }
        Ok(())
    }

    /// Writes the buffer. A write that fails part-way (a full disk) is cut back to the last
    /// whole record, so the file stays readable to its end, as the run's other files do.
    fn write_out(&mut self) -> Result<()> {
        let written = self.file.write_all(&self.out);
        match &written {
            Ok(()) => self.whole += self.out.len() as u64,
            Err(_) => {
                let _ = self.file.set_len(self.whole);
            }
        }
        self.out.clear();
        written.with_context(|| format!("cannot write {}", self.path.display()))
    }

    /// A text at `step` (a change made by key, the config), at `wall_time`.
    pub fn text(&mut self, wall_time: f64, step: u64, tag: &str, text: &str) -> Result<()> {
        self.write(&Event {
            wall_time,
            step: step as i64,
            file_version: None,
            values: vec![(tag.to_string(), Value::Text(text.to_string()))],
        })
    }

    /// One metrics row's scalars at its step (environment steps, as CleanRL's `global_step`).
    pub fn row(&mut self, r: &MetricsRow) -> Result<()> {
        let episodes = r.episode.saturating_sub(self.prev_episode).max(1) as f64;
        self.prev_episode = r.episode;
        let add = (episodes, r.ret * episodes, r.length * episodes);
        self.recent.push_back(add);
        self.totals = (
            self.totals.0 + add.0,
            self.totals.1 + add.1,
            self.totals.2 + add.2,
        );
        while self.recent.len() > 1 && self.totals.0 - self.recent[0].0 >= SB3_WINDOW {
            let (a, b, c) = self.recent.pop_front().expect("more than one");
            self.totals = (self.totals.0 - a, self.totals.1 - b, self.totals.2 - c);
        }
        let (n, ret, len) = self.totals;
        let always = [
            r.ret,
            r.length,
            r.epsilon,
            r.alpha,
            r.success,
            ret / n,
            len / n,
            r.epsilon,
        ];
        let optional = optional_values(r);
        // Encoded and framed in place at the end of the buffer, from a template: a row costs a
        // few hundred instructions, about what its metrics.csv line costs.
        let optional_len: usize = optional
            .iter()
            .zip(&self.heads)
            .filter(|(v, _)| v.is_some())
            .map(|(_, h)| h.len() + 4)
            .sum();
        let wall_time = self.epoch_offset + r.wall_s;
        let buf = &mut self.out;
        let start = buf.len();
        buf.extend_from_slice(&[0; 12]);
        tf_event::begin_summary(
            buf,
            wall_time,
            r.steps as i64,
            self.template.len() + optional_len,
        );
        let at = buf.len();
        buf.extend_from_slice(&self.template);
        let values = &mut buf[at..];
        for (slot, v) in self.slots.iter().zip(always) {
            values[*slot..*slot + 4].copy_from_slice(&(v as f32).to_le_bytes());
        }
        for (v, head) in optional.iter().zip(&self.heads) {
            if let Some(v) = v {
                buf.extend_from_slice(head);
                buf.extend_from_slice(&(*v as f32).to_le_bytes());
            }
        }
        frame_in_place(buf, start);
        self.spill()
    }

    /// The episodes done before the next row (a resumed run's).
    pub fn count_from(&mut self, episodes: u64) {
        self.prev_episode = episodes;
    }

    pub fn flush(&mut self) -> Result<()> {
        self.write_out()
    }
}

impl Drop for Encoder {
    /// What is buffered goes to the file, as a `BufWriter`'s would (errors cannot be told
    /// here: a run that ends well has flushed, a failed one drops what it cannot write).
    fn drop(&mut self) {
        if !self.out.is_empty() {
            let _ = self.write_out();
        }
    }
}
