//! What the worker tells: progress events (merged while the channel is full, so none is lost
//! and training never waits), `metrics.csv` rows, `events.csv` lines, and the clocks the rates
//! are of.

use super::*;

impl Trainer {
    /// Writes a change to `events.csv` and tells the watcher.
    pub(super) fn record(
        &mut self,
        kind: EventKind,
        key: &str,
        old: &str,
        new: &str,
    ) -> Result<()> {
        let wall = self.clocks.started.elapsed().as_secs_f64();
        self.run
            .event(self.episodes, self.steps, kind.name(), key, old, new, wall)?;
        let change = Change {
            episode: self.episodes,
            steps: self.steps,
            kind,
            key: key.to_string(),
            old: old.to_string(),
            new: new.to_string(),
        };
        let _ = self.events.try_send(Event::Applied(change));
        Ok(())
    }

    pub(super) fn pause_clock(&mut self) {
        self.clocks.train.hold();
    }

    pub(super) fn resume_clock(&mut self) {
        self.clocks.train.start();
    }

    pub(super) fn train_seconds(&self) -> f64 {
        self.clocks.train.seconds()
    }

    pub(super) fn progress(&self, chunk: Chunk) -> Progress {
        let secs = self.train_seconds();
        Progress {
            episodes: self.episodes,
            steps: self.steps,
            chunk,
            epsilon: self.epsilon.value(),
            alpha: self.alpha.value(),
            gamma: self.learner.gamma(),
            mean_last100: self.returns.last100.mean(),
            mean_over: 100,
            steps_per_s: if secs > 0.0 {
                self.steps as f64 / secs
            } else {
                0.0
            },
            loss: None,
            wall_s: self.clocks.started.elapsed().as_secs_f64(),
            train_s: secs,
            running_s: self.clocks.running.seconds(),
            pace: self.pacer.pace(),
            curve: None,
            last_return: self.last_return,
            state: if self.stopped.is_some() {
                RunState::Done
            } else if self.control.paused && !self.control.step_once {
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
    pub(super) fn send_progress(&mut self, state_change: bool) {
        let chunk = std::mem::take(&mut self.returns.progress);
        let mut p = self.progress(chunk);
        p.loss = self.losses.progress.take_mean();
        if let Some(old) = self.unsent.take() {
            let mut merged = old.chunk;
            merged.merge(&p.chunk);
            p.chunk = merged;
        }
        if p.chunk.episodes == 0 && !state_change {
            self.clocks.last_progress = Instant::now();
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
        self.clocks.last_progress = Instant::now();
    }

    pub(super) fn write_row(&mut self) -> Result<()> {
        let c = std::mem::take(&mut self.returns.row);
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
            eval_return: eval.map(|e| e.mean_return),
            eval_success: eval.map(|e| e.success_rate),
            q_rmse: eval.and_then(|e| e.q_rmse),
            q_rmse_reachable: eval.and_then(|e| e.q_rmse_reachable),
            eval_length: eval.and_then(|e| e.mean_length),
            loss: self.losses.row.take_mean(),
            wall_s: self.clocks.started.elapsed().as_secs_f64(),
        })
    }
}
