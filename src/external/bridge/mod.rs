//! The bridge's loop: the program's messages in as worker events, the screen's commands out
//! as messages, the child watched until it ends, and the run folder written throughout.
//! What each message does is in `incoming`, what each command does in `steering`.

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
    pub listener: UnixListener,
    pub commands: Receiver<Command>,
    pub events: Sender<Event>,
    pub lines: Receiver<OutputLine>,
}

/// What the socket's threads report.
enum Inbound {
    Connected(UnixStream),
    Refused,
    Read(Read1),
}

/// A change sent and not yet applied by the program.
struct Pending {
    id: u64,
    index: usize,
    old: f64,
}

struct Bridge {
    opts: Options,
    run: RunDir,
    events: Sender<Event>,
    program: Program,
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
}

pub(super) fn run(parts: Parts) -> Result<Summary> {
    let Parts {
        opts,
        run,
        program,
        listener,
        commands,
        events,
        lines,
    } = parts;
    let (in_tx, in_rx) = bounded(8192);
    let done = crate::train::stop::StopFlag::default();
    let accept = spawn_accept(listener, in_tx, done.clone());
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
    };
    b.record(EventKind::Start, "program", "", &b.opts.command.join(" "))?;
    if b.opts.screen {
        // The screen shows the run (and the program's output) before the program connects;
        // a headless run names it once, at the hello.
        b.started_event();
    }
    let result = b.serve(&in_rx, &commands, &lines);
    done.raise();
    let _ = accept.join();
    match result {
        Ok(summary) => Ok(summary),
        Err(e) => {
            // The folder could not be written (a full disk): the program is stopped, not
            // left running unrecorded.
            b.send(&Outgoing::Stop);
            b.program.signal(libc::SIGTERM);
            let _ = b.program.child.wait();
            Err(e)
        }
    }
}

/// Takes the program's connection; any later one is told why it is refused and closed.
fn spawn_accept(
    listener: UnixListener,
    tx: Sender<Inbound>,
    done: crate::train::stop::StopFlag,
) -> std::thread::JoinHandle<()> {
    std::thread::spawn(move || {
        let mut taken = false;
        while !done.raised() {
            match listener.accept() {
                Ok((stream, _)) if !taken => {
                    taken = true;
                    let _ = stream.set_nonblocking(false);
                    let Ok(reader) = stream.try_clone() else {
                        continue;
                    };
                    if tx.send(Inbound::Connected(stream)).is_err() {
                        return;
                    }
                    let tx = tx.clone();
                    std::thread::spawn(move || {
                        let mut r = Reader::new(std::io::BufReader::with_capacity(1 << 16, reader));
                        loop {
                            let m = r.read();
                            let end = matches!(
                                m,
                                Read1::End | Read1::Fault(Fault::CutShort(_) | Fault::TooBig(_))
                            );
                            if tx.send(Inbound::Read(m)).is_err() || end {
                                return;
                            }
                        }
                    });
                }
                Ok((mut stream, _)) => {
                    let _ = stream.set_nonblocking(false);
                    let _ = stream.set_write_timeout(Some(Duration::from_millis(200)));
                    let line = Outgoing::Error(
                        "rltui takes one connection per run and has one already".into(),
                    )
                    .line();
                    let _ = stream.write_all(line.as_bytes());
                    let _ = tx.send(Inbound::Refused);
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

    /// Every message and line still on their way once the program has ended, then the
    /// summary; the connection is given a moment to deliver its last table.
    fn finish(
        &mut self,
        status: std::process::ExitStatus,
        inbound: &Receiver<Inbound>,
        lines: &Receiver<OutputLine>,
    ) -> Result<Summary> {
        let until = Instant::now() + Duration::from_secs(2);
        while !self.closed && self.connected && Instant::now() < until {
            match inbound.recv_timeout(Duration::from_millis(50)) {
                Ok(m) => self.inbound(m)?,
                Err(crossbeam_channel::RecvTimeoutError::Timeout) => {}
                Err(_) => break,
            }
        }
        for m in inbound.try_iter() {
            self.inbound(m)?;
        }
        self.program.drain(Duration::from_secs(1));
        for l in lines.try_iter() {
            self.output(l);
        }
        if !self.connected {
            self.problem(
                "the program never connected to rltui (it created no rltui Monitor)".into(),
            );
        }
        for p in std::mem::take(&mut self.pending) {
            let name = self.params[p.index].name();
            self.problem(format!(
                "the program never applied change {} (of {name}); events.csv does not record it",
                p.id
            ));
        }
        let (ended, _) = describe_exit(status);
        if let Some((shape, q, _)) = &self.table {
            let (shape, q) = (shape.clone(), q.clone());
            let path =
                record::write_table(self.run.path(), "qtable.npy", Format::Npy, &shape, &q, None)?;
            let _ = self.events.try_send(Event::Saved(path));
        }
        self.record(EventKind::Finish, "program", "", &ended)?;
        self.run.flush()?;
        let summary = self.summary(status);
        let mut json = serde_json::to_string_pretty(&summary)?;
        json.push('\n');
        self.run.write_summary(&json)?;
        self.progress(true);
        let _ = self.events.send(Event::Finished(Box::new(summary.clone())));
        Ok(summary)
    }

    fn summary(&self, status: std::process::ExitStatus) -> Summary {
        use std::os::unix::process::ExitStatusExt;
        let (ended, _) = describe_exit(status);
        let running = self.running_s();
        Summary {
            preset: None,
            env: self.spec.id.clone(),
            agent: info::program_title(&self.opts.command),
            seed: self.hello.as_ref().and_then(|h| h.seed).unwrap_or(0),
            episodes: self.tally.episodes,
            steps: self.tally.steps,
            wall_s: running,
            steps_per_s: if running > 0.0 {
                self.tally.steps as f64 / running
            } else {
                0.0
            },
            train_mean_return_last100: self.tally.last100.mean(),
            stopped: if self.stop_asked.is_some() {
                StopReason::Quit
            } else {
                StopReason::Exited
            },
            fault: None,
            eval: None,
            eval_wall_s: None,
            planning: None,
            run_dir: self.run.path().display().to_string(),
            program: Some(ProgramSummary {
                command: self.opts.command.clone(),
                exit_code: status.code(),
                signal: status.signal(),
                ended,
                connected: self.connected,
                params: self.named_values().into_iter().collect(),
                problems: self.problems.clone(),
            }),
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
