//! What each command of the screen does to the program: a message, and what the bridge
//! keeps of it (the pause, the changes waiting for their ack, the stop and its escalation).

use super::*;

impl Bridge {
    pub(super) fn set_paused(&mut self, paused: bool) {
        match (self.paused, paused) {
            (false, true) => self.paused_since = Some(Instant::now()),
            (true, false) => {
                if let Some(s) = self.paused_since.take() {
                    self.paused_total += s.elapsed();
                }
            }
            _ => {}
        }
        self.paused = paused;
        self.progress(true);
    }

    /// A change of parameter `index` to `value` (within its range), numbered and kept until
    /// the program acknowledges it: what a key and a planned `--change` both send.
    pub(super) fn pending_change(&mut self, index: usize, value: f64) -> (u64, f64) {
        let (lo, hi) = self.params[index].range();
        let value = value.clamp(lo, hi);
        let id = self.next_id;
        self.next_id += 1;
        // The value it changes from is the last one asked for, where a change of the same
        // parameter is still on its way (two changes at one episode: 4 -> 3, then 3 -> 9).
        let old = self
            .pending
            .iter()
            .rev()
            .find(|p| p.index == index)
            .map_or(self.values[index], |p| p.new);
        self.pending.push(Pending {
            id,
            index,
            old,
            new: value,
        });
        (id, value)
    }

    pub(super) fn ask_set(&mut self, index: usize, value: f64) {
        let param = self.params[index];
        let (id, value) = self.pending_change(index, value);
        self.send(&Outgoing::Set {
            id,
            name: param.name().to_string(),
            value,
        });
        self.log(format!(
            "asked the program to set {} to {value}: it applies it at its next episode (or step)",
            param.name()
        ));
    }

    pub(super) fn ask_table(&mut self, why: TableWhy) -> bool {
        if self.table.is_none() {
            return false;
        }
        if self.asked.is_none() || why == TableWhy::Save {
            self.asked = Some(why);
            self.send(&Outgoing::WantTable(why));
        }
        true
    }

    pub(super) fn command(&mut self, c: Command) -> Result<()> {
        match c {
            Command::Pause => {
                self.send(&Outgoing::Pause);
                self.stepping = false;
                self.set_paused(true);
            }
            Command::Resume => {
                self.send(&Outgoing::Resume);
                self.stepping = false;
                self.set_paused(false);
            }
            Command::StepEpisode => {
                self.send(&Outgoing::StepEpisode);
                self.stepping = true;
                self.set_paused(false);
            }
            Command::Set(param, value) => match self.params.iter().position(|p| *p == param) {
                Some(i) if self.writer.is_some() => self.ask_set(i, value),
                Some(_) => self
                    .log("the program's connection has ended: the change cannot reach it".into()),
                None => {}
            },
            Command::ExtendBudget(_) | Command::SetBudget(_) => self
                .log("the program decides how long it runs; rltui has no budget to extend".into()),
            Command::Save => {
                if !self.ask_table(TableWhy::Save) {
                    self.log("the program registered no table (mon.table(Q)), so there is nothing to save".into());
                }
            }
            Command::Export(format) => {
                if self.ask_table(TableWhy::Snapshot) {
                    self.exports.push(format);
                } else {
                    self.log("the program registered no table (mon.table(Q)), so there is nothing to export".into());
                }
            }
            Command::Snapshot => {
                if self.opts.screen {
                    self.ask_table(TableWhy::Snapshot);
                }
            }
            Command::Replay => {}
            Command::SetPace(p) => {
                self.pace = p;
                self.send(&Outgoing::Pace(p));
                self.progress(true);
            }
            Command::Quit => {
                if self.stop_asked.is_none() {
                    self.stop_asked = Some(Instant::now());
                    self.record(EventKind::Quit, "program", "", "asked to stop")?;
                    if self.writer.is_some() {
                        self.send(&Outgoing::Stop);
                        self.log(format!(
                            "asked the program to stop; it has {} s before SIGINT",
                            self.opts.grace.as_secs_f64()
                        ));
                    } else {
                        // Nothing to ask through: the program hears it as a Ctrl-C.
                        self.escalated = 1;
                        self.program.signal(libc::SIGINT);
                        self.log(
                            "sent the program SIGINT (it has no connection to ask through)".into(),
                        );
                    }
                }
            }
        }
        Ok(())
    }

    /// A program asked to stop that has not: SIGINT, then SIGTERM, then SIGKILL, a grace
    /// period apart.
    pub(super) fn escalate(&mut self) {
        let Some(asked) = self.stop_asked else {
            return;
        };
        let waited = asked.elapsed();
        let steps = [(libc::SIGINT, 1u32), (libc::SIGTERM, 2), (libc::SIGKILL, 3)];
        for (i, (sig, after)) in steps.into_iter().enumerate() {
            if self.escalated as usize == i && waited >= self.opts.grace * after {
                self.escalated += 1;
                self.program.signal(sig);
                self.problem(format!(
                    "the program had not stopped {} s after it was asked; rltui sent it {}",
                    (self.opts.grace * after).as_secs_f64(),
                    signal_name(sig)
                ));
            }
        }
    }
}
