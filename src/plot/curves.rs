//! The numbers a plot draws, from run folders: a run's curve of any metric with its band,
//! several runs' curves, or a sweep's curve per grid point (the mean over seeds with its
//! spread), smoothed. Every curve ends where its run's log ends.

use std::path::Path;

use anyhow::{Context, Result, bail};

use super::select::{Band, Metric, PlotOptions, Series, XAxis, running_extremes, series};
use crate::io::{MetricsRow, read_evaluations, read_metrics};
use crate::sweep::{Manifest, RUNS_CSV, table::read_runs};

/// One line of a figure, with an optional band around it.
#[derive(Clone, Debug, PartialEq)]
pub struct Curve {
    pub label: String,
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    /// Lower and upper edge of the band at each x.
    pub band: Option<(Vec<f64>, Vec<f64>)>,
}

impl Curve {
    /// Only the points whose x the options keep.
    fn clipped(mut self, opts: &PlotOptions) -> Curve {
        let keep: Vec<bool> = self.x.iter().map(|x| opts.keeps(*x)).collect();
        let pick = |v: &[f64]| -> Vec<f64> {
            v.iter()
                .zip(&keep)
                .filter(|(_, k)| **k)
                .map(|(v, _)| *v)
                .collect()
        };
        self.band = self.band.map(|(lo, hi)| (pick(&lo), pick(&hi)));
        self.y = pick(&self.y);
        self.x = pick(&self.x);
        self
    }
}

/// What one plot holds.
#[derive(Clone, Debug, PartialEq)]
pub struct Figure {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    /// The smoothed curves (and their bands), one per run or grid point.
    pub curves: Vec<Curve>,
    /// A single run's unsmoothed per-window values, drawn thin under its smoothed curve.
    pub raw: Option<Curve>,
    /// Epsilon over episodes, on a second axis (single runs' returns).
    pub epsilon: Option<Curve>,
    pub smoothing: usize,
}

impl Figure {
    /// The figure with only the points inside `--from`/`--to`; an error when none are left.
    fn clipped(mut self, opts: &PlotOptions) -> Result<Figure> {
        if opts.from.is_none() && opts.to.is_none() {
            return Ok(self);
        }
        self.curves = self.curves.into_iter().map(|c| c.clipped(opts)).collect();
        self.raw = self.raw.map(|c| c.clipped(opts));
        self.epsilon = self.epsilon.map(|c| c.clipped(opts));
        if self.curves.iter().all(|c| c.x.is_empty()) {
            bail!(
                "nothing to draw between --from {} and --to {} (the x axis is {})",
                opts.from.map_or("the start".into(), |v| v.to_string()),
                opts.to.map_or("the end".into(), |v| v.to_string()),
                self.x_label
            );
        }
        Ok(self)
    }
}

/// Points a sweep's curves are resampled to (so seeds with different logging windows line up).
const BINS: usize = 200;

/// The trailing moving average over `w` points.
pub fn smooth(ys: &[f64], w: usize) -> Vec<f64> {
    let w = w.max(1);
    let mut out = Vec::with_capacity(ys.len());
    let mut sum = 0.0;
    for (i, y) in ys.iter().enumerate() {
        sum += y;
        if i >= w {
            sum -= ys[i - w];
        }
        out.push(sum / (i + 1).min(w) as f64);
    }
    out
}

/// A window of about a fiftieth of the curve: smooth enough to read, short enough to follow.
fn window(n: usize) -> usize {
    n.div_ceil(50).max(1)
}

fn rows_of(dir: &Path) -> Result<Vec<MetricsRow>> {
    let rows = read_metrics(&dir.join("metrics.csv")).with_context(|| {
        format!(
            "{} is neither a run folder nor a sweep folder (no metrics.csv, no sweep.toml)",
            dir.display()
        )
    })?;
    if rows.is_empty() {
        bail!("{} has no finished episodes to plot yet", dir.display());
    }
    Ok(rows)
}

fn name_of(dir: &Path) -> String {
    dir.file_name().map_or_else(
        || dir.display().to_string(),
        |n| n.to_string_lossy().to_string(),
    )
}

/// The rows a metric is read from: `eval.csv`'s for an evaluation's figure (every
/// evaluation at its own episode and step, the last one too), `metrics.csv`'s otherwise and
/// for folders without evaluations there (a program's run).
pub fn rows_for(dir: &Path, metric: Metric) -> Result<Vec<MetricsRow>> {
    if metric.column.of_evaluation()
        && let Some(rows) = read_evaluations(&dir.join("eval.csv"))
        && !rows.is_empty()
    {
        return Ok(rows);
    }
    rows_of(dir)
}

fn series_of(dir: &Path, opts: &PlotOptions) -> Result<(Vec<MetricsRow>, Series)> {
    let rows = rows_for(dir, opts.metric())?;
    let s = series(&rows, opts.metric(), opts.x, &dir.display().to_string())?;
    Ok((rows, s))
}

fn curve(label: String, x: &[f64], y: Vec<f64>) -> Curve {
    Curve {
        label,
        x: x.to_vec(),
        y,
        band: None,
    }
}

/// One run: its metric smoothed, the unsmoothed values under it, the min-max band of its
/// returns, and epsilon beside its returns. With `extremes`, report 000's three curves.
pub fn run_figure(dir: &Path, opts: &PlotOptions) -> Result<Figure> {
    let (rows, s) = series_of(dir, opts)?;
    let metric = opts.metric();
    let title = metric.title();
    let mut fig = Figure {
        title: name_of(dir),
        x_label: opts.x.title().to_string(),
        y_label: title.clone(),
        curves: Vec::new(),
        raw: None,
        epsilon: None,
        smoothing: 1,
    };
    if opts.extremes {
        let mean = Metric {
            cumulative: true,
            ..metric
        };
        let cum = series(&rows, mean, opts.x, &dir.display().to_string())?;
        let (max, min) = running_extremes(&s);
        fig.curves = vec![
            curve(
                format!("maximum {} so far", metric.column.name()),
                &s.x,
                max,
            ),
            curve(mean.title(), &cum.x, cum.y),
            curve(
                format!("minimum {} so far", metric.column.name()),
                &s.x,
                min,
            ),
        ];
        return fig.clipped(opts);
    }
    let band = match opts.band {
        Some(Band::Std) => bail!(
            "--band std is the spread over a sweep point's seeds, and one run has none; use min-max or none"
        ),
        Some(Band::None) => None,
        Some(Band::MinMax) | None => s.min_max.clone(),
    };
    // A cumulative mean is smooth already.
    let w = opts.smooth.unwrap_or_else(|| {
        if metric.cumulative {
            1
        } else {
            window(s.y.len())
        }
    });
    fig.smoothing = w;
    let what = if metric == Metric::RETURN {
        "mean return".to_string()
    } else {
        title.clone()
    };
    let smoothed = if w > 1 {
        format!("{what}, smoothed over {w} windows")
    } else {
        what
    };
    fig.curves = vec![Curve {
        label: smoothed,
        x: s.x.clone(),
        y: smooth(&s.y, w),
        band: band.clone(),
    }];
    if w > 1 || band.is_some() {
        let raw_label = match (&band, metric == Metric::RETURN) {
            (Some(_), _) => "mean return per window (band: min to max)".to_string(),
            (None, true) => "return per episode".to_string(),
            (None, false) => format!("{title} per row"),
        };
        fig.raw = Some(curve(raw_label, &s.x, s.y.clone()));
    }
    if metric == Metric::RETURN {
        let x: Vec<f64> = rows.iter().map(|r| opts.x.value(r)).collect();
        fig.epsilon = Some(curve(
            "epsilon".into(),
            &x,
            rows.iter().map(|r| r.epsilon).collect(),
        ));
    }
    fig.clipped(opts)
}

/// The mean of a run's values falling in each of `bins` equal stretches of x up to `last`,
/// each weighed as its series says. An empty stretch repeats the one before; a stretch
/// before the run's first point or past its end has no value: an evaluation every 50
/// episodes starts at episode 50, not back-filled to episode 1, and a run that stopped
/// early ends there.
fn resample(s: &Series, x_axis: XAxis, last: f64, bins: usize) -> Vec<Option<f64>> {
    let mut sum = vec![0.0; bins];
    let mut weight = vec![0.0; bins];
    // Episodes and steps are counts: the row at x stands for the stretch up to x, and a
    // stretch holds the counts from its start; seconds are a position.
    let bin_of = |x: f64| {
        let pos = if x_axis == XAxis::WallS {
            x
        } else {
            (x - 1.0).max(0.0)
        };
        ((pos * bins as f64 / last.max(f64::MIN_POSITIVE)).floor() as usize).min(bins - 1)
    };
    for ((x, y), w) in s.x.iter().zip(&s.y).zip(&s.weight) {
        let b = bin_of(*x);
        sum[b] += y * w;
        weight[b] += w;
    }
    let end = s.x.last().map_or(0, |x| bin_of(*x));
    let mut out = Vec::with_capacity(bins);
    let mut last_value = None;
    for (b, (total, w)) in sum.iter().zip(&weight).enumerate() {
        if *w > 0.0 {
            last_value = Some(total / w);
        }
        out.push(if b <= end { last_value } else { None });
    }
    out
}

/// A sweep: per grid point, each seed's curve resampled to common stretches of x, then the
/// mean over the seeds that reached each stretch (smoothed) with a band of one standard
/// deviation. A point's curve ends where its last seed's run ended.
pub fn sweep_figure(dir: &Path, opts: &PlotOptions) -> Result<Figure> {
    if opts.extremes {
        bail!("--extremes draws one run; give a run folder of the sweep (its runs/ folder)");
    }
    if opts.band == Some(Band::MinMax) {
        bail!("--band min-max is one run's; a sweep point's band is std (or none)");
    }
    let manifest = Manifest::read(dir)?;
    let spec = &manifest.sweep;
    let table = read_runs(&dir.join(RUNS_CSV), spec).with_context(|| {
        format!(
            "{} has no sweep table yet; plot it when the sweep has finished",
            dir.display()
        )
    })?;
    let mut per_point: Vec<(usize, Vec<Series>)> = Vec::new();
    for r in &table {
        let (_, run) = series_of(&dir.join(&r.run_dir), opts)?;
        match per_point.iter_mut().find(|(p, _)| *p == r.point) {
            Some((_, runs)) => runs.push(run),
            None => per_point.push((r.point, vec![run])),
        }
    }
    let last = per_point
        .iter()
        .flat_map(|(_, runs)| runs.iter())
        .filter_map(|s| s.x.last().copied())
        .fold(0.0f64, f64::max);
    let span = if opts.x == XAxis::Episode {
        last as usize
    } else {
        BINS
    };
    let bins = BINS.min(span).max(1);
    let x: Vec<f64> = (0..bins)
        .map(|b| {
            let v = (b + 1) as f64 * last / bins as f64;
            if opts.x == XAxis::WallS { v } else { v.round() }
        })
        .collect();
    let w = opts.smooth.unwrap_or_else(|| window(bins));
    let points = spec.points();
    let mut curves = Vec::new();
    for (point, runs) in &per_point {
        let resampled: Vec<Vec<Option<f64>>> = runs
            .iter()
            .map(|s| resample(s, opts.x, last, bins))
            .collect();
        let mut mean = Vec::new();
        let mut std = Vec::new();
        // The curve starts at the first stretch a seed has a value in and ends where the
        // last seed's values end.
        let first = (0..bins)
            .find(|&b| resampled.iter().any(|r| r[b].is_some()))
            .unwrap_or(bins);
        for b in first..bins {
            let here: Vec<f64> = resampled.iter().filter_map(|r| r[b]).collect();
            if here.is_empty() {
                break;
            }
            let n = here.len() as f64;
            let m = here.iter().sum::<f64>() / n;
            mean.push(m);
            std.push((here.iter().map(|v| (v - m).powi(2)).sum::<f64>() / n).sqrt());
        }
        let (m, s) = (smooth(&mean, w), smooth(&std, w));
        let label = spec.point_label(&points[*point]);
        let banded = runs.len() > 1 && opts.band != Some(Band::None);
        curves.push(Curve {
            label: if runs.len() > 1 {
                format!("{label} ({} seeds)", runs.len())
            } else {
                label
            },
            x: x[first..first + m.len()].to_vec(),
            band: banded.then(|| {
                (
                    m.iter().zip(&s).map(|(a, b)| a - b).collect(),
                    m.iter().zip(&s).map(|(a, b)| a + b).collect(),
                )
            }),
            y: m,
        });
    }
    Figure {
        title: format!("{} · mean over seeds ± 1 std", spec.name),
        x_label: opts.x.title().to_string(),
        y_label: opts.metric().title(),
        curves,
        raw: None,
        epsilon: None,
        smoothing: w,
    }
    .clipped(opts)
}

/// Several run folders in one figure: each run's smoothed metric, ending where it ends.
pub fn runs_figure(dirs: &[&Path], opts: &PlotOptions) -> Result<Figure> {
    if opts.extremes {
        bail!("--extremes draws one run; give one run folder");
    }
    let mut curves = Vec::new();
    let mut smoothing = 1;
    let mut labels = (String::new(), String::new());
    for d in dirs {
        let one = run_figure(d, opts)?;
        smoothing = smoothing.max(one.smoothing);
        labels = (one.x_label.clone(), one.y_label.clone());
        let mut c = one
            .curves
            .into_iter()
            .next()
            .expect("a run figure has its curve");
        c.label = name_of(d);
        c.band = None;
        curves.push(c);
    }
    Ok(Figure {
        title: format!("{} runs", dirs.len()),
        x_label: labels.0,
        y_label: labels.1,
        curves,
        raw: None,
        epsilon: None,
        smoothing,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn smoothing_is_a_trailing_mean() {
        assert_eq!(smooth(&[1.0, 3.0, 5.0, 7.0], 2), [1.0, 2.0, 4.0, 6.0]);
        assert_eq!(smooth(&[2.0], 10), [2.0]);
    }

    fn row(episode: u64, ret: f64) -> MetricsRow {
        MetricsRow::of_return(episode, ret)
    }

    fn resampled(rows: &[MetricsRow], last: f64, bins: usize) -> Vec<Option<f64>> {
        let s = series(rows, Metric::RETURN, XAxis::Episode, "r").unwrap();
        resample(&s, XAxis::Episode, last, bins)
    }

    #[test]
    fn resampling_weights_windows_by_their_episodes() {
        // One window of 3 episodes at -3, then single episodes.
        let rows = [row(3, -3.0), row(4, 1.0), row(5, 2.0), row(6, 3.0)];
        assert_eq!(resampled(&rows, 6.0, 2), [Some(-3.0), Some(2.0)]);
        // Empty bins repeat the value before.
        let r = resampled(&[row(1, 5.0), row(4, 1.0)], 4.0, 4);
        assert_eq!(r, [Some(5.0), Some(5.0), Some(5.0), Some(1.0)]);
    }

    #[test]
    fn a_series_that_starts_late_is_not_back_filled() {
        // Evaluations at episodes 50 and 100 of a 100-episode run, in 4 stretches of 25.
        let r = resampled(&[row(50, -150.0), row(100, -120.0)], 100.0, 4);
        assert_eq!(r, [None, Some(-150.0), Some(-150.0), Some(-120.0)]);
    }

    #[test]
    fn a_run_that_stopped_early_has_no_values_past_its_end() {
        // The sweep's longest run went to episode 8; this one stopped at 4.
        let r = resampled(&[row(2, 1.0), row(4, 3.0)], 8.0, 4);
        assert_eq!(r, [Some(1.0), Some(3.0), None, None]);
    }
}
