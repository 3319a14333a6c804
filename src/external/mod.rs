//! `rltui run -- CMD`: a program of the user's on the training screen.
//!
//! The program is one more producer of the worker's language: this bridge owns the child
//! process and a Unix socket, turns each message the program sends (docs/protocol.md) into
//! the [`Event`](crate::train::Event) the worker would have sent, and each
//! [`Command`](crate::train::Command) from the screen into a message. The screen, the
//! headless reader, the run-folder writer and the TensorBoard writer learn nothing new.
//!
//! The program can be slow, stuck, hostile or dead: every read is bounded (`wire`), every
//! wait has a time-out, and rltui writes every file of the run folder itself, so the folder
//! is whole whatever the program does.

mod bridge;
pub mod child;
pub mod info;
mod record;
pub mod wire;

use std::os::unix::fs::PermissionsExt;
use std::os::unix::net::UnixListener;
use std::path::{Path, PathBuf};
use std::time::Duration;

use anyhow::{Context, Result};
use crossbeam_channel::{bounded, unbounded};

use crate::io::RunDir;
use crate::train::stop::StopFlag;
use crate::train::{Handle, Pace};

pub use info::{PROGRAM_FILE, ProgramFile};

/// The socket's file name in the run folder.
pub const SOCKET_FILE: &str = "rltui.sock";
/// Unix socket paths hold at most 108 bytes (`sun_path`); a run folder deeper than this
/// gets its socket in a private folder under the temporary directory instead.
const MAX_SOCKET_PATH: usize = 100;

/// A parameter change planned on the command line (`--change 200:alpha=0.05`): sent when the
/// program has reported `episode` episodes.
#[derive(Clone, Debug, PartialEq)]
pub struct PlannedChange {
    pub episode: u64,
    pub name: String,
    pub value: f64,
}

impl std::str::FromStr for PlannedChange {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        let usage = || format!("`{s}` is not EPISODE:NAME=VALUE (for example 200:alpha=0.05)");
        let (at, rest) = s.split_once(':').ok_or_else(usage)?;
        let (name, value) = rest.split_once('=').ok_or_else(usage)?;
        let episode = at.trim().parse().map_err(|_| usage())?;
        let value: f64 = value.trim().parse().map_err(|_| usage())?;
        if !value.is_finite() || name.trim().is_empty() {
            return Err(usage());
        }
        Ok(PlannedChange {
            episode,
            name: name.trim().to_string(),
            value,
        })
    }
}

/// How to run the program.
#[derive(Clone, Debug)]
pub struct Options {
    /// The program and its arguments.
    pub command: Vec<String>,
    /// A screen watches (frames and tables are asked for), or not (`--headless`).
    pub screen: bool,
    pub pace: Pace,
    pub tensorboard: bool,
    pub changes: Vec<PlannedChange>,
    /// How long a program asked to stop has before SIGINT, then SIGTERM, then SIGKILL.
    pub grace: Duration,
}

/// Where the socket goes: in the run folder, or (a folder too deep for a socket path) in a
/// private folder of the temporary directory, which the bridge removes at the end.
fn socket_path(run: &Path) -> Result<(PathBuf, Option<PathBuf>)> {
    let abs = std::path::absolute(run).unwrap_or_else(|_| run.to_path_buf());
    let inside = abs.join(SOCKET_FILE);
    if inside.as_os_str().len() <= MAX_SOCKET_PATH {
        return Ok((inside, None));
    }
    let stamp = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos());
    let dir = std::env::temp_dir().join(format!("rltui-{}-{stamp:x}", std::process::id()));
    std::fs::create_dir(&dir).with_context(|| format!("cannot create {}", dir.display()))?;
    std::fs::set_permissions(&dir, std::fs::Permissions::from_mode(0o700))
        .with_context(|| format!("cannot make {} private", dir.display()))?;
    Ok((dir.join(SOCKET_FILE), Some(dir)))
}

/// Starts the program with its run folder `run`; the handle is a worker's, so the screen and
/// the headless reader take it as they take a preset's.
pub fn start(opts: Options, run: RunDir) -> Result<Handle> {
    let (socket, private_dir) = socket_path(run.path())?;
    let listener = UnixListener::bind(&socket)
        .with_context(|| format!("cannot open rltui's socket {}", socket.display()))?;
    // Only the user's own processes may speak for the run.
    std::fs::set_permissions(&socket, std::fs::Permissions::from_mode(0o600))
        .with_context(|| format!("cannot make {} private", socket.display()))?;
    listener
        .set_nonblocking(true)
        .context("cannot set up rltui's socket")?;
    let (cmd_tx, cmd_rx) = unbounded();
    let (evt_tx, evt_rx) = bounded(1024);
    let (line_tx, line_rx) = bounded(4096);
    let echo = if opts.screen {
        child::Echo::Panel
    } else {
        child::Echo::Through
    };
    let program = match child::start(&opts.command, &socket, run.path(), echo, line_tx) {
        Ok(p) => p,
        Err(e) => {
            let _ = std::fs::remove_file(&socket);
            if let Some(d) = &private_dir {
                let _ = std::fs::remove_dir(d);
            }
            return Err(e);
        }
    };
    let stop = StopFlag::default();
    let failed = evt_tx.clone();
    let thread = std::thread::Builder::new()
        .name("rltui-program".into())
        .spawn(move || {
            let cleanup = (socket.clone(), private_dir);
            let result = bridge::run(bridge::Parts {
                opts,
                run,
                program,
                listener,
                commands: cmd_rx,
                events: evt_tx,
                lines: line_rx,
            });
            let _ = std::fs::remove_file(&cleanup.0);
            if let Some(d) = &cleanup.1 {
                let _ = std::fs::remove_dir(d);
            }
            if let Err(e) = &result {
                let _ = failed.send(crate::train::Event::Failed(format!("{e:#}")));
            }
            result
        })
        .context("cannot start the thread that watches the program")?;
    Ok(Handle {
        commands: cmd_tx,
        events: evt_rx,
        thread,
        stop,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_planned_change_reads_as_episode_name_value() {
        let c: PlannedChange = "200:alpha=0.05".parse().unwrap();
        assert_eq!((c.episode, c.name.as_str(), c.value), (200, "alpha", 0.05));
        assert!("alpha=0.05".parse::<PlannedChange>().is_err());
        assert!("1:alpha=nan".parse::<PlannedChange>().is_err());
    }

    #[test]
    fn a_deep_run_folder_gets_its_socket_in_a_private_folder() {
        let deep = PathBuf::from("/tmp").join("d".repeat(120));
        let (sock, private) = socket_path(&deep).unwrap();
        let private = private.unwrap();
        assert!(sock.as_os_str().len() < 108 && sock.starts_with(&private));
        let mode = std::fs::metadata(&private).unwrap().permissions().mode();
        assert_eq!(mode & 0o777, 0o700);
        std::fs::remove_dir(&private).unwrap();
        let (near, none) = socket_path(Path::new("/tmp/run")).unwrap();
        assert_eq!((near, none), (PathBuf::from("/tmp/run/rltui.sock"), None));
    }
}
