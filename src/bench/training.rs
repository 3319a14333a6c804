//! `rltui bench --train`: headless training of presets, each beside its hand-written floor
//! (run by run, alternating) and raw stepping of its environment.
//!
//! A preset's own budget is a short run (cartpole_q's 2000 episodes take about 20 ms), so
//! short that the figure measures the machine's moods as much as the code. Each preset is
//! therefore also timed at a long budget, a run of at least half a second, where a moment of
//! load elsewhere is a small part of the run.

use serde::Serialize;

use super::{BenchOptions, bench_env, floors, run_once};
use crate::config::{Overrides, RunConfig, Source, load};

/// The presets `rltui bench --train` measures by default: the three workloads.
pub const DEFAULT_TRAIN_PRESETS: &[&str] = &["cartpole_q", "mountaincar_q", "taxi_q"];

/// The shortest run a long budget aims at, in seconds.
pub const LONG_RUN_S: f64 = 0.5;

/// The long budgets of the presets with a floor: fixed, so a figure means the same work on
/// every machine. Each is a run of about one second on the 2-core machine of docs/speed.md
/// (cartpole_q 12.5 M steps, mountaincar_q 15 M, taxi_q 30 M), twice [`LONG_RUN_S`].
const LONG_EPISODES: &[(&str, u64)] = &[
    ("cartpole_q", 50_000),
    ("mountaincar_q", 100_000),
    ("taxi_q", 2_000_000),
];

/// Which budgets a preset is timed at.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Budgets {
    /// The preset's own episodes.
    Own,
    /// A run of at least half a second.
    Long,
    /// Both, the own budget first.
    Both,
}

impl std::str::FromStr for Budgets {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "own" => Ok(Budgets::Own),
            "long" => Ok(Budgets::Long),
            "both" => Ok(Budgets::Both),
            _ => Err(format!("`{s}` is not a budget; give own, long or both")),
        }
    }
}

impl Budgets {
    fn each(self) -> &'static [Budget] {
        match self {
            Budgets::Own => &[Budget::Own],
            Budgets::Long => &[Budget::Long],
            Budgets::Both => &[Budget::Own, Budget::Long],
        }
    }
}

/// The budget one row of the table was timed at.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Budget {
    Own,
    Long,
}

impl Budget {
    /// Its name in the table, the run folders' tags and the JSON.
    fn name(self) -> &'static str {
        match self {
            Budget::Own => "own",
            Budget::Long => "long",
        }
    }
}

/// The median of some rates with their smallest and largest: the spread a figure is read with.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Spread {
    pub median: f64,
    pub min: f64,
    pub max: f64,
}

impl Spread {
    /// The spread of `values` (the upper median of an even count); None if there are none.
    pub fn of(mut values: Vec<f64>) -> Option<Spread> {
        values.sort_by(f64::total_cmp);
        Some(Spread {
            median: *values.get(values.len() / 2)?,
            min: values[0],
            max: values[values.len() - 1],
        })
    }

    /// `11.1-12.4M`: the range of rates, in the unit of the larger.
    fn range(&self) -> String {
        format!(
            "{}-{}",
            crate::fmt::human(self.min).trim_end_matches(['M', 'k', 'G']),
            crate::fmt::human(self.max)
        )
    }

    /// `0.88-0.93`: the range of ratios.
    fn ratio_range(&self) -> String {
        format!("{:.2}-{:.2}", self.min, self.max)
    }
}

/// Headless training throughput of one preset at one budget, beside its floor and raw
/// stepping of its environment.
#[derive(Clone, Debug, Serialize)]
pub struct TrainBench {
    pub preset: String,
    pub env: String,
    pub budget: Budget,
    pub episodes: u64,
    pub steps: u64,
    pub repeats: usize,
    /// The median training time of one run.
    pub seconds_median: f64,
    pub train_steps_per_s_median: f64,
    pub train_steps_per_s_min: f64,
    pub train_steps_per_s_max: f64,
    pub raw_steps_per_s: f64,
    /// Training over raw stepping.
    pub ratio_to_raw: f64,
    /// Evaluation episodes after training (the preset's), and the median rate over training
    /// and evaluation together: what a loop that times both at once (the numba reference)
    /// is compared with.
    pub eval_episodes: u64,
    pub eval_steps: u64,
    pub with_eval_steps_per_s_median: f64,
    /// The preset's hand-written floor ([`floors`]) at the same budget, run alternately
    /// with it: its rates, and the preset's rate over the floor's pair by pair.
    pub floor_steps_per_s_median: Option<f64>,
    pub floor_steps_per_s_min: Option<f64>,
    pub floor_steps_per_s_max: Option<f64>,
    pub ratio_to_floor: Option<f64>,
    pub ratio_to_floor_min: Option<f64>,
    pub ratio_to_floor_max: Option<f64>,
}

/// Times `preset` at each of `budgets`, `repeats` runs each; `long_episodes` replaces the
/// long budget's episodes (the numba comparison's 20,000, say).
pub fn bench_training(
    preset: &str,
    repeats: usize,
    budgets: Budgets,
    long_episodes: Option<u64>,
) -> anyhow::Result<Vec<TrainBench>> {
    let own = load(Source::Preset(preset), &Overrides::default())?;
    budgets
        .each()
        .iter()
        .map(|&budget| {
            let config = match (budget, long_episodes) {
                (Budget::Own, _) => own.clone(),
                (Budget::Long, Some(episodes)) => load(
                    Source::Preset(preset),
                    &Overrides {
                        episodes: Some(episodes),
                        ..Default::default()
                    },
                )?,
                (Budget::Long, None) => long_config(preset, &own)?,
            };
            bench_at(preset, &config, budget, repeats)
        })
        .collect()
}

/// `preset` at its long budget: the fixed one of [`LONG_EPISODES`], or, for a preset
/// without one, its episodes doubled until one run takes [`LONG_RUN_S`].
fn long_config(preset: &str, own: &RunConfig) -> anyhow::Result<RunConfig> {
    let with_episodes = |episodes| {
        let overrides = Overrides {
            episodes: Some(episodes),
            ..Default::default()
        };
        load(Source::Preset(preset), &overrides)
    };
    if let Some(&(_, episodes)) = LONG_EPISODES.iter().find(|(p, _)| *p == preset) {
        return Ok(with_episodes(episodes)?);
    }
    let mut episodes = own.train.episodes.unwrap_or(1000).max(1);
    loop {
        let config = with_episodes(episodes)?;
        let (s, _) = run_once(&config, &format!("{preset}-calibrate"), false)?;
        if s.wall_s >= LONG_RUN_S || episodes >= 1 << 40 {
            return Ok(config);
        }
        let factor = (LONG_RUN_S / s.wall_s.max(1e-3)).ceil().clamp(2.0, 64.0);
        episodes = episodes.saturating_mul(factor as u64);
    }
}

/// Trains `config` `repeats` times (into throw-away run folders, with its final evaluation)
/// beside its floor at the same episodes, and measures raw stepping of its environment in
/// the same sitting. The training rate is timed on training alone.
fn bench_at(
    preset: &str,
    config: &RunConfig,
    budget: Budget,
    repeats: usize,
) -> anyhow::Result<TrainBench> {
    let floor = floors::floor_of(preset);
    let episodes = config.train.episodes;
    let (mut rates, mut with_eval, mut seconds) = (Vec::new(), Vec::new(), Vec::new());
    let (mut floor_rates, mut pair_ratios) = (Vec::new(), Vec::new());
    let mut last = None;
    let tag = budget.name();
    for i in 0..repeats.max(1) {
        // Alternating, and each pair in the other order from the last, so a change in the
        // machine's load falls on both sides alike.
        let floor_first = i % 2 == 1;
        let mut floor_rate = || {
            floor.zip(episodes).map(|(f, e)| {
                let r = f(e).steps_per_s();
                floor_rates.push(r);
                r
            })
        };
        let before = if floor_first { floor_rate() } else { None };
        let (s, _) = run_once(config, &format!("{preset}-{tag}-{i}"), false)?;
        let after = if floor_first { None } else { floor_rate() };
        if let Some(f) = before.or(after) {
            pair_ratios.push(s.steps_per_s / f);
        }
        rates.push(s.steps_per_s);
        seconds.push(s.wall_s);
        let eval_steps = s.eval.as_ref().map_or(0, |e| e.steps);
        let secs = s.wall_s + s.eval_wall_s.unwrap_or(0.0);
        with_eval.push((s.steps + eval_steps) as f64 / secs.max(1e-9));
        last = Some(s);
    }
    let s = last.expect("at least one run");
    let raw = bench_env(&config.env.id, &BenchOptions::default())?;
    let train = Spread::of(rates).expect("at least one run");
    let floor = Spread::of(floor_rates);
    let ratio = Spread::of(pair_ratios);
    Ok(TrainBench {
        preset: preset.to_string(),
        env: s.env,
        budget,
        episodes: s.episodes,
        steps: s.steps,
        repeats: repeats.max(1),
        seconds_median: Spread::of(seconds).map_or(0.0, |x| x.median),
        train_steps_per_s_median: train.median,
        train_steps_per_s_min: train.min,
        train_steps_per_s_max: train.max,
        raw_steps_per_s: raw.steps_per_s_median,
        ratio_to_raw: train.median / raw.steps_per_s_median,
        eval_episodes: s.eval.as_ref().map_or(0, |e| e.episodes),
        eval_steps: s.eval.as_ref().map_or(0, |e| e.steps),
        with_eval_steps_per_s_median: Spread::of(with_eval).map_or(0.0, |x| x.median),
        floor_steps_per_s_median: floor.map(|f| f.median),
        floor_steps_per_s_min: floor.map(|f| f.min),
        floor_steps_per_s_max: floor.map(|f| f.max),
        ratio_to_floor: ratio.map(|r| r.median),
        ratio_to_floor_min: ratio.map(|r| r.min),
        ratio_to_floor_max: ratio.map(|r| r.max),
    })
}

impl TrainBench {
    /// The training rates' spread, as measured.
    fn train(&self) -> Spread {
        Spread {
            median: self.train_steps_per_s_median,
            min: self.train_steps_per_s_min,
            max: self.train_steps_per_s_max,
        }
    }

    /// The floor's rates' spread, for a preset with a floor.
    fn floor(&self) -> Option<Spread> {
        Some(Spread {
            median: self.floor_steps_per_s_median?,
            min: self.floor_steps_per_s_min?,
            max: self.floor_steps_per_s_max?,
        })
    }

    /// The pairs' ratios' spread, for a preset with a floor.
    fn ratio(&self) -> Option<Spread> {
        Some(Spread {
            median: self.ratio_to_floor?,
            min: self.ratio_to_floor_min?,
            max: self.ratio_to_floor_max?,
        })
    }
}

/// Formats training results as `rltui bench --train` prints them: medians, each with the
/// range of its runs.
pub fn format_train_table(results: &[TrainBench]) -> String {
    let header = [
        "preset",
        "budget",
        "episodes",
        "steps",
        "s/run",
        "train/s",
        "range",
        "floor/s",
        "range",
        "/floor",
        "range",
        "raw env/s",
        "train+eval/s",
    ];
    let widths = [14, 6, 9, 10, 6, 8, 12, 8, 12, 6, 10, 10, 12];
    let row = |cells: [String; 13]| -> String {
        let mut line = String::new();
        for (i, (c, w)) in cells.iter().zip(widths).enumerate() {
            if i < 2 {
                line.push_str(&format!("{c:<w$} "));
            } else {
                line.push_str(&format!("{c:>w$} "));
            }
        }
        line.trim_end().to_string() + "\n"
    };
    let mut out = row(header.map(str::to_string));
    let dash = || "-".to_string();
    for r in results {
        let (train, floor, ratio) = (r.train(), r.floor(), r.ratio());
        out.push_str(&row([
            r.preset.clone(),
            r.budget.name().into(),
            r.episodes.to_string(),
            r.steps.to_string(),
            format!("{:.3}", r.seconds_median),
            crate::fmt::human(train.median),
            train.range(),
            floor.map_or_else(dash, |f| crate::fmt::human(f.median)),
            floor.map_or_else(dash, |f| f.range()),
            ratio.map_or_else(dash, |x| format!("{:.2}", x.median)),
            ratio.map_or_else(dash, |x| x.ratio_range()),
            crate::fmt::human(r.raw_steps_per_s),
            crate::fmt::human(r.with_eval_steps_per_s_median),
        ]));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_spread_is_the_median_and_the_ends() {
        let s = Spread::of(vec![3.0, 1.0, 2.0, 10.0]).unwrap();
        assert_eq!((s.median, s.min, s.max), (3.0, 1.0, 10.0));
        assert!(Spread::of(Vec::new()).is_none());
        assert_eq!(
            Spread {
                median: 1.2e7,
                min: 1.11e7,
                max: 1.24e7
            }
            .range(),
            "11.1-12.4M"
        );
    }

    #[test]
    fn every_floor_preset_has_a_long_budget() {
        for p in DEFAULT_TRAIN_PRESETS {
            assert!(floors::floor_of(p).is_some(), "{p}");
            assert!(LONG_EPISODES.iter().any(|(q, _)| q == p), "{p}");
        }
    }
}
