//! The terminal the screen draws on: stdout when it is one, else the controlling terminal
//! (`/dev/tty`), as fzf and htop do, so `rltui ... --json > out.json` shows the screen and
//! leaves only the JSON in the file. Keys and the size come from the controlling terminal
//! either way (crossterm reads them there when stdin is not a terminal).

use std::fs::{File, OpenOptions};
use std::io::{self, IsTerminal, Stdout, Write};
use std::sync::Once;

use anyhow::{Context, Result, bail};
use ratatui::Terminal;
use ratatui::backend::CrosstermBackend;
use ratatui::crossterm::terminal::{
    EnterAlternateScreen, LeaveAlternateScreen, disable_raw_mode, enable_raw_mode,
};
use ratatui::crossterm::{cursor, execute};

/// Where the drawing goes.
pub enum Out {
    Stdout(Stdout),
    Tty(File),
}

impl Write for Out {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        match self {
            Out::Stdout(s) => s.write(buf),
            Out::Tty(f) => f.write(buf),
        }
    }

    fn flush(&mut self) -> io::Result<()> {
        match self {
            Out::Stdout(s) => s.flush(),
            Out::Tty(f) => f.flush(),
        }
    }
}

pub type Screen = Terminal<CrosstermBackend<Out>>;

fn output() -> io::Result<Out> {
    if io::stdout().is_terminal() {
        Ok(Out::Stdout(io::stdout()))
    } else {
        OpenOptions::new()
            .read(true)
            .write(true)
            .open("/dev/tty")
            .map(Out::Tty)
    }
}

/// Whether there is a terminal to draw on; the one-line refusal if not, for a run (which
/// `--headless` trains without the screen).
pub fn check() -> Result<()> {
    check_for("add --headless to train without the screen")
}

/// [`check`] with the way on that the command has without a screen (`rltui watch` has none:
/// `rltui plot` draws the same runs to a file).
pub fn check_for(way_on: &str) -> Result<()> {
    if output().is_err() {
        bail!(
            "there is no terminal to draw on (stdout is not one and there is no controlling \
             terminal); {way_on}"
        );
    }
    Ok(())
}

/// Raw mode, the alternate screen, and a panic hook that gives the terminal back first.
pub fn open() -> Result<Screen> {
    check()?;
    set_panic_hook();
    let mut out = output().context("cannot open the terminal")?;
    enable_raw_mode().context("cannot set up the terminal")?;
    if let Err(e) = execute!(out, EnterAlternateScreen) {
        let _ = disable_raw_mode();
        return Err(e).context("cannot set up the terminal");
    }
    Terminal::new(CrosstermBackend::new(out)).context("cannot set up the terminal")
}

/// Gives the terminal back: the normal screen, the cursor, cooked mode. Never panics, also
/// on a terminal that has hung up.
pub fn restore() -> io::Result<()> {
    let raw = disable_raw_mode();
    if let Ok(mut out) = output() {
        execute!(out, LeaveAlternateScreen, cursor::Show)?;
    }
    raw
}

fn set_panic_hook() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        let previous = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            let _ = restore();
            previous(info);
        }));
    });
}
