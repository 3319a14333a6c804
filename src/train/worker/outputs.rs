//! What a run shows and saves of what it learned: evaluations (final and periodic), the table
//! the screen draws, greedy replays, and the Q-table or model files.

use super::*;

impl Trainer {
    pub(super) fn evaluate_now(&mut self, episodes: u64) -> EvalResult {
        let (max_steps, seed, epsilon) = (
            self.config.eval.max_steps,
            self.eval_seed,
            self.config.eval.epsilon,
        );
        match &self.learner {
            Learner::Table(agent) => {
                let q = agent.q_table();
                let policy = Policy {
                    uniform: agent.kind().acts_uniformly(),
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
                    &self.stop,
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
                    &self.stop,
                )
            }
        }
    }

    /// The table the screen shows: the Q-table, or a model's values on its grid.
    pub(super) fn shown_table(&mut self) -> QTable {
        match (&mut self.learner, &self.grid) {
            (Learner::Table(agent), _) => agent.q_table().into_owned(),
            (Learner::Model(m), Some(grid)) => grid.table(m),
            (Learner::Model(m), None) => QTable::new(1, m.n_actions(), 0.0),
        }
    }

    pub(super) fn periodic_eval(&mut self) -> Result<()> {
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
            let stop = self.stop.clone();
            let plan = planning::value_iteration(
                model,
                self.learner.gamma(),
                1e-10,
                100_000,
                &move || stop.raised(),
            );
            // A plan a stop cut short is no Q*: the RMSE against it would mean nothing.
            self.q_star = (!plan.stopped).then(|| (plan.q, model.acting_states()));
        }
        let (q_rmse, q_rmse_reachable) = match (&self.q_star, self.learner.q_table()) {
            (Some((q_star, acting)), Some(q)) => {
                (Some(rmse(&q, q_star)), Some(rmse_over(&q, q_star, acting)))
            }
            _ => (None, None),
        };
        self.run.eval_row(
            self.episodes,
            self.steps,
            result.episodes,
            result.mean_return,
            result.std_return,
            result.mean_length,
            result.success_rate,
            [q_rmse, q_rmse_reachable],
            self.clocks.started.elapsed().as_secs_f64(),
        )?;
        self.pending_eval = Some(EvalFigures {
            mean_return: result.mean_return,
            success_rate: result.success_rate,
            q_rmse,
            q_rmse_reachable,
            mean_length: Some(result.mean_length),
        });
        if let Some(target) = self.config.train.stop_eval
            && self.stopped.is_none()
            && result.mean_return >= target
        {
            self.stopped = Some(StopReason::StopEval);
        }
        let _ = self.events.try_send(Event::Evaluated(EvalPoint {
            episode: self.episodes,
            steps: self.steps,
            result,
            q_rmse,
            q_rmse_reachable,
        }));
        self.resume_clock();
        Ok(())
    }

    /// One greedy episode with the current table (or model), frame by frame, and its return.
    pub(super) fn play_greedy(&mut self) -> (Vec<View>, f64, bool) {
        let mut model = match &self.learner {
            Learner::Model(m) => Some(m.clone()),
            Learner::Table(_) => None,
        };
        let q = self.learner.q_table().map(|q| q.into_owned());
        let random = self.config.agent.kind.acts_uniformly();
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
    pub(super) fn table_context(&self) -> crate::io::table_file::TableContext {
        let label = match &self.config.preset {
            Some(p) => format!("preset {p}"),
            None => "this run".to_string(),
        };
        self.map.table_context(&self.spec, &label)
    }

    /// Saves what the run learned: the Q-table (`qtable.npy`), or a model's parameters
    /// (`model.json`).
    pub(super) fn save_table(&self) -> Result<std::path::PathBuf> {
        match &self.learner {
            Learner::Table(_) => self.write_table(Format::Npy, "qtable.npy".into()),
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

    /// Exports the table as it is now, named with its episode: a table exported mid-run is
    /// not the final table, and stays beside it saying when it was taken.
    pub(super) fn export_table(&self, format: Format) -> Result<std::path::PathBuf> {
        let name = format!("qtable-ep{}.{}", self.episodes, format.extension());
        self.write_table(format, name)
    }

    fn write_table(&self, format: Format, name: String) -> Result<std::path::PathBuf> {
        use crate::io::table_file::write;
        let Some(q) = self.learner.q_table() else {
            anyhow::bail!(
                "a {} run has no Q-table to export; its model is saved as {MODEL_FILE} (press s)",
                self.config.agent.kind.name()
            );
        };
        let path = self.run.path().join(name);
        write(&path, &q, format, &self.table_context())?;
        Ok(path)
    }
}
