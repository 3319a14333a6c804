//! The view over many runs (a sweep, or several folders): a table of runs with their status,
//! episode and recent mean return, and an overlay of their curves; enter opens one run's
//! panels, esc comes back. State changes are plain functions, drawn by `draw`.

use std::path::{Path, PathBuf};

use ratatui::Frame;
use ratatui::crossterm::event::{KeyCode, KeyEvent};
use ratatui::layout::{Constraint, Layout};
use ratatui::style::{Color, Modifier, Style};
use ratatui::symbols::Marker;
use ratatui::text::Line;
use ratatui::widgets::{Axis, Chart, Dataset, GraphType, Paragraph, Row, Table};

use super::follow::{Follower, Status};
use crate::plot::smooth;
use crate::tui::app::{App, Msg, update};
use crate::tui::widgets::{panel, short};

/// Points each run's curve is thinned to on screen.
const CURVE_POINTS: usize = 160;
/// The colours of runs' curves and rows, in turn (the log screen's too).
pub const COLORS: [Color; 8] = [
    Color::Cyan,
    Color::Yellow,
    Color::Green,
    Color::Magenta,
    Color::LightRed,
    Color::LightBlue,
    Color::White,
    Color::LightGreen,
];

/// One run of the view.
#[derive(Debug)]
pub struct Entry {
    /// The grid point (or the folder's name), and its colour group.
    pub label: String,
    pub group: usize,
    pub seed: Option<u64>,
    pub follower: Follower,
    /// The smoothed, thinned curve, redone only when rows arrive (not on every frame).
    pub curve: Vec<(f64, f64)>,
}

#[derive(Debug)]
pub struct SweepWatch {
    pub title: String,
    /// The sweep folder, shown in the header where the counts leave room for it (shortened in
    /// the middle, or left out, before anything else is).
    pub path: Option<String>,
    pub entries: Vec<Entry>,
    pub selected: usize,
    /// The run whose panels are shown, fed by its own follower.
    pub open: Option<(Follower, App)>,
    pub status: String,
    pub quitting: bool,
    /// Set by whoever runs the sweep in this process, once it has finished.
    pub sweep_done: Option<String>,
}

impl SweepWatch {
    /// The runs of a sweep folder (all of them, or its shard's), in grid order.
    pub fn of_sweep(dir: &Path) -> anyhow::Result<SweepWatch> {
        let manifest = crate::sweep::Manifest::read(dir)?;
        let points = manifest.sweep.points();
        let entries = manifest
            .runs()
            .into_iter()
            .map(|r| Entry {
                label: short_label(&manifest.sweep.point_label(&points[r.point])),
                group: r.point,
                seed: Some(r.seed),
                follower: Follower::new(&dir.join(&r.dir)),
                curve: Vec::new(),
            })
            .collect();
        let mut w = SweepWatch::new(format!("sweep {}", manifest.sweep.name), entries);
        w.path = Some(dir.display().to_string());
        Ok(w)
    }

    /// Run folders given one by one (a sweep folder among them adds all its runs).
    pub fn of_dirs(dirs: &[PathBuf]) -> anyhow::Result<SweepWatch> {
        let mut entries = Vec::new();
        for d in dirs {
            if crate::sweep::is_sweep_dir(d) {
                let base = entries.len();
                for mut e in SweepWatch::of_sweep(d)?.entries {
                    e.group += base;
                    entries.push(e);
                }
            } else {
                let group = entries.len();
                entries.push(Entry {
                    label: d.display().to_string(),
                    group,
                    seed: None,
                    follower: Follower::new(d),
                    curve: Vec::new(),
                });
            }
        }
        Ok(SweepWatch::new(format!("{} folders", dirs.len()), entries))
    }

    fn new(title: String, entries: Vec<Entry>) -> SweepWatch {
        SweepWatch {
            title,
            path: None,
            entries,
            selected: 0,
            open: None,
            status: "↑↓ select · enter open a run · esc back · q leave (the runs go on)".into(),
            quitting: false,
            sweep_done: None,
        }
    }

    /// Reads what every run has written since the last poll.
    pub fn poll(&mut self) {
        for e in &mut self.entries {
            let before = e.follower.rows().len();
            if let Err(err) = e.follower.poll() {
                self.status = format!("{}: {err:#}", e.follower.dir().display());
            }
            if e.follower.rows().len() != before {
                e.curve = curve(e.follower.rows());
            }
        }
        if let Some((f, app)) = &mut self.open {
            match f.poll() {
                Ok(events) => {
                    for ev in events {
                        update(app, Msg::Worker(ev));
                    }
                }
                Err(err) => app.status = format!("{err:#}"),
            }
        }
    }

    /// How many runs have finished, are running, and wait.
    pub fn counts(&self) -> (usize, usize, usize) {
        let n = |s| {
            self.entries
                .iter()
                .filter(|e| e.follower.status() == s)
                .count()
        };
        (n(Status::Done), n(Status::Running), n(Status::Waiting))
    }

    pub fn on_key(&mut self, key: KeyEvent) {
        if let Some((_, app)) = &mut self.open {
            if key.code == KeyCode::Esc && app.editing.is_none() {
                self.open = None;
                return;
            }
            update(app, Msg::Key(key));
            if app.quitting {
                self.open = None;
            }
            return;
        }
        match key.code {
            KeyCode::Up | KeyCode::Char('k') => {
                self.selected = self.selected.saturating_sub(1);
            }
            KeyCode::Down | KeyCode::Char('j') => {
                self.selected = (self.selected + 1).min(self.entries.len().saturating_sub(1));
            }
            KeyCode::Enter => {
                if let Some(e) = self.entries.get(self.selected) {
                    let mut follower = Follower::new(e.follower.dir());
                    let mut app = App::watching(format!(
                        "watching {} · esc back to the runs",
                        e.follower.dir().display()
                    ));
                    if let Ok(events) = follower.poll() {
                        for ev in events {
                            update(&mut app, Msg::Worker(ev));
                        }
                    }
                    self.open = Some((follower, app));
                }
            }
            KeyCode::Char('q') | KeyCode::Esc => self.quitting = true,
            KeyCode::Char('c')
                if key
                    .modifiers
                    .contains(ratatui::crossterm::event::KeyModifiers::CONTROL) =>
            {
                self.quitting = true
            }
            _ => {}
        }
    }

    pub fn tick(&mut self) {
        if let Some((_, app)) = &mut self.open {
            // Animation and smoothing go on; the commands a tick asks for go nowhere.
            let _ = update(app, Msg::Tick);
        }
    }
}

/// A sweep point's label as the table shows it: each varied key by its last part, the
/// schedules' and the discount's by their letter (`ε=0.1, α=0.5` for
/// `agent.epsilon=0.1, agent.alpha=0.5`); a run folder's path is kept as it is.
fn short_label(label: &str) -> String {
    if label.is_empty() {
        // A study of seeds alone: every run has the same setting.
        return "same".to_string();
    }
    if !label.contains('=') {
        return label.to_string();
    }
    label
        .split(", ")
        .map(|part| match part.split_once('=') {
            Some((key, value)) => {
                let name = key.rsplit('.').next().unwrap_or(key);
                let name = match name {
                    "epsilon" => "ε",
                    "alpha" => "α",
                    "gamma" => "γ",
                    other => other,
                };
                format!("{name}={value}")
            }
            None => part.to_string(),
        })
        .collect::<Vec<_>>()
        .join(", ")
}

fn status_text(e: &Entry) -> &'static str {
    match e.follower.status() {
        Status::Waiting => "waiting",
        Status::Running => "running",
        Status::Done => "done",
    }
}

/// A run's smoothed return curve, thinned for the screen.
fn curve(rows: &[crate::io::MetricsRow]) -> Vec<(f64, f64)> {
    if rows.is_empty() {
        return Vec::new();
    }
    // Within what a chart can draw before smoothing: ±1e308 returns would sum to infinity.
    let d = |v: f64| crate::tui::widgets::drawable(v).unwrap_or(0.0);
    let ys: Vec<f64> = rows.iter().map(|r| d(r.ret)).collect();
    let sm = smooth(&ys, rows.len().div_ceil(40).max(1));
    let step = rows.len().div_ceil(CURVE_POINTS).max(1);
    crate::tui::widgets::drawable_points(
        rows.iter()
            .zip(sm)
            .enumerate()
            .filter(|(i, _)| i % step == 0 || *i + 1 == rows.len())
            .map(|(_, (r, y))| (r.episode as f64, y)),
    )
}

/// The header line in `width` columns: the counts and the state are what a person reads it
/// for, so the folder's path gives way first (shortened in the middle, then left out), then the
/// sweep's name.
fn header_text(w: &SweepWatch, state: &str, width: usize) -> String {
    let counts = format!("{} runs · {state}", w.entries.len());
    let bare = format!(" rltui · {} · {counts}", w.title);
    let room = width.saturating_sub(bare.chars().count() + 3);
    match &w.path {
        Some(p) if room >= 12 => format!(
            " rltui · {} · {} · {counts}",
            w.title,
            crate::fmt::middle(p, room)
        ),
        _ if bare.chars().count() <= width => bare,
        _ => format!(" rltui · {counts}"),
    }
}

pub fn draw(f: &mut Frame, w: &SweepWatch) {
    if let Some((_, app)) = &w.open {
        crate::tui::ui::draw(f, app);
        return;
    }
    let area = f.area();
    let [head, body, foot] = Layout::vertical([
        Constraint::Length(1),
        Constraint::Min(6),
        Constraint::Length(1),
    ])
    .areas(area);
    let (done, running, waiting) = w.counts();
    let state = w
        .sweep_done
        .clone()
        .unwrap_or_else(|| format!("{done} done · {running} running · {waiting} waiting"));
    f.render_widget(
        Paragraph::new(Line::styled(
            header_text(w, &state, area.width as usize),
            Style::default().add_modifier(Modifier::BOLD),
        )),
        head,
    );
    // The table as wide as its columns need (a third to three fifths of the screen): the
    // varied values are what tells the runs apart, so they are never cut.
    let label_w = w
        .entries
        .iter()
        .map(|e| e.label.chars().count())
        .max()
        .unwrap_or(3)
        .max(3);
    let need = (2 + 3 + 1 + label_w + 1 + 4 + 1 + 7 + 1 + 7 + 1 + 7) as u16;
    let table_w = need.clamp(body.width / 3, body.width * 3 / 5);
    let [table_area, chart_area] =
        Layout::horizontal([Constraint::Length(table_w), Constraint::Min(10)]).areas(body);
    let visible = table_area.height.saturating_sub(3) as usize;
    let first = (w.selected + 1).saturating_sub(visible.max(1));
    let rows: Vec<Row> = w
        .entries
        .iter()
        .enumerate()
        .skip(first)
        .take(visible.max(1))
        .map(|(i, e)| {
            let last = e.follower.rows().last();
            let style = if i == w.selected {
                Style::default().fg(Color::Black).bg(Color::Yellow)
            } else {
                Style::default().fg(COLORS[e.group % COLORS.len()])
            };
            Row::new(vec![
                format!("{i}"),
                e.label.clone(),
                e.seed.map(|s| s.to_string()).unwrap_or_default(),
                status_text(e).to_string(),
                last.map(|r| crate::fmt::count(r.episode))
                    .unwrap_or_default(),
                e.follower
                    .recent_mean()
                    .map(|m| crate::fmt::value(m.0))
                    .unwrap_or_default(),
            ])
            .style(style)
        })
        .collect();
    let table = Table::new(
        rows,
        [
            Constraint::Length(3),
            Constraint::Min(label_w as u16),
            Constraint::Length(4),
            Constraint::Length(7),
            Constraint::Length(7),
            Constraint::Length(7),
        ],
    )
    .header(
        Row::new(vec!["#", "run", "seed", "status", "episode", "mean100"])
            .style(Style::default().add_modifier(Modifier::BOLD)),
    )
    .block(panel(" runs ".into()));
    f.render_widget(table, table_area);

    let (mut x1, mut y0, mut y1) = (1.0f64, f64::INFINITY, f64::NEG_INFINITY);
    for e in &w.entries {
        for &(x, y) in &e.curve {
            x1 = x1.max(x);
            y0 = y0.min(y);
            y1 = y1.max(y);
        }
    }
    if !y0.is_finite() {
        (y0, y1) = (0.0, 1.0);
    } else if y1 - y0 < 1e-9 {
        (y0, y1) = (y0 - 1.0, y1 + 1.0);
    }
    let [y0, y1] = crate::tui::widgets::drawable_bounds(y0, y1);
    let mut named = std::collections::HashSet::new();
    let datasets: Vec<Dataset> = w
        .entries
        .iter()
        .map(|e| {
            let mut d = Dataset::default()
                .marker(Marker::Braille)
                .graph_type(GraphType::Line)
                .style(Style::default().fg(COLORS[e.group % COLORS.len()]))
                .data(&e.curve);
            if named.insert(e.group) {
                d = d.name(e.label.clone());
            }
            d
        })
        .collect();
    let chart = Chart::new(datasets)
        .block(panel(" return · smoothed, one line per run ".into()))
        .x_axis(Axis::default().bounds([0.0, x1]).labels(vec![
            Line::from("0"),
            Line::from(crate::fmt::count(x1.round() as u64)),
        ]))
        .y_axis(
            Axis::default()
                .bounds([y0, y1])
                .labels(vec![Line::from(short(y0)), Line::from(short(y1))]),
        );
    f.render_widget(chart, chart_area);
    f.render_widget(
        Paragraph::new(Line::styled(
            format!(" {}", w.status),
            Style::default().fg(Color::Gray),
        )),
        foot,
    );
}

#[cfg(test)]
mod label_tests {
    #[test]
    fn varied_keys_are_named_short() {
        assert_eq!(super::short_label("agent.epsilon=0.1"), "ε=0.1");
        assert_eq!(
            super::short_label("agent.alpha=0.5, train.episodes=300"),
            "α=0.5, episodes=300"
        );
        assert_eq!(super::short_label("runs/a"), "runs/a");
    }
}
