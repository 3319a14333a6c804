//! `rltui watch DIR...`: the screen over what other processes write (on this machine or
//! another one sharing the disk), following their files as they grow: rltui's run and sweep
//! folders with the training screen's panels, and the logs of other programs (TensorBoard
//! event files, Stable-Baselines3 monitor files) as a terminal TensorBoard.

pub mod discover;
pub mod event_log;
pub mod follow;
pub mod log_draw;
pub mod log_run;
pub mod log_view;
pub mod monitor_log;
pub mod series;
pub mod sweep_view;
pub mod tail;

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use anyhow::{Result, bail};
use crossbeam_channel::{Receiver, never, select, tick};
use ratatui::crossterm::event::{Event as TermEvent, KeyCode, KeyEvent, KeyEventKind};

pub use follow::{Follower, Status};
pub use log_view::{LogWatch, STALE_AFTER};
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
    /// More is waiting to be read than the last poll took: poll again at the next tick.
    fn busy(&self) -> bool {
        false
    }
    /// Whether the screen would look different from its last drawing (the training panels
    /// animate, so by default always).
    fn stale_drawing(&self) -> bool {
        true
    }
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
                     there shows here, or a TensorBoard log or monitor.csv written there) · q \
                     leaves",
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

impl Screen for LogWatch {
    fn poll(&mut self) {
        LogWatch::poll(self);
    }
    fn on_key(&mut self, key: KeyEvent) {
        LogWatch::on_key(self, key);
    }
    fn tick(&mut self) {}
    fn draw(&self, f: &mut ratatui::Frame) {
        log_draw::draw(f, self);
    }
    fn done(&self) -> bool {
        self.quitting
    }
    fn busy(&self) -> bool {
        self.reading > 0
    }
    fn stale_drawing(&self) -> bool {
        LogWatch::stale_drawing(self)
    }
}

/// What a folder given to `rltui watch` holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Holds {
    /// An rltui run or sweep folder.
    Rltui,
    /// Logs of other programs somewhere under it.
    Logs,
    /// Nothing yet (or no such folder yet).
    Nothing,
}

fn holds(dir: &Path) -> Holds {
    if crate::sweep::is_sweep_dir(dir) || discover::is_rltui_run(dir) {
        return Holds::Rltui;
    }
    let walk = discover::walk(std::slice::from_ref(&dir.to_path_buf()));
    if walk.runs.is_empty() {
        Holds::Nothing
    } else {
        Holds::Logs
    }
}

/// The screen for the folders given: one run's panels or the table of many runs for rltui
/// folders; the log screen where any holds other programs' logs; and, while none holds
/// anything yet, a screen that waits and chooses once one does.
pub fn screen_for(dirs: &[PathBuf], stale_after: Duration) -> Result<Box<dyn Screen>> {
    // A folder that does not exist yet is waited for: a watch may start before its run.
    for d in dirs {
        let log_file = d.file_name().is_some_and(|n| {
            let n = n.to_string_lossy();
            monitor_log::is_monitor_file(&n) || event_log::is_event_file(&n)
        });
        if d.exists() && !d.is_dir() && !log_file {
            bail!(
                "{} is not a folder, an event file or a monitor.csv; give run folders, sweep \
                 folders or log folders (TensorBoard's --logdir)",
                d.display()
            );
        }
    }
    if dirs.is_empty() {
        bail!("give the folders to watch: rltui watch DIR...");
    }
    let kinds: Vec<Holds> = dirs.iter().map(|d| holds(d)).collect();
    if kinds.contains(&Holds::Logs) {
        return Ok(Box::new(LogWatch::new(dirs, stale_after)));
    }
    if kinds.iter().all(|k| *k == Holds::Nothing) {
        return Ok(Box::new(Undecided {
            dirs: dirs.to_vec(),
            stale_after,
            inner: rltui_screen(dirs)?,
            decided: false,
        }));
    }
    rltui_screen(dirs)
}

fn rltui_screen(dirs: &[PathBuf]) -> Result<Box<dyn Screen>> {
    Ok(match dirs {
        [one] if !crate::sweep::is_sweep_dir(one) => Box::new(RunWatch::new(one)),
        many => Box::new(SweepWatch::of_dirs(many)?),
    })
}

/// Folders that hold nothing yet: shown as the rltui run (or runs) waited for, which turns
/// into the log screen if a TensorBoard log or a monitor file appears there first.
struct Undecided {
    dirs: Vec<PathBuf>,
    stale_after: Duration,
    inner: Box<dyn Screen>,
    decided: bool,
}

impl Screen for Undecided {
    fn poll(&mut self) {
        if !self.decided {
            let kinds: Vec<Holds> = self.dirs.iter().map(|d| holds(d)).collect();
            if kinds.contains(&Holds::Logs) {
                self.inner = Box::new(LogWatch::new(&self.dirs, self.stale_after));
                self.decided = true;
            } else if kinds.contains(&Holds::Rltui) {
                self.decided = true;
            }
        }
        self.inner.poll();
    }
    fn on_key(&mut self, key: KeyEvent) {
        self.inner.on_key(key);
    }
    fn tick(&mut self) {
        self.inner.tick();
    }
    fn draw(&self, f: &mut ratatui::Frame) {
        self.inner.draw(f);
    }
    fn done(&self) -> bool {
        self.inner.done()
    }
    fn busy(&self) -> bool {
        self.inner.busy()
    }
    fn stale_drawing(&self) -> bool {
        self.inner.stale_drawing()
    }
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
                Ok(TermEvent::Resize(_, _)) => {
                    terminal.autoresize()?;
                    terminal.draw(|f| screen.draw(f))?;
                }
                Ok(_) => {}
                Err(_) => screen.on_key(KeyEvent::from(KeyCode::Char('q'))),
            },
            recv(notes) -> n => match n {
                Ok(text) => screen.note(text),
                Err(_) => notes = never(),
            },
            recv(ticker) -> _ => {
                ticks += 1;
                if ticks.is_multiple_of(POLL_EVERY) || screen.busy() {
                    screen.poll();
                }
                screen.tick();
                if screen.stale_drawing() {
                    terminal.draw(|f| screen.draw(f))?;
                }
            }
        }
        if screen.done() {
            break;
        }
    }
    Ok(())
}
