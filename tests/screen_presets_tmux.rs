//! The front door as a newcomer meets it: each kind of preset opened on the screen at its
//! default pace, in a real terminal (tmux, 120x40). It trains for a while where a person can
//! watch the counter and the curve grow, `m` sends it to full speed, and the finished screen
//! tells the truth: the heatmap's range is the saved table's, the evaluation is the one in
//! summary.json, and a greedy replay of the final policy reaches the goal. Skipped, with the
//! reason printed, where tmux is missing.

mod common;

use std::path::Path;
use std::time::{Duration, Instant};

use common::tmux::{Session, count, screen, start_sized, tmux, wait_for};

/// How long a run is watched at its default pace before `m`.
const WATCH: Duration = Duration::from_secs(10);

/// `ep 812/6000` (or `step 7971/30k`): what is done, as a number.
fn counter(text: &str) -> Option<f64> {
    let header = text.lines().next()?;
    let key = if header.contains("step ") {
        "step "
    } else {
        "ep "
    };
    let rest = &header[header.find(key)? + key.len()..];
    count(rest.split('/').next()?)
}

/// The last x label of the return chart: the episodes its curve reaches.
fn curve_end(text: &str) -> Option<f64> {
    let lines: Vec<&str> = text.lines().collect();
    let axis = lines
        .iter()
        // The axis line, however wide the y labels make its margin (`│      └───`).
        .position(|l| {
            l.strip_prefix('│')
                .is_some_and(|rest| rest.trim_start_matches(' ').starts_with('└'))
        })?;
    let labels = lines.get(axis + 1)?;
    let left_box = labels.split("││").next()?;
    count(left_box.trim_end_matches('│').split_whitespace().last()?)
}

/// Min and max over states of max over actions of the saved table.
fn saved_range(run: &Path) -> (f64, f64) {
    let t = rltui::io::table_file::read(&run.join("qtable.npy")).unwrap();
    let n_actions = *t.shape.last().unwrap();
    t.values
        .chunks(n_actions)
        .map(|row| row.iter().copied().fold(f64::NEG_INFINITY, f64::max))
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        })
}

/// Equal as far as the screen prints it (four significant digits at most).
fn as_printed(shown: f64, exact: f64) -> bool {
    (shown - exact).abs() <= 0.0051 * exact.abs().max(1.0)
}

fn summary(run: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(run.join("summary.json")).unwrap()).unwrap()
}

/// Watches `preset` at its default pace, then at max to the end; returns the session (still
/// showing the finished screen) and the finished screen's text.
fn watch(preset: &str, sets: &str) -> Option<(Session, std::path::PathBuf, String)> {
    if common::tmux::missing() {
        return None;
    }
    let run = common::temp_dir(&format!("presets_tmux_{preset}")).join("run");
    let s = start_sized(
        format!("rltui-preset-{preset}-{}", std::process::id()),
        "",
        &format!("--preset {preset} {sets} --out {}", run.display()),
        (120, 40),
    );
    wait_for(&s, "RUNNING", 60);
    let first = wait_for(&s, "pace ", 30);
    let started = Instant::now();
    let (c0, e0) = (counter(&first), curve_end(&first));
    let mut last = first;
    while started.elapsed() < WATCH {
        std::thread::sleep(Duration::from_millis(500));
        last = screen(&s);
        assert!(
            last.contains("RUNNING"),
            "{preset} stopped running after {:.1} s at its default pace:\n{last}",
            started.elapsed().as_secs_f64()
        );
    }
    let (c1, e1) = (counter(&last), curve_end(&last));
    assert!(
        c1 > c0,
        "{preset}: the counter did not grow ({c0:?} → {c1:?}):\n{last}"
    );
    assert!(
        e1 > e0,
        "{preset}: the curve did not grow ({e0:?} → {e1:?}):\n{last}"
    );
    assert!(
        last.contains("left"),
        "{preset}: no estimate of the time left:\n{last}"
    );
    tmux(&["send-keys", "-t", &s.0, "m"]);
    // At max a tabular preset is done in a blink; a network trains on as fast as it can.
    wait_for(&s, "DONE", 300);
    let done = wait_for(&s, "final ", 60);
    Some((s, run, done))
}

/// The finished screen's evaluation is summary.json's.
fn eval_matches(preset: &str, run: &Path, done: &str) {
    let mean = summary(run)["eval"]["mean_return"].as_f64().unwrap();
    let line = done
        .lines()
        .find(|l| l.contains("mean return"))
        .unwrap_or_else(|| panic!("{preset}: no evaluation on screen:\n{done}"));
    let shown: f64 = line
        .split("mean return ")
        .nth(1)
        .and_then(|r| r.split_whitespace().next())
        .and_then(|v| v.parse().ok())
        .unwrap();
    assert!(
        as_printed(shown, mean),
        "{preset}: screen {shown} vs summary {mean}:\n{done}"
    );
}

fn range_matches(preset: &str, run: &Path, done: &str) {
    let (lo, hi) = saved_range(run);
    let (plo, phi) = common::printed_range(done);
    assert!(
        as_printed(plo, lo) && as_printed(phi, hi),
        "{preset}: heatmap [{plo}, {phi}] vs qtable.npy [{lo}, {hi}]:\n{done}"
    );
}

/// A greedy replay of the final policy reaches the goal (the replay loops; `r` plays another
/// until one does, as a person would).
fn replay_reaches_the_goal(s: &Session, preset: &str) {
    let start = Instant::now();
    loop {
        let text = screen(s);
        if text.contains("final policy") && text.contains("goal reached") {
            return;
        }
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "{preset}: no replay of the final policy reached the goal:\n{text}"
        );
        if start.elapsed().as_secs() % 10 == 9 {
            tmux(&["send-keys", "-t", &s.0, "r"]);
            std::thread::sleep(Duration::from_secs(1));
        }
        std::thread::sleep(Duration::from_millis(200));
    }
}

fn quit(s: &Session) {
    tmux(&["send-keys", "-t", &s.0, "q"]);
    wait_for(s, "EXIT=0", 60);
}

#[test]
fn mountaincar_q_is_watched_then_finishes_true() {
    let Some((s, run, done)) = watch("mountaincar_q", "") else {
        return;
    };
    range_matches("mountaincar_q", &run, &done);
    eval_matches("mountaincar_q", &run, &done);
    quit(&s);
}

#[test]
fn taxi_q_is_watched_then_delivers() {
    let Some((s, run, done)) = watch("taxi_q", "") else {
        return;
    };
    range_matches("taxi_q", &run, &done);
    eval_matches("taxi_q", &run, &done);
    assert!(done.contains("penalties"), "{done}");
    replay_reaches_the_goal(&s, "taxi_q");
    quit(&s);
}

#[test]
fn maze_q_is_watched_then_reaches_the_goal() {
    let Some((s, run, done)) = watch("maze_q", "") else {
        return;
    };
    range_matches("maze_q", &run, &done);
    eval_matches("maze_q", &run, &done);
    replay_reaches_the_goal(&s, "maze_q");
    quit(&s);
}

#[test]
fn cartpole_q_is_watched_then_finishes_true() {
    let Some((s, run, done)) = watch("cartpole_q", "") else {
        return;
    };
    range_matches("cartpole_q", &run, &done);
    eval_matches("cartpole_q", &run, &done);
    quit(&s);
}

#[test]
fn cartpole_dqn_fast_is_watched_then_finishes_true() {
    // 30,000 steps: the default pace (1,000 steps a second) is then slower than the network
    // trains, so it is paced; the solved rule may end it early.
    let Some((s, run, done)) = watch("cartpole_dqn_fast", "--set train.steps=30000") else {
        return;
    };
    eval_matches("cartpole_dqn_fast", &run, &done);
    // A network has no table file: its grid of values is drawn, with its range.
    assert!(done.contains("Q-network"), "{done}");
    assert!(run.join("model.json").exists());
    quit(&s);
}
