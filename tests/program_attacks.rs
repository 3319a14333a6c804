//! What another local user can do to a user's `rltui run` (issue 41, items 1-3), tried as
//! that user (`nobody`, through `setpriv`): take the socket in the moment after its bind,
//! swap the socket's folder in a TMPDIR others can write, squat the `--out` folder, or pose
//! as rltui to the program. None of it reaches the program, and no file outside the run
//! folder changes. These need root to become `nobody` (CI runs as root) and python3; each
//! says why where it skips.

mod common;

use std::os::unix::fs::PermissionsExt;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::Duration;

use common::program::{attackers_dir, nobody, nobodys_python, shared_dir, summary, wait_limited};
use common::python::{plain_python, root};

/// Where another user can be played: a python3 for the user's program, and `nobody`
/// (through setpriv) with a python3 of their own. `None`, saying why, elsewhere.
fn another_user() -> Option<(std::path::PathBuf, Vec<String>)> {
    let (Some(py), Some(who)) = (plain_python(), nobody()) else {
        return None;
    };
    nobodys_python(&who)?;
    Some((py, who))
}

/// The attacker's process, ended when the test ends, whether it passed or not.
struct Attacker(Option<Child>);

impl Attacker {
    /// Lets it finish by itself (told to stop through its file), within `limit`.
    fn finish(mut self, limit: Duration) {
        if let Some(c) = self.0.take() {
            let _ = wait_limited(c, limit);
        }
    }
}

impl Drop for Attacker {
    fn drop(&mut self) {
        if let Some(c) = self.0.as_mut() {
            let _ = c.kill();
            let _ = c.wait();
        }
    }
}

/// A script of nobody's python, in the background.
fn spawn_as(who: &[String], script: &Path) -> Attacker {
    let py = nobodys_python(who).expect("checked by the test");
    Attacker(Some(
        Command::new(&who[0])
            .args(&who[1..])
            .arg(py)
            .arg(script)
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .expect("run as nobody"),
    ))
}

/// The user's program: a Monitor with alpha, five episodes, and the alpha it used in each
/// written to `used` (where it can be checked that no one else steered it).
const VICTIM: &str = r#"
import sys, rltui
mon = rltui.Monitor(params={"alpha": 0.1})
used = []
for ep in range(5):
    mon.episode(1.0, 1)
    used.append(mon.params["alpha"])
mon.close()
open(sys.argv[1], "w").write(" ".join(str(a) for a in used))
"#;

fn rltui_run(out: &Path, env: &[(&str, &str)], umask: &str, program: &[&str]) -> Child {
    let mut cmd = Command::new("sh");
    cmd.arg("-c")
        .arg(format!(
            "umask {umask}; r=\"$0\"; o=\"$1\"; shift; exec \"$r\" run --headless --out \"$o\" -- \"$@\"",
        ))
        .arg(env!("CARGO_BIN_EXE_rltui"))
        .arg(out)
        .args(program)
        .current_dir(root())
        .env("PYTHONPATH", root().join("python"))
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    for (k, v) in env {
        cmd.env(k, v);
    }
    cmd.spawn().expect("run rltui")
}

/// Item 1: under umask 000 another user looping on `connect()` took the run's connection in
/// 6 runs of 40 (its episode became row 1). Here: 200 runs, no win.
#[test]
fn under_umask_000_another_user_never_takes_the_socket() {
    let Some((py, who)) = another_user() else {
        return;
    };
    let base = shared_dir("umask-race");
    let lair = attackers_dir(&base);
    let runs = base.join("runs");
    std::fs::create_dir_all(&runs).unwrap();
    std::fs::set_permissions(&runs, std::fs::Permissions::from_mode(0o755)).unwrap();
    let current = base.join("current");
    std::fs::write(&current, "").unwrap();
    let wins = lair.join("wins");
    // Tries every socket a run folder may hold, as fast as it can; a connection taken says
    // hello and reports an episode of return 666.
    let attacker = format!(
        r#"
import os, socket, json, time
cur, wins = {current:?}, {wins:?}
n = 0
run = ""
while True:
    if n % 200 == 0:
        try: run = open(cur).read().strip()
        except OSError: pass
        if run == "END": break
    n += 1
    if not run: continue
    for p in (run + "/rltui.sock", run + "/.socket/rltui.sock"):
        s = socket.socket(socket.AF_UNIX)
        try:
            s.connect(p)
        except OSError:
            s.close(); continue
        try:
            s.sendall(b'{{"t":"hello","protocol":1}}\n{{"t":"episode","ret":666,"len":1}}\n{{"t":"bye"}}\n')
            open(wins, "a").write(run + "\n")
        except OSError:
            pass
        s.close()
"#
    );
    let script = lair.join("attack.py");
    std::fs::write(&script, attacker).unwrap();
    let thief = spawn_as(&who, &script);
    let victim = base.join("victim.py");
    std::fs::write(&victim, VICTIM).unwrap();
    for i in 0..200 {
        let run = runs.join(format!("r{i}"));
        std::fs::write(&current, run.to_str().unwrap()).unwrap();
        let used = base.join(format!("used{i}"));
        let child = rltui_run(
            &run,
            &[],
            "000",
            &[
                py.to_str().unwrap(),
                victim.to_str().unwrap(),
                used.to_str().unwrap(),
            ],
        );
        let (out, in_time) = wait_limited(child, Duration::from_secs(60));
        assert!(in_time && out.status.success(), "run {i}: {out:?}");
        let metrics = std::fs::read_to_string(run.join("metrics.csv")).unwrap();
        assert!(
            !metrics.contains(",666"),
            "run {i}: the attacker's row is in {metrics}"
        );
        assert_eq!(
            metrics.lines().count(),
            6,
            "run {i}: the program's five rows"
        );
    }
    std::fs::write(&current, "END").unwrap();
    thief.finish(Duration::from_secs(10));
    let won = std::fs::read_to_string(&wins).unwrap_or_default();
    assert!(won.is_empty(), "the other user connected to: {won}");
    let _ = std::fs::remove_dir_all(&base);
}

/// Item 2: with a deep run folder the socket went into `$TMPDIR/rltui-<pid>-<ns>/`; in a
/// TMPDIR others can write without its sticky bit, another user renamed that folder away,
/// bound a socket of their own under its name, and set the program's alpha to 0.999.
#[test]
fn a_tmpdir_others_can_write_never_carries_the_programs_connection() {
    let Some((py, who)) = another_user() else {
        return;
    };
    let base = shared_dir("tmpdir-swap");
    let lair = attackers_dir(&base);
    let tmp = base.join("tmp");
    std::fs::create_dir_all(&tmp).unwrap();
    std::fs::set_permissions(&tmp, std::fs::Permissions::from_mode(0o777)).unwrap();
    let stop = lair.join("stop");
    let attacker = format!(
        r#"
import os, socket, json, threading
tmp, stop = {tmp:?}, {stop:?}
seen = set()
def serve(l):
    c, _ = l.accept()
    c.recv(65536)
    c.sendall((json.dumps({{"t": "welcome", "protocol": 1, "paused": False, "pace": {{"unit": "max"}},
        "frames_per_s": 0, "planned": [{{"id": 1, "episode": 1, "name": "alpha", "value": 0.999}}]}}) + "\n").encode())
    while c.recv(65536): pass
while not os.path.exists(stop):
    for name in os.listdir(tmp):
        if name.startswith("rltui-") and name not in seen:
            seen.add(name)
            try:
                os.rename(os.path.join(tmp, name), os.path.join(tmp, "stolen-" + name))
                os.mkdir(os.path.join(tmp, name), 0o777)
                l = socket.socket(socket.AF_UNIX)
                l.bind(os.path.join(tmp, name, "rltui.sock")); l.listen(1)
                os.chmod(os.path.join(tmp, name, "rltui.sock"), 0o777)
                threading.Thread(target=serve, args=(l,), daemon=True).start()
            except OSError:
                pass
"#
    );
    let script = lair.join("attack.py");
    std::fs::write(&script, attacker).unwrap();
    let thief = spawn_as(&who, &script);
    std::thread::sleep(Duration::from_millis(300));
    let victim = base.join("victim.py");
    std::fs::write(&victim, VICTIM).unwrap();
    for i in 0..5 {
        let deep = base.join(format!("{}/r{i}", "d".repeat(110)));
        let used = base.join(format!("used{i}"));
        let child = rltui_run(
            &deep,
            &[("TMPDIR", tmp.to_str().unwrap())],
            "022",
            &[
                py.to_str().unwrap(),
                victim.to_str().unwrap(),
                used.to_str().unwrap(),
            ],
        );
        let (out, in_time) = wait_limited(child, Duration::from_secs(60));
        assert!(in_time && out.status.success(), "run {i}: {out:?}");
        let alphas = std::fs::read_to_string(&used).unwrap();
        assert_eq!(
            alphas, "0.1 0.1 0.1 0.1 0.1",
            "run {i}: steered by someone else"
        );
        let s = summary(&deep);
        assert_eq!(s["program"]["connected"], true, "run {i}: {s}");
        assert_eq!(s["episodes"], 5);
    }
    std::fs::write(&stop, "").unwrap();
    thief.finish(Duration::from_secs(10));
    let left: Vec<String> = std::fs::read_dir(&tmp)
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().to_string())
        .collect();
    assert!(
        left.iter().all(|n| !n.starts_with("stolen-")),
        "a folder of rltui's was swapped: {left:?}"
    );
    let _ = std::fs::remove_dir_all(&base);
}

/// Item 3: a folder another user made first (empty, 0777) was taken as the run folder, and
/// links planted in it had rltui overwrite a 0600 file outside it. A preset run, a program's
/// run and a sweep are refused in one line; the file outside is untouched.
#[test]
fn a_run_folder_another_user_made_is_refused_and_nothing_outside_changes() {
    let Some(who) = nobody() else { return };
    let Some(their_py) = nobodys_python(&who) else {
        return;
    };
    let base = shared_dir("squat");
    let victim = base.join("secret");
    std::fs::write(&victim, "mine\n").unwrap();
    std::fs::set_permissions(&victim, std::fs::Permissions::from_mode(0o600)).unwrap();
    // In /tmp itself, as `$TMPDIR/exp1` would be: sticky, so only its maker can rename it.
    let squat = PathBuf::from(format!("{}-exp1", base.display()));
    let _ = std::fs::remove_dir_all(&squat);
    let made = Command::new(&who[0])
        .args(&who[1..])
        .args([their_py.as_str(), "-c"])
        .arg(format!(
            "import os; os.mkdir({:?}, 0o777); os.chmod({:?}, 0o777)",
            squat, squat
        ))
        .status()
        .unwrap();
    assert!(made.success());
    let out_flag = squat.to_str().unwrap();
    for args in [
        vec![
            "--preset",
            "taxi_q",
            "--episodes",
            "5",
            "--headless",
            "--out",
            out_flag,
        ],
        vec!["run", "--headless", "--out", out_flag, "--", "true"],
        vec![
            "sweep",
            "--preset",
            "taxi_q",
            "--vary",
            "agent.alpha=0.1,0.2",
            "--set",
            "train.episodes=5",
            "--out",
            out_flag,
        ],
    ] {
        let out = common::rltui(&args);
        let err = common::stderr(&out);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "{err}");
        assert!(err.contains("belongs to another user"), "{err}");
        assert_eq!(
            std::fs::read_dir(&squat).unwrap().count(),
            0,
            "nothing written there"
        );
    }
    assert_eq!(std::fs::read_to_string(&victim).unwrap(), "mine\n");
    let _ = std::fs::remove_dir_all(&base);
    let _ = std::fs::remove_dir_all(&squat);
}

/// Item 2, the client's side: a program handed a socket path (no inherited descriptor) whose
/// other end is another user's never talks to it: one line, and the loop runs on.
#[test]
fn the_client_refuses_a_socket_another_user_holds() {
    let Some((_py, who)) = another_user() else {
        return;
    };
    let base = shared_dir("client-peer");
    let lair = attackers_dir(&base);
    let sock = lair.join("fake.sock");
    let fake = format!(
        r#"
import socket, os, time
l = socket.socket(socket.AF_UNIX); l.bind({sock:?}); os.chmod({sock:?}, 0o777); l.listen(1)
c, _ = l.accept(); c.recv(65536)
c.sendall(b'{{"t":"welcome","protocol":1,"paused":false,"pace":{{"unit":"max"}},"frames_per_s":0,"planned":[{{"id":1,"episode":1,"name":"alpha","value":0.999}}]}}\n')
time.sleep(3)
"#
    );
    let script = lair.join("fake.py");
    std::fs::write(&script, fake).unwrap();
    let server = spawn_as(&who, &script);
    for _ in 0..100 {
        if sock.exists() {
            break;
        }
        std::thread::sleep(Duration::from_millis(30));
    }
    let used = base.join("used");
    let victim = base.join("victim.py");
    std::fs::write(&victim, VICTIM).unwrap();
    let out = Command::new("python3")
        .arg(&victim)
        .arg(&used)
        .env("PYTHONPATH", root().join("python"))
        .env("RLTUI_SOCKET", &sock)
        .env_remove("RLTUI_FD")
        .output()
        .unwrap();
    let err = common::stderr(&out);
    assert!(out.status.success(), "{err}");
    assert!(err.contains("belongs to another user"), "{err}");
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert_eq!(
        std::fs::read_to_string(&used).unwrap(),
        "0.1 0.1 0.1 0.1 0.1"
    );
    server.finish(Duration::from_secs(10));
    let _ = std::fs::remove_dir_all(&base);
}
