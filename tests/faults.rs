//! Faults tried on purpose: values that stop being numbers, a full disk, signals, a panic in
//! the worker. Each must leave the terminal, the files and the exit code as a user expects.

mod common;

use common::disk::SmallDisk;

use std::path::Path;
use std::time::Duration;

use common::{assert_whole, rltui, stderr, temp_dir};

/// `rltui --resume run --headless --episodes N` succeeds: the run goes on from what was left.
fn resumes(run: &Path, episodes: impl std::fmt::Display) {
    let episodes = episodes.to_string();
    let out = rltui(&[
        "--resume",
        run.to_str().unwrap(),
        "--headless",
        "--episodes",
        &episodes,
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
}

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
        last.starts_with("rltui: training stopped: Q[")
            && last.contains("agent.alpha (now 1)")
            && !last.contains("  "),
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
    assert_eq!(s.stopped, rltui::train::StopReason::Quit);
    assert!(s.fault.unwrap().contains("refused"));
    finite_table(&dir.join("qtable.npy"));
}

/// Sends `signal` to the rltui process writing `run`, as `kill` would (not to the shell
/// that started it, whose command line names the folder too).
fn kill(signal: &str, run: &Path) {
    let pattern = format!("^{} .*--out {}", env!("CARGO_BIN_EXE_rltui"), run.display());
    let out = std::process::Command::new("pkill")
        .args([signal, "-f", &pattern])
        .output()
        .expect("pkill runs");
    assert!(out.status.success(), "no process for {}", run.display());
}

/// The screen on a long run, then `signal`: the terminal comes back, the run is closed as
/// `q` closes it (checkpoint, table, summary) and the exit code is the shell's for it.
fn signal_in_the_screen(signal: &str, code: u8, name: &str) {
    use common::tmux::{alternate_on, screen, start, wait_for};
    if common::tmux::missing() {
        return;
    }
    let run = temp_dir(&format!("fault-{name}")).join("run");
    let s = start(
        format!("rltui-{name}-{}", std::process::id()),
        &format!(
            "--preset mountaincar_q --episodes 200000000 --out {}",
            run.display()
        ),
    );
    wait_for(&s, "RUNNING", 20);
    assert!(alternate_on(&s));
    kill(signal, &run);
    let text = wait_for(&s, "EXIT=", 30);
    assert!(text.contains(&format!("EXIT={code}")), "{text}");
    assert!(
        text.contains(&format!("stopped by {name}; the run is saved in")),
        "{text}"
    );
    assert!(!text.contains("panicked"), "{text}");
    assert!(
        !alternate_on(&s),
        "the terminal was not given back:\n{}",
        screen(&s)
    );
    // The drawing is gone with the alternate screen: the shell's own lines are left.
    assert!(!text.contains("Q-table"), "{text}");
    for file in [
        "checkpoint.json",
        "qtable.npy",
        "summary.json",
        "metrics.csv",
    ] {
        assert!(run.join(file).exists(), "{file} missing");
    }
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(run.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["stopped"], "quit");
    // And it goes on from there.
    resumes(
        &run,
        (summary["episodes"].as_u64().unwrap() + 5).to_string(),
    );
}

#[test]
fn sigterm_in_the_screen_gives_the_terminal_back_and_closes_the_run() {
    signal_in_the_screen("-TERM", 143, "SIGTERM");
}

#[test]
fn sighup_in_the_screen_gives_the_terminal_back_and_closes_the_run() {
    signal_in_the_screen("-HUP", 129, "SIGHUP");
}

/// Kills the process `self.0` when dropped: whatever fails in a test, an endless run it
/// started does not outlive it.
struct Reap(u32);

impl Drop for Reap {
    fn drop(&mut self) {
        let _ = std::process::Command::new("kill")
            .args(["-KILL", &self.0.to_string()])
            .output();
    }
}

/// A headless run stopped by `signal` closes cleanly and exits with `code`.
fn signal_to_a_headless_run(signal: &str, code: i32, name: &str) {
    let run = temp_dir(&format!("fault-{name}-headless")).join("run");
    let child = std::process::Command::new(env!("CARGO_BIN_EXE_rltui"))
        .args([
            "--preset",
            "cartpole_q",
            "--episodes",
            "100000000",
            "--headless",
        ])
        .args(["--out", run.to_str().unwrap()])
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // Whatever fails below, the endless run does not outlive the test.
    let _reap = Reap(child.id());
    let started = std::time::Instant::now();
    while !run.join("metrics.csv").exists() && started.elapsed() < Duration::from_secs(20) {
        std::thread::sleep(Duration::from_millis(50));
    }
    std::thread::sleep(Duration::from_millis(300));
    kill(signal, &run);
    let out = child.wait_with_output().unwrap();
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(code), "{err}");
    assert!(err.contains(&format!("stopped by {name}")), "{err}");
    assert!(run.join("checkpoint.json").exists() && run.join("qtable.npy").exists());
    // Issue 42, item 2: a stop during training ends training, not the test of what it
    // learned; the final test runs whole on the policy it stopped with.
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(run.join("summary.json")).unwrap()).unwrap();
    let config: toml::Value =
        toml::from_str(&std::fs::read_to_string(run.join("config.toml")).unwrap()).unwrap();
    let planned = config["eval"]["episodes"].as_integer().unwrap() as u64;
    assert!(planned > 1);
    assert_eq!(summary["eval"]["episodes"], planned, "{summary}");
    assert_ne!(summary["eval"]["stopped"], true, "{summary}");
    assert!(!err.contains("not a result"), "{err}");
}

#[test]
fn sigterm_to_a_headless_run_closes_it() {
    signal_to_a_headless_run("-TERM", 143, "SIGTERM");
}

#[test]
fn sigint_to_a_headless_run_closes_it() {
    signal_to_a_headless_run("-INT", 130, "SIGINT");
}

#[test]
fn a_panic_in_the_worker_is_shown_the_terminal_given_back_and_a_checkpoint_left() {
    use common::tmux::{alternate_on, start_env, tmux, wait_for};
    if common::tmux::missing() {
        return;
    }
    let run = temp_dir("fault-panic-screen").join("run");
    let s = start_env(
        format!("rltui-panic-{}", std::process::id()),
        "RLTUI_TEST_PANIC_AT_EPISODE=300",
        &format!("--preset mountaincar_q --out {}", run.display()),
    );
    // On the screen, in its own words, not as a backtrace over the drawing.
    let shown = wait_for(
        &s,
        "the training thread failed: panicked: a panic injected",
        30,
    );
    assert!(shown.contains("a panic injected in"), "{shown}");
    assert!(alternate_on(&s), "the screen stays up to show it:\n{shown}");
    assert!(!shown.contains("RUST_BACKTRACE"), "{shown}");
    tmux(&["send-keys", "-t", &s.0, "q"]);
    let text = wait_for(&s, "EXIT=", 20);
    assert!(text.contains("EXIT=2"), "{text}");
    assert!(
        text.contains("the training thread failed: panicked: a panic injected"),
        "{text}"
    );
    assert!(text.contains("a checkpoint of episode 299"), "{text}");
    assert!(!alternate_on(&s));
    resumes(&run, "320");
}

#[test]
fn a_panic_in_a_headless_worker_is_one_line_and_a_checkpoint() {
    let run = temp_dir("fault-panic-headless").join("run");
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_rltui"))
        .args([
            "--preset",
            "cartpole_q",
            "--headless",
            "--out",
            run.to_str().unwrap(),
        ])
        .env("RLTUI_TEST_PANIC_AT_EPISODE", "50")
        .output()
        .unwrap();
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(2), "{err}");
    let last = err.lines().last().unwrap();
    assert!(
        last.starts_with("rltui: the training thread failed: panicked: a panic injected")
            && last.contains("a checkpoint of episode 49"),
        "{err}"
    );
    assert_eq!(err.matches("panicked").count(), 1, "said once: {err}");
    assert!(run.join("checkpoint.json").exists());
}

#[test]
fn a_terminal_that_hangs_up_leaves_a_closed_run() {
    use common::tmux::{start, tmux, wait_for};
    if common::tmux::missing() {
        return;
    }
    let run = temp_dir("fault-hangup").join("run");
    let s = start(
        format!("rltui-hangup-{}", std::process::id()),
        &format!(
            "--preset mountaincar_q --episodes 200000000 --out {}",
            run.display()
        ),
    );
    wait_for(&s, "RUNNING", 20);
    // The terminal itself goes: tmux closes the pane's pty and sends SIGHUP.
    tmux(&["kill-session", "-t", &s.0]);
    let started = std::time::Instant::now();
    while !run.join("summary.json").exists() {
        assert!(
            started.elapsed() < Duration::from_secs(30),
            "no summary after the hang-up"
        );
        std::thread::sleep(Duration::from_millis(100));
    }
    for file in ["checkpoint.json", "qtable.npy"] {
        assert!(run.join(file).exists(), "{file} missing");
    }
}

#[test]
fn a_full_disk_at_the_start_is_one_line_and_nothing_half_written() {
    let Some(disk) = SmallDisk::mount("fault-disk-start", 64) else {
        return;
    };
    disk.fill();
    let run = disk.0.join("run");
    common::refused(
        &[
            "--preset",
            "taxi_q",
            "--headless",
            "--out",
            run.to_str().unwrap(),
        ],
        &["No space left on device"],
    );
    if run.exists() {
        assert_whole(&run);
    }
}

#[test]
fn a_disk_that_fills_during_training_stops_the_run_with_whole_files() {
    let Some(disk) = SmallDisk::mount("fault-disk-during", 160) else {
        return;
    };
    let run = disk.0.join("run");
    // A row every episode, 20 episodes to a checkpoint: the 160 KiB go within seconds.
    let out = rltui(&[
        "--preset",
        "taxi_q",
        "--headless",
        "--out",
        run.to_str().unwrap(),
        "--set",
        "output.metrics_every=1",
        "--set",
        "train.checkpoint_every=20",
    ]);
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(2), "{err}");
    let last = err.lines().last().unwrap();
    assert!(
        last.contains("No space left on device")
            && last.contains("the disk under")
            && last.contains("rltui --resume"),
        "{err}"
    );
    assert!(!err.contains("panicked"), "{err}");
    assert_whole(&run);
    // Room again: the run goes on from its last checkpoint.
    let moved = temp_dir("fault-disk-during-moved").join("run");
    let copied = std::process::Command::new("cp")
        .arg("-r")
        .arg(&run)
        .arg(&moved)
        .status()
        .unwrap();
    assert!(copied.success());
    resumes(&moved, "2000");
}

#[test]
fn a_save_on_a_full_disk_fails_without_harm_and_training_goes_on() {
    use rltui::config::{Overrides, Source, load};
    use rltui::train::{Command, Event, RunState};
    let Some(disk) = SmallDisk::mount("fault-disk-save", 512) else {
        return;
    };
    let run = disk.0.join("run");
    let overrides = Overrides {
        episodes: Some(100_000_000),
        ..Default::default()
    };
    let config = load(Source::Preset("cartpole_q"), &overrides).unwrap();
    let h =
        rltui::train::spawn_with(config, rltui::io::RunDir::create(&run).unwrap(), true).unwrap();
    let next = |pred: &dyn Fn(&Event) -> bool| loop {
        let e = h
            .events
            .recv_timeout(Duration::from_secs(30))
            .expect("events");
        if pred(&e) {
            return e;
        }
    };
    h.commands.send(Command::Pause).unwrap();
    next(&|e| matches!(e, Event::Progress(p) if p.state == RunState::Paused));
    let filler = disk.fill();
    h.commands.send(Command::Save).unwrap();
    let Event::Log(line) = next(&|e| matches!(e, Event::Log(_))) else {
        unreachable!()
    };
    assert!(
        line.starts_with("save failed, the files saved before are kept"),
        "{line}"
    );
    assert!(line.contains("No space left on device"), "{line}");
    assert!(!run.join("qtable.npy").exists(), "no half table");
    assert_whole(&run);
    // Training goes on, and once there is room the same key saves.
    h.commands.send(Command::StepEpisode).unwrap();
    next(&|e| matches!(e, Event::Progress(p) if p.state == RunState::Paused));
    std::fs::remove_file(filler).unwrap();
    h.commands.send(Command::Save).unwrap();
    next(&|e| matches!(e, Event::Saved(_)));
    assert!(run.join("qtable.npy").exists() && run.join("checkpoint.json").exists());
    h.commands.send(Command::Quit).unwrap();
    for _ in rltui::train::polled(&h.events) {}
    h.conclude(None, None).unwrap();
    assert_whole(&run);
}

#[test]
fn a_folder_that_cannot_be_made_is_one_line() {
    let file = temp_dir("fault-unwritable").join("a-file");
    std::fs::write(&file, "not a folder").unwrap();
    let run = file.join("run");
    common::refused(
        &[
            "--preset",
            "taxi_q",
            "--headless",
            "--out",
            run.to_str().unwrap(),
        ],
        &["cannot create the folder"],
    );
}

/// A model whose weights sit at the edge of the floats (a checkpoint edited to 1e308): its
/// first updates overflow, the run stops naming the learning rate, and the model saved before
/// stays as it was.
#[test]
fn a_model_whose_weights_overflow_stops_and_keeps_the_model_saved_before() {
    let run = temp_dir("fault-model-numbers").join("run");
    let first = rltui(&[
        "--preset",
        "acrobot_rbf_q",
        "--episodes",
        "3",
        "--headless",
        "--set",
        "features.components=20",
        "--set",
        "eval.episodes=1",
        "--out",
        run.to_str().unwrap(),
    ]);
    assert!(first.status.success(), "{}", stderr(&first));
    let model_before = std::fs::read(run.join("model.json")).unwrap();
    let path = run.join("checkpoint.json");
    let mut ckp: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    let weights = ckp["agent"]["LinearQ"]["weights"].as_array_mut().unwrap();
    weights
        .iter_mut()
        .for_each(|w| *w = serde_json::json!(1e308));
    std::fs::write(&path, serde_json::to_string(&ckp).unwrap()).unwrap();
    let checkpoint_before = std::fs::read(&path).unwrap();
    let out = rltui(&[
        "--resume",
        run.to_str().unwrap(),
        "--headless",
        "--episodes",
        "6",
    ]);
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(2), "{err}");
    let last = err.lines().last().unwrap();
    assert!(
        last.starts_with("rltui: training stopped: the model's weights became infinite or NaN")
            && last.contains("agent.alpha")
            && !last.contains("  "),
        "{err}"
    );
    assert_eq!(std::fs::read(run.join("model.json")).unwrap(), model_before);
    assert_eq!(std::fs::read(&path).unwrap(), checkpoint_before);
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(run.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["stopped"], "non_finite");
}

#[test]
fn overflowing_values_pause_the_screen_with_the_parameter_on_it() {
    use common::tmux::{start, tmux, wait_for};
    if common::tmux::missing() {
        return;
    }
    let run = temp_dir("fault-numbers-screen").join("run");
    let sets: Vec<String> = OVERFLOWING
        .chunks(2)
        .map(|kv| format!("{} '{}'", kv[0], kv[1]))
        .collect();
    let s = start(
        format!("rltui-numbers-{}", std::process::id()),
        &format!(
            "--preset frozenlake_q {} --out {}",
            sets.join(" "),
            run.display()
        ),
    );
    let text = wait_for(&s, "paused: Q[", 30);
    assert!(text.contains("PAUSED"), "{text}");
    assert!(text.contains("would have become"), "{text}");
    tmux(&["send-keys", "-t", &s.0, "q"]);
    let text = wait_for(&s, "EXIT=", 30);
    assert!(text.contains("EXIT=0"), "{text}");
    finite_table(&run.join("qtable.npy"));
}

/// The disk fills at every point in turn (while any streamed file, the checkpoint or the
/// summary is written): each time the run stops with one line, every file left is whole,
/// every streamed file keeps at least its header, and the message says so only then.
#[test]
fn a_disk_that_fills_anywhere_leaves_whole_files_with_their_headers() {
    let Some(disk) = SmallDisk::mount("fault-disk-anywhere", 2048) else {
        return;
    };
    // Pages left free after a filler, then the whole 2 MiB with a row per episode.
    for free_kib in [4, 8, 12, 16, 24, 40, 2048] {
        let run = disk.0.join(format!("run{free_kib}"));
        let filler = disk.0.join("filler");
        let _ = std::fs::remove_file(&filler);
        if free_kib < 2048 {
            use std::io::Write;
            let mut f = std::fs::File::create(&filler).unwrap();
            let block = vec![0u8; 4096];
            while f.write_all(&block).is_ok() {}
            drop(f);
            // Room again for free_kib: the filler shrinks.
            let len = std::fs::metadata(&filler).unwrap().len();
            let f = std::fs::OpenOptions::new()
                .write(true)
                .open(&filler)
                .unwrap();
            f.set_len(len.saturating_sub(free_kib * 1024)).unwrap();
        }
        let out = rltui(&[
            "--preset",
            "taxi_q",
            "--headless",
            "--episodes",
            "200000000",
            "--out",
            run.to_str().unwrap(),
            "--set",
            "output.metrics_every=1",
        ]);
        let err = stderr(&out);
        assert_eq!(out.status.code(), Some(2), "{free_kib} KiB free: {err}");
        let last = err.trim_end().lines().last().unwrap_or_default();
        assert!(
            last.contains("No space left on device"),
            "{free_kib} KiB free: {err}"
        );
        assert!(!err.contains("panicked"), "{err}");
        if run.exists() {
            assert_whole(&run);
            for (file, header) in [
                ("metrics.csv", "episode,steps,"),
                ("events.csv", "episode,steps,event,"),
                ("eval.csv", "episode,steps,"),
            ] {
                if let Ok(text) = std::fs::read_to_string(run.join(file)) {
                    assert!(
                        text.starts_with(header),
                        "{free_kib} KiB free: {file} lacks its header: {text:?}\n{err}"
                    );
                }
            }
        }
        let _ = std::fs::remove_dir_all(&run);
    }
}

/// A final evaluation that would run for hours (one endless test episode, or 300,000 of
/// them) stops within a second of SIGTERM, and the folder is whole: the table (saved before
/// the test), the summary (its evaluation marked as stopped, counting the episodes it
/// finished) and the checkpoint.
#[test]
fn sigterm_stops_a_long_final_evaluation_and_leaves_the_folder_whole() {
    for (name, sets) in [
        (
            "endless",
            ["eval.max_steps=100000000000000", "eval.episodes=1"],
        ),
        ("many", ["eval.max_steps=1000", "eval.episodes=300000000"]),
    ] {
        let run = temp_dir(&format!("fault-eval-{name}")).join("run");
        let child = std::process::Command::new(env!("CARGO_BIN_EXE_rltui"))
            .args(["--preset", "taxi_q", "--episodes", "1", "--headless"])
            .args(["--set", sets[0], "--set", sets[1]])
            .args(["--out", run.to_str().unwrap()])
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        let _reap = Reap(child.id());
        // Training (one episode) is over once the checkpoint is there: the test is running.
        let started = std::time::Instant::now();
        while !run.join("checkpoint.json").exists() && started.elapsed() < Duration::from_secs(20) {
            std::thread::sleep(Duration::from_millis(50));
        }
        std::thread::sleep(Duration::from_millis(500));
        kill("-TERM", &run);
        let signalled = std::time::Instant::now();
        let mut child = child;
        // Waited for with a limit: a stop that is not heard fails here instead of hanging.
        while child.try_wait().unwrap().is_none() {
            assert!(
                signalled.elapsed() < Duration::from_secs(10),
                "{name}: still evaluating 10 s after SIGTERM"
            );
            std::thread::sleep(Duration::from_millis(50));
        }
        let took = signalled.elapsed();
        let out = child.wait_with_output().unwrap();
        let err = stderr(&out);
        assert_eq!(out.status.code(), Some(143), "{name}: {err}");
        assert!(took < Duration::from_secs(5), "{name}: {took:?} to stop");
        assert!(err.contains("stopped by SIGTERM"), "{name}: {err}");
        assert!(run.join("qtable.npy").exists(), "{name}: no table");
        let summary: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(run.join("summary.json")).unwrap())
                .unwrap();
        assert_eq!(summary["eval"]["stopped"], true, "{name}: {summary}");
        assert_whole(&run);
    }
}

/// `q` on the screen while the final evaluation runs (an endless test episode) closes the run
/// within a second or so, the folder whole, instead of "finishing the run folder..." for ever.
#[test]
fn q_on_the_screen_stops_a_long_final_evaluation() {
    use common::tmux::{start, tmux, wait_for};
    if common::tmux::missing() {
        return;
    }
    let run = temp_dir("fault-eval-screen").join("run");
    let s = start(
        format!("rltui-eval-q-{}", std::process::id()),
        &format!(
            "--preset taxi_q --episodes 1 --pace max --set eval.max_steps=100000000000000 \
             --set eval.episodes=1 --out {}",
            run.display()
        ),
    );
    let started = std::time::Instant::now();
    while !run.join("qtable.npy").exists() && started.elapsed() < Duration::from_secs(30) {
        std::thread::sleep(Duration::from_millis(50));
    }
    std::thread::sleep(Duration::from_millis(500));
    tmux(&["send-keys", "-t", &s.0, "q"]);
    let end = wait_for(&s, "EXIT=", 15);
    assert!(end.contains("EXIT=0"), "{end}");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(run.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["eval"]["stopped"], true, "{summary}");
    assert_whole(&run);
}

/// A run whose returns reach ±1e308 plots in moments (the axis once searched an infinite span
/// for ticks for ever), with its labels as powers of ten.
#[test]
fn a_plot_of_returns_near_the_largest_float_finishes() {
    let dir = temp_dir("fault-plot-huge");
    let run = dir.join("run");
    common::overflowing_run(&run);
    let svg = dir.join("huge.svg");
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_rltui"))
        .args(["plot", run.to_str().unwrap(), "-o", svg.to_str().unwrap()])
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let started = std::time::Instant::now();
    while child.try_wait().unwrap().is_none() {
        if started.elapsed() > Duration::from_secs(60) {
            let _ = child.kill();
            panic!("the plot still runs after 60 s");
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    let out = child.wait_with_output().unwrap();
    assert!(out.status.success(), "{}", stderr(&out));
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(
        text.contains("e307") || text.contains("e306"),
        "labels as powers of ten"
    );
}

/// Issue 41, item 6: a screen stuck in a draw (the tests' stand-in,
/// `RLTUI_TEST_STUCK_SCREEN_AFTER_S`) kept rltui alive after its terminal closed, two threads
/// spinning for minutes. A closed terminal ends it within a second, whatever the screen does.
#[test]
fn a_closed_terminal_ends_a_stuck_screen_within_a_second() {
    use common::tmux::{start_env, tmux, wait_for};
    if common::tmux::missing() {
        return;
    }
    let run = temp_dir("fault-stuck").join("run");
    let s = start_env(
        format!("rltui-stuck-{}", std::process::id()),
        &format!("{}=1", rltui::tui::STUCK_AFTER_VAR),
        &format!(
            "--preset mountaincar_q --episodes 200000000 --out {}",
            run.display()
        ),
    );
    wait_for(&s, "RUNNING", 20);
    std::thread::sleep(Duration::from_millis(1500));
    let pattern = format!("^{} .*--out {}", env!("CARGO_BIN_EXE_rltui"), run.display());
    let out = std::process::Command::new("pgrep")
        .args(["-f", &pattern])
        .output()
        .unwrap();
    let pid: i32 = String::from_utf8_lossy(&out.stdout)
        .split_whitespace()
        .next()
        .and_then(|p| p.parse().ok())
        .expect("rltui's pid");
    tmux(&["kill-session", "-t", &s.0]);
    let closed = std::time::Instant::now();
    let gone = || {
        std::fs::read_to_string(format!("/proc/{pid}/stat")).map_or(true, |t| {
            t[t.rfind(')').unwrap() + 1..].trim_start().starts_with('Z')
        })
    };
    while !gone() && closed.elapsed() < Duration::from_secs(5) {
        std::thread::sleep(Duration::from_millis(20));
    }
    let took = closed.elapsed();
    println!("a stuck screen's rltui ended {took:?} after its terminal closed");
    assert!(gone() && took < Duration::from_secs(1), "{took:?}");
}
