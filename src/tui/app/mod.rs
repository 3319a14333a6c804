//! The screen's state and how every key, worker event and tick changes it: plain data and one
//! `update` function, so tests drive the whole interface without a terminal.

use std::sync::Arc;

use ratatui::crossterm::event::{KeyCode, KeyEvent, KeyModifiers};

mod events;
mod params;

use super::animation::Animation;
pub use super::animation::{SPEEDS, TICKS_PER_S};
use super::keymap::{Action, action};
use crate::agent::QTable;
use crate::env::View;
use crate::train::history::{CURVE_POINTS, History};
use crate::train::protocol::{EvalPoint, Format};
use crate::train::{Budget, Command, Event, Pace, Param, Progress, RunInfo, RunState, Summary};

/// Table snapshots are asked for this often (in ticks).
const SNAPSHOT_EVERY: u64 = 10;

/// What a message to the app can be. Not boxed: each is made once and moved straight into
/// `update`, where boxing would cost an allocation per worker event.
#[derive(Debug)]
#[allow(clippy::large_enum_variant)]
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
    /// A budget past a hundredfold of the one it replaces, typed once: typed again, it is
    /// taken.
    confirm_budget: Option<u64>,
    pub status: String,
    /// The status line says why a key did nothing: it goes with the next key.
    status_refusal: bool,
    pub help: bool,
    pub smoothing: f64,
    /// The return chart's y range: the windows' means (what shows the learning; the min/max
    /// band is clipped) or everything, the band's extremes too (`f` switches).
    pub full_range: bool,
    pub quitting: bool,
    pub finished: Option<Summary>,
    pub failed: Option<String>,
    pub ticks: u64,
    export_next: usize,
    /// Following a run another process trains (`rltui watch`): nothing here steers it.
    pub watching: bool,
    /// The latest lines a program printed (`rltui run`), stderr's marked, oldest first.
    pub output: std::collections::VecDeque<(bool, String)>,
    /// The log panel shows them in place of the table and the environment.
    pub show_log: bool,
}

/// Lines of a program's output the log panel keeps (program.log has them all).
pub const OUTPUT_LINES: usize = 500;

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
            confirm_budget: None,
            status: String::new(),
            status_refusal: false,
            help: false,
            smoothing: 0.6,
            full_range: false,
            quitting: false,
            finished: None,
            failed: None,
            ticks: 0,
            export_next: 0,
            watching: false,
            output: std::collections::VecDeque::new(),
            show_log: false,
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

    /// Whether the environment panel shows the training episode itself (a watching pace, or
    /// a program's run, whose episodes are the only ones there are).
    pub fn shows_training(&self) -> bool {
        self.state() != RunState::Done
            && self.anim.live.is_some()
            && (self.is_program()
                || self
                    .progress
                    .as_ref()
                    .is_some_and(|p| p.pace.shows_training()))
    }

    /// Whether this is a program of the user's (`rltui run`).
    pub fn is_program(&self) -> bool {
        self.info.as_ref().is_some_and(|i| i.program.is_some())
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

    /// Says on the status line why a key did nothing; the next key takes it away.
    pub(super) fn refuse(&mut self, why: impl Into<String>) {
        self.status = why.into();
        self.status_refusal = true;
    }

    /// Whether the worker still listens; says why not in the status line.
    fn worker_listens(&mut self) -> bool {
        let lingers = self.info.as_ref().is_some_and(|i| i.lingers) && self.failed.is_none();
        if self.state() == RunState::Done && self.is_program() {
            self.refuse("the program has ended: nothing reaches it any more · q leaves");
            return false;
        }
        if self.state() == RunState::Done && !lingers {
            self.refuse(
                "the run has finished; start it again with a larger --episodes to train longer",
            );
            return false;
        }
        true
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
                // The budget takes an episode count; the others a value of their range.
                let example = if self.slot(self.selected).is_none() {
                    "8000"
                } else {
                    "0.05"
                };
                let cmds = match text.trim() {
                    "" => {
                        self.refuse(format!(
                            "type a value (such as {example}), then Enter; esc cancels"
                        ));
                        vec![]
                    }
                    t => match t.parse::<f64>() {
                        Ok(v) => self.set(self.selected, v),
                        Err(_) => {
                            self.refuse(format!(
                                "`{text}` is not a number: type one such as {example}, then Enter; esc cancels"
                            ));
                            vec![]
                        }
                    },
                };
                // A value refused keeps the box open, as typed, with the reason below it
                // (issue 42: the box closed, and the next keys ran as commands).
                if cmds.is_empty() && self.status_refusal {
                    self.editing = Some(text);
                }
                return cmds;
            }
            KeyCode::Backspace => {
                buf.pop();
            }
            // Whatever is typed is kept, so a value that is no number is quoted back as typed.
            KeyCode::Char(c) if !c.is_control() && buf.chars().count() < 24 => {
                buf.push(c);
            }
            _ => {}
        }
        vec![]
    }

    fn on_key(&mut self, key: KeyEvent) -> Vec<Command> {
        if std::mem::take(&mut self.status_refusal) {
            // The person has moved on: what the last key could not do is said no longer.
            self.status.clear();
        }
        if self.editing.is_some() {
            return self.on_edit_key(key);
        }
        let act = action(key);
        let ctrl_c =
            key.modifiers.contains(KeyModifiers::CONTROL) && key.code == KeyCode::Char('c');
        if self.help && !ctrl_c {
            // Any key closes the help and does only that: q and esc too (issue 42: `?` then
            // `q` ended the run). Ctrl-C still quits, from anywhere.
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
            self.refuse(if self.state() == RunState::Done {
                "watching: this run has finished, so keys that steer it do nothing here"
            } else {
                "watching: another process trains this run, so keys that steer it do nothing here"
            });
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
                    self.refuse("n runs one episode while paused (space pauses)");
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
                if self.refuses_fixed(self.selected) {
                    return vec![];
                }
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
                let format = [Format::Npy, Format::Csv, Format::Json][self.export_next % 3];
                self.export_next += 1;
                vec![Command::Export(format)]
            }
            Action::Replay if self.is_program() => {
                self.refuse(
                    "your program plays its own episodes: the panel shows them as it plays",
                );
                vec![]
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
                self.refuse("the run has finished: → on the budget trains on");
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
            Action::ToggleRange => {
                self.full_range = !self.full_range;
                self.status = if self.full_range {
                    "return chart: the full range, every episode's min and max (f: the means')"
                } else {
                    "return chart: the range of the means, the min/max band clipped (f: full)"
                }
                .into();
                vec![]
            }
            Action::ToggleLog if !self.is_program() => {
                self.refuse("l shows a program's output under `rltui run`; this run has none");
                vec![]
            }
            Action::ToggleLog => {
                self.show_log = !self.show_log;
                vec![]
            }
            Action::Help => {
                self.help = true;
                vec![]
            }
            Action::Quit => {
                if self.quitting && self.state() != RunState::Done {
                    // A second q: the final test, if one is running, is cut short.
                    self.status =
                        "skipping the final test: the summary will say how far it got".into();
                    return vec![Command::Quit];
                }
                self.quitting = true;
                self.status = if self.is_program() || self.state() == RunState::Done {
                    "finishing the run folder...".into()
                } else {
                    "finishing the run: the final test of the policy it stopped with · q again skips the test"
                        .into()
                };
                vec![Command::Quit]
            }
            Action::Close => {
                self.refuse("esc closes the help or an edit box; q quits");
                vec![]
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
            if self.shows_training() || self.is_program() {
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
mod program_tests;
#[cfg(test)]
mod tests;
