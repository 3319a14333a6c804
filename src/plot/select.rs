//! What a plot draws of the run folders: which column of `metrics.csv` (or its cumulative
//! mean from episode 1), against what (episodes, steps, seconds), over which stretch, how
//! smoothed and with which band. The reports plot all of these, not only training return.

use anyhow::{Result, bail};

use crate::io::MetricsRow;

/// A column of `metrics.csv`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Column {
    Return,
    Length,
    Success,
    EvalReturn,
    EvalSuccess,
    EvalLength,
    QRmse,
    QRmseReachable,
    Loss,
    Epsilon,
    Alpha,
}

impl Column {
    pub const ALL: [Column; 11] = [
        Column::Return,
        Column::Length,
        Column::Success,
        Column::EvalReturn,
        Column::EvalSuccess,
        Column::EvalLength,
        Column::QRmse,
        Column::QRmseReachable,
        Column::Loss,
        Column::Epsilon,
        Column::Alpha,
    ];

    /// Its name on the command line (and in `metrics.csv`).
    pub fn name(self) -> &'static str {
        match self {
            Column::Return => "return",
            Column::Length => "length",
            Column::Success => "success",
            Column::EvalReturn => "eval_return",
            Column::EvalSuccess => "eval_success",
            Column::EvalLength => "eval_length",
            Column::QRmse => "q_rmse",
            Column::QRmseReachable => "q_rmse_reachable",
            Column::Loss => "loss",
            Column::Epsilon => "epsilon",
            Column::Alpha => "alpha",
        }
    }

    /// Its name on an axis.
    fn title(self) -> &'static str {
        match self {
            Column::Return => "return",
            Column::Length => "steps per episode",
            Column::Success => "success rate",
            Column::EvalReturn => "evaluation return",
            Column::EvalSuccess => "evaluation success rate",
            Column::EvalLength => "evaluation steps per episode",
            Column::QRmse => "RMSE of Q against Q*",
            Column::QRmseReachable => "RMSE of Q against Q*, states acted in",
            Column::Loss => "loss",
            Column::Epsilon => "epsilon",
            Column::Alpha => "alpha",
        }
    }

    /// The row's value, if the row has one (evaluations and losses are on some rows only).
    pub fn value(self, r: &MetricsRow) -> Option<f64> {
        let v = match self {
            Column::Return => Some(r.ret),
            Column::Length => Some(r.length),
            Column::Success => Some(r.success),
            Column::EvalReturn => r.eval_return,
            Column::EvalSuccess => r.eval_success,
            Column::EvalLength => r.eval_length,
            Column::QRmse => r.q_rmse,
            Column::QRmseReachable => r.q_rmse_reachable,
            Column::Loss => r.loss,
            Column::Epsilon => Some(r.epsilon),
            Column::Alpha => Some(r.alpha),
        };
        v.filter(|v| v.is_finite())
    }

    /// An evaluation's figure: `eval.csv` has every one (see [`crate::io::read_evaluations`]).
    pub fn of_evaluation(self) -> bool {
        matches!(
            self,
            Column::EvalReturn
                | Column::EvalSuccess
                | Column::EvalLength
                | Column::QRmse
                | Column::QRmseReachable
        )
    }

    /// A mean over the episodes of each row's window (so a cumulative mean weighs a row by
    /// its episodes); evaluations and losses are one figure per row.
    pub fn per_episode(self) -> bool {
        matches!(
            self,
            Column::Return | Column::Length | Column::Success | Column::Epsilon | Column::Alpha
        )
    }

    /// What to do when a run has none of it.
    fn missing_hint(self) -> &'static str {
        match self {
            Column::EvalReturn | Column::EvalSuccess | Column::EvalLength => {
                "it evaluates only with eval.every set (--set eval.every=100)"
            }
            Column::QRmse | Column::QRmseReachable => {
                "it is measured at evaluations of tabular runs with a model (eval.every)"
            }
            Column::Loss => "only model agents (rbf_q, dqn, reinforce) log a loss",
            _ => "it has no finished episodes yet",
        }
    }
}

/// What a plot draws on its y axis.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Metric {
    pub column: Column,
    /// The mean from the first episode up to each point (report 000's "average reward").
    pub cumulative: bool,
}

impl Metric {
    pub const RETURN: Metric = Metric {
        column: Column::Return,
        cumulative: false,
    };

    /// `return`, `eval_success`, `cumulative_return`, ...
    pub fn parse(name: &str) -> Result<Metric> {
        let (cumulative, base) = match name.strip_prefix("cumulative_") {
            Some(base) => (true, base),
            None => (false, name),
        };
        match Column::ALL.iter().find(|c| c.name() == base) {
            Some(&column) => Ok(Metric { column, cumulative }),
            None => {
                let names: Vec<&str> = Column::ALL.iter().map(|c| c.name()).collect();
                bail!(
                    "`{name}` is not a metric; choose {} (or cumulative_ before one of them, \
                     such as cumulative_return)",
                    names.join(", ")
                )
            }
        }
    }

    pub fn title(&self) -> String {
        if self.cumulative {
            format!("cumulative mean {}", self.column.title())
        } else {
            self.column.title().to_string()
        }
    }
}

/// What a plot draws on its x axis.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum XAxis {
    #[default]
    Episode,
    Steps,
    /// Wall-clock seconds since the run began.
    WallS,
}

impl XAxis {
    pub fn parse(name: &str) -> Result<XAxis> {
        Ok(match name {
            "episode" | "episodes" => XAxis::Episode,
            "steps" | "step" => XAxis::Steps,
            "wall_s" | "seconds" => XAxis::WallS,
            other => bail!("`{other}` is not an x axis; choose episode, steps or wall_s"),
        })
    }

    pub fn title(self) -> &'static str {
        match self {
            XAxis::Episode => "episode",
            XAxis::Steps => "environment steps",
            XAxis::WallS => "seconds",
        }
    }

    pub fn value(self, r: &MetricsRow) -> f64 {
        match self {
            XAxis::Episode => r.episode as f64,
            XAxis::Steps => r.steps as f64,
            XAxis::WallS => r.wall_s,
        }
    }
}

/// The band drawn around a curve.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Band {
    /// A run's lowest and highest return in each logging window.
    MinMax,
    /// One standard deviation over a sweep point's seeds.
    Std,
    None,
}

impl Band {
    pub fn parse(name: &str) -> Result<Band> {
        Ok(match name {
            "min-max" | "minmax" => Band::MinMax,
            "std" => Band::Std,
            "none" => Band::None,
            other => bail!("`{other}` is not a band; choose min-max, std or none"),
        })
    }
}

/// Everything `rltui plot` can be asked, with the defaults of a plain `rltui plot DIR`.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct PlotOptions {
    pub metric: Option<Metric>,
    pub x: XAxis,
    /// The stretch of x drawn (after cumulative means, which count from the start).
    pub from: Option<f64>,
    pub to: Option<f64>,
    /// Points in the trailing mean; absent: about a fiftieth of the curve; 1: none.
    pub smooth: Option<usize>,
    /// Absent: min-max for one run's return, std for a sweep point with several seeds.
    pub band: Option<Band>,
    /// Report 000's figures: the highest and lowest value so far beside the cumulative mean.
    pub extremes: bool,
}

impl PlotOptions {
    pub fn metric(&self) -> Metric {
        self.metric.unwrap_or(Metric::RETURN)
    }

    /// Checks that the options go together.
    pub fn check(&self) -> Result<()> {
        if let (Some(from), Some(to)) = (self.from, self.to)
            && from >= to
        {
            bail!("--from ({from}) must be below --to ({to})");
        }
        if self.smooth == Some(0) {
            bail!("--smooth 0 averages nothing; give 1 for no smoothing, or more points");
        }
        if self.extremes && self.metric.is_some_and(|m| m.cumulative) {
            bail!(
                "--extremes draws the cumulative mean itself; give the plain metric, such as --metric return"
            );
        }
        Ok(())
    }

    /// Whether x is inside the stretch asked for.
    pub fn keeps(&self, x: f64) -> bool {
        self.from.is_none_or(|f| x >= f) && self.to.is_none_or(|t| x <= t)
    }
}

/// One run's points of a metric: x, the value, and the episodes the row stands for.
#[derive(Clone, Debug, PartialEq)]
pub struct Series {
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    /// What each point weighs in a mean over several of them: the episodes of its row's
    /// window for per-episode columns, 1 for evaluations and losses.
    pub weight: Vec<f64>,
    /// The lowest and highest return of each row's window (return rows only).
    pub min_max: Option<(Vec<f64>, Vec<f64>)>,
}

/// The series of `metric` in `rows`, cumulative means taken from the first row, or an error
/// naming the run and why it has none.
pub fn series(rows: &[MetricsRow], metric: Metric, x: XAxis, run: &str) -> Result<Series> {
    let column = metric.column;
    let mut out = Series {
        x: Vec::new(),
        y: Vec::new(),
        weight: Vec::new(),
        min_max: None,
    };
    let (mut sum, mut weight) = (0.0, 0.0);
    let mut prev_episode = 0u64;
    let mut lo = Vec::new();
    let mut hi = Vec::new();
    for r in rows {
        let episodes = r.episode.saturating_sub(prev_episode).max(1) as f64;
        prev_episode = r.episode;
        let Some(v) = column.value(r) else {
            continue;
        };
        let w = if column.per_episode() { episodes } else { 1.0 };
        let y = if metric.cumulative {
            sum += v * w;
            weight += w;
            sum / weight
        } else {
            v
        };
        out.x.push(x.value(r));
        out.y.push(y);
        out.weight.push(w);
        lo.push(r.ret_min);
        hi.push(r.ret_max);
    }
    if out.y.is_empty() {
        bail!(
            "{run} has no {} to plot: {}",
            column.name(),
            column.missing_hint()
        );
    }
    if column == Column::Return && !metric.cumulative && lo.iter().zip(&hi).any(|(a, b)| b > a) {
        out.min_max = Some((lo, hi));
    }
    Ok(out)
}

/// The highest and lowest value so far at each point (report 000's maximum and minimum
/// reward): of each window's extremes for returns, of the values themselves otherwise.
pub fn running_extremes(s: &Series) -> (Vec<f64>, Vec<f64>) {
    let (lows, highs): (Vec<f64>, Vec<f64>) = match &s.min_max {
        Some((lo, hi)) => (lo.clone(), hi.clone()),
        None => (s.y.clone(), s.y.clone()),
    };
    let mut max = f64::NEG_INFINITY;
    let mut min = f64::INFINITY;
    let run_max = highs
        .iter()
        .map(|v| {
            max = max.max(*v);
            max
        })
        .collect();
    let run_min = lows
        .iter()
        .map(|v| {
            min = min.min(*v);
            min
        })
        .collect();
    (run_max, run_min)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(episode: u64, ret: f64, eval: Option<f64>) -> MetricsRow {
        MetricsRow {
            steps: episode * 10,
            ret_min: ret - 1.0,
            ret_max: ret + 1.0,
            eval_return: eval,
            ..MetricsRow::of_return(episode, ret)
        }
    }

    #[test]
    fn a_cumulative_mean_weighs_each_window_by_its_episodes() {
        // A window of 3 episodes at 0, then one episode at 4: the mean of 4 episodes is 1.
        let rows = [row(3, 0.0, None), row(4, 4.0, None)];
        let m = Metric::parse("cumulative_return").unwrap();
        let s = series(&rows, m, XAxis::Steps, "r").unwrap();
        assert_eq!(s.y, [0.0, 1.0]);
        assert_eq!(s.x, [30.0, 40.0]);
        assert!(s.min_max.is_none());
    }

    #[test]
    fn sparse_columns_keep_their_rows_only_and_say_why_when_there_are_none() {
        let rows = [row(1, 0.0, None), row(2, 0.0, Some(5.0)), row(3, 0.0, None)];
        let s = series(
            &rows,
            Metric::parse("eval_return").unwrap(),
            XAxis::Episode,
            "r",
        );
        assert_eq!(s.unwrap().x, [2.0]);
        let e = series(
            &rows[..1],
            Metric::parse("eval_return").unwrap(),
            XAxis::Episode,
            "r",
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("eval.every"), "{e}");
    }

    #[test]
    fn running_extremes_follow_the_windows_edges() {
        let rows = [row(1, 0.0, None), row(2, 5.0, None), row(3, 1.0, None)];
        let s = series(&rows, Metric::RETURN, XAxis::Episode, "r").unwrap();
        let (max, min) = running_extremes(&s);
        assert_eq!(max, [1.0, 6.0, 6.0]);
        assert_eq!(min, [-1.0, -1.0, -1.0]);
    }

    #[test]
    fn names_parse_and_wrong_ones_list_the_choices() {
        assert_eq!(Metric::parse("q_rmse").unwrap().column, Column::QRmse);
        let e = Metric::parse("reward").unwrap_err().to_string();
        assert!(
            e.contains("eval_return") && e.contains("cumulative_"),
            "{e}"
        );
        assert!(XAxis::parse("time").is_err());
        assert!(Band::parse("iqr").is_err());
    }
}
