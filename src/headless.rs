//! The consumer of a run without a screen: a progress bar on a terminal, a line every few
//! seconds otherwise, and the summary at the end.

use std::io::{IsTerminal, Write};
use std::time::{Duration, Instant};

use anyhow::Result;

use crate::fmt::human;
use crate::train::{Budget, Event, Handle, Progress, Summary};

/// How often a line is printed when stderr is not a terminal.
const LINE_PERIOD: Duration = Duration::from_secs(2);

fn fraction(p: &Progress) -> Option<f64> {
    match p.budget {
        Budget::Episodes(n) => Some(p.episodes as f64 / n.max(1) as f64),
        Budget::Steps(n) => Some(p.steps as f64 / n.max(1) as f64),
        Budget::None => None,
    }
}

fn status(p: &Progress) -> String {
    let of = match p.budget {
        Budget::Episodes(n) => format!("ep {}/{n}", p.episodes),
        Budget::Steps(n) => format!("step {}/{n} (ep {})", p.steps, p.episodes),
        // A program of the user's runs for as long as it decides.
        Budget::None if p.episodes > 0 => format!("ep {}", p.episodes),
        Budget::None => "planning".to_string(),
    };
    let mean = p
        .mean_last100
        .map(|m| format!("mean(100) {m:.2}"))
        .unwrap_or_else(|| "mean(100) -".into());
    // As tqdm does: how long so far, how fast, and how long to go at that speed.
    let mut clock = format!("{} elapsed", crate::fmt::duration(p.running_s));
    if let Some(f) = fraction(p).filter(|f| *f > 0.0 && *f < 1.0) {
        let left = p.running_s * (1.0 - f) / f;
        clock.push_str(&format!(", ~{} left", crate::fmt::duration(left)));
    }
    let episodes_per_s = if p.train_s > 0.0 {
        p.episodes as f64 / p.train_s
    } else {
        0.0
    };
    format!(
        "{of} | {mean} | eps {:.3} | {} ep/s, {} steps/s | {clock}",
        p.epsilon,
        human(episodes_per_s),
        human(p.steps_per_s)
    )
}

/// Follows a worker's events until it finishes; returns its summary.
pub fn follow(handle: Handle) -> Result<Summary> {
    let tty = std::io::stderr().is_terminal();
    let mut err = std::io::stderr();
    let mut last_line = Instant::now();
    let mut summary = None;
    let mut failure = None;
    for event in crate::train::polled(&handle.events) {
        match event {
            Event::Started(info) => {
                let _ = writeln!(
                    err,
                    "rltui: {} · {} · {} → {}",
                    info.name,
                    info.agent,
                    info.spec.id,
                    info.run_dir.display()
                );
            }
            Event::Progress(p) => {
                if tty {
                    let bar = fraction(&p).map_or(String::new(), |f| {
                        let w = 24;
                        let done = ((f.clamp(0.0, 1.0)) * w as f64).round() as usize;
                        format!(
                            "[{}{}] {:>3.0}% ",
                            "#".repeat(done),
                            ".".repeat(w - done),
                            f * 100.0
                        )
                    });
                    let _ = write!(err, "\r\x1b[2K{bar}{}", status(&p));
                } else if last_line.elapsed() >= LINE_PERIOD {
                    let _ = writeln!(err, "{}", status(&p));
                    last_line = Instant::now();
                }
            }
            Event::Log(line) => {
                let _ = writeln!(err, "{}{line}", if tty { "\r\x1b[2K" } else { "" });
            }
            Event::Finished(s) => {
                summary = Some(*s);
                break;
            }
            Event::Failed(msg) => {
                failure = Some(msg);
                break;
            }
            _ => {}
        }
    }
    if tty {
        let _ = writeln!(err);
    }
    handle.conclude(summary, failure)
}

/// The lines printed at the end of a headless run.
pub fn describe(s: &Summary) -> String {
    let mut out = match &s.program {
        // A program of the user's: its episodes, and how it ended.
        Some(p) => format!(
            "the program ran {} episodes, {} steps in {:.2} s ({} steps/s) and {}",
            s.episodes,
            s.steps,
            s.wall_s,
            human(s.steps_per_s),
            p.ended
        ),
        None => format!(
            "trained {} episodes, {} steps in {:.2} s ({} steps/s), stopped: {}",
            s.episodes,
            s.steps,
            s.wall_s,
            human(s.steps_per_s),
            s.stopped
        ),
    };
    if let Some(m) = s.train_mean_return_last100 {
        out.push_str(&format!("; last-100 mean return {m:.3}"));
    }
    if let Some(p) = &s.planning {
        out.push_str(&format!(
            "\nplanning: V(start) {:.6}, {} iterations ({} sweeps) in {:.4} s",
            p.v_start, p.iterations, p.sweeps, p.wall_s
        ));
    }
    if let Some(e) = &s.eval
        && let Some(stopped) = e.stopped_text()
    {
        out.push_str(&format!(
            "\neval: {stopped}: not a result (the {} finished episodes' mean return was {:.3})",
            e.episodes, e.mean_return
        ));
    } else if let Some(e) = &s.eval {
        out.push_str(&format!(
            "\neval: {} episodes, mean return {:.3} ± {:.3}, mean length {:.1}, success {:.3}",
            e.episodes, e.mean_return, e.std_return, e.mean_length, e.success_rate
        ));
        if let Some(p) = e.penalties_per_episode {
            out.push_str(&format!(", penalties/episode {p:.2}"));
        }
    }
    out.push_str(&format!("\nrun folder: {}", s.run_dir));
    out
}
