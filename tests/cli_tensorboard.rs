//! `output.tensorboard` / `--tensorboard`: a run's event file holds every metrics row under
//! CleanRL's and Stable-Baselines3's tags, the changes and the config as text, and TensorBoard
//! itself reads it (where a Python with the `tensorboard` package is present).

mod common;

use std::path::{Path, PathBuf};

use common::{rltui, stderr, temp_dir};
use rltui::io::tf_event::{self, Value};
use rltui::io::tfrecord::read_records;

fn event_files(run: &Path) -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(run.join("tb"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    files.sort();
    files
}

/// Every event of a run's event files, in order.
fn events(run: &Path) -> Vec<tf_event::Event> {
    let mut all = Vec::new();
    for f in event_files(run) {
        let bytes = std::fs::read(&f).unwrap();
        let (records, next, skipped) = read_records(&bytes, 0);
        assert_eq!(next, bytes.len(), "{}: {skipped:?}", f.display());
        all.extend(records.into_iter().map(|r| tf_event::decode(r).unwrap()));
    }
    all
}

fn scalars(events: &[tf_event::Event], tag: &str) -> Vec<(i64, f32)> {
    events
        .iter()
        .flat_map(|e| {
            e.values.iter().filter_map(move |(t, v)| match v {
                Value::Scalar(x) if t == tag => Some((e.step, *x as f32)),
                _ => None,
            })
        })
        .collect()
}

fn column(run: &Path, name: &str) -> Vec<(i64, f32)> {
    let text = std::fs::read_to_string(run.join("metrics.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let (steps, col) = (
        header.iter().position(|c| *c == "steps").unwrap(),
        header.iter().position(|c| *c == name).unwrap(),
    );
    lines
        .filter_map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            let v = f.get(col).filter(|v| !v.is_empty())?;
            Some((f[steps].parse().unwrap(), v.parse::<f64>().unwrap() as f32))
        })
        .collect()
}

#[test]
fn a_run_writes_every_metrics_row_the_changes_and_the_config() {
    let run = temp_dir("tb-run").join("run");
    let out = rltui(&[
        "--preset",
        "maze_q",
        "--headless",
        "--tensorboard",
        "--set",
        "train.steps=3000",
        "--set",
        r#"train.changes=[{episode=5,key="alpha",value=0.5}]"#,
        "--out",
        run.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let files = event_files(&run);
    assert_eq!(files.len(), 1);
    let name = files[0].file_name().unwrap().to_string_lossy().to_string();
    assert!(
        name.starts_with("events.out.tfevents.") && name.ends_with(".rltui"),
        "{name}"
    );
    let all = events(&run);
    assert_eq!(all[0].file_version.as_deref(), Some(tf_event::FILE_VERSION));
    for (tag, col) in [
        ("charts/episodic_return", "return"),
        ("charts/episodic_length", "length"),
        ("charts/epsilon", "epsilon"),
        ("charts/learning_rate", "alpha"),
        ("rollout/exploration_rate", "epsilon"),
        ("eval/mean_reward", "eval_return"),
        ("eval/mean_ep_length", "eval_length"),
        ("eval/q_rmse", "q_rmse"),
        ("eval/q_rmse_reachable", "q_rmse_reachable"),
    ] {
        let want = column(&run, col);
        assert!(!want.is_empty(), "{col}");
        assert_eq!(scalars(&all, tag), want, "{tag}");
    }
    let texts: Vec<(&str, &str)> = all
        .iter()
        .flat_map(|e| {
            e.values.iter().filter_map(|(t, v)| match v {
                Value::Text(s) => Some((t.as_str(), s.as_str())),
                _ => None,
            })
        })
        .collect();
    assert!(
        texts
            .iter()
            .any(|(t, s)| *t == "config" && s.contains("id = \"Maze\"")),
        "{texts:?}"
    );
    assert!(
        texts
            .iter()
            .any(|(t, s)| *t == "changes" && s.contains("alpha") && s.contains("0.5")),
        "{texts:?}"
    );
}

#[test]
fn a_resumed_run_starts_another_event_file_and_a_plain_run_writes_none() {
    let root = temp_dir("tb-resume");
    let plain = root.join("plain");
    let out = rltui(&[
        "--preset",
        "taxi_q",
        "--headless",
        "--episodes",
        "300",
        "--out",
        plain.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(!plain.join("tb").exists(), "no event file unless asked");
    let run = root.join("run");
    let r = run.to_str().unwrap();
    let out = rltui(&[
        "--preset",
        "taxi_q",
        "--headless",
        "--episodes",
        "300",
        "--tensorboard",
        "--out",
        r,
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let out = rltui(&["--headless", "--resume", r, "--episodes", "600"]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert_eq!(
        event_files(&run).len(),
        2,
        "the resume writes a file of its own"
    );
    let all = events(&run);
    let returns = scalars(&all, "charts/episodic_return");
    assert_eq!(returns, column(&run, "return"));
}

#[test]
fn tensorboard_itself_reads_every_row_bit_for_bit() {
    let Some(python) = common::python_with("tensorboard") else {
        println!(
            "skipped: no Python that can import tensorboard (set RLTUI_PYTHON, or make \
             .venv-bench as benches/python/README.md says, with `pip install tensorboard`)"
        );
        return;
    };
    let root = temp_dir("tb-python");
    for (preset, budget) in [
        ("cartpole_q", "500"),
        ("maze_q", "100"),
        ("mountaincar_rbf_q", "5"),
    ] {
        let run = root.join(preset);
        let out = rltui(&[
            "--preset",
            preset,
            "--headless",
            "--episodes",
            budget,
            "--tensorboard",
            "--out",
            run.to_str().unwrap(),
        ]);
        assert!(out.status.success(), "{}", stderr(&out));
        let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/python/tb_check.py");
        let check = std::process::Command::new(&python)
            .arg(&script)
            .arg(&run)
            .output()
            .unwrap();
        let said = String::from_utf8_lossy(&check.stdout);
        assert!(
            check.status.success(),
            "{preset}: {said}{}",
            String::from_utf8_lossy(&check.stderr)
        );
        println!("{preset}: {said}");
    }
}

/// `rltui sweep --tensorboard`: an event file in every run's folder, so `tensorboard
/// --logdir SWEEP` overlays the runs.
#[test]
fn every_run_of_a_sweep_writes_its_own_event_file() {
    let dir = temp_dir("tb-sweep").join("sweep");
    let out = rltui(&[
        "sweep",
        "--preset",
        "taxi_q",
        "--vary",
        "agent.alpha=0.1,0.5",
        "--episodes",
        "200",
        "--tensorboard",
        "--headless",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let runs: Vec<PathBuf> = std::fs::read_dir(dir.join("runs"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    assert_eq!(runs.len(), 2);
    for run in runs {
        assert_eq!(event_files(&run).len(), 1, "{}", run.display());
        let all = events(&run);
        assert_eq!(
            scalars(&all, "charts/episodic_return"),
            column(&run, "return"),
            "{}",
            run.display()
        );
    }
}
