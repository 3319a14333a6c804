//! The command line's edges a newcomer meets first, each tried as they would: a table used
//! without saying its run, `--headless` alone, the preset list, the headless bar, and (in
//! tmux) `watch` before its run exists, a finished run's keys, a value typed wrong, and the
//! list wrapped to a terminal.

mod common;

use std::time::Duration;

use common::tmux::{start_sized, tmux, wait_for};
use common::{refused, rltui, stderr, stdout, temp_dir, trained_run};

/// What a command that succeeds says, on either stream (`eval` puts its result on stdout).
fn ok(args: &[&str]) -> String {
    let out = rltui(args);
    assert!(out.status.success(), "rltui {args:?}: {}", stderr(&out));
    format!("{}{}", stderr(&out), stdout(&out))
}

/// A table in its run folder, the folder itself, and a `.json` table alone need no
/// `--preset`: the run's `config.toml`, or the table's own metadata, says what it is for.
#[test]
fn a_table_beside_its_run_or_a_json_table_needs_no_preset() {
    let dir = temp_dir("newcomer-tables");
    let run = dir.join("run");
    trained_run(&run, "mountaincar_q", 300, &[]);
    let table = run.join("qtable.npy");
    let t = table.to_str().unwrap();
    let said = ok(&["export", t, "--to", "json"]);
    assert!(said.contains("qtable.json"), "{said}");
    let said = ok(&["eval", "--load", t, "--episodes", "3"]);
    assert!(
        said.contains("3 episodes") && said.contains("config.toml"),
        "{said}"
    );
    let said = ok(&["eval", "--load", run.to_str().unwrap(), "--episodes", "3"]);
    assert!(said.contains("3 episodes"), "{said}");
    // Alone, a .json table says what it is for; a .npy cannot, and the refusal says so.
    let lone = dir.join("lone.json");
    std::fs::copy(run.join("qtable.json"), &lone).unwrap();
    let said = ok(&["eval", "--load", lone.to_str().unwrap(), "--episodes", "3"]);
    assert!(said.contains("MountainCar-v0"), "{said}");
    let lone_npy = dir.join("lone.npy");
    std::fs::copy(&table, &lone_npy).unwrap();
    refused(
        &["eval", "--load", lone_npy.to_str().unwrap()],
        &["add --preset NAME"],
    );
    refused(
        &["eval", "--load", dir.to_str().unwrap()],
        &["holds no qtable.npy or model.json"],
    );
}

#[test]
fn headless_without_a_run_is_an_error_naming_the_preset_flag() {
    refused(&["--headless"], &["--preset NAME"]);
    refused(&["--headless", "--episodes", "5"], &["--preset NAME"]);
    // `rltui` alone still shows the help.
    let out = rltui(&[]);
    assert!(out.status.success());
    assert!(stdout(&out).contains("Usage"));
}

/// Piped, each preset is one line (for grep and cut).
#[test]
fn the_preset_list_is_one_line_a_preset_when_piped() {
    let out = rltui(&["presets"]);
    let text = stdout(&out);
    let lines: Vec<&str> = text.lines().collect();
    assert!(lines.len() > 20, "{text}");
    assert!(lines.iter().all(|l| !l.starts_with(' ')), "{text}");
    assert!(lines.iter().any(|l| l.starts_with("mountaincar_q ")));
}

/// Without a terminal the bar is a line every two seconds, as tqdm's: the count, the rates,
/// the time so far and the time left.
#[test]
fn the_headless_progress_says_elapsed_rate_and_time_left() {
    let run = temp_dir("newcomer-bar").join("run");
    let err = ok(&[
        "--headless",
        "--preset",
        "taxi_q",
        "--episodes",
        "25000000",
        "--out",
        run.to_str().unwrap(),
    ]);
    let line = err
        .lines()
        .find(|l| l.starts_with("ep "))
        .unwrap_or_else(|| panic!("no progress line:\n{err}"));
    for part in ["/25000000", "ep/s", "steps/s", "elapsed", "left"] {
        assert!(line.contains(part), "`{part}` missing: {line}");
    }
}

/// In a terminal of 80 columns the list wraps under its description column.
#[test]
fn the_preset_list_wraps_to_the_terminal() {
    if common::tmux::missing() {
        return;
    }
    let s = start_sized(
        format!("presets-{}", std::process::id()),
        "",
        "presets",
        (80, 200),
    );
    let text = wait_for(&s, "EXIT=0", 20);
    assert!(text.contains("mountaincar_q "), "{text}");
    for l in text.lines() {
        assert!(l.chars().count() <= 80, "{l}");
    }
    assert!(
        text.lines().any(|l| l.starts_with(&" ".repeat(27))),
        "{text}"
    );
}

/// `watch` on a folder that is not there yet says it waits for it (not RUNNING), and picks
/// the run up once it appears; on the finished run, a key that would steer it says the run
/// has finished.
#[test]
fn watch_waits_for_a_missing_folder_and_knows_a_finished_run() {
    if common::tmux::missing() {
        return;
    }
    let run = temp_dir("newcomer-watch").join("later");
    // Without --wait, a folder that is not there is one line (issue 42, item 7).
    let out = common::rltui(&["watch", run.to_str().unwrap()]);
    let err = common::stderr(&out);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert!(
        err.contains("does not exist") && err.contains("--wait"),
        "{err}"
    );
    let s = start_sized(
        format!("watch-missing-{}", std::process::id()),
        "",
        &format!("watch --wait {}", run.display()),
        (120, 40),
    );
    let text = wait_for(&s, "to appear", 20);
    assert!(
        text.contains("WAITING") && !text.contains("RUNNING"),
        "{text}"
    );
    trained_run(&run, "frozenlake_q", 300, &[]);
    wait_for(&s, "DONE", 30);
    tmux(&["send-keys", "-t", &s.0, "Space"]);
    wait_for(&s, "this run has finished", 10);
    tmux(&["send-keys", "-t", &s.0, "q"]);
    wait_for(&s, "EXIT=0", 10);
}

/// A value typed wrong is quoted back as typed.
#[test]
fn a_value_that_is_no_number_is_quoted_as_typed() {
    if common::tmux::missing() {
        return;
    }
    let run = temp_dir("newcomer-edit").join("run");
    let s = start_sized(
        format!("edit-{}", std::process::id()),
        "",
        &format!(
            "--preset mountaincar_q --episodes 200000000 --out {}",
            run.display()
        ),
        (120, 40),
    );
    wait_for(&s, "RUNNING", 30);
    tmux(&["send-keys", "-t", &s.0, "Enter"]);
    std::thread::sleep(Duration::from_millis(300));
    tmux(&["send-keys", "-t", &s.0, "-l", "abc"]);
    std::thread::sleep(Duration::from_millis(300));
    tmux(&["send-keys", "-t", &s.0, "Enter"]);
    wait_for(&s, "`abc` is not a number", 10);
    // The box stays open with what was typed (issue 42): esc closes it, then q quits.
    tmux(&["send-keys", "-t", &s.0, "Escape"]);
    wait_for(&s, "edit cancelled", 10);
    tmux(&["send-keys", "-t", &s.0, "q"]);
    wait_for(&s, "EXIT=0", 30);
}

/// Someone else's tmux on the machine, even with a session of the same name on the default
/// server, does not disturb a test's own server.
#[test]
fn another_tmux_server_on_the_machine_does_not_disturb_the_tests() {
    if common::tmux::missing() {
        return;
    }
    let name = format!("foreign-{}", std::process::id());
    let other = |args: &[&str]| {
        std::process::Command::new("tmux")
            .args(args)
            .output()
            .expect("tmux runs")
    };
    other(&["new-session", "-d", "-s", &name, "sleep 120"]);
    let run = temp_dir("newcomer-foreign").join("run");
    let s = start_sized(
        name.clone(),
        "",
        &format!("--preset frozenlake_q --pace max --out {}", run.display()),
        (120, 40),
    );
    wait_for(&s, "DONE", 60);
    tmux(&["send-keys", "-t", &s.0, "q"]);
    wait_for(&s, "EXIT=0", 30);
    let listed = String::from_utf8_lossy(&other(&["list-sessions"]).stdout).to_string();
    assert!(
        listed.contains(&name),
        "the other server's session is untouched: {listed}"
    );
    other(&["kill-session", "-t", &name]);
}
