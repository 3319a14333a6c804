//! What a sweep is: a base run, the keys it varies with their values, and the seeds; the
//! Cartesian grid of runs that follows, in one fixed order, and the slice a shard takes.

use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use serde::{Deserialize, Serialize};

use crate::config::{self, Overrides, RunConfig, Source};

/// More runs than this in one sweep is a typo, not a plan.
pub const MAX_RUNS: usize = 100_000;

/// One varied key and its values, as TOML text (`0.1`, `[20, 20]`, `"huber"`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Axis {
    pub key: String,
    pub values: Vec<String>,
}

/// The run every grid point starts from.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Base {
    Preset(String),
    Config(PathBuf),
}

/// A whole sweep, as `sweep.toml` records it (so shards can be checked to belong together).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SweepSpec {
    /// The sweep's name: its preset's, or the base's with `-sweep`.
    pub name: String,
    pub base: Base,
    /// `--set` overrides applied to every run before the varied keys.
    #[serde(default)]
    pub sets: Vec<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub episodes: Option<u64>,
    pub axes: Vec<Axis>,
    /// Seeds `first_seed .. first_seed + seeds`.
    pub seeds: u64,
    pub first_seed: u64,
}

/// One run of the grid.
#[derive(Clone, Debug, PartialEq)]
pub struct RunSpec {
    /// Position in the full grid (grid point major, seed minor).
    pub index: usize,
    /// The grid point: one value per axis.
    pub point: usize,
    pub values: Vec<String>,
    pub seed: u64,
    /// The run folder, relative to the sweep folder.
    pub dir: String,
}

/// `--shard K/N`: the runs whose index is K-1 modulo N.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    pub k: usize,
    pub n: usize,
}

impl Shard {
    pub fn parse(text: &str) -> Result<Shard> {
        let parsed = text
            .split_once('/')
            .and_then(|(k, n)| Some((k.trim().parse().ok()?, n.trim().parse().ok()?)));
        match parsed {
            Some((k, n)) if n >= 1 && (1..=n).contains(&k) => Ok(Shard { k, n }),
            _ => bail!(
                "--shard `{text}` is not K/N with 1 <= K <= N, for example --shard 2/3 (the second of three)"
            ),
        }
    }

    pub fn takes(&self, index: usize) -> bool {
        index % self.n == self.k - 1
    }
}

/// Splits `KEY=V1,V2,...` at top-level commas (not inside brackets, braces or quotes).
pub fn parse_vary(text: &str) -> Result<Axis> {
    let Some((key, list)) = text.split_once('=') else {
        bail!(
            "--vary `{text}` needs the form KEY=V1,V2,..., for example --vary agent.alpha=0.1,0.5"
        );
    };
    let key = key.trim();
    let mut values = Vec::new();
    let (mut depth, mut quoted, mut start) = (0i32, false, 0);
    for (i, c) in list.char_indices() {
        match c {
            '"' => quoted = !quoted,
            '[' | '{' if !quoted => depth += 1,
            ']' | '}' if !quoted => depth -= 1,
            ',' if !quoted && depth == 0 => {
                values.push(list[start..i].trim().to_string());
                start = i + 1;
            }
            _ => {}
        }
    }
    values.push(list[start..].trim().to_string());
    if key.is_empty() || values.iter().any(String::is_empty) {
        bail!("--vary `{text}` has an empty key or value; give KEY=V1,V2,... with no empty items");
    }
    Ok(Axis {
        key: key.to_string(),
        values,
    })
}

/// A value as a column or folder name shows it: strings without their quotes.
pub fn plain(value: &str) -> String {
    value.trim_matches('"').to_string()
}

/// Keeps folder names portable: letters, digits and `.=-_+` stay, the rest becomes `_`.
fn slug(text: &str) -> String {
    text.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || ".=-_+".contains(c) {
                c
            } else {
                '_'
            }
        })
        .collect()
}

impl SweepSpec {
    /// A sweep of `base` with nothing varied yet: one seed, the base's own budget. Named
    /// `<name>-sweep`.
    pub fn of_base(name: &str, base: Base) -> SweepSpec {
        SweepSpec {
            name: format!("{name}-sweep"),
            base,
            sets: vec![],
            episodes: None,
            axes: vec![],
            seeds: 1,
            first_seed: 0,
        }
    }

    /// Grid points: every combination of the axes' values, the first axis slowest.
    pub fn points(&self) -> Vec<Vec<String>> {
        let mut points = vec![Vec::new()];
        for axis in &self.axes {
            points = points
                .into_iter()
                .flat_map(|p| {
                    axis.values.iter().map(move |v| {
                        let mut q = p.clone();
                        q.push(v.clone());
                        q
                    })
                })
                .collect();
        }
        points
    }

    /// How many runs the full grid has, without building it.
    pub fn run_count(&self) -> usize {
        self.axes
            .iter()
            .fold(self.seeds as usize, |n, a| n.saturating_mul(a.values.len()))
    }

    /// Every run of the grid, in order.
    pub fn runs(&self) -> Vec<RunSpec> {
        let mut runs = Vec::new();
        for (point, values) in self.points().into_iter().enumerate() {
            for s in 0..self.seeds {
                let index = runs.len();
                let label: Vec<String> = self
                    .axes
                    .iter()
                    .zip(&values)
                    .map(|(a, v)| {
                        let short = a.key.rsplit('.').next().unwrap_or(&a.key);
                        format!("{short}={}", plain(v))
                    })
                    .collect();
                let seed = self.first_seed + s;
                runs.push(RunSpec {
                    index,
                    point,
                    values: values.clone(),
                    seed,
                    dir: match slug(&label.join("-")) {
                        l if l.is_empty() => format!("runs/{index:04}-s{seed}"),
                        l => format!("runs/{index:04}-{l}-s{seed}"),
                    },
                });
            }
        }
        runs
    }

    /// A grid point's name: `epsilon=0.1, gamma=0.9` (the legend of a plot).
    pub fn point_label(&self, values: &[String]) -> String {
        self.axes
            .iter()
            .zip(values)
            .map(|(a, v)| format!("{}={}", a.key, plain(v)))
            .collect::<Vec<_>>()
            .join(", ")
    }

    /// The full configuration of one run, into `sweep_dir/run.dir`.
    pub fn config_for(&self, run: &RunSpec, sweep_dir: &std::path::Path) -> Result<RunConfig> {
        let mut sets = self.sets.clone();
        for (axis, value) in self.axes.iter().zip(&run.values) {
            sets.push(format!("{}={value}", axis.key));
        }
        let overrides = Overrides {
            sets,
            seed: Some(run.seed),
            episodes: self.episodes,
            out: Some(sweep_dir.join(&run.dir).to_string_lossy().to_string()),
        };
        let config = match &self.base {
            Base::Preset(name) => config::load(Source::Preset(name), &overrides),
            Base::Config(path) => config::load(Source::File(path), &overrides),
        };
        let what = self.point_label(&run.values);
        config.with_context(|| format!("sweep point {what}"))
    }

    /// Checks the sweep before any run starts: a sane size, and every grid point's config
    /// loads (the first seed's; seeds change nothing a check looks at).
    pub fn check(&self) -> Result<()> {
        if self.seeds == 0 {
            bail!("--seeds is 0; run at least one seed");
        }
        // Seeds alone are a study: one setting over several seeds.
        if self.axes.is_empty() && self.seeds < 2 {
            bail!(
                "nothing to vary: add --vary KEY=V1,V2,... (for example --vary agent.alpha=0.1,0.5) \
                 or --seeds N (one setting over N seeds)"
            );
        }
        self.check_runs()
    }

    /// [`Self::check`] without asking for a varied key: a figure's runs may be one setting
    /// over several seeds.
    pub fn check_runs(&self) -> Result<()> {
        if self.seeds == 0 {
            bail!("--seeds is 0; run at least one seed");
        }
        for (i, a) in self.axes.iter().enumerate() {
            if self.axes[..i].iter().any(|b| b.key == a.key) {
                bail!("`{}` is varied twice; give its values in one --vary", a.key);
            }
        }
        let n = self.run_count();
        if n > MAX_RUNS {
            bail!(
                "the sweep has {n} runs, more than {MAX_RUNS}; vary fewer values or split it into several sweeps"
            );
        }
        let probe = std::env::temp_dir();
        for (point, values) in self.points().into_iter().enumerate() {
            let run = RunSpec {
                index: 0,
                point,
                values,
                seed: self.first_seed,
                dir: String::new(),
            };
            self.config_for(&run, &probe)?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec(axes: &[(&str, &[&str])], seeds: u64) -> SweepSpec {
        SweepSpec {
            name: "t".into(),
            base: Base::Preset("cartpole_q".into()),
            sets: vec![],
            episodes: None,
            axes: axes
                .iter()
                .map(|(k, vs)| Axis {
                    key: k.to_string(),
                    values: vs.iter().map(|v| v.to_string()).collect(),
                })
                .collect(),
            seeds,
            first_seed: 0,
        }
    }

    #[test]
    fn vary_splits_at_top_level_commas_only() {
        let a = parse_vary("discretize.bins=[5, 5],10, \"a,b\"").unwrap();
        assert_eq!(a.key, "discretize.bins");
        assert_eq!(a.values, ["[5, 5]", "10", "\"a,b\""]);
        assert!(parse_vary("agent.alpha").is_err());
        assert!(parse_vary("agent.alpha=0.1,,0.2").is_err());
    }

    #[test]
    fn the_grid_is_cartesian_first_axis_slowest_and_shards_partition_it() {
        let s = spec(
            &[
                ("agent.gamma", &["0.9", "1.0"]),
                ("agent.epsilon", &["0.1", "0.5", "1.0"]),
            ],
            2,
        );
        let runs = s.runs();
        assert_eq!(runs.len(), 12);
        assert_eq!(s.run_count(), 12);
        assert_eq!(runs[0].values, ["0.9", "0.1"]);
        assert_eq!(runs[1].seed, 1);
        assert_eq!(runs[2].values, ["0.9", "0.5"]);
        assert_eq!(runs[6].values, ["1.0", "0.1"]);
        assert_eq!(runs[7].dir, "runs/0007-gamma=1.0-epsilon=0.1-s1");
        let shards: Vec<Shard> = (1..=5).map(|k| Shard { k, n: 5 }).collect();
        for r in &runs {
            assert_eq!(shards.iter().filter(|s| s.takes(r.index)).count(), 1);
        }
        assert!(Shard::parse("0/3").is_err() && Shard::parse("4/3").is_err());
        assert!(Shard::parse("x").is_err());
        assert_eq!(Shard::parse("2/3").unwrap(), Shard { k: 2, n: 3 });
    }

    #[test]
    fn a_bad_value_fails_the_check_naming_the_point() {
        let s = spec(&[("agent.alpha", &["0.1", "2.0"])], 1);
        let e = format!("{:#}", s.check().unwrap_err());
        assert!(e.contains("sweep point agent.alpha=2.0"), "{e}");
        let s = spec(&[("agent.alhpa", &["0.1"])], 1);
        let e = format!("{:#}", s.check().unwrap_err());
        assert!(e.contains("agent.alpha"), "{e}");
    }
}
