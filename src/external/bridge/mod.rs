//! The bridge's loop: the program's messages in as worker events, the screen's commands out
//! as messages, the child watched until it ends, and the run folder written throughout.
//! What each message does is in `incoming`, what each command does in `steering`.

mod ending;
mod incoming;
mod steering;

use std::io::Write;
use std::os::unix::net::{UnixListener, UnixStream};
use std::sync::Arc;
use std::time::{Duration, Instant};

use anyhow::Result;
use crossbeam_channel::{Receiver, Sender, bounded, select, tick};

use super::child::{OutputLine, Program, describe_exit, signal_name};
use super::info::{self, ProgramFile};
use super::reaper::Guardian;
use super::record::{self, Tally};
use super::wire::{Fault, Hello, Incoming, Outgoing, PROTOCOL, Read1, Reader, TableWhy};
use super::{Options, PlannedChange};

use crate::agent::QTable;
use crate::env::{Env, EnvSpec};
use crate::io::RunDir;
use crate::train::protocol::{Change, EventKind, Format, LiveStep};
use crate::train::summary::{ProgramSummary, StopReason};
use crate::train::{Command, Event, Pace, Param, Progress, RunState, Summary};

/// How often progress goes to the screen.
const PROGRESS_PERIOD: Duration = Duration::from_millis(40);
/// Frames a screen asks the program for, per second.
const FRAMES_PER_S: f64 = 20.0;
/// A program that has not connected by then is said to have not (once).
const CONNECT_PATIENCE: Duration = Duration::from_secs(30);
/// The run folder's streamed files reach the disk at least this often.
const FLUSH_PERIOD: Duration = Duration::from_secs(1);
/// How long a write to the program may block before the program counts as not reading.
const WRITE_TIMEOUT: Duration = Duration::from_secs(2);

pub(super) struct Parts {
    pub opts: Options,
    pub run: RunDir,
    pub program: Program,
    /// rltui's end of the pair the program inherited.
    pub pair: UnixStream,
    /// The socket behind `RLTUI_SOCKET`, where one could be made safely.
    pub listener: Option<UnixListener>,
    /// Why there is no socket path, where there is none.
    pub no_path: Option<String>,
    pub guardian: Option<Guardian>,
    pub commands: Receiver<Command>,
    pub events: Sender<Event>,
    pub lines: Receiver<OutputLine>,
}

/// The inherited pair's connection number; those through the path count from 1.
const PAIR: u32 = 0;

/// What the socket's threads report, each connection by its number.
enum Inbound {
    /// A connection through the path, from the program's own tree.
    Opened(u32, UnixStream),
    /// A connection through the path from someone else: closed before it was read.
    Stranger(String),
    Read(u32, Read1),
}

/// The one connection that speaks for the program, and the ones that have not spoken.
pub(super) struct Connections {
    /// The connection that spoke first (or came through the path first).
    pub chosen: Option<u32>,
    /// Writers of the connections not (yet) chosen.
    pub waiting: Vec<(u32, UnixStream)>,
    /// A table was read and not yet handled: its reader waits to read the next.
    pub table_slots: Receiver<()>,
}

/// A change sent and not yet applied by the program.
struct Pending {
    id: u64,
    index: usize,
    old: f64,
    new: f64,
}

struct Bridge {
    opts: Options,
    run: RunDir,
    events: Sender<Event>,
    program: Program,
    guardian: Option<Guardian>,
    conns: Connections,
    no_path: Option<String>,
    writer: Option<UnixStream>,
    connected: bool,
    /// The connection has ended (a bye, a close, a fault that ends it).
    closed: bool,
    hello: Option<Hello>,
    file: ProgramFile,
    spec: EnvSpec,
    env: Option<Box<dyn Env>>,
    params: Vec<Param>,
    values: Vec<f64>,
    next_id: u64,
    pending: Vec<Pending>,
    planned: Vec<PlannedChange>,
    tally: Tally,
    paused: bool,
    /// One episode let through (`n`): paused again when it ends.
    stepping: bool,
    pace: Pace,
    table: Option<(Vec<usize>, Arc<QTable>, bool)>,
    /// A table asked for and not yet come.
    asked: Option<TableWhy>,
    exports: Vec<Format>,
    problems: Vec<String>,
    stop_asked: Option<Instant>,
    escalated: u8,
    started: Instant,
    paused_since: Option<Instant>,
    paused_total: Duration,
    last_progress: Instant,
    last_flush: Instant,
    warned_connect: bool,
    /// When the last table went to the screen: a program that sends tables unasked, as
    /// fast as it can, has them drawn a few times a second, not queued.
    last_snapshot: Option<Instant>,
    /// The program went on while paused (said once).
    ignores_pause: bool,
}

pub(super) fn run(parts: Parts) -> Result<Summary> {
    let Parts {
        opts,
        run,
        program,
        pair,
        listener,
        no_path,
        guardian,
        commands,
        events,
        lines,
    } = parts;
    let (in_tx, in_rx) = bounded(8192);
    // One table at a time between a reader and the bridge (issue 41: a flood of 64 MiB
    // tables grew rltui by gigabytes).
    let (slot_tx, slot_rx) = bounded::<()>(1);
    let done = crate::train::stop::StopFlag::default();
    let mut conns = Connections {
        chosen: None,
        waiting: Vec::new(),
        table_slots: slot_rx,
    };
    if let Ok(reader) = pair.try_clone() {
        spawn_reader(PAIR, reader, in_tx.clone(), slot_tx.clone());
        conns.waiting.push((PAIR, pair));
    }
    let accept = listener.map(|l| spawn_accept(l, in_tx, slot_tx, done.clone()));
    let name = info::default_name(&opts.command);
    let mut b = Bridge {
        file: ProgramFile {
            command: opts.command.clone(),
            name,
            env: None,
            env_known: false,
            params: Vec::new(),
            episodes: None,
            table_shape: Vec::new(),
            metrics: Vec::new(),
            client: String::new(),
        },
        spec: info::environment(None).0,
        env: None,
        pace: opts.pace,
        planned: opts.changes.clone(),
        opts,
        run,
        events,
        program,
        guardian,
        conns,
        no_path,
        writer: None,
        connected: false,
        closed: false,
        hello: None,
        params: Vec::new(),
        values: Vec::new(),
        next_id: 1,
        pending: Vec::new(),
        tally: Tally::new(),
        paused: false,
        stepping: false,
        table: None,
        asked: None,
        exports: Vec::new(),
        problems: Vec::new(),
        stop_asked: None,
        escalated: 0,
        started: Instant::now(),
        paused_since: None,
        paused_total: Duration::ZERO,
        last_progress: Instant::now(),
        last_flush: Instant::now(),
        warned_connect: false,
        last_snapshot: None,
        ignores_pause: false,
    };
    b.record(EventKind::Start, "program", "", &b.opts.command.join(" "))?;
    if b.opts.screen {
        // The screen shows the run (and the program's output) before the program connects;
        // a headless run names it once, at the hello.
        b.started_event();
    }
    let result = b.serve(&in_rx, &commands, &lines);
    done.raise();
    if let Some(a) = accept {
        let _ = a.join();
    }
    match result {
        Ok(summary) => Ok(summary),
        Err(e) => Err(b.after_error(e)),
    }
}

/// Reads connection `id` until it ends; each table waits for the one before it to be
/// handled (`slots`).
fn spawn_reader(id: u32, stream: UnixStream, tx: Sender<Inbound>, slots: Sender<()>) {
    std::thread::spawn(move || {
        let mut r = Reader::with_table_gate(
            std::io::BufReader::with_capacity(1 << 16, stream),
            move || {
                let _ = slots.send(());
            },
        );
        loop {
            let m = r.read();
            let end = matches!(
                m,
                Read1::End | Read1::Fault(Fault::CutShort(_) | Fault::TooBig(_))
            );
            if tx.send(Inbound::Read(id, m)).is_err() || end {
                return;
            }
        }
    });
}

/// Takes connections through the path: one from a process of the program's own tree is
/// handed to the bridge (which takes one connection per run), any other is closed unread.
fn spawn_accept(
    listener: UnixListener,
    tx: Sender<Inbound>,
    slots: Sender<()>,
    done: crate::train::stop::StopFlag,
) -> std::thread::JoinHandle<()> {
    std::thread::spawn(move || {
        let mut next = PAIR + 1;
        while !done.raised() {
            match listener.accept() {
                Ok((stream, _)) => {
                    let _ = stream.set_nonblocking(false);
                    if let Some(why) = super::transport::stranger(&stream) {
                        let _ = stream.shutdown(std::net::Shutdown::Both);
                        if tx.send(Inbound::Stranger(why)).is_err() {
                            return;
                        }
                        continue;
                    }
                    let Ok(reader) = stream.try_clone() else {
                        continue;
                    };
                    let id = next;
                    next += 1;
                    if tx.send(Inbound::Opened(id, stream)).is_err() {
                        return;
                    }
                    spawn_reader(id, reader, tx.clone(), slots.clone());
                }
                Err(e) if e.kind() == std::io::ErrorKind::WouldBlock => {
                    std::thread::sleep(Duration::from_millis(20));
                }
                Err(_) => std::thread::sleep(Duration::from_millis(50)),
            }
        }
    })
}

impl Bridge {
    fn serve(
        &mut self,
        inbound: &Receiver<Inbound>,
        commands: &Receiver<Command>,
        lines: &Receiver<OutputLine>,
    ) -> Result<Summary> {
        let ticker = tick(PROGRESS_PERIOD);
        let mut commands = commands.clone();
        loop {
            select! {
                recv(inbound) -> m => if let Ok(m) = m { self.inbound(m)? },
                recv(commands) -> c => match c {
                    Ok(c) => self.command(c)?,
                    // The screen has gone: the program is asked to stop, as by a quit.
                    Err(_) => { commands = crossbeam_channel::never(); self.command(Command::Quit)?; }
                },
                recv(lines) -> l => if let Ok(l) = l { self.output(l) },
                recv(ticker) -> _ => {
                    if let Some(status) = self.program.try_wait() {
                        return self.finish(status, inbound, lines);
                    }
                    self.escalate();
                    // Readers (`rltui watch`) see the rows within a second, as a preset's.
                    if self.last_flush.elapsed() >= FLUSH_PERIOD {
                        self.run.flush()?;
                        self.last_flush = Instant::now();
                    }
                    if !self.connected && !self.warned_connect && self.started.elapsed() > CONNECT_PATIENCE {
                        self.warned_connect = true;
                        self.log(format!(
                            "the program has not connected to rltui in {} s (a script without an rltui Monitor never does) · l shows its output",
                            CONNECT_PATIENCE.as_secs()
                        ));
                    }
                    self.progress(false);
                }
            }
        }
    }

    fn named_values(&self) -> Vec<(String, f64)> {
        self.params
            .iter()
            .zip(&self.values)
            .map(|(p, v)| (p.name().to_string(), *v))
            .collect()
    }

    fn running_s(&self) -> f64 {
        let paused = self.paused_total + self.paused_since.map_or(Duration::ZERO, |s| s.elapsed());
        self.started.elapsed().saturating_sub(paused).as_secs_f64()
    }

    fn log(&self, line: String) {
        // Headless, it goes to stderr among the program's own lines: it says whose it is.
        let line = if self.opts.screen {
            line
        } else {
            format!("rltui: {line}")
        };
        let _ = self.events.try_send(Event::Log(line));
    }

    /// A fault of the program's: said on the status line, kept once in the summary.
    fn problem(&mut self, text: String) {
        self.log(text.clone());
        if !self.problems.contains(&text) && self.problems.len() < 20 {
            self.problems.push(text);
        }
    }

    fn output(&self, l: OutputLine) {
        // The panel may miss lines when the screen is slow; program.log has them all.
        let _ = self.events.try_send(Event::Output {
            stderr: l.stderr,
            line: l.text,
        });
    }

    fn send(&mut self, m: &Outgoing) {
        let Some(w) = self.writer.as_mut() else {
            return;
        };
        if w.write_all(m.line().as_bytes()).is_err() {
            self.writer = None;
            self.problem(
                "the program stopped reading rltui's messages; keys no longer reach it".into(),
            );
        }
    }

    fn record(&mut self, kind: EventKind, key: &str, old: &str, new: &str) -> Result<()> {
        let wall = self.started.elapsed().as_secs_f64();
        self.run.event(
            self.tally.episodes,
            self.tally.steps,
            kind.name(),
            key,
            old,
            new,
            wall,
        )
    }

    fn started_event(&mut self) {
        let info = info::run_info(&self.file, &self.spec, &self.params, self.run.path());
        let _ = self.events.send(Event::Started(Box::new(info)));
        self.progress(true);
    }

    fn state(&self) -> RunState {
        if self.paused {
            RunState::Paused
        } else {
            RunState::Running
        }
    }

    fn progress(&mut self, force: bool) {
        if !force && self.last_progress.elapsed() < PROGRESS_PERIOD {
            return;
        }
        let chunk = std::mem::take(&mut self.tally.chunk);
        let running = self.running_s();
        let find = |names: &[&str]| {
            self.params
                .iter()
                .zip(&self.values)
                .find(|(p, _)| names.contains(&p.name()))
                .map(|(_, v)| *v)
        };
        let p = Progress {
            episodes: self.tally.episodes,
            steps: self.tally.steps,
            chunk,
            epsilon: self.tally.epsilon,
            alpha: self.tally.alpha,
            gamma: find(&["gamma", "discount"]).unwrap_or(0.0),
            mean_last100: self.tally.last100.mean(),
            mean_over: 100,
            steps_per_s: if running > 0.0 {
                self.tally.steps as f64 / running
            } else {
                0.0
            },
            loss: self.tally.loss,
            wall_s: self.started.elapsed().as_secs_f64(),
            train_s: running,
            running_s: running,
            pace: self.pace,
            curve: None,
            last_return: self.tally.last_return,
            state: self.state(),
            budget: self
                .file
                .episodes
                .map_or(crate::train::Budget::None, crate::train::Budget::Episodes),
            own: self
                .params
                .iter()
                .zip(&self.values)
                .map(|(p, v)| (*p, *v))
                .collect(),
        };
        match self.events.try_send(Event::Progress(p)) {
            Ok(()) => self.last_progress = Instant::now(),
            // A slow screen: the episodes go into the next progress event.
            Err(e) => {
                if let Event::Progress(p) = e.into_inner() {
                    self.tally.chunk.merge(&p.chunk);
                }
            }
        }
    }
}
