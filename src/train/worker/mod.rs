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

mod pacing;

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
}

impl Handle {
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
    let start = Start {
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
    train_time: Duration,
    segment: Instant,
    /// Whether the training clock runs (not during waits, evaluations, checkpoints, or after
    /// the run ended).
    clock_running: bool,
    /// Wall time less pauses and the time after the run ended: the screen's elapsed clock.
    running: Stopwatch,
    pacer: Pacer,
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
            train_time: Duration::ZERO,
            segment: now,
            clock_running: true,
            running: Stopwatch::started(),
            pacer: Pacer::new(Pace::Max),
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

    // ------------------------------------------------------------------------ checkpoints

    /// The whole training state, as it stands between two stretches of steps.
    fn checkpoint<E: Env>(&mut self, env: &E) -> Result<std::path::PathBuf> {
        // Writing it is not training: the clock stops, as for an evaluation.
        self.pause_clock();
        let written = self.write_checkpoint(env);
        self.resume_clock();
        written
    }

    /// After an error that ended the run (most often a write the disk refused): the
    /// streamed files are cut back to whole lines, and a full disk is said as such, with the
    /// way back.
    fn after_error(&mut self, e: anyhow::Error) -> anyhow::Error {
        self.run.cut_torn_tails();
        let full = e.chain().any(|c| {
            c.downcast_ref::<std::io::Error>().is_some_and(|io| {
                matches!(
                    io.kind(),
                    std::io::ErrorKind::StorageFull
                        | std::io::ErrorKind::FileTooLarge
                        | std::io::ErrorKind::QuotaExceeded
                )
            })
        });
        if !full {
            return e;
        }
        let dir = self.run.path().display().to_string();
        let back = if self.run.path().join(super::checkpoint::FILE).exists() {
            format!(
                "free some space, then go on with `rltui --resume {dir}` (its last checkpoint is whole)"
            )
        } else {
            "free some space and start the run again".to_string()
        };
        anyhow::anyhow!(
            "{e:#}: the disk under {dir} is full; training stopped after episode {} and every \
             file there is whole; {back}",
            self.episodes
        )
    }

    /// After a panic in the loop: the episode in progress is dropped (its steps were half
    /// counted), and if what is left still fits together it is checkpointed, so the run can
    /// be resumed from its last finished episode.
    fn after_panic<E: Env>(&mut self, env: &E, message: &str) -> anyhow::Error {
        self.current_ep.active = false;
        self.resumed_ep = None;
        let saved = if self.learner.is_consistent() && self.learner.all_finite() {
            match self.checkpoint(env) {
                Ok(path) => format!(
                    "; a checkpoint of episode {} is in {} (resume with `rltui --resume {}`)",
                    self.episodes,
                    path.display(),
                    self.run.path().display()
                ),
                Err(e) => format!("; no checkpoint could be written: {e:#}"),
            }
        } else {
            "; the agent's values did not fit together, so no checkpoint was written".into()
        };
        let _ = self.run.flush();
        anyhow::anyhow!("the training thread failed: {message}{saved}")
    }

    fn write_checkpoint<E: Env>(&mut self, env: &E) -> Result<std::path::PathBuf> {
        let ep = self.current_ep;
        let episode = ep.active.then(|| EpisodeState {
            s: ep.s,
            a: ep.a,
            ret: ep.ret,
            len: ep.len,
            env_state: env.state(),
            elapsed: env.elapsed_steps(),
        });
        let (format, rltui_version) = Checkpoint::new_format();
        let ckp = Checkpoint {
            format,
            rltui_version,
            config: self.config.clone(),
            episodes: self.episodes,
            steps: self.steps,
            budget: self.budget,
            agent: self.learner.clone(),
            alpha: self.alpha.clone(),
            epsilon: self.epsilon.clone(),
            rng: self.rng.clone(),
            env_rng: env.rng_state(),
            episode,
            last100: self.last100.clone(),
            stop_window: self.stop_window.clone(),
            row_chunk: self.row_chunk,
            loss: self.loss,
            pending_eval: self.pending_eval,
            next_eval: self.next_eval,
            next_change: self.next_change,
            last_success: self.last_success,
            train_s: self.train_seconds(),
            wall_s: self.started.elapsed().as_secs_f64(),
            files: self.run.lengths()?,
        };
        ckp.save(self.run.path())
    }

    /// The windows `metrics.csv` holds, as a screen's history takes them.
    fn past_windows(&mut self) -> Result<Vec<super::PastWindow>> {
        let mut last = 0;
        Ok(self
            .run
            .metrics_rows()?
            .into_iter()
            .map(|r| {
                let w = super::PastWindow::from_row(&r, last);
                last = r.episode;
                w
            })
            .collect())
    }

    /// Puts a checkpoint's state in place of a fresh run's.
    fn restore<E: Env>(&mut self, ckp: Checkpoint, env: &mut E) -> Result<()> {
        match (&ckp.agent, &self.learner) {
            (Learner::Table(_), Learner::Table(_)) | (Learner::Model(_), Learner::Model(_)) => {}
            _ => anyhow::bail!("the checkpoint's agent is not of the run's kind"),
        }
        if let Some(q) = ckp.agent.q_table()
            && (q.n_states(), q.n_actions()) != (self.map.n_states(), self.spec.n_actions())
        {
            anyhow::bail!(
                "the checkpoint's table is {} x {} but the run's bins and actions make {} x {}",
                q.n_states(),
                q.n_actions(),
                self.map.n_states(),
                self.spec.n_actions()
            );
        }
        self.episodes = ckp.episodes;
        self.steps = ckp.steps;
        self.budget = ckp.budget;
        self.learner = ckp.agent;
        self.alpha = ckp.alpha;
        self.epsilon = ckp.epsilon;
        self.dynamic = self.alpha.spec().per_step()
            || self.alpha.spec().per_visit()
            || self.epsilon.spec().per_step()
            || self.epsilon.spec().per_visit();
        self.rng = ckp.rng;
        env.set_rng_state(ckp.env_rng);
        self.last100 = ckp.last100;
        self.stop_window = ckp.stop_window;
        self.row_chunk = ckp.row_chunk;
        self.loss = ckp.loss;
        self.pending_eval = ckp.pending_eval;
        self.next_eval = ckp.next_eval;
        self.next_change = ckp.next_change;
        self.last_success = ckp.last_success;
        self.train_time = Duration::from_secs_f64(ckp.train_s.max(0.0));
        let now = Instant::now();
        self.started = now
            .checked_sub(Duration::from_secs_f64(ckp.wall_s.max(0.0)))
            .unwrap_or(now);
        self.segment = now;
        self.clock_running = true;
        self.running.set(ckp.train_s);
        let mut ep = Episode::default();
        if let Some(e) = ckp.episode {
            let obs = env
                .set_state(&e.env_state)
                .map_err(|err| anyhow::anyhow!("the checkpoint's episode: {err}"))?;
            env.set_elapsed_steps(e.elapsed);
            ep = Episode {
                active: true,
                s: e.s,
                a: e.a,
                obs,
                ret: e.ret,
                len: e.len,
            };
        }
        self.current_ep = ep;
        self.resumed_ep = Some(ep);
        self.resumed = true;
        Ok(())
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

    /// Catches values that stopped being numbers, within the stretch that made them: a
    /// table's refused update (looked at after every stretch, at most one episode), a
    /// model's non-finite weights (after every episode). A run with a screen pauses, so the
    /// user can lower the parameter and go on; one without stops.
    fn check_numbers(&mut self, ended: bool) -> Result<()> {
        // Only a fault costs more than a look: the parameters are read once one is found.
        let fault = match &mut self.learner {
            Learner::Table(agent) => match agent.take_fault() {
                Some(f) => Some(f),
                None => return Ok(()),
            },
            Learner::Model(m) => {
                if !ended || self.poisoned || m.is_consistent() {
                    return Ok(());
                }
                None
            }
        };
        let (alpha, gamma) = (self.alpha.value(), self.learner.gamma());
        let (what, message) = match fault {
            Some(f) => (
                format!("Q[{}, {}]", f.state, f.action),
                describe_fault(&f, alpha, gamma, self.episodes, self.steps),
            ),
            None => {
                self.poisoned = true;
                (
                    "weights".to_string(),
                    format!(
                        "the model's weights became infinite or NaN in episode {} (step {}): \
                         lower agent.alpha, the learning rate (now {alpha}), or agent.gamma \
                         (now {gamma}), or make the rewards smaller; the model saved before \
                         stays on disk",
                        self.episodes + 1,
                        self.steps
                    ),
                )
            }
        };
        self.record("fault", &what, "", "non-finite")?;
        if self.linger {
            let _ = self
                .events
                .try_send(Event::Log(format!("paused: {message}")));
            if !self.paused {
                self.paused = true;
                self.send_progress(true);
            }
        } else {
            self.stopped = Some("non_finite");
        }
        self.fault.get_or_insert(message);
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

    fn write_row(&mut self) -> Result<()> {
        let c = std::mem::take(&mut self.row_chunk);
        let eval = self.pending_eval.take();
        self.run.metrics_row(&MetricsRow {
            episode: self.episodes,
            steps: self.steps,
            ret: c.mean(),
            ret_min: c.ret_min,
            ret_max: c.ret_max,
            length: c.mean_length(),
            success: c.success_rate(),
            epsilon: self.epsilon.value(),
            alpha: self.alpha.value(),
            eval_return: eval.map(|e| e.0),
            eval_success: eval.map(|e| e.1),
            q_rmse: eval.and_then(|e| e.2),
            loss: {
                let (sum, n) = std::mem::take(&mut self.loss);
                (n > 0).then(|| sum / n as f64)
            },
            wall_s: self.started.elapsed().as_secs_f64(),
        })
    }

    // ------------------------------------------------------------------------ boundaries

    /// Applies the config's changes due at this episode (a replay of a steered run).
    fn scheduled_changes(&mut self) -> Result<()> {
        while let Some(c) = self.config.train.changes.get(self.next_change) {
            if c.episode > self.episodes {
                break;
            }
            // The config check allows only the names of parameters this agent has.
            let param = Param::from_name(&c.key).unwrap_or(Param::Epsilon);
            self.next_change += 1;
            self.set_param(param, c.value)?;
        }
        Ok(())
    }

    /// At an episode boundary: every few dozen episodes, or when paused, look at the clock
    /// and the commands.
    fn boundary<E: Env>(&mut self, env: &mut E) -> Result<()> {
        if self.paused && !self.step_once
            || self.paced()
            || self.since_check.0 >= self.check_every
            || self.since_check.1 >= CHECK_EVERY_STEPS
        {
            self.look(env, false)?;
        }
        Ok(())
    }

    /// Sends progress if it is time, and applies the commands waiting (blocking while paused,
    /// unless in the middle of an episode).
    fn look<E: Env>(&mut self, env: &mut E, mid_episode: bool) -> Result<()> {
        self.since_check = (0, 0);
        let now = Instant::now();
        // Short runs report every look, so even a run that ends in a blink draws a curve of a
        // few hundred points; long ones a few dozen times a second.
        if now.duration_since(self.last_progress) >= PROGRESS_PERIOD
            || self.unsent.is_some()
            || self.check_every < CHECK_EVERY_EPISODES
        {
            self.send_progress(false);
        }
        // Whoever follows the folder from outside (`rltui watch`, another machine) sees the
        // rows within a second, not when a buffer happens to fill.
        if now.duration_since(self.last_flush) >= FLUSH_PERIOD {
            self.run.flush()?;
            self.last_flush = now;
        }
        loop {
            // At a step pace a pause holds mid-episode too: the person watches single steps.
            let holds = !mid_episode || self.pacer.pace().stretch().is_some();
            let waiting = self.paused && !self.step_once && holds && self.stopped.is_none();
            let cmd = if waiting {
                self.pause_clock();
                self.running.hold();
                let c = self.cmd.recv().unwrap_or(Command::Quit);
                self.resume_clock();
                self.running.start();
                self.pacer.restart();
                c
            } else {
                match self.cmd.try_recv() {
                    Ok(c) => c,
                    Err(TryRecvError::Empty) => break,
                    Err(TryRecvError::Disconnected) => Command::Quit,
                }
            };
            self.take(cmd, env, mid_episode)?;
            if self.stopped.is_some() {
                break;
            }
        }
        Ok(())
    }

    fn apply<E: Env>(&mut self, cmd: Command, env: &mut E) -> Result<()> {
        match cmd {
            Command::Pause => {
                if !self.paused {
                    self.paused = true;
                    self.send_progress(true);
                }
            }
            Command::Resume => {
                self.paused = false;
                self.step_once = false;
                self.send_progress(true);
            }
            Command::StepEpisode => {
                if self.paused {
                    self.step_once = true;
                }
            }
            Command::Set(param, value) => self.set_param(param, value)?,
            Command::ExtendBudget(n) => {
                let old = self.budget;
                self.budget = match old {
                    Budget::Episodes(e) => Budget::Episodes(e.saturating_add(n)),
                    Budget::Steps(s) => Budget::Steps(s.saturating_add(n)),
                    Budget::None => Budget::None,
                };
                let (o, n) = (budget_text(old), budget_text(self.budget));
                self.record("extend", "budget", &o, &n)?;
                self.send_progress(true);
            }
            Command::Save => {
                // A save that fails (a full disk) leaves the files saved before as they were,
                // says why, and training goes on.
                let saved = self
                    .save_table()
                    .and_then(|path| Ok((path, self.checkpoint(env)?)));
                match saved {
                    Ok((path, ckp)) => {
                        let what = if self.grid.is_some() {
                            "model"
                        } else {
                            "qtable"
                        };
                        self.record("save", what, "", &path.display().to_string())?;
                        self.record("save", "checkpoint", "", &ckp.display().to_string())?;
                        let _ = self.events.try_send(Event::Saved(path));
                    }
                    Err(e) => {
                        let _ = self.events.try_send(Event::Log(format!(
                            "save failed, the files saved before are kept: {e:#}"
                        )));
                    }
                }
            }
            Command::Export(format) => match self.export_table(&format) {
                Ok(path) => {
                    self.record("export", "qtable", "", &path.display().to_string())?;
                    let _ = self.events.try_send(Event::Saved(path));
                }
                Err(e) => {
                    let _ = self.events.try_send(Event::Log(format!("{e:#}")));
                }
            },
            Command::Snapshot => {
                let q = Arc::new(self.shown_table());
                let _ = self.events.try_send(Event::Snapshot(q));
            }
            Command::Replay => {
                let replay = self.replay(self.stopped.is_some());
                let _ = self.events.try_send(Event::Frames(replay));
            }
            Command::SetPace(pace) => {
                self.pacer.set(pace);
                self.send_progress(true);
            }
            Command::Quit => {
                self.stopped = Some("quit");
                self.record("quit", "", "", "")?;
            }
        }
        Ok(())
    }

    fn set_param(&mut self, param: Param, value: f64) -> Result<()> {
        let (lo, hi) = param.range();
        let value = value.clamp(lo, hi);
        let (old, value) = match param {
            Param::Alpha => {
                let old = self.alpha.value();
                self.alpha.set_constant(value);
                (old, value)
            }
            Param::Epsilon => {
                let old = self.epsilon.value();
                self.epsilon.set_constant(value);
                (old, value)
            }
            Param::Gamma => (self.learner.set_gamma(value), value),
            _ => match self.learner.set_own(param, value) {
                Some(applied) => applied,
                None => {
                    let _ = self.events.try_send(Event::Log(format!(
                        "{} is not a parameter of {}",
                        param.name(),
                        self.config.agent.kind.title()
                    )));
                    return Ok(());
                }
            },
        };
        if matches!(param, Param::Alpha | Param::Epsilon) {
            self.dynamic = self.alpha.spec().per_step()
                || self.alpha.spec().per_visit()
                || self.epsilon.spec().per_step()
                || self.epsilon.spec().per_visit();
        }
        self.record("set", param.name(), &old.to_string(), &value.to_string())?;
        self.send_progress(true);
        Ok(())
    }

    /// Writes a change to `events.csv` and tells the watcher.
    fn record(&mut self, what: &str, key: &str, old: &str, new: &str) -> Result<()> {
        let wall = self.started.elapsed().as_secs_f64();
        self.run
            .event(self.episodes, self.steps, what, key, old, new, wall)?;
        let change = Change {
            episode: self.episodes,
            steps: self.steps,
            what: if key.is_empty() {
                what.to_string()
            } else {
                format!("{what} {key}")
            },
            old: old.to_string(),
            new: new.to_string(),
        };
        let _ = self.events.try_send(Event::Applied(change));
        Ok(())
    }

    fn pause_clock(&mut self) {
        if self.clock_running {
            self.train_time += self.segment.elapsed();
        }
        self.clock_running = false;
    }

    fn resume_clock(&mut self) {
        if !self.clock_running {
            self.segment = Instant::now();
            self.clock_running = true;
        }
    }

    fn train_seconds(&self) -> f64 {
        let open = if self.clock_running {
            self.segment.elapsed()
        } else {
            Duration::ZERO
        };
        (self.train_time + open).as_secs_f64()
    }

    fn progress(&self, chunk: Chunk) -> Progress {
        let secs = self.train_seconds();
        Progress {
            episodes: self.episodes,
            steps: self.steps,
            chunk,
            epsilon: self.epsilon.value(),
            alpha: self.alpha.value(),
            gamma: self.learner.gamma(),
            mean_last100: self.last100.mean(),
            steps_per_s: if secs > 0.0 {
                self.steps as f64 / secs
            } else {
                0.0
            },
            loss: None,
            wall_s: self.started.elapsed().as_secs_f64(),
            train_s: secs,
            running_s: self.running.seconds(),
            pace: self.pacer.pace(),
            curve: None,
            last_return: self.last_return,
            state: if self.stopped.is_some() {
                RunState::Done
            } else if self.paused && !self.step_once {
                RunState::Paused
            } else {
                RunState::Running
            },
            budget: self.budget,
            own: self.learner.own_params(),
        }
    }

    /// Sends the episodes since the last event; if the channel is full, keeps them for the
    /// next try (so none are lost and training never waits). `state_change` sends even an
    /// empty chunk.
    fn send_progress(&mut self, state_change: bool) {
        let chunk = std::mem::take(&mut self.progress_chunk);
        let mut p = self.progress(chunk);
        let (sum, n) = std::mem::take(&mut self.progress_loss);
        p.loss = (n > 0).then(|| sum / n as f64);
        if let Some(old) = self.unsent.take() {
            let mut merged = old.chunk;
            merged.merge(&p.chunk);
            p.chunk = merged;
        }
        if p.chunk.episodes == 0 && !state_change {
            self.last_progress = Instant::now();
            return;
        }
        // The points changed since the event before (given back to the curve if it does not
        // fit in the channel, to go with the next one).
        p.curve = self.curve.take_update();
        match self.events.try_send(Event::Progress(p)) {
            Ok(()) => {}
            Err(TrySendError::Full(Event::Progress(mut p))) => {
                if let Some(u) = p.curve.take() {
                    self.curve.resend_from(u.from);
                }
                self.unsent = Some(p);
            }
            Err(_) => {}
        }
        self.last_progress = Instant::now();
    }

    // ------------------------------------------------------------------------ evaluation

    fn evaluate_now(&mut self, episodes: u64) -> EvalResult {
        let (max_steps, seed, epsilon) = (
            self.config.eval.max_steps,
            self.eval_seed,
            self.config.eval.epsilon,
        );
        match &self.learner {
            Learner::Table(agent) => {
                let q = agent.q_table();
                let policy = Policy {
                    kind: agent.kind(),
                    q: &q,
                    epsilon,
                };
                evaluate(
                    self.eval_env.as_mut(),
                    &self.map,
                    &policy,
                    episodes,
                    max_steps,
                    seed,
                )
            }
            Learner::Model(m) => {
                // A copy acts: evaluating must not touch the learner's caches.
                let mut m = m.clone();
                model_run::evaluate_model(
                    self.eval_env.as_mut(),
                    &mut m,
                    episodes,
                    max_steps,
                    seed,
                    epsilon,
                )
            }
        }
    }

    /// The table the screen shows: the Q-table, or a model's values on its grid.
    fn shown_table(&mut self) -> QTable {
        match (&mut self.learner, &self.grid) {
            (Learner::Table(agent), _) => agent.q_table().into_owned(),
            (Learner::Model(m), Some(grid)) => grid.table(m),
            (Learner::Model(m), None) => QTable::new(1, m.n_actions(), 0.0),
        }
    }

    fn periodic_eval(&mut self) -> Result<()> {
        self.pause_clock();
        let episodes = self
            .config
            .eval
            .periodic_episodes
            .unwrap_or(self.config.eval.episodes)
            .max(1);
        let result = self.evaluate_now(episodes);
        if self.q_star.is_none()
            && let Some(model) = self.eval_env.model()
        {
            let plan = planning::value_iteration(model, self.learner.gamma(), 1e-10, 100_000);
            self.q_star = Some(plan.q);
        }
        let q_rmse = match (&self.q_star, self.learner.q_table()) {
            (Some(q_star), Some(q)) => Some(rmse(&q, q_star)),
            _ => None,
        };
        self.run.eval_row(
            self.episodes,
            self.steps,
            result.episodes,
            result.mean_return,
            result.std_return,
            result.mean_length,
            result.success_rate,
            q_rmse,
            self.started.elapsed().as_secs_f64(),
        )?;
        self.pending_eval = Some((result.mean_return, result.success_rate, q_rmse));
        if let Some(target) = self.config.train.stop_eval
            && self.stopped.is_none()
            && result.mean_return >= target
        {
            self.stopped = Some("stop_eval");
        }
        let _ = self.events.try_send(Event::Evaluated(EvalPoint {
            episode: self.episodes,
            steps: self.steps,
            result,
            q_rmse,
        }));
        self.resume_clock();
        Ok(())
    }

    /// One greedy episode with the current table (or model), frame by frame, and its return.
    fn play_greedy(&mut self) -> (Vec<View>, f64, bool) {
        let mut model = match &self.learner {
            Learner::Model(m) => Some(m.clone()),
            Learner::Table(_) => None,
        };
        let q = self.learner.q_table().map(|q| q.into_owned());
        let random = self.config.agent.kind == AgentKind::Random;
        let n_actions = self.spec.n_actions();
        let mut replay_rng = Rng::seed_from_u64(self.episodes ^ REPLAY_SALT);
        let env = self.eval_env.as_mut();
        let mut obs = env.reset(None);
        let mut frames = vec![env.view()];
        let mut ret = 0.0;
        let mut success = false;
        let cap = if env.spec().max_episode_steps.is_some() {
            MAX_FRAMES
        } else {
            MAX_FRAMES_UNLIMITED
        };
        while frames.len() < cap {
            let a = match (&q, &mut model) {
                _ if random => {
                    use rand::RngExt;
                    // Its own generator: watching must not change what training draws.
                    replay_rng.random_range(0..n_actions)
                }
                (_, Some(m)) => m.greedy(&model_run::as_f64(&obs)),
                (Some(q), None) => q.argmax(self.map.index(&obs)),
                (None, None) => 0,
            };
            let step = env.step(a);
            ret += step.reward;
            frames.push(env.view());
            if step.done() {
                success = self.spec.success.judge(&step);
                break;
            }
            obs = step.obs;
        }
        (frames, ret, success)
    }

    /// What this run's tables are checked against and labelled with.
    fn table_context(&self) -> crate::io::table_file::TableContext {
        let label = match &self.config.preset {
            Some(p) => format!("preset {p}"),
            None => "this run".to_string(),
        };
        self.map.table_context(&self.spec, &label)
    }

    /// Saves what the run learned: the Q-table (`qtable.npy`), or a model's parameters
    /// (`model.json`).
    fn save_table(&self) -> Result<std::path::PathBuf> {
        match &self.learner {
            Learner::Table(_) => self.export_table("npy"),
            Learner::Model(_) if self.poisoned => {
                anyhow::bail!(
                    "the model's weights are not finite; the model saved before stays on disk"
                )
            }
            Learner::Model(m) => {
                let path = self.run.path().join(MODEL_FILE);
                let mut text = serde_json::to_string(m).context("cannot encode the model")?;
                text.push('\n');
                crate::io::write_atomic(&path, text.as_bytes())?;
                Ok(path)
            }
        }
    }

    fn export_table(&self, format: &str) -> Result<std::path::PathBuf> {
        use crate::io::table_file::{Format, write};
        let format = Format::parse(format)?;
        let Some(q) = self.learner.q_table() else {
            anyhow::bail!(
                "a {} run has no Q-table to export; its model is saved as {MODEL_FILE} (press s)",
                self.config.agent.kind.name()
            );
        };
        let path = self
            .run
            .path()
            .join(format!("qtable.{}", format.extension()));
        write(&path, &q, format, &self.table_context())?;
        Ok(path)
    }

    // ------------------------------------------------------------------------ endings

    fn plan(&mut self) -> Result<Summary> {
        let model = self
            .eval_env
            .model()
            .context("this environment has no transition model")?
            .clone();
        let a = self.config.agent.clone();
        let plan: Plan = match a.kind {
            AgentKind::PolicyIteration => {
                planning::policy_iteration(&model, a.gamma, a.theta, a.max_iterations)
            }
            _ => planning::value_iteration(&model, a.gamma, a.theta, a.max_iterations),
        };
        let v_start = planning::start_value(&model, &plan.v);
        self.record(
            "planned",
            a.kind.name(),
            "",
            &format!("{} iterations, V(start) {v_start}", plan.iterations),
        )?;
        self.learner = Learner::Table(TdAgent::from_table(a.kind, plan.q.clone(), a.gamma));
        self.stopped = Some("planned");
        let planning = PlanningSummary {
            v_start,
            iterations: plan.iterations,
            sweeps: plan.sweeps,
            converged: plan.converged,
            wall_s: plan.wall_s,
        };
        self.finish(Some(planning))
    }

    fn finish(&mut self, planning: Option<PlanningSummary>) -> Result<Summary> {
        self.pause_clock();
        if self.row_chunk.episodes > 0 {
            self.write_row()?;
        }
        let eval_clock = Instant::now();
        let eval =
            (self.config.eval.episodes > 0).then(|| self.evaluate_now(self.config.eval.episodes));
        let eval_wall_s = eval.as_ref().map(|_| eval_clock.elapsed().as_secs_f64());
        // Weights that are no longer numbers are not saved: the last good model stays.
        if !self.poisoned {
            self.save_table()?;
        }
        let secs = self.train_time.as_secs_f64();
        let summary = Summary {
            preset: self.config.preset.clone(),
            env: self.spec.id.clone(),
            agent: self.config.agent.kind.name().to_string(),
            seed: self.config.train.seed,
            episodes: self.episodes,
            steps: self.steps,
            wall_s: secs,
            steps_per_s: if secs > 0.0 {
                self.steps as f64 / secs
            } else {
                0.0
            },
            train_mean_return_last100: self.last100.mean(),
            stopped: self.stopped.unwrap_or("budget").to_string(),
            fault: self.fault.clone(),
            eval,
            eval_wall_s,
            planning,
            run_dir: self.run.path().display().to_string(),
        };
        let stopped = summary.stopped.clone();
        self.record("finish", "stopped", "", &stopped)?;
        self.run.flush()?;
        self.run
            .write_summary(&(serde_json::to_string_pretty(&summary)? + "\n"))?;
        self.running.hold();
        self.send_progress(true);
        self.send_final();
        let _ = self.events.send(Event::Finished(Box::new(summary.clone())));
        Ok(summary)
    }
}

fn budget_text(b: Budget) -> String {
    match b {
        Budget::Episodes(e) => format!("{e} episodes"),
        Budget::Steps(s) => format!("{s} steps"),
        Budget::None => "none".to_string(),
    }
}

/// Runs the episode `ep` for at most `max_steps` steps (starting it if needed); returns whether
/// it ended. This is the loop every training step goes through.
#[inline(never)]
fn advance<E: Env, const RULE: u8>(
    env: &mut E,
    t: &mut Trainer,
    ep: &mut Episode,
    seed: Option<u64>,
    max_steps: u64,
) -> bool {
    let Learner::Table(agent) = &mut t.learner else {
        unreachable!("model agents train in advance_model");
    };
    let dynamic = t.dynamic;
    let mut eps = t.epsilon.value();
    let mut alpha = t.alpha.value();
    if !ep.active {
        let obs = env.reset(seed);
        ep.s = t.map.index(&obs);
        if dynamic {
            eps = schedule_at(&t.epsilon, agent.visits(ep.s), t.steps);
        }
        ep.a = agent.act(ep.s, eps, &mut t.rng);
        ep.ret = 0.0;
        ep.len = 0;
        ep.active = true;
    }
    let (mut s, mut a) = (ep.s, ep.a);
    let mut n = 0u64;
    // The generator and the return live in registers for the stretch: written through `t`
    // and `ep`, every table store could alias them and each step would reload them.
    let mut rng = t.rng.clone();
    let mut ret = ep.ret;
    let ended = loop {
        let step = env.step(a);
        n += 1;
        ret += step.reward;
        let s2 = t.map.index(&step.obs);
        if dynamic {
            let steps = t.steps + n;
            eps = schedule_at(&t.epsilon, agent.visits(s2), steps);
            alpha = schedule_at(&t.alpha, agent.visits(s), steps);
        }
        let a2 = agent.step::<RULE>(
            (s, a, step.reward, s2),
            step.terminated,
            alpha,
            eps,
            &mut rng,
        );
        s = s2;
        a = a2;
        if step.done() {
            t.last_success = t.spec.success.judge(&step);
            break true;
        }
        if n >= max_steps {
            break false;
        }
    };
    t.rng = rng;
    ep.ret = ret;
    ep.s = s;
    ep.a = a;
    close_stretch(t, ep, n, ended)
}

/// After a stretch of `n` steps: the counters, and whether the episode is still open.
#[inline]
fn close_stretch(t: &mut Trainer, ep: &mut Episode, n: u64, ended: bool) -> bool {
    ep.len += n;
    t.steps += n;
    t.since_check.1 += n;
    if ended {
        ep.active = false;
    }
    ended
}

/// One line on a refused update: where, what it would have written, and which parameter to
/// change (the discount or the rewards when the target itself is not a number, else the step
/// size).
fn describe_fault(
    f: &crate::agent::Fault,
    alpha: f64,
    gamma: f64,
    episodes: u64,
    steps: u64,
) -> String {
    let advice = if f.target.is_finite() {
        format!(
            "lower agent.alpha (now {alpha}) or make the rewards smaller (agent.gamma is {gamma})"
        )
    } else {
        format!(
            "make the rewards smaller or lower agent.gamma (now {gamma}; agent.alpha is {alpha})"
        )
    };
    format!(
        "Q[{}, {}] would have become {} in episode {} (step {}; value {:e}, target {:e}): the \
         update was refused and the table kept finite; {advice}",
        f.state,
        f.action,
        f.would_be,
        episodes + 1,
        steps,
        f.value,
        f.target
    )
}

/// A schedule's value for a state with `visits` visits at total step `steps`.
#[inline]
fn schedule_at(s: &Schedule, visits: u32, steps: u64) -> f64 {
    if s.spec().per_visit() {
        s.at_visits(visits)
    } else {
        s.at_step(steps)
    }
}

/// [`advance`] for a model agent: the same episode bookkeeping, the agent reading the
/// observation itself.
#[inline(never)]
fn advance_model<E: Env>(
    env: &mut E,
    t: &mut Trainer,
    ep: &mut Episode,
    seed: Option<u64>,
    max_steps: u64,
) -> bool {
    let Learner::Model(agent) = &mut t.learner else {
        unreachable!("table agents train in advance");
    };
    let mut explore = Explore {
        epsilon: t.epsilon.value(),
        alpha: t.alpha.value(),
    };
    let mut obs = Vec::with_capacity(crate::env::MAX_OBS_DIM);
    let mut next = Vec::with_capacity(crate::env::MAX_OBS_DIM);
    model_run::fill(&mut obs, &ep.obs);
    if !ep.active {
        ep.obs = env.reset(seed);
        model_run::fill(&mut obs, &ep.obs);
        if t.dynamic {
            explore.epsilon = schedule_at(&t.epsilon, 0, t.steps);
        }
        ep.a = agent.start(&obs, &explore, &mut t.rng);
        ep.ret = 0.0;
        ep.len = 0;
        ep.active = true;
    }
    let mut a = ep.a;
    let mut n = 0u64;
    let ended = loop {
        let step = env.step(a);
        n += 1;
        ep.ret += step.reward;
        model_run::fill(&mut next, &step.obs);
        if t.dynamic {
            let steps = t.steps + n;
            explore.epsilon = schedule_at(&t.epsilon, 0, steps);
            explore.alpha = schedule_at(&t.alpha, 0, steps);
        }
        let tr = Transition {
            obs: &obs,
            action: a,
            reward: step.reward,
            next: &next,
            terminated: step.terminated,
        };
        let (a2, loss) = agent.step(&tr, &explore, &mut t.rng);
        if let Some(l) = loss {
            t.loss.0 += l;
            t.loss.1 += 1;
            t.progress_loss.0 += l;
            t.progress_loss.1 += 1;
            t.curve_loss.0 += l;
            t.curve_loss.1 += 1;
        }
        a = a2;
        std::mem::swap(&mut obs, &mut next);
        ep.obs = step.obs;
        if step.done() {
            if let Some(l) = agent.end_episode(&explore) {
                t.loss.0 += l;
                t.loss.1 += 1;
                t.progress_loss.0 += l;
                t.progress_loss.1 += 1;
                t.curve_loss.0 += l;
                t.curve_loss.1 += 1;
            }
            t.last_success = t.spec.success.judge(&step);
            break true;
        }
        if n >= max_steps {
            break false;
        }
    };
    ep.a = a;
    close_stretch(t, ep, n, ended)
}
