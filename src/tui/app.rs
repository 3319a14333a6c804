//! The screen's state and how every key, worker event and tick changes it: plain data and one
//! `update` function, so tests drive the whole interface without a terminal.

use std::collections::VecDeque;
use std::sync::Arc;

use ratatui::crossterm::event::{KeyCode, KeyEvent};

use super::history::History;
use super::keymap::{Action, action};
use crate::agent::QTable;
use crate::env::View;
use crate::train::{Budget, Command, Event, Param, Progress, RunInfo, RunState, Summary};

/// Ticks per second of the render loop.
pub const TICKS_PER_S: u64 = 30;
/// Table snapshots are asked for this often (in ticks).
const SNAPSHOT_EVERY: u64 = 10;
/// A new greedy episode is asked for this long after the last one ended (in ticks).
const REPLAY_EVERY: u64 = 2 * TICKS_PER_S;
/// The sparkline keeps this many recent progress chunks.
const RECENT: usize = 240;
/// Animation speeds, frames per second.
pub const SPEEDS: [u64; 6] = [2, 5, 10, 15, 30, 60];

/// What a message to the app can be.
#[derive(Debug)]
pub enum Msg {
    Key(KeyEvent),
    Worker(Event),
    Tick,
}

/// What the Q-table panel shows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum HeatMode {
    /// max over actions of Q.
    Value,
    /// The greedy action.
    Greedy,
}

/// The panel's list before the run has said what its agent takes.
const DEFAULT_PARAMS: [Param; 3] = [Param::Alpha, Param::Gamma, Param::Epsilon];

/// One line of the parameter panel, ready to draw.
#[derive(Clone, Debug, PartialEq)]
pub struct PanelRow {
    pub label: String,
    pub value: String,
    pub note: String,
}

#[derive(Debug)]
pub struct App {
    pub info: Option<RunInfo>,
    pub progress: Option<Progress>,
    pub history: History,
    pub recent: VecDeque<f64>,
    /// Episodes at which a parameter changed, with what changed.
    pub markers: Vec<(u64, String)>,
    pub q: Option<Arc<QTable>>,
    pub heat_mode: HeatMode,
    /// Which dimensions (or passenger/destination, or flag set) the table view holds.
    pub view_a: usize,
    pub view_b: usize,
    pub frames: Vec<View>,
    pub frame: usize,
    pub speed: usize,
    pub selected: usize,
    pub editing: Option<String>,
    pub status: String,
    pub help: bool,
    pub smoothing: f64,
    pub quitting: bool,
    pub finished: Option<Summary>,
    pub failed: Option<String>,
    pub ticks: u64,
    frame_clock: u64,
    replay_pending: bool,
    idle_since: u64,
    export_next: usize,
    /// Following a run another process trains (`rltui watch`): nothing here steers it.
    pub watching: bool,
}

impl Default for App {
    fn default() -> Self {
        App {
            info: None,
            progress: None,
            history: History::new(512, 1),
            recent: VecDeque::with_capacity(RECENT),
            markers: Vec::new(),
            q: None,
            heat_mode: HeatMode::Value,
            view_a: 0,
            view_b: 1,
            frames: Vec::new(),
            frame: 0,
            speed: 3,
            selected: 0,
            editing: None,
            status: "space pause · ↑↓ select · ←→ change · s save · ? help · q quit".into(),
            help: false,
            smoothing: 0.6,
            quitting: false,
            finished: None,
            failed: None,
            ticks: 0,
            frame_clock: 0,
            replay_pending: false,
            idle_since: 0,
            export_next: 0,
            watching: false,
        }
    }
}

impl App {
    /// An app over a run another process trains: it draws, it does not steer.
    pub fn watching(status: String) -> App {
        App {
            watching: true,
            status,
            ..App::default()
        }
    }

    pub fn state(&self) -> RunState {
        if self.finished.is_some() || self.failed.is_some() {
            RunState::Done
        } else {
            self.progress
                .as_ref()
                .map_or(RunState::Running, |p| p.state)
        }
    }

    /// The frame the animation shows now.
    pub fn current_frame(&self) -> Option<&View> {
        self.frames
            .get(self.frame.min(self.frames.len().saturating_sub(1)))
    }

    /// Whether the loop can end: the worker has finished after a quit (or on its own).
    pub fn should_exit(&self) -> bool {
        self.quitting && (self.watching || self.finished.is_some() || self.failed.is_some())
    }

    /// The panel's lines: the run's parameters (`None` is the budget, always last).
    fn slots(&self) -> Vec<Option<Param>> {
        let mut slots: Vec<Option<Param>> = match &self.info {
            Some(info) => info.params.iter().map(|s| Some(s.param)).collect(),
            None => DEFAULT_PARAMS.iter().copied().map(Some).collect(),
        };
        slots.push(None);
        slots
    }

    /// How many lines the parameter panel has.
    pub fn panel_len(&self) -> usize {
        self.slots().len()
    }

    fn slot(&self, i: usize) -> Option<Param> {
        self.slots().get(i).copied().flatten()
    }

    fn label(&self, i: usize) -> String {
        match self.slot(i) {
            Some(p) => self
                .info
                .as_ref()
                .and_then(|info| info.params.iter().find(|s| s.param == p))
                .map_or(p.name(), |s| s.label)
                .to_string(),
            None => "budget".into(),
        }
    }

    /// What the parameter panel shows, line by line.
    pub fn panel_rows(&self) -> Vec<PanelRow> {
        (0..self.panel_len())
            .map(|i| {
                let param = self.slot(i);
                let value = match (param, self.progress.as_ref()) {
                    (_, None) => String::new(),
                    (None, Some(p)) => match p.budget {
                        Budget::Episodes(n) => format!("{n} episodes"),
                        Budget::Steps(n) => format!("{n} steps"),
                        Budget::None => "-".into(),
                    },
                    (Some(param), Some(p)) => match p.value(param) {
                        Some(v) if param.is_whole() => format!("{v:.0}"),
                        Some(v) => format!("{v:.4}"),
                        None => "-".into(),
                    },
                };
                let note = param
                    .and_then(|p| self.info.as_ref()?.params.iter().find(|s| s.param == p))
                    .map(|s| s.note.clone())
                    .unwrap_or_default();
                PanelRow {
                    label: self.label(i),
                    value,
                    note,
                }
            })
            .collect()
    }

    fn param_value(&self, i: usize) -> Option<f64> {
        let p = self.progress.as_ref()?;
        match self.slot(i) {
            Some(param) => p.value(param),
            None => Some(match p.budget {
                Budget::Episodes(n) | Budget::Steps(n) => n as f64,
                Budget::None => 0.0,
            }),
        }
    }

    fn set(&mut self, i: usize, value: f64) -> Vec<Command> {
        let Some(param) = self.slot(i) else {
            let Some(current) = self.param_value(i) else {
                return vec![];
            };
            let more = (value - current).round();
            if more <= 0.0 {
                self.status = "the budget can only grow".into();
                return vec![];
            }
            self.status = format!("budget +{more} from the next look at the commands");
            return vec![Command::ExtendBudget(more as u64)];
        };
        let label = self.label(i);
        let (lo, hi) = param.range();
        if !value.is_finite() || value < lo || value > hi {
            self.status = format!("{label} must be in [{lo}, {hi}]");
            return vec![];
        }
        if param.is_whole() && value.fract() != 0.0 {
            self.status = format!("{label} must be a whole number");
            return vec![];
        }
        self.status = format!("{label} → {value} from the next episode");
        vec![Command::Set(param, value)]
    }

    /// Whether the worker still listens; says why not in the status line.
    fn worker_listens(&mut self) -> bool {
        let lingers = self.info.as_ref().is_some_and(|i| i.lingers) && self.failed.is_none();
        if self.state() == RunState::Done && !lingers {
            self.status =
                "the run has finished; start it again with a larger --episodes to train longer"
                    .into();
            return false;
        }
        true
    }

    fn step_param(&mut self, up: bool) -> Vec<Command> {
        if !self.worker_listens() {
            return vec![];
        }
        let Some(v) = self.param_value(self.selected) else {
            return vec![];
        };
        let next = match self.slot(self.selected) {
            Some(Param::Gamma) => (v + if up { 0.01 } else { -0.01 }).clamp(0.0, 1.0),
            None => {
                if !up {
                    self.status = "the budget can only grow".into();
                    return vec![];
                }
                v + (v / 10.0).max(1.0).round()
            }
            // Minibatches go by powers of two.
            Some(Param::Batch) => {
                if up {
                    v * 2.0
                } else {
                    (v / 2.0).floor().max(1.0)
                }
            }
            Some(Param::TargetEvery) => {
                if up {
                    (v * 1.25).round().max(v + 1.0)
                } else {
                    (v / 1.25).round().min(v - 1.0).max(1.0)
                }
            }
            Some(param) => {
                let (lo, hi) = param.range();
                let x = if up {
                    if v <= 0.0 { 0.01 } else { v * 1.25 }
                } else {
                    v / 1.25
                };
                ((x * 1e6).round() / 1e6).clamp(lo.max(0.0), hi)
            }
        };
        self.set(self.selected, next)
    }

    fn on_event(&mut self, e: Event) -> Vec<Command> {
        match e {
            Event::Started(info) => {
                // The second dimension, or Taxi's destination G.
                self.view_b = 1;
                self.info = Some(*info);
                self.selected = self.selected.min(self.panel_len() - 1);
                return vec![Command::Snapshot, Command::Replay];
            }
            Event::History(windows) => {
                for w in &windows {
                    self.history
                        .push(w.episode, &w.chunk, w.epsilon, w.alpha, w.loss);
                    if self.recent.len() == RECENT {
                        self.recent.pop_front();
                    }
                    self.recent.push_back(w.chunk.mean());
                }
            }
            Event::Progress(p) => {
                if p.state != RunState::Done && self.finished.is_some() && !self.quitting {
                    // The budget grew after the run had finished: it trains on.
                    self.finished = None;
                }
                if p.chunk.episodes > 0 {
                    self.history
                        .push(p.episodes, &p.chunk, p.epsilon, p.alpha, p.loss);
                    if self.recent.len() == RECENT {
                        self.recent.pop_front();
                    }
                    self.recent.push_back(p.chunk.mean());
                }
                self.progress = Some(p);
            }
            Event::Snapshot(q) => self.q = Some(q),
            Event::Frames(frames) => {
                self.frames = frames;
                self.frame = 0;
                self.frame_clock = 0;
                self.replay_pending = false;
            }
            Event::Applied(c) => {
                if c.what.starts_with("set") || c.what.starts_with("extend") {
                    self.markers.push((c.episode, c.what.clone()));
                    self.status =
                        format!("{} {} → {} at episode {}", c.what, c.old, c.new, c.episode);
                }
            }
            Event::Evaluated(p) => {
                self.status = format!(
                    "evaluation at episode {}: mean return {:.2}, success {:.2}",
                    p.episode, p.result.mean_return, p.result.success_rate
                );
            }
            Event::Saved(path) => {
                self.status = if path.extension().is_some_and(|e| e == "npy") {
                    format!("saved {} and a checkpoint", path.display())
                } else {
                    format!("saved {}", path.display())
                }
            }
            Event::Log(line) => self.status = line,
            Event::Finished(s) => {
                let more = if self.info.as_ref().is_some_and(|i| i.lingers) {
                    " · → on the budget trains on"
                } else {
                    ""
                };
                self.status = format!(
                    "finished ({}) · summary in {}{more} · q to leave",
                    s.stopped, s.run_dir
                );
                self.finished = Some(*s);
            }
            Event::Failed(msg) => {
                self.status = format!("the run stopped: {msg}");
                self.failed = Some(msg);
            }
        }
        vec![]
    }

    fn on_edit_key(&mut self, key: KeyEvent) -> Vec<Command> {
        let Some(buf) = self.editing.as_mut() else {
            return vec![];
        };
        match key.code {
            KeyCode::Esc => {
                self.editing = None;
                self.status = "edit cancelled".into();
            }
            KeyCode::Enter => {
                let text = self.editing.take().unwrap_or_default();
                if !self.worker_listens() {
                    return vec![];
                }
                return match text.trim().parse::<f64>() {
                    Ok(v) => self.set(self.selected, v),
                    Err(_) => {
                        self.status = format!("`{text}` is not a number");
                        vec![]
                    }
                };
            }
            KeyCode::Backspace => {
                buf.pop();
            }
            KeyCode::Char(c)
                if (c.is_ascii_digit() || matches!(c, '.' | '-' | 'e' | 'E' | '+'))
                    && buf.len() < 24 =>
            {
                buf.push(c);
            }
            _ => {}
        }
        vec![]
    }

    fn on_key(&mut self, key: KeyEvent) -> Vec<Command> {
        if self.editing.is_some() {
            return self.on_edit_key(key);
        }
        let act = action(key);
        if self.help && act != Some(Action::Quit) {
            // Any key closes the help (and does only that).
            self.help = false;
            return vec![];
        }
        let Some(act) = act else {
            return vec![];
        };
        let steers = matches!(
            act,
            Action::TogglePause
                | Action::StepEpisode
                | Action::Increase
                | Action::Decrease
                | Action::Edit
                | Action::Save
                | Action::Export
                | Action::Replay
        );
        if self.watching && steers {
            self.status =
                "watching: another process trains this run, so keys that steer it do nothing here"
                    .into();
            return vec![];
        }
        match act {
            Action::TogglePause => match self.state() {
                RunState::Paused => {
                    self.status = "resumed".into();
                    vec![Command::Resume]
                }
                RunState::Running => {
                    self.status = "paused".into();
                    vec![Command::Pause]
                }
                RunState::Done => {
                    self.status =
                        "the run has finished: → on the budget trains on, q leaves".into();
                    vec![]
                }
            },
            Action::StepEpisode => {
                if self.state() == RunState::Paused {
                    vec![Command::StepEpisode]
                } else {
                    self.status = "n runs one episode while paused (space pauses)".into();
                    vec![]
                }
            }
            Action::SelectUp => {
                let n = self.panel_len();
                self.selected = (self.selected.min(n - 1) + n - 1) % n;
                vec![]
            }
            Action::SelectDown => {
                self.selected = (self.selected + 1) % self.panel_len();
                vec![]
            }
            Action::Increase => self.step_param(true),
            Action::Decrease => self.step_param(false),
            Action::Edit => {
                self.editing = Some(String::new());
                self.status = format!(
                    "type a value for {}, enter to apply, esc to cancel",
                    self.label(self.selected)
                );
                vec![]
            }
            Action::Save | Action::Export | Action::Replay if !self.worker_listens() => vec![],
            Action::Save => vec![Command::Save],
            Action::Export => {
                let format = ["npy", "csv", "json"][self.export_next % 3];
                self.export_next += 1;
                vec![Command::Export(format.to_string())]
            }
            Action::Replay => {
                self.replay_pending = true;
                vec![Command::Replay]
            }
            Action::Slower => {
                self.speed = self.speed.saturating_sub(1);
                self.status = format!("animation {} frames/s", SPEEDS[self.speed]);
                vec![]
            }
            Action::Faster => {
                self.speed = (self.speed + 1).min(SPEEDS.len() - 1);
                self.status = format!("animation {} frames/s", SPEEDS[self.speed]);
                vec![]
            }
            Action::CycleView => {
                self.heat_mode = match self.heat_mode {
                    HeatMode::Value => HeatMode::Greedy,
                    HeatMode::Greedy => HeatMode::Value,
                };
                vec![]
            }
            Action::NextA => {
                self.view_a += 1;
                vec![]
            }
            Action::NextB => {
                self.view_b += 1;
                vec![]
            }
            Action::SmoothLess => {
                self.smoothing = ((self.smoothing - 0.1) * 10.0).round() / 10.0;
                self.smoothing = self.smoothing.max(0.0);
                self.status = format!("smoothing {:.1}", self.smoothing);
                vec![]
            }
            Action::SmoothMore => {
                self.smoothing = (((self.smoothing + 0.1) * 10.0).round() / 10.0).min(0.9);
                self.status = format!("smoothing {:.1}", self.smoothing);
                vec![]
            }
            Action::Help => {
                self.help = true;
                vec![]
            }
            Action::Quit => {
                if self.quitting && self.state() != RunState::Done {
                    return vec![];
                }
                self.quitting = true;
                self.status = "finishing the run folder...".into();
                vec![Command::Quit]
            }
        }
    }

    fn on_tick(&mut self) -> Vec<Command> {
        self.ticks += 1;
        let mut out = Vec::new();
        // Advance the animation at its own speed.
        let per_frame = (TICKS_PER_S / SPEEDS[self.speed]).max(1);
        let steps = if SPEEDS[self.speed] > TICKS_PER_S {
            SPEEDS[self.speed] / TICKS_PER_S
        } else {
            1
        };
        self.frame_clock += 1;
        if self.frame_clock >= per_frame && !self.frames.is_empty() {
            self.frame_clock = 0;
            if self.frame + 1 < self.frames.len() {
                self.frame = (self.frame + steps as usize).min(self.frames.len() - 1);
                self.idle_since = self.ticks;
            }
        }
        if self.state() == RunState::Done {
            return out;
        }
        if self.ticks.is_multiple_of(SNAPSHOT_EVERY) {
            out.push(Command::Snapshot);
        }
        let ended = self.frames.is_empty() || self.frame + 1 >= self.frames.len();
        if ended
            && !self.replay_pending
            && self.ticks.saturating_sub(self.idle_since) >= REPLAY_EVERY
        {
            self.replay_pending = true;
            out.push(Command::Replay);
        }
        out
    }
}

/// Folds one message into the state; returns the commands for the worker.
pub fn update(app: &mut App, msg: Msg) -> Vec<Command> {
    match msg {
        Msg::Key(k) => app.on_key(k),
        Msg::Worker(e) => app.on_event(e),
        Msg::Tick => app.on_tick(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::train::stats::Chunk;
    use ratatui::crossterm::event::{KeyCode, KeyEvent};

    fn key(c: KeyCode) -> Msg {
        Msg::Key(KeyEvent::from(c))
    }

    fn progress(episodes: u64, state: RunState, alpha: f64) -> Event {
        let mut chunk = Chunk::default();
        chunk.push(-150.0, 150, false);
        Event::Progress(Progress {
            episodes,
            steps: episodes * 150,
            chunk,
            epsilon: 0.5,
            alpha,
            gamma: 0.99,
            mean_last100: Some(-150.0),
            steps_per_s: 1e7,
            loss: None,
            wall_s: 1.0,
            state,
            budget: Budget::Episodes(1000),
            own: vec![],
        })
    }

    #[test]
    fn a_resumed_runs_history_draws_the_curve_from_episode_one() {
        let mut app = App::default();
        let windows: Vec<crate::train::PastWindow> = (1..=300)
            .map(|e| {
                let mut chunk = Chunk::default();
                chunk.push(-(e as f64), 100, false);
                crate::train::PastWindow {
                    episode: e,
                    chunk,
                    epsilon: 0.5,
                    alpha: 0.1,
                    loss: None,
                }
            })
            .collect();
        update(&mut app, Msg::Worker(Event::History(windows)));
        update(&mut app, Msg::Worker(progress(301, RunState::Running, 0.1)));
        let points = app.history.points();
        assert_eq!(points.first().map(|p| p.count > 0), Some(true));
        assert!(points.first().unwrap().episode <= 2, "{:?}", points.first());
        assert_eq!(points.last().unwrap().episode, 301);
    }

    #[test]
    fn space_pauses_and_resumes_as_the_worker_reports() {
        let mut app = App::default();
        update(&mut app, Msg::Worker(progress(10, RunState::Running, 0.1)));
        assert_eq!(
            update(&mut app, key(KeyCode::Char(' '))),
            vec![Command::Pause]
        );
        update(&mut app, Msg::Worker(progress(12, RunState::Paused, 0.1)));
        assert_eq!(app.state(), RunState::Paused);
        assert_eq!(
            update(&mut app, key(KeyCode::Char('n'))),
            vec![Command::StepEpisode]
        );
        assert_eq!(
            update(&mut app, key(KeyCode::Char(' '))),
            vec![Command::Resume]
        );
        assert_eq!(app.history.points().iter().map(|p| p.count).sum::<u64>(), 2);
    }

    #[test]
    fn arrows_select_and_change_parameters_within_their_ranges() {
        let mut app = App::default();
        assert!(
            update(&mut app, key(KeyCode::Right)).is_empty(),
            "nothing known yet"
        );
        update(&mut app, Msg::Worker(progress(1, RunState::Running, 0.1)));
        assert_eq!(
            update(&mut app, key(KeyCode::Right)),
            vec![Command::Set(Param::Alpha, 0.125)]
        );
        assert_eq!(
            update(&mut app, key(KeyCode::Left)),
            vec![Command::Set(Param::Alpha, 0.08)]
        );
        update(&mut app, key(KeyCode::Down));
        assert_eq!(
            update(&mut app, key(KeyCode::Char('+'))),
            vec![Command::Set(Param::Gamma, 1.0)]
        );
        update(&mut app, key(KeyCode::Down));
        update(&mut app, key(KeyCode::Down));
        assert_eq!(app.selected, 3);
        assert_eq!(
            update(&mut app, key(KeyCode::Right)),
            vec![Command::ExtendBudget(100)]
        );
        assert!(update(&mut app, key(KeyCode::Left)).is_empty());
        assert!(app.status.contains("only grow"));
        update(&mut app, key(KeyCode::Up));
        update(&mut app, key(KeyCode::Up));
        update(&mut app, key(KeyCode::Up));
        update(&mut app, key(KeyCode::Up));
        assert_eq!(app.selected, 3, "up wraps around");
    }

    #[test]
    fn enter_types_a_value_and_bad_values_are_refused() {
        let mut app = App::default();
        update(&mut app, Msg::Worker(progress(1, RunState::Running, 0.1)));
        update(&mut app, key(KeyCode::Enter));
        for c in "0.3".chars() {
            update(&mut app, key(KeyCode::Char(c)));
        }
        assert_eq!(app.editing.as_deref(), Some("0.3"));
        assert_eq!(
            update(&mut app, key(KeyCode::Enter)),
            vec![Command::Set(Param::Alpha, 0.3)]
        );
        update(&mut app, key(KeyCode::Enter));
        for c in "7".chars() {
            update(&mut app, key(KeyCode::Char(c)));
        }
        assert!(update(&mut app, key(KeyCode::Enter)).is_empty());
        assert!(app.status.contains("alpha must be in"), "{}", app.status);
        update(&mut app, key(KeyCode::Enter));
        update(&mut app, key(KeyCode::Esc));
        assert!(
            app.editing.is_none() && !app.quitting,
            "esc leaves editing, not the program"
        );
    }

    #[test]
    fn quit_waits_for_the_worker_to_finish_the_folder() {
        let mut app = App::default();
        assert_eq!(
            update(&mut app, key(KeyCode::Char('q'))),
            vec![Command::Quit]
        );
        assert!(!app.should_exit());
        let summary = Summary {
            preset: None,
            env: "Taxi-v3".into(),
            agent: "q_learning".into(),
            seed: 0,
            episodes: 1,
            steps: 1,
            wall_s: 0.0,
            steps_per_s: 0.0,
            train_mean_return_last100: None,
            stopped: "quit".into(),
            fault: None,
            eval: None,
            eval_wall_s: None,
            planning: None,
            run_dir: "runs/x".into(),
        };
        update(&mut app, Msg::Worker(Event::Finished(Box::new(summary))));
        assert!(app.should_exit());
        assert_eq!(app.state(), RunState::Done);
        // A finished worker no longer listens: no silent no-ops, a message instead.
        assert!(update(&mut app, key(KeyCode::Right)).is_empty());
        assert!(update(&mut app, key(KeyCode::Char('s'))).is_empty());
        assert!(app.status.contains("has finished"), "{}", app.status);
    }

    #[test]
    fn a_lingering_run_trains_on_when_the_budget_grows() {
        let spec = crate::env::make("Taxi-v3", &Default::default())
            .unwrap()
            .spec()
            .clone();
        let info = RunInfo {
            name: "taxi_q".into(),
            agent: "Q-learning".into(),
            spec,
            shape: vec![500],
            centres: vec![],
            budget: Budget::Episodes(1000),
            run_dir: "runs/x".into(),
            seed: 0,
            lingers: true,
            params: DEFAULT_PARAMS
                .iter()
                .map(|&param| crate::train::ParamSlot {
                    param,
                    label: param.name(),
                    note: String::new(),
                })
                .collect(),
            heat_title: "Q-table",
            heat_value: "max Q",
        };
        let mut app = App::default();
        update(&mut app, Msg::Worker(Event::Started(Box::new(info))));
        update(&mut app, Msg::Worker(progress(1000, RunState::Done, 0.1)));
        let summary = Summary {
            preset: None,
            env: "Taxi-v3".into(),
            agent: "q_learning".into(),
            seed: 0,
            episodes: 1000,
            steps: 1,
            wall_s: 0.0,
            steps_per_s: 0.0,
            train_mean_return_last100: None,
            stopped: "budget".into(),
            fault: None,
            eval: None,
            eval_wall_s: None,
            planning: None,
            run_dir: "runs/x".into(),
        };
        update(&mut app, Msg::Worker(Event::Finished(Box::new(summary))));
        assert_eq!(app.state(), RunState::Done);
        assert!(
            app.status.contains("→ on the budget trains on"),
            "{}",
            app.status
        );
        app.selected = 3;
        assert_eq!(
            update(&mut app, key(KeyCode::Right)),
            vec![Command::ExtendBudget(100)]
        );
        update(
            &mut app,
            Msg::Worker(progress(1001, RunState::Running, 0.1)),
        );
        assert_eq!(app.state(), RunState::Running);
        assert!(!app.should_exit());
    }

    #[test]
    fn keys_for_views_help_export_and_smoothing() {
        let mut app = App::default();
        update(&mut app, key(KeyCode::Char('?')));
        assert!(app.help);
        update(&mut app, key(KeyCode::Char('x')));
        assert!(!app.help);
        let formats: Vec<Vec<Command>> = (0..4)
            .map(|_| update(&mut app, key(KeyCode::Char('e'))))
            .collect();
        assert_eq!(formats[0], vec![Command::Export("npy".into())]);
        assert_eq!(formats[1], vec![Command::Export("csv".into())]);
        assert_eq!(formats[2], vec![Command::Export("json".into())]);
        assert_eq!(formats[3], vec![Command::Export("npy".into())]);
        update(&mut app, key(KeyCode::Tab));
        assert_eq!(app.heat_mode, HeatMode::Greedy);
        update(&mut app, key(KeyCode::Char('.')));
        assert_eq!(app.smoothing, 0.7);
        for _ in 0..10 {
            update(&mut app, key(KeyCode::Char(',')));
        }
        assert_eq!(app.smoothing, 0.0);
        update(&mut app, key(KeyCode::Char(']')));
        assert_eq!(app.speed, 4);
    }

    #[test]
    fn ticks_ask_for_snapshots_and_replays_and_play_frames() {
        let mut app = App::default();
        let mut asked = Vec::new();
        for _ in 0..(2 * TICKS_PER_S + 1) {
            asked.extend(update(&mut app, Msg::Tick));
        }
        assert!(asked.contains(&Command::Snapshot));
        assert_eq!(asked.iter().filter(|c| **c == Command::Replay).count(), 1);
        let view = View::MountainCar {
            position: -0.5,
            velocity: 0.0,
            min: -1.2,
            max: 0.6,
            goal: 0.5,
        };
        update(&mut app, Msg::Worker(Event::Frames(vec![view.clone(); 5])));
        for _ in 0..TICKS_PER_S {
            update(&mut app, Msg::Tick);
        }
        assert_eq!(app.frame, 4, "played to the last frame");
    }

    #[test]
    fn a_dqn_run_lists_its_own_parameters_and_changes_them_live() {
        let spec = crate::env::make("CartPole-v1", &Default::default())
            .unwrap()
            .spec()
            .clone();
        let slot = |param, label: &'static str| crate::train::ParamSlot {
            param,
            label,
            note: String::new(),
        };
        let info = RunInfo {
            name: "cartpole_dqn".into(),
            agent: "DQN".into(),
            spec,
            shape: vec![24, 24],
            centres: vec![],
            budget: Budget::Episodes(1000),
            run_dir: "runs/x".into(),
            seed: 0,
            lingers: false,
            params: vec![
                slot(Param::Alpha, "lr"),
                slot(Param::Gamma, "gamma"),
                slot(Param::Epsilon, "epsilon"),
                slot(Param::Batch, "batch"),
                slot(Param::TargetEvery, "target"),
            ],
            heat_title: "Q-network",
            heat_value: "max Q",
        };
        let mut app = App::default();
        update(&mut app, Msg::Worker(Event::Started(Box::new(info))));
        let Event::Progress(mut p) = progress(10, RunState::Running, 0.001) else {
            unreachable!()
        };
        p.own = vec![(Param::Batch, 64.0), (Param::TargetEvery, 10.0)];
        update(&mut app, Msg::Worker(Event::Progress(p)));
        let rows = app.panel_rows();
        let labels: Vec<&str> = rows.iter().map(|r| r.label.as_str()).collect();
        assert_eq!(
            labels,
            ["lr", "gamma", "epsilon", "batch", "target", "budget"]
        );
        assert_eq!(rows[3].value, "64");
        assert_eq!(rows[4].value, "10");
        assert_eq!(rows[0].value, "0.0010");

        // Down to the batch: → doubles it, ← halves it.
        for _ in 0..3 {
            update(&mut app, key(KeyCode::Down));
        }
        assert_eq!(
            update(&mut app, key(KeyCode::Right)),
            vec![Command::Set(Param::Batch, 128.0)]
        );
        assert_eq!(
            update(&mut app, key(KeyCode::Left)),
            vec![Command::Set(Param::Batch, 32.0)]
        );
        // The target period moves by a quarter, at least by one.
        update(&mut app, key(KeyCode::Down));
        assert_eq!(
            update(&mut app, key(KeyCode::Right)),
            vec![Command::Set(Param::TargetEvery, 13.0)]
        );
        assert_eq!(
            update(&mut app, key(KeyCode::Left)),
            vec![Command::Set(Param::TargetEvery, 8.0)]
        );
        // A typed batch must be whole.
        update(&mut app, key(KeyCode::Up));
        update(&mut app, key(KeyCode::Enter));
        for c in "12.5".chars() {
            update(&mut app, key(KeyCode::Char(c)));
        }
        assert!(update(&mut app, key(KeyCode::Enter)).is_empty());
        assert!(
            app.status.contains("batch must be a whole number"),
            "{}",
            app.status
        );
        update(&mut app, key(KeyCode::Enter));
        for c in "256".chars() {
            update(&mut app, key(KeyCode::Char(c)));
        }
        assert_eq!(
            update(&mut app, key(KeyCode::Enter)),
            vec![Command::Set(Param::Batch, 256.0)]
        );
        // Selection wraps over the six lines.
        for _ in 0..3 {
            update(&mut app, key(KeyCode::Down));
        }
        assert_eq!(app.selected, 0);
    }
}
