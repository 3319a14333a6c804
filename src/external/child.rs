//! The user's program as a child process: started with `RLTUI_SOCKET` in its environment, in
//! a process group of its own (a Ctrl-C at the terminal reaches rltui, which asks the program
//! to stop, rather than killing it mid-write), its output copied line by line into
//! `program.log` and handed on, and stopped by escalation when it will not stop when asked.

use std::io::{BufRead, BufReader, Read, Write};
use std::os::unix::process::{CommandExt, ExitStatusExt};
use std::path::Path;
use std::process::{Child, Command, ExitStatus, Stdio};
use std::sync::{Arc, Mutex};

use anyhow::{Context, Result};
use crossbeam_channel::Sender;

/// The variable the program finds rltui's socket by.
pub const SOCKET_VAR: &str = "RLTUI_SOCKET";
/// The run folder, for a program that wants to put its own files beside rltui's.
pub const RUN_DIR_VAR: &str = "RLTUI_RUN_DIR";
/// The program's output, in the run folder.
pub const LOG_FILE: &str = "program.log";
/// The longest line kept whole; a longer one is cut and marked (a progress bar's carriage
/// returns without a newline would otherwise grow one line without end).
const MAX_OUTPUT_LINE: usize = 4096;

/// A line the program printed, and on which stream.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct OutputLine {
    pub stderr: bool,
    pub text: String,
}

/// Where the program's output goes besides `program.log`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Echo {
    /// To the screen's log panel (through the channel).
    Panel,
    /// Through to rltui's own stdout and stderr (headless).
    Through,
}

pub struct Program {
    pub child: Child,
    pub pid: u32,
    /// The readers of stdout and stderr, joined at the end so the log is complete.
    readers: Vec<std::thread::JoinHandle<()>>,
}

/// Starts `command` with the socket's path in its environment.
pub fn start(
    command: &[String],
    socket: &Path,
    run_dir: &Path,
    echo: Echo,
    lines: Sender<OutputLine>,
) -> Result<Program> {
    let (program, args) = command
        .split_first()
        .context("give the program to run after --: rltui run -- python train.py")?;
    let log = std::fs::File::create(run_dir.join(LOG_FILE))
        .with_context(|| format!("cannot create {}", run_dir.join(LOG_FILE).display()))?;
    let log = Arc::new(Mutex::new(std::io::BufWriter::new(log)));
    let mut cmd = Command::new(program);
    cmd.args(args)
        .env(SOCKET_VAR, socket)
        .env(RUN_DIR_VAR, run_dir)
        // Python's output is block-buffered into a pipe: unbuffered, each line shows as it is
        // printed.
        .env("PYTHONUNBUFFERED", "1")
        .stdin(if echo == Echo::Through {
            Stdio::inherit()
        } else {
            Stdio::null()
        })
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .process_group(0);
    // SAFETY: prctl is async-signal-safe and touches nothing of the parent's: the child is
    // sent SIGTERM if rltui dies without stopping it (a kill -9), instead of running on.
    unsafe {
        cmd.pre_exec(|| {
            libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGTERM);
            Ok(())
        });
    }
    let mut child = cmd.spawn().map_err(|e| match e.kind() {
        std::io::ErrorKind::NotFound => anyhow::anyhow!(
            "cannot run {program}: no such program (check its name, or give its path)"
        ),
        std::io::ErrorKind::PermissionDenied => anyhow::anyhow!(
            "cannot run {program}: permission denied (is it executable? chmod +x it, or run it through its interpreter)"
        ),
        _ => anyhow::anyhow!("cannot run {program}: {e}"),
    })?;
    let pid = child.id();
    let mut readers = Vec::new();
    if let Some(out) = child.stdout.take() {
        readers.push(copy_lines(out, false, log.clone(), echo, lines.clone()));
    }
    if let Some(err) = child.stderr.take() {
        readers.push(copy_lines(err, true, log, echo, lines));
    }
    Ok(Program {
        child,
        pid,
        readers,
    })
}

fn copy_lines(
    stream: impl Read + Send + 'static,
    stderr: bool,
    log: Arc<Mutex<std::io::BufWriter<std::fs::File>>>,
    echo: Echo,
    lines: Sender<OutputLine>,
) -> std::thread::JoinHandle<()> {
    std::thread::spawn(move || {
        let mut reader = BufReader::new(stream);
        let mut buf = Vec::new();
        loop {
            buf.clear();
            let n = match (&mut reader)
                .take(MAX_OUTPUT_LINE as u64)
                .read_until(b'\n', &mut buf)
            {
                Ok(0) | Err(_) => break,
                Ok(n) => n,
            };
            {
                let mut log = log.lock().unwrap_or_else(|e| e.into_inner());
                let _ = log.write_all(&buf[..n]);
                if buf.last() != Some(&b'\n') {
                    let _ = log.write_all(b"\n");
                }
                let _ = log.flush();
            }
            if echo == Echo::Through {
                let _ = if stderr {
                    std::io::stderr().write_all(&buf)
                } else {
                    std::io::stdout().write_all(&buf)
                };
                continue;
            }
            let text = String::from_utf8_lossy(&buf);
            // What a terminal would show of it: the last of its carriage-return rewrites,
            // without escapes.
            let text = text.trim_end_matches(['\n', '\r']);
            let text = text.rsplit('\r').next().unwrap_or("");
            let text: String = text
                .chars()
                .filter(|c| !c.is_control() || *c == '\t')
                .collect();
            let _ = lines.send(OutputLine {
                stderr,
                text: text.replace('\t', "    "),
            });
        }
    })
}

impl Program {
    /// The exit status, if the program has ended.
    pub fn try_wait(&mut self) -> Option<ExitStatus> {
        self.child.try_wait().ok().flatten()
    }

    /// Sends `sig` to the program's process group (its own children too).
    pub fn signal(&self, sig: i32) {
        // SAFETY: kill(2) with a negative pid signals a process group; no memory is touched.
        unsafe {
            libc::kill(-(self.pid as i32), sig);
        }
    }

    /// Waits for the output readers: every line the program printed is in `program.log`.
    /// A grandchild that keeps the pipes open is not waited for beyond `patience`.
    pub fn drain(&mut self, patience: std::time::Duration) {
        let until = std::time::Instant::now() + patience;
        for r in std::mem::take(&mut self.readers) {
            while !r.is_finished() && std::time::Instant::now() < until {
                std::thread::sleep(std::time::Duration::from_millis(10));
            }
            if r.is_finished() {
                let _ = r.join();
            }
        }
    }
}

/// How a program ended, in words and as rltui's own exit code (a shell's: 128 + the signal).
pub fn describe_exit(status: ExitStatus) -> (String, i32) {
    match (status.code(), status.signal()) {
        (Some(0), _) => ("exited with status 0".into(), 0),
        (Some(c), _) => (format!("exited with status {c}"), c),
        (None, Some(s)) => (format!("was killed by {}", signal_name(s)), 128 + s),
        (None, None) => ("ended".into(), 1),
    }
}

pub fn signal_name(sig: i32) -> String {
    match sig {
        libc::SIGINT => "SIGINT".into(),
        libc::SIGTERM => "SIGTERM".into(),
        libc::SIGKILL => "SIGKILL".into(),
        libc::SIGSEGV => "SIGSEGV".into(),
        libc::SIGABRT => "SIGABRT".into(),
        libc::SIGHUP => "SIGHUP".into(),
        s => format!("signal {s}"),
    }
}
