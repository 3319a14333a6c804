//! The only language between the worker and whoever watches it: commands in, events out.

use std::path::PathBuf;
use std::sync::Arc;

use super::eval::EvalResult;
use super::history::CurveUpdate;
use super::stats::Chunk;
use super::summary::Summary;
use crate::agent::QTable;
use crate::env::{EnvSpec, View};
pub use crate::io::table_file::Format;
pub use crate::pace::Pace;
pub use crate::param::Param;

/// One line of the parameter panel: a parameter this run's agent takes, the name the panel
/// gives it (a model agent's alpha is its learning rate), and what drives it.
#[derive(Clone, Debug, PartialEq)]
pub struct ParamSlot {
    pub param: Param,
    pub label: &'static str,
    /// The schedule or the unit, in grey beside the value.
    pub note: String,
    /// Shown but not steerable: a planner's discount, which it solved the model with once.
    pub fixed: bool,
}

#[derive(Clone, Debug, PartialEq)]
pub enum Command {
    Pause,
    Resume,
    /// Run one episode, then pause again.
    StepEpisode,
    /// Set a parameter from the next episode on (a schedule becomes that constant).
    Set(Param, f64),
    /// Add episodes (or steps, with a step budget) to the budget.
    ExtendBudget(u64),
    /// Bring the budget down to this many episodes (or steps), above those done: a budget
    /// typed too large can be taken back.
    SetBudget(u64),
    /// Write the Q-table into the run folder now.
    Save,
    /// Write the Q-table into the run folder as `qtable.<format>` (`npy`, `csv`, `json`).
    Export(Format),
    /// Send the current Q-table.
    Snapshot,
    /// Play one greedy episode with the current table and send its frames.
    Replay,
    /// Keep this pace from now on (the worker only waits between steps or episodes).
    SetPace(Pace),
    Quit,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RunState {
    Running,
    Paused,
    Done,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Budget {
    Episodes(u64),
    Steps(u64),
    /// Planners have no training budget.
    None,
}

impl Budget {
    /// A run's budget as its configuration sets it (planners have none).
    pub fn of(config: &crate::config::RunConfig) -> Budget {
        match (config.train.episodes, config.train.steps) {
            _ if config.agent.kind.is_planning() => Budget::None,
            (Some(e), _) => Budget::Episodes(e),
            (None, Some(s)) => Budget::Steps(s),
            (None, None) => Budget::None,
        }
    }
}

/// What the run is, sent once at the start.
#[derive(Clone, Debug)]
pub struct RunInfo {
    pub name: String,
    pub agent: String,
    pub spec: EnvSpec,
    /// Q-table shape without the action axis.
    pub shape: Vec<usize>,
    /// Bin centres per dimension of a discretised table (empty for tabular envs).
    pub centres: Vec<Vec<f64>>,
    pub budget: Budget,
    pub run_dir: PathBuf,
    pub seed: u64,
    /// Whether the worker stays after the run has finished, to train on when the budget grows.
    pub lingers: bool,
    /// The parameters the panel lists (the budget follows them), in order.
    pub params: Vec<ParamSlot>,
    /// What the heatmap draws: the table's name ("Q-table", "Q-network", "policy") and what
    /// its value mode shows ("max Q", or a policy's "top probability").
    pub heat_title: &'static str,
    pub heat_value: &'static str,
    /// The value every entry of a learned table starts at: a row still holding it in every
    /// action was never visited, and the heatmap draws it apart (None for planners and
    /// models, whose every value is computed).
    pub q_start: Option<f64>,
    /// A program of the user's that this run is (`rltui run -- CMD`), by its command line:
    /// it plays its own episodes, so the screen shows them as they come and has no replay.
    pub program: Option<String>,
}

/// Training so far, sent a few dozen times a second at most.
#[derive(Clone, Debug)]
pub struct Progress {
    pub episodes: u64,
    pub steps: u64,
    /// The episodes finished since the previous progress event.
    pub chunk: Chunk,
    pub epsilon: f64,
    pub alpha: f64,
    pub gamma: f64,
    pub mean_last100: Option<f64>,
    /// The episodes `mean_last100` is the mean of: 100, or more for a run followed through
    /// its folder whose rows are wider (a row of 1000 episodes' mean is all the folder says).
    pub mean_over: u64,
    pub steps_per_s: f64,
    /// A model agent's mean update loss since the previous progress event.
    pub loss: Option<f64>,
    pub wall_s: f64,
    /// Time spent training (no pauses, pacing waits, evaluations or checkpoints): what the
    /// rates are of.
    pub train_s: f64,
    /// Time the run has been running: wall time less pauses and the time after it finished.
    pub running_s: f64,
    /// The pace kept now.
    pub pace: Pace,
    /// The return curve's points changed since the last progress event (none from a run
    /// followed through its folder, whose chunks make the curve).
    pub curve: Option<CurveUpdate>,
    /// The return of the last finished episode.
    pub last_return: Option<f64>,
    pub state: RunState,
    pub budget: Budget,
    /// The model agent's own parameters ([`Param::Batch`] and the like) and their values.
    pub own: Vec<(Param, f64)>,
}

impl Progress {
    /// The current value of any parameter, if this run's agent has it.
    pub fn value(&self, param: Param) -> Option<f64> {
        match param {
            Param::Alpha => Some(self.alpha),
            Param::Gamma => Some(self.gamma),
            Param::Epsilon => Some(self.epsilon),
            _ => self.own.iter().find(|(p, _)| *p == param).map(|(_, v)| *v),
        }
    }
}

/// What happened to a run, as `events.csv` names it in its `event` column.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EventKind {
    Start,
    Resume,
    /// A parameter was set (by a key, or by `train.changes`).
    Set,
    /// The budget was extended.
    Extend,
    Save,
    Export,
    /// A value stopped being a number.
    Fault,
    Planned,
    Quit,
    Finish,
}

impl EventKind {
    /// The name in `events.csv`.
    pub fn name(self) -> &'static str {
        match self {
            EventKind::Start => "start",
            EventKind::Resume => "resume",
            EventKind::Set => "set",
            EventKind::Extend => "extend",
            EventKind::Save => "save",
            EventKind::Export => "export",
            EventKind::Fault => "fault",
            EventKind::Planned => "planned",
            EventKind::Quit => "quit",
            EventKind::Finish => "finish",
        }
    }

    /// Changes to how the run learns, which the screen marks on the curve.
    pub fn changes_learning(self) -> bool {
        matches!(self, EventKind::Set | EventKind::Extend)
    }
}

/// A change applied to the run, with when it took effect.
#[derive(Clone, Debug, PartialEq)]
pub struct Change {
    pub episode: u64,
    pub steps: u64,
    pub kind: EventKind,
    /// What it applied to (`alpha`, `budget`, `checkpoint`); may be empty.
    pub key: String,
    pub old: String,
    pub new: String,
}

impl Change {
    /// `set alpha`, `extend budget`, `quit`: the change in words.
    pub fn what(&self) -> String {
        if self.key.is_empty() {
            self.kind.name().to_string()
        } else {
            format!("{} {}", self.kind.name(), self.key)
        }
    }
}

#[derive(Clone, Debug)]
pub struct EvalPoint {
    pub episode: u64,
    pub steps: u64,
    pub result: EvalResult,
    pub q_rmse: Option<f64>,
    /// The same over the states a learner acts in (no goals, no unreachable states).
    pub q_rmse_reachable: Option<f64>,
}

/// One earlier `metrics.csv` row, for a screen watching a resumed run: its curve starts at
/// episode 1, not where the run picked up.
#[derive(Clone, Debug, PartialEq)]
pub struct PastWindow {
    /// The window's last episode.
    pub episode: u64,
    pub chunk: super::stats::Chunk,
    pub epsilon: f64,
    pub alpha: f64,
    /// The window's mean loss (model agents).
    pub loss: Option<f64>,
}

impl PastWindow {
    /// A `metrics.csv` row as a window, the row before it ending at episode `before`.
    pub fn from_row(r: &crate::io::MetricsRow, before: u64) -> PastWindow {
        let n = r.episode.saturating_sub(before).max(1);
        PastWindow {
            episode: r.episode,
            chunk: Chunk {
                episodes: n,
                ret_sum: r.ret * n as f64,
                ret_min: r.ret_min,
                ret_max: r.ret_max,
                len_sum: r.length * n as f64,
                successes: (r.success * n as f64).round() as u64,
            },
            epsilon: r.epsilon,
            alpha: r.alpha,
            loss: r.loss,
        }
    }
}

/// A greedy episode played for the screen, frame by frame.
#[derive(Clone, Debug, Default)]
pub struct Replay {
    pub frames: Vec<View>,
    /// Training episodes finished when it was played: the table it shows is of then.
    pub episode: u64,
    /// Played with the final table or model, after the run ended.
    pub final_policy: bool,
    pub ret: f64,
    /// Whether the episode ended as the environment's users count success (the goal, the
    /// passenger delivered, the pole kept up).
    pub success: bool,
}

/// One step of the training episode itself, sent at a watching pace.
#[derive(Clone, Debug)]
pub struct LiveStep {
    pub view: View,
    /// The episode being played (1 for the first).
    pub episode: u64,
    /// Steps taken in it so far.
    pub step: u64,
    pub epsilon: f64,
    /// Whether the next move is an exploratory one (not the greedy action); unknown for a
    /// model agent and at an episode's first step.
    pub explored: Option<bool>,
    pub ret: f64,
    pub done: bool,
}

#[derive(Clone, Debug)]
pub enum Event {
    Started(Box<RunInfo>),
    /// The run's earlier windows, sent once by a resumed run before its first progress.
    History(Vec<PastWindow>),
    Progress(Progress),
    Snapshot(Arc<QTable>),
    /// A greedy episode, frame by frame, for the animation.
    Frames(Replay),
    /// A step of the training episode, at a watching pace.
    Live(LiveStep),
    Applied(Change),
    Evaluated(EvalPoint),
    Saved(PathBuf),
    Log(String),
    /// A line a program of the user's printed (`rltui run`), for the screen's log panel.
    Output {
        stderr: bool,
        line: String,
    },
    Finished(Box<Summary>),
    /// The run stopped on an error (the message names it).
    Failed(String),
}
