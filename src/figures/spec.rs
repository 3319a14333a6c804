//! What a figure preset says: which report figure it is, the runs it needs (a base preset, the
//! settings the report gives, the keys it varies and the seeds), how to draw them, and what
//! its table measures beside the report's own numbers.

use anyhow::{Context, Result, bail};
use serde::Deserialize;

use crate::plot::{Band, Metric, XAxis};
use crate::sweep::{Axis, Base, SweepSpec};

/// One figure or table of a report, as `figures/NAME.toml` describes it.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FigureSpec {
    /// The report (0 to 4: `000_…` to `004_…` in the reports folder).
    pub report: u8,
    /// What the report calls it: `Fig. 6`, `Table 8`, `§4.1`.
    pub number: String,
    /// One line: what it shows.
    pub title: String,
    /// Where each setting comes from: the report's words, or the value chosen and why.
    pub settings: String,
    pub run: RunPart,
    #[serde(default)]
    pub plot: PlotPart,
    pub table: TablePart,
}

/// The runs: a base preset with the report's settings on top, a grid of varied keys, seeds.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunPart {
    pub preset: String,
    /// What the legend and table call a figure's one setting (default: the preset's name).
    pub label: Option<String>,
    #[serde(default)]
    pub set: Vec<String>,
    /// The keys varied, in the order the legend names them.
    #[serde(default)]
    pub vary: Vec<VaryPart>,
    #[serde(default = "three")]
    pub seeds: u64,
    /// `--quick`: the overrides that make the runs small (a test's budget).
    #[serde(default)]
    pub quick: Vec<String>,
}

fn three() -> u64 {
    3
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VaryPart {
    pub key: String,
    pub values: Vec<toml::Value>,
}

/// How the figure is drawn: its panels, against what, over which stretch.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlotPart {
    /// One panel each, one under the other (default: one panel of the return).
    #[serde(default)]
    pub panels: Vec<PanelPart>,
    pub x: Option<String>,
    pub from: Option<f64>,
    pub to: Option<f64>,
    pub smooth: Option<usize>,
    pub band: Option<String>,
    /// Draw only the last this many x units of the runs (report 002's "final 1000 episodes").
    pub last: Option<f64>,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PanelPart {
    pub metric: String,
    /// Report 000's maximum, minimum and cumulative mean of one run.
    #[serde(default)]
    pub extremes: bool,
    /// Draw one run of this grid point (its first seed) instead of every point's mean.
    pub point: Option<usize>,
    /// The panel's heading (default: the metric's name).
    pub title: Option<String>,
}

/// What the table beside the figure measures, and the report's numbers to set beside it.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TablePart {
    pub measure: MeasureKind,
    /// The metrics a `final` table reports, a column each (default: the first panel's).
    #[serde(default)]
    pub metrics: Vec<String>,
    /// Episodes (rows of metrics.csv) a `final` or `at` figure averages over.
    #[serde(default = "hundred")]
    pub window: u64,
    /// The episodes an `at` table reports.
    #[serde(default)]
    pub at: Vec<u64>,
    /// The report's numbers: one per grid point, in grid order (or per `at` episode).
    #[serde(default)]
    pub report: Vec<String>,
    /// An `at` table's clock column beside each point's: report 001's "Time Average"
    /// (seconds per episode) or report 003's time to train so far.
    pub time: Option<TimeColumn>,
}

/// What an `at` table's clock column gives, from `metrics.csv`'s `wall_s`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TimeColumn {
    /// The mean seconds per episode over the window up to the episode.
    PerEpisode,
    /// Seconds since the run began, at the episode.
    Elapsed,
}

fn hundred() -> u64 {
    100
}

/// The figure a table reports for each grid point.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MeasureKind {
    /// The first panel's metric at the end of training: a cumulative mean's last value, or
    /// the mean over the last `window` episodes.
    Final,
    /// The final evaluation: mean return, mean length, success rate, penalties per episode.
    Eval,
    /// The mean return over the `window` episodes up to each of the `at` episodes (the
    /// training logs reports 001 and 003 print).
    At,
    /// A planner's greedy path from the start, taking each action's likeliest outcome.
    Path,
}

/// A panel resolved: the metric, and whether it is one run's.
#[derive(Clone, Debug, PartialEq)]
pub struct Panel {
    pub metric: Metric,
    pub extremes: bool,
    pub point: Option<usize>,
    pub title: Option<String>,
}

impl FigureSpec {
    pub fn parse(name: &str, text: &str) -> Result<FigureSpec> {
        let spec: FigureSpec =
            toml::from_str(text).with_context(|| format!("figure preset {name} is damaged"))?;
        if spec.report > 4 {
            bail!(
                "figure preset {name}: report {} is not one of 0 to 4",
                spec.report
            );
        }
        if spec.table.measure == MeasureKind::At && spec.table.at.is_empty() {
            bail!("figure preset {name}: an `at` table needs the episodes in `at`");
        }
        spec.panels()?;
        spec.table_metrics()?;
        Ok(spec)
    }

    /// The report's file name prefix: `000` to `004`.
    pub fn report_id(&self) -> String {
        format!("{:03}", self.report)
    }

    /// The name of a figure's one setting, when it varies nothing.
    pub fn label(&self) -> &str {
        self.run.label.as_deref().unwrap_or(&self.run.preset)
    }

    /// The sweep the figure runs: `quick` adds the small budget, `seeds` replaces the count.
    pub fn sweep(&self, name: &str, quick: bool, seeds: Option<u64>) -> SweepSpec {
        let mut sets = self.run.set.clone();
        if quick {
            sets.extend(self.run.quick.iter().cloned());
        }
        SweepSpec {
            name: format!("figure-{name}"),
            base: Base::Preset(self.run.preset.clone()),
            sets,
            episodes: None,
            axes: self
                .run
                .vary
                .iter()
                .map(|v| Axis {
                    key: v.key.clone(),
                    values: v.values.iter().map(|x| x.to_string()).collect(),
                })
                .collect(),
            seeds: seeds.unwrap_or(if quick { 1 } else { self.run.seeds }),
            first_seed: 0,
        }
    }

    /// The panels, with their metrics parsed (one return panel when none is given).
    pub fn panels(&self) -> Result<Vec<Panel>> {
        if self.plot.panels.is_empty() {
            return Ok(vec![Panel {
                metric: Metric::RETURN,
                extremes: false,
                point: None,
                title: None,
            }]);
        }
        self.plot
            .panels
            .iter()
            .map(|p| {
                Ok(Panel {
                    metric: Metric::parse(&p.metric)?,
                    extremes: p.extremes,
                    point: p.point,
                    title: p.title.clone(),
                })
            })
            .collect()
    }

    /// The metrics a `final` table reports.
    pub fn table_metrics(&self) -> Result<Vec<Metric>> {
        if self.table.metrics.is_empty() {
            return Ok(vec![self.panels()?[0].metric]);
        }
        self.table
            .metrics
            .iter()
            .map(|m| Metric::parse(m))
            .collect()
    }

    pub fn x_axis(&self) -> Result<XAxis> {
        self.plot
            .x
            .as_deref()
            .map(XAxis::parse)
            .transpose()
            .map(Option::unwrap_or_default)
    }

    pub fn band(&self) -> Result<Option<Band>> {
        self.plot.band.as_deref().map(Band::parse).transpose()
    }
}
