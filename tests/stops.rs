//! Every long stretch of work notices a stop: SIGTERM sent at a random moment of an endless
//! episode (of a table, an RBF model, a DQN), of a planner that cannot converge, or of a
//! periodic evaluation, ends the run within about a second, with exit 143 and the folder
//! whole. (The final evaluation's and a sweep's are in `faults.rs` and `ownership.rs`.)

mod common;

use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use common::{assert_whole, jitter, stderr, temp_dir};

/// The goal of MountainCar out of reach and no time limit to speak of: one episode runs
/// for as long as anyone waits.
const ENDLESS: [&str; 4] = [
    "--set",
    "env.kwargs.goal_velocity=1000",
    "--set",
    "env.max_episode_steps=4000000000",
];

/// Starts `args`, waits until `started` says the stretch is under way (then a random
/// moment more), sends SIGTERM and gives the seconds to exit.
fn stop_once(name: &str, try_: usize, args: &[&str], ready: &str) -> f64 {
    let run = temp_dir(&format!("stop-{name}-{try_}")).join("run");
    let child = Command::new(env!("CARGO_BIN_EXE_rltui"))
        .args(["--headless"])
        .args(args)
        .args(["--out", run.to_str().unwrap()])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let pid = child.id();
    let started = Instant::now();
    while !run.join(ready).exists() && started.elapsed() < Duration::from_secs(60) {
        std::thread::sleep(Duration::from_millis(20));
    }
    std::thread::sleep(Duration::from_secs_f64(0.1 + 1.4 * jitter()));
    let signalled = Instant::now();
    let _ = Command::new("kill")
        .args(["-TERM", &pid.to_string()])
        .output();
    // Waited for with a limit: a stop that is not heard fails here instead of hanging.
    let waiter = std::thread::spawn(move || child.wait_with_output().unwrap());
    while !waiter.is_finished() && signalled.elapsed() < Duration::from_secs(60) {
        std::thread::sleep(Duration::from_millis(5));
    }
    let took = signalled.elapsed().as_secs_f64();
    if !waiter.is_finished() {
        let _ = Command::new("kill")
            .args(["-KILL", &pid.to_string()])
            .output();
        panic!("{name}: still running 60 s after SIGTERM");
    }
    let out = waiter.join().unwrap();
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(143), "{name}: {err}");
    assert!(err.contains("stopped by SIGTERM"), "{name}: {err}");
    assert_whole(&run);
    assert!(run.join("summary.json").exists(), "{name}: no summary");
    took
}

#[test]
fn sigterm_at_random_moments_of_every_long_stretch_ends_the_run_promptly() {
    let stretches: Vec<(&str, Vec<&str>, &str)> = vec![
        (
            "table-episode",
            [&["--preset", "mountaincar_q"][..], &ENDLESS].concat(),
            "metrics.csv",
        ),
        (
            "rbf-episode",
            [&["--preset", "mountaincar_rbf_q"][..], &ENDLESS].concat(),
            "metrics.csv",
        ),
        (
            "dqn-episode",
            [&["--preset", "mountaincar_dqn"][..], &ENDLESS].concat(),
            "metrics.csv",
        ),
        (
            "planning",
            vec![
                "--preset",
                "taxi_q",
                "--set",
                "agent.kind=policy_iteration",
                "--set",
                "agent.gamma=1",
                "--set",
                "agent.theta=1e-300",
                "--set",
                "agent.max_iterations=1000000000000",
            ],
            "metrics.csv",
        ),
        (
            "periodic-eval",
            vec![
                "--preset",
                "taxi_q",
                "--set",
                "eval.every=1",
                "--set",
                "eval.periodic_episodes=1000000000000",
            ],
            "metrics.csv",
        ),
    ];
    let mut report = Vec::new();
    for (name, args, ready) in &stretches {
        let longest = (0..4)
            .map(|i| stop_once(name, i, args, ready))
            .fold(0f64, f64::max);
        report.push(format!("{name} {longest:.3} s"));
        assert!(longest < 5.0, "{name}: {longest:.1} s from SIGTERM to exit");
    }
    eprintln!("longest SIGTERM to exit: {}", report.join(", "));
}
