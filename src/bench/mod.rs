//! `rltui bench`: raw environment stepping with pre-drawn random actions, the counterpart of
//! `benches/python/a_stepping.py` (`gym.make` + pre-generated actions, resets included).
//!
//! Each environment's loop is compiled for its concrete type (through [`make_with`]), as the
//! training loop is, so the figure is what the engine can actually reach.

use std::hint::black_box;
use std::time::Instant;

use rand::{RngExt, SeedableRng};
use serde::Serialize;

use crate::env::{Env, EnvError, EnvVisitor, Kwargs, Obs, Rng, make_with};

pub mod floors;
mod training;

pub use training::{
    Budget, Budgets, DEFAULT_TRAIN_PRESETS, TrainBench, bench_training, format_train_table,
};

/// The environments `rltui bench` measures by default: one per family, both FrozenLake maps.
pub const DEFAULT_ENVS: &[&str] = &[
    "CartPole-v1",
    "MountainCar-v0",
    "Acrobot-v1",
    "Taxi-v4",
    "FrozenLake-v1",
    "FrozenLake8x8-v1",
    "CliffWalking-v1",
    "Maze",
];

/// Actions are drawn once into a buffer this long and reused cyclically, so drawing them costs
/// nothing inside the timed loop (as the Python script pre-generates its list).
const ACTION_BUFFER: usize = 1 << 20;

#[derive(Clone, Debug)]
pub struct BenchOptions {
    /// Wall time aimed at for one timed run.
    pub seconds: f64,
    /// Timed runs per environment; the median is reported.
    pub repeats: usize,
    pub seed: u64,
}

impl Default for BenchOptions {
    fn default() -> Self {
        BenchOptions {
            seconds: 0.3,
            repeats: 5,
            seed: 0,
        }
    }
}

/// The stepping rate of one environment.
#[derive(Clone, Debug, Serialize)]
pub struct BenchResult {
    pub env: String,
    /// Steps in one timed run.
    pub steps: u64,
    pub steps_per_s_median: f64,
    pub steps_per_s_min: f64,
    pub steps_per_s_max: f64,
    /// Episodes finished per second in the median run (resets are inside the timing).
    pub episodes_per_s: f64,
}

/// Steps `env` `n` times with the buffered actions, resetting whenever an episode ends.
/// Returns seconds taken and episodes finished.
fn timed_run<E: Env>(env: &mut E, actions: &[u8], n: u64) -> (f64, u64) {
    env.reset(Some(0));
    let mut episodes = 0u64;
    let mut reward_sum = 0.0;
    // Every observation is folded into this, so none can be optimised away; it is looked at
    // once, after the clock stops (a `black_box` inside the loop would force every field of
    // the environment back to memory on every step, which no real consumer does).
    let mut seen = 0u32;
    let mask = actions.len() - 1;
    let start = Instant::now();
    for k in 0..n as usize {
        let step = env.step(actions[k & mask] as usize);
        reward_sum += step.reward;
        seen ^= fold_obs(&step.obs);
        if step.done() {
            seen ^= fold_obs(&env.reset(None));
            episodes += 1;
        }
    }
    let secs = start.elapsed().as_secs_f64();
    black_box((reward_sum, seen));
    (secs, episodes)
}

/// A cheap digest of an observation: its index, or the xor of its components' bits.
#[inline(always)]
fn fold_obs(obs: &Obs) -> u32 {
    match obs {
        Obs::Discrete(s) => *s as u32,
        Obs::Box(b) => b.iter().fold(0, |acc, x| acc ^ x.to_bits()),
    }
}

struct Measure<'a> {
    id: &'a str,
    opts: &'a BenchOptions,
}

impl EnvVisitor for Measure<'_> {
    type Output = BenchResult;

    fn visit<E: Env + 'static>(self, mut env: E) -> BenchResult {
        let n_actions = env.spec().n_actions();
        let mut rng = Rng::seed_from_u64(self.opts.seed);
        let actions: Vec<u8> = (0..ACTION_BUFFER)
            .map(|_| rng.random_range(0..n_actions) as u8)
            .collect();
        // Calibrate the step count so one run takes about `seconds`, warming caches on the way.
        let mut n = 10_000u64;
        loop {
            let (secs, _) = timed_run(&mut env, &actions, n);
            if secs > 0.05 {
                n = ((n as f64) * self.opts.seconds / secs).max(10_000.0) as u64;
                break;
            }
            n *= 4;
        }
        let mut runs: Vec<(f64, u64)> = (0..self.opts.repeats.max(1))
            .map(|_| {
                let (secs, episodes) = timed_run(&mut env, &actions, n);
                (n as f64 / secs, episodes)
            })
            .collect();
        runs.sort_by(|a, b| a.0.total_cmp(&b.0));
        let (median, episodes) = runs[runs.len() / 2];
        BenchResult {
            env: self.id.to_string(),
            steps: n,
            steps_per_s_median: median,
            steps_per_s_min: runs[0].0,
            steps_per_s_max: runs[runs.len() - 1].0,
            episodes_per_s: episodes as f64 * median / n as f64,
        }
    }
}

/// Measures one environment.
pub fn bench_env(id: &str, opts: &BenchOptions) -> Result<BenchResult, EnvError> {
    make_with(id, &Kwargs::new(), Measure { id, opts })
}

/// Formats results as the table `rltui bench` prints.
pub fn format_table(results: &[BenchResult]) -> String {
    let mut out = format!(
        "{:<18} {:>14} {:>14} {:>14} {:>10} {:>12}\n",
        "env", "steps/s", "min", "max", "ns/step", "episodes/s"
    );
    for r in results {
        out.push_str(&format!(
            "{:<18} {:>14} {:>14} {:>14} {:>10.1} {:>12}\n",
            r.env,
            crate::fmt::human(r.steps_per_s_median),
            crate::fmt::human(r.steps_per_s_min),
            crate::fmt::human(r.steps_per_s_max),
            1e9 / r.steps_per_s_median,
            crate::fmt::human(r.episodes_per_s),
        ));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_short_bench_measures_every_default_env() {
        let opts = BenchOptions {
            seconds: 0.001,
            repeats: 1,
            seed: 1,
        };
        for id in DEFAULT_ENVS {
            let r = bench_env(id, &opts).unwrap();
            assert!(r.steps >= 10_000 && r.steps_per_s_median > 0.0, "{r:?}");
        }
        assert!(bench_env("Pong-v5", &opts).is_err());
        assert_eq!(crate::fmt::human(2.5e7), "25.0M");
    }
}

/// Training with the screen attached (drawn on a TestBackend at 200x60, 30 frames a second)
/// beside the same run headless.
#[derive(Clone, Debug, Serialize)]
pub struct TuiBench {
    pub preset: String,
    pub episodes: u64,
    pub headless_steps_per_s: f64,
    pub tui_steps_per_s: f64,
    pub ratio: f64,
    /// Median time to draw one frame of the finished run at 200x60.
    pub frame_ms_200x60: f64,
}

pub(crate) fn run_once(
    config: &crate::config::RunConfig,
    tag: &str,
    tui: bool,
) -> anyhow::Result<(crate::train::Summary, Option<crate::tui::app::App>)> {
    let dir = std::env::temp_dir().join(format!("rltui-bench-{}-{tag}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let run = crate::io::RunDir::create(&dir)?;
    // The screen's run is the screen's worker, at max pace: it lingers, sends the curve and
    // the final state; the headless one is the headless worker.
    let handle = if tui {
        crate::train::spawn_paced(config.clone(), run, crate::train::Pace::Max)?
    } else {
        crate::train::spawn(config.clone(), run)?
    };
    let result = if tui {
        let mut terminal = ratatui::Terminal::new(ratatui::backend::TestBackend::new(200, 60))?;
        let keys = crossbeam_channel::never();
        let app = crate::tui::drive(&mut terminal, &handle, &keys, true)?;
        let s = app
            .finished
            .clone()
            .ok_or_else(|| anyhow::anyhow!("{tag}: no summary"))?;
        (s, Some(app))
    } else {
        let mut summary = None;
        for e in crate::train::polled(&handle.events) {
            match e {
                crate::train::Event::Finished(s) => {
                    summary = Some(*s);
                    break;
                }
                crate::train::Event::Failed(msg) => anyhow::bail!("{tag}: {msg}"),
                _ => {}
            }
        }
        (
            summary.ok_or_else(|| anyhow::anyhow!("{tag}: no summary"))?,
            None,
        )
    };
    drop(handle.commands);
    let _ = handle.thread.join();
    let _ = std::fs::remove_dir_all(&dir);
    Ok(result)
}

/// Headless against screen-attached training of `preset` for `episodes`, alternating runs.
pub fn bench_tui(preset: &str, episodes: u64, repeats: usize) -> anyhow::Result<TuiBench> {
    use crate::config::{Overrides, Source, load};
    let overrides = Overrides {
        episodes: Some(episodes),
        sets: vec!["eval.episodes=0".into()],
        ..Default::default()
    };
    let config = load(Source::Preset(preset), &overrides)?;
    let (mut headless, mut tui) = (Vec::new(), Vec::new());
    let mut last_app = None;
    for i in 0..repeats.max(1) {
        headless.push(
            run_once(&config, &format!("{preset}-h{i}"), false)?
                .0
                .steps_per_s,
        );
        let (s, app) = run_once(&config, &format!("{preset}-t{i}"), true)?;
        tui.push(s.steps_per_s);
        last_app = app;
    }
    headless.sort_by(f64::total_cmp);
    tui.sort_by(f64::total_cmp);
    let app = last_app.expect("a screen run");
    let mut terminal = ratatui::Terminal::new(ratatui::backend::TestBackend::new(200, 60))?;
    let mut times: Vec<f64> = (0..50)
        .map(|_| {
            let start = Instant::now();
            let _ = terminal.draw(|f| crate::tui::ui::draw(f, &app));
            start.elapsed().as_secs_f64() * 1000.0
        })
        .collect();
    times.sort_by(f64::total_cmp);
    let (h, t) = (headless[headless.len() / 2], tui[tui.len() / 2]);
    Ok(TuiBench {
        preset: preset.to_string(),
        episodes,
        headless_steps_per_s: h,
        tui_steps_per_s: t,
        ratio: t / h,
        frame_ms_200x60: times[times.len() / 2],
    })
}

/// Headless training of a preset without and with its TensorBoard event file.
#[derive(Clone, Debug, Serialize)]
pub struct TensorboardBench {
    pub preset: String,
    pub plain_steps_per_s: f64,
    pub tensorboard_steps_per_s: f64,
    /// With over without: 0.97 is the 3 % the event file may cost at most.
    pub ratio: f64,
}

/// `preset` at its own budget (no final evaluation) without and with `output.tensorboard`,
/// alternating `repeats` times; medians of the training rate.
pub fn bench_tensorboard(preset: &str, repeats: usize) -> anyhow::Result<TensorboardBench> {
    use crate::config::{Overrides, Source, load};
    let config = |tb: bool| {
        let overrides = Overrides {
            sets: vec!["eval.episodes=0".into(), format!("output.tensorboard={tb}")],
            ..Default::default()
        };
        load(Source::Preset(preset), &overrides)
    };
    let (plain, with) = (config(false)?, config(true)?);
    let (mut a, mut b, mut ratios) = (Vec::new(), Vec::new(), Vec::new());
    for i in 0..repeats.max(1) {
        let rate = |c, tag: &str| -> anyhow::Result<f64> {
            Ok(run_once(c, &format!("{preset}-{tag}{i}"), false)?
                .0
                .steps_per_s)
        };
        // Which goes first alternates, so neither gains from going second.
        let (p, t) = if i % 2 == 0 {
            let p = rate(&plain, "p")?;
            (p, rate(&with, "tb")?)
        } else {
            let t = rate(&with, "tb")?;
            (rate(&plain, "p")?, t)
        };
        a.push(p);
        b.push(t);
        ratios.push(t / p);
    }
    let median =
        |v: &mut Vec<f64>| training::Spread::of(std::mem::take(v)).map_or(0.0, |s| s.median);
    // The ratio is the median of each pair's (runs side by side): a machine whose speed
    // drifts over the sitting moves both runs of a pair alike.
    Ok(TensorboardBench {
        preset: preset.to_string(),
        plain_steps_per_s: median(&mut a),
        tensorboard_steps_per_s: median(&mut b),
        ratio: median(&mut ratios),
    })
}

/// A sweep timed on one thread and on `jobs`.
#[derive(Clone, Debug, serde::Serialize)]
pub struct SweepBench {
    pub sweep: String,
    pub runs: usize,
    pub jobs: usize,
    pub repeats: usize,
    pub one_job_s: f64,
    pub many_jobs_s: f64,
    pub speedup: f64,
}

/// Runs a sweep preset `repeats` times with 1 job and with `jobs`, alternating, into
/// temporary folders (removed after); medians of the wall times.
pub fn bench_sweep(name: &str, jobs: usize, repeats: usize) -> anyhow::Result<SweepBench> {
    let spec = match crate::sweep::from_preset(name) {
        Some(spec) => spec?,
        None => anyhow::bail!(
            "unknown sweep preset `{name}`; sweep presets: {}",
            crate::presets::sweep_names().join(", ")
        ),
    };
    spec.check()?;
    let manifest = crate::sweep::Manifest {
        sweep: spec.clone(),
        shard: None,
    };
    let base = std::env::temp_dir().join(format!("rltui-bench-sweep-{}", std::process::id()));
    let mut times: [Vec<f64>; 2] = [Vec::new(), Vec::new()];
    let mut runs = 0;
    let result = (|| -> anyhow::Result<()> {
        for r in 0..repeats {
            for (slot, j) in [1, jobs].into_iter().enumerate() {
                let dir = base.join(format!("{r}-{j}"));
                let _lock = crate::sweep::prepare(&manifest, &dir)?;
                let started = Instant::now();
                let stop = crate::sweep::SweepStop::default();
                let f = crate::sweep::run_sweep(&manifest, &dir, j, &|_, _| {}, &stop)?;
                times[slot].push(started.elapsed().as_secs_f64());
                runs = f.rows.len();
                let _ = std::fs::remove_dir_all(&dir);
            }
        }
        Ok(())
    })();
    let _ = std::fs::remove_dir_all(&base);
    result?;
    let median =
        |v: &mut Vec<f64>| training::Spread::of(std::mem::take(v)).map_or(0.0, |s| s.median);
    let (one, many) = (median(&mut times[0]), median(&mut times[1]));
    Ok(SweepBench {
        sweep: name.to_string(),
        runs,
        jobs,
        repeats,
        one_job_s: one,
        many_jobs_s: many,
        speedup: one / many,
    })
}
