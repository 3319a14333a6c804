//! The bridge's loop: the program's messages in as worker events, the screen's commands out
//! as messages, the child watched until it ends, and the run folder written throughout.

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

    fn inbound(&mut self, m: Inbound) -> Result<()> {
        match m {
            Inbound::Connected(stream) => {
                let _ = stream.set_write_timeout(Some(WRITE_TIMEOUT));
                self.writer = Some(stream);
                self.connected = true;
            }
            Inbound::Refused => self.problem(
                "the program opened a second connection to rltui; it was refused (one Monitor per run)".into(),
            ),
            Inbound::Read(Read1::End) => {
                self.closed = true;
                self.writer = None;
            }
            Inbound::Read(Read1::Fault(f)) => {
                if matches!(f, Fault::CutShort(_) | Fault::TooBig(_)) {
                    self.closed = true;
                    self.writer = None;
                }
                self.problem(f.to_string());
            }
            Inbound::Read(Read1::Message(m)) => self.message(*m)?,
        }
        Ok(())
    }

    fn message(&mut self, m: Incoming) -> Result<()> {
        if self.hello.is_none() && !matches!(m, Incoming::Hello(_) | Incoming::Bye) {
            self.problem("the program sent a message before its hello; it was skipped".into());
            return Ok(());
        }
        match m {
            Incoming::Hello(h) => self.on_hello(h)?,
            Incoming::Episode {
                ret,
                len,
                metrics,
                params,
            } => self.on_episode(ret, len, &metrics, &params)?,
            Incoming::Ack { id, value, .. } => self.on_ack(id, value)?,
            Incoming::Step {
                obs, ret, t, done, ..
            } => {
                if let Some(env) = self.env.as_mut()
                    && self.opts.screen
                    && let Some(view) = info::view_of(env.as_mut(), &obs)
                {
                    let _ = self.events.try_send(Event::Live(LiveStep {
                        view,
                        episode: self.tally.episodes + 1,
                        step: t.unwrap_or(0),
                        epsilon: self.tally.epsilon,
                        explored: None,
                        ret: ret.unwrap_or(0.0),
                        done,
                    }));
                }
            }
            Incoming::Table { shape, why, values } => self.on_table(shape, why, values)?,
            Incoming::Bye => {
                self.closed = true;
            }
        }
        Ok(())
    }

    fn on_hello(&mut self, h: Hello) -> Result<()> {
        if self.hello.is_some() {
            self.problem("the program said hello twice; the second was skipped".into());
            return Ok(());
        }
        if h.protocol != PROTOCOL {
            self.send(&Outgoing::Error(format!(
                "this rltui speaks protocol {PROTOCOL}, the program {}: install the rltui package that came with it (pip install ./python)",
                h.protocol
            )));
            self.problem(format!(
                "the program speaks protocol {}, this rltui {PROTOCOL}; install the Python package of this rltui (pip install ./python)",
                h.protocol
            ));
            self.writer = None;
            return Ok(());
        }
        let (spec, env) = info::environment(h.env.as_deref());
        if h.env.is_some() && env.is_none() {
            self.log(format!(
                "rltui does not know the environment {}; the run goes on without its view",
                h.env.as_deref().unwrap_or_default()
            ));
        }
        self.spec = spec;
        self.env = env;
        if let Some(env) = self.env.as_mut() {
            // The map (or the cart) before the first frame comes.
            env.reset(Some(0));
            let view = env.view();
            let _ = self.events.try_send(Event::Frames(crate::train::Replay {
                frames: vec![view],
                ..Default::default()
            }));
        }
        self.params = info::params(&h);
        self.values = h.params.iter().map(|d| d.value).collect();
        self.file.env = h.env.clone();
        self.file.env_known = self.env.is_some();
        self.file.params = self.named_values();
        self.file.episodes = h.episodes;
        self.file.metrics = h.metrics.clone();
        self.file.client = h.client.clone();
        if let Some(n) = &h.name {
            self.file.name = n.clone();
        }
        self.hello = Some(h);
        self.write_program_file()?;
        if self.opts.tensorboard {
            let text = serde_json::to_string_pretty(&self.file)?;
            self.run.open_tensorboard(&text)?;
        }
        // Changes planned on the command line travel with the welcome: the program applies
        // each at the end of its episode, exactly, as a preset's `train.changes` are.
        let mut planned = Vec::new();
        for c in std::mem::take(&mut self.planned) {
            let Some(index) = self.params.iter().position(|p| p.name() == c.name) else {
                self.problem(format!(
                    "--change names {}, which the program did not declare",
                    c.name
                ));
                continue;
            };
            let (lo, hi) = self.params[index].range();
            let value = c.value.clamp(lo, hi);
            let id = self.next_id;
            self.next_id += 1;
            self.pending.push(Pending {
                id,
                index,
                old: self.values[index],
            });
            planned.push(super::wire::Planned {
                id,
                episode: c.episode,
                name: c.name,
                value,
            });
        }
        self.send(&Outgoing::Welcome {
            paused: self.paused,
            pace: self.pace,
            frames_per_s: if self.opts.screen { FRAMES_PER_S } else { 0.0 },
            planned,
        });
        self.started_event();
        Ok(())
    }

    fn write_program_file(&self) -> Result<()> {
        let mut text = serde_json::to_string_pretty(&self.file)?;
        text.push('\n');
        crate::io::write_atomic(&self.run.path().join(info::PROGRAM_FILE), text.as_bytes())
    }

    fn on_episode(
        &mut self,
        ret: Option<f64>,
        len: u64,
        metrics: &[(String, Option<f64>)],
        params: &[(String, f64)],
    ) -> Result<()> {
        let n = self.tally.episodes + 1;
        let ret = match ret {
            Some(r) if r.is_finite() => r,
            other => {
                self.problem(format!(
                    "episode {n}'s return is not a number ({}); its row says NaN",
                    other.map_or("null".into(), |r| r.to_string())
                ));
                f64::NAN
            }
        };
        for (k, v) in params {
            if let Some(i) = self.params.iter().position(|p| p.name() == k) {
                self.values[i] = *v;
            }
        }
        let declared = self.file.metrics.clone();
        let wall = self.started.elapsed().as_secs_f64();
        let values = self.named_values();
        let fresh = record::episode(
            &mut self.run,
            &mut self.tally,
            &declared,
            ret,
            len,
            metrics,
            &values,
            wall,
        )?;
        if self.file.metrics != *self.tally.columns.as_ref().unwrap_or(&declared) {
            self.file.metrics = self.tally.columns.clone().unwrap_or_default();
            self.write_program_file()?;
        }
        for k in fresh {
            self.problem(format!(
                "the metric {k} first came after episode 1, so metrics.csv has no column for it (declare it: Monitor(metrics=[\"{k}\"]))"
            ));
        }
        if self.stepping {
            self.stepping = false;
            self.set_paused(true);
        }
        self.progress(false);
        Ok(())
    }

    fn on_ack(&mut self, id: u64, value: f64) -> Result<()> {
        let Some(at) = self.pending.iter().position(|p| p.id == id) else {
            self.problem(format!(
                "the program acknowledged change {id}, which rltui never sent"
            ));
            return Ok(());
        };
        let p = self.pending.remove(at);
        self.values[p.index] = value;
        let name = self.params[p.index].name();
        let (old, new) = (p.old.to_string(), value.to_string());
        self.record(EventKind::Set, name, &old, &new)?;
        let _ = self.events.try_send(Event::Applied(Change {
            episode: self.tally.episodes,
            steps: self.tally.steps,
            kind: EventKind::Set,
            key: name.to_string(),
            old,
            new,
        }));
        self.progress(true);
        Ok(())
    }

    fn on_table(&mut self, shape: Vec<usize>, why: TableWhy, values: Vec<f64>) -> Result<()> {
        if let Some((known, _, _)) = &self.table
            && *known != shape
        {
            self.problem(format!(
                "the program's table changed shape from {known:?} to {shape:?}; rltui keeps the first shape, so it was skipped"
            ));
            return Ok(());
        }
        let Some(q) = record::as_qtable(&shape, values) else {
            return Ok(());
        };
        if self.table.is_none() {
            if let Some(n) = self.spec.n_states().filter(|&n| n > 0 && n != q.n_states()) {
                self.problem(format!(
                    "the program's table has {} rows of states, {} has {n}; it was skipped",
                    q.n_states(),
                    self.spec.id
                ));
                return Ok(());
            }
            self.file.table_shape = shape.clone();
            self.write_program_file()?;
            if self.opts.screen {
                // The heatmap learns the table's shape.
                self.started_event();
            }
        }
        let q = Arc::new(q);
        let saving = why == TableWhy::Save || self.asked == Some(TableWhy::Save);
        self.asked = None;
        self.table = Some((shape.clone(), q.clone(), why == TableWhy::Final));
        let _ = self.events.try_send(Event::Snapshot(q.clone()));
        if saving {
            let path =
                record::write_table(self.run.path(), "qtable.npy", Format::Npy, &shape, &q, None)?;
            self.record(EventKind::Save, "qtable", "", "qtable.npy")?;
            let _ = self.events.try_send(Event::Saved(path));
        }
        for format in std::mem::take(&mut self.exports) {
            let name = format!("qtable-ep{}.{}", self.tally.episodes, format.extension());
            let spec = self.env.as_ref().map(|_| &self.spec);
            match record::write_table(self.run.path(), &name, format, &shape, &q, spec) {
                Ok(path) => {
                    self.record(EventKind::Export, "qtable", "", &name)?;
                    self.log(format!("exported {}", path.display()));
                }
                Err(e) => self.log(format!("{e:#}")),
            }
        }
        Ok(())
    }

    fn set_paused(&mut self, paused: bool) {
        match (self.paused, paused) {
            (false, true) => self.paused_since = Some(Instant::now()),
            (true, false) => {
                if let Some(s) = self.paused_since.take() {
                    self.paused_total += s.elapsed();
                }
            }
            _ => {}
        }
        self.paused = paused;
        self.progress(true);
    }

    fn ask_set(&mut self, index: usize, value: f64) {
        let param = self.params[index];
        let (lo, hi) = param.range();
        let value = value.clamp(lo, hi);
        let id = self.next_id;
        self.next_id += 1;
        self.pending.push(Pending {
            id,
            index,
            old: self.values[index],
        });
        self.send(&Outgoing::Set {
            id,
            name: param.name().to_string(),
            value,
        });
        self.log(format!(
            "asked the program to set {} to {value}: it applies it at its next episode (or step)",
            param.name()
        ));
    }

    fn ask_table(&mut self, why: TableWhy) -> bool {
        if self.table.is_none() {
            return false;
        }
        if self.asked.is_none() || why == TableWhy::Save {
            self.asked = Some(why);
            self.send(&Outgoing::WantTable(why));
        }
        true
    }

    fn command(&mut self, c: Command) -> Result<()> {
        match c {
            Command::Pause => {
                self.send(&Outgoing::Pause);
                self.stepping = false;
                self.set_paused(true);
            }
            Command::Resume => {
                self.send(&Outgoing::Resume);
                self.stepping = false;
                self.set_paused(false);
            }
            Command::StepEpisode => {
                self.send(&Outgoing::StepEpisode);
                self.stepping = true;
                self.set_paused(false);
            }
            Command::Set(param, value) => match self.params.iter().position(|p| *p == param) {
                Some(i) if self.writer.is_some() => self.ask_set(i, value),
                Some(_) => self
                    .log("the program's connection has ended: the change cannot reach it".into()),
                None => {}
            },
            Command::ExtendBudget(_) => self
                .log("the program decides how long it runs; rltui has no budget to extend".into()),
            Command::Save => {
                if !self.ask_table(TableWhy::Save) {
                    self.log("the program registered no table (mon.table(Q)), so there is nothing to save".into());
                }
            }
            Command::Export(format) => {
                if self.ask_table(TableWhy::Snapshot) {
                    self.exports.push(format);
                } else {
                    self.log("the program registered no table (mon.table(Q)), so there is nothing to export".into());
                }
            }
            Command::Snapshot => {
                if self.opts.screen {
                    self.ask_table(TableWhy::Snapshot);
                }
            }
            Command::Replay => {}
            Command::SetPace(p) => {
                self.pace = p;
                self.send(&Outgoing::Pace(p));
                self.progress(true);
            }
            Command::Quit => {
                if self.stop_asked.is_none() {
                    self.stop_asked = Some(Instant::now());
                    self.record(EventKind::Quit, "program", "", "asked to stop")?;
                    if self.writer.is_some() {
                        self.send(&Outgoing::Stop);
                        self.log(format!(
                            "asked the program to stop; it has {} s before SIGINT",
                            self.opts.grace.as_secs_f64()
                        ));
                    } else {
                        // Nothing to ask through: the program hears it as a Ctrl-C.
                        self.escalated = 1;
                        self.program.signal(libc::SIGINT);
                        self.log(
                            "sent the program SIGINT (it has no connection to ask through)".into(),
                        );
                    }
                }
            }
        }
        Ok(())
    }

    /// A program asked to stop that has not: SIGINT, then SIGTERM, then SIGKILL, a grace
    /// period apart.
    fn escalate(&mut self) {
        let Some(asked) = self.stop_asked else {
            return;
        };
        let waited = asked.elapsed();
        let steps = [(libc::SIGINT, 1u32), (libc::SIGTERM, 2), (libc::SIGKILL, 3)];
        for (i, (sig, after)) in steps.into_iter().enumerate() {
            if self.escalated as usize == i && waited >= self.opts.grace * after {
                self.escalated += 1;
                self.program.signal(sig);
                self.problem(format!(
                    "the program had not stopped {} s after it was asked; rltui sent it {}",
                    (self.opts.grace * after).as_secs_f64(),
                    signal_name(sig)
                ));
            }
        }
    }
}
