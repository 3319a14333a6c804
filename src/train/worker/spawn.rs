//! Starting a worker: the handle a screen or a headless reader holds, and the thread that
//! makes the run's environment and trains on it, compiled for its concrete type.

use super::*;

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
        .name(crate::train::panics::WORKER_THREAD.into())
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
        t.control.linger = self.linger;
        t.pacer = Pacer::new(self.pace);
        t.stop = self.stop;
        if let Some(ckp) = self.resume {
            t.restore(*ckp, &mut env)?;
            // The config written at the start was the checkpoint's own: it lists again the
            // changes made by key before it, and the budget as it stands.
            t.rewrite_config();
        }
        // After a restore: the event file's first row counts from the episodes before it.
        t.run.tensorboard_from(t.episodes);
        match std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| t.run(&mut env))) {
            Ok(Err(e)) => Err(t.after_error(e)),
            Ok(result) => result,
            Err(payload) => Err(t.after_panic(&env, &crate::train::panics::message(&*payload))),
        }
    }
}
