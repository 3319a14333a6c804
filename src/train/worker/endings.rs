//! How a run ends: a planner's plan, or training's last row, the final evaluation, the saved
//! table, the summary, and (for a screen) the final state.

use super::*;

impl Trainer {
    pub(super) fn plan(&mut self) -> Result<Summary> {
        let model = self
            .eval_env
            .model()
            .context("this environment has no transition model")?
            .clone();
        let a = self.config.agent.clone();
        let stop = self.stop.clone();
        let stop = move || stop.raised();
        let Family::Planner(solve) = a.kind.spec().family else {
            anyhow::bail!("{} is no planner", a.kind.name());
        };
        let plan: Plan = solve(&model, a.gamma, a.theta, a.max_iterations, &stop);
        let v_start = planning::start_value(&model, &plan.v);
        self.record(
            EventKind::Planned,
            a.kind.name(),
            "",
            &format!("{} iterations, V(start) {v_start}", plan.iterations),
        )?;
        self.learner = Learner::Table(TdAgent::from_table(a.kind, plan.q.clone(), a.gamma));
        self.stopped = Some(if plan.stopped {
            StopReason::Quit
        } else {
            StopReason::Planned
        });
        let planning = PlanningSummary {
            v_start,
            iterations: plan.iterations,
            sweeps: plan.sweeps,
            converged: plan.converged,
            wall_s: plan.wall_s,
        };
        self.finish(Some(planning))
    }

    pub(super) fn finish(&mut self, planning: Option<PlanningSummary>) -> Result<Summary> {
        self.pause_clock();
        if self.returns.row.episodes > 0 {
            self.write_row()?;
        }
        // The table first: what was learned is on disk before the test of it, which a stop
        // may cut short.
        // Weights that are no longer numbers are not saved: the last good model stays.
        if !self.poisoned {
            self.save_table()?;
        }
        // A stop that ended training (a quit, a signal) was carried out: the test of what was
        // learned runs on the policy it stopped with (milliseconds for a table), and a stop
        // from here on (a second q, a signal) cuts it short, as one during the test always did
        // (issue 42: a quit at episode 600 left "test stopped after 1 of 200 episodes"). A
        // stop that came after training ended by itself is for the test, and is kept.
        if self.stopped == Some(StopReason::Quit) {
            self.stop.lower();
        }
        let eval_clock = Instant::now();
        let eval =
            (self.config.eval.episodes > 0).then(|| self.evaluate_now(self.config.eval.episodes));
        let eval_wall_s = eval.as_ref().map(|_| eval_clock.elapsed().as_secs_f64());
        let secs = self.train_seconds();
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
            train_mean_return_last100: self.returns.last100.mean(),
            stopped: self.stopped.unwrap_or(StopReason::Budget),
            fault: self.fault.clone(),
            eval,
            eval_wall_s,
            planning,
            run_dir: self.run.path().display().to_string(),
            program: None,
        };
        let stopped = summary.stopped;
        self.record(EventKind::Finish, "stopped", "", stopped.as_str())?;
        self.run.flush()?;
        self.run
            .write_summary(&(serde_json::to_string_pretty(&summary)? + "\n"))?;
        self.clocks.running.hold();
        self.send_progress(true);
        self.send_final();
        let _ = self.events.send(Event::Finished(Box::new(summary.clone())));
        Ok(summary)
    }
}
