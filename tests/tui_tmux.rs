//! The real program in a real terminal, driven as a person would: tmux types the keys and
//! reads the screen. Skipped, with the reason printed, where tmux is not installed.

mod common;

use std::path::Path;
use std::process::Command;
use std::time::Duration;

use common::tmux::{screen, start, tmux, wait_for};

fn episode_counter(text: &str) -> String {
    let line = text.lines().next().unwrap_or_default();
    line.split_whitespace()
        .skip_while(|w| *w != "ep")
        .nth(1)
        .unwrap_or_default()
        .to_string()
}

#[test]
fn a_person_pauses_changes_alpha_saves_and_quits() {
    if common::tmux::missing() {
        return;
    }
    let dir = common::temp_dir("tmux_session");
    let run = dir.join("run");
    let s = start(
        format!("rltui-test-{}", std::process::id()),
        &format!(
            "--preset mountaincar_q --episodes 200000000 --out {}",
            run.display()
        ),
    );

    wait_for(&s, "RUNNING", 20);
    // Every panel is drawn (waited for one by one: a capture can catch a frame half drawn).
    for panel in [
        "return",
        "epsilon",
        "parameters",
        "Q-table",
        "greedy replay",
        "mountaincar_q",
    ] {
        wait_for(&s, panel, 10);
    }

    tmux(&["send-keys", "-t", &s.0, "Space"]);
    let paused = wait_for(&s, "PAUSED", 10);
    let at = episode_counter(&paused);
    std::thread::sleep(Duration::from_millis(1200));
    assert_eq!(
        episode_counter(&screen(&s)),
        at,
        "the counter moved while paused"
    );

    tmux(&["send-keys", "-t", &s.0, "Right"]);
    wait_for(&s, "set alpha 0.1 → 0.125", 10);
    wait_for(&s, "0.1250", 10);

    tmux(&["send-keys", "-t", &s.0, "s"]);
    wait_for(&s, "saved", 10);
    assert!(Path::new(&run.join("qtable.npy")).exists());

    tmux(&["send-keys", "-t", &s.0, "q"]);
    let end = wait_for(&s, "EXIT=0", 20);
    assert!(
        !end.contains("\u{1b}["),
        "escape sequences left on screen:\n{end}"
    );
    assert!(end.contains("run folder:"), "{end}");
    assert!(
        !end.contains("PAUSED"),
        "the alternate screen was left:\n{end}"
    );

    let events = std::fs::read_to_string(run.join("events.csv")).unwrap();
    assert!(events.contains(",set,alpha,0.1,0.125,"), "{events}");
    assert!(run.join("summary.json").exists());
    let quit_at: u64 = serde_json::from_str::<serde_json::Value>(
        &std::fs::read_to_string(run.join("checkpoint.json")).unwrap(),
    )
    .unwrap()["episodes"]
        .as_u64()
        .unwrap();

    // The same run, resumed on the screen: the episodes go on from the quit, alpha is still
    // the one set by hand, and the curve is drawn from before the quit.
    let s2 = start(
        format!("rltui-test-resume-{}", std::process::id()),
        &format!("train --resume {}", run.display()),
    );
    wait_for(&s2, "RUNNING", 20);
    // The parameter panel shows the alpha set by hand before the quit.
    wait_for(&s2, "0.1250", 10);
    let deadline = std::time::Instant::now() + Duration::from_secs(20);
    loop {
        let text = screen(&s2);
        // `ep 232k/200M`: the episodes done, before the budget.
        let now = episode_counter(&text)
            .split('/')
            .next()
            .and_then(common::tmux::count)
            .unwrap_or(0.0);
        if now > quit_at as f64 {
            break;
        }
        assert!(
            std::time::Instant::now() < deadline,
            "no episode past {quit_at} after resuming:\n{text}"
        );
        std::thread::sleep(Duration::from_millis(50));
    }
    tmux(&["send-keys", "-t", &s2.0, "q"]);
    wait_for(&s2, "EXIT=0", 20);
    let events = std::fs::read_to_string(run.join("events.csv")).unwrap();
    assert!(events.contains(&format!("{quit_at},")), "{events}");
    assert!(events.contains(",resume,episode,"), "{events}");
}

/// `rltui watch` follows a run another process is still writing: its curve grows on screen,
/// keys that would steer it say why they do nothing, and q leaves the trainer running.
#[test]
fn watch_follows_a_run_a_headless_process_is_writing() {
    if common::tmux::missing() {
        return;
    }
    let dir = common::temp_dir("tmux_watch").join("run");
    let mut trainer = Command::new(env!("CARGO_BIN_EXE_rltui"))
        .args([
            "--preset",
            "mountaincar_q",
            "--episodes",
            "5000000",
            "--headless",
            "--out",
            dir.to_str().unwrap(),
        ])
        .stderr(std::process::Stdio::null())
        .spawn()
        .expect("start the headless trainer");
    let s = start(
        format!("rltui-watch-{}", std::process::id()),
        &format!("watch {}", dir.display()),
    );
    // The header names the run once its config.toml is there (it may not be at first).
    let first = wait_for(&s, "mountaincar_q · Q-learning", 30);
    assert!(first.contains("RUNNING"), "{first}");
    let count = |text: &str| -> f64 {
        episode_counter(text)
            .split('/')
            .next()
            .and_then(common::tmux::count)
            .unwrap_or(0.0)
    };
    let a = count(&first);
    std::thread::sleep(Duration::from_millis(2500));
    let later = screen(&s);
    let b = count(&later);
    assert!(
        b > a,
        "the watched curve grows: episode {a} then {b}\n{later}"
    );
    tmux(&["send-keys", "-t", &s.0, "Space"]);
    wait_for(&s, "keys that steer it do nothing here", 10);
    tmux(&["send-keys", "-t", &s.0, "q"]);
    wait_for(&s, "EXIT=0", 10);
    assert!(
        trainer.try_wait().unwrap().is_none(),
        "leaving the watch leaves the trainer running"
    );
    let _ = trainer.kill();
    let _ = trainer.wait();
}

/// `rltui sweep` on a terminal shows the table of runs live; enter opens one, esc returns.
#[test]
fn a_sweep_on_the_screen_lists_its_runs_and_opens_one() {
    if common::tmux::missing() {
        return;
    }
    // A folder deeper than any clone's (issue 31): the header gives way with the path, never
    // with the sweep's state.
    let dir = common::temp_dir("tmux_sweep")
        .join("a-folder-with-a-long-name-as-a-user-might-have")
        .join("and-another-one-below-it")
        .join("sweep");
    assert!(dir.display().to_string().len() > 100, "{}", dir.display());
    let s = common::tmux::start_sized(
        format!("rltui-sweep-{}", std::process::id()),
        "",
        &format!(
            "sweep --preset cartpole_epsilon --seeds 1 --episodes 300 --out {}",
            dir.display()
        ),
        (80, 24),
    );
    let header = wait_for(&s, "finished: 4 runs in", 60);
    assert!(header.contains(" s · q leaves"), "{header}");
    // The folders are read a few times a second: every run shows as done soon after. The
    // varied value is named short and whole (ε=0.75, not `agent.epsilo`).
    let table = wait_for(&s, "3   ε=0.75 0    done", 10);
    assert!(table.contains("0   ε=0.1  0    done    300"), "{table}");
    tmux(&["send-keys", "-t", &s.0, "Down", "Enter"]);
    let run = wait_for(&s, "DONE", 10);
    assert!(run.contains("cartpole_q"), "{run}");
    tmux(&["send-keys", "-t", &s.0, "Escape"]);
    wait_for(&s, "runs ", 10);
    tmux(&["send-keys", "-t", &s.0, "q"]);
    let end = wait_for(&s, "EXIT=", 10);
    assert!(end.contains("EXIT=0"), "{end}");
    assert!(dir.join("sweep.csv").is_file());
}

/// With stdout redirected (`--json > out.json`) the screen draws on the controlling terminal,
/// as fzf and htop do, and the file gets exactly the summary.
#[test]
fn with_stdout_redirected_the_screen_draws_on_the_terminal_and_the_file_gets_the_json() {
    if common::tmux::missing() {
        return;
    }
    let dir = common::temp_dir("tmux_redirect");
    let run = dir.join("run");
    let out = dir.join("out.json");
    let s = start(
        format!("rltui-redirect-{}", std::process::id()),
        &format!(
            "--preset cartpole_q --pace max --json --out {} > {}",
            run.display(),
            out.display()
        ),
    );
    // The header's DONE can come a frame before the result line: the result is waited for.
    let done = wait_for(&s, "final test", 60);
    assert!(done.contains("DONE"), "{done}");
    assert!(common::tmux::alternate_on(&s), "drawn on the terminal");
    tmux(&["send-keys", "-t", &s.0, "q"]);
    let end = wait_for(&s, "EXIT=0", 30);
    assert!(!end.contains("DONE"), "the terminal was given back:\n{end}");
    let text = std::fs::read_to_string(&out).unwrap();
    assert_eq!(text.lines().count(), 1, "one line of JSON:\n{text}");
    let json: serde_json::Value = serde_json::from_str(&text).unwrap();
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(run.join("summary.json")).unwrap()).unwrap();
    assert_eq!(json, summary);
}

/// `rltui watch` on a finished run whose means overflowed (summary.json holds `null` for
/// them) shows it DONE, not RUNNING for ever.
#[test]
fn watch_shows_a_run_with_overflowed_means_as_done() {
    if common::tmux::missing() {
        return;
    }
    let run = common::temp_dir("tmux_watch_null").join("run");
    common::overflowing_run(&run);
    let summary = std::fs::read_to_string(run.join("summary.json")).unwrap();
    assert!(summary.contains("null"), "{summary}");
    let s = start(
        format!("rltui-watch-null-{}", std::process::id()),
        &format!("watch {}", run.display()),
    );
    wait_for(&s, "DONE", 20);
    tmux(&["send-keys", "-t", &s.0, "q"]);
    wait_for(&s, "EXIT=0", 10);
}

/// Issue 42, items 1 and 2, at 80x24: `?` then `q` (or esc) ended the run, and a quit while
/// training left "test stopped after 1 of 200 episodes". The help closes on any key, esc never
/// quits, and q ends training with a whole final test.
#[test]
fn keys_in_the_help_never_end_the_run_and_a_quit_keeps_its_final_test() {
    if common::tmux::missing() {
        return;
    }
    let run = common::temp_dir("tmux_help_keys").join("run");
    let s = common::tmux::start_sized(
        format!("rltui-help-{}", std::process::id()),
        "",
        &format!(
            "--preset mountaincar_q --episodes 200000000 --out {}",
            run.display()
        ),
        (80, 24),
    );
    wait_for(&s, "RUNNING", 20);
    for closer in ["q", "Escape"] {
        tmux(&["send-keys", "-t", &s.0, "?"]);
        wait_for(&s, "this help", 10);
        tmux(&["send-keys", "-t", &s.0, closer]);
        std::thread::sleep(Duration::from_millis(600));
        let text = screen(&s);
        assert!(
            !text.contains("this help"),
            "{closer} closes the help:\n{text}"
        );
        assert!(
            text.contains("RUNNING"),
            "{closer} in the help ended the run:\n{text}"
        );
    }
    tmux(&["send-keys", "-t", &s.0, "Escape"]);
    let text = wait_for(&s, "q quits", 10);
    assert!(text.contains("RUNNING"), "esc ended the run:\n{text}");
    tmux(&["send-keys", "-t", &s.0, "q"]);
    let end = wait_for(&s, "EXIT=", 60);
    assert!(end.contains("EXIT=0"), "{end}");
    assert!(!end.contains("not a result"), "{end}");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(run.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["eval"]["episodes"], 200, "{summary}");
    assert_ne!(summary["eval"]["stopped"], true, "{summary}");
}
