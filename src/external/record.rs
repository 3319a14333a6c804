//! What a program's run leaves in its folder, written by rltui alone: a metrics row per
//! episode (rltui's columns, then the program's own), the Q-table files, `program.json`.

use std::path::PathBuf;

use anyhow::Result;

use crate::agent::QTable;
use crate::io::{MetricsRow, RunDir};
use crate::train::protocol::Format;
use crate::train::stats::{Chunk, Rolling};

/// The metric names that fill rltui's own columns rather than columns of their own.
const OWN_COLUMNS: [&str; 4] = ["epsilon", "alpha", "loss", "success"];

/// The episodes so far, as the folder and the screen count them.
pub(super) struct Tally {
    pub episodes: u64,
    pub steps: u64,
    pub last100: Rolling,
    /// Since the last progress event.
    pub chunk: Chunk,
    pub last_return: Option<f64>,
    pub epsilon: f64,
    pub alpha: f64,
    pub loss: Option<f64>,
    /// The program's own metric columns (fixed at its first episode), and names met later
    /// that have none.
    pub columns: Option<Vec<String>>,
    pub unrecorded: Vec<String>,
}

impl Tally {
    pub fn new() -> Tally {
        Tally {
            episodes: 0,
            steps: 0,
            last100: Rolling::new(100),
            chunk: Chunk::default(),
            last_return: None,
            epsilon: 0.0,
            alpha: 0.0,
            loss: None,
            columns: None,
            unrecorded: Vec::new(),
        }
    }
}

/// The value a parameter or metric has under any of its usual names.
fn named<'a>(pairs: impl Iterator<Item = (&'a str, f64)>, names: &[&str]) -> Option<f64> {
    let pairs: Vec<(&str, f64)> = pairs.collect();
    names
        .iter()
        .find_map(|n| pairs.iter().find(|(k, _)| k == n).map(|(_, v)| *v))
}

/// One finished episode into the folder and the tally. Returns the names of metrics that
/// first came after the columns were fixed (to say once each).
#[allow(clippy::too_many_arguments)]
pub(super) fn episode(
    run: &mut RunDir,
    tally: &mut Tally,
    declared: &[String],
    ret: f64,
    len: u64,
    metrics: &[(String, Option<f64>)],
    params: &[(String, f64)],
    wall_s: f64,
) -> Result<Vec<String>> {
    let mut fresh = Vec::new();
    if tally.columns.is_none() {
        let mut cols: Vec<String> = declared
            .iter()
            .filter(|n| !OWN_COLUMNS.contains(&n.as_str()))
            .cloned()
            .collect();
        for (k, _) in metrics {
            if !OWN_COLUMNS.contains(&k.as_str()) && !cols.contains(k) {
                cols.push(k.clone());
            }
        }
        if !cols.is_empty() {
            run.widen_metrics(&cols)?;
        }
        tally.columns = Some(cols);
    }
    let cols = tally.columns.as_deref().unwrap_or_default();
    for (k, _) in metrics {
        if !OWN_COLUMNS.contains(&k.as_str()) && !cols.contains(k) && !tally.unrecorded.contains(k)
        {
            tally.unrecorded.push(k.clone());
            fresh.push(k.clone());
        }
    }
    let finite = |v: Option<f64>| v.filter(|x| x.is_finite());
    let metric = |names: &[&str]| {
        named(
            metrics
                .iter()
                .filter_map(|(k, v)| Some((k.as_str(), finite(*v)?))),
            names,
        )
    };
    let param = |names: &[&str]| named(params.iter().map(|(k, v)| (k.as_str(), *v)), names);
    if let Some(e) = metric(&["epsilon", "exploration_rate"])
        .or_else(|| param(&["epsilon", "exploration_rate", "eps"]))
    {
        tally.epsilon = e;
    }
    if let Some(a) =
        metric(&["alpha", "learning_rate"]).or_else(|| param(&["alpha", "learning_rate", "lr"]))
    {
        tally.alpha = a;
    }
    let loss = metric(&["loss"]);
    if loss.is_some() {
        tally.loss = loss;
    }
    let success = metric(&["success"]).unwrap_or(0.0);
    tally.episodes += 1;
    // Saturated, never wrapped: a program's absurd length must not make the count small.
    tally.steps = tally.steps.saturating_add(len);
    tally.chunk.push(ret, len, success >= 0.5);
    if ret.is_finite() {
        tally.last100.push(ret);
    }
    tally.last_return = Some(ret);
    let row = MetricsRow {
        episode: tally.episodes,
        steps: tally.steps,
        ret,
        ret_min: ret,
        ret_max: ret,
        length: len as f64,
        success,
        epsilon: tally.epsilon,
        alpha: tally.alpha,
        eval_return: None,
        eval_success: None,
        q_rmse: None,
        q_rmse_reachable: None,
        eval_length: None,
        loss,
        wall_s,
    };
    let extra: Vec<Option<f64>> = cols
        .iter()
        .map(|c| metrics.iter().find(|(k, _)| k == c).and_then(|(_, v)| *v))
        .collect();
    run.metrics_row_with(&row, &extra)?;
    Ok(fresh)
}

/// The table as rltui holds it: rows of actions, whatever the program's shape.
pub(super) fn as_qtable(shape: &[usize], values: Vec<f64>) -> Option<QTable> {
    let (&actions, states) = shape.split_last()?;
    QTable::from_values(states.iter().product(), actions, values)
}

/// Writes the table as the program shaped it: `.npy` keeps its shape, so numpy reads back
/// exactly the array the program registered; `.csv` and `.json` need an environment rltui
/// knows and a table of its states.
pub(super) fn write_table(
    dir: &std::path::Path,
    name: &str,
    format: Format,
    shape: &[usize],
    q: &QTable,
    spec: Option<&crate::env::EnvSpec>,
) -> Result<PathBuf> {
    let path = dir.join(name);
    match format {
        Format::Npy => {
            crate::io::write_atomic(&path, &crate::io::npy::to_bytes(shape, q.values()))?;
        }
        _ => {
            let spec = spec
                .filter(|s| s.n_states() == Some(q.n_states()) && s.n_actions() == q.n_actions());
            let Some(spec) = spec else {
                anyhow::bail!(
                    "the program's table can be exported as .npy only (a .{} needs an environment rltui knows, and a table of its states)",
                    format.extension()
                );
            };
            let map = crate::train::StateMap::Identity {
                n_states: q.n_states(),
            };
            let ctx = map.table_context(spec, "the program's table");
            crate::io::table_file::write(&path, q, format, &ctx)?;
        }
    }
    Ok(path)
}
