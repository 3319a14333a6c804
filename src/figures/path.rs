//! A planner's greedy path from the start (report 004, §4.1): each step's state, what it
//! means and the action the policy takes, following each action's likeliest outcome (the
//! report's "assuming no slippage").

use std::fmt::Write as _;
use std::path::Path;

use anyhow::{Context, Result, bail};

use super::make::header;
use super::spec::FigureSpec;
use crate::config::{self, Overrides, Source};
use crate::env::StateLayout;
use crate::plot::PathStep;

/// One step of the path.
#[derive(Clone, Debug, PartialEq)]
pub struct Step {
    pub t: usize,
    pub state: usize,
    /// The state's coordinates by name: `row=1 col=0 flags=0`.
    pub meaning: String,
    /// The action taken, or empty at the end.
    pub action: String,
    pub cell: Option<(usize, usize)>,
}

/// A greedy path and the map it is drawn on (every state's cell), with the policy and table
/// it follows.
#[derive(Clone, Debug, PartialEq)]
pub struct GreedyPath {
    pub steps: Vec<Step>,
    pub cells: Vec<(usize, usize)>,
    /// The discount of the run the table comes from.
    pub gamma: f64,
    /// The path's discounted return, sum of gamma^t r(t+1), without slips.
    pub path_return: f64,
    /// The reward at the path's end (the flags held at the maze's goal).
    pub final_reward: f64,
    /// The greedy action of every state, in state order (report 004's 112-element array).
    pub policy: Vec<usize>,
    /// The table the policy is greedy in (Q* for a planner's run), row-major.
    pub q: Vec<f64>,
    pub n_actions: usize,
}

/// The greedy path of the table a run folder holds, from the likeliest start.
pub fn greedy_path(run_dir: &Path) -> Result<GreedyPath> {
    let config = config::load(
        Source::File(&run_dir.join("config.toml")),
        &Overrides::default(),
    )?;
    let env = config.make_env()?;
    let spec = env.spec().clone();
    let Some(model) = env.model() else {
        bail!("{} has no model to follow a path in", spec.id);
    };
    let table = crate::io::table_file::read(&run_dir.join("qtable.npy"))
        .with_context(|| format!("the path needs the table of {}", run_dir.display()))?;
    let n_actions = model.n_actions();
    if table.values.len() != model.n_states() * n_actions {
        bail!(
            "the table of {} does not fit {}",
            run_dir.display(),
            spec.id
        );
    }
    let layout = spec.states;
    let meaning = |s: usize| {
        layout
            .names()
            .iter()
            .zip(layout.coords(s))
            .map(|(n, v)| format!("{n}={v}"))
            .collect::<Vec<_>>()
            .join(" ")
    };
    let cell = |s: usize| match layout {
        StateLayout::Grid { .. } | StateLayout::Maze | StateLayout::Taxi => {
            let c = layout.coords(s);
            Some((c[0], c[1]))
        }
        _ => None,
    };
    let initial = model.initial();
    let mut s = (0..initial.len())
        .max_by(|a, b| initial[*a].total_cmp(&initial[*b]).then(b.cmp(a)))
        .unwrap_or(0);
    let gamma = config.agent.gamma;
    let (mut path_return, mut final_reward) = (0.0, 0.0);
    let mut steps = Vec::new();
    for t in 0..=model.n_states() {
        let row = &table.values[s * n_actions..(s + 1) * n_actions];
        let a = crate::agent::qtable::argmax(row);
        let outcomes = model.outcomes(s, a);
        let Some(o) = outcomes
            .iter()
            .reduce(|best, o| if o.prob > best.prob { o } else { best })
        else {
            break;
        };
        steps.push(Step {
            t,
            state: s,
            meaning: meaning(s),
            action: spec.action_names.get(a).copied().unwrap_or("?").to_string(),
            cell: cell(s),
        });
        path_return += gamma.powi(t as i32) * o.reward;
        final_reward = o.reward;
        if o.terminated {
            steps.push(Step {
                t: t + 1,
                state: o.next,
                meaning: meaning(o.next),
                action: String::new(),
                cell: cell(o.next),
            });
            break;
        }
        s = o.next;
    }
    let mut cells: Vec<(usize, usize)> = (0..model.n_states()).filter_map(cell).collect();
    cells.sort_unstable();
    cells.dedup();
    let policy = table
        .values
        .chunks(n_actions)
        .map(crate::agent::qtable::argmax)
        .collect();
    Ok(GreedyPath {
        steps,
        cells,
        gamma,
        path_return,
        final_reward,
        policy,
        q: table.values,
        n_actions,
    })
}

/// What the path is worth, beside the start's optimal value, and the policy array: the
/// numbers that settle report 004's "expected score of around 0.56".
pub fn values_note(path: &GreedyPath, v_start: Option<f64>, name: &str) -> String {
    let moves = path.steps.len().saturating_sub(1);
    let mut out = format!(
        "\nWithout slips the path takes {moves} moves and ends with a reward of {r}: its \
         discounted return is {r} x {g}^{e} = {ret:.4} (the reward of move t is discounted by \
         {g}^t from t = 0).",
        r = path.final_reward,
        g = path.gamma,
        e = moves.saturating_sub(1),
        ret = path.path_return,
    );
    if let Some(v) = v_start {
        let _ = write!(
            out,
            " The optimal value of the start, with the maze's slip, is V*(start) = {v:.4} \
             (the planner's, in summary.json)."
        );
    }
    let _ = write!(
        out,
        "\n\nThe optimal policy, one action per state in state order (0 UP, 1 DOWN, 2 LEFT, 3 \
         RIGHT; also `{name}-policy.npy`, and Q* as `{name}-qstar.npy`):\n\n    {:?}\n",
        path.policy
    );
    out
}

/// The path on its map.
pub fn draw(path: &GreedyPath, title: &str, out: &Path) -> Result<()> {
    let steps: Vec<PathStep> = path
        .steps
        .iter()
        .filter_map(|s| {
            s.cell.map(|(row, col)| PathStep {
                row,
                col,
                label: if s.action.is_empty() {
                    format!("t={} end", s.t)
                } else {
                    format!("t={} {}", s.t, s.action)
                },
            })
        })
        .collect();
    crate::plot::draw_path(title, &path.cells, &steps, out)
}

pub fn csv(steps: &[Step]) -> String {
    let mut out = String::from("t,state,meaning,action\n");
    for s in steps {
        let _ = writeln!(out, "{},{},{},{}", s.t, s.state, s.meaning, s.action);
    }
    out
}

pub fn table(spec: &FigureSpec, steps: &[Step]) -> String {
    let mut out = format!(
        "### {} — {}\n\n| t | state | meaning | action | report |\n|---:|---:|---|---|---|\n",
        header(spec),
        spec.title
    );
    for (i, s) in steps.iter().enumerate() {
        let report = spec.table.report.get(i).cloned().unwrap_or_default();
        let _ = writeln!(
            out,
            "| {} | {} | {} | {} | {report} |",
            s.t, s.state, s.meaning, s.action
        );
    }
    out
}
