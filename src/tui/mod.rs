//! The terminal screen: watch the agent learn and steer it from the keyboard.
//!
//! One loop waits on keys, worker events and a render tick at once, folds each into `App`
//! with a pure `update`, and draws `App` with ratatui. The worker never waits for the screen.

pub mod animation;
pub mod app;
pub mod keymap;
pub mod svg;
pub mod terminal;
pub mod ui;
pub mod widgets;

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use anyhow::Result;
use crossbeam_channel::{Receiver, never, select, tick, unbounded};
use ratatui::crossterm::event::{self, Event as TermEvent, KeyEventKind};

use crate::config::RunConfig;
use crate::io::RunDir;
use crate::train::{self, Budget, Handle, Pace, Summary};
use app::{App, Msg, TICKS_PER_S, update};

/// The pace a screen starts at: the one asked for (`--pace`, else the config's `[tui] pace`),
/// else one that stretches the budget left to about 30 seconds.
pub fn start_pace(asked: Option<Pace>, config: &RunConfig, left: Budget) -> Pace {
    asked
        .or(config.tui.pace.map(|p| p.0))
        .unwrap_or(match left {
            Budget::Episodes(e) => Pace::for_budget(Some(e), None),
            Budget::Steps(s) => Pace::for_budget(None, Some(s)),
            Budget::None => Pace::Max,
        })
}

/// Trains `config` into `run` with the screen attached at `pace` (see [`start_pace`]); returns
/// the summary once the user has left (the run folder is complete by then, as headless leaves
/// it).
pub fn run(config: RunConfig, run: RunDir, pace: Option<Pace>) -> Result<Summary> {
    let pace = start_pace(pace, &config, Budget::of(&config));
    watch(|| train::spawn_paced(config, run, pace))
}

/// The screen over a worker `start` spawns (a new run, or a resumed one).
pub fn watch(start: impl FnOnce() -> Result<train::Handle>) -> Result<Summary> {
    terminal::check()?;
    let handle = start()?;
    crate::signals::arm(handle.quitter())?;
    let mut terminal = match terminal::open() {
        Ok(t) => t,
        Err(e) => {
            let _ = handle.commands.send(train::Command::Quit);
            let _ = handle.thread.join();
            return Err(e);
        }
    };
    crate::signals::screen_active(Some(|| {
        let _ = terminal::restore();
    }));
    // In front of ratatui's hook: a worker's panic is reported by the worker, on screen.
    train::panics::chain();
    let stop = Arc::new(AtomicBool::new(false));
    let keys = spawn_input(stop.clone());
    let result = drive(&mut terminal, &handle, &keys, false);
    stop.store(true, Ordering::Relaxed);
    // Writes that fail on a terminal that hung up are ignored: nothing here may panic.
    let _ = terminal::restore();
    crate::signals::screen_active(None);
    let (summary, failure) = match result {
        Ok(app) => (app.finished, app.failed),
        // After a hang-up the terminal is gone and drawing fails; the run closed all the same.
        Err(_) if crate::signals::received().is_some() => (None, None),
        Err(e) => {
            let _ = handle.commands.send(train::Command::Quit);
            (None, Some(format!("{e:#}")))
        }
    };
    handle.conclude(summary, failure)
}

/// `RLTUI_TEST_STUCK_SCREEN_AFTER_S`: seconds after which the screen's loop stops going
/// round for good, for the tests of what ends a stuck screen (never set otherwise).
pub const STUCK_AFTER_VAR: &str = "RLTUI_TEST_STUCK_SCREEN_AFTER_S";

fn stuck_after() -> Option<Duration> {
    std::env::var(STUCK_AFTER_VAR)
        .ok()?
        .parse::<f64>()
        .ok()
        .filter(|s| s.is_finite() && *s >= 0.0)
        .map(Duration::from_secs_f64)
}

/// Reads terminal events on their own thread, so the loop can `select!` over them.
pub(crate) fn spawn_input(stop: Arc<AtomicBool>) -> Receiver<TermEvent> {
    let (tx, rx) = unbounded();
    std::thread::spawn(move || {
        while !stop.load(Ordering::Relaxed) {
            match event::poll(Duration::from_millis(50)) {
                Ok(true) => match event::read() {
                    Ok(e) => {
                        if tx.send(e).is_err() {
                            break;
                        }
                    }
                    Err(_) => break,
                },
                Ok(false) => {}
                Err(_) => break,
            }
        }
    });
    rx
}

/// The render loop on any backend (a real terminal, or a TestBackend for benchmarks): keys,
/// worker events and ticks in, frames out. With `exit_when_done` it returns as soon as the run
/// has finished, without waiting for the user.
pub fn drive<B: ratatui::backend::Backend>(
    terminal: &mut ratatui::Terminal<B>,
    handle: &Handle,
    keys: &Receiver<TermEvent>,
    exit_when_done: bool,
) -> Result<App>
where
    B::Error: Send + Sync + 'static,
{
    let mut app = App::default();
    let ticker = tick(Duration::from_millis(1000 / TICKS_PER_S));
    let send = |cmds: Vec<train::Command>| {
        for c in cmds {
            if c == train::Command::Quit {
                // Heard at once by an evaluation in progress, which takes no commands.
                handle.stop.raise();
            }
            // A finished worker no longer listens; that is fine.
            let _ = handle.commands.send(c);
        }
    };
    let mut events = handle.events.clone();
    terminal.draw(|f| ui::draw(f, &app))?;
    let stuck_after = stuck_after();
    let began = std::time::Instant::now();
    loop {
        crate::signals::heartbeat();
        if stuck_after.is_some_and(|s| began.elapsed() >= s) {
            // The tests' stand-in for a draw that never returns (issue 41's ±1e308 charts):
            // nothing but the signal watchdog can end the process now.
            loop {
                std::thread::park();
            }
        }
        select! {
            recv(keys) -> k => match k {
                Ok(TermEvent::Key(k)) if k.kind == KeyEventKind::Press => send(update(&mut app, Msg::Key(k))),
                Ok(TermEvent::Resize(_, _)) => { terminal.autoresize()?; terminal.draw(|f| ui::draw(f, &app))?; }
                Ok(_) => {}
                Err(_) => send(update(&mut app, Msg::Key(event::KeyEvent::from(event::KeyCode::Char('q'))))),
            },
            recv(events) -> e => match e {
                Ok(e) => {
                    send(update(&mut app, Msg::Worker(e)));
                    // Take whatever else is waiting before the next draw.
                    for e in handle.events.try_iter().take(1024) {
                        send(update(&mut app, Msg::Worker(e)));
                    }
                }
                Err(_) => {
                    // The worker is gone; keep drawing until the user leaves.
                    if app.finished.is_none() && app.failed.is_none() {
                        app.failed = Some("the training thread stopped".into());
                    }
                    events = never();
                }
            },
            recv(ticker) -> _ => {
                send(update(&mut app, Msg::Tick));
                terminal.draw(|f| ui::draw(f, &app))?;
                // A signal asked the run to stop: leave once it has closed.
                if crate::signals::received().is_some()
                    && (app.finished.is_some() || app.failed.is_some())
                {
                    break;
                }
            }
        }
        if app.should_exit() || (exit_when_done && app.finished.is_some()) {
            terminal.draw(|f| ui::draw(f, &app))?;
            break;
        }
    }
    Ok(app)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::{Overrides, Source, load};

    #[test]
    fn the_start_pace_is_the_flag_then_the_config_then_the_budget_in_30_seconds() {
        let mut config = load(Source::Preset("mountaincar_q"), &Overrides::default()).unwrap();
        let budget = Budget::of(&config);
        assert_eq!(start_pace(None, &config, budget), Pace::EpisodesPerS(200.0));
        config.tui.pace = Some(crate::pace::PaceSetting(Pace::StepsPerS(8.0)));
        assert_eq!(start_pace(None, &config, budget), Pace::StepsPerS(8.0));
        assert_eq!(start_pace(Some(Pace::Max), &config, budget), Pace::Max);
        assert_eq!(
            start_pace(
                None,
                &load(Source::Preset("maze_vi"), &Overrides::default()).unwrap(),
                Budget::None
            ),
            Pace::Max,
            "a planner has nothing to pace"
        );
    }
}
