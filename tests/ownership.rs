//! A folder has one owner: a run, a resume or a sweep holds its folder's lock for as long as
//! it writes there, so two processes started together on one folder never mix their files,
//! and a sweep that a signal stops closes its runs and can be finished.

mod common;

use std::path::Path;
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

use common::{assert_whole, jitter, rltui, stderr, table_but_wall, temp_dir};

fn start(args: &[&str]) -> Child {
    Command::new(env!("CARGO_BIN_EXE_rltui"))
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("run rltui")
}

/// Two processes started together; their outputs in start order.
fn pair(a: &[&str], b: &[&str]) -> [Output; 2] {
    let (first, second) = (start(a), start(b));
    [first, second].map(|c| c.wait_with_output().expect("wait for rltui"))
}

/// Exactly one of the two ran (exit 0); the other was refused in one line naming why.
fn one_owner(outs: &[Output; 2], refusals: &[&str], what: &str) -> usize {
    let ok: Vec<usize> = (0..2).filter(|&i| outs[i].status.success()).collect();
    let says = |i: usize| stderr(&outs[i]);
    assert_eq!(
        ok.len(),
        1,
        "{what}: {} of 2 succeeded:\n{}\n---\n{}",
        ok.len(),
        says(0),
        says(1)
    );
    let other = 1 - ok[0];
    let err = says(other);
    assert_eq!(outs[other].status.code(), Some(2), "{what}: {err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{what}: {err}");
    assert!(
        refusals.iter().any(|r| err.contains(r)),
        "{what}: the refusal `{err}` names none of {refusals:?}"
    );
    ok[0]
}

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// One run's files, all of it: whole rows, and the summary, the checkpoint and the config of
/// one seed, with the episodes counted one way.
fn one_run(dir: &Path, seed: u64, episodes: u64, what: &str) {
    assert_whole(dir);
    let summary = json(&dir.join("summary.json"));
    assert_eq!(summary["seed"], seed, "{what}: summary");
    assert_eq!(summary["episodes"], episodes, "{what}: summary");
    let ckp = json(&dir.join("checkpoint.json"));
    assert_eq!(ckp["config"]["train"]["seed"], seed, "{what}: checkpoint");
    assert_eq!(ckp["episodes"], episodes, "{what}: checkpoint");
    let config = std::fs::read_to_string(dir.join("config.toml")).unwrap();
    assert!(
        config.contains(&format!("seed = {seed}")),
        "{what}: {config}"
    );
    let eps: Vec<u64> = rltui::io::read_metrics(&dir.join("metrics.csv"))
        .unwrap()
        .iter()
        .map(|r| r.episode)
        .collect();
    assert!(
        eps.windows(2).all(|w| w[0] < w[1]),
        "{what}: metrics.csv episodes go back"
    );
    assert_eq!(eps.last(), Some(&episodes), "{what}: metrics.csv");
    assert!(
        !dir.join(rltui::io::LOCK_FILE).exists(),
        "{what}: the lock is left"
    );
}

const IN_USE: &str = "in use by another rltui process";

#[test]
fn fifty_pairs_of_runs_started_together_on_one_folder_leave_it_to_one() {
    let root = temp_dir("own-train");
    for i in 0..50 {
        let dir = root.join(format!("cc{i}"));
        let d = dir.to_str().unwrap();
        let run = |seed: &'static str| {
            [
                "--headless",
                "--preset",
                "frozenlake_q",
                "--episodes",
                "3000",
                "--seed",
                seed,
                "--out",
                d,
            ]
        };
        let outs = pair(&run("1"), &run("2"));
        let won = one_owner(
            &outs,
            &[IN_USE, "already holds a run", "is not empty"],
            "train",
        );
        one_run(&dir, won as u64 + 1, 3000, &format!("train pair {i}"));
    }
}

#[test]
fn fifty_pairs_of_resumes_started_together_leave_one_of_them_training() {
    let root = temp_dir("own-resume");
    for i in 0..50 {
        let dir = root.join(format!("cc{i}"));
        let d = dir.to_str().unwrap();
        common::trained_run(&dir, "frozenlake_q", 1000, &["--seed", "3"]);
        let resume = ["--headless", "--resume", d, "--episodes", "3000"];
        let outs = pair(&resume, &resume);
        one_owner(
            &outs,
            &[IN_USE, "has trained 3000 episodes already"],
            "resume",
        );
        one_run(&dir, 3, 3000, &format!("resume pair {i}"));
    }
}

#[test]
fn fifty_pairs_of_sweeps_started_together_leave_the_folder_to_one() {
    let root = temp_dir("own-sweep");
    for i in 0..50 {
        let dir = root.join(format!("sw{i}"));
        let d = dir.to_str().unwrap();
        let sweep = [
            "sweep",
            "--headless",
            "--preset",
            "frozenlake_q",
            "--vary",
            "agent.alpha=0.1,0.2",
            "--episodes",
            "300",
            "--out",
            d,
        ];
        let outs = pair(&sweep, &sweep);
        // The same sweep's command started after the other finished it (as a requeued job
        // is) finds it done and does nothing: that is its one line, exit 0.
        let idle = (0..2).find(|&i| {
            outs[i].status.success()
                && stderr(&outs[i]).contains("holds this sweep, finished already")
        });
        match idle {
            Some(i) => assert!(outs[1 - i].status.success(), "{}", stderr(&outs[1 - i])),
            None => {
                one_owner(
                    &outs,
                    &[IN_USE, "already holds a sweep", "is not empty"],
                    "sweep",
                );
            }
        }
        let table = std::fs::read_to_string(dir.join("sweep.csv")).unwrap();
        assert_eq!(table.lines().count(), 3, "sweep pair {i}: {table}");
        for run in std::fs::read_dir(dir.join("runs")).unwrap() {
            let run = run.unwrap().path();
            let seed = json(&run.join("summary.json"))["seed"].as_u64().unwrap();
            one_run(&run, seed, 300, &format!("sweep pair {i}"));
        }
        assert!(!dir.join(rltui::io::LOCK_FILE).exists());
    }
}

/// A lock whose owner died (`kill -9` leaves the file, the kernel lets go of it) is taken
/// over without a word.
#[test]
fn a_lock_left_by_a_killed_run_is_stale_and_taken_over() {
    let dir = temp_dir("own-stale").join("run");
    let d = dir.to_str().unwrap();
    let mut child = start(&[
        "--headless",
        "--preset",
        "taxi_q",
        "--episodes",
        "1000000000",
        "--set",
        "train.checkpoint_every=100000",
        "--out",
        d,
    ]);
    let started = Instant::now();
    while !dir.join("checkpoint.json").exists() && started.elapsed() < Duration::from_secs(60) {
        std::thread::sleep(Duration::from_millis(50));
    }
    assert!(
        dir.join(rltui::io::LOCK_FILE).exists(),
        "a running run holds its lock"
    );
    let busy = rltui(&["--headless", "--resume", d, "--episodes", "2000000000"]);
    let err = stderr(&busy);
    assert_eq!(busy.status.code(), Some(2), "{err}");
    assert!(
        err.contains(IN_USE) && err.contains(&format!("pid {}", child.id())),
        "{err}"
    );
    child.kill().unwrap();
    child.wait().unwrap();
    assert!(
        dir.join(rltui::io::LOCK_FILE).exists(),
        "kill -9 leaves the file"
    );
    let done = json(&dir.join("checkpoint.json"))["episodes"]
        .as_u64()
        .unwrap();
    let more = (done + 1000).to_string();
    let out = rltui(&["--headless", "--resume", d, "--episodes", &more]);
    let err = stderr(&out);
    assert!(out.status.success(), "{err}");
    assert!(!dir.join(rltui::io::LOCK_FILE).exists());
    assert!(!err.contains(IN_USE), "{err}");
}

/// SIGTERM at a random moment of a sweep: it closes every run in progress (each with its
/// checkpoint and a summary that says it was stopped), writes no table, says how to finish
/// it and exits 143; `rltui sweep --resume`, or the same command again (a requeued cluster
/// job), then finishes it with the same table an uninterrupted sweep gives.
#[test]
fn a_sweep_stopped_at_random_moments_closes_and_resumes_to_the_same_table() {
    let root = temp_dir("own-sweep-stop");
    let sweep = |out: &str| -> Vec<String> {
        [
            "sweep",
            "--headless",
            "--preset",
            "frozenlake_q",
            "--vary",
            "agent.alpha=0.1,0.2",
            "--seeds",
            "3",
            "--episodes",
            "200000",
            "--jobs",
            "2",
            "--out",
            out,
        ]
        .map(String::from)
        .to_vec()
    };
    let whole = root.join("whole");
    let out = Command::new(env!("CARGO_BIN_EXE_rltui"))
        .args(sweep(whole.to_str().unwrap()))
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", stderr(&out));
    let expected = table_but_wall(&whole);
    let mut longest = 0f64;
    for i in 0..6 {
        let dir = root.join(format!("stopped{i}"));
        let d = dir.to_str().unwrap();
        let args = sweep(d);
        let child = start(&args.iter().map(String::as_str).collect::<Vec<_>>());
        std::thread::sleep(Duration::from_secs_f64(0.2 + 1.5 * jitter()));
        let signalled = Instant::now();
        let _ = Command::new("kill")
            .args(["-TERM", &child.id().to_string()])
            .output();
        let out = child.wait_with_output().unwrap();
        longest = longest.max(signalled.elapsed().as_secs_f64());
        let err = stderr(&out);
        if out.status.success() {
            // The signal came after the last run: the sweep is simply done.
            assert_eq!(table_but_wall(&dir), expected);
            continue;
        }
        assert_eq!(out.status.code(), Some(143), "{err}");
        let last = err.trim_end().lines().last().unwrap();
        assert!(
            last.contains("stopped by SIGTERM") && last.contains("sweep --resume"),
            "{err}"
        );
        assert!(
            !dir.join("sweep.csv").exists(),
            "an unfinished sweep has no table"
        );
        for run in std::fs::read_dir(dir.join("runs")).unwrap() {
            let run = run.unwrap().path();
            assert_whole(&run);
            assert!(run.join("checkpoint.json").exists(), "{}", run.display());
        }
        if i % 2 == 1 {
            // The same command again, as a requeued cluster job runs it: it finds its own
            // unfinished sweep in --out and goes on; once more, it has nothing to do.
            let argv: Vec<&str> = args.iter().map(String::as_str).collect();
            let requeued = rltui(&argv);
            assert!(requeued.status.success(), "{}", stderr(&requeued));
            assert!(
                stderr(&requeued).contains("holds this sweep, unfinished"),
                "{}",
                stderr(&requeued)
            );
            assert_eq!(table_but_wall(&dir), expected, "try {i}");
            let again = rltui(&argv);
            assert!(again.status.success(), "{}", stderr(&again));
            assert!(
                stderr(&again).contains("finished already"),
                "{}",
                stderr(&again)
            );
            // Another sweep into the same folder is still refused.
            let mut other = argv.clone();
            let seeds = other.iter().position(|a| *a == "--seeds").unwrap();
            other[seeds + 1] = "2";
            let refused = rltui(&other);
            assert_eq!(refused.status.code(), Some(2), "{}", stderr(&refused));
            assert!(
                stderr(&refused).contains("already holds a sweep"),
                "{}",
                stderr(&refused)
            );
            continue;
        }
        let resumed = rltui(&["sweep", "--headless", "--resume", d]);
        assert!(resumed.status.success(), "{}", stderr(&resumed));
        assert_eq!(table_but_wall(&dir), expected, "try {i}");
        let again = rltui(&["sweep", "--headless", "--resume", d]);
        assert_eq!(again.status.code(), Some(2));
        assert!(
            stderr(&again).contains("finished sweep"),
            "{}",
            stderr(&again)
        );
    }
    eprintln!("longest SIGTERM to exit of a sweep: {longest:.3} s");
    assert!(longest < 30.0, "a sweep took {longest:.1} s to close");
}
