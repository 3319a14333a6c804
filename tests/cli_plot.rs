//! `rltui plot` draws any column of the run folders, against episodes, steps or seconds,
//! over a stretch, with report 000's extremes; curves end where their runs end; bad choices
//! are refused in one line.

mod common;

use std::path::{Path, PathBuf};

use common::*;
use rltui::plot::{Metric, PlotOptions, XAxis, figure};

/// A CartPole run of 300 episodes, one row per episode, evaluated every 50.
fn evaluated_run(dir: &Path) -> PathBuf {
    let run = dir.join("run");
    trained_run(&run, "cartpole_q", 300, &["--set", "eval.every=50"]);
    run
}

fn plotted(run: &Path, out: &Path, flags: &[&str]) -> String {
    let mut args = vec!["plot", run.to_str().unwrap(), "-o", out.to_str().unwrap()];
    args.extend_from_slice(flags);
    let o = rltui(&args);
    assert!(o.status.success(), "rltui {args:?}: {}", stderr(&o));
    std::fs::read_to_string(out).unwrap()
}

fn column(run: &Path, name: &str) -> Vec<f64> {
    let text = std::fs::read_to_string(run.join("metrics.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let i = header.iter().position(|h| *h == name).unwrap();
    lines
        .filter_map(|l| l.split(',').nth(i).and_then(|v| v.parse().ok()))
        .collect()
}

#[test]
fn any_column_is_drawn_against_any_axis_under_its_own_names() {
    let dir = temp_dir("plot-columns");
    let run = evaluated_run(&dir);
    let svg = plotted(
        &run,
        &dir.join("a.svg"),
        &["--metric", "length", "--x", "steps"],
    );
    assert!(svg.contains("steps per episode"), "the y axis");
    assert!(svg.contains("environment steps"), "the x axis");
    let svg = plotted(&run, &dir.join("b.svg"), &["--metric", "eval_return"]);
    assert!(svg.contains("evaluation return"));
    let svg = plotted(
        &run,
        &dir.join("c.svg"),
        &["--metric", "cumulative_success", "--x", "wall_s"],
    );
    assert!(svg.contains("cumulative mean success rate") && svg.contains("seconds"));

    // An evaluation's point per evaluation: 300 episodes, every 50.
    let opts = PlotOptions {
        metric: Some(Metric::parse("eval_return").unwrap()),
        ..PlotOptions::default()
    };
    let fig = figure(&[&run], &opts).unwrap();
    assert_eq!(fig.curves[0].x.len(), column(&run, "eval_return").len());
    assert!(fig.curves[0].x.len() >= 5, "{:?}", fig.curves[0].x);

    // The x axis in steps is the rows' own step counts.
    let opts = PlotOptions {
        x: XAxis::Steps,
        smooth: Some(1),
        ..PlotOptions::default()
    };
    let fig = figure(&[&run], &opts).unwrap();
    assert_eq!(fig.curves[0].x, column(&run, "steps"));
    assert_eq!(fig.curves[0].y, column(&run, "return"));
}

#[test]
fn extremes_draw_report_000s_maximum_average_and_minimum_so_far() {
    let dir = temp_dir("plot-extremes");
    let run = evaluated_run(&dir);
    let svg = plotted(&run, &dir.join("x.svg"), &["--extremes"]);
    for label in [
        "maximum return so far",
        "cumulative mean return",
        "minimum return so far",
    ] {
        assert!(svg.contains(label), "{label}");
    }
    let opts = PlotOptions {
        extremes: true,
        ..PlotOptions::default()
    };
    let fig = figure(&[&run], &opts).unwrap();
    let [max, mean, min] = &fig.curves[..] else {
        panic!("three curves, got {}", fig.curves.len());
    };
    let returns = column(&run, "return");
    for i in 0..returns.len() {
        assert!(max.y[i] >= mean.y[i] && mean.y[i] >= min.y[i], "at {i}");
    }
    // The average so far, as the report computes it: the sum of returns over the episodes.
    let all = returns.iter().sum::<f64>() / returns.len() as f64;
    assert!((mean.y.last().unwrap() - all).abs() < 1e-9);
    assert_eq!(
        *max.y.last().unwrap(),
        returns.iter().copied().fold(f64::MIN, f64::max)
    );
}

#[test]
fn from_and_to_keep_their_stretch_and_curves_end_where_their_runs_end() {
    let dir = temp_dir("plot-stretch");
    let run = evaluated_run(&dir);
    let opts = PlotOptions {
        from: Some(100.0),
        to: Some(200.0),
        ..PlotOptions::default()
    };
    let fig = figure(&[&run], &opts).unwrap();
    let x = &fig.curves[0].x;
    assert_eq!((x[0], *x.last().unwrap(), x.len()), (100.0, 200.0, 101));

    // A sweep whose runs stop on their mean return, each at its own episode.
    let sweep = dir.join("sweep");
    let o = rltui(&[
        "sweep",
        "--preset",
        "cartpole_q",
        "--vary",
        "agent.alpha=0.1,0.5",
        "--seeds",
        "2",
        "--episodes",
        "3000",
        "--set",
        "train.stop_mean=60",
        "--out",
        sweep.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let fig = figure(&[&sweep], &PlotOptions::default()).unwrap();
    let table = std::fs::read_to_string(sweep.join("sweep.csv")).unwrap();
    assert!(table.contains("stop_mean"), "{table}");
    let longest = fig
        .curves
        .iter()
        .map(|c| *c.x.last().unwrap())
        .fold(0.0f64, f64::max);
    assert!(longest < 3000.0, "the runs stopped early: {longest}");
    let ends: Vec<f64> = fig.curves.iter().map(|c| *c.x.last().unwrap()).collect();
    assert!(
        ends.iter().any(|e| *e < longest),
        "one point's runs ended before the other's: {ends:?}"
    );
}

#[test]
fn several_metrics_make_one_panel_each_one_under_the_other() {
    let dir = temp_dir("plot-panels");
    let run = evaluated_run(&dir);
    let flags = [
        "--metric",
        "return",
        "--metric",
        "length",
        "--metric",
        "eval_return",
    ];
    let svg = plotted(&run, &dir.join("p.svg"), &flags);
    for title in [
        "run · return",
        "run · steps per episode",
        "run · evaluation return",
    ] {
        assert!(svg.contains(title), "{title}");
    }
    let png = dir.join("p.png");
    let args = [
        &["plot", run.to_str().unwrap(), "-o", png.to_str().unwrap()][..],
        &flags[..],
    ]
    .concat();
    let o = rltui(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    let bytes = std::fs::read(&png).unwrap();
    let height = u32::from_be_bytes(bytes[20..24].try_into().unwrap());
    assert_eq!(height, 3 * 480, "three panels of 480 pixels");
}

#[test]
fn choices_that_do_not_fit_are_refused_in_one_line() {
    let dir = temp_dir("plot-refused");
    let run = evaluated_run(&dir);
    let plain = dir.join("plain");
    trained_run(&plain, "cartpole_q", 50, &[]);
    let out = dir.join("p.svg");
    let base = |run: &Path, flags: &[&'static str]| -> Vec<String> {
        let mut v = vec![
            "plot".to_string(),
            run.to_str().unwrap().to_string(),
            "-o".to_string(),
            out.to_str().unwrap().to_string(),
        ];
        v.extend(flags.iter().map(|f| f.to_string()));
        v
    };
    let cases: [(&Path, &[&'static str], &[&str]); 6] = [
        (
            &run,
            &["--metric", "reward"],
            &["`reward` is not a metric", "cumulative_"],
        ),
        (
            &plain,
            &["--metric", "eval_return"],
            &["no eval_return", "eval.every"],
        ),
        (
            &run,
            &["--from", "200", "--to", "100"],
            &["--from (200) must be below --to (100)"],
        ),
        (&run, &["--band", "std"], &["--band std", "min-max or none"]),
        (&run, &["--smooth", "0"], &["--smooth 0"]),
        (
            &run,
            &["--from", "5000"],
            &["nothing to draw", "--from 5000"],
        ),
    ];
    for (dir, flags, needles) in cases {
        let args = base(dir, flags);
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        refused(&args, needles);
    }
    assert!(!out.exists(), "no image is written for a refused plot");
}
