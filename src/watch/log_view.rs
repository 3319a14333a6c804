//! `rltui watch` over logs other programs write (TensorBoard event files, Stable-Baselines3
//! monitor files, and rltui runs beside them): the state of the screen and the keys that
//! change it, as plain functions; `log_draw` draws it.
//!
//! One run shows the chosen tag's chart (raw and smoothed, as TensorBoard does) and a panel
//! of every tag with its last value and a sparkline; ↑↓ choose the tag. Several runs show a
//! table of runs and the chosen tag of each overlaid; ←→ choose the tag, enter opens a run.

use std::cell::Cell;
use std::collections::HashMap;
use std::path::PathBuf;
use std::time::{Duration, Instant, SystemTime};

use ratatui::crossterm::event::{KeyCode, KeyEvent, KeyModifiers};

use super::discover::{self, Found};
use super::log_run::{Freshness, LogRun};
use super::series::{ema, return_tag, step_smoothing, thin};

/// Points a curve is cut to for the screen (two braille dots a column on a wide terminal).
const CURVE_POINTS: usize = 400;

/// How long one poll may read before the screen is drawn again: a folder of thousands of
/// event files is read over several polls, the screen answering keys all along.
pub const POLL_BUDGET: Duration = Duration::from_millis(40);
/// The folders are walked again for new runs and files at most this often.
const WALK_EVERY: Duration = Duration::from_secs(2);
/// A run not written to for this long is marked stale (PyTorch's `SummaryWriter` flushes
/// every two minutes by default, so less would mark its live runs stale).
pub const STALE_AFTER: Duration = Duration::from_secs(180);

#[derive(Debug)]
pub struct LogWatch {
    pub roots: Vec<PathBuf>,
    pub runs: Vec<LogRun>,
    /// The run selected in the table.
    pub selected: usize,
    /// The run shown alone after enter (one run is always shown alone).
    pub open: Option<usize>,
    /// What is charted.
    pub chosen: Option<Chosen>,
    /// TensorBoard's smoothing weight (`,` and `.`).
    pub smoothing: f64,
    pub stale_after: Duration,
    pub status: String,
    pub quitting: bool,
    /// The last walk stopped at its entry limit.
    pub truncated: bool,
    /// Runs with more to read than the last poll's budget allowed.
    pub reading: usize,
    next_walk: Option<Instant>,
    cursor: usize,
    /// The charted curves, `(raw, smoothed)`, of the runs in view, by run path: made again
    /// only when a run's tags, the tag or the smoothing change, not on every frame.
    pub curves: HashMap<PathBuf, Curve>,
    /// The first row and the rows the table showed when last drawn.
    pub view: Cell<(usize, usize)>,
    /// Something shown changed since the last drawing; and when that was (the ages of runs
    /// move on, so the screen is drawn again at least every second).
    changed: Cell<bool>,
    drawn: Cell<Option<Instant>>,
}

/// What the chart shows of each run.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Chosen {
    /// Each run's own episode return, under whatever name its writer gives it (CleanRL's
    /// `charts/episodic_return`, SB3's `rollout/ep_rew_mean`, a monitor's `r`), so runs of
    /// different programs overlay.
    Return,
    Tag(String),
}

impl Chosen {
    /// The tag of `run` this is.
    pub fn of<'a>(&'a self, run: &'a LogRun) -> Option<&'a String> {
        match self {
            Chosen::Return => return_tag(run.tags.keys()),
            Chosen::Tag(t) => run.tags.contains_key(t).then_some(t),
        }
    }

    pub fn label(&self) -> &str {
        match self {
            Chosen::Return => "return",
            Chosen::Tag(t) => t,
        }
    }
}

/// One run's charted tag, raw and smoothed, thinned for the screen.
#[derive(Debug, Default)]
pub struct Curve {
    key: (u64, String, u64),
    made: bool,
    pub raw: Vec<(f64, f64)>,
    pub smooth: Vec<(f64, f64)>,
}

impl LogWatch {
    pub fn new(roots: &[PathBuf], stale_after: Duration) -> LogWatch {
        LogWatch {
            roots: roots.to_vec(),
            runs: Vec::new(),
            selected: 0,
            open: None,
            chosen: None,
            smoothing: 0.6,
            stale_after,
            status: String::new(),
            quitting: false,
            truncated: false,
            reading: 0,
            next_walk: None,
            cursor: 0,
            curves: HashMap::new(),
            view: Cell::new((0, 40)),
            changed: Cell::new(true),
            drawn: Cell::new(None),
        }
    }

    /// Whether the screen must be drawn again: something changed, or a second went by.
    pub fn stale_drawing(&self) -> bool {
        self.changed.get()
            || self
                .drawn
                .get()
                .is_none_or(|t| t.elapsed() >= Duration::from_secs(1))
    }

    /// Called by the drawing: what is on screen is now up to date.
    pub fn drawn(&self) {
        self.drawn.set(Some(Instant::now()));
        self.changed.set(false);
    }

    /// The runs whose curves the screen draws: the one shown, or the table's rows in view.
    pub fn in_view(&self) -> std::ops::Range<usize> {
        if let Some(i) = self.shown() {
            return i..i + 1;
        }
        let (first, rows) = self.view.get();
        let first = first.min(self.runs.len());
        first..(first + rows.max(1)).min(self.runs.len())
    }

    /// Makes the curves of the runs in view that are out of date.
    pub fn refresh(&mut self) {
        let Some(chosen) = self.chosen.clone() else {
            self.curves.clear();
            return;
        };
        let range = self.in_view();
        let keep: Vec<PathBuf> = self.runs[range.clone()]
            .iter()
            .map(|r| r.path.clone())
            .collect();
        self.curves.retain(|p, _| keep.contains(p));
        for run in &self.runs[range] {
            let tag = chosen.of(run);
            let key = (
                run.version,
                tag.cloned().unwrap_or_default(),
                self.smoothing.to_bits(),
            );
            let curve = self.curves.entry(run.path.clone()).or_default();
            if curve.key == key && curve.made {
                continue;
            }
            let points = tag
                .and_then(|t| run.tags.get(t))
                .map(|s| s.view())
                .unwrap_or_default();
            let ys: Vec<f64> = points.iter().map(|p| p.1).collect();
            let smooth: Vec<(f64, f64)> = points
                .iter()
                .zip(ema(&ys, self.smoothing))
                .map(|(p, y)| (p.0, y))
                .collect();
            *curve = Curve {
                key,
                made: true,
                raw: thin(&points, CURVE_POINTS),
                smooth: thin(&smooth, CURVE_POINTS),
            };
        }
    }

    /// The run shown alone, if one is.
    pub fn shown(&self) -> Option<usize> {
        if self.runs.len() == 1 {
            Some(0)
        } else {
            self.open.filter(|&i| i < self.runs.len())
        }
    }

    /// Finds new runs and files (at most every [`WALK_EVERY`]), then reads what the runs
    /// gained for at most [`POLL_BUDGET`], going on next time where it stopped.
    pub fn poll(&mut self) {
        let now = Instant::now();
        if self.next_walk.is_none_or(|t| now >= t) {
            let walk = discover::walk(&self.roots);
            self.take(&walk.runs);
            self.truncated = walk.truncated;
            // A walk of a huge tree is done less often, so it never takes the screen's time.
            self.next_walk = Some(Instant::now() + WALK_EVERY.max(now.elapsed() * 20));
        }
        let deadline = Instant::now() + POLL_BUDGET;
        let n = self.runs.len();
        let mut reading = 0;
        for k in 0..n {
            let i = (self.cursor + k) % n;
            if Instant::now() >= deadline {
                self.cursor = i;
                reading += n - k;
                break;
            }
            let version = self.runs[i].version;
            if self.runs[i].poll() {
                reading += 1;
            }
            if self.runs[i].version != version {
                self.changed.set(true);
            }
        }
        if self.reading != reading {
            self.changed.set(true);
        }
        self.reading = reading;
        let known = self
            .chosen
            .as_ref()
            .is_some_and(|c| self.runs.iter().any(|r| c.of(r).is_some()));
        if !known {
            // Each run's return where any has one, else the first tag there is.
            let any_return = self
                .runs
                .iter()
                .any(|r| return_tag(r.tags.keys()).is_some());
            self.chosen = if any_return {
                Some(Chosen::Return)
            } else {
                self.all_tags().into_iter().next().map(Chosen::Tag)
            };
        }
        self.refresh();
    }

    /// Adds the runs a walk found that are not followed yet (kept in name order, the
    /// selection staying on its run), and new files of runs that are.
    fn take(&mut self, found: &[Found]) {
        let selected = self.runs.get(self.selected).map(|r| r.path.clone());
        let open = self
            .open
            .and_then(|i| self.runs.get(i))
            .map(|r| r.path.clone());
        let mut added = false;
        // By path: a walk of thousands of runs matches them in one pass, not one per run.
        let index: HashMap<PathBuf, usize> = self
            .runs
            .iter()
            .enumerate()
            .map(|(i, r)| (r.path.clone(), i))
            .collect();
        for f in found {
            match index.get(f.path()) {
                Some(&i) => self.runs[i].add_files(f),
                None => {
                    self.runs
                        .push(LogRun::new(discover::run_name(f, &self.roots), f));
                    added = true;
                    self.changed.set(true);
                }
            }
        }
        if added {
            self.runs.sort_by(|a, b| a.name.cmp(&b.name));
            let at = |p: &Option<PathBuf>| {
                p.as_ref()
                    .and_then(|p| self.runs.iter().position(|r| &r.path == p))
            };
            self.selected = at(&selected).unwrap_or(0);
            self.open = at(&open);
        }
    }

    /// Every tag of every run, sorted.
    pub fn all_tags(&self) -> Vec<String> {
        let mut all: Vec<String> = self
            .runs
            .iter()
            .flat_map(|r| r.tags.keys().cloned())
            .collect();
        all.sort();
        all.dedup();
        all
    }

    /// The choice one step on from `at` among `choices`.
    fn step_choice(&mut self, choices: Vec<Chosen>, at: Option<usize>, forward: bool) {
        let n = choices.len();
        if n == 0 {
            return;
        }
        let next = match (at, forward) {
            (None, _) => 0,
            (Some(i), true) => (i + 1) % n,
            (Some(i), false) => (i + n - 1) % n,
        };
        self.chosen = choices.into_iter().nth(next);
    }

    /// One run's tags: the next or the one before the tag shown.
    fn next_tag_of(&mut self, run: usize, forward: bool) {
        let run = &self.runs[run];
        let shown = self.chosen.as_ref().and_then(|c| c.of(run)).cloned();
        let tags: Vec<Chosen> = run.tags.keys().cloned().map(Chosen::Tag).collect();
        let at = shown.and_then(|t| tags.iter().position(|c| *c == Chosen::Tag(t.clone())));
        self.step_choice(tags, at, forward);
    }

    /// Every run's tags, with each run's return first: the next or the one before.
    fn next_tag(&mut self, forward: bool) {
        let mut choices = vec![Chosen::Return];
        choices.extend(self.all_tags().into_iter().map(Chosen::Tag));
        let at = self
            .chosen
            .as_ref()
            .and_then(|c| choices.iter().position(|x| x == c));
        self.step_choice(choices, at, forward);
    }

    pub fn on_key(&mut self, key: KeyEvent) {
        self.keys(key);
        self.refresh();
        self.changed.set(true);
    }

    fn keys(&mut self, key: KeyEvent) {
        let ctrl_c =
            key.code == KeyCode::Char('c') && key.modifiers.contains(KeyModifiers::CONTROL);
        if ctrl_c || key.code == KeyCode::Char('q') {
            self.quitting = true;
            return;
        }
        match key.code {
            KeyCode::Char(',') => self.smooth(false),
            KeyCode::Char('.') => self.smooth(true),
            _ => {}
        }
        if let Some(i) = self.shown() {
            // One run: ↑↓ (and ←→, tab) walk its tags.
            match key.code {
                KeyCode::Up
                | KeyCode::Char('k')
                | KeyCode::Left
                | KeyCode::Char('h')
                | KeyCode::BackTab => self.next_tag_of(i, false),
                KeyCode::Down
                | KeyCode::Char('j')
                | KeyCode::Right
                | KeyCode::Char('l')
                | KeyCode::Tab => self.next_tag_of(i, true),
                KeyCode::Esc if self.runs.len() > 1 => self.open = None,
                KeyCode::Esc => self.quitting = true,
                _ => {}
            }
            return;
        }
        match key.code {
            KeyCode::Up | KeyCode::Char('k') => self.selected = self.selected.saturating_sub(1),
            KeyCode::Down | KeyCode::Char('j') => {
                self.selected = (self.selected + 1).min(self.runs.len().saturating_sub(1))
            }
            KeyCode::Home => self.selected = 0,
            KeyCode::End => self.selected = self.runs.len().saturating_sub(1),
            KeyCode::PageUp => self.selected = self.selected.saturating_sub(10),
            KeyCode::PageDown => {
                self.selected = (self.selected + 10).min(self.runs.len().saturating_sub(1))
            }
            KeyCode::Left | KeyCode::Char('h') | KeyCode::BackTab => self.next_tag(false),
            KeyCode::Right | KeyCode::Char('l') | KeyCode::Tab => self.next_tag(true),
            KeyCode::Enter if self.selected < self.runs.len() => {
                let run = &self.runs[self.selected];
                // A run without the tag charted opens on its return, else its first tag.
                if self.chosen.as_ref().and_then(|c| c.of(run)).is_none() {
                    self.chosen = match return_tag(run.tags.keys()) {
                        Some(_) => Some(Chosen::Return),
                        None => run.tags.keys().next().cloned().map(Chosen::Tag),
                    }
                    .or(self.chosen.take());
                }
                self.open = Some(self.selected);
            }
            KeyCode::Esc => self.quitting = true,
            _ => {}
        }
    }

    fn smooth(&mut self, up: bool) {
        self.smoothing = step_smoothing(self.smoothing, up);
        self.status = format!("smoothing {}", self.smoothing);
    }

    /// A run's state in a word or two, for the table and the header.
    pub fn freshness(&self, run: &LogRun, now: SystemTime) -> Freshness {
        run.freshness(now, self.stale_after)
    }
}

/// `Freshness` as the screen says it.
pub fn freshness_text(f: Freshness) -> String {
    match f {
        Freshness::Waiting => "waiting".into(),
        Freshness::Live => "live".into(),
        Freshness::Done => "done".into(),
        Freshness::Stale(d) => {
            let s = d.as_secs();
            match s {
                0..60 => format!("stale {s}s"),
                60..3600 => format!("stale {}m", s / 60),
                3600..86400 => format!("stale {}h", s / 3600),
                _ => format!("stale {}d", s / 86400),
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::io::tf_event::{Event, Value, encode};
    use crate::io::tfrecord::push_record;

    fn write_run(dir: &std::path::Path, tags: &[(&str, f32)], steps: i64) {
        std::fs::create_dir_all(dir).unwrap();
        let mut bytes = Vec::new();
        for step in 0..steps {
            push_record(
                &mut bytes,
                &encode(&Event {
                    wall_time: 1.0,
                    step,
                    file_version: None,
                    values: tags
                        .iter()
                        .map(|(t, v)| (t.to_string(), Value::Scalar(f64::from(*v * step as f32))))
                        .collect(),
                }),
            );
        }
        std::fs::write(dir.join("events.out.tfevents.1.host"), bytes).unwrap();
    }

    fn key(c: KeyCode) -> KeyEvent {
        KeyEvent::from(c)
    }

    #[test]
    fn keys_choose_runs_tags_and_smoothing() {
        let root = std::env::temp_dir().join(format!("rltui-logview-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&root);
        write_run(
            &root.join("a"),
            &[("charts/episodic_return", 1.0), ("losses/td_loss", 0.5)],
            5,
        );
        write_run(
            &root.join("b"),
            &[("charts/episodic_return", 2.0), ("charts/epsilon", 0.1)],
            3,
        );
        let mut w = LogWatch::new(std::slice::from_ref(&root), STALE_AFTER);
        w.poll();
        assert_eq!(w.runs.len(), 2);
        let tag = |w: &LogWatch| w.chosen.as_ref().map(|c| c.label().to_string());
        assert_eq!(w.chosen, Some(Chosen::Return), "each run's return first");
        assert_eq!(w.shown(), None, "two runs: the table");
        w.on_key(key(KeyCode::Right));
        assert_eq!(tag(&w).as_deref(), Some("charts/episodic_return"));
        w.on_key(key(KeyCode::Right));
        assert_eq!(tag(&w).as_deref(), Some("charts/epsilon"));
        w.on_key(key(KeyCode::Left));
        w.on_key(key(KeyCode::Left));
        w.on_key(key(KeyCode::Left));
        assert_eq!(tag(&w).as_deref(), Some("losses/td_loss"), "round the end");
        w.on_key(key(KeyCode::Down));
        w.on_key(key(KeyCode::Enter));
        assert_eq!(w.shown(), Some(1));
        assert_eq!(w.runs[1].name, "b");
        assert_eq!(
            tag(&w).as_deref(),
            Some("return"),
            "b has no td_loss: it opens on its return"
        );
        w.on_key(key(KeyCode::Down));
        assert_eq!(tag(&w).as_deref(), Some("charts/epsilon"), "b's tags only");
        w.on_key(key(KeyCode::Down));
        assert_eq!(tag(&w).as_deref(), Some("charts/episodic_return"));
        w.on_key(key(KeyCode::Char('.')));
        assert_eq!(w.smoothing, 0.7);
        w.on_key(key(KeyCode::Esc));
        assert_eq!(
            (w.shown(), w.quitting),
            (None, false),
            "esc goes back to the table"
        );
        // A run started later is found by the next walk, and the selection stays on b.
        write_run(&root.join("0first"), &[("charts/episodic_return", 3.0)], 2);
        w.next_walk = None;
        w.poll();
        assert_eq!(w.runs.len(), 3);
        assert_eq!(w.runs[w.selected].name, "b");
        w.on_key(key(KeyCode::Esc));
        assert!(w.quitting);
        let _ = std::fs::remove_dir_all(&root);
    }
}
