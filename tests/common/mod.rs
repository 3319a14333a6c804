//! Helpers for tests that run the real binary.
#![allow(dead_code)]

pub mod disk;
pub mod program;
pub mod python;
pub mod tmux;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

pub fn rltui(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_rltui"))
        .args(args)
        .output()
        .expect("run rltui")
}

/// rltui in a session of its own, without a controlling terminal (as under cron or CI): the
/// screen has nowhere to draw, also when the tests run in a terminal.
#[allow(dead_code)]
pub fn rltui_detached(args: &[&str]) -> Output {
    use std::os::unix::process::CommandExt;
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_rltui"));
    cmd.args(args).stdin(std::process::Stdio::null());
    // SAFETY: setsid is async-signal-safe and touches nothing of the parent.
    unsafe {
        cmd.pre_exec(|| {
            libc::setsid();
            Ok(())
        });
    }
    cmd.output().expect("run rltui")
}

/// A fresh folder for one test, under cargo's per-project temporary folder.
pub fn temp_dir(name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

pub fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).to_string()
}

pub fn stdout(out: &Output) -> String {
    String::from_utf8_lossy(&out.stdout).to_string()
}

/// Runs headless with `--json` and returns the summary.
pub fn train_json(args: &[&str]) -> serde_json::Value {
    let mut all = vec!["train", "--headless", "--json"];
    all.extend_from_slice(args);
    let out = rltui(&all);
    assert!(
        out.status.success(),
        "rltui {all:?} failed: {}",
        stderr(&out)
    );
    serde_json::from_str(stdout(&out).trim()).expect("summary JSON on stdout")
}

/// `metrics.csv` of a run folder without its `wall_s` column.
pub fn metrics_but_wall(dir: &std::path::Path) -> Vec<String> {
    without_wall(&std::fs::read_to_string(dir.join("metrics.csv")).unwrap())
}

/// A CSV file's lines without the `wall_s` column, found by its header: the last column of
/// `events.csv` (whose fields may hold quoted commas), followed by later columns in
/// `metrics.csv` and `eval.csv` (numbers only).
pub fn without_wall(text: &str) -> Vec<String> {
    let header: Vec<&str> = text.lines().next().unwrap_or_default().split(',').collect();
    let Some(at) = header.iter().position(|c| *c == "wall_s") else {
        return text.lines().map(String::from).collect();
    };
    text.lines()
        .map(|l| {
            if at + 1 == header.len() {
                l.rsplit_once(',').map_or(l, |(head, _)| head).to_string()
            } else {
                l.split(',')
                    .enumerate()
                    .filter(|(i, _)| *i != at)
                    .map(|(_, f)| f)
                    .collect::<Vec<_>>()
                    .join(",")
            }
        })
        .collect()
}

/// Trains `preset` headless for `episodes` into the folder `run` (which must end whole).
pub fn trained_run(run: &Path, preset: &str, episodes: u64, extra: &[&str]) {
    let episodes = episodes.to_string();
    let mut args = vec![
        "--headless",
        "--preset",
        preset,
        "--episodes",
        &episodes,
        "--out",
        run.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    let out = rltui(&args);
    assert!(out.status.success(), "rltui {args:?}: {}", stderr(&out));
}

/// Trains `preset` briefly into `dir/run` and returns the saved `qtable.npy`.
pub fn trained_table(dir: &std::path::Path, preset: &str, extra: &[&str]) -> PathBuf {
    let run = dir.join("run");
    let mut args = vec![
        "train",
        "--headless",
        "--preset",
        preset,
        "--out",
        run.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    let out = rltui(&args);
    assert!(out.status.success(), "{}", stderr(&out));
    run.join("qtable.npy")
}

/// `rltui export FILE --to TO -o OUT [--preset P]`.
pub fn export(
    file: &std::path::Path,
    to: &str,
    out: &std::path::Path,
    preset: Option<&str>,
) -> std::process::Output {
    let mut args = vec![
        "export",
        file.to_str().unwrap(),
        "--to",
        to,
        "-o",
        out.to_str().unwrap(),
    ];
    if let Some(p) = preset {
        args.extend(["--preset", p]);
    }
    rltui(&args)
}

/// The input is refused as bad input must be: exit code 2, one line holding every needle, no
/// panic.
pub fn refused(args: &[&str], needles: &[&str]) {
    let out = rltui(args);
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(2), "rltui {args:?}: {err}");
    assert_eq!(
        err.trim_end().lines().count(),
        1,
        "rltui {args:?} printed:\n{err}"
    );
    for n in needles {
        assert!(err.contains(n), "rltui {args:?}: `{err}` lacks `{n}`");
    }
    assert!(!err.contains("panicked"), "{err}");
}

/// The numbers in `[lo, hi]` on the screen's heatmap title.
#[allow(dead_code)]
pub fn printed_range(text: &str) -> (f64, f64) {
    let title = text
        .lines()
        .find(|l| l.contains("max Q") && l.contains('['))
        .unwrap_or_else(|| panic!("no range on the heatmap:\n{text}"));
    let inside = &title[title.find('[').unwrap() + 1..title.find(']').unwrap()];
    let (a, b) = inside.split_once(", ").unwrap();
    (a.trim().parse().unwrap(), b.trim().parse().unwrap())
}

/// A finished headless FrozenLake run whose returns reach ±1e308 (its means overflow), in
/// `run`.
#[allow(dead_code)]
pub fn overflowing_run(run: &Path) {
    let out = rltui(&[
        "--preset",
        "frozenlake_q",
        "--headless",
        "--episodes",
        "300",
        "--set",
        "env.kwargs.reward_schedule=[1e308,-1e308,0.0]",
        "--out",
        run.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
}

/// No temporary file of an atomic write is left, and every streamed file ends on a whole
/// line with as many fields as its header.
pub fn assert_whole(run: &Path) {
    for e in std::fs::read_dir(run).unwrap() {
        let name = e.unwrap().file_name().to_string_lossy().to_string();
        assert!(!name.contains(".tmp-"), "a temporary file is left: {name}");
    }
    for file in ["metrics.csv", "events.csv", "eval.csv"] {
        let Ok(text) = std::fs::read_to_string(run.join(file)) else {
            continue;
        };
        assert!(
            text.is_empty() || text.ends_with('\n'),
            "{file} ends mid-line"
        );
        let mut lines = text.lines();
        if let Some(header) = lines.next() {
            let fields = header.split(',').count();
            for l in lines.filter(|l| !l.contains('"')) {
                assert_eq!(l.split(',').count(), fields, "{file}: torn row {l:?}");
            }
        }
    }
    if let Ok(text) = std::fs::read_to_string(run.join("checkpoint.json")) {
        serde_json::from_str::<serde_json::Value>(&text).expect("a whole checkpoint");
    }
}

/// A number in `[0, 1)` that differs from call to call and test run to test run: the moment
/// a signal is sent at.
pub fn jitter() -> f64 {
    use std::sync::atomic::{AtomicU64, Ordering};
    static STATE: AtomicU64 = AtomicU64::new(0);
    let seed = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(7, |d| d.as_nanos() as u64)
        ^ u64::from(std::process::id());
    let mut x = STATE.fetch_add(0x9E37_79B9_7F4A_7C15, Ordering::Relaxed) ^ seed;
    x ^= x >> 33;
    x = x.wrapping_mul(0xff51_afd7_ed55_8ccd);
    x ^= x >> 33;
    (x >> 11) as f64 / (1u64 << 53) as f64
}

/// A Python that can `import` all of `modules` (comma-separated, as Python's `import` takes
/// them): `RLTUI_PYTHON`, else `.venv-bench/bin/python` (as benches/python's README sets it
/// up), else `python3`; `None` when none can.
pub fn python_with(modules: &str) -> Option<String> {
    let venv = Path::new(env!("CARGO_MANIFEST_DIR")).join(".venv-bench/bin/python");
    let candidates = std::env::var("RLTUI_PYTHON")
        .ok()
        .into_iter()
        .chain([venv.display().to_string(), "python3".to_string()]);
    for p in candidates {
        let ok = Command::new(&p)
            .args(["-c", &format!("import {modules}")])
            .output()
            .is_ok_and(|o| o.status.success());
        if ok {
            return Some(p);
        }
    }
    None
}

/// The sweep's table, but for its wall times: what every sweep of the same grid gives,
/// however it was run (sharded, stopped and resumed, on a cluster). The header comes first.
pub fn table_but_wall(dir: &Path) -> Vec<String> {
    let path = dir.join("sweep.csv");
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let keep: Vec<usize> = (0..header.len())
        .filter(|&i| !header[i].contains("wall"))
        .collect();
    let mut rows: Vec<String> = lines
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            keep.iter().map(|&i| f[i]).collect::<Vec<_>>().join(",")
        })
        .collect();
    rows.insert(
        0,
        keep.iter()
            .map(|&i| header[i])
            .collect::<Vec<_>>()
            .join(","),
    );
    rows
}
