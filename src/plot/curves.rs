//! The numbers a plot draws, from run folders: a run's per-window return band and epsilon,
//! and a sweep's curve per grid point (the mean over seeds with its spread), smoothed.

use std::path::Path;

use anyhow::{Context, Result, bail};

use crate::io::{MetricsRow, read_metrics};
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

/// What one plot holds.
#[derive(Clone, Debug, PartialEq)]
pub struct Figure {
    pub title: String,
    /// The smoothed curves (and their bands), one per run or grid point.
    pub curves: Vec<Curve>,
    /// A single run's unsmoothed per-window mean, drawn thin under its smoothed curve.
    pub raw: Option<Curve>,
    /// Epsilon over episodes, on a second axis (single runs).
    pub epsilon: Option<Curve>,
    pub smoothing: usize,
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

/// One run: the min-max band per logging window, the mean, its smoothed line, and epsilon.
pub fn run_figure(dir: &Path) -> Result<Figure> {
    let rows = rows_of(dir)?;
    let x: Vec<f64> = rows.iter().map(|r| r.episode as f64).collect();
    let mean: Vec<f64> = rows.iter().map(|r| r.ret).collect();
    let w = window(rows.len());
    // Logged per episode, min and max are the mean: no band to draw.
    let band = rows.iter().any(|r| r.ret_max > r.ret_min).then(|| {
        (
            rows.iter().map(|r| r.ret_min).collect(),
            rows.iter().map(|r| r.ret_max).collect(),
        )
    });
    let raw_label = if band.is_some() {
        "mean return per window (band: min to max)"
    } else {
        "return per episode"
    };
    Ok(Figure {
        title: name_of(dir),
        curves: vec![Curve {
            label: format!("mean return, smoothed over {w} windows"),
            x: x.clone(),
            y: smooth(&mean, w),
            band,
        }],
        raw: Some(Curve {
            label: raw_label.into(),
            x: x.clone(),
            y: mean,
            band: None,
        }),
        epsilon: Some(Curve {
            label: "epsilon".into(),
            x,
            y: rows.iter().map(|r| r.epsilon).collect(),
            band: None,
        }),
        smoothing: w,
    })
}

/// Mean return of the rows falling in each of `bins` equal episode ranges up to `last`
/// (weighted by episodes; an empty bin repeats the one before).
fn resample(rows: &[MetricsRow], last: u64, bins: usize) -> Vec<f64> {
    let mut sum = vec![0.0; bins];
    let mut weight = vec![0.0; bins];
    let mut prev_episode = 0u64;
    for r in rows {
        let n = r.episode.saturating_sub(prev_episode).max(1) as f64;
        prev_episode = r.episode;
        let b = (((r.episode.max(1) - 1) * bins as u64) / last.max(1)).min(bins as u64 - 1);
        sum[b as usize] += r.ret * n;
        weight[b as usize] += n;
    }
    let mut out = Vec::with_capacity(bins);
    let mut last_value = rows.first().map_or(0.0, |r| r.ret);
    for (s, w) in sum.iter().zip(&weight) {
        if *w > 0.0 {
            last_value = s / w;
        }
        out.push(last_value);
    }
    out
}

/// A sweep: per grid point, each seed's curve resampled to common episodes, then the mean
/// over seeds (smoothed) with a band of one standard deviation.
pub fn sweep_figure(dir: &Path) -> Result<Figure> {
    let manifest = Manifest::read(dir)?;
    let spec = &manifest.sweep;
    let rows = read_runs(&dir.join(RUNS_CSV), spec).with_context(|| {
        format!(
            "{} has no sweep table yet; plot it when the sweep has finished",
            dir.display()
        )
    })?;
    let mut per_point: Vec<(usize, Vec<Vec<MetricsRow>>)> = Vec::new();
    for r in &rows {
        let metrics = rows_of(&dir.join(&r.run_dir))?;
        match per_point.iter_mut().find(|(p, _)| *p == r.point) {
            Some((_, runs)) => runs.push(metrics),
            None => per_point.push((r.point, vec![metrics])),
        }
    }
    let last = per_point
        .iter()
        .flat_map(|(_, runs)| runs.iter())
        .filter_map(|m| m.last().map(|r| r.episode))
        .max()
        .unwrap_or(1);
    let bins = BINS.min(last as usize).max(1);
    let x: Vec<f64> = (0..bins)
        .map(|b| ((b + 1) as f64 * last as f64 / bins as f64).round())
        .collect();
    let w = window(bins);
    let points = spec.points();
    let mut curves = Vec::new();
    for (point, runs) in &per_point {
        let resampled: Vec<Vec<f64>> = runs.iter().map(|m| resample(m, last, bins)).collect();
        let n = resampled.len() as f64;
        let mean: Vec<f64> = (0..bins)
            .map(|b| resampled.iter().map(|r| r[b]).sum::<f64>() / n)
            .collect();
        let std: Vec<f64> = (0..bins)
            .map(|b| {
                let var = resampled
                    .iter()
                    .map(|r| (r[b] - mean[b]).powi(2))
                    .sum::<f64>()
                    / n;
                var.sqrt()
            })
            .collect();
        let (m, s) = (smooth(&mean, w), smooth(&std, w));
        let label = spec.point_label(&points[*point]);
        curves.push(Curve {
            label: if runs.len() > 1 {
                format!("{label} ({} seeds)", runs.len())
            } else {
                label
            },
            x: x.clone(),
            band: (runs.len() > 1).then(|| {
                (
                    m.iter().zip(&s).map(|(a, b)| a - b).collect(),
                    m.iter().zip(&s).map(|(a, b)| a + b).collect(),
                )
            }),
            y: m,
        });
    }
    Ok(Figure {
        title: format!("{} · mean over seeds ± 1 std", spec.name),
        curves,
        raw: None,
        epsilon: None,
        smoothing: w,
    })
}

/// Several run folders in one figure: each run's smoothed mean.
pub fn runs_figure(dirs: &[&Path]) -> Result<Figure> {
    let mut curves = Vec::new();
    let mut smoothing = 1;
    for d in dirs {
        let one = run_figure(d)?;
        smoothing = smoothing.max(one.smoothing);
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
        MetricsRow {
            episode,
            steps: 0,
            ret,
            ret_min: ret,
            ret_max: ret,
            length: 0.0,
            success: 0.0,
            epsilon: 0.0,
            alpha: 0.0,
            eval_return: None,
            eval_success: None,
            q_rmse: None,
            loss: None,
            wall_s: 0.0,
        }
    }

    #[test]
    fn resampling_weights_windows_by_their_episodes() {
        // One window of 3 episodes at -3, then single episodes.
        let rows = [row(3, -3.0), row(4, 1.0), row(5, 2.0), row(6, 3.0)];
        let r = resample(&rows, 6, 2);
        assert_eq!(r, [-3.0, 2.0]);
        // Empty bins repeat the value before.
        let r = resample(&[row(1, 5.0), row(4, 1.0)], 4, 4);
        assert_eq!(r, [5.0, 5.0, 5.0, 1.0]);
    }
}
