//! `rltui run -- CMD` through the real binary, headless: a real Gymnasium Taxi loop gives a
//! folder whose returns and table are the script's own, a planned change reaches the script
//! and is written at its episode, and bad programs (garbage, oversize, NaN, a table that
//! changes shape, no connection, two, a death mid-message, one that will not stop) leave a
//! whole folder and a one-line message. Skipped, saying why, where Python is absent.

mod common;

use std::path::PathBuf;
use std::process::{Command, Output};

use common::program::{RAW, npy, problems, returns_in, run_program, script, summary};
use common::python::{gym_python, plain_python, root};
use common::{assert_whole, stderr, temp_dir};

#[test]
fn a_taxi_loop_headless_gives_the_scripts_own_returns_and_table() {
    let Some(py) = gym_python() else { return };
    let dir = temp_dir("program-taxi");
    let run = dir.join("run");
    let (returns, table) = (dir.join("returns.txt"), dir.join("q.npy"));
    let out = run_program(
        &run,
        &["--change", "150:alpha=0.2", "--tensorboard"],
        &py,
        &[
            "examples/python/taxi_q.py",
            "--episodes",
            "400",
            "--returns",
            returns.to_str().unwrap(),
            "--table",
            table.to_str().unwrap(),
        ],
    );
    assert!(out.status.success(), "{}", stderr(&out));
    let theirs: Vec<f64> = std::fs::read_to_string(&returns)
        .unwrap()
        .lines()
        .map(|l| l.parse().unwrap())
        .collect();
    assert_eq!(theirs.len(), 400);
    assert_eq!(
        returns_in(&run),
        theirs,
        "metrics.csv's returns are the script's"
    );
    assert_eq!(
        npy(&run.join("qtable.npy")),
        npy(&table),
        "qtable.npy is its final table"
    );
    // The change reached the loop, which logs what it used, and events.csv names the episode.
    let log = std::fs::read_to_string(run.join("program.log")).unwrap();
    assert!(
        log.contains("episode 150: now alpha = 0.2 (from episode 151 on)"),
        "{log}"
    );
    let events = std::fs::read_to_string(run.join("events.csv")).unwrap();
    assert!(
        events
            .lines()
            .any(|l| l.starts_with("150,") && l.contains(",set,alpha,0.1,0.2,")),
        "{events}"
    );
    let s = summary(&run);
    assert_eq!(s["episodes"], 400);
    assert_eq!(s["stopped"], "exited");
    assert_eq!(s["program"]["exit_code"], 0);
    assert_eq!(s["program"]["params"]["alpha"], 0.2);
    assert_eq!(s["env"], "Taxi-v4");
    assert!(run.join("program.json").is_file());
    let tb: Vec<_> = std::fs::read_dir(run.join("tb"))
        .unwrap()
        .flatten()
        .collect();
    assert_eq!(tb.len(), 1, "one TensorBoard event file");
    assert!(
        tb[0].metadata().unwrap().len() > 400 * 20,
        "a record per episode"
    );
    assert!(
        !run.join("rltui.sock").exists(),
        "the socket is removed at the end"
    );
    assert_whole(&run);
    // The folder reads as any run's: plot and eval --load take it.
    let plot = common::rltui(&[
        "plot",
        run.to_str().unwrap(),
        "--out",
        dir.join("p.svg").to_str().unwrap(),
    ]);
    assert!(plot.status.success(), "{}", stderr(&plot));
    let eval = common::rltui(&["eval", "--load", run.to_str().unwrap()]);
    assert!(eval.status.success(), "{}", stderr(&eval));
    assert!(common::stdout(&eval).contains("on Taxi-v4 (as the program taxi-tutorial declared)"));
}

#[test]
fn outside_rltui_run_the_script_runs_as_before_and_says_so_once() {
    let Some(py) = gym_python() else { return };
    let out = Command::new(&py)
        .current_dir(root())
        .env("PYTHONPATH", root().join("python"))
        .env_remove("RLTUI_SOCKET")
        .args(["examples/python/taxi_q.py", "--episodes", "20"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", stderr(&out));
    let err = stderr(&out);
    assert_eq!(
        err.matches("rltui: not under `rltui run`").count(),
        1,
        "{err}"
    );
    assert!(err.contains("trained 20 episodes"), "{err}");
}

#[test]
fn the_installed_package_is_the_one_in_python() {
    let Some(py) = gym_python() else { return };
    if std::env::var("RLTUI_PYTHON").is_ok() {
        return;
    }
    let out = Command::new(&py)
        .env_remove("PYTHONPATH")
        .args(["-c", "import rltui, rltui.gym; print(rltui.__version__)"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", stderr(&out));
    let source = std::fs::read_to_string(root().join("python/rltui/__init__.py")).unwrap();
    let version = common::stdout(&out).trim().to_string();
    assert!(
        source.contains(&format!("__version__ = \"{version}\"")),
        "{version}"
    );
}

#[test]
fn the_programs_exit_status_is_rltuis_and_the_summarys() {
    let Some(py) = plain_python() else { return };
    let dir = temp_dir("program-exit");
    let body = format!(
        "{RAW}\nsend({{\"t\": \"episode\", \"ret\": 1.5, \"len\": 3}})\nprint('bye from the program')\nsys.exit(3)\n"
    );
    let prog = script(&dir, "exit3.py", &body);
    let out = run_program(&dir.join("run"), &[], &py, &[prog.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(3), "{}", stderr(&out));
    let err = stderr(&out);
    assert!(
        err.contains("rltui: the program exited with status 3; its run is in"),
        "{err}"
    );
    assert!(
        common::stdout(&out).contains("bye from the program"),
        "its output passes through"
    );
    let s = summary(&dir.join("run"));
    assert_eq!(s["program"]["exit_code"], 3);
    assert_eq!(s["episodes"], 1);
    let log = std::fs::read_to_string(dir.join("run/program.log")).unwrap();
    assert!(log.contains("bye from the program"));
    assert_whole(&dir.join("run"));
}

/// Runs a hostile program; the folder must be whole, rltui must not panic, and the summary
/// must name the fault.
fn hostile(name: &str, body: &str, flags: &[&str], expect: &str) -> (Output, PathBuf) {
    let py = PathBuf::from("python3");
    let dir = temp_dir(&format!("program-{name}"));
    let prog = script(&dir, &format!("{name}.py"), body);
    let run = dir.join("run");
    let out = run_program(&run, flags, &py, &[prog.to_str().unwrap()]);
    let err = stderr(&out);
    assert!(!err.contains("panicked"), "{err}");
    assert_whole(&run);
    let s = summary(&run);
    assert!(
        s["program"]["problems"].to_string().contains(expect),
        "{name}: {s}\n{err}"
    );
    assert!(
        err.contains(&format!("rltui: {}", expect)) || err.contains(expect),
        "{name}: the message is said: {err}"
    );
    for line in err.lines().filter(|l| l.starts_with("rltui: ")) {
        assert!(!line.contains('\n'));
    }
    (out, run)
}

#[test]
fn garbage_an_oversize_line_and_a_nan_return_are_each_said_and_skipped() {
    if plain_python().is_none() {
        return;
    }
    let body = format!(
        "{RAW}
s.sendall(b'this is not json\\n')
s.sendall(b'{{\"t\": \"episode\", \"ret\": NaN, \"len\": 2}}\\n')
send({{\"t\": \"episode\", \"ret\": None, \"len\": 2, \"metrics\": {{\"score\": 6}}}})
s.sendall(b'x' * (70 * 1024) + b'\\n')
send({{\"t\": \"episode\", \"ret\": 2.0, \"len\": 2, \"metrics\": {{\"score\": 7, \"late\": 1}}}})
send({{\"t\": \"bye\"}})
"
    );
    let (out, run) = hostile("garbage", &body, &[], "a message rltui cannot read");
    assert!(out.status.success());
    let p = problems(&run);
    assert!(p.contains("over 64 KiB"), "{p}");
    assert!(p.contains("episode 1's return is not a number"), "{p}");
    // The readable episodes are rows, the NaN one as NaN.
    let metrics = std::fs::read_to_string(run.join("metrics.csv")).unwrap();
    assert_eq!(metrics.lines().count(), 3, "{metrics}");
    assert!(
        metrics.lines().nth(1).unwrap().starts_with("1,2,NaN"),
        "{metrics}"
    );
    assert!(
        metrics.lines().next().unwrap().ends_with(",score"),
        "the program's metric is a column"
    );
    assert!(metrics.lines().nth(2).unwrap().ends_with(",7"), "{metrics}");
    assert!(
        p.contains("the metric late first came after episode 1"),
        "{p}"
    );
}

#[test]
fn a_table_that_changes_shape_keeps_the_first() {
    if plain_python().is_none() {
        return;
    }
    let body = format!(
        "{RAW}
import struct
def table(shape, why='snapshot'):
    n = 1
    for d in shape: n *= d
    data = struct.pack('<%dd' % n, *([1.0] * n))
    s.sendall((json.dumps({{'t': 'table', 'shape': shape, 'dtype': '<f8', 'nbytes': len(data), 'why': why}}) + '\\n').encode() + data)
table([500, 6])
send({{'t': 'episode', 'ret': 1.0, 'len': 1}})
table([3, 2], 'final')
s.sendall((json.dumps({{'t': 'table', 'shape': [2, 2], 'dtype': '<f8', 'nbytes': 8}}) + '\\n').encode() + b'12345678')
send({{'t': 'episode', 'ret': 2.0, 'len': 1}})
"
    );
    let (_, run) = hostile("shape", &body, &[], "changed shape from [500, 6] to [3, 2]");
    assert!(
        problems(&run).contains("does not hold 8 bytes"),
        "{}",
        problems(&run)
    );
    assert_eq!(npy(&run.join("qtable.npy")).0, vec![500, 6]);
    assert_eq!(
        summary(&run)["episodes"],
        2,
        "the bytes of the refused table were skipped"
    );
}

#[test]
fn a_program_that_never_connects_still_leaves_its_folder() {
    if plain_python().is_none() {
        return;
    }
    let (out, run) = hostile(
        "silent",
        "print('I do my own thing')\n",
        &[],
        "never connected",
    );
    assert!(out.status.success());
    assert_eq!(summary(&run)["program"]["connected"], false);
    assert!(
        std::fs::read_to_string(run.join("program.log"))
            .unwrap()
            .contains("I do my own thing")
    );
}

#[test]
fn a_second_connection_is_refused_and_the_first_goes_on() {
    if plain_python().is_none() {
        return;
    }
    let body = format!(
        "{RAW}
t = socket.socket(socket.AF_UNIX); t.connect(os.environ['RLTUI_SOCKET'])
print('second:', t.makefile('rb').readline().decode().strip())
send({{'t': 'episode', 'ret': 3.0, 'len': 4}})
"
    );
    let (out, run) = hostile("twice", &body, &[], "a second connection");
    assert!(common::stdout(&out).contains("rltui takes one connection per run"));
    assert_eq!(summary(&run)["episodes"], 1);
}

#[test]
fn a_program_that_dies_mid_message_is_said_and_its_rows_kept() {
    if plain_python().is_none() {
        return;
    }
    let body = format!(
        "{RAW}
send({{'t': 'episode', 'ret': 3.0, 'len': 4}})
s.sendall(b'{{\"t\": \"episode\", \"re')
os._exit(9)
"
    );
    let (out, run) = hostile("dies", &body, &[], "ended in the middle of a message");
    assert_eq!(out.status.code(), Some(9));
    assert_eq!(summary(&run)["episodes"], 1);
    assert_eq!(summary(&run)["program"]["exit_code"], 9);
}

#[test]
fn a_program_that_will_not_stop_gets_sigint_then_sigterm() {
    if plain_python().is_none() {
        return;
    }
    let dir = temp_dir("program-stubborn");
    let body = format!(
        "{RAW}
import signal
signal.signal(signal.SIGINT, signal.SIG_IGN)
print('ready', flush=True)
while True:
    send({{'t': 'episode', 'ret': 1.0, 'len': 1}})
    time.sleep(0.01)
"
    );
    let prog = script(&dir, "stubborn.py", &body);
    let run = dir.join("run");
    let child = Command::new(env!("CARGO_BIN_EXE_rltui"))
        .args(["run", "--headless", "--grace", "0.5", "--out"])
        .arg(&run)
        .args(["--", "python3"])
        .arg(&prog)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // Once it has reported episodes, rltui is told to stop, as a Ctrl-C would.
    let start = std::time::Instant::now();
    while !std::fs::read_to_string(run.join("metrics.csv")).is_ok_and(|t| t.lines().count() > 3) {
        assert!(
            start.elapsed().as_secs() < 20,
            "no rows in metrics.csv: it reaches the disk every second"
        );
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    unsafe {
        libc::kill(child.id() as i32, libc::SIGINT);
    }
    let out = child.wait_with_output().unwrap();
    let err = stderr(&out);
    assert!(!err.contains("panicked"), "{err}");
    assert_eq!(out.status.code(), Some(128 + 15), "{err}");
    let s = summary(&run);
    assert_eq!(s["stopped"], "quit");
    assert_eq!(s["program"]["ended"], "was killed by SIGTERM");
    let p = problems(&run);
    assert!(
        p.contains("rltui sent it SIGINT") && p.contains("rltui sent it SIGTERM"),
        "{p}"
    );
    assert_whole(&run);
    let events = std::fs::read_to_string(run.join("events.csv")).unwrap();
    assert!(events.contains(",quit,program,,asked to stop,"), "{events}");
}

#[test]
fn a_missing_program_and_a_missing_command_are_one_line_errors() {
    let dir = temp_dir("program-missing");
    let out = common::rltui(&[
        "run",
        "--headless",
        "--out",
        dir.join("run").to_str().unwrap(),
        "--",
        "no-such-program-xyz",
    ]);
    assert_eq!(out.status.code(), Some(2));
    let err = stderr(&out);
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert!(
        err.contains("cannot run no-such-program-xyz: no such program"),
        "{err}"
    );
    let out = common::rltui(&["run", "--headless"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(stderr(&out).contains("PROGRAM ARGS"), "{}", stderr(&out));
}

#[test]
fn the_client_in_a_page_of_docs_protocol_md_speaks_the_protocol() {
    let Some(py) = plain_python() else { return };
    let doc = std::fs::read_to_string(root().join("docs/protocol.md")).unwrap();
    let code = doc
        .split("## A client in a page")
        .nth(1)
        .and_then(|t| t.split("```python").nth(1))
        .and_then(|t| t.split("```").next())
        .expect("the page's code block");
    let dir = temp_dir("program-page");
    let prog = script(&dir, "page.py", code);
    let run = dir.join("run");
    let out = run_program(
        &run,
        &["--change", "5:lr=0.01"],
        &py,
        &[prog.to_str().unwrap()],
    );
    assert!(out.status.success(), "{}", stderr(&out));
    let events = std::fs::read_to_string(run.join("events.csv")).unwrap();
    assert!(
        events
            .lines()
            .any(|l| l.starts_with("5,50,set,lr,0.001,0.01,")),
        "{events}"
    );
    assert_eq!(summary(&run)["episodes"], 1000);
    assert_eq!(problems(&run), "[]");
}

#[test]
fn report_002s_cartpole_loop_registers_its_binned_table() {
    let Some(py) = gym_python() else { return };
    let dir = temp_dir("program-cartpole");
    let run = dir.join("run");
    let out = run_program(
        &run,
        &[],
        &py,
        &[
            "examples/python/cartpole_q.py",
            "--episodes",
            "60",
            "--test-episodes",
            "5",
        ],
    );
    assert!(out.status.success(), "{}", stderr(&out));
    assert_eq!(summary(&run)["episodes"], 60);
    assert_eq!(npy(&run.join("qtable.npy")).0, vec![6, 6, 6, 6, 2]);
    let header = std::fs::read_to_string(run.join("metrics.csv")).unwrap();
    let first = header.lines().nth(1).unwrap();
    // epsilon starts at 1.0, reported by the loop with its first episode.
    assert_eq!(first.split(',').nth(7), Some("1.0"), "{first}");
    assert!(
        std::fs::read_to_string(run.join("program.log"))
            .unwrap()
            .contains("test: 5 greedy episodes")
    );
}
