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
mod reaper;
mod record;
pub mod transport;
pub mod wire;

use std::os::fd::AsRawFd;
use std::time::Duration;

use anyhow::{Context, Result};
use crossbeam_channel::{bounded, unbounded};

use crate::io::RunDir;
use crate::train::stop::StopFlag;
use crate::train::{Handle, Pace};

pub use info::{PROGRAM_FILE, ProgramFile};
pub use transport::{SOCKET_DIR, SOCKET_FILE, Transport};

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
        let episode: u64 = at.trim().parse().map_err(|_| usage())?;
        if episode == 0 {
            return Err(format!(
                "`{s}`: a change applies at the end of an episode, and episodes count from 1 (for example 1:{})",
                rest.trim()
            ));
        }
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
    /// This process is the run's alone (the `rltui run` command): it becomes the subreaper of
    /// the program's tree and, at the end, stops every process left below it. A host that
    /// runs other children (a test calling [`start`]) sets it false: then only the program's
    /// own session, group and descendants are stopped, and no child of the host is touched.
    pub own_process: bool,
}

/// The program could not be started at all (no such program, a folder, a missing
/// interpreter): nothing of a run exists, so the folder made for it may go.
#[derive(Debug, thiserror::Error)]
#[error("{0:#}")]
pub struct NotStarted(pub anyhow::Error);

/// Starts the program with its run folder `run`; the handle is a worker's, so the screen and
/// the headless reader take it as they take a preset's.
pub fn start(opts: Options, run: RunDir) -> Result<Handle> {
    if opts.own_process {
        reaper::become_subreaper();
    }
    let ways = transport::open(run.path())?;
    let (listener, socket) = match ways.listener {
        Some((l, p)) => {
            l.set_nonblocking(true)
                .context("cannot set up rltui's socket")?;
            (Some(l), Some(p))
        }
        None => (None, None),
    };
    let private_dir = ways.private_dir;
    let (cmd_tx, cmd_rx) = unbounded();
    let (evt_tx, evt_rx) = bounded(1024);
    let (line_tx, line_rx) = bounded(4096);
    let echo = if opts.screen {
        child::Echo::Panel
    } else {
        child::Echo::Through
    };
    let started = child::start(
        &opts.command,
        child::Ways {
            fd: ways.child_end.as_raw_fd(),
            socket: socket.as_deref(),
        },
        run.path(),
        echo,
        line_tx,
    );
    // The program's end of the pair is the program's alone now: closed here, it closes when
    // the program (and whatever inherited it) has gone, and rltui reads the end.
    drop(ways.child_end);
    let program = match started {
        Ok(p) => p,
        Err(e) => {
            Transport::cleanup(socket.as_deref(), private_dir.as_deref());
            return Err(NotStarted(e).into());
        }
    };
    let guardian = reaper::Guardian::start(program.pid as i32, opts.grace);
    let stop = StopFlag::default();
    let failed = evt_tx.clone();
    let no_path = ways.no_path;
    let pair = ways.pair;
    let thread = std::thread::Builder::new()
        .name("rltui-program".into())
        .spawn(move || {
            let result = bridge::run(bridge::Parts {
                opts,
                run,
                program,
                pair,
                listener,
                no_path,
                guardian,
                commands: cmd_rx,
                events: evt_tx,
                lines: line_rx,
            });
            Transport::cleanup(socket.as_deref(), private_dir.as_deref());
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
        let zero = "0:alpha=0.05".parse::<PlannedChange>().unwrap_err();
        assert!(zero.contains("episodes count from 1"), "{zero}");
    }
}
