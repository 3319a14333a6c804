//! The training engine: a worker thread that owns environment, agent and schedules, takes
//! commands, writes the run folder, and reports events to whoever watches (the TUI, or a
//! line printer when headless).

pub mod checkpoint;
pub mod eval;
pub mod history;
mod learner;
pub mod model_run;
pub mod panel;
pub mod panics;
mod poll;
pub mod protocol;
mod state_map;
pub mod stats;
pub mod stop;
pub mod summary;
mod worker;

pub use eval::{EvalResult, Policy, evaluate};
pub use learner::Learner;
pub use poll::{Polled, polled};
pub use protocol::{
    Budget, Change, Command, Event, LiveStep, Pace, Param, ParamSlot, PastWindow, Progress, Replay,
    RunInfo, RunState,
};
pub use state_map::StateMap;
pub use stop::{Quitter, StopFlag};
pub use summary::{StopReason, Summary};
pub use worker::{Handle, MODEL_FILE, spawn, spawn_paced, spawn_resumed, spawn_with};
