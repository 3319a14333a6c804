//! Q-table files in the three formats users hand around, both ways:
//!
//! - `.npy`: float64, C order, shape `[bins..., actions]` (discretised) or `[states, actions]`
//!   (tabular), what `numpy.load` gives a Python user;
//! - `.csv`: a header, then one row per state: its index, its coordinates (bin centres, or
//!   what a tabular state stands for, such as Taxi's row, column, passenger and destination)
//!   and one `q_<action>` column per action;
//! - `.json`: where the table comes from (rltui version, env id and kwargs, discretisation,
//!   action names, shape) and the values.
//!
//! A table is only ever read back against a [`TableContext`], the run it is meant for:
//! [`fit`] says in one line what it expected and what it found when the two disagree.

use std::path::Path;

use anyhow::{Context, Result, bail};
use serde::{Deserialize, Serialize};

use super::{npy, write_atomic};
use crate::agent::QTable;
use crate::discretize::DiscretizeMeta;

/// A table file's format, from its extension or `--to`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    Npy,
    Csv,
    Json,
}

impl Format {
    pub const NAMES: &'static str = "npy, csv or json";

    pub fn parse(name: &str) -> Result<Format> {
        match name.trim_start_matches('.').to_ascii_lowercase().as_str() {
            "npy" => Ok(Format::Npy),
            "csv" => Ok(Format::Csv),
            "json" => Ok(Format::Json),
            other => bail!("`{other}` is not a table format; choose {}", Format::NAMES),
        }
    }

    /// The format a path's extension names.
    pub fn of_path(path: &Path) -> Result<Format> {
        let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("");
        if ext.is_empty() {
            bail!(
                "{} has no extension to tell its format; name it .npy, .csv or .json",
                path.display()
            );
        }
        Format::parse(ext).with_context(|| format!("{}", path.display()))
    }

    pub fn extension(self) -> &'static str {
        match self {
            Format::Npy => "npy",
            Format::Csv => "csv",
            Format::Json => "json",
        }
    }
}

/// Where a table's rows come from, as the `.json` format records it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TableMeta {
    pub rltui_version: String,
    pub env: String,
    pub kwargs: serde_json::Map<String, serde_json::Value>,
    /// `None` for a tabular environment.
    pub discretize: Option<DiscretizeMeta>,
    pub action_names: Vec<String>,
    /// The full shape, the action axis last.
    pub shape: Vec<usize>,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct JsonTable {
    #[serde(flatten)]
    meta: TableMeta,
    values: Vec<f64>,
}

/// A row's coordinates from its index.
pub type Coords = Box<dyn Fn(usize) -> Vec<f64> + Send>;

/// The run a table belongs to: what it must fit, and how to label its rows.
pub struct TableContext {
    /// Said in errors: `preset mountaincar_q`, `config run.toml`, `the run`.
    pub label: String,
    pub env: String,
    /// The env id with aliases resolved (`Taxi-v3` and `Taxi-v4` hold the same tables).
    pub canonical_env: String,
    pub kwargs: serde_json::Map<String, serde_json::Value>,
    pub discretize: Option<DiscretizeMeta>,
    pub action_names: Vec<String>,
    /// Shape without the action axis: bins per dimension, or `[states]`.
    pub state_shape: Vec<usize>,
    /// Names of the coordinate columns of the `.csv` format.
    pub coord_names: Vec<String>,
    /// The coordinates of a row (bin centres, or the tabular state's meaning).
    pub coords: Coords,
}

impl TableContext {
    pub fn n_states(&self) -> usize {
        self.state_shape.iter().product()
    }

    pub fn shape(&self) -> Vec<usize> {
        let mut s = self.state_shape.clone();
        s.push(self.action_names.len());
        s
    }

    fn meta(&self) -> TableMeta {
        TableMeta {
            rltui_version: env!("CARGO_PKG_VERSION").to_string(),
            env: self.env.clone(),
            kwargs: self.kwargs.clone(),
            discretize: self.discretize.clone(),
            action_names: self.action_names.clone(),
            shape: self.shape(),
        }
    }
}

/// A table as read from a file, before it is checked against a run.
#[derive(Clone, Debug, PartialEq)]
pub struct LoadedTable {
    pub format: Format,
    pub shape: Vec<usize>,
    pub values: Vec<f64>,
    /// `.json` files say where they come from.
    pub meta: Option<TableMeta>,
    /// `.csv` files name their actions in the header.
    pub action_names: Option<Vec<String>>,
}

/// The bytes of `q` in `format`.
pub fn encode(q: &QTable, format: Format, ctx: &TableContext) -> Result<Vec<u8>> {
    if q.n_states() != ctx.n_states() || q.n_actions() != ctx.action_names.len() {
        bail!(
            "a {} x {} table does not fit {}, which has {} states and {} actions",
            q.n_states(),
            q.n_actions(),
            ctx.label,
            ctx.n_states(),
            ctx.action_names.len()
        );
    }
    Ok(match format {
        Format::Npy => npy::to_bytes(&ctx.shape(), q.values()),
        Format::Csv => to_csv(q, ctx).into_bytes(),
        Format::Json => {
            let table = JsonTable {
                meta: ctx.meta(),
                values: q.values().to_vec(),
            };
            let mut text = serde_json::to_string(&table).context("cannot encode the table")?;
            text.push('\n');
            text.into_bytes()
        }
    })
}

/// Writes `q` to `path` in `format`, atomically (the old file or the new one, never half).
pub fn write(path: &Path, q: &QTable, format: Format, ctx: &TableContext) -> Result<()> {
    write_atomic(path, &encode(q, format, ctx)?)
}

fn to_csv(q: &QTable, ctx: &TableContext) -> String {
    let mut out = String::new();
    let header: Vec<String> = std::iter::once("state".to_string())
        .chain(ctx.coord_names.iter().cloned())
        .chain(ctx.action_names.iter().map(|a| format!("q_{a}")))
        .collect();
    out.push_str(&header.join(","));
    out.push('\n');
    for s in 0..q.n_states() {
        let mut fields = vec![s.to_string()];
        fields.extend((ctx.coords)(s).iter().map(|v| v.to_string()));
        fields.extend(q.row(s).iter().map(|v| v.to_string()));
        out.push_str(&fields.join(","));
        out.push('\n');
    }
    out
}

/// Reads a table file of any of the three formats (chosen by its extension). Nothing on disk
/// changes, whatever the file holds.
pub fn read(path: &Path) -> Result<LoadedTable> {
    let format = Format::of_path(path)?;
    let bytes = std::fs::read(path).with_context(|| format!("cannot read {}", path.display()))?;
    decode(&bytes, format).with_context(|| format!("{}", path.display()))
}

/// [`read`] on bytes already in memory.
pub fn decode(bytes: &[u8], format: Format) -> Result<LoadedTable> {
    let table = match format {
        Format::Npy => {
            let (shape, values) = npy::from_bytes(bytes)?;
            LoadedTable {
                format,
                shape,
                values,
                meta: None,
                action_names: None,
            }
        }
        Format::Csv => from_csv(bytes)?,
        Format::Json => {
            let t: JsonTable = serde_json::from_slice(bytes)
                .map_err(|e| anyhow::anyhow!("not a table in rltui's JSON form: {e}"))?;
            let count = checked_count(&t.meta.shape)?;
            if t.values.len() != count {
                bail!(
                    "holds {} values but its shape {:?} needs {count}",
                    t.values.len(),
                    t.meta.shape
                );
            }
            if t.meta.action_names.len() != t.meta.shape.last().copied().unwrap_or(0) {
                bail!(
                    "names {} actions but its shape {:?} has {}",
                    t.meta.action_names.len(),
                    t.meta.shape,
                    t.meta.shape.last().copied().unwrap_or(0)
                );
            }
            LoadedTable {
                format,
                shape: t.meta.shape.clone(),
                action_names: Some(t.meta.action_names.clone()),
                values: t.values,
                meta: Some(t.meta),
            }
        }
    };
    if table.shape.len() < 2 {
        bail!(
            "has shape {:?}; a Q-table has a state axis (or one per dimension) and an action axis",
            table.shape
        );
    }
    if let Some(i) = table.values.iter().position(|v| !v.is_finite()) {
        let n_actions = table.shape[table.shape.len() - 1].max(1);
        bail!(
            "holds {} at row {}, action {}: a table to load must be finite",
            table.values[i],
            i / n_actions,
            i % n_actions
        );
    }
    Ok(table)
}

fn checked_count(shape: &[usize]) -> Result<usize> {
    shape
        .iter()
        .try_fold(1usize, |acc, d| acc.checked_mul(*d))
        .filter(|&n| n <= 1 << 32)
        .ok_or_else(|| anyhow::anyhow!("shape {shape:?} is too large for a table"))
}

fn from_csv(bytes: &[u8]) -> Result<LoadedTable> {
    let text = std::str::from_utf8(bytes).map_err(|_| anyhow::anyhow!("is not text"))?;
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty());
    let Some((_, header)) = lines.next() else {
        bail!("is empty; a table's CSV starts with a header row");
    };
    let columns: Vec<&str> = header.split(',').map(str::trim).collect();
    let actions: Vec<usize> = (0..columns.len())
        .filter(|&i| columns[i].starts_with("q_"))
        .collect();
    if actions.is_empty() {
        bail!("has no q_<action> columns in its header (`{header}`)");
    }
    let state_col = columns.iter().position(|c| *c == "state");
    let mut values = Vec::new();
    let mut rows = 0usize;
    for (n, line) in lines {
        let fields: Vec<&str> = line.split(',').map(str::trim).collect();
        if fields.len() != columns.len() {
            bail!(
                "line {} has {} fields but the header has {}",
                n + 1,
                fields.len(),
                columns.len()
            );
        }
        if let Some(c) = state_col
            && fields[c].parse::<usize>().ok() != Some(rows)
        {
            bail!(
                "line {} is state `{}` where state {rows} belongs: rows must stay in state order",
                n + 1,
                fields[c]
            );
        }
        for &i in &actions {
            let v: f64 = fields[i]
                .parse()
                .map_err(|_| anyhow::anyhow!("line {}: `{}` is not a number", n + 1, fields[i]))?;
            values.push(v);
        }
        rows += 1;
    }
    if rows == 0 {
        bail!("has a header but no rows");
    }
    Ok(LoadedTable {
        format: Format::Csv,
        shape: vec![rows, actions.len()],
        values,
        meta: None,
        action_names: Some(
            actions
                .iter()
                .map(|&i| columns[i].trim_start_matches("q_").to_string())
                .collect(),
        ),
    })
}

/// Checks a loaded table against the run it is for and returns it as that run's table. The
/// error says what the run expects and what the file holds.
pub fn fit(table: &LoadedTable, ctx: &TableContext) -> Result<QTable> {
    let want = ctx.shape();
    let n_actions = ctx.action_names.len();
    let n_states = ctx.n_states();
    let flat = [n_states, n_actions];
    // A discretised table may also come flat, `[states, actions]`, as many scripts save it.
    if table.shape != want && table.shape != flat {
        let what = if ctx.discretize.is_some() {
            "bins per dimension, then actions"
        } else {
            "states, then actions"
        };
        bail!(
            "table shape {:?} does not fit {}: it expects {:?} ({what}, {})",
            table.shape,
            ctx.label,
            want,
            ctx.env
        );
    }
    if let Some(meta) = &table.meta {
        let canonical = crate::env::canonical_id(&meta.env).unwrap_or(&meta.env);
        if canonical != ctx.canonical_env {
            bail!(
                "the table is for {} but {} trains on {}",
                meta.env,
                ctx.label,
                ctx.env
            );
        }
        if meta.kwargs != ctx.kwargs {
            bail!(
                "the table was made with env kwargs {} but {} uses {}",
                serde_json::Value::Object(meta.kwargs.clone()),
                ctx.label,
                serde_json::Value::Object(ctx.kwargs.clone())
            );
        }
        if meta.discretize != ctx.discretize {
            bail!(
                "the table's discretisation {} differs from {}'s {}",
                describe(&meta.discretize),
                ctx.label,
                describe(&ctx.discretize)
            );
        }
    }
    if let Some(names) = &table.action_names
        && *names != ctx.action_names
    {
        bail!(
            "the table's actions are [{}] but {} has [{}]",
            names.join(", "),
            ctx.env,
            ctx.action_names.join(", ")
        );
    }
    QTable::from_values(n_states, n_actions, table.values.clone())
        .context("the table's values do not fill its shape")
}

fn describe(d: &Option<DiscretizeMeta>) -> String {
    match d {
        None => "(none: a tabular env)".to_string(),
        Some(d) => serde_json::to_string(d).unwrap_or_else(|_| format!("{d:?}")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ctx() -> TableContext {
        TableContext {
            label: "the test".into(),
            env: "Taxi-v3".into(),
            canonical_env: "Taxi-v4".into(),
            kwargs: serde_json::Map::new(),
            discretize: None,
            action_names: vec!["a".into(), "b".into()],
            state_shape: vec![3],
            coord_names: vec!["x".into()],
            coords: Box::new(|s| vec![s as f64 / 2.0]),
        }
    }

    #[test]
    fn every_format_round_trips_bit_for_bit() {
        let values = vec![0.1, -0.0, 1e-310, -7.25, 3.0, f64::MAX];
        let q = QTable::from_values(3, 2, values.clone()).unwrap();
        for format in [Format::Npy, Format::Csv, Format::Json] {
            let bytes = encode(&q, format, &ctx()).unwrap();
            let loaded = decode(&bytes, format).unwrap();
            let back = fit(&loaded, &ctx()).unwrap();
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(back.values()), bits(&values), "{format:?}");
        }
    }

    #[test]
    fn damaged_and_foreign_tables_are_refused() {
        let q = QTable::from_values(3, 2, vec![1.0; 6]).unwrap();
        let csv = String::from_utf8(encode(&q, Format::Csv, &ctx()).unwrap()).unwrap();
        let swapped = csv.replace("\n0,", "\nX,");
        assert!(decode(swapped.as_bytes(), Format::Csv).is_err());
        let nan = csv.replacen(",1,1\n", ",NaN,1\n", 1);
        let e = decode(nan.as_bytes(), Format::Csv).unwrap_err();
        assert!(format!("{e:#}").contains("finite"), "{e:#}");
        let json = String::from_utf8(encode(&q, Format::Json, &ctx()).unwrap()).unwrap();
        let missing = json.replace("\"action_names\":[\"a\",\"b\"],", "");
        assert!(decode(missing.as_bytes(), Format::Json).is_err());
        let other_env = json.replace("Taxi-v3", "FrozenLake-v1");
        let e = fit(&decode(other_env.as_bytes(), Format::Json).unwrap(), &ctx()).unwrap_err();
        assert!(format!("{e}").contains("FrozenLake-v1"), "{e}");
        let wrong_shape = npy::to_bytes(&[2, 2], &[0.0; 4]);
        let e = fit(&decode(&wrong_shape, Format::Npy).unwrap(), &ctx()).unwrap_err();
        assert!(format!("{e}").contains("expects [3, 2]"), "{e}");
        assert!(decode(b"\x89PNG\r\n\x1a\n", Format::Npy).is_err());
        assert!(Format::parse("png").is_err());
    }
}
