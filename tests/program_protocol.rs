//! The protocol's edges (issue 41, items 8, 11-15, 19, 20): a refused hello is answered and
//! closed, a protocol number past 32 bits is not protocol 1, an absurd episode length does
//! not wrap the step count, program.log keeps the bytes as they came, start-up errors say what
//! is wrong, `--change` says what it will not do; and the Python client against a peer that
//! misbehaves (tests/python/client_hostile.py). Each says why where it skips.

mod common;

use common::program::{CONNECT, problems, run_program, script, summary};
use common::python::{plain_python, root};
use common::{stderr, temp_dir};

/// A raw client that says `hello` (as given) and prints what rltui answers, then whether
/// the connection then ends (b"" within 2 s).
fn answer_to(hello: &str) -> (String, String) {
    let py = plain_python().expect("checked");
    let dir = temp_dir(&format!(
        "proto-hello-{:x}",
        hello.len() * 31 + hello.bytes().map(|b| b as usize).sum::<usize>()
    ));
    let said = dir.join("hello.txt");
    std::fs::write(&said, hello).unwrap();
    let prog = script(
        &dir,
        "hello.py",
        &format!(
            r#"{CONNECT}
import os, socket, sys
s = connect()
s.settimeout(5)
s.sendall(open({said:?}, "rb").read() + b"\n")
f = s.makefile("rb")
try:
    print("ANSWER", f.readline().decode().strip())
    print("THEN", repr(f.readline()))
except OSError as e:
    print("TIMEOUT", e)
"#
        ),
    );
    let run = dir.join("run");
    let out = run_program(&run, &[], &py, &[prog.to_str().unwrap()]);
    (common::stdout(&out), problems(&run))
}

/// Items 11, 12 and 14: each refused hello gets an `error` naming the rule, then the end
/// of the connection; none waits for a time-out.
#[test]
fn a_refused_hello_is_answered_with_its_rule_and_closed() {
    if plain_python().is_none() {
        return;
    }
    let params17: Vec<String> = (0..17)
        .map(|i| format!(r#"{{"name":"p{i}","value":1}}"#))
        .collect();
    let cases = [
        (
            format!(
                r#"{{"t":"hello","protocol":1,"params":[{}]}}"#,
                params17.join(",")
            ),
            "at most 16",
        ),
        (
            format!(
                r#"{{"t":"hello","protocol":1,"params":[{{"name":"{}","value":1}}]}}"#,
                "a".repeat(41)
            ),
            "at most 40",
        ),
        (
            r#"{"t":"hello","protocol":1,"params":[{"name":"a","value":null}]}"#.to_string(),
            "params",
        ),
        (
            r#"{"t":"hello","protocol":1,"params":[{"name":"α","value":1}]}"#.to_string(),
            "letters, digits",
        ),
        (
            "\u{feff}{\"t\":\"hello\",\"protocol\":1}".to_string(),
            "byte-order mark",
        ),
        (
            r#"{"t":"hello","protocol":4294967297}"#.to_string(),
            "4294967297",
        ),
    ];
    for (hello, rule) in cases {
        let (out, said) = answer_to(&hello);
        assert!(out.contains("ANSWER {\"t\":\"error\""), "{hello}: {out}");
        assert!(out.contains(rule), "{hello}: {out}");
        assert!(out.contains("THEN b''"), "{hello}: not closed: {out}");
        assert!(said.contains(rule), "{said}");
    }
}

/// Item 13: two episodes of 2^64 - 1 steps wrapped the step counter to 4 (or less).
#[test]
fn an_absurd_episode_length_saturates_the_step_count_and_is_said() {
    let Some(py) = plain_python() else { return };
    let dir = temp_dir("proto-len");
    let prog = script(
        &dir,
        "len.py",
        &[
            CONNECT,
            r#"
import os, socket
s = connect()
s.sendall(b'{"t":"hello","protocol":1}\n')
s.makefile("rb").readline()
for _ in range(2):
    s.sendall(b'{"t":"episode","ret":1.0,"len":18446744073709551615}\n')
s.sendall(b'{"t":"episode","ret":1.0,"len":3}\n{"t":"bye"}\n')
"#,
        ]
        .concat(),
    );
    let run = dir.join("run");
    let out = run_program(&run, &[], &py, &[prog.to_str().unwrap()]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert_eq!(summary(&run)["steps"], u64::MAX);
    assert!(problems(&run).contains("stops at its largest value"));
}

/// Item 15: program.log was written in 4096-byte pieces, each given a newline, multibyte
/// characters split. It holds the bytes as they came now.
#[test]
fn program_log_holds_the_programs_bytes_as_they_came() {
    let Some(py) = plain_python() else { return };
    let dir = temp_dir("proto-log");
    let prog = script(
        &dir,
        "log.py",
        r#"
import sys
sys.stdout.buffer.write(("é" * 5000 + "\n").encode())
sys.stdout.buffer.write(b"no newline at the end")
sys.stdout.flush()
"#,
    );
    let run = dir.join("run");
    let out = run_program(&run, &[], &py, &[prog.to_str().unwrap()]);
    assert!(out.status.success(), "{}", stderr(&out));
    let mut want = "é".repeat(5000).into_bytes();
    want.extend_from_slice(b"\nno newline at the end");
    assert_eq!(std::fs::read(run.join("program.log")).unwrap(), want);
}

/// Item 19: a script whose interpreter is missing was "no such program", a folder "permission
/// denied (is it executable?)".
#[test]
fn start_up_errors_say_what_is_wrong() {
    let dir = temp_dir("proto-startup");
    let prog = script(&dir, "old.py", "#!/usr/bin/python9\nprint(1)\n");
    std::fs::set_permissions(&prog, std::os::unix::fs::PermissionsExt::from_mode(0o755)).unwrap();
    for (program, needle) in [
        (
            prog.to_str().unwrap(),
            "names the interpreter /usr/bin/python9",
        ),
        (dir.to_str().unwrap(), "is a folder"),
    ] {
        let run = dir.join(format!("run-{}", needle.len()));
        let out = common::rltui(&[
            "run",
            "--headless",
            "--out",
            run.to_str().unwrap(),
            "--",
            program,
        ]);
        let err = stderr(&out);
        assert_eq!(out.status.code(), Some(2), "{err}");
        assert!(err.contains(needle), "{err}");
        assert_eq!(err.trim().lines().count(), 1, "{err}");
        assert!(!run.exists(), "the folder made for it goes");
    }
}

/// Item 20: `--change 0:...` was taken and never applied, alpha=5 became 1 silently, and
/// two changes of one parameter at one episode recorded the first's old value for both.
#[test]
fn planned_changes_say_what_they_will_not_do_and_chain_their_values() {
    let Some(py) = plain_python() else { return };
    let dir = temp_dir("proto-change");
    let out = common::rltui(&["run", "--headless", "--change", "0:alpha=0.2", "--", "true"]);
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("episodes count from 1"), "{err}");
    let prog = script(
        &dir,
        "n.py",
        r#"
import rltui
mon = rltui.Monitor(params={"n": 4, "alpha": 0.1})
for ep in range(6):
    mon.episode(1.0, 1)
mon.close()
"#,
    );
    let run = dir.join("run");
    let out = run_program(
        &run,
        &[
            "--change",
            "3:n=3",
            "--change",
            "3:n=9",
            "--change",
            "2:alpha=5",
        ],
        &py,
        &[prog.to_str().unwrap()],
    );
    assert!(out.status.success(), "{}", stderr(&out));
    let events = std::fs::read_to_string(run.join("events.csv")).unwrap();
    assert!(events.contains(",set,n,4,3,"), "{events}");
    assert!(events.contains(",set,n,3,9,"), "{events}");
    assert!(!events.contains(",set,alpha,"), "{events}");
    assert!(
        problems(&run).contains("outside alpha's range"),
        "{}",
        problems(&run)
    );
}

/// Item 8: the client against a peer that misbehaves: no write time-out, welcomes and
/// messages of the wrong shape, a table `mon.table` refused. The user's loop goes on each
/// time, with one line on stderr.
#[test]
fn the_python_client_survives_a_peer_that_misbehaves() {
    let Some(py) = plain_python() else { return };
    let out = std::process::Command::new(py)
        .arg(root().join("tests/python/client_hostile.py"))
        .env("PYTHONPATH", root().join("python"))
        .output()
        .unwrap();
    let text = format!("{}{}", common::stdout(&out), stderr(&out));
    assert!(out.status.success(), "{text}");
    assert!(text.contains(" passed, 0 failed"), "{text}");
}
