//! The numbers a figure's table reports for each grid point, over its seeds: what the
//! training curve ends at, the final evaluation, the training log at given episodes, or a
//! planner's path. Each comes from the run folders alone, so a table can be made again from
//! a figure folder without training.

use std::path::Path;

use anyhow::{Context, Result};

use super::spec::{FigureSpec, MeasureKind};
use crate::io::{MetricsRow, read_evaluations, read_metrics};
use crate::plot::{Metric, XAxis, series};
use crate::train::Summary;

/// A figure over one grid point's seeds.
#[derive(Clone, Debug, PartialEq)]
pub struct Spread {
    pub mean: f64,
    pub std: f64,
    pub n: usize,
}

impl Spread {
    pub fn of(values: &[f64]) -> Option<Spread> {
        let v: Vec<f64> = values.iter().copied().filter(|v| v.is_finite()).collect();
        if v.is_empty() {
            return None;
        }
        let n = v.len() as f64;
        let mean = v.iter().sum::<f64>() / n;
        let std = (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n).sqrt();
        Some(Spread {
            mean,
            std,
            n: v.len(),
        })
    }

    /// `mean ± std` with the decimals the size of the numbers wants.
    pub fn show(&self) -> String {
        // Counts (episodes trained) as the whole numbers they are: `300`, not `300.0`.
        if self.mean.fract() == 0.0 && self.std == 0.0 {
            return self.show_with(|v| format!("{v:.0}"));
        }
        let d = decimals(self.mean.abs().max(self.std));
        self.show_with(|v| format!("{v:.d$}"))
    }

    /// `mean ± std` (the mean alone for one seed), each number written by `number`.
    pub fn show_with(&self, number: impl Fn(f64) -> String) -> String {
        if self.n > 1 {
            format!("{} ± {}", number(self.mean), number(self.std))
        } else {
            number(self.mean)
        }
    }
}

fn decimals(v: f64) -> usize {
    match v {
        v if v >= 100.0 => 1,
        v if v >= 1.0 => 2,
        _ => 3,
    }
}

/// The metric a `final` table reports, at the end of one run: a cumulative mean's last
/// value; the mean over the last `window` episodes of a per-episode column; the last value
/// of an evaluation or a loss.
pub fn final_value(rows: &[MetricsRow], metric: Metric, window: u64) -> Option<f64> {
    let s = series(rows, metric, XAxis::Episode, "").ok()?;
    let last = *s.y.last()?;
    if metric.cumulative || !metric.column.per_episode() {
        return Some(last);
    }
    let end = *s.x.last()?;
    let (mut sum, mut weight) = (0.0, 0.0);
    for ((x, y), w) in s.x.iter().zip(&s.y).zip(&s.weight).rev() {
        if *x <= end - window as f64 {
            break;
        }
        sum += y * w;
        weight += w;
    }
    (weight > 0.0).then(|| sum / weight)
}

/// The mean return over the `window` episodes up to `episode` (rows whose window ends in
/// that stretch), as the reports' training logs print it every N episodes.
pub fn mean_at(rows: &[MetricsRow], episode: u64, window: u64) -> Option<f64> {
    let (mut sum, mut weight, mut prev) = (0.0, 0.0, 0u64);
    for r in rows {
        let n = r.episode.saturating_sub(prev) as f64;
        prev = r.episode;
        if r.episode > episode {
            break;
        }
        if r.episode + window > episode {
            sum += r.ret * n;
            weight += n;
        }
    }
    (weight > 0.0 && prev >= episode).then(|| sum / weight)
}

/// Seconds since the run began at the first row that reaches `episode`.
pub fn elapsed_at(rows: &[MetricsRow], episode: u64) -> Option<f64> {
    rows.iter().find(|r| r.episode >= episode).map(|r| r.wall_s)
}

/// The mean seconds per episode over the `window` episodes up to `episode`: the clock's
/// advance between the rows that bound the stretch, over the episodes between them.
pub fn seconds_per_episode(rows: &[MetricsRow], episode: u64, window: u64) -> Option<f64> {
    let end = rows.iter().find(|r| r.episode >= episode)?;
    let start_episode = episode.saturating_sub(window);
    let (from_episode, from_wall) = rows
        .iter()
        .rev()
        .find(|r| r.episode <= start_episode)
        .map_or((0, 0.0), |r| (r.episode, r.wall_s));
    let n = end.episode.saturating_sub(from_episode);
    (n > 0).then(|| (end.wall_s - from_wall) / n as f64)
}

/// One run's folder, read once for every measure.
pub struct RunData {
    pub rows: Vec<MetricsRow>,
    /// `eval.csv`'s evaluations, each one (empty where the run evaluated none).
    pub evals: Vec<MetricsRow>,
    pub summary: Summary,
}

impl RunData {
    pub fn read(dir: &Path) -> Result<RunData> {
        let rows = read_metrics(&dir.join("metrics.csv"))?;
        let path = dir.join("summary.json");
        let text = std::fs::read_to_string(&path)
            .with_context(|| format!("cannot read {}", path.display()))?;
        let summary = serde_json::from_str(&text)
            .with_context(|| format!("{} is damaged", path.display()))?;
        let evals = read_evaluations(&dir.join("eval.csv")).unwrap_or_default();
        Ok(RunData {
            rows,
            evals,
            summary,
        })
    }

    /// The rows `metric` is read from: every evaluation for an evaluation's figure (the
    /// last one is the final evaluation), the training log otherwise.
    pub fn rows_for(&self, metric: Metric) -> &[MetricsRow] {
        if metric.column.of_evaluation() && !self.evals.is_empty() {
            &self.evals
        } else {
            &self.rows
        }
    }
}

/// The columns of a table of this kind (beside the grid point's name and the report's).
pub fn columns(spec: &FigureSpec, metrics: &[Metric]) -> Vec<String> {
    match spec.table.measure {
        MeasureKind::Final => {
            let mut cols: Vec<String> = metrics
                .iter()
                .map(|m| {
                    if m.cumulative || !m.column.per_episode() {
                        format!("final {}", m.title())
                    } else {
                        format!("{}, last {} episodes", m.title(), spec.table.window)
                    }
                })
                .collect();
            cols.push("test mean return".into());
            cols.push("episodes trained".into());
            cols
        }
        MeasureKind::Eval => {
            let mut cols = vec![
                "eval mean return".to_string(),
                "eval mean length".to_string(),
                "eval success rate".to_string(),
            ];
            cols.push("penalties per episode".to_string());
            cols
        }
        MeasureKind::At => vec![format!(
            "mean return of the last {} episodes",
            spec.table.window
        )],
        MeasureKind::Path => vec!["state".into(), "action".into()],
    }
}

/// One grid point's figures for the columns of [`columns`] (`Final`, `Eval`).
pub fn point_figures(
    spec: &FigureSpec,
    metrics: &[Metric],
    runs: &[RunData],
) -> Vec<Option<Spread>> {
    match spec.table.measure {
        MeasureKind::Final => {
            let mut figures: Vec<Option<Spread>> = metrics
                .iter()
                .map(|m| {
                    let v: Vec<f64> = runs
                        .iter()
                        .filter_map(|r| final_value(r.rows_for(*m), *m, spec.table.window))
                        .collect();
                    Spread::of(&v)
                })
                .collect();
            // The evaluation after training, where the run has one (the reports' test runs).
            let test: Vec<f64> = runs
                .iter()
                .filter_map(|r| r.summary.eval.as_ref().map(|e| e.mean_return))
                .collect();
            figures.push(Spread::of(&test));
            // Runs that stop early (a target reached) end their curves there.
            let episodes: Vec<f64> = runs.iter().map(|r| r.summary.episodes as f64).collect();
            figures.push(Spread::of(&episodes));
            figures
        }
        MeasureKind::Eval => {
            let pick = |f: &dyn Fn(&crate::train::eval::EvalResult) -> Option<f64>| {
                let v: Vec<f64> = runs
                    .iter()
                    .filter_map(|r| r.summary.eval.as_ref().and_then(f))
                    .collect();
                Spread::of(&v)
            };
            vec![
                pick(&|e| Some(e.mean_return)),
                pick(&|e| Some(e.mean_length)),
                pick(&|e| Some(e.success_rate)),
                pick(&|e| e.penalties_per_episode),
            ]
        }
        MeasureKind::At | MeasureKind::Path => Vec::new(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(episode: u64, ret: f64) -> MetricsRow {
        MetricsRow::of_return(episode, ret)
    }

    #[test]
    fn a_log_line_is_the_mean_of_the_window_before_it() {
        let mut timed: Vec<MetricsRow> = (1..=4).map(|e| row(e * 10, 0.0)).collect();
        for (i, r) in timed.iter_mut().enumerate() {
            r.wall_s = (i + 1) as f64 * 2.0;
        }
        // 10 episodes took 2 s: 0.2 s each; at episode 30, 6 s had passed.
        assert_eq!(seconds_per_episode(&timed, 30, 10), Some(0.2));
        assert_eq!(seconds_per_episode(&timed, 20, 20), Some(0.2));
        assert_eq!(elapsed_at(&timed, 30), Some(6.0));
        assert_eq!(elapsed_at(&timed, 50), None);
        let rows: Vec<MetricsRow> = (1..=300).map(|e| row(e, e as f64)).collect();
        // Episodes 101..=200 average 150.5.
        assert_eq!(mean_at(&rows, 200, 100), Some(150.5));
        assert_eq!(mean_at(&rows, 301, 100), None, "past the run's end");
        // Windows of 50 episodes per row weigh by their episodes.
        let rows = vec![row(50, 1.0), row(100, 3.0), row(150, 5.0)];
        assert_eq!(mean_at(&rows, 150, 100), Some(4.0));
    }

    #[test]
    fn a_final_figure_is_the_last_window_or_the_cumulative_mean() {
        let rows: Vec<MetricsRow> = (1..=200)
            .map(|e| row(e, if e > 100 { 2.0 } else { 0.0 }))
            .collect();
        assert_eq!(final_value(&rows, Metric::RETURN, 100), Some(2.0));
        let cum = Metric::parse("cumulative_return").unwrap();
        assert_eq!(final_value(&rows, cum, 100), Some(1.0));
        let s = Spread::of(&[1.0, 3.0]).unwrap();
        assert_eq!(
            (s.mean, s.std, s.show()),
            (2.0, 1.0, "2.00 ± 1.00".to_string())
        );
    }
}
