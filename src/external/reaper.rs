//! Nothing the program started outlives its run.
//!
//! Why three parts: the program's own children may stay in its process group, leave it
//! (`setsid`, a daemon's double fork) or be orphaned; and rltui itself may be killed with
//! SIGKILL, when it can do nothing at all.
//! - rltui is the *subreaper* of the program's tree (`PR_SET_CHILD_SUBREAPER`): an orphan
//!   is re-parented to rltui, not to init, so the whole tree stays findable from rltui.
//! - At the end of the run, whatever of that tree is still running (in the program's group or
//!   not) gets SIGTERM, and SIGKILL a grace period later (`end_the_rest`).
//! - A *guardian*, a forked copy of rltui doing nothing but wait on a pipe, outlives a
//!   SIGKILL of rltui: the pipe's end closes with rltui, and the guardian sends the
//!   program's process group SIGTERM, then SIGKILL. (A process that left the group by
//!   `setsid` is not reached that way; the Python client stops itself when rltui is gone.)

use std::os::fd::RawFd;
use std::time::{Duration, Instant};

/// Makes rltui the parent of the program's orphans.
pub fn become_subreaper() {
    // SAFETY: prctl with these arguments changes only this process's attribute.
    unsafe {
        libc::prctl(libc::PR_SET_CHILD_SUBREAPER, 1, 0, 0, 0);
    }
}

/// Which processes count as the program's.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Scope {
    /// Every process below rltui (this process is the run's alone, and the subreaper).
    BelowRltui,
    /// The program's session, its process group and its descendants (a host with children
    /// of its own).
    Program(i32),
}

/// A process's parent, state letter, process group and session, from `/proc/PID/stat`.
fn stat(pid: i32) -> Option<(i32, char, i32, i32)> {
    let text = std::fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
    let after = &text[text.rfind(')')? + 1..];
    let mut fields = after.split_whitespace();
    let state = fields.next()?.chars().next()?;
    let parent = fields.next()?.parse().ok()?;
    let group = fields.next()?.parse().ok()?;
    let session = fields.next()?.parse().ok()?;
    Some((parent, state, group, session))
}

/// A process's parent.
pub fn parent_of(pid: i32) -> Option<i32> {
    stat(pid).map(|(parent, ..)| parent)
}

/// Whether `pid` descends from `ancestor` (by the parents `/proc` names, at most 256 up).
pub fn descends_from(pid: i32, ancestor: i32) -> bool {
    let mut p = pid;
    for _ in 0..256 {
        match parent_of(p) {
            Some(q) if q == ancestor => return true,
            Some(q) if q > 1 && q != p => p = q,
            _ => return false,
        }
    }
    false
}

/// Every living process of the program's (by `scope`), but those in `skip` (the program,
/// the guardian).
fn the_rest(scope: Scope, skip: &[i32]) -> Vec<i32> {
    let me = std::process::id() as i32;
    let Ok(entries) = std::fs::read_dir("/proc") else {
        return Vec::new();
    };
    entries
        .flatten()
        .filter_map(|e| e.file_name().to_str()?.parse::<i32>().ok())
        .filter(|pid| !skip.contains(pid) && *pid != me)
        .filter(|&pid| {
            let Some((_, state, group, session)) = stat(pid) else {
                return false;
            };
            state != 'Z'
                && match scope {
                    Scope::BelowRltui => descends_from(pid, me),
                    Scope::Program(p) => group == p || session == p || descends_from(pid, p),
                }
        })
        .collect()
}

/// Collects rltui's own ended children (orphans re-parented to it), never those in `skip`
/// (the program, whose status the bridge reads; the guardian).
fn reap(skip: &[i32]) {
    let me = std::process::id() as i32;
    let Ok(entries) = std::fs::read_dir("/proc") else {
        return;
    };
    for pid in entries
        .flatten()
        .filter_map(|e| e.file_name().to_str()?.parse::<i32>().ok())
    {
        if !skip.contains(&pid)
            && stat(pid).is_some_and(|(parent, s, _, _)| parent == me && s == 'Z')
        {
            // SAFETY: waitpid on a zombie child of ours; the status is not read.
            unsafe {
                libc::waitpid(pid, std::ptr::null_mut(), libc::WNOHANG);
            }
        }
    }
}

/// After the program has ended: every process left of its tree (in its group or not, all
/// below rltui as their subreaper) gets SIGTERM,
/// then SIGKILL after `grace`. Returns how many were still running.
pub fn end_the_rest(
    scope: Scope,
    program: i32,
    guardian: Option<&Guardian>,
    grace: Duration,
) -> usize {
    let skip = [program, guardian.map_or(0, |g| g.pid)];
    // Orphans are rltui's own children only where it is their subreaper; a host's children
    // are the host's to collect.
    let collect = scope == Scope::BelowRltui;
    let left = the_rest(scope, &skip);
    for &pid in &left {
        // SAFETY: kill(2) on one process; no memory is touched. (Its group is not signalled:
        // the program's pid, reaped already, may name another group by now.)
        unsafe {
            libc::kill(pid, libc::SIGTERM);
        }
    }
    let until = Instant::now() + grace;
    loop {
        if collect {
            reap(&skip);
        }
        let now = the_rest(scope, &skip);
        if now.is_empty() {
            break;
        }
        if Instant::now() >= until {
            for pid in now {
                // SAFETY: as above.
                unsafe {
                    libc::kill(pid, libc::SIGKILL);
                }
            }
            std::thread::sleep(Duration::from_millis(50));
            if collect {
                reap(&skip);
            }
            break;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    left.len()
}

/// The guardian's pipe and pid.
pub struct Guardian {
    pipe: RawFd,
    pid: i32,
}

impl Guardian {
    /// Forks the guardian of the program's process group `pgid`.
    pub fn start(pgid: i32, grace: Duration) -> Option<Guardian> {
        let mut fds = [0 as RawFd; 2];
        // SAFETY: pipe2 writes two descriptors into `fds`.
        if unsafe { libc::pipe2(fds.as_mut_ptr(), libc::O_CLOEXEC) } != 0 {
            return None;
        }
        let (read_end, write_end) = (fds[0], fds[1]);
        let grace = libc::timespec {
            tv_sec: grace.as_secs() as libc::time_t,
            tv_nsec: grace.subsec_nanos() as _,
        };
        // SAFETY: the child calls only async-signal-safe functions (dup2, close_range, open,
        // setpgid, signal, read, kill, nanosleep, _exit) and never returns into Rust code.
        let pid = unsafe { libc::fork() };
        if pid == 0 {
            unsafe {
                libc::dup2(read_end, 0);
                // Every other descriptor closes: the guardian must hold neither the pipe's
                // write end nor the program's connection.
                libc::syscall(libc::SYS_close_range, 1u32, u32::MAX, 0u32);
                let null = libc::open(c"/dev/null".as_ptr(), libc::O_RDWR);
                if null >= 0 {
                    libc::dup2(null, 1);
                    libc::dup2(null, 2);
                }
                // Out of the terminal's way: a Ctrl-C is rltui's to handle.
                libc::setpgid(0, 0);
                libc::signal(libc::SIGINT, libc::SIG_IGN);
                libc::signal(libc::SIGHUP, libc::SIG_IGN);
                let mut byte = 0u8;
                let n = loop {
                    let n = libc::read(0, (&mut byte as *mut u8).cast(), 1);
                    if n >= 0 || *libc::__errno_location() != libc::EINTR {
                        break n;
                    }
                };
                if n <= 0 {
                    // rltui is gone without saying it was done: the program goes too.
                    libc::kill(-pgid, libc::SIGTERM);
                    libc::nanosleep(&grace, std::ptr::null_mut());
                    libc::kill(-pgid, libc::SIGKILL);
                }
                libc::_exit(0);
            }
        }
        // SAFETY: closing our copy of the read end; the write end is kept.
        unsafe {
            libc::close(read_end);
        }
        if pid < 0 {
            // SAFETY: as above.
            unsafe {
                libc::close(write_end);
            }
            return None;
        }
        Some(Guardian {
            pipe: write_end,
            pid,
        })
    }

    /// The run has ended cleanly: the guardian leaves without touching anything.
    pub fn release(self) {
        // SAFETY: one byte from a valid buffer to our pipe, then its close and the
        // guardian's status collected.
        unsafe {
            libc::write(self.pipe, b"d".as_ptr().cast(), 1);
            libc::close(self.pipe);
            libc::waitpid(self.pid, std::ptr::null_mut(), 0);
        }
    }
}
