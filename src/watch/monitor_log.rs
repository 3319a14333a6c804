//! Reading a Stable-Baselines3 `monitor.csv` (its `Monitor` wrapper's per-episode log) while
//! it is written: a `#{"t_start": ..., "env_id": ...}` line, a header (`r,l,t` and any info
//! keywords), then one line per episode, flushed as each episode ends.
//!
//! Each column becomes a tag `episode/<name>` (`r` is `episode/return`, `l`
//! `episode/length`, `t` `episode/time_s`), at the timesteps done when the episode ended,
//! the step Stable-Baselines3's own TensorBoard logs use.

use std::path::{Path, PathBuf};
use std::time::SystemTime;

use super::event_log::Poll;
use super::series::Tags;
use super::tail::{Tail, read_tail};

/// Whether `name` is a monitor file's (`monitor.csv`, or `<k>.monitor.csv` from a vector of
/// environments).
pub fn is_monitor_file(name: &str) -> bool {
    name == "monitor.csv" || name.ends_with(".monitor.csv")
}

fn tag_of(column: &str) -> String {
    match column {
        "r" => "episode/return".into(),
        "l" => "episode/length".into(),
        "t" => "episode/time_s".into(),
        other => format!("episode/{other}"),
    }
}

/// One monitor file being followed.
#[derive(Debug)]
pub struct MonitorFile {
    pub path: PathBuf,
    /// Bytes read (whole lines).
    offset: u64,
    columns: Option<Vec<String>>,
    pub env_id: Option<String>,
    /// Timesteps of the episodes read.
    pub steps: f64,
    pub episodes: u64,
    /// Lines that were not a row of numbers (kept out, counted).
    pub bad_lines: u64,
    /// Rows whose episode length was not a finite count (NaN, inf, negative): kept out, or
    /// every later point's step would be NaN.
    pub bad_lengths: u64,
    /// Lines longer than a read piece ([`READ_PIECE`](super::event_log::READ_PIECE)): skipped
    /// whole, so the rows after one still come.
    pub long_lines: u64,
    /// Inside such a line: its bytes are passed over up to its end.
    skipping: bool,
    /// Bytes past the last whole line (a line being written): not read again until more come.
    pending: u64,
    pub modified: Option<SystemTime>,
    pub error: Option<String>,
}

impl MonitorFile {
    pub fn new(path: &Path) -> MonitorFile {
        MonitorFile {
            path: path.to_path_buf(),
            offset: 0,
            columns: None,
            env_id: None,
            steps: 0.0,
            episodes: 0,
            bad_lines: 0,
            bad_lengths: 0,
            long_lines: 0,
            skipping: false,
            pending: 0,
            modified: None,
            error: None,
        }
    }

    /// Reads the whole lines appended since the last poll into `tags`. A file shorter than
    /// what was read (a new run over it) starts again: [`Poll::Rewritten`] asks the caller to
    /// clear its tags.
    pub fn poll(&mut self, tags: &mut Tags) -> Poll {
        let start = self.offset;
        let want = |len: u64| (len - start).min(super::event_log::READ_PIECE);
        let (modified, tail) = read_tail(&self.path, start, self.pending, want);
        self.modified = modified;
        let (bytes, len) = match tail {
            Tail::Unreadable(e) => {
                self.error = Some(e);
                return Poll::Idle;
            }
            Tail::Shorter => {
                *self = MonitorFile::new(&self.path);
                return Poll::Rewritten;
            }
            Tail::Same => return Poll::Idle,
            Tail::Grown { bytes, len } => (bytes, len),
        };
        self.error = None;
        let full_piece = bytes.len() as u64 == super::event_log::READ_PIECE;
        // The rest of a line too long to read: passed over up to its end.
        let mut from = 0;
        if self.skipping {
            match bytes.iter().position(|&b| b == b'\n') {
                Some(i) => {
                    self.skipping = false;
                    from = i + 1;
                }
                None => {
                    self.offset += bytes.len() as u64;
                    return Poll::More;
                }
            }
        }
        let Some(end) = bytes[from..]
            .iter()
            .rposition(|&b| b == b'\n')
            .map(|i| i + from)
        else {
            if full_piece && from == 0 {
                // A whole piece without a line's end: no row is that long. Skipped, said.
                self.long_lines += 1;
                self.skipping = true;
                self.offset += bytes.len() as u64;
                self.pending = 0;
                return Poll::More;
            }
            self.offset += from as u64;
            self.pending = (bytes.len() - from) as u64;
            return Poll::Idle;
        };
        self.offset += end as u64 + 1;
        self.pending = (bytes.len() - end - 1) as u64;
        let text = String::from_utf8_lossy(&bytes[from..end]);
        let mut any = false;
        for line in text.lines() {
            any |= self.line(line.trim_end_matches('\r'), tags);
        }
        // More waits where a whole piece was read and the file goes on past it.
        match ((bytes.len() as u64) < len - start, any) {
            (true, _) => Poll::More,
            (false, true) => Poll::Read,
            (false, false) => Poll::Idle,
        }
    }

    /// One line of the file; says whether it was a row.
    fn line(&mut self, line: &str, tags: &mut Tags) -> bool {
        if let Some(json) = line.strip_prefix('#') {
            if let Ok(serde_json::Value::Object(head)) = serde_json::from_str(json) {
                self.env_id = head
                    .get("env_id")
                    .and_then(|v| v.as_str())
                    .map(super::series::displayable);
            }
            return false;
        }
        if line.is_empty() {
            return false;
        }
        let Some(columns) = &self.columns else {
            self.columns = Some(
                line.split(',')
                    .map(|c| super::series::displayable(c.trim()))
                    .collect(),
            );
            return false;
        };
        // Numbers, and the booleans an info keyword such as `is_success` writes.
        let values: Option<Vec<f64>> = line
            .split(',')
            .map(|c| match c.trim() {
                "True" | "true" => Some(1.0),
                "False" | "false" => Some(0.0),
                c => c.parse().ok(),
            })
            .collect();
        match values {
            Some(v) if v.len() == columns.len() => self.row(&v, tags),
            _ => {
                self.bad_lines += 1;
                false
            }
        }
    }

    fn row(&mut self, values: &[f64], tags: &mut Tags) -> bool {
        let Some(columns) = &self.columns else {
            return false;
        };
        let length = columns
            .iter()
            .position(|c| c == "l")
            .map_or(1.0, |i| values[i]);
        if !length.is_finite() || length < 0.0 {
            self.bad_lengths += 1;
            return false;
        }
        self.steps += length;
        self.episodes += 1;
        for (c, v) in columns.iter().zip(values) {
            tags.entry(tag_of(c)).or_default().push(self.steps, *v);
        }
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_monitor_file_is_read_line_by_line() {
        let dir = std::env::temp_dir().join(format!("rltui-monitor-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("0.monitor.csv");
        let head = "#{\"t_start\": 1765800000.5, \"env_id\": \"CartPole-v1\"}\nr,l,t,is_success\n";
        std::fs::write(
            &path,
            format!("{head}12.0,12,0.01,False\n30.0,30,0.02,True\n9.0,"),
        )
        .unwrap();
        let mut tags = Tags::new();
        let mut m = MonitorFile::new(&path);
        assert_eq!(m.poll(&mut tags), Poll::Read);
        assert_eq!(m.env_id.as_deref(), Some("CartPole-v1"));
        assert_eq!(
            tags["episode/return"].points(),
            [(12.0, 12.0), (42.0, 30.0)]
        );
        assert_eq!(
            tags["episode/is_success"].points(),
            [(12.0, 0.0), (42.0, 1.0)]
        );
        assert_eq!(m.poll(&mut tags), Poll::Idle, "the torn line waits");
        let mut more = std::fs::read_to_string(&path).unwrap();
        more.push_str("9,0.03,False\nnot,a,row\n");
        std::fs::write(&path, &more).unwrap();
        assert_eq!(m.poll(&mut tags), Poll::Read);
        assert_eq!(tags["episode/length"].last(), Some((51.0, 9.0)));
        assert_eq!((m.episodes, m.bad_lines), (3, 1));
        std::fs::write(&path, head).unwrap();
        assert_eq!(
            m.poll(&mut tags),
            Poll::Rewritten,
            "a new run over the file starts again"
        );
        assert!(is_monitor_file("monitor.csv") && is_monitor_file("3.monitor.csv"));
        assert!(!is_monitor_file("metrics.csv"));
        let _ = std::fs::remove_dir_all(&dir);
    }
}
