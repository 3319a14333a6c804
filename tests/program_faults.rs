//! What the machine and a misbehaving program do to `rltui run` (issue 41, items 4-7, 9, 10,
//! 16-18): a disk that fills mid-run keeps every row recorded, a program that ignores every
//! signal is still ended within the grace escalation, a flood of 64 MiB tables keeps rltui's
//! memory to a few tables, nothing the program started outlives the run (a wrapper's child
//! after a `kill -9` of rltui, children that left the group), a program that ignores pause
//! has its time counted, a socket path that cannot be made leaves nothing behind, and the
//! program cannot reach the terminal past the screen. Each says why where it skips.

mod common;

use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant};

use common::disk::SmallDisk;
use common::program::{CONNECT, problems, run_program, script, summary, wait_limited};
use common::python::{plain_python, root};
use common::{stderr, temp_dir};

fn rltui_program(out: &Path, flags: &[&str], program: &[&str]) -> Command {
    common::program::program_command(out, flags, program)
}

fn rows(run: &Path) -> Vec<u64> {
    std::fs::read_to_string(run.join("metrics.csv"))
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| l.split(',').next().unwrap().parse().unwrap())
        .collect()
}

fn gone(pid: i32) -> bool {
    match std::fs::read_to_string(format!("/proc/{pid}/stat")) {
        Err(_) => true,
        Ok(s) => s[s.rfind(')').unwrap() + 1..].trim_start().starts_with('Z'),
    }
}

fn wait_gone(pid: i32, limit: Duration) -> bool {
    let until = Instant::now() + limit;
    while Instant::now() < until {
        if gone(pid) {
            return true;
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    gone(pid)
}

fn pids_in(path: &Path) -> Vec<i32> {
    std::fs::read_to_string(path)
        .unwrap_or_default()
        .split_whitespace()
        .filter_map(|p| p.parse().ok())
        .collect()
}

/// Kills the processes whose pids `file` holds when the test ends, passed or failed: a
/// program the code under test failed to stop must not outlive its test.
struct KillAtEnd(std::path::PathBuf);

impl Drop for KillAtEnd {
    fn drop(&mut self) {
        for pid in pids_in(&self.0) {
            // SAFETY: kill(2) on a pid this test's program wrote; no memory is touched.
            unsafe {
                libc::kill(pid, libc::SIGKILL);
            }
        }
    }
}

fn wait_file(path: &Path, limit: Duration) {
    let until = Instant::now() + limit;
    while !path.exists() || std::fs::metadata(path).is_ok_and(|m| m.len() == 0) {
        assert!(Instant::now() < until, "{} never came", path.display());
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// Items 4 and 5: the program's own checkpoint fills the disk at episode 300. The rows
/// rltui recorded stay (cut to whole lines), the program, which ignores SIGINT and SIGTERM,
/// is ended within the grace escalation, and the error is said.
#[test]
fn a_disk_that_fills_during_a_programs_run_keeps_its_rows_and_ends_the_program() {
    let Some(py) = plain_python() else { return };
    let Some(disk) = SmallDisk::mount("program-disk", 1024) else {
        return;
    };
    let dir = temp_dir("program-disk-scripts");
    let prog = script(
        &dir,
        "fill.py",
        r#"
import os, signal, sys, time, rltui
open(sys.argv[1], "w").write(str(os.getpid()))
signal.signal(signal.SIGTERM, signal.SIG_IGN)
signal.signal(signal.SIGINT, signal.SIG_IGN)
mon = rltui.Monitor(params={"alpha": 0.1})
for ep in range(1, 301):
    mon.episode(float(ep), 10)
time.sleep(1.5)
try:
    with open(os.path.join(os.environ["RLTUI_RUN_DIR"], "my_checkpoint.bin"), "wb") as f:
        while True:
            f.write(b"\0" * 65536)
            f.flush()
except OSError:
    pass
ep = 300
while True:
    ep += 1
    mon.episode(float(ep), 10)
    time.sleep(0.001)
"#,
    );
    let run = disk.0.join("run");
    let pidfile = dir.join("pid");
    let _reap = KillAtEnd(pidfile.clone());
    let started = Instant::now();
    let child = rltui_program(
        &run,
        &["--grace", "0.5"],
        &[
            py.to_str().unwrap(),
            prog.to_str().unwrap(),
            pidfile.to_str().unwrap(),
        ],
    )
    .spawn()
    .unwrap();
    let (out, in_time) = wait_limited(child, Duration::from_secs(30));
    let err = stderr(&out);
    assert!(in_time, "rltui still waited after 30 s: {err}");
    assert!(
        started.elapsed() < Duration::from_secs(15),
        "{:?}",
        started.elapsed()
    );
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("is full"), "{err}");
    let got = rows(&run);
    println!(
        "rltui ended {:?} after it started, exit {:?}, {} rows kept",
        started.elapsed(),
        out.status.code(),
        got.len()
    );
    assert!(got.len() >= 300, "rows kept: {}", got.len());
    assert!(
        got.iter().enumerate().all(|(i, &e)| e == i as u64 + 1),
        "rows 1..n in order"
    );
    common::assert_whole(&run);
}

/// Item 7: 64 MiB float32 tables marked `save`, sent as fast as the program can, took rltui
/// from 0.78 GB to 3.1 GB in 15 s. Now one table is read at a time: peak under 600 MB.
#[test]
fn a_flood_of_saved_tables_keeps_rltuis_memory_bounded() {
    let Some(py) = plain_python() else { return };
    let dir = temp_dir("program-flood");
    let prog = script(
        &dir,
        "flood.py",
        &[
            CONNECT,
            r#"
import json, os, socket
s = connect()
s.sendall(b'{"t":"hello","protocol":1}\n')
s.makefile("rb").readline()
head = json.dumps({"t": "table", "shape": [4096, 4096], "dtype": "<f4",
                   "nbytes": 4096 * 4096 * 4, "why": "save"}).encode() + b"\n"
body = bytes(4096 * 4096 * 4)
for _ in range(12):
    s.sendall(head)
    s.sendall(body)
s.sendall(b'{"t":"bye"}\n')
"#,
        ]
        .concat(),
    );
    let run = dir.join("run");
    let child = rltui_program(&run, &[], &[py.to_str().unwrap(), prog.to_str().unwrap()])
        .spawn()
        .unwrap();
    let pid = child.id();
    let watcher = std::thread::spawn(move || {
        let mut peak = 0u64;
        while let Ok(status) = std::fs::read_to_string(format!("/proc/{pid}/status")) {
            if let Some(kb) = status
                .lines()
                .find(|l| l.starts_with("VmHWM:"))
                .and_then(|l| l.split_whitespace().nth(1))
                .and_then(|v| v.parse::<u64>().ok())
            {
                peak = peak.max(kb);
            }
            if status.contains("State:\tZ") {
                break;
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        peak
    });
    let (out, in_time) = wait_limited(child, Duration::from_secs(300));
    assert!(in_time && out.status.success(), "{}", stderr(&out));
    let peak_kb = watcher.join().unwrap();
    println!("peak resident memory: {} MB", peak_kb / 1024);
    assert!(
        peak_kb > 0 && peak_kb < 600 * 1024,
        "peak {} MB",
        peak_kb / 1024
    );
    let npy = std::fs::metadata(run.join("qtable.npy")).unwrap().len();
    assert!(npy > 4096 * 4096 * 8, "the last table saved");
}

/// Item 9: a loop started through a wrapper (`bash run.sh`) ran on after a `kill -9` of
/// rltui, unwatched. It ends within seconds now.
#[test]
fn a_kill_of_rltui_ends_a_loop_started_through_a_wrapper() {
    let Some(py) = plain_python() else { return };
    let dir = temp_dir("program-kill9");
    let pidfile = dir.join("pid");
    let prog = script(
        &dir,
        "loop.py",
        &format!(
            r#"
import os, time, rltui
mon = rltui.Monitor(params={{"alpha": 0.1}})
open({pidfile:?}, "w").write(str(os.getpid()))
while True:
    mon.episode(1.0, 1)
    time.sleep(0.01)
"#
        ),
    );
    let wrapper = script(
        &dir,
        "run.sh",
        &format!("{} {}\necho the loop ended\n", py.display(), prog.display()),
    );
    let run = dir.join("run");
    let _reap = KillAtEnd(pidfile.clone());
    let mut child = rltui_program(&run, &[], &["bash", wrapper.to_str().unwrap()])
        .spawn()
        .unwrap();
    wait_file(&pidfile, Duration::from_secs(30));
    let pid = pids_in(&pidfile)[0];
    std::thread::sleep(Duration::from_millis(300));
    child.kill().unwrap();
    let _ = child.wait();
    assert!(
        wait_gone(pid, Duration::from_secs(10)),
        "the loop (pid {pid}) still runs after rltui was killed"
    );
}

/// Item 10: children the program started, in its group or in a session of their own,
/// outlived the run. They are stopped at its end, and the summary says so.
#[test]
fn children_the_program_left_running_are_stopped_at_the_end() {
    let Some(py) = plain_python() else { return };
    let dir = temp_dir("program-children");
    let pidfile = dir.join("pids");
    let prog = script(
        &dir,
        "spawn.py",
        &format!(
            r#"
import subprocess
a = subprocess.Popen(["sleep", "1000"])
b = subprocess.Popen(["sleep", "1000"], start_new_session=True)
open({pidfile:?}, "w").write("%d %d" % (a.pid, b.pid))
"#
        ),
    );
    let run = dir.join("run");
    let _reap = KillAtEnd(pidfile.clone());
    let out = run_program(&run, &["--grace", "1"], &py, &[prog.to_str().unwrap()]);
    assert!(out.status.success(), "{}", stderr(&out));
    let pids = pids_in(&pidfile);
    assert_eq!(pids.len(), 2);
    for pid in pids {
        assert!(gone(pid), "pid {pid} outlived the run");
    }
    assert!(
        problems(&run).contains("left 2 processes running"),
        "{}",
        problems(&run)
    );
}

/// Item 16: a program that ignores pause had its time counted as paused (`wall_s` 2.00 for a
/// 10 s run) and nothing said it does not pause.
#[test]
fn a_program_that_ignores_pause_has_its_time_counted_and_is_told() {
    let Some(py) = plain_python() else { return };
    let dir = temp_dir("program-nopause");
    let prog = script(
        &dir,
        "nopause.py",
        &[
            CONNECT,
            r#"
import os, socket, time
s = connect()
s.sendall(b'{"t":"hello","protocol":1,"params":[{"name":"alpha","value":0.1}]}\n')
s.makefile("rb").readline()
t0 = time.time()
while time.time() - t0 < 3:
    s.sendall(b'{"t":"episode","ret":1.0,"len":1}\n')
    time.sleep(0.01)
s.sendall(b'{"t":"bye"}\n')
"#,
        ]
        .concat(),
    );
    let run = dir.join("run");
    let handle = rltui::external::start(
        rltui::external::Options {
            command: vec![py.display().to_string(), prog.display().to_string()],
            screen: false,
            pace: rltui::pace::Pace::Max,
            tensorboard: false,
            changes: Vec::new(),
            grace: Duration::from_secs(2),
            own_process: false,
        },
        rltui::io::RunDir::create(&run).unwrap(),
    )
    .unwrap();
    std::thread::sleep(Duration::from_millis(300));
    handle.commands.send(rltui::train::Command::Pause).unwrap();
    let summary = loop {
        match handle.events.recv_timeout(Duration::from_secs(30)).unwrap() {
            rltui::train::Event::Finished(s) => break s,
            _ => continue,
        }
    };
    assert!(summary.wall_s > 2.0, "wall_s {}", summary.wall_s);
    let said = summary.program.unwrap().problems.join(" | ");
    assert!(said.contains("went on while paused"), "{said}");
}

/// Item 17: a socket path too long to bind (a TMPDIR deep enough) left its private folder
/// behind. Nothing is made where no socket can go; the program reaches rltui all the same
/// through the inherited descriptor.
#[test]
fn no_socket_folder_is_left_where_no_socket_fits() {
    let Some(py) = plain_python() else { return };
    let dir = temp_dir("program-longtmp");
    let tmp = dir.join("t".repeat(100));
    std::fs::create_dir_all(&tmp).unwrap();
    let deep = dir.join(format!("{}/run", "d".repeat(110)));
    let prog = script(
        &dir,
        "ok.py",
        "import rltui\nmon = rltui.Monitor()\nmon.episode(1.0, 1)\nmon.close()\n",
    );
    let out = rltui_program(&deep, &[], &[py.to_str().unwrap(), prog.to_str().unwrap()])
        .env("TMPDIR", &tmp)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", stderr(&out));
    assert_eq!(
        std::fs::read_dir(&tmp).unwrap().count(),
        0,
        "left in TMPDIR"
    );
    assert_eq!(summary(&deep)["episodes"], 1);
    assert_eq!(summary(&deep)["program"]["connected"], true);
}

/// Item 18: the program wrote to the terminal through `/dev/tty` past the screen's filtering
/// (the pane's title changed). It runs without a controlling terminal now.
#[test]
fn the_program_cannot_write_to_the_terminal_past_the_screen() {
    if common::tmux::missing() {
        return;
    }
    let Some(py) = plain_python() else { return };
    let dir = temp_dir("program-tty");
    let prog = script(
        &dir,
        "tty.py",
        r#"
try:
    with open("/dev/tty", "w") as t:
        t.write("\x1b]2;HACKED\x07")
    print("TTY OPEN")
except OSError as e:
    print("NO TTY", e.errno)
"#,
    );
    let run = dir.join("run");
    let s = common::tmux::start(
        format!("tty-{}", std::process::id()),
        &format!(
            "run --out {} -- {} {}",
            run.display(),
            py.display(),
            prog.display()
        ),
    );
    let until = Instant::now() + Duration::from_secs(60);
    while !run.join("summary.json").exists() {
        assert!(Instant::now() < until, "the run did not finish");
        std::thread::sleep(Duration::from_millis(100));
    }
    common::tmux::tmux(&["send-keys", "-t", &s.0, "q"]);
    common::tmux::wait_for(&s, "EXIT=", 30);
    let log = std::fs::read_to_string(run.join("program.log")).unwrap();
    assert!(log.contains("NO TTY"), "{log}");
    let title = common::tmux::tmux(&["display-message", "-p", "-t", &s.0, "#{pane_title}"]);
    assert!(!title.contains("HACKED"), "{title}");
}

/// Item 6 on the real screen: returns alternating ±1e308 and a loss down to -5e306 once left
/// the screen drawing for good. `q` ends the run within 2 s, and a closed terminal (tmux
/// killing the pane: SIGHUP) ends rltui within a second.
#[test]
fn extreme_values_on_the_screen_leave_q_and_a_closed_terminal_working() {
    if common::tmux::missing() {
        return;
    }
    let Some(py) = plain_python() else { return };
    let dir = temp_dir("program-extreme");
    let pidfile = dir.join("rltui-pid");
    let prog = script(
        &dir,
        "extreme.py",
        &format!(
            r#"
import os, time, rltui
open({pidfile:?}, "w").write(str(os.getppid()))
mon = rltui.Monitor(params={{"alpha": 0.1}})
ep = 0
while not mon.should_stop:
    ep += 1
    mon.episode(1e308 if ep % 2 else -1e308, 10, loss=(1.0 if ep % 3 else -5e306))
    time.sleep(0.001)
mon.close()
"#
        ),
    );
    for (size, how) in [((80, 24), "q"), ((120, 40), "hangup")] {
        let _ = std::fs::remove_file(&pidfile);
        let run = dir.join(format!("run-{how}"));
        let s = common::tmux::start_sized(
            format!("extreme-{how}-{}", std::process::id()),
            &format!("PYTHONPATH={}", root().join("python").display()),
            &format!(
                "run --out {} -- {} {}",
                run.display(),
                py.display(),
                prog.display()
            ),
            size,
        );
        common::tmux::wait_for(&s, "RUNNING", 60);
        std::thread::sleep(Duration::from_millis(500));
        wait_file(&pidfile, Duration::from_secs(30));
        let pid = pids_in(&pidfile)[0];
        let asked = Instant::now();
        if how == "q" {
            common::tmux::tmux(&["send-keys", "-t", &s.0, "q"]);
            common::tmux::wait_for(&s, "EXIT=", 30);
            let took = asked.elapsed();
            println!("q at {size:?}: rltui ended after {took:?}");
            assert!(took < Duration::from_secs(2), "{took:?}");
        } else {
            common::tmux::tmux(&["kill-session", "-t", &s.0]);
            assert!(
                wait_gone(pid, Duration::from_secs(1)),
                "rltui (pid {pid}) still runs after its terminal closed"
            );
            println!(
                "hang-up at {size:?}: rltui ended after {:?}",
                asked.elapsed()
            );
        }
        assert!(run.join("metrics.csv").exists());
    }
}
