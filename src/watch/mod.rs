//! `rltui watch DIR...`: the screen over run and sweep folders other processes write (on this
//! machine or another one sharing the disk), following their files as they grow.

pub mod follow;
pub mod sweep_view;

use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use anyhow::{Result, bail};
use crossbeam_channel::{Receiver, never, select, tick};
use ratatui::crossterm::event::{Event as TermEvent, KeyCode, KeyEvent, KeyEventKind};

pub use follow::{Follower, Status};
pub use sweep_view::SweepWatch;

use crate::tui::app::{App, Msg, TICKS_PER_S, update};

/// The folders are read this often (in render ticks).
const POLL_EVERY: u64 = 8;

/// What a watch screen does; [`run`] drives any of them.
pub trait Screen {
    fn poll(&mut self);
    fn on_key(&mut self, key: KeyEvent);
    fn tick(&mut self);
    fn draw(&self, f: &mut ratatui::Frame);
    fn done(&self) -> bool;
    /// A message from the process showing it (a sweep it runs has finished).
    fn note(&mut self, _text: String) {}
}

/// One run folder, drawn with the training screen's panels.
pub struct RunWatch {
    pub follower: Follower,
    pub app: App,
}

impl RunWatch {
    pub fn new(dir: &std::path::Path) -> RunWatch {
        RunWatch {
            follower: Follower::new(dir),
            app: App::watching(format!(
                "watching {} · q leaves (the run goes on)",
                dir.display()
            )),
        }
    }
}

impl Screen for RunWatch {
    fn poll(&mut self) {
        match self.follower.poll() {
            Ok(events) => {
                for e in events {
                    update(&mut self.app, Msg::Worker(e));
                }
            }
            Err(e) => self.app.status = format!("{e:#}"),
        }
        if self.follower.status() == Status::Waiting {
            let dir = self.follower.dir();
            self.app.status = if dir.exists() {
                format!(
                    "waiting for a run in {} (no config.toml yet) · q leaves",
                    dir.display()
                )
            } else {
                format!(
                    "waiting for {} to appear (no such folder yet: a run started with --out \
                     there shows here) · q leaves",
                    dir.display()
                )
            };
        }
    }
    fn on_key(&mut self, key: KeyEvent) {
        let _ = update(&mut self.app, Msg::Key(key));
    }
    fn tick(&mut self) {
        let _ = update(&mut self.app, Msg::Tick);
    }
    fn draw(&self, f: &mut ratatui::Frame) {
        crate::tui::ui::draw(f, &self.app);
    }
    fn done(&self) -> bool {
        self.app.should_exit()
    }
}

impl Screen for SweepWatch {
    fn poll(&mut self) {
        SweepWatch::poll(self);
    }
    fn on_key(&mut self, key: KeyEvent) {
        SweepWatch::on_key(self, key);
    }
    fn tick(&mut self) {
        SweepWatch::tick(self);
    }
    fn draw(&self, f: &mut ratatui::Frame) {
        sweep_view::draw(f, self);
    }
    fn done(&self) -> bool {
        self.quitting
    }
    fn note(&mut self, text: String) {
        self.sweep_done = Some(text);
    }
}

/// The screen for the folders given: one run's panels, or the table of many runs.
pub fn screen_for(dirs: &[PathBuf]) -> Result<Box<dyn Screen>> {
    // A folder that does not exist yet is waited for: a watch may start before its run.
    for d in dirs {
        if d.exists() && !d.is_dir() {
            bail!(
                "{} is not a folder; give run or sweep folders (runs/<name>-<time>)",
                d.display()
            );
        }
    }
    Ok(match dirs {
        [] => bail!("give the run or sweep folders to watch: rltui watch DIR..."),
        [one] if !crate::sweep::is_sweep_dir(one) => Box::new(RunWatch::new(one)),
        many => Box::new(SweepWatch::of_dirs(many)?),
    })
}

/// Draws `screen` in the terminal until the user leaves; `notes` brings messages (the end of
/// a sweep this process runs).
pub fn run(mut screen: Box<dyn Screen>, notes: Option<Receiver<String>>) -> Result<()> {
    let mut terminal = crate::tui::terminal::open()?;
    let stop = Arc::new(AtomicBool::new(false));
    let keys = crate::tui::spawn_input(stop.clone());
    let result = drive(&mut terminal, screen.as_mut(), &keys, notes);
    stop.store(true, Ordering::Relaxed);
    // Nothing here may panic on a terminal that hung up.
    let _ = crate::tui::terminal::restore();
    result
}

fn drive(
    terminal: &mut crate::tui::terminal::Screen,
    screen: &mut dyn Screen,
    keys: &Receiver<TermEvent>,
    notes: Option<Receiver<String>>,
) -> Result<()> {
    let ticker = tick(Duration::from_millis(1000 / TICKS_PER_S));
    let mut notes = notes.unwrap_or_else(never);
    let mut ticks = 0u64;
    screen.poll();
    terminal.draw(|f| screen.draw(f))?;
    loop {
        select! {
            recv(keys) -> k => match k {
                Ok(TermEvent::Key(k)) if k.kind == KeyEventKind::Press => screen.on_key(k),
                Ok(TermEvent::Resize(_, _)) => { terminal.autoresize()?; }
                Ok(_) => {}
                Err(_) => screen.on_key(KeyEvent::from(KeyCode::Char('q'))),
            },
            recv(notes) -> n => match n {
                Ok(text) => screen.note(text),
                Err(_) => notes = never(),
            },
            recv(ticker) -> _ => {
                ticks += 1;
                if ticks.is_multiple_of(POLL_EVERY) {
                    screen.poll();
                }
                screen.tick();
                terminal.draw(|f| screen.draw(f))?;
            }
        }
        if screen.done() {
            break;
        }
    }
    Ok(())
}
