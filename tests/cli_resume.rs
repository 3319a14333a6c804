//! Checkpoints and resume through the real binary: a run stopped (once by SIGKILL in the
//! middle of training) and resumed gives the uninterrupted run's files; a kill during a save
//! never leaves a file that does not load.

mod common;

use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use common::{metrics_but_wall, rltui, stderr, temp_dir};

fn spawn(args: &[&str]) -> Child {
    Command::new(env!("CARGO_BIN_EXE_rltui"))
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start rltui")
}

/// `rltui train --headless --resume DIR` with `extra` (`--episodes N`, `--steps N`).
fn resume(dir: &Path, extra: &[&str]) -> std::process::Output {
    let mut args = vec!["train", "--headless", "--resume", dir.to_str().unwrap()];
    args.extend_from_slice(extra);
    rltui(&args)
}

fn checkpoint_episodes(dir: &Path) -> Option<u64> {
    let text = std::fs::read_to_string(dir.join("checkpoint.json")).ok()?;
    let v: serde_json::Value = serde_json::from_str(&text).ok()?;
    v["episodes"].as_u64()
}

/// Waits until `dir` holds a checkpoint past episode 0 and kills the run there, while it is
/// still training. Returns the checkpoint's episode.
fn kill_after_first_checkpoint(mut child: Child, dir: &Path) -> u64 {
    let deadline = Instant::now() + Duration::from_secs(120);
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            panic!("the run ended ({status}) before it could be killed mid-training");
        }
        if checkpoint_episodes(dir).is_some_and(|e| e > 0) {
            child.kill().unwrap(); // SIGKILL
            child.wait().unwrap();
            break;
        }
        assert!(Instant::now() < deadline, "no checkpoint appeared");
        std::thread::sleep(Duration::from_millis(1));
    }
    assert!(
        !dir.join("summary.json").exists(),
        "the run had finished when it was killed"
    );
    checkpoint_episodes(dir).unwrap()
}

#[test]
fn a_run_killed_and_stopped_then_resumed_matches_the_uninterrupted_one() {
    let dir = temp_dir("resume-matches");
    // Long enough that a kill lands in the middle, in a debug build or a release one.
    let (preset, budget) = ("frozenlake_q", "200000");
    let every = "train.checkpoint_every=2000";
    let args = |out: &Path| -> Vec<String> {
        let out = out.to_str().unwrap();
        [
            "train",
            "--headless",
            "--preset",
            preset,
            "--episodes",
            budget,
            "--set",
            every,
            "--out",
            out,
        ]
        .map(String::from)
        .to_vec()
    };
    let straight = dir.join("straight");
    let out = rltui(
        &args(&straight)
            .iter()
            .map(String::as_str)
            .collect::<Vec<_>>(),
    );
    assert!(out.status.success(), "{}", stderr(&out));

    let parts = dir.join("parts");
    let child = spawn(&args(&parts).iter().map(String::as_str).collect::<Vec<_>>());
    let killed_at = kill_after_first_checkpoint(child, &parts);
    // Second interruption: resume to a point short of the budget, which ends there cleanly.
    let halfway = killed_at + (200_000 - killed_at) / 2;
    let out = resume(&parts, &["--episodes", &halfway.to_string()]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert_eq!(checkpoint_episodes(&parts), Some(halfway));
    let out = resume(&parts, &["--episodes", budget]);
    assert!(out.status.success(), "{}", stderr(&out));

    assert_eq!(
        std::fs::read(straight.join("qtable.npy")).unwrap(),
        std::fs::read(parts.join("qtable.npy")).unwrap(),
        "qtable.npy differs"
    );
    let (a, b) = (metrics_but_wall(&straight), metrics_but_wall(&parts));
    assert_eq!(a.len(), b.len());
    for (i, (x, y)) in a.iter().zip(&b).enumerate() {
        assert_eq!(x, y, "metrics.csv line {}", i + 1);
    }
    println!(
        "killed at episode {killed_at}, stopped at {halfway}, resumed to {budget}: \
         qtable.npy and {} metrics rows identical",
        a.len() - 1
    );
}

fn modified(path: &Path) -> Option<std::time::SystemTime> {
    std::fs::metadata(path).and_then(|m| m.modified()).ok()
}

/// Waits for `path` to be replaced (its modification time to move past `since`).
fn wait_for_new(path: &Path, since: Option<std::time::SystemTime>, child: &mut Child) {
    let deadline = Instant::now() + Duration::from_secs(120);
    while modified(path) == since || modified(path).is_none() {
        if let Some(status) = child.try_wait().unwrap() {
            panic!("the run ended ({status}) while a checkpoint was awaited");
        }
        assert!(Instant::now() < deadline, "no new checkpoint");
        std::thread::sleep(Duration::from_millis(2));
    }
}

#[test]
fn a_kill_during_a_save_leaves_files_that_load() {
    let dir = temp_dir("resume-kill-during-save");
    // A big table (30^4 x 2 = 1.6 M values) checkpointed every episode: nearly all of the
    // run's time goes into writing it, so kills spread over one write cycle land inside it.
    let run = dir.join("run");
    let ckp = run.join("checkpoint.json");
    let mut child = spawn(&[
        "train",
        "--headless",
        "--preset",
        "cartpole_q",
        "--set",
        "discretize.bins=30",
        "--set",
        "train.checkpoint_every=1",
        "--episodes",
        "100000",
        "--out",
        run.to_str().unwrap(),
    ]);
    // Measure one write cycle.
    wait_for_new(&ckp, None, &mut child);
    let first = modified(&ckp);
    let t0 = Instant::now();
    wait_for_new(&ckp, first, &mut child);
    let cycle = t0.elapsed();
    let rounds = 10;
    let mut kills = 0;
    for round in 0..rounds {
        if round > 0 {
            child = spawn(&["train", "--headless", "--resume", run.to_str().unwrap()]);
        }
        let before = modified(&ckp);
        wait_for_new(&ckp, before, &mut child);
        // From just after one write completed, through the next one.
        std::thread::sleep(cycle.mul_f64(round as f64 / rounds as f64));
        if child.try_wait().unwrap().is_none() {
            child.kill().unwrap(); // SIGKILL
            kills += 1;
        }
        child.wait().unwrap();
        let text = std::fs::read_to_string(&ckp).expect("a checkpoint after the kill");
        let v: serde_json::Value =
            serde_json::from_str(&text).expect("a checkpoint that parses after a kill");
        assert_eq!(v["format"], 1, "round {round}");
    }
    assert_eq!(kills, rounds, "some runs ended before their kill");
    // The run still resumes from what the kills left, and its table loads.
    let more = (checkpoint_episodes(&run).unwrap() + 2).to_string();
    let out = resume(&run, &["--episodes", &more]);
    assert!(out.status.success(), "{}", stderr(&out));
    let leftovers: Vec<String> = std::fs::read_dir(&run)
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().to_string())
        .filter(|n| n.contains(".tmp-"))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
    let out = rltui(&[
        "eval",
        "--preset",
        "cartpole_q",
        "--set",
        "discretize.bins=30",
        "--load",
        run.join("qtable.npy").to_str().unwrap(),
        "--episodes",
        "3",
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    println!(
        "{kills} kills spread over a {:.0} ms write cycle; every checkpoint left loads",
        cycle.as_secs_f64() * 1e3
    );
}

#[test]
fn a_step_budget_stopped_inside_an_episode_resumes_inside_it() {
    let dir = temp_dir("resume-mid-episode");
    let straight = dir.join("straight");
    let parts = dir.join("parts");
    let train = |out: &Path, steps: &str| {
        rltui(&[
            "train",
            "--headless",
            "--preset",
            "maze_q",
            "--set",
            &format!("train.steps={steps}"),
            "--out",
            out.to_str().unwrap(),
        ])
    };
    assert!(train(&straight, "30000").status.success());
    // 1234 steps ends in the middle of an episode: the checkpoint holds it, env state and all.
    assert!(train(&parts, "1234").status.success());
    let ckp: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(parts.join("checkpoint.json")).unwrap())
            .unwrap();
    assert!(ckp["episode"].is_object(), "{}", ckp["episode"]);
    for steps in ["20001", "30000"] {
        let out = resume(&parts, &["--steps", steps]);
        assert!(out.status.success(), "{}", stderr(&out));
    }
    assert_eq!(
        std::fs::read(straight.join("qtable.npy")).unwrap(),
        std::fs::read(parts.join("qtable.npy")).unwrap()
    );
    assert_eq!(metrics_but_wall(&straight), metrics_but_wall(&parts));
}
