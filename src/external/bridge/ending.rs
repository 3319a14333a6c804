//! How a program's run ends: the last messages and lines taken in, whatever it left running
//! stopped, the table and the summary written; or, after a write the disk refused, the
//! program stopped within its grace and the files cut back to whole lines.

use super::*;

impl Bridge {
    /// Every message and line still on their way once the program has ended, then the
    /// summary; the connection is given a moment to deliver its last table.
    pub(super) fn finish(
        &mut self,
        status: std::process::ExitStatus,
        inbound: &Receiver<Inbound>,
        lines: &Receiver<OutputLine>,
    ) -> Result<Summary> {
        let until = Instant::now() + Duration::from_secs(2);
        while !self.closed && self.connected && Instant::now() < until {
            match inbound.recv_timeout(Duration::from_millis(50)) {
                Ok(m) => self.inbound(m)?,
                Err(crossbeam_channel::RecvTimeoutError::Timeout) => {}
                Err(_) => break,
            }
        }
        for m in inbound.try_iter() {
            self.inbound(m)?;
        }
        let left = self.end_program_tree();
        if left > 0 {
            self.problem(format!(
                "the program left {left} process{} running after it ended; rltui stopped {}",
                if left == 1 { "" } else { "es" },
                if left == 1 { "it" } else { "them" }
            ));
        }
        for l in lines.try_iter() {
            self.output(l);
        }
        if !self.connected {
            let why = match &self.no_path {
                Some(no) => format!(
                    "the program never connected to rltui (it created no rltui Monitor; and \
                     there was no RLTUI_SOCKET for a program that cannot inherit RLTUI_FD: {no})"
                ),
                None => {
                    "the program never connected to rltui (it created no rltui Monitor)".to_string()
                }
            };
            self.problem(why);
        }
        for p in std::mem::take(&mut self.pending) {
            let name = self.params[p.index].name();
            self.problem(format!(
                "the program never applied change {} (of {name}); events.csv does not record it",
                p.id
            ));
        }
        let (ended, _) = describe_exit(status);
        if let Some((shape, q, _)) = &self.table {
            let (shape, q) = (shape.clone(), q.clone());
            let path =
                record::write_table(self.run.path(), "qtable.npy", Format::Npy, &shape, &q, None)?;
            let _ = self.events.try_send(Event::Saved(path));
        }
        self.record(EventKind::Finish, "program", "", &ended)?;
        self.run.flush()?;
        let summary = self.summary(status);
        let mut json = serde_json::to_string_pretty(&summary)?;
        json.push('\n');
        self.run.write_summary(&json)?;
        self.progress(true);
        let _ = self.events.send(Event::Finished(Box::new(summary.clone())));
        Ok(summary)
    }

    pub(super) fn summary(&self, status: std::process::ExitStatus) -> Summary {
        use std::os::unix::process::ExitStatusExt;
        let (ended, _) = describe_exit(status);
        let running = self.running_s();
        Summary {
            preset: None,
            env: self.spec.id.clone(),
            agent: info::program_title(&self.opts.command),
            seed: self.hello.as_ref().and_then(|h| h.seed).unwrap_or(0),
            episodes: self.tally.episodes,
            steps: self.tally.steps,
            wall_s: running,
            steps_per_s: if running > 0.0 {
                self.tally.steps as f64 / running
            } else {
                0.0
            },
            train_mean_return_last100: self.tally.last100.mean(),
            stopped: if self.stop_asked.is_some() {
                StopReason::Quit
            } else {
                StopReason::Exited
            },
            fault: None,
            eval: None,
            eval_wall_s: None,
            planning: None,
            run_dir: self.run.path().display().to_string(),
            program: Some(ProgramSummary {
                command: self.opts.command.clone(),
                exit_code: status.code(),
                signal: status.signal(),
                ended,
                connected: self.connected,
                params: self.named_values().into_iter().collect(),
                problems: self.problems.clone(),
            }),
        }
    }

    /// Once the program has ended: what it left running (children in its group, or that
    /// left it) is stopped, the guardian let go, and its output read to the end. Returns how
    /// many processes were left.
    fn end_program_tree(&mut self) -> usize {
        use crate::external::reaper::{Scope, end_the_rest};
        let pid = self.program.pid as i32;
        let scope = if self.opts.own_process {
            Scope::BelowRltui
        } else {
            Scope::Program(pid)
        };
        let left = end_the_rest(scope, pid, self.guardian.as_ref(), self.opts.grace);
        if let Some(g) = self.guardian.take() {
            g.release();
        }
        self.program.drain(Duration::from_secs(1));
        left
    }

    /// After an error that ended the bridge (most often a write the disk refused): said at
    /// once (headless too: the wait that follows can take the grace escalation's length),
    /// the program stopped by that escalation, the streamed files cut back to whole lines,
    /// and the summary written where it can be. Every row recorded before stays.
    pub(super) fn after_error(&mut self, e: anyhow::Error) -> anyhow::Error {
        let cut = self.run.cut_torn_tails();
        let full = crate::io::is_disk_full(&e);
        let dir = self.run.path().display().to_string();
        let state = match &cut {
            Ok(()) => format!(
                "the {} rows recorded are whole in {dir}",
                self.tally.episodes
            ),
            Err(c) => format!("{c:#}"),
        };
        let message = if full {
            format!(
                "{e:#}: the disk under {dir} is full; the program was stopped after episode {} \
                 and {state}; free some space and run it again",
                self.tally.episodes
            )
        } else {
            format!("{e:#}; the program was stopped and {state}")
        };
        let _ = self.events.send(Event::Log(format!(
            "rltui: {e:#}; stopping the program (it has {} s before SIGINT)",
            self.opts.grace.as_secs_f64()
        )));
        if self.stop_asked.is_none() {
            self.stop_asked = Some(Instant::now());
            if self.writer.is_some() {
                self.send(&Outgoing::Stop);
            } else {
                self.escalated = 1;
                self.program.signal(libc::SIGINT);
            }
        }
        let status = loop {
            if let Some(status) = self.program.try_wait() {
                break Some(status);
            }
            self.escalate();
            if self.escalated >= 3
                && self
                    .stop_asked
                    .is_some_and(|s| s.elapsed() > self.opts.grace * 4)
            {
                break None;
            }
            std::thread::sleep(Duration::from_millis(20));
        };
        let _ = self.end_program_tree();
        if let Some(status) = status {
            let mut summary = self.summary(status);
            summary.stopped = StopReason::WriteFailed;
            summary.fault = Some(message.clone());
            if let Ok(mut json) = serde_json::to_string_pretty(&summary) {
                json.push('\n');
                // Written where the disk lets it; the rows matter more.
                let _ = self.run.write_summary(&json);
            }
        }
        anyhow::anyhow!(message)
    }
}
