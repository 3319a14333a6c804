//! `rltui figure NAME`: runs what a figure needs (a sweep in `DIR/runs`, finished or resumed
//! if it is there already), draws it (PNG and SVG), writes the numbers drawn (CSV) and the
//! table beside the report's own numbers (markdown).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};

use super::measure::{self, RunData, Spread};
use super::path;
use super::spec::{FigureSpec, MeasureKind, Panel, TimeColumn};
use crate::io::write_atomic;
use crate::plot::{self, Figure, PlotOptions};
use crate::sweep::{self, MANIFEST, Manifest, RUNS_CSV, RunRow, SweepStop, table::read_runs};

/// How a figure is made.
#[derive(Clone, Debug)]
pub struct MakeOptions {
    /// The small budget of the figure's `quick` settings (one seed unless `seeds` says).
    pub quick: bool,
    pub seeds: Option<u64>,
    pub jobs: usize,
}

/// What a figure wrote.
#[derive(Clone, Debug)]
pub struct Made {
    pub png: PathBuf,
    pub svg: PathBuf,
    pub csv: PathBuf,
    pub table_path: PathBuf,
    /// The markdown table, as written.
    pub table: String,
    /// Runs trained now (0 when the folder held them all).
    pub trained: usize,
}

/// Makes figure `name` into `dir`.
pub fn make(
    name: &str,
    spec: &FigureSpec,
    dir: &Path,
    opts: &MakeOptions,
    done: &(dyn Fn(&RunRow, usize) + Sync),
    stop: &SweepStop,
) -> Result<Made> {
    if dir.exists() && !dir.is_dir() {
        bail!(
            "--out {} is a file, not a folder; give a folder for the figure (it is made if missing)",
            dir.display()
        );
    }
    let sweep_spec = spec.sweep(name, opts.quick, opts.seeds);
    sweep_spec.check_runs()?;
    let manifest = Manifest {
        sweep: sweep_spec,
        shard: None,
    };
    let runs_dir = dir.join("runs");
    let trained = run(&manifest, &runs_dir, opts.jobs, done, stop)?;
    let rows = read_runs(&runs_dir.join(RUNS_CSV), &manifest.sweep)?;
    let file = |ext: &str| dir.join(format!("{name}.{ext}"));
    let (png, svg, csv, md) = (file("png"), file("svg"), file("csv"), file("md"));
    let table = if spec.table.measure == MeasureKind::Path {
        let first = match rows.first() {
            Some(r) => runs_dir.join(&r.run_dir),
            None => bail!("{} holds no finished run to follow", runs_dir.display()),
        };
        let found = path::greedy_path(&first)?;
        let quick = if opts.quick { " · QUICK" } else { "" };
        let title = format!("{} · greedy path from the start{quick}", header(spec));
        path::draw(&found, &title, &png)?;
        path::draw(&found, &title, &svg)?;
        write_atomic(&csv, path::csv(&found.steps).as_bytes())?;
        let policy: Vec<f64> = found.policy.iter().map(|a| *a as f64).collect();
        write_atomic(
            &dir.join(format!("{name}-policy.npy")),
            &crate::io::npy::to_bytes(&[policy.len()], &policy),
        )?;
        let n_states = found.q.len() / found.n_actions.max(1);
        write_atomic(
            &dir.join(format!("{name}-qstar.npy")),
            &crate::io::npy::to_bytes(&[n_states, found.n_actions], &found.q),
        )?;
        let v_start = RunData::read(&first)
            .ok()
            .and_then(|r| r.summary.planning.map(|p| p.v_start));
        path::table(spec, &found.steps) + &path::values_note(&found, v_start, name)
    } else {
        let mut figs = figures(spec, &spec.panels()?, &manifest, &runs_dir)?;
        if opts.quick
            && let Some(first) = figs.first_mut()
        {
            first.title = format!(
                "{} · QUICK (a test's budget, not the report's)",
                first.title
            );
        }
        plot::draw_figures(&figs, &png)?;
        plot::draw_figures(&figs, &svg)?;
        write_atomic(&csv, curves_csv(&figs).as_bytes())?;
        table(spec, &manifest, &runs_dir, &rows, opts.quick)?
    };
    // Quick results beside the report's are a test's budget, not a reproduction: said first.
    let table = if opts.quick {
        quick_note(&table)
    } else {
        table
    };
    write_atomic(&md, table.as_bytes())?;
    Ok(Made {
        png,
        svg,
        csv,
        table_path: md,
        table,
        trained,
    })
}

/// `Report 000 · Fig. 6`.
pub fn header(spec: &FigureSpec) -> String {
    format!("Report {} · {}", spec.report_id(), spec.number)
}

/// Trains the sweep into `runs_dir`, or finishes it there, or finds it done: the runs
/// trained now.
fn run(
    manifest: &Manifest,
    runs_dir: &Path,
    jobs: usize,
    done: &(dyn Fn(&RunRow, usize) + Sync),
    stop: &SweepStop,
) -> Result<usize> {
    let total = manifest.runs().len();
    if runs_dir.join(MANIFEST).exists() {
        let held = Manifest::read(runs_dir)?;
        if held.sweep.name != manifest.sweep.name {
            bail!(
                "{} holds the runs of `{}`, not of this figure (`{}`); give another --out \
                 folder or remove that one",
                runs_dir.display(),
                held.sweep.name,
                manifest.sweep.name
            );
        }
        if held != *manifest {
            bail!(
                "{} holds this figure's runs with other settings (another --seeds or --quick); \
                 give another --out folder or remove that one",
                runs_dir.display()
            );
        }
        if runs_dir.join(RUNS_CSV).exists() {
            return Ok(0);
        }
        let (held, _lock) = sweep::reopen(runs_dir)?;
        sweep::run_sweep(&held, runs_dir, jobs, done, stop)?;
        return Ok(total);
    }
    if let Some(parent) = runs_dir.parent() {
        crate::io::safe_fs::make_dirs(parent)
            .with_context(|| format!("cannot create {}", parent.display()))?;
    }
    let _lock = sweep::prepare(manifest, runs_dir)?;
    sweep::run_sweep(manifest, runs_dir, jobs, done, stop)?;
    Ok(total)
}

/// The first run of grid point `point` (its first seed): what a one-run panel draws.
fn run_of_point(manifest: &Manifest, runs_dir: &Path, point: usize) -> Result<PathBuf> {
    let runs = manifest.sweep.runs();
    match runs.iter().find(|r| r.point == point) {
        Some(r) => Ok(runs_dir.join(&r.dir)),
        None => bail!(
            "the figure draws grid point {point}, but its grid has {} points",
            manifest.sweep.points().len()
        ),
    }
}

/// The figure's panels, drawn from the runs.
fn figures(
    spec: &FigureSpec,
    panels: &[Panel],
    manifest: &Manifest,
    runs_dir: &Path,
) -> Result<Vec<Figure>> {
    let sweep = &manifest.sweep;
    let points = sweep.points();
    let mut figs = Vec::new();
    for (i, panel) in panels.iter().enumerate() {
        let opts = PlotOptions {
            metric: Some(panel.metric),
            x: spec.x_axis()?,
            from: spec.plot.from,
            to: spec.plot.to,
            smooth: spec.plot.smooth,
            band: if panel.point.is_some() {
                None
            } else {
                spec.band()?
            },
            extremes: panel.extremes,
        };
        let target = match panel.point {
            Some(p) => run_of_point(manifest, runs_dir, p)?,
            None => runs_dir.to_path_buf(),
        };
        let mut fig = plot::figure(&[target.as_path()], &opts)?;
        if let Some(n) = spec.plot.last {
            fig = last_stretch(fig, n);
        }
        let what = match (&panel.title, panel.point) {
            (Some(t), _) => t.clone(),
            (None, Some(p)) if !sweep.axes.is_empty() => {
                format!(
                    "{} · {}",
                    sweep.point_label(&points[p]),
                    panel.metric.title()
                )
            }
            _ => panel.metric.title(),
        };
        fig.title = if i == 0 {
            format!("{} · {what}", header(spec))
        } else {
            what
        };
        if sweep.axes.is_empty() && panel.point.is_none() {
            for c in &mut fig.curves {
                c.label = format!("{}{}", spec.label(), c.label);
            }
        }
        figs.push(fig);
    }
    Ok(figs)
}

/// The figure over its last `n` x units only.
fn last_stretch(mut fig: Figure, n: f64) -> Figure {
    let end = fig
        .curves
        .iter()
        .filter_map(|c| c.x.last().copied())
        .fold(f64::MIN, f64::max);
    let keep = |c: &mut plot::Curve| {
        let from = c.x.iter().position(|x| *x > end - n).unwrap_or(c.x.len());
        c.x.drain(..from);
        c.y.drain(..from);
        if let Some((lo, hi)) = &mut c.band {
            lo.drain(..from);
            hi.drain(..from);
        }
    };
    fig.curves.iter_mut().for_each(keep);
    fig.raw.iter_mut().for_each(keep);
    fig.epsilon.iter_mut().for_each(keep);
    fig
}

/// Every curve drawn, point by point: `panel,curve,x,y,band_low,band_high`.
fn curves_csv(figs: &[Figure]) -> String {
    let mut out = String::from("panel,curve,x,y,band_low,band_high\n");
    for (i, f) in figs.iter().enumerate() {
        for c in &f.curves {
            let label = csv_field(&c.label);
            for (j, (x, y)) in c.x.iter().zip(&c.y).enumerate() {
                let (lo, hi) = c
                    .band
                    .as_ref()
                    .map_or((String::new(), String::new()), |(l, h)| {
                        (l[j].to_string(), h[j].to_string())
                    });
                let _ = writeln!(out, "{},{label},{x},{y},{lo},{hi}", i + 1);
            }
        }
    }
    out
}

/// The table with a line under its heading saying it was made with `--quick`.
fn quick_note(table: &str) -> String {
    const NOTE: &str = "**Quick settings (`--quick`)**: a test's small budget and one seed, \
                        not the report's, so the report's numbers are not set beside these. \
                        Run without `--quick` to reproduce the figure.\n\n";
    match table.split_once("\n\n") {
        Some((head, rest)) => format!("{head}\n\n{NOTE}{rest}"),
        None => format!("{NOTE}{table}"),
    }
}

/// Seconds over seeds, with the significant digits a per-episode time in microseconds needs.
fn show_seconds(v: &[f64]) -> String {
    let digits = |x: f64| {
        if x >= 100.0 {
            format!("{x:.0}")
        } else if x >= 1.0 {
            format!("{x:.2}")
        } else if x >= 0.001 {
            format!("{x:.4}")
        } else {
            format!("{x:.3e}")
        }
    };
    Spread::of(v).map_or("—".into(), |s| s.show_with(digits))
}

fn csv_field(text: &str) -> String {
    if text.contains([',', '"', '\n']) {
        format!("\"{}\"", text.replace('"', "\"\""))
    } else {
        text.to_string()
    }
}

/// The markdown table: per grid point (or per logged episode) rltui's figures over its seeds
/// beside the report's.
fn table(
    spec: &FigureSpec,
    manifest: &Manifest,
    runs_dir: &Path,
    rows: &[RunRow],
    quick: bool,
) -> Result<String> {
    let sweep = &manifest.sweep;
    let points = sweep.points();
    let mut data: Vec<Vec<RunData>> = points.iter().map(|_| Vec::new()).collect();
    for r in rows {
        data[r.point].push(RunData::read(&runs_dir.join(&r.run_dir))?);
    }
    let label = |p: usize| {
        if sweep.axes.is_empty() {
            spec.label().to_string()
        } else {
            sweep.point_label(&points[p])
        }
    };
    let seeds = data.first().map_or(0, Vec::len);
    let over = if seeds == 1 {
        "one seed".to_string()
    } else {
        format!("mean ± std over {seeds} seeds")
    };
    let mut out = format!(
        "### {} — {}\n\nrltui: {over} (the runs are in the figure folder's `runs/`).\n\n",
        header(spec),
        spec.title,
    );
    // A quick run is no reproduction: the report's numbers stay out of its table.
    let report = |i: usize| {
        if quick {
            "(not compared: --quick)".to_string()
        } else {
            spec.table.report.get(i).cloned().unwrap_or_default()
        }
    };
    match spec.table.measure {
        MeasureKind::At => {
            let time = spec.table.time;
            let _ = write!(out, "| episode |");
            for p in 0..points.len() {
                let _ = write!(out, " {} |", label(p));
                match time {
                    Some(TimeColumn::PerEpisode) => {
                        let _ = write!(out, " seconds per episode |");
                    }
                    Some(TimeColumn::Elapsed) => {
                        let _ = write!(out, " seconds since the start |");
                    }
                    None => {}
                }
            }
            let _ = writeln!(out, " report |");
            let per_point = 1 + usize::from(time.is_some());
            let _ = writeln!(
                out,
                "|---:|{}---|",
                "---:|".repeat(points.len() * per_point)
            );
            let show = |v: &[f64]| Spread::of(v).map_or("—".into(), |s| s.show());
            for (i, &e) in spec.table.at.iter().enumerate() {
                let _ = write!(out, "| {e} |");
                for runs in &data {
                    let v: Vec<f64> = runs
                        .iter()
                        .filter_map(|r| measure::mean_at(&r.rows, e, spec.table.window))
                        .collect();
                    let _ = write!(out, " {} |", show(&v));
                    let clock: Option<Vec<f64>> = time.map(|t| {
                        runs.iter()
                            .filter_map(|r| match t {
                                TimeColumn::PerEpisode => {
                                    measure::seconds_per_episode(&r.rows, e, spec.table.window)
                                }
                                TimeColumn::Elapsed => measure::elapsed_at(&r.rows, e),
                            })
                            .collect()
                    });
                    if let Some(c) = clock {
                        let _ = write!(out, " {} |", show_seconds(&c));
                    }
                }
                let _ = writeln!(out, " {} |", report(i));
            }
            let _ = writeln!(
                out,
                "\nEach cell: the mean return of the {} episodes up to that episode.",
                spec.table.window
            );
            match time {
                Some(TimeColumn::PerEpisode) => {
                    let _ = writeln!(
                        out,
                        "Seconds per episode: the wall clock over those episodes (metrics.csv's \
                         wall_s), on this machine, with the other runs of the figure beside it."
                    );
                }
                Some(TimeColumn::Elapsed) => {
                    let _ = writeln!(
                        out,
                        "Seconds since the start: metrics.csv's wall_s at that episode, on this \
                         machine, with the other runs of the figure beside it."
                    );
                }
                None => {}
            }
        }
        _ => {
            let metrics = spec.table_metrics()?;
            let cols = measure::columns(spec, &metrics);
            let figures: Vec<Vec<Option<Spread>>> = data
                .iter()
                .map(|runs| measure::point_figures(spec, &metrics, runs))
                .collect();
            // Columns no point has (penalties outside Taxi) are left out.
            let keep: Vec<usize> = (0..cols.len())
                .filter(|&c| figures.iter().any(|f| f[c].is_some()))
                .collect();
            let _ = write!(out, "| run |");
            for &c in &keep {
                let _ = write!(out, " {} |", cols[c]);
            }
            let _ = writeln!(out, " report |");
            let _ = writeln!(out, "|---|{}---|", "---:|".repeat(keep.len()));
            for (p, f) in figures.iter().enumerate() {
                let _ = write!(out, "| {} |", label(p));
                for &c in &keep {
                    let _ = write!(out, " {} |", f[c].as_ref().map_or("—".into(), |s| s.show()));
                }
                let _ = writeln!(out, " {} |", report(p));
            }
        }
    }
    Ok(out)
}
