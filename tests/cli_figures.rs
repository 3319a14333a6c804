//! `rltui figures` and `rltui figure NAME --quick`: every report figure runs with one command
//! and writes its image (PNG and SVG), its numbers (CSV) and its table.

mod common;

use std::process::{Command, Stdio};
use std::time::Duration;

use common::{rltui, stderr, stdout, temp_dir};

/// The names `rltui figures` lists, with the report each is under.
fn listed() -> Vec<(String, String)> {
    let out = rltui(&["figures"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let mut report = String::new();
    let mut names = Vec::new();
    for line in stdout(&out).lines() {
        if let Some(r) = line.strip_prefix("report ") {
            report = r.trim_end_matches(':').to_string();
        } else if let Some(name) = line
            .strip_prefix("  ")
            .and_then(|l| l.split_whitespace().next())
        {
            names.push((report.clone(), name.to_string()));
        }
    }
    names
}

#[test]
fn the_list_covers_the_five_reports() {
    let names = listed();
    assert!(names.len() >= 25, "{} figures", names.len());
    for r in ["000", "001", "002", "003", "004"] {
        assert!(
            names.iter().any(|(report, _)| report == r),
            "no figure of report {r}: {names:?}"
        );
    }
}

/// `rltui figure NAME --quick` into a new folder named after `tag`: the folder and what the
/// command printed, once it succeeded.
fn quick_figure(name: &str, tag: &str) -> (std::path::PathBuf, String) {
    let dir = temp_dir(tag).join("fig");
    let out = rltui(&["figure", name, "--quick", "--out", dir.to_str().unwrap()]);
    assert!(out.status.success(), "{name}: {}", stderr(&out));
    (dir, stdout(&out))
}

/// Every figure at its small budget: the image, the CSV of what it draws and the table.
#[test]
fn every_figure_runs_with_one_command_and_writes_its_files() {
    let root = temp_dir("figures-quick");
    for (_, name) in listed() {
        let dir = root.join(&name);
        let out = rltui(&[
            "figure",
            &name,
            "--quick",
            "--jobs",
            "2",
            "--out",
            dir.to_str().unwrap(),
        ]);
        assert!(out.status.success(), "{name}: {}", stderr(&out));
        let png = std::fs::read(dir.join(format!("{name}.png"))).unwrap();
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n", "{name}.png");
        assert!(png.len() > 10_000, "{name}.png is {} bytes", png.len());
        let svg = std::fs::read_to_string(dir.join(format!("{name}.svg"))).unwrap();
        assert!(
            svg.starts_with("<svg") && svg.contains("</svg>"),
            "{name}.svg"
        );
        let csv = std::fs::read_to_string(dir.join(format!("{name}.csv"))).unwrap();
        let mut lines = csv.lines();
        let header = lines.next().unwrap();
        assert!(
            header == "panel,curve,x,y,band_low,band_high" || header == "t,state,meaning,action",
            "{name}.csv: {header}"
        );
        let rows: Vec<&str> = lines.collect();
        assert!(!rows.is_empty(), "{name}.csv has no numbers");
        let width = header.split(',').count();
        for r in &rows {
            assert!(r.split(',').count() >= width, "{name}.csv row {r}");
        }
        let md = std::fs::read_to_string(dir.join(format!("{name}.md"))).unwrap();
        assert_eq!(
            md.trim(),
            stdout(&out).trim(),
            "{name}: the table printed is the table written"
        );
        assert!(md.contains("| report |"), "{name}.md: {md}");
        let table_rows = md.lines().filter(|l| l.starts_with("| ")).count();
        assert!(table_rows >= 2, "{name}.md has no rows: {md}");
        // A quick figure says so in its image and never sets the report's numbers beside
        // its own (the path of a planner is the same at any budget).
        assert!(svg.contains("QUICK"), "{name}.svg does not say it is quick");
        if !csv.starts_with("t,state") {
            assert!(md.contains("Quick settings (`--quick`)"), "{name}.md: {md}");
            for row in md.lines().filter(|l| {
                l.starts_with("| ") && !l.starts_with("| run |") && !l.starts_with("| episode |")
            }) {
                assert!(
                    row.trim_end().ends_with("| (not compared: --quick) |"),
                    "{name}.md sets the report beside a quick result: {row}"
                );
            }
        }
    }
}

/// The evaluation curves of report 004's Figs. 8 and 9 start at the first evaluation (not
/// back-filled to episode 1) and end at the final one (which once never reached the curve),
/// and the final evaluation is on metrics.csv's last row.
#[test]
fn evaluation_curves_start_at_the_first_evaluation_and_end_at_the_last() {
    let (dir, _) = quick_figure("r004_fig8_9", "figure-eval-curves");
    let run = std::fs::read_dir(dir.join("runs/runs"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .find(|p| p.join("eval.csv").exists())
        .unwrap();
    let evals: Vec<f64> = std::fs::read_to_string(run.join("eval.csv"))
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| l.split(',').next().unwrap().parse().unwrap())
        .collect();
    assert_eq!(evals, [10.0, 20.0], "quick: every 10 of 20 episodes");
    let metrics = std::fs::read_to_string(run.join("metrics.csv")).unwrap();
    let last_row = metrics.lines().last().unwrap();
    let header: Vec<&str> = metrics.lines().next().unwrap().split(',').collect();
    let eval_col = header.iter().position(|c| *c == "eval_return").unwrap();
    let cells: Vec<&str> = last_row.split(',').collect();
    assert_eq!(cells[0], "20");
    assert!(
        cells[eval_col].parse::<f64>().is_ok(),
        "the final evaluation is on episode 20's row: {last_row}"
    );
    let csv = std::fs::read_to_string(dir.join("r004_fig8_9.csv")).unwrap();
    let mut curves: Vec<(String, Vec<f64>)> = Vec::new();
    for line in csv.lines().skip(1) {
        // panel,"curve, with commas",x,y,lo,hi: x is the fourth field from the end.
        let fields: Vec<&str> = line.rsplitn(5, ',').collect();
        let x: f64 = fields[3].parse().unwrap();
        let key = fields[4].to_string();
        match curves.iter_mut().find(|(k, _)| *k == key) {
            Some((_, xs)) => xs.push(x),
            None => curves.push((key, vec![x])),
        }
    }
    assert_eq!(curves.len(), 12, "6 grid points in 2 panels");
    for (curve, xs) in &curves {
        assert_eq!(
            xs.first(),
            Some(&10.0),
            "{curve} starts at the first evaluation"
        );
        assert_eq!(
            xs.last(),
            Some(&20.0),
            "{curve} ends at the final evaluation"
        );
    }
}

#[test]
fn a_figure_folder_is_drawn_again_without_training_and_other_settings_are_refused() {
    let dir = temp_dir("figure-again").join("fig");
    let d = dir.to_str().unwrap();
    let first = rltui(&["figure", "r002_fig4", "--quick", "--out", d]);
    assert!(first.status.success(), "{}", stderr(&first));
    let table = std::fs::read_to_string(dir.join("r002_fig4.md")).unwrap();
    let again = rltui(&["figure", "r002_fig4", "--quick", "--out", d]);
    assert!(again.status.success(), "{}", stderr(&again));
    assert!(
        stderr(&again).contains("drawn again without training"),
        "{}",
        stderr(&again)
    );
    assert_eq!(
        std::fs::read_to_string(dir.join("r002_fig4.md")).unwrap(),
        table
    );
    let other = rltui(&["figure", "r002_fig4", "--quick", "--seeds", "2", "--out", d]);
    assert_eq!(other.status.code(), Some(2));
    assert!(
        stderr(&other).contains("other settings"),
        "{}",
        stderr(&other)
    );
}

#[test]
fn a_mistyped_figure_name_is_one_line_with_the_nearest() {
    let out = rltui(&["figure", "r002_fig44"]);
    assert_eq!(out.status.code(), Some(2));
    let err = stderr(&out);
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(err.contains("no figure named `r002_fig44`"), "{err}");
    assert!(err.contains("did you mean `r002_fig4`"), "{err}");
    let file = temp_dir("figure-out-file").join("a-file");
    std::fs::write(&file, "mine").unwrap();
    let out = rltui(&[
        "figure",
        "r002_fig4",
        "--quick",
        "--out",
        file.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        stderr(&out).contains("is a file, not a folder"),
        "{}",
        stderr(&out)
    );
    assert_eq!(
        std::fs::read_to_string(&file).unwrap(),
        "mine",
        "the file is left as it was"
    );
}

/// Report 001's log is metrics.csv's rows (one per 100 episodes); its table cells past the
/// run's end are dashes, not numbers made up.
#[test]
fn a_training_log_table_stops_where_the_run_stops() {
    let (dir, md) = quick_figure("r001_mountaincar_log", "figure-log");
    let metrics = std::fs::read_dir(dir.join("runs/runs"))
        .unwrap()
        .map(|e| e.unwrap().path().join("metrics.csv"))
        .next()
        .unwrap();
    let episodes: Vec<String> = std::fs::read_to_string(metrics)
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| l.split(',').next().unwrap().to_string())
        .collect();
    assert_eq!(episodes, ["100", "200", "300", "400", "500"]);
    let row = md
        .lines()
        .find(|l| l.starts_with("| 1000 |"))
        .unwrap_or_else(|| panic!("no row for episode 1000: {md}"));
    assert_eq!(row, "| 1000 | — | (not compared: --quick) |", "{md}");
}

/// The table without its clock columns (seconds differ from run to run).
fn without_clock(md: &str) -> String {
    let mut drop: Vec<usize> = Vec::new();
    let mut out = String::new();
    for line in md.lines() {
        if line.starts_with("| episode |") {
            drop = line
                .split('|')
                .enumerate()
                .filter(|(_, c)| c.contains("seconds"))
                .map(|(i, _)| i)
                .collect();
        }
        if line.starts_with('|') {
            let kept: Vec<&str> = line
                .split('|')
                .enumerate()
                .filter(|(i, _)| !drop.contains(i))
                .map(|(_, c)| c)
                .collect();
            out.push_str(&kept.join("|"));
        } else {
            out.push_str(line);
        }
        out.push('\n');
    }
    out
}

/// SIGTERM while a figure trains (600,000 episodes a run: seconds, so the signal comes in the
/// middle): it closes its runs, says how to finish in one line and exits
/// 143; the same command then finishes it, with the table an uninterrupted one writes.
#[test]
fn a_figure_stopped_by_a_signal_finishes_with_the_same_command() {
    let root = temp_dir("figure-stopped");
    let args = |d: &str| -> Vec<String> {
        [
            "figure",
            "r001_cartpole_q",
            "--seeds",
            "2",
            "--jobs",
            "2",
            "--out",
            d,
        ]
        .map(String::from)
        .to_vec()
    };
    let whole = root.join("whole");
    let out = rltui(
        &args(whole.to_str().unwrap())
            .iter()
            .map(String::as_str)
            .collect::<Vec<_>>(),
    );
    assert!(out.status.success(), "{}", stderr(&out));
    let expected =
        without_clock(&std::fs::read_to_string(whole.join("r001_cartpole_q.md")).unwrap());
    let dir = root.join("stopped");
    let d = dir.to_str().unwrap();
    let child = Command::new(env!("CARGO_BIN_EXE_rltui"))
        .args(args(d))
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Once a run has written its first rows, it is under way.
    let started = std::time::Instant::now();
    while !std::fs::read_dir(dir.join("runs/runs"))
        .map(|mut r| r.next().is_some())
        .unwrap_or(false)
        && started.elapsed() < Duration::from_secs(60)
    {
        std::thread::sleep(Duration::from_millis(20));
    }
    std::thread::sleep(Duration::from_millis(200));
    let _ = Command::new("kill")
        .args(["-TERM", &child.id().to_string()])
        .output();
    let out = child.wait_with_output().unwrap();
    let err = stderr(&out);
    if out.status.success() {
        // The signal came after the last run: the figure is simply made.
        assert_eq!(
            without_clock(&std::fs::read_to_string(dir.join("r001_cartpole_q.md")).unwrap()),
            expected
        );
        return;
    }
    assert_eq!(out.status.code(), Some(143), "{err}");
    let last = err.trim_end().lines().last().unwrap();
    assert!(
        last.contains("stopped by SIGTERM")
            && last.contains(&format!("rltui figure r001_cartpole_q --seeds 2 --out {d}")),
        "{err}"
    );
    assert!(
        !dir.join("r001_cartpole_q.md").exists(),
        "no table of unfinished runs"
    );
    let again = rltui(&args(d).iter().map(String::as_str).collect::<Vec<_>>());
    assert!(again.status.success(), "{}", stderr(&again));
    assert_eq!(
        without_clock(&std::fs::read_to_string(dir.join("r001_cartpole_q.md")).unwrap()),
        expected
    );
}

/// Report 004 §4.1 and §5: the path figure writes the optimal policy (112 actions) and Q* as
/// `.npy`, and sets the path's discounted return beside V*(start), the numbers that settle
/// the report's "expected score of around 0.56".
#[test]
fn the_path_figure_writes_the_policy_and_q_star_and_their_values() {
    let dir = temp_dir("figure-path").join("fig");
    let out = rltui(&["figure", "r004_pi_path", "--out", dir.to_str().unwrap()]);
    assert!(out.status.success(), "{}", stderr(&out));
    let md = stdout(&out);
    assert!(md.contains("2 x 0.9^11 = 0.6276"), "{md}");
    assert!(md.contains("V*(start) = 0.5292"), "{md}");
    let read = |name: &str| {
        let bytes = std::fs::read(dir.join(name)).unwrap();
        rltui::io::npy::from_bytes(&bytes).unwrap()
    };
    let (shape, policy) = read("r004_pi_path-policy.npy");
    assert_eq!(shape, [112]);
    assert!(policy.iter().all(|a| [0.0, 1.0, 2.0, 3.0].contains(a)));
    // State 0: DOWN, as the report's path starts.
    assert_eq!(policy[0], 1.0);
    let (shape, q) = read("r004_pi_path-qstar.npy");
    assert_eq!(shape, [112, 4]);
    let v0 = q[..4].iter().copied().fold(f64::MIN, f64::max);
    assert!((v0 - 0.52919).abs() < 1e-4, "V*(0) = {v0}");
}
