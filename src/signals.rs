//! SIGTERM, SIGHUP and SIGINT during a run: stop it the way `q` does, so the checkpoint, the
//! summary and the table are written and the terminal is given back, then exit with the
//! shell's code for the signal (128 + its number).
//!
//! Why a thread that sends `Quit`: the worker already knows how to end a run cleanly at its
//! next look at the commands (within a fraction of a second), and the screen and the
//! headless reader already wait for that ending. A second signal means "now": the terminal is
//! restored and the process leaves without waiting.

use std::sync::atomic::{AtomicBool, AtomicI32, AtomicU64, Ordering};

use anyhow::{Context, Result};
use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM};

use crate::train::Quitter;

static RECEIVED: AtomicI32 = AtomicI32::new(0);
/// When the screen's loop last went round (milliseconds since the process started), and
/// the start itself: a screen whose loop stops going round after a signal is stuck.
static HEARTBEAT_MS: AtomicU64 = AtomicU64::new(0);
static EPOCH: std::sync::OnceLock<std::time::Instant> = std::sync::OnceLock::new();
/// How long a stuck screen may keep a signalled process alive.
const STUCK: std::time::Duration = std::time::Duration::from_secs(1);

fn now_ms() -> u64 {
    EPOCH
        .get_or_init(std::time::Instant::now)
        .elapsed()
        .as_millis() as u64
}

/// The screen's loop went round once more (called every time it does).
pub fn heartbeat() {
    HEARTBEAT_MS.store(now_ms(), Ordering::Relaxed);
}

/// After a signal: the run closes as `q` closes it, and the screen's loop keeps going round
/// meanwhile. Where it does not (stuck in a draw: issue 41's charts of ±1e308), rltui leaves
/// within [`STUCK`] anyway; a closed terminal never leaves it running.
fn watch_the_screen(sig: i32) {
    std::thread::spawn(move || {
        loop {
            std::thread::sleep(std::time::Duration::from_millis(100));
            let up = RESTORE.lock().unwrap_or_else(|e| e.into_inner()).is_some();
            if !up {
                return;
            }
            if now_ms().saturating_sub(HEARTBEAT_MS.load(Ordering::Relaxed))
                > STUCK.as_millis() as u64
            {
                leave_now(
                    sig,
                    "and the screen did not answer for a second: leaving without waiting",
                );
            }
        }
    });
}

/// Gives the terminal back (where the screen is up) and leaves at once with the signal's
/// code, saying why on stderr.
fn leave_now(sig: i32, why: &str) -> ! {
    let restore = *RESTORE.lock().unwrap_or_else(|e| e.into_inner());
    if let Some(restore) = restore {
        restore();
    }
    use std::io::Write as _;
    let _ = writeln!(std::io::stderr(), "rltui: {} {why}", name(sig));
    std::process::exit(128 + sig);
}

/// What gives the terminal back before a second signal leaves: the screen registers it while
/// it is up (so this module needs nothing of the screen's).
static RESTORE: std::sync::Mutex<Option<fn()>> = std::sync::Mutex::new(None);

/// Starts listening for the run `quitter` stops.
pub fn arm(quitter: Quitter) -> Result<()> {
    arm_with(move || quitter.quit())
}

/// Starts listening, with `stop` run on the first signal (a sweep stops every run it has
/// going, and starts no more).
pub fn arm_with(stop: impl Fn() + Send + 'static) -> Result<()> {
    let mut signals = signal_hook::iterator::Signals::new([SIGTERM, SIGHUP, SIGINT])
        .context("cannot listen for signals")?;
    std::thread::Builder::new()
        .name("rltui-signals".into())
        .spawn(move || {
            for sig in signals.forever() {
                if RECEIVED.swap(sig, Ordering::SeqCst) != 0 {
                    leave_now(sig, "again: leaving without waiting for the run to close");
                }
                // The flag too: an evaluation in progress notices it within a fraction of
                // a second, where the Quit waits for the next look at the commands.
                if RESTORE.lock().unwrap_or_else(|e| e.into_inner()).is_some() {
                    watch_the_screen(sig);
                }
                stop();
            }
        })
        .context("cannot start the signal thread")?;
    Ok(())
}

/// While the screen is up, how a second signal gives the terminal back before leaving.
pub fn screen_active(restore: Option<fn()>) {
    *RESTORE.lock().unwrap_or_else(|e| e.into_inner()) = restore;
}

/// The signal that stopped the run, if one did.
pub fn received() -> Option<i32> {
    match RECEIVED.load(Ordering::SeqCst) {
        0 => None,
        s => Some(s),
    }
}

pub fn name(sig: i32) -> &'static str {
    match sig {
        SIGTERM => "SIGTERM",
        SIGHUP => "SIGHUP",
        SIGINT => "SIGINT",
        _ => "a signal",
    }
}

/// A run ended by a signal, after it closed cleanly: `main` exits with `code`.
#[derive(Debug, thiserror::Error)]
#[error("{message}")]
pub struct Interrupted {
    pub code: u8,
    pub message: String,
}

/// The error for a run that `sig` stopped, naming where it can be resumed from.
pub fn interrupted(sig: i32, run_dir: &str) -> Interrupted {
    Interrupted {
        code: (128 + sig).clamp(0, 255) as u8,
        message: format!(
            "stopped by {}; the run is saved in {run_dir} (resume with `rltui --resume {run_dir}`)",
            name(sig)
        ),
    }
}

/// Makes a file-size limit (`ulimit -f`) an error on the write that passes it, as a full disk
/// is, instead of SIGXFSZ killing the process with the files half written.
pub fn survive_file_size_limit() {
    let _ = signal_hook::flag::register(
        signal_hook::consts::SIGXFSZ,
        std::sync::Arc::new(AtomicBool::new(false)),
    );
}
