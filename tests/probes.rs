//! The third round of hostile probes (issue 32), each through the real binary: a sweep resumed
//! after a stop in a run's final test trains no step past its budget, a single run stopped there
//! resumes into its test, a checkpoint's counts past any run's are refused, config files that
//! are devices, pipes or huge are refused at once, messages name the command they are about,
//! a symlinked lock says what it is, numbers out of reach are named, crafted `.npy` headers are
//! refused, and the TensorBoard file and metrics.csv of a killed run end at the same row.

mod common;

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use common::{refused, rltui, rltui_detached, stderr, temp_dir, trained_run};

/// Waits until `path` exists (what a child writes at a known moment).
fn wait_for_file(path: &Path, secs: u64) {
    let start = Instant::now();
    while !path.exists() {
        assert!(
            start.elapsed() < Duration::from_secs(secs),
            "no {}",
            path.display()
        );
        std::thread::sleep(Duration::from_millis(10));
    }
}

fn bytes_of(path: &Path) -> Vec<u8> {
    std::fs::read(path).unwrap()
}

/// rltui with `args`, its stderr dropped, left running.
fn spawn(args: &[&str]) -> std::process::Child {
    Command::new(env!("CARGO_BIN_EXE_rltui"))
        .args(args)
        .stderr(Stdio::null())
        .spawn()
        .unwrap()
}

/// Waits for `checkpoint` (written when training ends, just before the final test), then
/// stops the child with SIGTERM there, in its final test.
fn stop_in_final_test(mut child: std::process::Child, checkpoint: &Path) {
    wait_for_file(checkpoint, 60);
    unsafe { libc::kill(child.id() as i32, libc::SIGTERM) };
    assert_eq!(child.wait().unwrap().code(), Some(143));
}

#[test]
fn a_sweep_stopped_in_a_final_test_resumes_to_its_budget_and_no_step_past_it() {
    let dir = temp_dir("probe-sweep-final-test");
    let sweep = dir.join("s");
    let child = spawn(&[
        "sweep",
        "--preset",
        "maze_q",
        "--vary",
        "agent.alpha=0.1",
        "--seeds",
        "1",
        "--set",
        "eval.episodes=5000000",
        "--jobs",
        "1",
        "--headless",
        "--out",
        sweep.to_str().unwrap(),
    ]);
    let run = sweep.join("runs/0000-alpha=0.1-s0");
    stop_in_final_test(child, &run.join("checkpoint.json"));
    let table = bytes_of(&run.join("qtable.npy"));
    let out = rltui(&["sweep", "--resume", sweep.to_str().unwrap(), "--headless"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let csv = std::fs::read_to_string(sweep.join("sweep.csv")).unwrap();
    let row: Vec<&str> = csv.lines().nth(1).unwrap().split(',').collect();
    assert_eq!(row[4], "30000", "the step budget, not one past it: {csv}");
    assert_eq!(
        bytes_of(&run.join("qtable.npy")),
        table,
        "the table is untouched"
    );
    let events = std::fs::read_to_string(run.join("events.csv")).unwrap();
    assert!(events.contains("202,30000,resume"), "{events}");
    assert!(events.contains("202,30000,finish"), "{events}");
    assert!(!events.contains("30001"), "{events}");
}

#[test]
fn a_run_stopped_in_its_final_test_resumes_into_that_test() {
    let dir = temp_dir("probe-run-final-test");
    let run = dir.join("m3");
    let child = spawn(&[
        "--preset",
        "maze_q",
        "--set",
        "eval.episodes=5000000",
        "--headless",
        "--out",
        run.to_str().unwrap(),
    ]);
    stop_in_final_test(child, &run.join("checkpoint.json"));
    let out = rltui(&["--resume", run.to_str().unwrap(), "--headless"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(run.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["steps"], 30000, "{s}");
    assert_eq!(s["eval"]["episodes"], 5_000_000, "{s}");
    assert!(s["eval"].get("stopped").is_none(), "{s}");
    // Finished now: a resume says so.
    refused(
        &["--resume", run.to_str().unwrap(), "--headless"],
        &["finished its budget of 30000 steps", "--steps above 30000"],
    );
}

#[test]
fn a_checkpoints_counts_past_any_run_are_refused() {
    let dir = temp_dir("probe-wrap");
    let run = dir.join("c");
    trained_run(&run, "frozenlake_q", 300, &[]);
    let path = run.join("checkpoint.json");
    let text = std::fs::read_to_string(&path).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    for steps in [u64::MAX - 1000, 1u64 << 63] {
        v["steps"] = steps.into();
        std::fs::write(&path, serde_json::to_string(&v).unwrap()).unwrap();
        refused(
            &[
                "--resume",
                run.to_str().unwrap(),
                "--headless",
                "--episodes",
                "4000",
            ],
            &["`steps`", "more than a run can reach"],
        );
    }
}

#[test]
fn config_files_that_are_devices_pipes_or_huge_are_refused_at_once() {
    let dir = temp_dir("probe-config");
    refused(
        &["--config", "/dev/zero", "--headless"],
        &["not a regular file"],
    );
    let fifo = dir.join("fifo.toml");
    let c = std::ffi::CString::new(fifo.to_str().unwrap()).unwrap();
    assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o600) }, 0);
    let mut child = Command::new(env!("CARGO_BIN_EXE_rltui"))
        .args(["--config", fifo.to_str().unwrap(), "--headless"])
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let start = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        if start.elapsed() > Duration::from_secs(30) {
            let _ = child.kill();
            panic!("--config of a FIFO blocked");
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    assert_eq!(status.code(), Some(2));
    let huge = dir.join("huge.toml");
    std::fs::write(&huge, "# padding\n".repeat(200_000)).unwrap();
    refused(
        &["--config", huge.to_str().unwrap(), "--headless"],
        &["larger than any config"],
    );
}

#[test]
fn messages_name_the_command_they_are_about() {
    let dir = temp_dir("probe-messages");
    // watch has no --headless: without a terminal it points at `rltui plot`.
    let out = rltui_detached(&["watch", dir.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    let err = stderr(&out);
    assert!(
        err.contains("rltui plot") && !err.contains("--headless"),
        "{err}"
    );
    refused(
        &[
            "sweep",
            "--resume",
            dir.join("nonexistent").to_str().unwrap(),
        ],
        &["sweep folder", "sweep.toml"],
    );
    // A symbolic link where the lock goes.
    let linked = dir.join("linked");
    std::fs::create_dir_all(&linked).unwrap();
    std::os::unix::fs::symlink(linked.join(".rltui.lock"), linked.join(".rltui.lock")).unwrap();
    refused(
        &[
            "--preset",
            "frozenlake_q",
            "--headless",
            "--episodes",
            "5",
            "--out",
            linked.to_str().unwrap(),
        ],
        &["is a symbolic link", "remove the link"],
    );
    // Numbers out of reach are named as numbers.
    refused(
        &[
            "--preset",
            "cartpole_q",
            "--set",
            "train.steps=18446744073709551615",
            "--headless",
        ],
        &["beyond the largest whole number", "9223372036854775807"],
    );
    refused(
        &[
            "--preset",
            "cartpole_q",
            "--set",
            "agent.alpha=1e-320",
            "--headless",
        ],
        &["`agent.alpha` is 1e-320", "outside (0, 1]"],
    );
    refused(
        &[
            "--preset",
            "cartpole_q",
            "--set",
            "eval.epsilon=1e-310",
            "--headless",
        ],
        &["too small to compute with"],
    );
}

#[test]
fn a_figure_folder_of_another_figure_is_named_as_such() {
    let dir = temp_dir("probe-figures");
    let out = rltui(&[
        "figure",
        "r004_epsilon",
        "--quick",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    // The figure's heading line comes first; the refusal is the last line, exit code 2.
    let out = rltui(&[
        "figure",
        "r004_alpha",
        "--quick",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(2));
    let err = stderr(&out);
    let last = err.trim_end().lines().last().unwrap_or_default();
    assert!(
        last.contains("holds the runs of `figure-r004_epsilon`")
            && last.contains("not of this figure"),
        "{err}"
    );
}

/// An `.npy` header numpy reads one way and a first-match reader another, and a shape with
/// empty dimensions: refused, not read.
#[test]
fn crafted_npy_headers_are_refused() {
    let dir = temp_dir("probe-npy");
    let npy = |name: &str, header: &str| {
        let mut h = header.to_string();
        while !(10 + h.len() + 1).is_multiple_of(64) {
            h.push(' ');
        }
        h.push('\n');
        let mut b = b"\x93NUMPY\x01\x00".to_vec();
        b.extend_from_slice(&(h.len() as u16).to_le_bytes());
        b.extend_from_slice(h.as_bytes());
        b.extend_from_slice(&vec![0u8; 8 * 500 * 6]);
        let path = dir.join(name);
        std::fs::write(&path, b).unwrap();
        path
    };
    let good = npy(
        "good.npy",
        "{'descr': '<f8', 'fortran_order': False, 'shape': (500, 6), }",
    );
    let out = rltui(&[
        "eval",
        "--preset",
        "taxi_q",
        "--load",
        good.to_str().unwrap(),
        "--episodes",
        "2",
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let twice = npy(
        "twice.npy",
        "{'descr': '<i8', 'descr': '<f8', 'fortran_order': False, 'shape': (500, 6), }",
    );
    refused(
        &[
            "eval",
            "--preset",
            "taxi_q",
            "--load",
            twice.to_str().unwrap(),
        ],
        &["'descr' twice"],
    );
    let commas = npy(
        "commas.npy",
        "{'descr': '<f8', 'fortran_order': False, 'shape': (500, 6,,), }",
    );
    refused(
        &[
            "eval",
            "--preset",
            "taxi_q",
            "--load",
            commas.to_str().unwrap(),
        ],
        &["shape is malformed"],
    );
}

/// `kill -9` of a run writing a TensorBoard file: the event file and metrics.csv end at the
/// same row (they reach the disk together).
#[test]
fn a_killed_runs_event_file_and_metrics_end_at_the_same_row() {
    let dir = temp_dir("probe-tb-agree");
    for wait_ms in [300u64, 1500] {
        let run = dir.join(format!("run{wait_ms}"));
        let mut child = spawn(&[
            "--preset",
            "cartpole_q",
            "--episodes",
            "200000000",
            "--set",
            "output.metrics_every=50",
            "--tensorboard",
            "--headless",
            "--out",
            run.to_str().unwrap(),
        ]);
        wait_for_file(&run.join("metrics.csv"), 30);
        std::thread::sleep(Duration::from_millis(wait_ms));
        child.kill().unwrap();
        child.wait().unwrap();
        let metrics = std::fs::read_to_string(run.join("metrics.csv")).unwrap();
        let rows = metrics.lines().count() - 1;
        let tb_dir = run.join("tb");
        let file = std::fs::read_dir(&tb_dir)
            .unwrap()
            .flatten()
            .next()
            .expect("an event file")
            .path();
        let bytes = std::fs::read(&file).unwrap();
        let (records, _, _) = rltui::io::tfrecord::read_records(&bytes, 0);
        let row_events = records
            .iter()
            .filter_map(|r| rltui::io::tf_event::decode(r))
            .filter(|e| {
                e.values
                    .iter()
                    .any(|(tag, _)| tag == "charts/episodic_return")
            })
            .count();
        assert_eq!(
            row_events, rows,
            "killed after {wait_ms} ms: the event file has {row_events} rows, metrics.csv {rows}"
        );
    }
}
