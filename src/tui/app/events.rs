//! How each worker event changes the screen's state: the run's description, its progress,
//! tables, frames, changes, a program's output, and its end.

use super::*;

impl App {
    pub(super) fn on_event(&mut self, e: Event) -> Vec<Command> {
        match e {
            Event::Started(info) => {
                // The first two dimensions with more than one bin (report 000's CartPole
                // keeps one bin for the cart: its table is the pole's angle and angular
                // velocity); else the first two, or Taxi's destination G.
                let wide: Vec<usize> = (0..info.shape.len())
                    .filter(|&d| info.shape[d] > 1)
                    .collect();
                (self.view_a, self.view_b) = match wide[..] {
                    [a, b, ..] => (a, b),
                    _ => (0, 1),
                };
                let program = info.program.is_some();
                self.info = Some(*info);
                self.selected = self.selected.min(self.panel_len() - 1);
                if program {
                    if self.status.is_empty() && !self.watching {
                        self.status = "your program's run: space pauses it · ↑↓ ←→ change \
                                       what it declared · l shows its output · ? every key"
                            .into();
                    }
                    return vec![Command::Snapshot];
                }
                if !self.watching && self.status.is_empty() {
                    self.status = "training at a pace you can follow: < and > change it, m \
                                   trains at full speed · ? lists every key"
                        .into();
                }
                return vec![Command::Snapshot, Command::Replay];
            }
            Event::History(windows) => {
                for w in &windows {
                    self.history
                        .push(w.episode, &w.chunk, w.epsilon, w.alpha, w.loss);
                }
            }
            Event::Progress(mut p) => {
                if p.state != RunState::Done && self.finished.is_some() && !self.quitting {
                    // The budget grew after the run had finished: it trains on.
                    self.finished = None;
                }
                match p.curve.take() {
                    Some(update) => self.history.apply(update),
                    // A run followed through its folder: its chunks make the curve.
                    None if p.chunk.episodes > 0 => self
                        .history
                        .push(p.episodes, &p.chunk, p.epsilon, p.alpha, p.loss),
                    None => {}
                }
                if p.chunk.episodes > 0 {
                    self.mean_len = p.chunk.mean_length();
                }
                self.progress = Some(p);
            }
            Event::Snapshot(q) => self.q = Some(q),
            Event::Frames(replay) => self.anim.receive(replay, self.ticks),
            Event::Live(step) => self.anim.live = Some(step),
            Event::Applied(c) => {
                if c.kind.changes_learning() {
                    let what = c.what();
                    self.status = format!(
                        "{what} {} → {} at episode {}",
                        shown(&c.old),
                        shown(&c.new),
                        c.episode
                    );
                    self.markers.push((c.episode, what));
                }
            }
            Event::Evaluated(p) => self.last_eval = Some(p),
            Event::Saved(path) => {
                // Only `s` saves: it writes the table (or model) and a checkpoint.
                self.status = if self.is_program() {
                    // The program's table as it sent it; its training state is its own.
                    format!("saved {} (numpy.load reads it)", path.display())
                } else {
                    format!("saved {} and a checkpoint", path.display())
                };
                // What was saved is what the heatmap shows.
                return vec![Command::Snapshot];
            }
            Event::Log(line) => self.status = line,
            Event::Output { stderr, line } => {
                if self.output.len() >= OUTPUT_LINES {
                    self.output.pop_front();
                }
                self.output.push_back((stderr, line));
            }
            Event::Finished(s) if s.program.is_some() => {
                let ended = s
                    .program
                    .as_ref()
                    .map_or("ended".into(), |p| p.ended.clone());
                // Its last lines say how it ended: the log panel opens on them.
                self.show_log = true;
                self.status = format!(
                    "the program {ended} · run folder {} · l: the table and the view · q leaves",
                    s.run_dir
                );
                self.finished = Some(*s);
            }
            Event::Finished(s) => {
                let more = if self.info.as_ref().is_some_and(|i| i.lingers) {
                    " · → on the budget trains on"
                } else {
                    ""
                };
                self.status = format!(
                    "finished ({}) · run folder {}{more} · q leaves",
                    s.stopped, s.run_dir
                );
                self.finished = Some(*s);
            }
            Event::Failed(msg) => {
                self.status = format!("the run stopped: {msg}");
                self.failed = Some(msg);
            }
        }
        vec![]
    }
}

/// A value of a change as the status line shows it: as written where it is short (`0.125`),
/// in seven characters where a program's schedule left it long (`0.9920675000000001`
/// shows `0.992`; events.csv keeps every digit).
fn shown(v: &str) -> String {
    match v.parse::<f64>() {
        Ok(x) if v.chars().count() > 8 => crate::fmt::value(x),
        _ => v.to_string(),
    }
}
