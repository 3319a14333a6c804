//! One row of `metrics.csv` and the streamed files' headers: what the trainer writes and
//! every reader (plots, figures, `watch`, a resume) reads back. Columns added later are
//! written after `wall_s`, so an older folder's rows still read, their new cells empty.

use std::fs;
use std::path::Path;

use anyhow::{Context, Result};

/// One line of `metrics.csv`: one episode, or a window of them (means, and min/max of return).
#[derive(Clone, Debug, PartialEq)]
pub struct MetricsRow {
    /// Episodes finished so far (the window's last episode).
    pub episode: u64,
    /// Environment steps so far.
    pub steps: u64,
    pub ret: f64,
    pub ret_min: f64,
    pub ret_max: f64,
    pub length: f64,
    /// Fraction of the window's episodes that succeeded.
    pub success: f64,
    pub epsilon: f64,
    pub alpha: f64,
    /// The latest evaluation, on the row of the episode it happened in.
    pub eval_return: Option<f64>,
    pub eval_success: Option<f64>,
    pub q_rmse: Option<f64>,
    /// The same over the states a learner acts in (written last: older readers and older
    /// folders keep their columns where they were).
    pub q_rmse_reachable: Option<f64>,
    /// The latest evaluation's steps per episode (written last, as `q_rmse_reachable`).
    pub eval_length: Option<f64>,
    /// A model agent's mean update loss over the window (squared TD error, or the network's
    /// loss); empty for tables.
    pub loss: Option<f64>,
    pub wall_s: f64,
}

#[cfg(test)]
impl MetricsRow {
    /// A row of one return and nothing else, for tests to fill in what they look at.
    pub(crate) fn of_return(episode: u64, ret: f64) -> MetricsRow {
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
            q_rmse_reachable: None,
            eval_length: None,
            loss: None,
            wall_s: 0.0,
        }
    }
}

pub const METRICS_HEADER: &str = "episode,steps,return,return_min,return_max,length,success,epsilon,alpha,eval_return,eval_success,q_rmse,loss,wall_s,q_rmse_reachable,eval_length";
pub const EVENTS_HEADER: &str = "episode,steps,event,key,old,new,wall_s";
pub const EVAL_HEADER: &str = "episode,steps,episodes,mean_return,std_return,mean_length,success_rate,q_rmse,wall_s,q_rmse_reachable";

/// The complete rows of a `metrics.csv` (one another process may still be writing: a last
/// line without its newline is left for the next read).
pub fn read_metrics(path: &Path) -> Result<Vec<MetricsRow>> {
    let text =
        fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    let complete = text.rfind('\n').map_or("", |end| &text[..end]);
    Ok(complete
        .lines()
        .skip(1)
        .filter_map(parse_metrics_line)
        .collect())
}

/// Every evaluation of `eval.csv` as a row carrying only what an evaluation measures (its
/// episode, steps, seconds and figures; the training columns NaN), or `None` when the run
/// folder has no `eval.csv`.
///
/// Why not `metrics.csv`'s evaluation cells: a row holds one evaluation, the latest of its
/// window, so evaluations every 50 steps in episodes of 150 left two in three out, and an
/// evaluation after a row was written waited for the next one. `eval.csv` has each.
pub fn read_evaluations(path: &Path) -> Option<Vec<MetricsRow>> {
    let text = fs::read_to_string(path).ok()?;
    let complete = text.rfind('\n').map_or("", |end| &text[..end]);
    Some(
        complete
            .lines()
            .skip(1)
            .filter_map(parse_eval_line)
            .collect(),
    )
}

fn parse_eval_line(line: &str) -> Option<MetricsRow> {
    let num = |f: Option<&str>| f.and_then(|v| v.parse::<f64>().ok());
    let mut f = line.split(',');
    let episode = f.next()?.parse().ok()?;
    let steps = f.next()?.parse().ok()?;
    let _episodes = f.next()?;
    let mean = num(f.next())?;
    let _std = f.next()?;
    let length = num(f.next());
    let success = num(f.next());
    let q_rmse = num(f.next());
    let wall_s = num(f.next()).unwrap_or(0.0);
    let q_rmse_reachable = num(f.next());
    Some(MetricsRow {
        episode,
        steps,
        ret: f64::NAN,
        ret_min: f64::NAN,
        ret_max: f64::NAN,
        length: f64::NAN,
        success: f64::NAN,
        epsilon: f64::NAN,
        alpha: f64::NAN,
        eval_return: Some(mean),
        eval_success: success,
        q_rmse,
        q_rmse_reachable,
        eval_length: length,
        loss: None,
        wall_s,
    })
}

/// One `metrics.csv` line, or `None` for anything else (a header, a torn line).
pub fn parse_metrics_line(line: &str) -> Option<MetricsRow> {
    let num = |f: Option<&str>| f.and_then(|v| v.parse::<f64>().ok());
    let mut f = line.split(',');
    Some(MetricsRow {
        episode: f.next()?.parse().ok()?,
        steps: f.next()?.parse().ok()?,
        ret: num(f.next())?,
        ret_min: num(f.next())?,
        ret_max: num(f.next())?,
        length: num(f.next())?,
        success: num(f.next())?,
        epsilon: num(f.next())?,
        alpha: num(f.next())?,
        eval_return: num(f.next()),
        eval_success: num(f.next()),
        q_rmse: num(f.next()),
        loss: num(f.next()),
        wall_s: num(f.next()).unwrap_or(0.0),
        q_rmse_reachable: num(f.next()),
        eval_length: num(f.next()),
    })
}
