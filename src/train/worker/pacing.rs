//! What a watched run adds to training: keeping a pace, the training episode shown step by
//! step at a watching pace, the curve at the chart's resolution, honest clocks, and the final
//! state (table and greedy replay) sent when a run ends. None of it changes what is learned:
//! pacing only waits, and a change asked for in the middle of an episode takes effect at the
//! episode's end, where a replay of the run through `train.changes` applies it too.

use std::sync::Arc;
use std::time::{Duration, Instant};

use anyhow::Result;
use crossbeam_channel::RecvTimeoutError;

use super::{Episode, Trainer};
use crate::env::Env;
use crate::train::Learner;
use crate::train::history::{CURVE_POINTS, History};
use crate::train::protocol::{Command, Event, LiveStep, Pace, Replay};

/// Time measured in stretches: a stopwatch that can be held and started again.
#[derive(Clone, Debug)]
pub(super) struct Stopwatch {
    total: Duration,
    since: Option<Instant>,
}

impl Stopwatch {
    pub(super) fn started() -> Stopwatch {
        Stopwatch {
            total: Duration::ZERO,
            since: Some(Instant::now()),
        }
    }

    pub(super) fn hold(&mut self) {
        if let Some(t) = self.since.take() {
            self.total += t.elapsed();
        }
    }

    pub(super) fn start(&mut self) {
        if self.since.is_none() {
            self.since = Some(Instant::now());
        }
    }

    pub(super) fn seconds(&self) -> f64 {
        (self.total + self.since.map_or(Duration::ZERO, |t| t.elapsed())).as_secs_f64()
    }

    pub(super) fn set(&mut self, secs: f64) {
        self.total = Duration::from_secs_f64(secs.max(0.0));
        if self.since.is_some() {
            self.since = Some(Instant::now());
        }
    }
}

impl Trainer {
    /// Whether the run is paced at all.
    pub(super) fn paced(&self) -> bool {
        self.pacer.pace() != Pace::Max
    }

    /// Applies a command, or keeps a parameter change asked for in the middle of an episode
    /// for the episode's end.
    pub(super) fn take<E: Env>(&mut self, cmd: Command, env: &mut E, mid: bool) -> Result<()> {
        if mid && matches!(cmd, Command::Set(..)) {
            self.control.deferred.push(cmd);
            return Ok(());
        }
        self.apply(cmd, env)
    }

    /// The changes that waited for an episode's end.
    pub(super) fn apply_deferred<E: Env>(&mut self, env: &mut E) -> Result<()> {
        for cmd in std::mem::take(&mut self.control.deferred) {
            self.apply(cmd, env)?;
        }
        Ok(())
    }

    /// After `episodes` episodes and `steps` steps: waits as long as the pace asks, taking the
    /// commands that arrive meanwhile (a pause holds here, at a step pace even mid-episode).
    pub(super) fn keep_pace<E: Env>(
        &mut self,
        env: &mut E,
        episodes: u64,
        steps: u64,
        mid: bool,
    ) -> Result<()> {
        let Some(mut wait) = self.pacer.account(episodes, steps) else {
            return Ok(());
        };
        self.pause_clock();
        loop {
            match self.cmd.recv_timeout(wait) {
                Ok(cmd) => {
                    self.take(cmd, env, mid)?;
                    if self.stopped.is_some() {
                        break;
                    }
                    if self.control.paused && !self.control.step_once {
                        self.look(env, mid)?;
                        self.pacer.restart();
                        break;
                    }
                }
                Err(RecvTimeoutError::Timeout) => break,
                Err(RecvTimeoutError::Disconnected) => {
                    self.apply(Command::Quit, env)?;
                    break;
                }
            }
            wait = self.pacer.remaining();
            if wait.is_zero() || !self.paced() {
                break;
            }
        }
        self.resume_clock();
        // A watching pace reports every step (its steps and clocks), not only finished
        // episodes.
        if self.pacer.pace().shows_training() {
            self.send_progress(true);
        }
        Ok(())
    }

    /// Whether the move about to be made in `ep` is exploratory (not a greedy action).
    pub(super) fn exploring(&self, ep: &Episode) -> Option<bool> {
        if !ep.active {
            return None;
        }
        match &self.learner {
            Learner::Table(agent) => {
                let q = agent.q_table();
                Some(q.row(ep.s)[ep.a] < q.max(ep.s))
            }
            Learner::Model(_) => None,
        }
    }

    /// Sends the training episode's state after a step, at a watching pace.
    pub(super) fn send_live<E: Env>(
        &mut self,
        env: &E,
        ep: &Episode,
        episode: u64,
        explored: Option<bool>,
        ended: bool,
    ) {
        let step = LiveStep {
            view: env.view(),
            episode,
            step: ep.len,
            epsilon: self.epsilon.value(),
            explored,
            ret: ep.ret,
            done: ended,
        };
        let _ = self.events.try_send(Event::Live(step));
    }

    /// A finished run's final state, for a screen: the table that was saved and a greedy
    /// episode of the final policy. Sent blocking, so neither is dropped.
    pub(super) fn send_final(&mut self) {
        if !self.control.linger {
            return;
        }
        let q = Arc::new(self.shown_table());
        let _ = self.events.send(Event::Snapshot(q));
        let replay = self.replay(true);
        let _ = self.events.send(Event::Frames(replay));
    }

    /// Rebuilds the curve of a resumed run from its `metrics.csv` rows, so the screen draws it
    /// from episode 1.
    pub(super) fn rebuild_curve(&mut self) -> Result<()> {
        // Points as wide as the folder's rows, so the episodes after the resume fill points
        // of the same width.
        self.curve = History::new(CURVE_POINTS, self.metrics_every);
        for w in self.past_windows()? {
            self.curve
                .push(w.episode, &w.chunk, w.epsilon, w.alpha, w.loss);
        }
        self.curve.mark_all();
        Ok(())
    }

    /// A greedy episode played on the evaluation environment, with what it shows.
    pub(super) fn replay(&mut self, final_policy: bool) -> Replay {
        let (frames, ret, success) = self.play_greedy();
        Replay {
            frames,
            episode: self.episodes,
            final_policy,
            ret,
            success,
        }
    }
}
