//! `rltui watch` over other programs' logs: the event files PyTorch's `SummaryWriter`,
//! tensorboardX and Stable-Baselines3 wrote (committed in tests/fixtures/tensorboard/ by
//! tests/python/tb_fixtures.py) read point for point; damaged files read up to the damage
//! and the damage said; the screen in tmux over the fixtures, over Python writers still
//! writing (skipped without torch, tensorboardX and stable-baselines3), and over thousands
//! of runs.

mod common;

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use common::tmux::{Session, screen, start_sized, tmux, wait_for};
use common::{rltui, stderr, temp_dir};
use rltui::io::tf_event::{Event, Value, encode};
use rltui::io::tfrecord::push_record;
use rltui::watch::log_view::Chosen;
use rltui::watch::{LogWatch, STALE_AFTER};

fn fixtures() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/tensorboard")
}

/// Everything under `root`, read as the screen reads it.
fn read_all(root: &Path) -> LogWatch {
    let mut w = LogWatch::new(&[root.to_path_buf()], STALE_AFTER);
    w.poll();
    while w.reading > 0 {
        w.poll();
    }
    w
}

#[test]
fn event_files_of_pytorch_tensorboardx_and_sb3_are_read_point_for_point() {
    let expected: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(fixtures().join("expected.json")).unwrap())
            .unwrap();
    let w = read_all(&fixtures());
    let names: Vec<&str> = w.runs.iter().map(|r| r.name.as_str()).collect();
    assert_eq!(
        names,
        [
            "sb3/monitor.csv",
            "sb3_dqn/run_1",
            "tbx",
            "torch",
            "torch_double",
            "torch_tensor"
        ]
    );
    let mut points = 0;
    for run in &w.runs {
        let want = expected[&run.name].as_object().unwrap();
        if run.name != "sb3/monitor.csv" {
            // Every scalar tag, and no other (the histograms and texts are not scalars).
            let tags: Vec<&String> = run.tags.keys().collect();
            let wanted: Vec<&String> = want.keys().collect();
            assert_eq!(tags, wanted, "{}", run.name);
        }
        for (tag, pts) in want {
            let got = run.tags[tag].points();
            let pts: Vec<(f64, f64)> = pts
                .as_array()
                .unwrap()
                .iter()
                .map(|p| (p[0].as_f64().unwrap(), p[1].as_f64().unwrap()))
                .collect();
            // Bit for bit: float32 values exactly, and the double-precision run's whole.
            assert_eq!(got, pts, "{} {tag}", run.name);
            points += got.len();
        }
        assert_eq!(run.skipped(true), None, "{}: nothing skipped", run.name);
    }
    assert!(points > 1000, "{points}");
    // The chart opens on each run's return, under each writer's name for it.
    assert_eq!(w.chosen, Some(Chosen::Return));
    let names: Vec<Option<&String>> = w.runs.iter().map(|r| Chosen::Return.of(r)).collect();
    let names: Vec<&str> = names.into_iter().map(|n| n.unwrap().as_str()).collect();
    assert_eq!(
        names,
        [
            "episode/return",
            "rollout/ep_rew_mean",
            "charts/episodic_return",
            "charts/episodic_return",
            "charts/episodic_return",
            "charts/episodic_return"
        ]
    );
}

fn record(step: i64, v: f32) -> Vec<u8> {
    let mut out = Vec::new();
    push_record(
        &mut out,
        &encode(&Event {
            wall_time: 1.0,
            step,
            file_version: None,
            values: vec![("loss".into(), Value::Scalar(f64::from(v)))],
        }),
    );
    out
}

#[test]
fn a_damaged_event_file_is_read_up_to_the_damage_and_the_damage_said() {
    let root = temp_dir("watch_damaged");
    // A real writer's file with one record's data flipped and its last record cut short.
    let src = fixtures().join("torch/events.out.tfevents.1765800000.fixture");
    let mut bytes = std::fs::read(&src).unwrap();
    let total: usize = {
        let w = read_all(&fixtures().join("torch"));
        w.runs[0].tags.values().map(|s| s.count() as usize).sum()
    };
    let mid = bytes.len() / 2;
    bytes[mid] ^= 0x40;
    bytes.truncate(bytes.len() - 5);
    let dir = root.join("cut");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("events.out.tfevents.1.fixture"), &bytes).unwrap();
    let w = read_all(&dir);
    let run = &w.runs[0];
    let read: usize = run.tags.values().map(|s| s.count() as usize).sum();
    // The flipped record and the cut last one are lost; each held one scalar (or none, if
    // the flip hit the histogram or the text).
    assert!(read + 2 >= total && read < total, "{read} of {total}");
    let said = run.skipped(true).unwrap();
    assert!(said.contains("1 record with a bad checksum"), "{said}");
    assert!(said.contains("bytes of a cut last record"), "{said}");
    assert!(
        !run.skipped(false).unwrap().contains("cut"),
        "a live file is being written"
    );
    // Garbage where a record's length should be: what is before it is read, the rest not.
    let garbage = root.join("garbage");
    std::fs::create_dir_all(&garbage).unwrap();
    let mut file = Vec::new();
    for step in 0..10 {
        file.extend(record(step, step as f32));
    }
    let at = file.len();
    file.extend_from_slice(&[0x5a; 64]);
    for step in 10..20 {
        file.extend(record(step, step as f32));
    }
    std::fs::write(garbage.join("events.out.tfevents.2.x"), &file).unwrap();
    let w = read_all(&garbage);
    assert_eq!(w.runs[0].tags["loss"].count(), 10);
    let said = w.runs[0].skipped(false).unwrap();
    assert!(
        said.contains(&format!("unreadable from byte {at} on")),
        "{said}"
    );
    // Not an event file at all, and an empty one: nothing read, nothing hangs.
    let junk = root.join("junk");
    std::fs::create_dir_all(&junk).unwrap();
    std::fs::write(junk.join("events.out.tfevents.3.x"), vec![0xffu8; 100_000]).unwrap();
    std::fs::write(junk.join("events.out.tfevents.4.x"), b"").unwrap();
    let w = read_all(&junk);
    assert!(w.runs[0].tags.is_empty());
    assert!(
        w.runs[0]
            .skipped(false)
            .unwrap()
            .contains("unreadable from byte 0 on")
    );
}

#[test]
fn watch_refuses_what_is_not_a_log_in_one_line() {
    let root = temp_dir("watch_refused");
    let file = root.join("notes.txt");
    std::fs::write(&file, "hello").unwrap();
    for (args, needle) in [
        (
            vec!["watch", file.to_str().unwrap()],
            "is not a folder, an event file or a monitor.csv",
        ),
        (
            vec!["watch", "--stale", "0", root.to_str().unwrap()],
            "not a number of seconds above 0",
        ),
    ] {
        let out = rltui(&args);
        let err = stderr(&out);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{err}");
    }
}

fn session(name: &str, args: &str, size: (u16, u16)) -> Session {
    start_sized(
        format!("rltui-{name}-{}", std::process::id()),
        "",
        args,
        size,
    )
}

/// The step the table shows for `run`, where it shows one.
fn step_of(text: &str, run: &str) -> Option<f64> {
    let line = text.lines().find(|l| l.contains(&format!("│{run} ")))?;
    let cells: Vec<&str> = line.split_whitespace().collect();
    let at = cells.iter().position(|c| *c == "live" || *c == "stale")?;
    // "stale" is followed by how long; the step follows that.
    let skip = if cells[at] == "stale" { 2 } else { 1 };
    common::tmux::count(cells.get(at + skip)?)
}

#[test]
fn the_screen_lists_the_fixture_runs_and_opens_one() {
    if common::tmux::missing() {
        return;
    }
    let root = temp_dir("watch_fixture_screen");
    let logs = root.join("logs");
    copy_dir(&fixtures(), &logs);
    let s = session(
        "watch-fixtures",
        &format!("watch {} --stale 2", logs.display()),
        (80, 24),
    );
    wait_for(&s, "6 runs", 30);
    // Waited for one by one: a capture can catch a frame half drawn.
    for run in ["sb3/monitor.csv", "sb3_dqn/run_1", "tbx", "torch_tensor"] {
        wait_for(&s, run, 10);
    }
    wait_for(&s, "· return", 10);
    wait_for(&s, "0 live · 6 stale", 30);
    tmux(&["send-keys", "-t", &s.0, "Right", "Right"]);
    wait_for(&s, "· charts/epsilon", 10);
    // The monitor file's and SB3's own names for the return come next.
    tmux(&["send-keys", "-t", &s.0, "Down", "Enter"]);
    let one = wait_for(&s, "scalars (6)", 10);
    assert!(one.contains("sb3_dqn/run_1"), "{one}");
    assert!(one.contains("rollout/ep_rew_mean"), "{one}");
    assert!(one.contains("esc back"), "{one}");
    tmux(&["send-keys", "-t", &s.0, "Down"]);
    wait_for(&s, "rollout/exploration_rate · smoothed", 10);
    tmux(&["send-keys", "-t", &s.0, "."]);
    wait_for(&s, "smoothed 0.7", 10);
    tmux(&["send-keys", "-t", &s.0, "Escape"]);
    wait_for(&s, "6 runs", 10);
    tmux(&["send-keys", "-t", &s.0, "q"]);
    wait_for(&s, "EXIT=0", 10);
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        let target = to.join(e.file_name());
        if e.file_type().unwrap().is_dir() {
            copy_dir(&e.path(), &target);
        } else {
            std::fs::copy(e.path(), target).unwrap();
        }
    }
}

#[test]
fn the_screen_follows_python_writers_while_they_write() {
    if common::tmux::missing() {
        return;
    }
    let Some(python) = common::python_with("torch, tensorboardX, stable_baselines3, gymnasium")
    else {
        println!(
            "skipped: no Python that can import torch, tensorboardX, stable_baselines3 and \
             gymnasium (set RLTUI_PYTHON to one)"
        );
        return;
    };
    let root = temp_dir("watch_live_python");
    let logs = root.join("logs");
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/python/live_writers.py");
    let mut writer = std::process::Command::new(&python)
        .arg(&script)
        .arg(&logs)
        .arg("20")
        .stdout(std::process::Stdio::null())
        .spawn()
        .expect("start the Python writers");
    // Started before the writers have made anything: the screen waits, then follows.
    let s = session(
        "watch-live",
        &format!("watch {} --stale 4", logs.display()),
        (120, 40),
    );
    let first = wait_for(&s, "3 live", 60);
    for run in ["sb3/monitor.csv", "tbx", "torch"] {
        assert!(first.contains(run), "{run}:\n{first}");
    }
    let before = step_of(&first, "torch").unwrap_or(0.0);
    let start = Instant::now();
    let grew = loop {
        let now = screen(&s);
        if step_of(&now, "torch").is_some_and(|s| s > before) {
            break now;
        }
        assert!(
            start.elapsed() < Duration::from_secs(30),
            "torch's step stays at {before}:\n{now}"
        );
        std::thread::sleep(Duration::from_millis(200));
    };
    assert!(grew.contains("3 runs"), "{grew}");
    // The monitor file's run: its return, length and time, and the episodes go on.
    tmux(&["send-keys", "-t", &s.0, "Enter"]);
    let one = wait_for(&s, "scalars (3)", 10);
    assert!(
        one.contains("episode/return") && one.contains("monitor.csv, CartPole-v1"),
        "{one}"
    );
    tmux(&["send-keys", "-t", &s.0, "Escape"]);
    wait_for(&s, "3 runs", 10);
    let status = writer.wait().expect("the writers end");
    assert!(status.success());
    wait_for(&s, "0 live · 3 stale", 30);
    tmux(&["send-keys", "-t", &s.0, "q"]);
    wait_for(&s, "EXIT=0", 10);
}

#[test]
fn thousands_of_event_files_are_read_with_the_screen_answering() {
    if common::tmux::missing() {
        return;
    }
    let root = temp_dir("watch_thousands");
    let logs = root.join("logs");
    let mut file = Vec::new();
    for step in 0..200 {
        push_record(
            &mut file,
            &encode(&Event {
                wall_time: 1.0,
                step,
                file_version: None,
                values: vec![
                    ("charts/episodic_return".into(), Value::Scalar(step as f64)),
                    (
                        "charts/epsilon".into(),
                        Value::Scalar(1.0 / (1.0 + step as f64)),
                    ),
                ],
            }),
        );
    }
    for k in 0..3000 {
        let dir = logs.join(format!("sweep/run{k:04}"));
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("events.out.tfevents.1.host"), &file).unwrap();
    }
    let s = session(
        "watch-many",
        &format!("watch {}", logs.display()),
        (120, 40),
    );
    wait_for(&s, "3000 runs", 60);
    // Keys are answered while (and after) the files are read.
    tmux(&["send-keys", "-t", &s.0, "Right", "Right"]);
    wait_for(&s, "· charts/epsilon", 20);
    tmux(&["send-keys", "-t", &s.0, "PageDown", "PageDown", "Down"]);
    let start = Instant::now();
    loop {
        let text = screen(&s);
        if !text.contains("reading") && text.contains("run0021") {
            break;
        }
        assert!(start.elapsed() < Duration::from_secs(60), "{text}");
        std::thread::sleep(Duration::from_millis(200));
    }
    tmux(&["send-keys", "-t", &s.0, "q"]);
    wait_for(&s, "EXIT=0", 10);
}
