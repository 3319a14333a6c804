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
mod step_loop;

use self::step_loop::{advance, advance_model};

use self::pacing::Stopwatch;
use super::Learner;
use super::StateMap;
use super::checkpoint::{Checkpoint, EpisodeState};
use super::eval::{EvalResult, Policy, evaluate, rmse};
use super::history::{CURVE_POINTS, History};
use super::model_run::{self, Grid};
use super::protocol::{
    Budget, Change, Command, EvalPoint, Event, Pace, Param, Progress, RunInfo, RunState,
};
use super::stats::{Chunk, Rolling};
use super::stop::{Quitter, StopFlag};
use super::summary::{PlanningSummary, Summary};
use crate::agent::model::{Explore, Transition};
use crate::agent::planning::{self, Plan};
use crate::agent::{AgentKind, QTable, TdAgent};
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

/// A running worker: send it commands, read its events, join it for the summary.
pub struct Handle {
    pub commands: Sender<Command>,
    pub events: Receiver<Event>,
    pub thread: JoinHandle<Result<Summary>>,
    /// Raised with every quit, for the work that does not look at the commands.
    pub stop: StopFlag,
}

impl Handle {
    /// What stops this run from another thread (a key, a signal).
    pub fn quitter(&self) -> Quitter {
        Quitter {
            commands: self.commands.clone(),
            stop: self.stop.clone(),
        }
    }

    /// Waits for the worker to end and gives the run's summary: the one a watcher received,
    /// else the thread's own result, else the failure the watcher saw.
    pub fn conclude(self, summary: Option<Summary>, failure: Option<String>) -> Result<Summary> {
        drop(self.commands);
        let joined = self
            .thread
            .join()
            .map_err(|_| anyhow::anyhow!("the training thread panicked"))?;
        match (summary, failure, joined) {
            (Some(s), _, _) => Ok(s),
            (None, _, Err(e)) => Err(e),
            (None, Some(msg), _) => anyhow::bail!("{msg}"),
            (None, None, Ok(s)) => Ok(s),
        }
    }
}

/// Starts training `config` into `run` on a new thread; it ends when the run does.
pub fn spawn(config: RunConfig, run: RunDir) -> Result<Handle> {
    spawn_inner(config, run, None, None)
}

/// Continues the run a checkpoint was taken of, in `run` (reopened with
/// [`RunDir::resume`]), with the checkpoint's configuration and `budget` if one is given. With
/// a `screen` pace it lingers and keeps that pace, as [`spawn_paced`].
pub fn spawn_resumed(
    mut ckp: Checkpoint,
    run: RunDir,
    budget: Option<Budget>,
    screen: Option<Pace>,
) -> Result<Handle> {
    if let Some(b) = budget {
        ckp.budget = b;
    }
    let config = ckp.config.clone();
    spawn_inner(config, run, screen, Some(Box::new(ckp)))
}

/// As [`spawn`]; with `linger`, a finished worker (folder complete, summary sent) stays to take
/// commands: a budget extension trains on from where it stopped, a quit ends it. The screen
/// uses this, so a run that finished in a blink can be continued from the keyboard.
pub fn spawn_with(config: RunConfig, run: RunDir, linger: bool) -> Result<Handle> {
    spawn_inner(config, run, linger.then_some(Pace::Max), None)
}

/// As [`spawn_with`] with `linger`, training at `pace` (until a [`Command::SetPace`]): the
/// screen's worker.
pub fn spawn_paced(config: RunConfig, run: RunDir, pace: Pace) -> Result<Handle> {
    spawn_inner(config, run, Some(pace), None)
}

fn spawn_inner(
    config: RunConfig,
    run: RunDir,
    screen: Option<Pace>,
    resume: Option<Box<Checkpoint>>,
) -> Result<Handle> {
    let (cmd_tx, cmd_rx) = unbounded();
    let (evt_tx, evt_rx) = bounded(1024);
    let stop = StopFlag::default();
    let start = Start {
        stop: stop.clone(),
        config,
        run,
        cmd: cmd_rx,
        events: evt_tx.clone(),
        linger: screen.is_some(),
        pace: screen.unwrap_or(Pace::Max),
        resume,
    };
    let thread = std::thread::Builder::new()
        .name(super::panics::WORKER_THREAD.into())
        .spawn(move || {
            let result = run_worker(start);
            if let Err(e) = &result {
                let _ = evt_tx.send(Event::Failed(format!("{e:#}")));
            }
            result
        })
        .context("cannot start the training thread")?;
    Ok(Handle {
        commands: cmd_tx,
        events: evt_rx,
        thread,
        stop,
    })
}

/// Makes the run's environment and trains on it, compiled for its concrete type.
fn run_worker(start: Start) -> Result<Summary> {
    let kwargs = start.config.env_kwargs()?;
    let id = start.config.env.id.clone();
    make_with(&id, &kwargs, start)?
}

struct Start {
    config: RunConfig,
    run: RunDir,
    cmd: Receiver<Command>,
    events: Sender<Event>,
    linger: bool,
    pace: Pace,
    stop: StopFlag,
    resume: Option<Box<Checkpoint>>,
}

impl EnvVisitor for Start {
    type Output = Result<Summary>;

    fn visit<E: Env + 'static>(self, mut env: E) -> Result<Summary> {
        if let Some(limit) = self.config.env.max_episode_steps {
            env.set_max_episode_steps((limit > 0).then_some(limit));
        }
        let mut t = Trainer::new(self.config, &env, self.run, self.cmd, self.events)?;
        t.linger = self.linger;
        t.pacer = Pacer::new(self.pace);
        t.stop = self.stop;
        if let Some(ckp) = self.resume {
            t.restore(*ckp, &mut env)?;
        }
        match std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| t.run(&mut env))) {
            Ok(Err(e)) => Err(t.after_error(e)),
            Ok(result) => result,
            Err(payload) => Err(t.after_panic(&env, &super::panics::message(&*payload))),
        }
    }
}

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

/// Everything the training loop owns except the environment.
struct Trainer {
    config: RunConfig,
    spec: EnvSpec,
    learner: Learner,
    /// Where the screen evaluates a model agent (model runs only).
    grid: Option<Grid>,
    /// Sum and count of the model's update losses since the last metrics row.
    loss: (f64, u64),
    /// The same since the last progress event.
    progress_loss: (f64, u64),
    map: StateMap,
    alpha: Schedule,
    epsilon: Schedule,
    /// Whether alpha or epsilon change within an episode (per step or per state visit).
    dynamic: bool,
    rng: Rng,
    episodes: u64,
    steps: u64,
    budget: Budget,
    last100: Rolling,
    stop_window: Rolling,
    progress_chunk: Chunk,
    row_chunk: Chunk,
    metrics_every: u64,
    pending_eval: Option<(f64, f64, Option<f64>)>,
    next_eval: u64,
    q_star: Option<QTable>,
    eval_env: Box<dyn Env>,
    eval_seed: u64,
    run: RunDir,
    cmd: Receiver<Command>,
    events: Sender<Event>,
    /// A progress event that did not fit in the channel, merged until it does.
    unsent: Option<Progress>,
    started: Instant,
    /// Time spent training: held during waits, pauses, evaluations, checkpoints and after
    /// the run ended.
    train_clock: Stopwatch,
    /// Wall time less pauses and the time after the run ended: the screen's elapsed clock.
    running: Stopwatch,
    pacer: Pacer,
    /// Raised with a quit: read by the stretches of work that do not take commands.
    stop: StopFlag,
    /// Parameter changes asked for mid-episode, applied at its end.
    deferred: Vec<Command>,
    /// The return curve at the chart's resolution, from episode 1.
    curve: History,
    /// A model agent's loss since the last finished episode (for the curve).
    curve_loss: (f64, u64),
    last_return: Option<f64>,
    last_progress: Instant,
    last_flush: Instant,
    since_check: (u64, u64),
    paused: bool,
    step_once: bool,
    stopped: Option<&'static str>,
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
    /// Stay after the run has finished, for a budget extension or a quit.
    linger: bool,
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
        run: RunDir,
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
            let kind = if a.kind.is_planning() {
                AgentKind::QLearning
            } else {
                a.kind
            };
            let agent = TdAgent::new(
                kind,
                map.n_states(),
                spec.n_actions(),
                a.q_init,
                a.gamma,
                track_visits,
            );
            (Learner::Table(agent), None)
        };
        let budget = Budget::of(&config);
        let metrics_every = match (config.output.metrics_every, budget) {
            (0, Budget::Episodes(e)) if e > 10_000 => e.div_ceil(10_000),
            (0, _) => 1,
            (n, _) => n,
        };
        // Written (and synced) before the clock starts: the training rate is training's.
        run.write_config(&config.to_toml())?;
        let now = Instant::now();
        Ok(Trainer {
            rng: Rng::seed_from_u64(config.train.seed ^ AGENT_SALT),
            eval_seed: config.eval.seed_for(config.train.seed),
            next_eval: config.eval.every,
            stop_window: Rolling::new(config.train.stop_window as usize),
            config,
            spec,
            learner,
            grid,
            loss: (0.0, 0),
            progress_loss: (0.0, 0),
            map,
            alpha,
            epsilon,
            dynamic,
            episodes: 0,
            steps: 0,
            budget,
            last100: Rolling::new(100),
            progress_chunk: Chunk::default(),
            row_chunk: Chunk::default(),
            metrics_every,
            pending_eval: None,
            q_star: None,
            eval_env,
            run,
            cmd,
            events,
            unsent: None,
            started: now,
            train_clock: Stopwatch::started(),
            running: Stopwatch::started(),
            pacer: Pacer::new(Pace::Max),
            stop: StopFlag::never(),
            deferred: Vec::new(),
            curve: History::new(CURVE_POINTS, 1),
            curve_loss: (0.0, 0),
            last_return: None,
            last_progress: now,
            last_flush: now,
            since_check: (0, 0),
            paused: false,
            step_once: false,
            stopped: None,
            fault: None,
            poisoned: false,
            panic_at: std::env::var(PANIC_AT_VAR)
                .ok()
                .and_then(|v| v.trim().parse().ok()),
            last_success: false,
            next_change: 0,
            linger: false,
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
            lingers: self.linger && !self.config.agent.kind.is_planning(),
            params: super::panel::panel_params(&self.config),
            heat_title,
            heat_value,
        }
    }

    fn run<E: Env>(&mut self, env: &mut E) -> Result<Summary> {
        let _ = self.events.send(Event::Started(Box::new(self.info())));
        // The state, the budget and the pace are on screen before the first episode ends.
        self.send_progress(true);
        if self.resumed {
            self.record("resume", "episode", "", &self.episodes.to_string())?;
            self.rebuild_curve()?;
        } else {
            self.record("start", "seed", "", &self.config.train.seed.to_string())?;
        }
        if self.config.agent.kind.is_planning() {
            let summary = self.plan()?;
            // A screen still asks for replays and saves of the plan.
            if self.linger {
                self.wait_for_more(env)?;
            }
            return Ok(summary);
        }
        loop {
            self.train(env)?;
            // Before the last, partly filled metrics row is written: a resume goes on filling
            // it, as the uninterrupted run would have.
            if let Err(e) = self.checkpoint(env) {
                let _ = self
                    .events
                    .try_send(Event::Log(format!("no checkpoint: {e:#}")));
            }
            let summary = self.finish(None)?;
            if !self.linger || self.stopped == Some("quit") || !self.wait_for_more(env)? {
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
                    self.paused = false;
                    self.resume_clock();
                    self.running.start();
                    self.pacer.restart();
                    self.send_progress(true);
                    return Ok(true);
                }
                Command::Pause | Command::Resume | Command::StepEpisode => {}
                other => self.apply(other, env)?,
            }
        }
    }

    // ------------------------------------------------------------------------ the hot path

    fn train<E: Env>(&mut self, env: &mut E) -> Result<()> {
        let mut ep = self.resumed_ep.take().unwrap_or_default();
        loop {
            if !ep.active {
                self.scheduled_changes()?;
                if !self.deferred.is_empty() {
                    self.apply_deferred(env)?;
                }
                self.boundary(env)?;
                if self.budget_spent() {
                    self.stopped = Some("budget");
                }
                if self.stopped.is_some() {
                    break;
                }
                self.alpha.begin_episode(self.episodes, self.steps);
                self.epsilon.begin_episode(self.episodes, self.steps);
            }
            let cap = self.step_cap();
            let seed = (self.episodes == 0 && !ep.active).then_some(self.config.train.seed);
            let (steps_before, watching) = (self.steps, self.pacer.pace().shows_training());
            let (episode, explored) = (self.episodes + 1, watching.then(|| self.exploring(&ep)));
            use crate::agent::td_rule as rule;
            let rule = match &self.learner {
                Learner::Table(agent) => agent.rule(),
                Learner::Model(_) => MODEL_RULE,
            };
            let ended = match rule {
                MODEL_RULE => advance_model(env, self, &mut ep, seed, cap),
                rule::Q_LEARNING => {
                    advance::<E, { rule::Q_LEARNING }>(env, self, &mut ep, seed, cap)
                }
                rule::SARSA => advance::<E, { rule::SARSA }>(env, self, &mut ep, seed, cap),
                _ => advance::<E, { rule::ANY }>(env, self, &mut ep, seed, cap),
            };
            self.check_numbers(ended)?;
            if watching {
                self.send_live(env, &ep, episode, explored.flatten(), ended);
            }
            if ended {
                self.current_ep = ep;
                self.end_episode(&ep)?;
                let every = self.config.train.checkpoint_every;
                if every > 0 && self.episodes.is_multiple_of(every) && self.stopped.is_none() {
                    self.checkpoint(env)?;
                }
            } else {
                self.current_ep = ep;
                self.since_check.1 = CHECK_EVERY_STEPS;
            }
            if self.paced() && self.stopped.is_none() {
                let steps = self.steps - steps_before;
                self.keep_pace(env, ended as u64, steps, !ended)?;
            }
            if let Budget::Steps(total) = self.budget
                && self.steps >= total
            {
                self.stopped = Some("budget");
            }
            if self.config.eval.every > 0
                && matches!(self.budget, Budget::Steps(_))
                && self.steps >= self.next_eval
            {
                self.periodic_eval()?;
                self.next_eval += self.config.eval.every;
            }
            if self.stopped.is_some() {
                break;
            }
            if ep.active && self.since_check.1 >= CHECK_EVERY_STEPS {
                // A long episode: look at the commands without waiting for its end.
                self.look(env, true)?;
                if self.stopped.is_some() {
                    break;
                }
            }
        }
        Ok(())
    }

    /// Whether the budget is used up already (a resumed run that had finished).
    fn budget_spent(&self) -> bool {
        match self.budget {
            Budget::Episodes(e) => self.episodes >= e,
            Budget::Steps(s) => self.steps >= s,
            Budget::None => false,
        }
    }

    /// How many steps the current stretch may take: up to the budget, the next step-based
    /// evaluation, or the next look at the commands.
    fn step_cap(&self) -> u64 {
        let mut cap = self.pacer.pace().stretch().unwrap_or(CHECK_EVERY_STEPS);
        if let Budget::Steps(total) = self.budget {
            cap = cap.min(total.saturating_sub(self.steps));
            if self.config.eval.every > 0 {
                cap = cap.min(self.next_eval.saturating_sub(self.steps).max(1));
            }
        }
        cap.max(1)
    }

    fn end_episode(&mut self, ep: &Episode) -> Result<()> {
        if self.panic_at == Some(self.episodes + 1) {
            panic!(
                "a panic injected in episode {} ({PANIC_AT_VAR})",
                self.episodes + 1
            );
        }
        self.episodes += 1;
        self.last_return = Some(ep.ret);
        let loss = std::mem::take(&mut self.curve_loss);
        self.curve.push_episode(
            self.episodes,
            ep.ret,
            self.epsilon.value(),
            self.alpha.value(),
            loss,
        );
        let success = self.last_success;
        self.progress_chunk.push(ep.ret, ep.len, success);
        self.row_chunk.push(ep.ret, ep.len, success);
        self.last100.push(ep.ret);
        self.stop_window.push(ep.ret);
        if self.row_chunk.episodes >= self.metrics_every {
            self.write_row()?;
        }
        if let Budget::Episodes(total) = self.budget {
            if self.config.eval.every > 0 && self.episodes.is_multiple_of(self.config.eval.every) {
                self.periodic_eval()?;
            }
            if self.episodes >= total {
                self.stopped = Some("budget");
            }
        }
        if let Some(target) = self.config.train.stop_mean
            && self.stop_window.is_full()
            && self.stop_window.mean().is_some_and(|m| m >= target)
        {
            self.stopped = Some("stop_mean");
        }
        if self.step_once {
            self.step_once = false;
            self.paused = true;
            self.send_progress(true);
        }
        self.since_check.0 += 1;
        Ok(())
    }
}

fn budget_text(b: Budget) -> String {
    match b {
        Budget::Episodes(e) => format!("{e} episodes"),
        Budget::Steps(s) => format!("{s} steps"),
        Budget::None => "none".to_string(),
    }
}
