//! `rltui run` on the screen, driven in tmux as a person would: a real Gymnasium Taxi loop's
//! map moves, space stops its episode count, a change of alpha by key reaches the script
//! (which logs what it used) and events.csv names the episode, the log panel shows its
//! output, and q ends the script with the folder whole. Skipped, saying why, where tmux or
//! Python is absent.

mod common;

use std::time::{Duration, Instant};

use common::python::{gym_python, root};
use common::tmux::{Session, missing, screen, start_sized, wait_for};
use common::{assert_whole, temp_dir};

/// The episode count of the header (`ep 4975/1.0M`).
fn episodes(text: &str) -> u64 {
    let head = text.lines().next().unwrap_or_default();
    let at = head.find(" ep ").expect("an episode count in the header") + 4;
    let n: String = head[at..]
        .chars()
        .take_while(|c| *c != '/' && *c != ' ')
        .collect();
    common::tmux::count(&n).unwrap_or_else(|| panic!("{head}")) as u64
}

/// The environment panel's rows (the right half of the lower panels).
fn env_panel(text: &str, width: usize) -> String {
    text.lines()
        .skip(13)
        .map(|l| l.chars().skip(width / 2 + 4).collect::<String>())
        .collect::<Vec<_>>()
        .join("\n")
}

fn start(name: &str, size: (u16, u16), dir: &std::path::Path, episodes: u64) -> Session {
    let py = gym_python().expect("checked");
    let script = root().join("examples/python/taxi_q.py");
    start_sized(
        name.into(),
        &format!("PYTHONPATH={}", root().join("python").display()),
        &format!(
            "run --out {} -- {} {} --episodes {episodes}",
            dir.display(),
            py.display(),
            script.display()
        ),
        size,
    )
}

#[test]
fn the_taxi_loop_on_the_screen_moves_pauses_takes_a_change_and_quits() {
    if missing() || gym_python().is_none() {
        return;
    }
    let dir = temp_dir("program-tmux").join("run");
    let s = start("taxi-80", (80, 24), &dir, 1_000_000);
    wait_for(&s, "taxi-tutorial", 60);
    wait_for(&s, "RUNNING", 60);
    // The map moves: the panel shows the program's own episode, frame after frame.
    let first = env_panel(&wait_for(&s, "training episode", 60), 80);
    let start_t = Instant::now();
    loop {
        let now = env_panel(&screen(&s), 80);
        if now != first && now.contains("|R: |") {
            break;
        }
        assert!(
            start_t.elapsed() < Duration::from_secs(20),
            "the map never moved:\n{now}"
        );
        std::thread::sleep(Duration::from_millis(100));
    }
    // Space: the loop blocks in its next episode() or step(), and the count stops.
    common::tmux::tmux(&["send-keys", "-t", &s.0, " "]);
    wait_for(&s, "PAUSED", 20);
    std::thread::sleep(Duration::from_millis(500));
    let paused_at = episodes(&screen(&s));
    std::thread::sleep(Duration::from_millis(1500));
    assert_eq!(
        episodes(&screen(&s)),
        paused_at,
        "the count went on while paused"
    );
    // Right: alpha (the first parameter, selected) a quarter up. It is delivered at once and
    // applied at the end of the episode in progress; once resumed, the status names the
    // episode the program applied it at.
    common::tmux::tmux(&["send-keys", "-t", &s.0, "Right"]);
    wait_for(&s, "asked the program to set alpha to 0.125", 20);
    common::tmux::tmux(&["send-keys", "-t", &s.0, " "]);
    let text = wait_for(&s, "set alpha 0.1 → 0.125 at episode", 20);
    let line = text.lines().find(|l| l.contains("set alpha 0.1")).unwrap();
    let at: u64 = line
        .rsplit("at episode ")
        .next()
        .and_then(|t| t.split_whitespace().next())
        .and_then(|t| t.parse().ok())
        .unwrap_or_else(|| panic!("{line}"));
    assert!(
        at >= paused_at && at <= paused_at + 1,
        "{at} vs {paused_at}"
    );
    wait_for(&s, "RUNNING", 20);
    let log = dir.join("program.log");
    let start_t = Instant::now();
    while !std::fs::read_to_string(&log)
        .unwrap_or_default()
        .contains(&format!("episode {at}: now alpha = 0.125"))
    {
        assert!(
            start_t.elapsed() < Duration::from_secs(20),
            "the script never logged the change"
        );
        std::thread::sleep(Duration::from_millis(100));
    }
    // The log panel shows the program's output.
    common::tmux::tmux(&["send-keys", "-t", &s.0, "l"]);
    wait_for(&s, "program.log has it all", 20);
    wait_for(&s, "now alpha = 0.125", 20);
    // q: the program is asked to stop, stops after its episode, and rltui leaves.
    common::tmux::tmux(&["send-keys", "-t", &s.0, "q"]);
    let text = wait_for(&s, "EXIT=", 60);
    assert!(text.contains("EXIT=0"), "{text}");
    let events = std::fs::read_to_string(dir.join("events.csv")).unwrap();
    assert!(
        events
            .lines()
            .any(|l| l.starts_with(&format!("{at},")) && l.contains(",set,alpha,0.1,0.125,")),
        "{events}"
    );
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["stopped"], "quit");
    assert_eq!(summary["program"]["exit_code"], 0);
    assert!(
        std::fs::read_to_string(&log)
            .unwrap()
            .contains("stopped after episode")
    );
    assert!(dir.join("qtable.npy").is_file());
    assert_whole(&dir);
}

#[test]
fn at_120x40_the_finished_program_shows_its_last_lines() {
    if missing() || gym_python().is_none() {
        return;
    }
    let dir = temp_dir("program-tmux-120").join("run");
    let s = start("taxi-120", (120, 40), &dir, 300);
    let text = wait_for(&s, "the program exited with status 0", 90);
    // The log panel opens by itself on the lines that say how it ended.
    assert!(text.contains("trained 300 episodes in"), "{text}");
    assert!(text.contains("python taxi_q.py"), "{text}");
    common::tmux::tmux(&["send-keys", "-t", &s.0, "q"]);
    let text = wait_for(&s, "EXIT=", 30);
    assert!(text.contains("EXIT=0"), "{text}");
    assert!(
        !common::tmux::alternate_on(&s),
        "the terminal is given back"
    );
}

#[test]
fn a_program_that_sends_garbage_and_dies_leaves_the_screen_whole_and_the_terminal_restored() {
    if missing() || common::python::plain_python().is_none() {
        return;
    }
    let dir = temp_dir("program-tmux-hostile");
    let prog = dir.join("hostile.py");
    std::fs::write(
        &prog,
        r#"
import json, os, socket, time
s = socket.socket(socket.AF_UNIX); s.connect(os.environ["RLTUI_SOCKET"])
s.sendall(b'{"t":"hello","protocol":1,"env":"Taxi-v4","params":[{"name":"alpha","value":0.1}]}\n')
s.makefile("rb").readline()
for i in range(30):
    s.sendall(b'{"t":"episode","ret":-1.0,"len":5}\n')
s.sendall(b'\x00\xff garbage \n')
print("about to die", flush=True)
time.sleep(1)
s.sendall(b'{"t":"episode","r')
os._exit(9)
"#,
    )
    .unwrap();
    let run = dir.join("run");
    let s = start_sized(
        "hostile-80".into(),
        "",
        &format!("run --out {} -- python3 {}", run.display(), prog.display()),
        (80, 24),
    );
    let text = wait_for(&s, "the program exited with status 9", 60);
    assert!(
        text.contains("about to die"),
        "its last lines are shown:\n{text}"
    );
    assert!(text.contains("ep 30"), "{text}");
    common::tmux::tmux(&["send-keys", "-t", &s.0, "q"]);
    let text = wait_for(&s, "EXIT=", 30);
    assert!(text.contains("EXIT=9"), "{text}");
    assert!(
        text.contains("rltui: the program sent a message rltui cannot read"),
        "{text}"
    );
    assert!(text.contains("ended in the middle of a message"), "{text}");
    assert!(
        !common::tmux::alternate_on(&s),
        "the terminal is given back"
    );
    assert_whole(&run);
}
