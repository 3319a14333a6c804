//! The worker's side of the conversation: at episode boundaries (and, for long episodes or a
//! step pace, between stretches of steps) it looks at the command channel, applies what came,
//! and holds while paused; a replay of the run applies the recorded changes at the same places.

use super::*;

impl Trainer {
    /// Applies the config's changes due at this episode (a replay of a steered run).
    pub(super) fn scheduled_changes(&mut self) -> Result<()> {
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
    pub(super) fn boundary<E: Env>(&mut self, env: &mut E) -> Result<()> {
        if self.control.paused && !self.control.step_once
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
    pub(super) fn look<E: Env>(&mut self, env: &mut E, mid_episode: bool) -> Result<()> {
        self.since_check = (0, 0);
        let now = Instant::now();
        // Short runs report every look, so even a run that ends in a blink draws a curve of a
        // few hundred points; long ones a few dozen times a second.
        if now.duration_since(self.clocks.last_progress) >= PROGRESS_PERIOD
            || self.unsent.is_some()
            || self.check_every < CHECK_EVERY_EPISODES
        {
            self.send_progress(false);
        }
        // Whoever follows the folder from outside (`rltui watch`, another machine) sees the
        // rows within a second, not when a buffer happens to fill.
        if now.duration_since(self.clocks.last_flush) >= FLUSH_PERIOD {
            self.run.flush()?;
            self.clocks.last_flush = now;
        }
        loop {
            // At a step pace a pause holds mid-episode too: the person watches single steps.
            let holds = !mid_episode || self.pacer.pace().stretch().is_some();
            let waiting =
                self.control.paused && !self.control.step_once && holds && self.stopped.is_none();
            let cmd = if waiting {
                self.pause_clock();
                self.clocks.running.hold();
                let c = self.cmd.recv().unwrap_or(Command::Quit);
                self.resume_clock();
                self.clocks.running.start();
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

    pub(super) fn apply<E: Env>(&mut self, cmd: Command, env: &mut E) -> Result<()> {
        match cmd {
            Command::Pause => {
                if !self.control.paused {
                    self.control.paused = true;
                    self.send_progress(true);
                }
            }
            Command::Resume => {
                self.control.paused = false;
                self.control.step_once = false;
                self.send_progress(true);
            }
            Command::StepEpisode => {
                if self.control.paused {
                    self.control.step_once = true;
                }
            }
            Command::Set(param, value) => {
                if let Some(value) = self.set_param(param, value)? {
                    self.key_changes.push(crate::config::ScheduledChange {
                        episode: self.episodes,
                        key: param.name().to_string(),
                        value,
                    });
                    self.rewrite_config();
                }
            }
            Command::ExtendBudget(n) => {
                let old = self.budget;
                self.budget = match old {
                    Budget::Episodes(e) => Budget::Episodes(e.saturating_add(n)),
                    Budget::Steps(s) => Budget::Steps(s.saturating_add(n)),
                    Budget::None => Budget::None,
                };
                let (o, n) = (budget_text(old), budget_text(self.budget));
                self.record(EventKind::Extend, "budget", &o, &n)?;
                self.rewrite_config();
                self.send_progress(true);
            }
            Command::SetBudget(total) => {
                let old = self.budget;
                let done = match old {
                    Budget::Episodes(_) => self.episodes,
                    Budget::Steps(_) => self.steps,
                    Budget::None => u64::MAX,
                };
                if total <= done {
                    let _ = self.events.try_send(Event::Log(format!(
                        "the budget must stay above the {done} done"
                    )));
                    return Ok(());
                }
                self.budget = match old {
                    Budget::Episodes(_) => Budget::Episodes(total),
                    Budget::Steps(_) => Budget::Steps(total),
                    Budget::None => Budget::None,
                };
                let (o, n) = (budget_text(old), budget_text(self.budget));
                self.record(EventKind::Extend, "budget", &o, &n)?;
                self.rewrite_config();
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
                        self.record(EventKind::Save, what, "", &path.display().to_string())?;
                        self.record(
                            EventKind::Save,
                            "checkpoint",
                            "",
                            &ckp.display().to_string(),
                        )?;
                        let _ = self.events.try_send(Event::Saved(path));
                    }
                    Err(e) => {
                        let _ = self.events.try_send(Event::Log(format!(
                            "save failed, the files saved before are kept: {e:#}"
                        )));
                    }
                }
            }
            Command::Export(format) => match self.export_table(format) {
                Ok(path) => {
                    self.record(EventKind::Export, "qtable", "", &path.display().to_string())?;
                    let _ = self.events.try_send(Event::Log(format!(
                        "exported {} (the table at episode {})",
                        path.display(),
                        self.episodes
                    )));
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
                self.stopped = Some(StopReason::Quit);
                self.record(EventKind::Quit, "", "", "")?;
            }
        }
        Ok(())
    }

    /// `config.toml` as the run now stands: its own changes, then those made by key (each at
    /// the episode it took effect at), and the budget as extended, so `rltui --config
    /// RUN/config.toml` runs it again, changes included. A write that fails is said; the run
    /// goes on (events.csv has every change too).
    pub(super) fn rewrite_config(&mut self) {
        let config =
            crate::train::checkpoint::as_steered(&self.config, &self.key_changes, self.budget);
        if let Err(e) = self.run.write_config(&config.to_toml()) {
            let _ = self.events.try_send(Event::Log(format!(
                "config.toml could not be brought up to date ({e:#}); events.csv has every change"
            )));
        }
    }

    /// Sets `param` (within its range) and records it; `None` where nothing changed (a value
    /// it had already is no change: not recorded, not replayed).
    pub(super) fn set_param(&mut self, param: Param, value: f64) -> Result<Option<f64>> {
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
                    return Ok(None);
                }
            },
        };
        if old == value {
            let _ = self.events.try_send(Event::Log(format!(
                "{} is {value} already: nothing changed",
                param.name()
            )));
            return Ok(None);
        }
        if matches!(param, Param::Alpha | Param::Epsilon) {
            self.dynamic = self.alpha.spec().per_step()
                || self.alpha.spec().per_visit()
                || self.epsilon.spec().per_step()
                || self.epsilon.spec().per_visit();
        }
        self.record(
            EventKind::Set,
            param.name(),
            &old.to_string(),
            &value.to_string(),
        )?;
        self.send_progress(true);
        Ok(Some(value))
    }
}
