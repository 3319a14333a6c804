//! `rltui sweep`, `sweep merge` and `plot`, run as a user runs them.

mod common;

use std::path::Path;

use common::{rltui, stderr, stdout, temp_dir};

/// A small grid: two epsilons times two seeds of a short cartpole_q.
const GRID: &[&str] = &[
    "sweep",
    "--preset",
    "cartpole_q",
    "--vary",
    "agent.epsilon=0.1,0.5",
    "--vary",
    "agent.gamma=0.9,0.99",
    "--seeds",
    "2",
    "--episodes",
    "60",
    "--set",
    "eval.episodes=5",
];

fn sweep(extra: &[&str], out: &Path) -> serde_json::Value {
    let mut args: Vec<&str> = GRID.to_vec();
    args.extend_from_slice(extra);
    args.extend_from_slice(&["--out", out.to_str().unwrap(), "--json"]);
    let o = rltui(&args);
    assert!(o.status.success(), "{args:?}: {}", stderr(&o));
    serde_json::from_str(stdout(&o).trim()).expect("sweep JSON on stdout")
}

fn read(p: &Path) -> String {
    std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

#[test]
fn a_sweep_runs_its_grid_and_its_tables_do_not_depend_on_the_jobs() {
    let dir = temp_dir("sweep-jobs");
    let (one, two) = (dir.join("j1"), dir.join("j2"));
    let s = sweep(&["--jobs", "1"], &one);
    sweep(&["--jobs", "2"], &two);
    assert_eq!(s["runs"], 8);
    let points = s["points"].as_array().unwrap();
    assert_eq!(points.len(), 4);
    assert_eq!(points[0]["label"], "agent.epsilon=0.1, agent.gamma=0.9");
    assert_eq!(points[0]["seeds"], 2);
    assert!(points[0]["mean_eval_mean_return"].as_f64().unwrap() > 0.0);
    for f in ["sweep.csv", "sweep_summary.csv"] {
        assert_eq!(
            read(&one.join(f)),
            read(&two.join(f)),
            "{f} differs with --jobs"
        );
    }
    let table = read(&one.join("sweep.csv"));
    let lines: Vec<&str> = table.lines().collect();
    assert_eq!(lines.len(), 9, "{table}");
    assert!(
        lines[0].starts_with("index,agent.epsilon,agent.gamma,seed,"),
        "{}",
        lines[0]
    );
    // Every row names its run folder, relative to the sweep folder, and that run is whole.
    for line in &lines[1..] {
        let run = line.rsplit(',').next().unwrap();
        assert!(run.starts_with("runs/"), "{line}");
        let summary: serde_json::Value =
            serde_json::from_str(&read(&one.join(run).join("summary.json"))).unwrap();
        assert_eq!(summary["episodes"], 60);
        let config = read(&one.join(run).join("config.toml"));
        assert!(config.contains("epsilon = 0."), "{config}");
    }
    assert!(
        lines[2].contains(",0.1,0.9,1,"),
        "seed 1 of the first point: {}",
        lines[2]
    );
    let summary = read(&one.join("sweep_summary.csv"));
    assert_eq!(summary.lines().count(), 5);
    assert!(
        summary.starts_with(
            "point,agent.epsilon,agent.gamma,seeds,mean_train_mean_return_last100,std_"
        )
    );
}

#[test]
fn three_shards_merged_give_the_unsharded_sweep() {
    let dir = temp_dir("sweep-shards");
    let whole = dir.join("whole");
    sweep(&[], &whole);
    let shards: Vec<_> = (1..=3).map(|k| dir.join(format!("shard{k}"))).collect();
    for (k, d) in shards.iter().enumerate() {
        let s = sweep(&["--shard", &format!("{}/3", k + 1)], d);
        assert!(s["runs"].as_u64().unwrap() >= 2, "{s}");
    }
    let merged = dir.join("merged");
    let mut args = vec!["sweep", "merge"];
    for d in &shards {
        args.push(d.to_str().unwrap());
    }
    args.extend(["--out", merged.to_str().unwrap()]);
    let o = rltui(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    for f in ["sweep.csv", "sweep_summary.csv"] {
        assert_eq!(read(&whole.join(f)), read(&merged.join(f)), "{f}");
    }
    for line in read(&merged.join("sweep.csv")).lines().skip(1) {
        let run = line.rsplit(',').next().unwrap();
        assert!(
            merged.join(run).join("metrics.csv").is_file(),
            "{run} copied"
        );
    }
    // The merge again (a requeued merge job), and after a merge stopped before its tables:
    // the same folder both times.
    for stopped in [false, true] {
        if stopped {
            std::fs::remove_file(merged.join("sweep.csv")).unwrap();
        }
        let o = rltui(&args);
        assert!(o.status.success(), "{}", stderr(&o));
        for f in ["sweep.csv", "sweep_summary.csv"] {
            assert_eq!(read(&whole.join(f)), read(&merged.join(f)), "{f}");
        }
    }
    // Another sweep's shards into that folder are refused.
    let other = dir.join("other");
    sweep(&["--seed", "7"], &other);
    let o = rltui(&[
        "sweep",
        "merge",
        other.to_str().unwrap(),
        "--out",
        merged.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("already holds a sweep"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn a_sweep_preset_runs_by_name_and_plots_one_curve_per_value() {
    let dir = temp_dir("sweep-plot");
    let out = dir.join("eps");
    let o = rltui(&[
        "sweep",
        "--preset",
        "cartpole_epsilon",
        "--seeds",
        "2",
        "--episodes",
        "80",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(e.contains("agent.epsilon=0.75"), "{e}");
    let svg = dir.join("eps.svg");
    let o = rltui(&["plot", out.to_str().unwrap(), "-o", svg.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = read(&svg);
    assert!(text.starts_with("<svg"), "an SVG");
    for v in ["0.1", "0.25", "0.5", "0.75"] {
        assert!(
            text.contains(&format!("agent.epsilon={v} (2 seeds)")),
            "legend for {v}"
        );
    }
    for label in ["episode", "return", "mean over seeds"] {
        assert!(text.contains(label), "{label}");
    }
    // A single run: its curve and epsilon on the second axis, as a PNG.
    let png = dir.join("run.png");
    let run = out.join("runs/0000-epsilon=0.1-s0");
    let o = rltui(&["plot", run.to_str().unwrap(), "-o", png.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let bytes = std::fs::read(&png).unwrap();
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
    assert!(bytes.len() > 10_000, "a drawn image, {} bytes", bytes.len());
}

/// `--slurm N` prints a study script (runs nothing), which bash reads; a study of more shards
/// than runs, or with `--shard`, is refused in one line.
#[test]
fn a_slurm_study_is_printed_not_run() {
    let dir = temp_dir("sweep-slurm");
    let run = |args: &[&str]| {
        std::process::Command::new(env!("CARGO_BIN_EXE_rltui"))
            .args(args)
            .current_dir(&dir)
            .output()
            .unwrap()
    };
    let out = run(&[
        "sweep",
        "--preset",
        "cartpole_q",
        "--vary",
        "agent.epsilon=0.1,0.5",
        "--seeds",
        "2",
        "--set",
        "train.episodes=300",
        "--jobs",
        "2",
        "--slurm",
        "3",
        "--out",
        "my study",
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let script = stdout(&out);
    assert!(script.starts_with("#!/bin/bash\n"), "{script}");
    for part in [
        "#SBATCH --array=1-3",
        "#SBATCH --cpus-per-task=2",
        "#SBATCH --requeue",
        "#SBATCH --signal=TERM@120",
        " sweep --preset cartpole_q --set train.episodes=300 --vary agent.epsilon=0.1,0.5 --seeds 2 --jobs \"$SLURM_CPUS_PER_TASK\"",
        "--shard \"$SLURM_ARRAY_TASK_ID/3\" --out 'my study'/shard\"$SLURM_ARRAY_TASK_ID\"",
        "scontrol requeue \"$SLURM_JOB_ID\"",
        "--dependency=afterok:",
        "sweep merge '\\''my study'\\''/shard* --out '\\''my study'\\''/all",
    ] {
        assert!(script.contains(part), "no {part:?} in\n{script}");
    }
    let path = dir.join("study.sh");
    std::fs::write(&path, &script).unwrap();
    if let Ok(check) = std::process::Command::new("bash")
        .arg("-n")
        .arg(&path)
        .output()
    {
        assert!(check.status.success(), "bash -n: {}", stderr(&check));
    }
    assert!(!dir.join("my study").exists(), "printing a study ran it");

    let out = run(&[
        "sweep",
        "--preset",
        "maze_alpha",
        "--seeds",
        "1",
        "--slurm",
        "10",
    ]);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    let err = stderr(&out);
    assert!(
        err.contains("more shards than the sweep has runs (9); use --slurm 9"),
        "{err}"
    );
    assert_eq!(err.trim().lines().count(), 1, "{err}");

    for other in [["--shard", "1/2"], ["--json", "--headless"]] {
        let mut args = vec!["sweep", "--preset", "maze_alpha", "--slurm", "2"];
        args.extend(other);
        let out = run(&args);
        assert_eq!(out.status.code(), Some(2), "{other:?}: {}", stderr(&out));
    }
}
