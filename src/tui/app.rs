//! The screen's state and how every key, worker event and tick changes it: plain data and one
//! `update` function, so tests drive the whole interface without a terminal.

use std::sync::Arc;

use ratatui::crossterm::event::{KeyCode, KeyEvent};

use super::animation::Animation;
pub use super::animation::{SPEEDS, TICKS_PER_S};
use super::keymap::{Action, action};
use crate::agent::QTable;
use crate::env::View;
use crate::train::history::{CURVE_POINTS, History};
use crate::train::protocol::EvalPoint;
use crate::train::{Budget, Command, Event, Pace, Param, Progress, RunInfo, RunState, Summary};

/// Table snapshots are asked for this often (in ticks).
const SNAPSHOT_EVERY: u64 = 10;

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
    /// Episodes at which a parameter changed, with what changed.
    pub markers: Vec<(u64, String)>,
    pub q: Option<Arc<QTable>>,
    pub heat_mode: HeatMode,
    /// Which dimensions (or passenger/destination, or flag set) the table view holds.
    pub view_a: usize,
    pub view_b: usize,
    /// The environment panel: greedy replays, or the training episode at a watching pace.
    pub anim: Animation,
    /// The latest periodic evaluation, shown until the next.
    pub last_eval: Option<EvalPoint>,
    /// Mean episode length of the latest episodes (what a pace in steps is converted with).
    pub mean_len: f64,
    pub selected: usize,
    pub editing: Option<String>,
    pub status: String,
    pub help: bool,
    pub smoothing: f64,
    pub quitting: bool,
    pub finished: Option<Summary>,
    pub failed: Option<String>,
    pub ticks: u64,
    export_next: usize,
    /// Following a run another process trains (`rltui watch`): nothing here steers it.
    pub watching: bool,
}

impl Default for App {
    fn default() -> Self {
        App {
            info: None,
            progress: None,
            history: History::new(CURVE_POINTS, 1),
            markers: Vec::new(),
            q: None,
            heat_mode: HeatMode::Value,
            view_a: 0,
            view_b: 1,
            anim: Animation::new(),
            last_eval: None,
            mean_len: 0.0,
            selected: 0,
            editing: None,
            status: String::new(),
            help: false,
            smoothing: 0.6,
            quitting: false,
            finished: None,
            failed: None,
            ticks: 0,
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
        match &self.anim.live {
            Some(live) if self.shows_training() => Some(&live.view),
            _ => self.anim.current(),
        }
    }

    /// Whether the environment panel shows the training episode itself (a watching pace).
    pub fn shows_training(&self) -> bool {
        self.state() != RunState::Done
            && self.anim.live.is_some()
            && self
                .progress
                .as_ref()
                .is_some_and(|p| p.pace.shows_training())
    }

    /// Any frame of the environment: what a grid world's table is drawn on.
    pub fn map_view(&self) -> Option<&View> {
        self.anim
            .frames()
            .first()
            .or(self.anim.live.as_ref().map(|l| &l.view))
    }

    /// The pace kept now.
    pub fn pace(&self) -> Pace {
        self.progress.as_ref().map_or(Pace::Max, |p| p.pace)
    }

    /// Training's own rates: steps and episodes per second of training time.
    pub fn train_rates(&self) -> (f64, f64) {
        self.progress.as_ref().map_or((0.0, 0.0), |p| {
            if p.train_s > 0.0 {
                (p.steps as f64 / p.train_s, p.episodes as f64 / p.train_s)
            } else {
                (0.0, 0.0)
            }
        })
    }

    /// Seconds left at the current pace (or at training's own rate at `max`).
    pub fn time_left(&self) -> Option<f64> {
        let p = self.progress.as_ref()?;
        if self.state() != RunState::Running {
            return None;
        }
        let (sps, eps) = self.train_rates();
        let left = match p.budget {
            Budget::Episodes(n) => n.saturating_sub(p.episodes) as f64,
            Budget::Steps(n) => n.saturating_sub(p.steps) as f64,
            Budget::None => return None,
        };
        let by_steps = matches!(p.budget, Budget::Steps(_));
        let own = if by_steps { sps } else { eps };
        let paced = match p.pace {
            Pace::Max => own,
            Pace::EpisodesPerS(e) if by_steps => e * self.mean_len.max(1.0),
            Pace::EpisodesPerS(e) => e,
            Pace::StepsPerS(s) if by_steps => s,
            Pace::StepsPerS(s) => s / self.mean_len.max(1.0),
        };
        let rate = if own > 0.0 { paced.min(own) } else { paced };
        (rate > 0.0).then(|| left / rate)
    }

    fn set_pace(&mut self, pace: Pace) -> Vec<Command> {
        self.status = match pace {
            Pace::Max => "pace max: training as fast as it goes".into(),
            p if p.shows_training() => format!(
                "pace {}: the environment panel shows the training episode itself",
                p.label()
            ),
            p => format!("pace {}", p.label()),
        };
        if let Some(p) = self.progress.as_mut() {
            p.pace = pace;
        }
        vec![Command::SetPace(pace)]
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
                        Budget::Episodes(n) => format!("{} ep", crate::fmt::count(n)),
                        Budget::Steps(n) => format!("{} steps", crate::fmt::count(n)),
                        Budget::None => "-".into(),
                    },
                    (Some(param), Some(p)) => match p.value(param) {
                        Some(v) if param.is_whole() => format!("{v:.0}"),
                        Some(v) => format!("{v:.4}"),
                        None => "-".into(),
                    },
                };
                // A change makes a schedule a constant from the episode it took effect at.
                let changed = param.and_then(|p| {
                    let what = format!("set {}", p.name());
                    self.markers.iter().rev().find(|(_, w)| *w == what)
                });
                let note = match (param, changed) {
                    (_, Some((episode, _))) => {
                        format!("set at ep {}", crate::fmt::count(*episode))
                    }
                    (None, _) => String::new(),
                    (Some(p), None) => self
                        .info
                        .as_ref()
                        .and_then(|i| i.params.iter().find(|s| s.param == p))
                        .map(|s| s.note.clone())
                        .unwrap_or_default(),
                };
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
                }
            }
            Event::Progress(mut p) => {
                if p.state != RunState::Done && self.finished.is_some() && !self.quitting {
                    // The budget grew after the run had finished: it trains on.
                    self.finished = None;
                }
                match p.curve.take() {
                    Some(update) => self.history.apply(update),
                    // A run followed through its folder: its chunks make the curve.
                    None if p.chunk.episodes > 0 => self
                        .history
                        .push(p.episodes, &p.chunk, p.epsilon, p.alpha, p.loss),
                    None => {}
                }
                if p.chunk.episodes > 0 {
                    self.mean_len = p.chunk.mean_length();
                }
                self.progress = Some(p);
            }
            Event::Snapshot(q) => self.q = Some(q),
            Event::Frames(replay) => self.anim.receive(replay, self.ticks),
            Event::Live(step) => self.anim.live = Some(step),
            Event::Applied(c) => {
                if c.what.starts_with("set") || c.what.starts_with("extend") {
                    self.markers.push((c.episode, c.what.clone()));
                    self.status =
                        format!("{} {} → {} at episode {}", c.what, c.old, c.new, c.episode);
                }
            }
            Event::Evaluated(p) => self.last_eval = Some(p),
            Event::Saved(path) => {
                self.status = if path.extension().is_some_and(|e| e == "npy") {
                    format!("saved {} and a checkpoint", path.display())
                } else {
                    format!("saved {}", path.display())
                };
                // What was saved is what the heatmap shows.
                return vec![Command::Snapshot];
            }
            Event::Log(line) => self.status = line,
            Event::Finished(s) => {
                let more = if self.info.as_ref().is_some_and(|i| i.lingers) {
                    " · → on the budget trains on"
                } else {
                    ""
                };
                self.status = format!(
                    "finished ({}) · run folder {}{more} · q leaves",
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
                | Action::PaceSlower
                | Action::PaceFaster
                | Action::PaceMax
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
                self.anim.pending = true;
                vec![Command::Replay]
            }
            Action::Slower => {
                self.status = format!("animation {} frames/s", self.anim.slower());
                vec![]
            }
            Action::Faster => {
                self.status = format!("animation {} frames/s", self.anim.faster());
                vec![]
            }
            Action::PaceSlower | Action::PaceFaster | Action::PaceMax
                if self.state() == RunState::Done =>
            {
                self.status = "the run has finished: → on the budget trains on".into();
                vec![]
            }
            Action::PaceSlower => {
                let (_, eps) = self.train_rates();
                self.set_pace(self.pace().slower(self.mean_len, eps))
            }
            Action::PaceFaster => self.set_pace(self.pace().faster(self.mean_len)),
            Action::PaceMax => self.set_pace(Pace::Max),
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
        let running = self.state() == RunState::Running;
        let wants_replay = self.anim.tick(self.ticks, running);
        if !running {
            return out;
        }
        if self.ticks.is_multiple_of(SNAPSHOT_EVERY) {
            out.push(Command::Snapshot);
        }
        if wants_replay {
            if self.shows_training() {
                // The training episode is on screen: no replay is asked for.
                self.anim.pending = false;
            } else {
                out.push(Command::Replay);
            }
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
            train_s: 1.0,
            running_s: 1.0,
            pace: Pace::EpisodesPerS(200.0),
            curve: None,
            last_return: Some(-150.0),
            state,
            budget: Budget::Episodes(1000),
            own: vec![],
        })
    }

    #[test]
    fn pace_keys_walk_the_ladder_and_max_jumps_to_the_top() {
        let mut app = App::default();
        update(&mut app, Msg::Worker(progress(10, RunState::Running, 0.1)));
        assert_eq!(
            update(&mut app, key(KeyCode::Char('>'))),
            vec![Command::SetPace(Pace::EpisodesPerS(800.0))]
        );
        assert_eq!(
            update(&mut app, key(KeyCode::Char('<'))),
            vec![Command::SetPace(Pace::EpisodesPerS(200.0))]
        );
        // 150 steps an episode: 3.125 episodes a second are under a thousand steps, so the
        // pace is kept per step from there on.
        update(&mut app, key(KeyCode::Char('<')));
        update(&mut app, key(KeyCode::Char('<')));
        assert_eq!(
            update(&mut app, key(KeyCode::Char('<'))),
            vec![Command::SetPace(Pace::StepsPerS(468.75))]
        );
        assert_eq!(
            update(&mut app, key(KeyCode::Char('m'))),
            vec![Command::SetPace(Pace::Max)]
        );
        assert!(app.status.contains("max"), "{}", app.status);
        // 990 episodes left at training's own 10 episodes a second.
        assert_eq!(app.time_left().map(|t| t.round()), Some(99.0));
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
        assert_eq!(app.anim.speed, 4);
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
        update(
            &mut app,
            Msg::Worker(Event::Frames(crate::train::Replay {
                frames: vec![view.clone(); 5],
                ..Default::default()
            })),
        );
        for _ in 0..TICKS_PER_S / 2 {
            update(&mut app, Msg::Tick);
        }
        assert_eq!(app.anim.frame, 4, "played to the last frame");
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
