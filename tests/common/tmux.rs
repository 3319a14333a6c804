//! Driving the real program in a tmux session: keys in, the screen's text out.

use std::process::Command;
use std::time::{Duration, Instant};

/// Whether tmux cannot be run here; says so, for the test that then skips.
pub fn missing() -> bool {
    let missing = Command::new("tmux").arg("-V").output().is_err();
    if missing {
        println!("skipped: tmux is not installed (the CI script installs it)");
    }
    missing
}

/// The tests' own tmux server (`tmux -L`), one per test process: apart from any a person
/// runs on this machine, and from another checkout's tests running at the same time (which
/// would otherwise share session names and kill each other's sessions).
pub fn socket() -> String {
    format!("rltui-tests-{}", std::process::id())
}

pub struct Session(pub String);

impl Drop for Session {
    fn drop(&mut self) {
        let _ = Command::new("tmux")
            .args(["-L", &socket(), "kill-session", "-t", &self.0])
            .output();
    }
}

pub fn tmux(args: &[&str]) -> String {
    let out = Command::new("tmux")
        .args(["-L", &socket()])
        .args(args)
        .output()
        .expect("tmux runs");
    String::from_utf8_lossy(&out.stdout).to_string()
}

/// Starts `cmd` (rltui's arguments) in a detached 110x32 session, the program's exit code
/// echoed after it; the session ends when the returned guard drops.
pub fn start(name: String, args: &str) -> Session {
    start_env(name, "", args)
}

/// [`start`] with `env` (`NAME=value ...`) set for the program.
pub fn start_env(name: String, env: &str, args: &str) -> Session {
    start_sized(name, env, args, (110, 32))
}

/// [`start_env`] in a terminal of `size` (columns, rows).
pub fn start_sized(name: String, env: &str, args: &str, size: (u16, u16)) -> Session {
    let (w, h) = (size.0.to_string(), size.1.to_string());
    let cmd = format!(
        "{env} {} {args}; echo EXIT=$?; sleep 30",
        env!("CARGO_BIN_EXE_rltui")
    );
    tmux(&["new-session", "-d", "-s", &name, "-x", &w, "-y", &h, &cmd]);
    Session(name)
}

pub fn screen(s: &Session) -> String {
    tmux(&["capture-pane", "-p", "-t", &s.0])
}

/// A count as the screen abbreviates it: `812`, `26.7k`, `1.5M`.
#[allow(dead_code)]
pub fn count(text: &str) -> Option<f64> {
    let (num, mul) = match text.chars().last()? {
        'k' => (&text[..text.len() - 1], 1e3),
        'M' => (&text[..text.len() - 1], 1e6),
        'G' => (&text[..text.len() - 1], 1e9),
        _ => (text, 1.0),
    };
    num.parse::<f64>().ok().map(|v| v * mul)
}

pub fn wait_for(s: &Session, what: &str, secs: u64) -> String {
    let start = Instant::now();
    loop {
        let text = screen(s);
        if text.contains(what) {
            return text;
        }
        assert!(
            start.elapsed() < Duration::from_secs(secs),
            "no `{what}` on screen:\n{text}"
        );
        std::thread::sleep(Duration::from_millis(100));
    }
}

/// Whether the pane shows the alternate screen (a full-screen program that has not given the
/// terminal back).
pub fn alternate_on(s: &Session) -> bool {
    tmux(&["display-message", "-p", "-t", &s.0, "#{alternate_on}"]).trim() == "1"
}
