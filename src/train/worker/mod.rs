//! The training worker: one thread that owns the environment, the agent and the schedules.
//!
//! The step loop is compiled for the concrete environment type (through `make_with`), and
//! looks at commands, the clock and the event channel only every few dozen episodes, so a
//! million episodes a second are possible and a slow screen never slows training: events go
//! out with `try_send` and are merged while the channel is full.

use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use anyhow::{Context, Result};
use crossbeam_channel::{Receiver, Sender, TryRecvError, TrySendError, bounded, unbounded};
use rand::SeedableRng;

mod checkpoints;
mod commands;
mod endings;
mod faults;
mod outputs;
mod pacing;
mod report;
mod spawn;
mod step_loop;

pub use spawn::{Handle, spawn, spawn_paced, spawn_resumed, spawn_with};

use self::pacing::Stopwatch;
use super::Learner;
use super::StateMap;
use super::checkpoint::{Checkpoint, EpisodeState};
use super::eval::{EvalResult, Policy, evaluate, rmse, rmse_over};
use super::history::{CURVE_POINTS, History};
use super::model_run::{self, Grid};
use super::protocol::{
    Budget, Change, Command, EvalPoint, Event, EventKind, Format, Pace, Param, Progress, RunInfo,
    RunState,
};
use super::stats::{Chunk, EvalFigures, LossSum, Rolling};
use super::stop::{Quitter, StopFlag};
use super::summary::{PlanningSummary, StopReason, Summary};
use crate::agent::model::{Explore, Transition};
use crate::agent::planning::{self, Plan};
use crate::agent::{Family, QTable, TdAgent};
use crate::config::RunConfig;
use crate::env::{Env, EnvSpec, EnvVisitor, Obs, Rng, View, make_with};
use crate::io::{MetricsRow, RunDir};
use crate::pace::Pacer;
use crate::schedule::Schedule;

/// Episodes between looks at the clock, the command channel and the event channel.
const CHECK_EVERY_EPISODES: u64 = 64;
/// Steps after which an episode is interrupted for the same look (long episodes).
const CHECK_EVERY_STEPS: u64 = 1 << 18;
/// The run folder's streamed files reach the disk at least this often.
/// The variable that makes the worker panic on purpose (see `Trainer::panic_at`).
pub const PANIC_AT_VAR: &str = "RLTUI_TEST_PANIC_AT_EPISODE";
const FLUSH_PERIOD: Duration = Duration::from_secs(1);
/// Progress events at most this often.
const PROGRESS_PERIOD: Duration = Duration::from_millis(40);
/// A replayed episode keeps at most this many frames (fewer without a time limit, where an
/// early greedy policy can go round in circles for ever).
const MAX_FRAMES: usize = 1_000;
const MAX_FRAMES_UNLIMITED: usize = 300;
/// The "rule" that sends a model agent to its own loop.
const MODEL_RULE: u8 = u8::MAX;
/// Where a model agent's parameters are saved in the run folder.
pub const MODEL_FILE: &str = "model.json";
/// Salts that give the agent and the environment different streams from one seed.
const AGENT_SALT: u64 = 0xA6E7_5A17;
const REPLAY_SALT: u64 = 0x2E91_A7F0;

/// The episode in progress: it can be interrupted (a step budget, an evaluation every N
/// steps, a look at the commands) and resumed where it stood.
#[derive(Clone, Copy)]
struct Episode {
    active: bool,
    s: usize,
    a: usize,
    /// The current observation (what a model agent reads; a table agent reads `s`).
    obs: Obs,
    ret: f64,
    len: u64,
}

impl Default for Episode {
    fn default() -> Self {
        Episode {
            active: false,
            s: 0,
            a: 0,
            obs: Obs::Discrete(0),
            ret: 0.0,
            len: 0,
        }
    }
}

/// A model agent's losses, added up for each place that reports their mean.
#[derive(Clone, Copy, Debug, Default)]
struct Losses {
    /// Since the last metrics row (and saved in a checkpoint).
    row: LossSum,
    /// Since the last progress event.
    progress: LossSum,
    /// Since the last finished episode (for the curve).
    curve: LossSum,
}

impl Losses {
    #[inline]
    fn add(&mut self, loss: f64) {
        self.row.add(loss);
        self.progress.add(loss);
        self.curve.add(loss);
    }
}

/// The episodes' returns, as each report gathers them.
struct Returns {
    /// The last 100 returns (the summary's mean).
    last100: Rolling,
    /// The returns `train.stop_mean` is judged on.
    stop_window: Rolling,
    /// Since the last progress event.
    progress: Chunk,
    /// Since the last metrics row.
    row: Chunk,
}

/// The run's clocks.
struct Clocks {
    started: Instant,
    /// Time spent training: held during waits, pauses, evaluations, checkpoints and after
    /// the run ended.
    train: Stopwatch,
    /// Wall time less pauses and the time after the run ended: the screen's elapsed clock.
    running: Stopwatch,
    last_progress: Instant,
    last_flush: Instant,
}

/// What the person at the screen asked for, kept between the commands that say it.
#[derive(Default)]
struct Control {
    paused: bool,
    /// Run one episode, then pause again.
    step_once: bool,
    /// Parameter changes asked for mid-episode, applied at its end.
    deferred: Vec<Command>,
    /// Stay after the run has finished, for a budget extension or a quit.
    linger: bool,
}

/// Everything the training loop owns except the environment.
struct Trainer {
    config: RunConfig,
    spec: EnvSpec,
    learner: Learner,
    /// Where the screen evaluates a model agent (model runs only).
    grid: Option<Grid>,
    /// The model's update losses since the last metrics row, progress event and episode.
    losses: Losses,
    map: StateMap,
    alpha: Schedule,
    epsilon: Schedule,
    /// Whether alpha or epsilon change within an episode (per step or per state visit).
    dynamic: bool,
    rng: Rng,
    episodes: u64,
    steps: u64,
    budget: Budget,
    /// The episodes' returns, gathered for each place that reports them.
    returns: Returns,
    metrics_every: u64,
    pending_eval: Option<EvalFigures>,
    next_eval: u64,
    /// The planner's Q* and the states a learner acts in, for the RMSE at evaluations.
    q_star: Option<(QTable, Vec<usize>)>,
    eval_env: Box<dyn Env>,
    eval_seed: u64,
    run: RunDir,
    cmd: Receiver<Command>,
    events: Sender<Event>,
    /// A progress event that did not fit in the channel, merged until it does.
    unsent: Option<Progress>,
    clocks: Clocks,
    /// What the person at the screen asked for.
    control: Control,
    pacer: Pacer,
    /// Raised with a quit: read by the stretches of work that do not take commands.
    stop: StopFlag,
    /// The return curve at the chart's resolution, from episode 1.
    curve: History,
    last_return: Option<f64>,
    since_check: (u64, u64),
    stopped: Option<StopReason>,
    /// What went wrong with the numbers, said once (the summary's `fault`).
    fault: Option<String>,
    /// The model's weights are no longer finite: saves keep the file already on disk.
    poisoned: bool,
    /// `RLTUI_TEST_PANIC_AT_EPISODE`: the episode after which the loop panics, for the tests
    /// that show what a bug in the worker leaves behind.
    panic_at: Option<u64>,
    last_success: bool,
    /// The next of `config.train.changes` to apply.
    next_change: usize,
    /// The changes made by key, each at the episode it took effect at: with the config's own
    /// and the budget as it stands, `config.toml` replays the run (issue 42).
    key_changes: Vec<crate::config::ScheduledChange>,
    /// Episodes between looks: `CHECK_EVERY_EPISODES`, or fewer for short budgets.
    check_every: u64,
    /// The episode as it stood after the last stretch of steps: what a checkpoint records.
    current_ep: Episode,
    /// Where a resumed run picks up (taken by the training loop when it starts).
    resumed_ep: Option<Episode>,
    resumed: bool,
}

impl Trainer {
    fn new<E: Env>(
        config: RunConfig,
        env: &E,
        mut run: RunDir,
        cmd: Receiver<Command>,
        events: Sender<Event>,
    ) -> Result<Trainer> {
        let spec = env.spec().clone();
        let map = StateMap::for_run(&config, &spec)?;
        let a = &config.agent;
        let alpha = Schedule::new(a.alpha.clone());
        let epsilon = Schedule::new(a.epsilon.clone());
        let track_visits = a.alpha.per_visit() || a.epsilon.per_visit();
        let dynamic = track_visits || a.alpha.per_step() || a.epsilon.per_step();
        let mut eval_env = config.make_eval_env()?;
        let (learner, grid) = if a.kind.is_model() {
            // Fitted on the evaluation env, so the training env's generator is untouched.
            let m = model_run::build(&config, eval_env.as_mut())?;
            (Learner::Model(Box::new(m.agent)), Some(m.grid))
        } else {
            let agent = if a.kind.is_planning() {
                // Until the plan is made, the table it starts from.
                let q = QTable::new(map.n_states(), spec.n_actions(), 0.0);
                TdAgent::from_table(a.kind, q, a.gamma)
            } else {
                let q = a
                    .q_init
                    .table(map.n_states(), spec.n_actions(), config.train.seed);
                TdAgent::starting_at(a.kind, q, a.gamma, track_visits).configured(&config.sections)
            };
            (Learner::Table(agent), None)
        };
        let budget = Budget::of(&config);
        let metrics_every = match (config.output.metrics_every, budget) {
            (0, Budget::Episodes(e)) if e > 10_000 => e.div_ceil(10_000),
            (0, _) => 1,
            (n, _) => n,
        };
        // Written (and synced) before the clock starts: the training rate is training's.
        let toml = config.to_toml();
        run.write_config(&toml)?;
        if config.output.tensorboard {
            run.open_tensorboard(&toml)?;
        }
        let now = Instant::now();
        Ok(Trainer {
            rng: Rng::seed_from_u64(config.train.seed ^ AGENT_SALT),
            eval_seed: config.eval.seed_for(config.train.seed),
            next_eval: config.eval.every,
            returns: Returns {
                last100: Rolling::new(100),
                stop_window: Rolling::new(config.train.stop_window as usize),
                progress: Chunk::default(),
                row: Chunk::default(),
            },
            config,
            spec,
            learner,
            grid,
            losses: Losses::default(),
            map,
            alpha,
            epsilon,
            dynamic,
            episodes: 0,
            steps: 0,
            budget,
            metrics_every,
            pending_eval: None,
            q_star: None,
            eval_env,
            run,
            cmd,
            events,
            unsent: None,
            clocks: Clocks {
                started: now,
                train: Stopwatch::started(),
                running: Stopwatch::started(),
                last_progress: now,
                last_flush: now,
            },
            control: Control::default(),
            pacer: Pacer::new(Pace::Max),
            stop: StopFlag::never(),
            curve: History::new(CURVE_POINTS, 1),
            last_return: None,
            since_check: (0, 0),
            stopped: None,
            fault: None,
            poisoned: false,
            panic_at: std::env::var(PANIC_AT_VAR)
                .ok()
                .and_then(|v| v.trim().parse().ok()),
            last_success: false,
            next_change: 0,
            key_changes: Vec::new(),
            check_every: match budget {
                Budget::Episodes(e) => (e / 400).clamp(1, CHECK_EVERY_EPISODES),
                _ => CHECK_EVERY_EPISODES,
            },
            current_ep: Episode::default(),
            resumed_ep: None,
            resumed: false,
        })
    }

    fn info(&self) -> RunInfo {
        let (heat_title, heat_value) = super::panel::heat_labels(self.config.agent.kind);
        RunInfo {
            name: self.config.name(),
            agent: self.config.agent.kind.title().to_string(),
            spec: self.spec.clone(),
            shape: match &self.grid {
                Some(g) => g.shape(),
                None => self.map.shape(),
            },
            centres: match &self.grid {
                Some(g) => g.centres.clone(),
                None => self
                    .map
                    .discretizer()
                    .map(|d| (0..d.dims()).map(|i| d.centres(i)).collect())
                    .unwrap_or_default(),
            },
            budget: self.budget,
            run_dir: self.run.path().to_path_buf(),
            seed: self.config.train.seed,
            lingers: self.control.linger && !self.config.agent.kind.is_planning(),
            params: super::panel::panel_params(&self.config),
            heat_title,
            heat_value,
            q_start: super::panel::q_start(&self.config),
            program: None,
        }
    }

    fn run<E: Env>(&mut self, env: &mut E) -> Result<Summary> {
        let _ = self.events.send(Event::Started(Box::new(self.info())));
        // The state, the budget and the pace are on screen before the first episode ends.
        self.send_progress(true);
        if self.resumed {
            self.record(EventKind::Resume, "episode", "", &self.episodes.to_string())?;
            self.rebuild_curve()?;
        } else {
            self.record(
                EventKind::Start,
                "seed",
                "",
                &self.config.train.seed.to_string(),
            )?;
        }
        if self.config.agent.kind.is_planning() {
            let summary = self.plan()?;
            // A screen still asks for replays and saves of the plan.
            if self.control.linger {
                self.wait_for_more(env)?;
            }
            return Ok(summary);
        }
        loop {
            self.train(env)?;
            // Training is over: the clock the rate is of stops before the saving starts (the
            // last checkpoint, the table), which is the disk's time, not training's.
            self.pause_clock();
            // Before the last, partly filled metrics row is written: a resume goes on filling
            // it, as the uninterrupted run would have.
            if let Err(e) = self.checkpoint(env) {
                let _ = self
                    .events
                    .try_send(Event::Log(format!("no checkpoint: {e:#}")));
            }
            let summary = self.finish(None)?;
            if !self.control.linger
                || self.stopped == Some(StopReason::Quit)
                || !self.wait_for_more(env)?
            {
                return Ok(summary);
            }
        }
    }

    /// After a finished run: applies commands until a budget extension (train on: true) or a
    /// quit or a closed channel (false).
    fn wait_for_more<E: Env>(&mut self, env: &mut E) -> Result<bool> {
        loop {
            let Ok(cmd) = self.cmd.recv() else {
                return Ok(false);
            };
            match cmd {
                Command::Quit => return Ok(false),
                Command::ExtendBudget(_) if self.budget == Budget::None => {
                    let _ = self
                        .events
                        .try_send(Event::Log("a plan has no budget to extend".into()));
                }
                Command::ExtendBudget(n) => {
                    self.apply(Command::ExtendBudget(n), env)?;
                    self.stopped = None;
                    self.control.paused = false;
                    self.resume_clock();
                    self.clocks.running.start();
                    self.pacer.restart();
                    self.send_progress(true);
                    return Ok(true);
                }
                Command::Pause | Command::Resume | Command::StepEpisode => {}
                other => self.apply(other, env)?,
            }
        }
    }
}

fn budget_text(b: Budget) -> String {
    match b {
        Budget::Episodes(e) => format!("{e} episodes"),
        Budget::Steps(s) => format!("{s} steps"),
        Budget::None => "none".to_string(),
    }
}
