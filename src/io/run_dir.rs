//! The run folder: `config.toml`, `metrics.csv`, `events.csv`, `eval.csv`, `summary.json` and
//! `qtable.npy`. The CSV files are streamed (a row per episode or window, a row per change), so
//! memory stays flat however long the run; the others are written atomically.

use std::fs::{self, File};
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};

use super::metrics_row::{EVAL_HEADER, EVENTS_HEADER, METRICS_HEADER, MetricsRow, read_metrics};
use super::{utc_stamp, write_atomic};

/// Bytes a streamed file gathers before it goes to the kernel. A row per episode at a million
/// episodes a second would otherwise be a write call every hundred episodes; the worker flushes
/// every second anyway, so readers (`rltui watch`) see no less.
const STREAM_BUFFER: usize = 1 << 18;

/// Bytes in each streamed file at a moment (a checkpoint's): what a resume cuts them back to.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct FileLengths {
    pub metrics: u64,
    pub events: u64,
    pub eval: u64,
}

pub struct RunDir {
    path: PathBuf,
    /// Held for as long as the run writes here: a second process is refused, not mixed in.
    _lock: super::FolderLock,
    /// A metrics line being built, kept to reuse its allocation.
    line: String,
    cells: super::float_cells::FloatCells,
    metrics: BufWriter<File>,
    events: BufWriter<File>,
    eval: BufWriter<File>,
    /// The TensorBoard event file, when the run writes one.
    tb: Option<super::TbWriter>,
}

fn opt(v: Option<f64>) -> String {
    v.map(|x| x.to_string()).unwrap_or_default()
}

fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

impl RunDir {
    /// `runs/<name>-<UTC timestamp>`, with a suffix if that folder exists already.
    pub fn default_path(name: &str) -> PathBuf {
        let base = Path::new("runs").join(format!("{name}-{}", utc_stamp()));
        let mut path = base.clone();
        let mut n = 2;
        while path.exists() {
            path = PathBuf::from(format!("{}-{n}", base.display()));
            n += 1;
        }
        path
    }

    /// Creates the folder and its streamed files. A folder that already holds a run is
    /// refused rather than overwritten.
    pub fn create(path: &Path) -> Result<RunDir> {
        let lock = super::FolderLock::take(path)?;
        // A dangling link counts: `symlink_metadata` sees the link, `exists` would not.
        let claimed = if fs::symlink_metadata(path.join("metrics.csv")).is_ok() {
            Err(anyhow::anyhow!(
                "{} already holds a run; choose another --out folder or remove that one",
                path.display()
            ))
        } else {
            claim_empty(path, "--out")
        };
        if let Err(e) = claimed {
            lock.abandon();
            return Err(e);
        }
        let (metrics, events, eval) = match Self::open_streams(path) {
            Ok(files) => files,
            Err(e) => {
                // Nothing half made is left: the folder was empty, so the files there are
                // this call's; the folder goes too if this call made it.
                for name in ["metrics.csv", "events.csv", "eval.csv"] {
                    let _ = fs::remove_file(path.join(name));
                }
                lock.abandon();
                return Err(e);
            }
        };
        Ok(RunDir {
            metrics,
            events,
            eval,
            _lock: lock,
            path: path.to_path_buf(),
            line: String::new(),
            cells: Default::default(),
            tb: None,
        })
    }

    /// The three streamed files, each with its header already on disk: a file cut back after
    /// a full disk keeps at least its header, and a disk full from the start fails here.
    fn open_streams(path: &Path) -> Result<(BufWriter<File>, BufWriter<File>, BufWriter<File>)> {
        let open = |name: &str, header: &str| -> Result<BufWriter<File>> {
            let p = path.join(name);
            let mut w = BufWriter::with_capacity(
                STREAM_BUFFER,
                super::safe_fs::create_new(&p)
                    .with_context(|| format!("cannot create {}", p.display()))?,
            );
            writeln!(w, "{header}").with_context(|| format!("cannot write {}", p.display()))?;
            w.flush()
                .with_context(|| format!("cannot write {}", p.display()))?;
            Ok(w)
        };
        Ok((
            open("metrics.csv", METRICS_HEADER)?,
            open("events.csv", EVENTS_HEADER)?,
            open("eval.csv", EVAL_HEADER)?,
        ))
    }

    /// Reopens a run folder to continue it: each streamed file is cut back to the length it
    /// had at the checkpoint (rows written after it by a run that was then stopped go) and
    /// appended to from there.
    /// `lock` is the folder's, taken before its checkpoint was read: a second resume waits
    /// for nothing, it is refused.
    pub fn resume(path: &Path, lengths: &FileLengths, lock: super::FolderLock) -> Result<RunDir> {
        // Temporary files of writes a kill interrupted: never renamed into place, never read.
        if let Ok(entries) = fs::read_dir(path) {
            for e in entries.flatten() {
                let name = e.file_name().to_string_lossy().to_string();
                if super::is_unfinished_write(&name) {
                    let _ = fs::remove_file(e.path());
                }
            }
        }
        let open = |name: &str, len: u64, header: &str| -> Result<BufWriter<File>> {
            let p = path.join(name);
            // Never written through a link: it could point at any file of the user's.
            let meta = fs::symlink_metadata(&p)
                .with_context(|| format!("cannot reopen {}", p.display()))?;
            if !meta.file_type().is_file() {
                bail!(
                    "{} is not a plain file (a link or a folder); a run folder's files are its \
                     own, so this one cannot be resumed",
                    p.display()
                );
            }
            let len = upgrade_header(&p, len, header)?;
            let f = fs::OpenOptions::new()
                .write(true)
                .open(&p)
                .with_context(|| format!("cannot reopen {}", p.display()))?;
            let now = f
                .metadata()
                .with_context(|| format!("cannot read {}", p.display()))?
                .len();
            if now < len {
                bail!(
                    "{} is shorter than at the checkpoint ({now} bytes, {len} expected); the run \
                     folder was changed and cannot be resumed",
                    p.display()
                );
            }
            f.set_len(len)
                .with_context(|| format!("cannot cut {} back", p.display()))?;
            let mut f = f;
            std::io::Seek::seek(&mut f, std::io::SeekFrom::End(0))
                .with_context(|| format!("cannot append to {}", p.display()))?;
            Ok(BufWriter::with_capacity(STREAM_BUFFER, f))
        };
        Ok(RunDir {
            metrics: open("metrics.csv", lengths.metrics, METRICS_HEADER)?,
            events: open("events.csv", lengths.events, EVENTS_HEADER)?,
            eval: open("eval.csv", lengths.eval, EVAL_HEADER)?,
            _lock: lock,
            path: path.to_path_buf(),
            line: String::new(),
            cells: Default::default(),
            tb: None,
        })
    }

    /// The rows of `metrics.csv` so far (after a resume, what the checkpoint kept): episode,
    /// return mean, min, max, mean length, success, epsilon and alpha of each window.
    pub fn metrics_rows(&mut self) -> Result<Vec<MetricsRow>> {
        self.flush()?;
        read_metrics(&self.path.join("metrics.csv"))
    }

    /// Flushes the streamed files and says how long they are.
    pub fn lengths(&mut self) -> Result<FileLengths> {
        self.flush()?;
        let len = |w: &BufWriter<File>, name: &str| -> Result<u64> {
            Ok(w.get_ref()
                .metadata()
                .with_context(|| format!("cannot read {name}"))?
                .len())
        };
        Ok(FileLengths {
            metrics: len(&self.metrics, "metrics.csv")?,
            events: len(&self.events, "events.csv")?,
            eval: len(&self.eval, "eval.csv")?,
        })
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    pub fn write_config(&self, toml: &str) -> Result<()> {
        write_atomic(&self.path.join("config.toml"), toml.as_bytes())
    }

    /// Starts writing a TensorBoard event file beside the CSV files (`output.tensorboard`),
    /// before training's clock starts.
    pub fn open_tensorboard(&mut self, config_toml: &str) -> Result<()> {
        self.tb = Some(super::TbWriter::create(&self.path, config_toml)?);
        Ok(())
    }

    /// A resumed run's event file counts its rows' episodes from `episodes`.
    pub fn tensorboard_from(&mut self, episodes: u64) {
        if let Some(tb) = &mut self.tb {
            tb.count_from(episodes);
        }
    }

    pub fn metrics_row(&mut self, r: &MetricsRow) -> Result<()> {
        self.metrics_row_with(r, &[])
    }

    /// Adds columns of a program's own metrics after rltui's (`rltui run`), before the first
    /// row: the header is written again with them. Readers that know only rltui's columns
    /// read the rows as before.
    pub fn widen_metrics(&mut self, extra: &[String]) -> Result<()> {
        use std::io::Seek;
        self.metrics.flush().context("cannot write metrics.csv")?;
        let file = self.metrics.get_mut();
        if file.metadata().map(|m| m.len()).unwrap_or(0) != METRICS_HEADER.len() as u64 + 1 {
            bail!("metrics.csv has rows already; its columns are fixed");
        }
        file.set_len(0).context("cannot write metrics.csv")?;
        file.seek(std::io::SeekFrom::Start(0))
            .context("cannot write metrics.csv")?;
        let mut header = METRICS_HEADER.to_string();
        for name in extra {
            header.push(',');
            header.push_str(&csv_field(name));
        }
        writeln!(self.metrics, "{header}").context("cannot write metrics.csv")?;
        self.metrics.flush().context("cannot write metrics.csv")
    }

    /// A row with the cells of the columns [`Self::widen_metrics`] added (empty where `None`).
    pub fn metrics_row_with(&mut self, r: &MetricsRow, extra: &[Option<f64>]) -> Result<()> {
        let mut line = std::mem::take(&mut self.line);
        line.clear();
        let mut ints = itoa::Buffer::new();
        line.push_str(ints.format(r.episode));
        line.push(',');
        line.push_str(ints.format(r.steps));
        for (col, v) in [
            Some(r.ret),
            Some(r.ret_min),
            Some(r.ret_max),
            Some(r.length),
            Some(r.success),
            Some(r.epsilon),
            Some(r.alpha),
            r.eval_return,
            r.eval_success,
            r.q_rmse,
            r.loss,
        ]
        .into_iter()
        .enumerate()
        {
            line.push(',');
            if let Some(v) = v {
                self.cells.push(&mut line, col, v);
            }
        }
        // Microseconds as integers: `{:.6}` on a float costs more than the rest of the row.
        let micros = (r.wall_s.max(0.0) * 1e6).round() as u64;
        line.push(',');
        line.push_str(ints.format(micros / 1_000_000));
        line.push('.');
        let frac = ints.format(micros % 1_000_000);
        line.push_str(&"000000"[frac.len()..]);
        line.push_str(frac);
        line.push(',');
        if let Some(v) = r.q_rmse_reachable {
            self.cells.push(&mut line, 11, v);
        }
        line.push(',');
        if let Some(v) = r.eval_length {
            self.cells.push(&mut line, 12, v);
        }
        for v in extra {
            line.push(',');
            if let Some(v) = v {
                use std::fmt::Write as _;
                let _ = write!(line, "{v}");
            }
        }
        line.push('\n');
        let result = self.write_metrics_line(&line, r);
        self.line = line;
        result
    }

    /// Writes a row's line and hands it to the event file. The two reach the disk together:
    /// where the line would fill metrics.csv's buffer (which would then write itself), both
    /// are flushed first, so a run stopped at any moment (a kill, a full disk) leaves
    /// metrics.csv and the event file ending at the same row.
    fn write_metrics_line(&mut self, line: &str, r: &MetricsRow) -> Result<()> {
        if self.metrics.buffer().len() + line.len() > self.metrics.capacity() {
            self.flush()?;
        }
        if let Some(tb) = &mut self.tb {
            tb.row(r)?;
        }
        self.metrics
            .write_all(line.as_bytes())
            .context("cannot write metrics.csv")
    }

    #[allow(clippy::too_many_arguments)]
    pub fn event(
        &mut self,
        episode: u64,
        steps: u64,
        event: &str,
        key: &str,
        old: &str,
        new: &str,
        wall_s: f64,
    ) -> Result<()> {
        writeln!(
            self.events,
            "{episode},{steps},{},{},{},{},{wall_s:.6}",
            csv_field(event),
            csv_field(key),
            csv_field(old),
            csv_field(new)
        )
        .context("cannot write events.csv")?;
        if let Some(tb) = &mut self.tb {
            tb.text(
                steps,
                "changes",
                &format!("episode {episode}: {event} {key} {old} → {new}"),
            )?;
            tb.flush()?;
        }
        self.events.flush().context("cannot write events.csv")
    }

    #[allow(clippy::too_many_arguments)]
    pub fn eval_row(
        &mut self,
        episode: u64,
        steps: u64,
        episodes: u64,
        mean: f64,
        std: f64,
        length: f64,
        success: f64,
        [q_rmse, q_rmse_reachable]: [Option<f64>; 2],
        wall_s: f64,
    ) -> Result<()> {
        writeln!(
            self.eval,
            "{episode},{steps},{episodes},{mean},{std},{length},{success},{},{wall_s:.6},{}",
            opt(q_rmse),
            opt(q_rmse_reachable)
        )
        .context("cannot write eval.csv")
    }

    pub fn flush(&mut self) -> Result<()> {
        if let Some(tb) = &mut self.tb {
            tb.flush()?;
        }
        self.metrics.flush().context("cannot write metrics.csv")?;
        self.events.flush().context("cannot write events.csv")?;
        self.eval.flush().context("cannot write eval.csv")
    }

    /// After a failed write (a full disk): drops what the streamed files still buffer and cuts
    /// each back to its last whole line, so a reader (or a resume) never meets half a row.
    /// Why drop the buffers: flushed later, on a disk still full, they would tear the file
    /// again.
    /// An error names the file that could not be cut (the caller then does not say the
    /// files are whole).
    pub fn cut_torn_tails(&mut self) -> Result<()> {
        // The event file stops here: readers skip a torn last record.
        self.tb = None;
        let mut failed = None;
        for (w, name) in [
            (&mut self.metrics, "metrics.csv"),
            (&mut self.events, "events.csv"),
            (&mut self.eval, "eval.csv"),
        ] {
            let path = self.path.join(name);
            let cut = w.get_ref().try_clone().and_then(|clone| {
                let old = std::mem::replace(w, BufWriter::with_capacity(STREAM_BUFFER, clone));
                let (file, _unwritten) = old.into_parts();
                cut_to_last_line(&path, &file)
            });
            if let Err(e) = cut {
                failed.get_or_insert(anyhow::anyhow!(
                    "{} could not be cut back to its last whole line: {e}",
                    path.display()
                ));
            }
        }
        failed.map_or(Ok(()), Err)
    }

    pub fn write_summary(&self, json: &str) -> Result<()> {
        write_atomic(&self.path.join("summary.json"), json.as_bytes())
    }
}

/// Whether an error came of a disk (or a quota, or `ulimit -f`) that takes no more: said as
/// such, with the way back, by whoever stops a run for it.
pub fn is_disk_full(e: &anyhow::Error) -> bool {
    e.chain().any(|c| {
        c.downcast_ref::<std::io::Error>().is_some_and(|io| {
            matches!(
                io.kind(),
                std::io::ErrorKind::StorageFull
                    | std::io::ErrorKind::FileTooLarge
                    | std::io::ErrorKind::QuotaExceeded
            )
        })
    })
}

/// Refuses a folder that exists and holds anything: rltui writes only into a new or empty
/// folder, so no file of the user's is overwritten and no link inside is written through.
pub fn claim_empty(path: &Path, flag: &str) -> Result<()> {
    let Ok(entries) = fs::read_dir(path) else {
        // Not there yet (or not a folder, which creating it will say).
        return Ok(());
    };
    // The lock of the process claiming it is no content.
    let mut entries = entries
        .flatten()
        .filter(|e| e.file_name() != super::LOCK_FILE);
    if let Some(first) = entries.next() {
        bail!(
            "{} is not empty (it holds {}); rltui writes only into a new or empty folder: \
             choose another {flag} folder or empty that one",
            path.display(),
            first.file_name().to_string_lossy()
        );
    }
    Ok(())
}

/// Truncates `file` (a write-only handle on `path`) after its last newline and leaves its
/// offset at the new end. The tail is read through a read-only handle of its own: the
/// writer's cannot read.
fn cut_to_last_line(path: &Path, mut file: &File) -> std::io::Result<()> {
    use std::io::{Read, Seek, SeekFrom};
    let mut reader = File::open(path)?;
    let len = file.metadata()?.len();
    let mut end = len;
    let mut buf = vec![0u8; 64 * 1024];
    while end > 0 {
        let start = end.saturating_sub(buf.len() as u64);
        let chunk = &mut buf[..(end - start) as usize];
        reader.seek(SeekFrom::Start(start))?;
        reader.read_exact(chunk)?;
        if let Some(i) = chunk.iter().rposition(|&b| b == b'\n') {
            end = start + i as u64 + 1;
            break;
        }
        end = start;
    }
    if end < len {
        file.set_len(end)?;
    }
    file.seek(SeekFrom::End(0))?;
    Ok(())
}

/// A file a resume takes up whose header an older rltui wrote (the same columns, fewer of them
/// at the end): its first `len` bytes again under today's header, so the rows appended from
/// here have a column name each. Older rows keep their shorter form (CSV readers fill the
/// missing cells as empty). Returns the length now.
fn upgrade_header(path: &Path, len: u64, header: &str) -> Result<u64> {
    use std::io::Read;
    let cannot = || format!("cannot read {}", path.display());
    // The header line only: a long run's file is read whole just when it is older.
    let mut first = vec![0u8; header.len() + 1];
    let got = File::open(path)
        .and_then(|mut f| f.read(&mut first))
        .with_context(cannot)?;
    let first = &first[..got.min(len as usize)];
    let older = match first.iter().position(|&b| b == b'\n') {
        Some(end) => {
            let old = String::from_utf8_lossy(&first[..end]);
            old != header && header.starts_with(&format!("{old},"))
        }
        None => false,
    };
    if !older {
        return Ok(len);
    }
    let bytes = fs::read(path).with_context(cannot)?;
    let kept = &bytes[..(len as usize).min(bytes.len())];
    let end = kept.iter().position(|&b| b == b'\n').unwrap_or(kept.len());
    let mut now = header.as_bytes().to_vec();
    now.extend_from_slice(&kept[end..]);
    write_atomic(path, &now)?;
    Ok(now.len() as u64)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_folder_of_an_older_version_resumes_under_todays_header() {
        let dir = std::env::temp_dir().join(format!("rltui-old-header-{}", std::process::id()));
        let _ = fs::remove_dir_all(&dir);
        fs::create_dir_all(&dir).unwrap();
        let old = "episode,steps,return,return_min,return_max,length,success,epsilon,alpha,eval_return,eval_success,q_rmse,loss,wall_s";
        let metrics = format!("{old}\n1,10,1.0,1.0,1.0,10.0,0.0,0.1,0.1,,,,,0.000100\n");
        fs::write(dir.join("metrics.csv"), &metrics).unwrap();
        fs::write(dir.join("events.csv"), format!("{EVENTS_HEADER}\n")).unwrap();
        let old_eval =
            "episode,steps,episodes,mean_return,std_return,mean_length,success_rate,q_rmse,wall_s";
        fs::write(dir.join("eval.csv"), format!("{old_eval}\n")).unwrap();
        let lengths = FileLengths {
            metrics: metrics.len() as u64,
            events: EVENTS_HEADER.len() as u64 + 1,
            eval: old_eval.len() as u64 + 1,
        };
        let lock = super::super::FolderLock::take(&dir).unwrap();
        let mut run = RunDir::resume(&dir, &lengths, lock).unwrap();
        run.metrics_row(&MetricsRow {
            q_rmse_reachable: Some(0.5),
            ..MetricsRow::of_return(2, 3.0)
        })
        .unwrap();
        run.flush().unwrap();
        let text = fs::read_to_string(dir.join("metrics.csv")).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines[0], METRICS_HEADER);
        assert_eq!(lines[1], "1,10,1.0,1.0,1.0,10.0,0.0,0.1,0.1,,,,,0.000100");
        assert_eq!(
            lines[2].split(',').count(),
            METRICS_HEADER.split(',').count()
        );
        let rows = run.metrics_rows().unwrap();
        assert_eq!(rows.len(), 2);
        assert_eq!(rows[1].q_rmse_reachable, Some(0.5));
        let eval = fs::read_to_string(dir.join("eval.csv")).unwrap();
        assert_eq!(eval.lines().next(), Some(EVAL_HEADER));
        assert_eq!(run.lengths().unwrap().metrics, text.len() as u64);
        drop(run);
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn metrics_rows_read_back_what_was_written() {
        let dir = std::env::temp_dir().join(format!("rltui-rundir-{}", std::process::id()));
        let _ = fs::remove_dir_all(&dir);
        let mut run = RunDir::create(&dir).unwrap();
        let row = |episode: u64, wall_s: f64, eval: Option<f64>| MetricsRow {
            episode,
            steps: episode * 10,
            ret: -0.1,
            ret_min: -200.0,
            ret_max: 1e-7,
            length: 12.5,
            success: 0.0,
            epsilon: 0.995,
            alpha: 0.1,
            eval_return: eval,
            eval_success: eval,
            q_rmse: None,
            q_rmse_reachable: eval.map(|e| e / 2.0),
            eval_length: eval.map(|e| e * 3.0),
            loss: None,
            wall_s,
        };
        let rows = [
            row(1, 0.0000004, None),
            row(2, 1.5, Some(7.25)),
            row(3, 12.3456789, None),
        ];
        for r in &rows {
            run.metrics_row(r).unwrap();
        }
        run.flush().unwrap();
        let text = fs::read_to_string(dir.join("metrics.csv")).unwrap();
        let walls: Vec<&str> = text
            .lines()
            .skip(1)
            .map(|l| l.split(',').nth(13).unwrap())
            .collect();
        assert_eq!(walls, ["0.000000", "1.500000", "12.345679"]);
        let back = run.metrics_rows().unwrap();
        for (a, b) in rows.iter().zip(&back) {
            let same = MetricsRow {
                wall_s: a.wall_s,
                ..b.clone()
            };
            assert_eq!(&same, a);
        }
        fs::remove_dir_all(&dir).unwrap();
    }
}
