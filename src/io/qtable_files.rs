//! The Q-table in the three formats users hand around: `.npy` (numpy), `.csv` (one row per
//! state, its coordinates, one column per action) and `.json` (metadata and values).

use serde::Serialize;

use crate::agent::QTable;

/// What the files say about where a table comes from.
pub struct TableMeta<'a> {
    pub env: &'a str,
    pub kwargs: &'a serde_json::Map<String, serde_json::Value>,
    pub action_names: &'a [&'a str],
    /// Shape without the action axis.
    pub shape: &'a [usize],
    /// Names of the state coordinates (observation names, or `state`).
    pub coord_names: &'a [&'a str],
    /// Each state's coordinates (bin centres, or the state index).
    pub coords: &'a dyn Fn(usize) -> Vec<f64>,
}

pub fn to_csv(q: &QTable, meta: &TableMeta) -> String {
    let mut out = String::new();
    let header: Vec<String> = meta
        .coord_names
        .iter()
        .map(|s| s.to_string())
        .chain(meta.action_names.iter().map(|a| format!("q_{a}")))
        .collect();
    out.push_str(&header.join(","));
    out.push('\n');
    for s in 0..q.n_states() {
        let fields: Vec<String> = (meta.coords)(s)
            .iter()
            .chain(q.row(s))
            .map(|v| v.to_string())
            .collect();
        out.push_str(&fields.join(","));
        out.push('\n');
    }
    out
}

#[derive(Serialize)]
struct JsonTable<'a> {
    rltui_version: &'a str,
    env: &'a str,
    kwargs: &'a serde_json::Map<String, serde_json::Value>,
    shape: Vec<usize>,
    action_names: &'a [&'a str],
    values: &'a [f64],
}

pub fn to_json(q: &QTable, meta: &TableMeta) -> String {
    let mut shape = meta.shape.to_vec();
    shape.push(q.n_actions());
    serde_json::to_string(&JsonTable {
        rltui_version: env!("CARGO_PKG_VERSION"),
        env: meta.env,
        kwargs: meta.kwargs,
        shape,
        action_names: meta.action_names,
        values: q.values(),
    })
    .expect("a table serialises")
}
