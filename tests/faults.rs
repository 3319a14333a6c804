//! Faults tried on purpose: values that stop being numbers, a full disk, signals, a panic in
//! the worker. Each must leave the terminal, the files and the exit code as a user expects.

mod common;

use std::path::Path;
use std::time::Duration;

use common::{rltui, stderr, temp_dir};

/// A slippery 4x4 lake whose goal pays 1e308 and whose holes cost as much: with alpha 1 a
/// state between the two swings from +1e308 toward -1e308 and the update overflows.
const OVERFLOWING: [&str; 8] = [
    "--set",
    "env.kwargs.reward_schedule=[1e308,-1e308,0.0]",
    "--set",
    "agent.alpha=1.0",
    "--set",
    "agent.gamma=1.0",
    "--set",
    "eval.episodes=5",
];

fn finite_table(path: &Path) -> Vec<f64> {
    let t = rltui::io::table_file::read(path).expect("a readable table");
    assert!(
        t.values.iter().all(|v| v.is_finite()),
        "every value finite: {:?}",
        t.values
    );
    t.values
}

#[test]
fn overflowing_values_stop_a_headless_run_naming_the_parameter_and_keep_the_table() {
    let dir = temp_dir("fault-numbers").join("run");
    let mut args = vec![
        "--preset",
        "frozenlake_q",
        "--headless",
        "--out",
        dir.to_str().unwrap(),
    ];
    args.extend(OVERFLOWING);
    let out = rltui(&args);
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(2), "{err}");
    let last = err.lines().last().unwrap_or_default();
    assert!(
        last.starts_with("rltui: training stopped: Q[") && last.contains("agent.alpha (now 1)"),
        "{err}"
    );
    assert!(!err.contains("panicked"), "{err}");
    // The run stopped in the episode that overflowed, not at its budget of 10,000.
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["stopped"], "non_finite");
    assert!(summary["episodes"].as_u64().unwrap() < 10_000);
    assert!(summary["fault"].as_str().unwrap().contains("refused"));
    let events = std::fs::read_to_string(dir.join("events.csv")).unwrap();
    assert!(events.contains(",fault,\"Q["), "{events}");
    let values = finite_table(&dir.join("qtable.npy"));
    assert!(
        values.iter().any(|v| v.abs() > 1e307),
        "the big values learned stay"
    );
}

#[test]
fn overflowing_values_pause_a_run_with_a_screen_until_the_user_acts() {
    use rltui::config::{Overrides, Source, load};
    use rltui::train::{Command, Event, RunState};
    let dir = temp_dir("fault-numbers-paused").join("run");
    let overrides = Overrides {
        sets: OVERFLOWING
            .iter()
            .skip(1)
            .step_by(2)
            .map(|s| s.to_string())
            .collect(),
        ..Default::default()
    };
    let config = load(Source::Preset("frozenlake_q"), &overrides).unwrap();
    let run = rltui::io::RunDir::create(&dir).unwrap();
    let h = rltui::train::spawn_with(config, run, true).unwrap();
    let mut said = None;
    let mut paused_at = None;
    while said.is_none() || paused_at.is_none() {
        match h
            .events
            .recv_timeout(Duration::from_secs(30))
            .expect("events")
        {
            Event::Log(line) if line.starts_with("paused: Q[") => said = Some(line),
            Event::Progress(p) if p.state == RunState::Paused => paused_at = Some(p.episodes),
            Event::Finished(_) => panic!("finished instead of pausing"),
            _ => {}
        }
    }
    assert!(said.unwrap().contains("agent.alpha"));
    // Paused: the episode in progress ends, and no other begins.
    let mut latest = paused_at.unwrap();
    let mut settle = || {
        std::thread::sleep(Duration::from_millis(300));
        for e in h.events.try_iter() {
            if let Event::Progress(p) = e {
                latest = p.episodes;
            }
        }
        latest
    };
    let first = settle();
    assert!(
        first <= paused_at.unwrap() + 1,
        "{first} after {paused_at:?}"
    );
    assert_eq!(settle(), first);
    h.commands.send(Command::Quit).unwrap();
    let mut summary = None;
    for e in rltui::train::polled(&h.events) {
        if let Event::Finished(s) = e {
            summary = Some(*s);
        }
    }
    let s = h.conclude(summary, None).unwrap();
    assert_eq!(s.stopped, "quit");
    assert!(s.fault.unwrap().contains("refused"));
    finite_table(&dir.join("qtable.npy"));
}
