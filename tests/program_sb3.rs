//! Stable-Baselines3 (and the CleanRL-style DQN example) under `rltui run`: a DQN on
//! CartPole-v1 gives one metrics row per SB3 episode, with the returns of SB3's own
//! monitor.csv, and a learning-rate change made by command is the optimizer's at SB3's next
//! update. Runs only where a Python with SB3 and torch is found (see tests/common/python.rs);
//! skipped, saying why, elsewhere.

mod common;

use std::process::Command;

use common::python::{root, sb3_python};
use common::{assert_whole, stderr, temp_dir};

/// `rltui run --headless --change CHANGE --out RUN -- PYTHON ARGS`, from the repository's root.
fn headless(
    run: &std::path::Path,
    change: &str,
    py: &std::path::Path,
    args: &[&str],
) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_rltui"))
        .current_dir(root())
        .env("PYTHONPATH", root().join("python"))
        .args(["run", "--headless", "--change", change, "--out"])
        .arg(run)
        .arg("--")
        .arg(py)
        .args(args)
        .output()
        .unwrap()
}

#[test]
fn an_sb3_dqn_gives_a_row_per_episode_and_its_lr_change_reaches_the_optimizer() {
    let Some(py) = sb3_python() else { return };
    let dir = temp_dir("program-sb3");
    let run = dir.join("run");
    let out = headless(
        &run,
        "50:learning_rate=0.0005",
        &py,
        &[
            "examples/python/sb3_dqn_cartpole.py",
            "--timesteps",
            "3000",
            "--log-updates",
        ],
    );
    assert!(out.status.success(), "{}", stderr(&out));
    // SB3's monitor.csv: a JSON comment line, the header, then r,l,t per episode.
    let monitor = std::fs::read_to_string(run.join("monitor.csv")).unwrap();
    let sb3: Vec<(f64, u64)> = monitor
        .lines()
        .skip(2)
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            (f[0].parse().unwrap(), f[1].parse().unwrap())
        })
        .collect();
    let metrics = std::fs::read_to_string(run.join("metrics.csv")).unwrap();
    let ours: Vec<(f64, u64)> = metrics
        .lines()
        .skip(1)
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            (f[2].parse().unwrap(), f[5].parse::<f64>().unwrap() as u64)
        })
        .collect();
    assert!(sb3.len() > 50, "{}", sb3.len());
    assert_eq!(
        ours, sb3,
        "one row per SB3 episode, with its return and length"
    );
    // The change: applied at the end of episode 50, at a step the callback names; every
    // update from then on uses it, every one before used SB3's own rate.
    let events = std::fs::read_to_string(run.join("events.csv")).unwrap();
    assert!(
        events
            .lines()
            .any(|l| l.starts_with("50,") && l.contains(",set,learning_rate,0.001,0.0005,")),
        "{events}"
    );
    let log = std::fs::read_to_string(run.join("program.log")).unwrap();
    let at: u64 = log
        .lines()
        .find_map(|l| l.strip_prefix("rltui: learning_rate 0.001 -> 0.0005 at step "))
        .expect("the callback applied the change")
        .trim()
        .parse()
        .unwrap();
    let updates: Vec<(u64, f64)> = log
        .lines()
        .filter_map(|l| {
            let rest = l.strip_prefix("update at step ")?;
            let (step, lr) = rest.split_once(": lr ")?;
            Some((step.parse().ok()?, lr.parse().ok()?))
        })
        .collect();
    assert!(
        updates.iter().any(|(s, _)| *s < at) && updates.iter().any(|(s, _)| *s >= at),
        "{updates:?}"
    );
    for (step, lr) in &updates {
        let want = if *step >= at { 0.0005 } else { 0.001 };
        assert_eq!(*lr, want, "the update at step {step} (change at {at})");
    }
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(run.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["program"]["params"]["learning_rate"], 0.0005);
    assert_eq!(s["env"], "CartPole-v1");
    assert_whole(&run);
}

#[test]
fn the_cleanrl_style_dqn_reports_its_episodes_and_takes_a_learning_rate_change() {
    let Some(py) = sb3_python() else { return };
    let dir = temp_dir("program-cleanrl");
    let run = dir.join("run");
    let out = headless(
        &run,
        "30:learning_rate=0.0001",
        &py,
        &[
            "examples/python/cleanrl_dqn.py",
            "--total-timesteps",
            "3000",
            "--learning-starts",
            "500",
        ],
    );
    assert!(out.status.success(), "{}", stderr(&out));
    let events = std::fs::read_to_string(run.join("events.csv")).unwrap();
    assert!(
        events
            .lines()
            .any(|l| l.starts_with("30,") && l.contains(",set,learning_rate,0.00025,0.0001,")),
        "{events}"
    );
    let log = std::fs::read_to_string(run.join("program.log")).unwrap();
    assert!(log.contains("learning_rate: 0.00025 -> 0.0001"), "{log}");
    let metrics = std::fs::read_to_string(run.join("metrics.csv")).unwrap();
    let rows = metrics.lines().count() - 1;
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(run.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["episodes"], rows as u64);
    assert!(rows > 30, "{rows}");
    assert_whole(&run);
}
