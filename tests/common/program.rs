//! `rltui run` as the tests drive it: headless, from the repository's root, with the Python
//! package's source on PYTHONPATH; and what its run folder says afterwards.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use super::python::root;

/// `rltui run --headless --out DIR [flags] -- PROGRAM...` as a command to start, from the
/// repository's root with the package's source on PYTHONPATH; its output piped.
pub fn program_command(dir: &Path, flags: &[&str], program: &[&str]) -> Command {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_rltui"));
    cmd.current_dir(root())
        .env("PYTHONPATH", root().join("python"))
        .args(["run", "--headless", "--out"])
        .arg(dir)
        .args(flags)
        .arg("--")
        .args(program)
        .stdin(std::process::Stdio::null())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped());
    cmd
}

/// [`program_command`] with PYTHON ARGS, run to its end.
pub fn run_program(dir: &Path, flags: &[&str], python: &Path, args: &[&str]) -> Output {
    let python = python.to_string_lossy();
    let program: Vec<&str> = std::iter::once(python.as_ref())
        .chain(args.iter().copied())
        .collect();
    program_command(dir, flags, &program)
        .output()
        .expect("run rltui")
}

pub fn summary(dir: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(dir.join("summary.json")).expect("summary.json");
    serde_json::from_str(&text).expect("a whole summary")
}

pub fn problems(dir: &Path) -> String {
    summary(dir)["program"]["problems"].to_string()
}

pub fn returns_in(dir: &Path) -> Vec<f64> {
    let text = std::fs::read_to_string(dir.join("metrics.csv")).unwrap();
    text.lines()
        .skip(1)
        .map(|l| l.split(',').nth(2).unwrap().parse().unwrap())
        .collect()
}

pub fn npy(path: &Path) -> (Vec<usize>, Vec<f64>) {
    rltui::io::npy::from_bytes(&std::fs::read(path).unwrap()).unwrap()
}

/// A program of a few lines of standard-library Python, written into the test's folder.
pub fn script(dir: &Path, name: &str, body: &str) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, body).unwrap();
    path
}

/// The raw protocol in a few lines: connect, hello, read the welcome.
pub const RAW: &str = r#"
import json, os, socket, sys, time
s = socket.socket(socket.AF_UNIX); s.connect(os.environ["RLTUI_SOCKET"])
def send(obj): s.sendall((json.dumps(obj) + "\n").encode())
send({"t": "hello", "protocol": 1, "env": "Taxi-v4", "params": [{"name": "alpha", "value": 0.1}]})
f = s.makefile("rb"); welcome = json.loads(f.readline())
"#;

/// Another local user for the tests of what one can do to another's run: `nobody`, through
/// `setpriv`. Only root can become them (CI runs as root); `None`, saying why, elsewhere.
pub fn nobody() -> Option<Vec<String>> {
    // SAFETY: geteuid has no failure.
    if unsafe { libc::geteuid() } != 0 {
        println!("skipped: becoming another user (nobody) needs root, which CI has");
        return None;
    }
    let ok = Command::new("setpriv")
        .args(["--reuid=65534", "--regid=65534", "--clear-groups", "true"])
        .output()
        .is_ok_and(|o| o.status.success());
    if !ok {
        println!("skipped: setpriv cannot become nobody here");
        return None;
    }
    Some(
        [
            "setpriv",
            "--reuid=65534",
            "--regid=65534",
            "--clear-groups",
            "--",
        ]
        .map(String::from)
        .to_vec(),
    )
}

/// A folder under /tmp that another user can reach (cargo's temporary folder may sit where
/// they cannot), made anew, 0755.
pub fn shared_dir(name: &str) -> PathBuf {
    use std::os::unix::fs::PermissionsExt;
    let dir = PathBuf::from(format!("/tmp/rltui-tests-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::set_permissions(&dir, std::fs::Permissions::from_mode(0o755)).unwrap();
    dir
}

/// A folder the attacker (`nobody`) owns, for their scripts' own files.
pub fn attackers_dir(base: &Path) -> PathBuf {
    let dir = base.join("attacker");
    std::fs::create_dir_all(&dir).unwrap();
    let _ = Command::new("chown")
        .args(["65534:65534"])
        .arg(&dir)
        .status();
    dir
}

/// Waits for `child` at most `limit`; kills it past that. Returns its output and whether it
/// ended by itself in time.
pub fn wait_limited(mut child: std::process::Child, limit: std::time::Duration) -> (Output, bool) {
    let until = std::time::Instant::now() + limit;
    let in_time = loop {
        if child.try_wait().ok().flatten().is_some() {
            break true;
        }
        if std::time::Instant::now() > until {
            let _ = child.kill();
            break false;
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    };
    (child.wait_with_output().expect("its output"), in_time)
}

/// A python3 that `nobody` can run (a root-only pyenv's is not one).
pub fn nobodys_python(who: &[String]) -> Option<String> {
    for p in ["/usr/bin/python3", "/usr/local/bin/python3", "/bin/python3"] {
        let ok = Command::new(&who[0])
            .args(&who[1..])
            .args([p, "-c", "pass"])
            .output()
            .is_ok_and(|o| o.status.success());
        if ok {
            return Some(p.to_string());
        }
    }
    println!("skipped: no python3 that nobody can run");
    None
}

/// How a raw client reaches rltui: the inherited descriptor where there is one, else the
/// socket's path (`s = connect()`).
pub const CONNECT: &str = r#"
import os, socket
def connect():
    if "RLTUI_FD" in os.environ:
        return socket.socket(fileno=int(os.environ["RLTUI_FD"]))
    s = socket.socket(socket.AF_UNIX)
    s.connect(os.environ["RLTUI_SOCKET"])
    return s
"#;
