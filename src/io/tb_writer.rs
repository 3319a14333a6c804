//! A run's TensorBoard event file (`output.tensorboard = true`): `tb/events.out.tfevents.
//! <seconds>.<host>.rltui` in the run folder, one event per metrics row under the tag names
//! CleanRL and Stable-Baselines3 write, the evaluations, a model agent's loss, each change
//! made by key as text, and the config as text. So `tensorboard --logdir runs/` shows rltui's
//! runs beside PyTorch ones, and a sweep's runs overlay.
//!
//! The encoding and writing run on a thread of the file's own, as PyTorch's `SummaryWriter`
//! does: training hands it each row (a copy of 130 bytes), in batches, and waits for it only
//! at a flush. Encoded on the training thread, a row cost about 200 ns, 6% of Taxi's
//! training, which writes a row every 160 steps.

use std::path::{Path, PathBuf};
use std::sync::mpsc::{Receiver, Sender, SyncSender, channel, sync_channel};
use std::thread::JoinHandle;

use anyhow::{Result, anyhow};

use super::metrics_row::MetricsRow;
use super::tb_encoder::{Encoder, now};

/// Rows handed over at once.
const BATCH: usize = 1024;
/// Batches that may wait for the thread before a hand-over waits (bounded memory).
const QUEUE: usize = 16;

enum Job {
    Rows(Vec<MetricsRow>),
    Text {
        wall_time: f64,
        step: u64,
        tag: String,
        text: String,
    },
    CountFrom(u64),
    /// The Unix time of the run clock's zero (sent before the first row).
    EpochOffset(f64),
    /// Write what is buffered to the file, and say how that went.
    Flush(Sender<Result<(), String>>),
}

pub struct TbWriter {
    path: PathBuf,
    rows: Vec<MetricsRow>,
    jobs: Option<SyncSender<Job>>,
    thread: Option<JoinHandle<()>>,
    /// The Unix time of the run clock's zero, taken at the first row.
    epoch_offset: Option<f64>,
}

impl TbWriter {
    /// A new event file in `run_dir/tb` (a resumed run starts another one: TensorBoard reads
    /// every file of the folder, and drops a step written twice), with the config as text.
    /// The file is made here, so a folder that cannot take it fails the run at its start.
    pub fn create(run_dir: &Path, config_toml: &str) -> Result<TbWriter> {
        let encoder = Encoder::create(run_dir, config_toml)?;
        let path = encoder.path().to_path_buf();
        let (jobs, inbox) = sync_channel(QUEUE);
        let thread = std::thread::Builder::new()
            .name("rltui-tensorboard".into())
            .spawn(move || work(encoder, inbox))
            .map_err(|e| anyhow!("cannot start the TensorBoard writer: {e}"))?;
        Ok(TbWriter {
            path,
            rows: Vec::with_capacity(BATCH),
            jobs: Some(jobs),
            thread: Some(thread),
            epoch_offset: None,
        })
    }

    fn send(&mut self, job: Job) -> Result<()> {
        let gone = || anyhow!("cannot write {}: its writer stopped", self.path.display());
        self.jobs
            .as_ref()
            .ok_or_else(gone)?
            .send(job)
            .map_err(|_| gone())
    }

    fn hand_over(&mut self) -> Result<()> {
        if self.rows.is_empty() {
            return Ok(());
        }
        let rows = std::mem::replace(&mut self.rows, Vec::with_capacity(BATCH));
        self.send(Job::Rows(rows))
    }

    /// One metrics row's scalars at its step (environment steps, as CleanRL's `global_step`),
    /// at the wall time of the row's `wall_s`.
    pub fn row(&mut self, r: &MetricsRow) -> Result<()> {
        if self.epoch_offset.is_none() {
            let offset = now() - r.wall_s;
            self.epoch_offset = Some(offset);
            self.hand_over()?;
            self.send(Job::EpochOffset(offset))?;
        }
        self.rows.push(r.clone());
        if self.rows.len() >= BATCH {
            self.hand_over()?;
        }
        Ok(())
    }

    /// A text at `step` (a change made by key), after the rows before it.
    pub fn text(&mut self, step: u64, tag: &str, text: &str) -> Result<()> {
        self.hand_over()?;
        self.send(Job::Text {
            wall_time: now(),
            step,
            tag: tag.to_string(),
            text: text.to_string(),
        })
    }

    /// The episodes done before the next row (a resumed run's).
    pub fn count_from(&mut self, episodes: u64) {
        let _ = self.hand_over();
        let _ = self.send(Job::CountFrom(episodes));
    }

    /// Every row so far encoded and written to the file (the thread is waited for).
    pub fn flush(&mut self) -> Result<()> {
        self.hand_over()?;
        let (tx, rx) = channel();
        self.send(Job::Flush(tx))?;
        rx.recv()
            .map_err(|_| anyhow!("cannot write {}: its writer stopped", self.path.display()))?
            .map_err(|e| anyhow!(e))
    }
}

impl Drop for TbWriter {
    /// The rows not handed over yet go, and the thread finishes writing them (a run that ends
    /// well has flushed; a failed one drops what it cannot write).
    fn drop(&mut self) {
        let _ = self.hand_over();
        self.jobs = None;
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

/// The thread: jobs in the order they were sent. After a failed write it writes nothing more
/// and says so at every flush.
fn work(mut encoder: Encoder, inbox: Receiver<Job>) {
    let mut failed: Option<String> = None;
    for job in inbox {
        if let Job::Flush(reply) = job {
            let flushed = match &failed {
                Some(e) => Err(e.clone()),
                None => encoder.flush().map_err(|e| format!("{e:#}")),
            };
            if let Err(e) = &flushed {
                failed.get_or_insert_with(|| e.clone());
            }
            let _ = reply.send(flushed);
            continue;
        }
        if failed.is_some() {
            continue;
        }
        let done = match job {
            Job::Rows(rows) => rows.iter().try_for_each(|r| encoder.row(r)),
            Job::Text {
                wall_time,
                step,
                tag,
                text,
            } => encoder.text(wall_time, step, &tag, &text),
            Job::CountFrom(n) => {
                encoder.count_from(n);
                Ok(())
            }
            Job::EpochOffset(t) => {
                encoder.epoch_offset = t;
                Ok(())
            }
            Job::Flush(_) => Ok(()),
        };
        if let Err(e) = done {
            failed = Some(format!("{e:#}"));
        }
    }
}
