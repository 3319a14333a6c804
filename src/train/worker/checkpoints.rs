//! Checkpoints and the way back: the whole training state written between two stretches of
//! steps, put back in place for `--resume`, and what is left after an error or a panic.

use super::*;

impl Trainer {
    /// The whole training state, as it stands between two stretches of steps.
    pub(super) fn checkpoint<E: Env>(&mut self, env: &E) -> Result<std::path::PathBuf> {
        // Writing it is not training: the clock stops, as for an evaluation.
        self.pause_clock();
        let written = self.write_checkpoint(env);
        self.resume_clock();
        written
    }

    /// After an error that ended the run (most often a write the disk refused): the
    /// streamed files are cut back to whole lines, and a full disk is said as such, with the
    /// way back.
    pub(super) fn after_error(&mut self, e: anyhow::Error) -> anyhow::Error {
        let cut = self.run.cut_torn_tails();
        let full = crate::io::is_disk_full(&e);
        if !full {
            return e;
        }
        let dir = self.run.path().display().to_string();
        let back = if self
            .run
            .path()
            .join(crate::train::checkpoint::FILE)
            .exists()
        {
            format!(
                "free some space, then go on with `rltui --resume {dir}` (its last checkpoint is whole)"
            )
        } else {
            "free some space and start the run again".to_string()
        };
        // Whole only if every cut went through; otherwise which file is not.
        let state = match cut {
            Ok(()) => "every file there is whole".to_string(),
            Err(c) => format!("{c:#}"),
        };
        anyhow::anyhow!(
            "{e:#}: the disk under {dir} is full; training stopped after episode {} and {state}; \
             {back}",
            self.episodes
        )
    }

    /// After a panic in the loop: the episode in progress is dropped (its steps were half
    /// counted), and if what is left still fits together it is checkpointed, so the run can
    /// be resumed from its last finished episode.
    pub(super) fn after_panic<E: Env>(&mut self, env: &E, message: &str) -> anyhow::Error {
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

    pub(super) fn write_checkpoint<E: Env>(&mut self, env: &E) -> Result<std::path::PathBuf> {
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
            last100: self.returns.last100.clone(),
            stop_window: self.returns.stop_window.clone(),
            row_chunk: self.returns.row,
            loss: self.losses.row,
            pending_eval: self.pending_eval,
            next_eval: self.next_eval,
            next_change: self.next_change,
            key_changes: self.key_changes.clone(),
            last_success: self.last_success,
            train_s: self.train_seconds(),
            wall_s: self.clocks.started.elapsed().as_secs_f64(),
            files: self.run.lengths()?,
        };
        ckp.save(self.run.path())
    }

    /// The windows `metrics.csv` holds, as a screen's history takes them.
    pub(super) fn past_windows(&mut self) -> Result<Vec<crate::train::PastWindow>> {
        let mut last = 0;
        Ok(self
            .run
            .metrics_rows()?
            .into_iter()
            .map(|r| {
                let w = crate::train::PastWindow::from_row(&r, last);
                last = r.episode;
                w
            })
            .collect())
    }

    /// Puts a checkpoint's state in place of a fresh run's.
    pub(super) fn restore<E: Env>(&mut self, ckp: Checkpoint, env: &mut E) -> Result<()> {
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
        self.returns.last100 = ckp.last100;
        self.returns.stop_window = ckp.stop_window;
        self.returns.row = ckp.row_chunk;
        self.losses.row = ckp.loss;
        self.pending_eval = ckp.pending_eval;
        self.next_eval = ckp.next_eval;
        self.next_change = ckp.next_change;
        self.key_changes = ckp.key_changes.clone();
        self.last_success = ckp.last_success;
        self.clocks.train.set(ckp.train_s);
        let now = Instant::now();
        self.clocks.started = now
            .checked_sub(Duration::from_secs_f64(ckp.wall_s.max(0.0)))
            .unwrap_or(now);
        self.clocks.running.set(ckp.train_s);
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
}
