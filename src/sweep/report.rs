//! What a sweep says as it goes and at the end: a progress bar (or a line per run) on
//! stderr, the table of grid points, and the JSON object `--json` prints.

use std::io::{IsTerminal, Write};
use std::sync::Mutex;

use super::table::{PointRow, RunRow};
use super::{Finished, SweepSpec};

/// Reports finished runs on stderr: a bar on a terminal, one line per run otherwise.
pub struct Progress {
    total: usize,
    tty: bool,
    spec: SweepSpec,
    out: Mutex<std::io::Stderr>,
}

impl Progress {
    pub fn new(spec: &SweepSpec, total: usize) -> Progress {
        Progress {
            total,
            tty: std::io::stderr().is_terminal(),
            spec: spec.clone(),
            out: Mutex::new(std::io::stderr()),
        }
    }

    pub fn done(&self, row: &RunRow, n: usize) {
        // Seeds alone vary nothing: the line names the seed only.
        let label = match self.spec.point_label(&row.values) {
            l if l.is_empty() => l,
            l => format!("{l} "),
        };
        let figure = row
            .eval_mean_return
            .map(|v| format!("eval {v:.2}"))
            .or(row.v_start.map(|v| format!("V(start) {v:.5}")))
            .unwrap_or_default();
        let mut out = self.out.lock().unwrap_or_else(|e| e.into_inner());
        if self.tty {
            let w = 24;
            let filled = (n * w).checked_div(self.total).unwrap_or(w);
            let _ = write!(
                out,
                "\r\x1b[2K[{}{}] {n}/{} runs · {label}seed {}: {figure}",
                "#".repeat(filled),
                ".".repeat(w - filled),
                self.total,
                row.seed
            );
            if n == self.total {
                let _ = writeln!(out);
            }
        } else {
            let _ = writeln!(
                out,
                "run {n}/{} · {label}seed {}: {figure}",
                self.total, row.seed
            );
        }
    }
}

fn figure(p: &PointRow, name: &str) -> Option<(f64, f64)> {
    p.figures
        .iter()
        .find(|(n, _, _)| n == name)
        .map(|(_, m, s)| (*m, *s))
}

/// The grid points, one line each: the figure a user compares first, over seeds.
pub fn describe(f: &Finished) -> String {
    let mut lines = vec![format!(
        "sweep: {} runs in {:.1} s → {}",
        f.rows.len(),
        f.wall_s,
        f.dir.display()
    )];
    for p in &f.points {
        let eval = figure(p, "eval_mean_return")
            .map(|(m, s)| format!("eval {m:.2} ± {s:.2}"))
            .unwrap_or_default();
        let train = figure(p, "train_mean_return_last100")
            .map(|(m, s)| format!("train(100) {m:.2} ± {s:.2}"))
            .unwrap_or_default();
        let v = figure(p, "v_start")
            .map(|(m, _)| format!("V(start) {m:.5}"))
            .unwrap_or_default();
        let label = if p.label.is_empty() {
            "one setting"
        } else {
            &p.label
        };
        lines.push(format!(
            "  {label:<36} {} seeds  {eval}  {train}{v}",
            p.seeds
        ));
    }
    lines.join("\n")
}

/// `--json`: the sweep's folder, its size and time, and the table of grid points.
pub fn json(f: &Finished, spec: &SweepSpec) -> serde_json::Value {
    let points: Vec<serde_json::Value> = f
        .points
        .iter()
        .map(|p| {
            let mut o = serde_json::Map::new();
            o.insert("point".into(), p.point.into());
            o.insert("label".into(), p.label.clone().into());
            let values: serde_json::Map<String, serde_json::Value> = spec
                .axes
                .iter()
                .zip(&p.values)
                .map(|(a, v)| (a.key.clone(), v.clone().into()))
                .collect();
            o.insert("values".into(), values.into());
            o.insert("seeds".into(), p.seeds.into());
            for (name, m, s) in &p.figures {
                o.insert(format!("mean_{name}"), (*m).into());
                o.insert(format!("std_{name}"), (*s).into());
            }
            o.into()
        })
        .collect();
    serde_json::json!({
        "sweep": spec.name,
        "dir": f.dir.display().to_string(),
        "runs": f.rows.len(),
        "wall_s": f.wall_s,
        "points": points,
    })
}
