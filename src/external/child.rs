//! The user's program as a child process: started with `RLTUI_SOCKET` in its environment, in
//! a process group of its own (a Ctrl-C at the terminal reaches rltui, which asks the program
//! to stop, rather than killing it mid-write), its output copied line by line into
//! `program.log` and handed on, and stopped by escalation when it will not stop when asked.

use std::io::{Read, Write};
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

/// The variable that names the descriptor of the connection the program inherits.
pub const FD_VAR: &str = "RLTUI_FD";
/// rltui's pid, which the client checks the connection's other end against.
pub const PID_VAR: &str = "RLTUI_PID";

/// How the program reaches rltui: the inherited end of a socket pair, and the socket's path
/// for programs that cannot inherit it.
pub struct Ways<'a> {
    pub fd: std::os::fd::RawFd,
    pub socket: Option<&'a Path>,
}

/// Starts `command` with the ways to rltui in its environment, in a session of its own: its
/// own process group (a Ctrl-C at the terminal reaches rltui, which asks first) and no
/// controlling terminal, so it cannot write to the screen through `/dev/tty` past the log
/// panel.
pub fn start(
    command: &[String],
    ways: Ways,
    run_dir: &Path,
    echo: Echo,
    lines: Sender<OutputLine>,
) -> Result<Program> {
    let (program, args) = command
        .split_first()
        .context("give the program to run after --: rltui run -- python train.py")?;
    let what = what_is(program);
    if let Some(problem) = &what
        && !problem.runnable
    {
        return Err(anyhow::anyhow!("{}", problem.text));
    }
    let log = crate::io::safe_fs::create_new(&run_dir.join(LOG_FILE))
        .with_context(|| format!("cannot create {}", run_dir.join(LOG_FILE).display()))?;
    let log = Arc::new(Mutex::new(std::io::BufWriter::new(log)));
    let mut cmd = Command::new(program);
    cmd.args(args)
        .env(FD_VAR, ways.fd.to_string())
        .env(PID_VAR, std::process::id().to_string())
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
        .stderr(Stdio::piped());
    match ways.socket {
        Some(s) => cmd.env(SOCKET_VAR, s),
        None => cmd.env_remove(SOCKET_VAR),
    };
    let fd = ways.fd;
    // SAFETY: setsid, fcntl and prctl are async-signal-safe and touch nothing of the
    // parent's. The pair's end is made inheritable in the child alone; the child is sent
    // SIGTERM if rltui dies without stopping it (a kill -9), instead of running on.
    unsafe {
        cmd.pre_exec(move || {
            if libc::setsid() < 0 {
                return Err(std::io::Error::last_os_error());
            }
            if libc::fcntl(fd, libc::F_SETFD, 0) < 0 {
                return Err(std::io::Error::last_os_error());
            }
            libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGTERM);
            Ok(())
        });
    }
    let mut child = cmd.spawn().map_err(|e| match (e.kind(), &what) {
        // A file that is there but whose interpreter is not (`#!/usr/bin/python9`).
        (std::io::ErrorKind::NotFound, Some(w)) => anyhow::anyhow!("{}", w.text),
        (std::io::ErrorKind::NotFound, None) => anyhow::anyhow!(
            "cannot run {program}: no such program (check its name, or give its path)"
        ),
        (std::io::ErrorKind::PermissionDenied, _) => anyhow::anyhow!(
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

/// What is known of a program before it starts: a folder cannot run at all, and a script
/// whose `#!` interpreter is missing would otherwise be "no such program".
struct Before {
    runnable: bool,
    text: String,
}

fn what_is(program: &str) -> Option<Before> {
    let path = if program.contains('/') {
        Some(std::path::PathBuf::from(program))
    } else {
        std::env::var_os("PATH").and_then(|paths| {
            std::env::split_paths(&paths)
                .map(|d| d.join(program))
                .find(|p| p.exists())
        })
    }?;
    let meta = std::fs::metadata(&path).ok()?;
    if meta.is_dir() {
        return Some(Before {
            runnable: false,
            text: format!(
                "cannot run {program}: it is a folder; give the program to run (rltui run -- python {program}/train.py)"
            ),
        });
    }
    let mut head = [0u8; 256];
    let n = std::fs::File::open(&path)
        .and_then(|mut f| f.read(&mut head))
        .ok()?;
    let first = head[..n].split(|&b| b == b'\n').next()?;
    let line = std::str::from_utf8(first.strip_prefix(b"#!")?).ok()?;
    let interpreter = line.split_whitespace().next()?;
    (!Path::new(interpreter).exists()).then(|| Before {
        runnable: true,
        text: format!(
            "cannot run {program}: its first line names the interpreter {interpreter}, which is not installed (fix its #! line, or run it through one: rltui run -- python3 {program})"
        ),
    })
}

/// Copies the program's output into `program.log` byte for byte, as it came, and hands on
/// its lines: to the log panel cut at [`MAX_OUTPUT_LINE`] (the log keeps them whole), or
/// through to rltui's own stream.
fn copy_lines(
    mut stream: impl Read + Send + 'static,
    stderr: bool,
    log: Arc<Mutex<std::io::BufWriter<std::fs::File>>>,
    echo: Echo,
    lines: Sender<OutputLine>,
) -> std::thread::JoinHandle<()> {
    std::thread::spawn(move || {
        let mut chunk = vec![0u8; 1 << 14];
        let mut line: Vec<u8> = Vec::new();
        // A line past the panel's length: its rest is passed over up to its newline.
        let mut skipping = false;
        loop {
            let n = match stream.read(&mut chunk) {
                Ok(0) => break,
                Ok(n) => n,
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
                Err(_) => break,
            };
            let bytes = &chunk[..n];
            {
                let mut log = log.lock().unwrap_or_else(|e| e.into_inner());
                let _ = log.write_all(bytes);
                let _ = log.flush();
            }
            if echo == Echo::Through {
                let _ = if stderr {
                    std::io::stderr().write_all(bytes)
                } else {
                    std::io::stdout().write_all(bytes)
                };
                continue;
            }
            for piece in bytes.split_inclusive(|&b| b == b'\n') {
                let ends = piece.last() == Some(&b'\n');
                if !skipping {
                    line.extend_from_slice(piece);
                    if line.len() > MAX_OUTPUT_LINE && !ends {
                        line.truncate(MAX_OUTPUT_LINE);
                        send_line(&mut line, stderr, true, &lines);
                        skipping = true;
                    }
                }
                if ends {
                    if skipping {
                        skipping = false;
                    } else {
                        send_line(&mut line, stderr, false, &lines);
                    }
                }
            }
        }
        if !line.is_empty() && !skipping {
            send_line(&mut line, stderr, false, &lines);
        }
    })
}

/// One line for the panel: what a terminal would show of it (the last of its
/// carriage-return rewrites, without escapes), marked where it was cut.
fn send_line(line: &mut Vec<u8>, stderr: bool, cut: bool, lines: &Sender<OutputLine>) {
    let raw = String::from_utf8_lossy(line);
    let text = raw.trim_end_matches(['\n', '\r']);
    let text = text.rsplit('\r').next().unwrap_or("");
    let mut text: String = text
        .chars()
        .filter(|c| !c.is_control() || *c == '\t')
        .collect();
    // A multibyte character the cut split shows as one replacement mark, at the end.
    if cut {
        text.push('…');
    }
    let _ = lines.send(OutputLine {
        stderr,
        text: text.replace('\t', "    "),
    });
    line.clear();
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
