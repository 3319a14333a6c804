//! What the command line says to a newcomer (issue 31), through the real binary: a usage error
//! names what is missing and the subcommand's own help, a key without its section is named
//! whole, a missing folder is called missing, a sweep folder given to `--resume` points at
//! `sweep --resume`, seeds alone are a study, a stopped test is not a result, `eval` answers on
//! stdout, a run folder's own config.toml runs again into a new folder, and a quick figure says
//! it is quick.

mod common;

use std::time::{Duration, Instant};

use common::{refused, rltui, stderr, stdout, temp_dir, trained_run};

#[test]
fn a_usage_error_names_what_is_missing_and_the_subcommands_help() {
    for (args, missing, help) in [
        (&["plot", "runs/x"][..], "--out <FILE>", "rltui plot --help"),
        (&["eval"][..], "--load <RUN_OR_FILE>", "rltui eval --help"),
        (
            &["export", "t.npy"][..],
            "--to <FORMAT>",
            "rltui export --help",
        ),
        (&["watch"][..], "<DIRS>...", "rltui watch --help"),
        (&["figure"][..], "<NAME>", "rltui figure --help"),
        (
            &["sweep", "merge"][..],
            "--out <DIR>",
            "rltui sweep merge --help",
        ),
    ] {
        refused(
            args,
            &["required arguments were not provided: ", missing, help],
        );
    }
    // A mistyped flag keeps clap's suggestion and the top-level help.
    refused(&["--presett", "x"], &["--preset", "rltui --help"]);
}

#[test]
fn messages_point_at_the_fix() {
    refused(
        &["--preset", "taxi_q", "--set", "alpha=0.2", "--headless"],
        &["unknown key `alpha`", "did you mean `agent.alpha`"],
    );
    let dir = temp_dir("messages");
    let nope = dir.join("nope");
    refused(
        &["eval", "--load", nope.to_str().unwrap()],
        &["does not exist", "give a run folder"],
    );
    let sweep = dir.join("sweep");
    let out = rltui(&[
        "sweep",
        "--preset",
        "maze_alpha",
        "--seeds",
        "1",
        "--set",
        "train.steps=200",
        "--jobs",
        "2",
        "--headless",
        "--out",
        sweep.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    refused(
        &["--resume", sweep.to_str().unwrap(), "--headless"],
        &["is a sweep folder", "rltui sweep --resume"],
    );
    // Seeds alone are a study: one setting over two seeds runs.
    let seeds = dir.join("seeds");
    let out = rltui(&[
        "sweep",
        "--preset",
        "mountaincar_q",
        "--seeds",
        "2",
        "--episodes",
        "20",
        "--headless",
        "--out",
        seeds.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let csv = std::fs::read_to_string(seeds.join("sweep.csv")).unwrap();
    assert_eq!(csv.lines().count(), 3, "{csv}");
    assert!(stderr(&out).contains("one setting"), "{}", stderr(&out));
    // One seed and nothing varied is still nothing to study.
    refused(
        &[
            "sweep",
            "--preset",
            "mountaincar_q",
            "--out",
            dir.join("none").to_str().unwrap(),
        ],
        &["nothing to vary", "--seeds N"],
    );
}

#[test]
fn eval_answers_on_stdout_and_takes_a_run_folder() {
    let dir = temp_dir("eval-stdout");
    let run = dir.join("run");
    trained_run(&run, "taxi_q", 500, &[]);
    let out = rltui(&["eval", "--load", run.to_str().unwrap(), "--episodes", "5"]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(
        stdout(&out).contains("5 episodes, mean return"),
        "{}",
        stdout(&out)
    );
    let help = stdout(&rltui(&["eval", "--help"]));
    assert!(help.contains("a run folder"), "{help}");
}

#[test]
fn a_run_folders_own_config_runs_again_into_a_new_folder() {
    let dir = temp_dir("config-again");
    let run = dir.join("first");
    trained_run(&run, "frozenlake_q", 50, &[]);
    let before = std::fs::read_to_string(run.join("metrics.csv")).unwrap();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_rltui"))
        .args([
            "--config",
            "first/config.toml",
            "--headless",
            "--episodes",
            "50",
        ])
        .current_dir(&dir)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", stderr(&out));
    let said = stderr(&out);
    assert!(said.contains("runs/frozenlake_q-"), "a new folder: {said}");
    assert_eq!(
        std::fs::read_to_string(run.join("metrics.csv")).unwrap(),
        before,
        "the first run's folder is untouched"
    );
}

/// `q`, ctrl-c or SIGINT during the final test: the test says how far it got, and is no
/// result; summary.json has `stopped` and `planned`.
#[test]
fn a_stopped_test_says_it_is_not_a_result() {
    let dir = temp_dir("stopped-test");
    let run = dir.join("run");
    let child = std::process::Command::new(env!("CARGO_BIN_EXE_rltui"))
        .args([
            "--preset",
            "maze_q",
            "--set",
            "eval.episodes=50000000",
            "--headless",
            "--out",
            run.to_str().unwrap(),
        ])
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // The checkpoint before the final test is written when training ends.
    let start = Instant::now();
    while !run.join("checkpoint.json").exists() {
        assert!(start.elapsed() < Duration::from_secs(60), "no checkpoint");
        std::thread::sleep(Duration::from_millis(20));
    }
    std::thread::sleep(Duration::from_millis(300));
    unsafe { libc::kill(child.id() as i32, libc::SIGINT) };
    let out = child.wait_with_output().unwrap();
    let err = stderr(&out);
    assert!(err.contains("eval: test stopped after "), "{err}");
    assert!(err.contains("of 50000000 episodes: not a result"), "{err}");
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(run.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["eval"]["stopped"], true, "{s}");
    assert_eq!(s["eval"]["planned"], 50_000_000, "{s}");
}

#[test]
fn a_quick_figure_says_it_is_quick_and_counts_are_whole() {
    let dir = temp_dir("quick-figure");
    let out = rltui(&[
        "figure",
        "r004_epsilon",
        "--quick",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let md = std::fs::read_to_string(dir.join("r004_epsilon.md")).unwrap();
    assert!(md.contains("Quick settings (`--quick`)"), "{md}");
    // The episodes trained are counts: `83`, not `83.0`.
    let header: Vec<&str> = md
        .lines()
        .find(|l| l.contains("episodes trained"))
        .expect("an episodes column")
        .split('|')
        .map(str::trim)
        .collect();
    let col = header
        .iter()
        .position(|c| *c == "episodes trained")
        .unwrap();
    let rows: Vec<&str> = md.lines().filter(|l| l.starts_with("| agent.")).collect();
    assert!(!rows.is_empty(), "{md}");
    for row in rows {
        let cell = row.split('|').map(str::trim).nth(col).unwrap();
        assert!(
            cell.parse::<u64>().is_ok(),
            "`{cell}` is not a count: {row}"
        );
    }
}
