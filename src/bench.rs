//! `rltui bench`: raw environment stepping with pre-drawn random actions, the counterpart of
//! `../shared/bench/python/a_stepping.py` (`gym.make` + pre-generated actions, resets included).
//!
//! Each environment's loop is compiled for its concrete type (through [`make_with`]), as the
//! training loop is, so the figure is what the engine can actually reach.

use std::hint::black_box;
use std::time::Instant;

use rand::{RngExt, SeedableRng};
use serde::Serialize;

use crate::env::{Env, EnvError, EnvVisitor, Kwargs, Rng, make_with};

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
    let mask = actions.len() - 1;
    let start = Instant::now();
    for k in 0..n as usize {
        let step = env.step(actions[k & mask] as usize);
        reward_sum += step.reward;
        if step.done() {
            black_box(step.obs);
            env.reset(None);
            episodes += 1;
        }
    }
    let secs = start.elapsed().as_secs_f64();
    black_box(reward_sum);
    (secs, episodes)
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
            human(r.steps_per_s_median),
            human(r.steps_per_s_min),
            human(r.steps_per_s_max),
            1e9 / r.steps_per_s_median,
            human(r.episodes_per_s),
        ));
    }
    out
}

/// `123456789.0` as `123.5M`.
pub fn human(x: f64) -> String {
    match x {
        x if x >= 1e9 => format!("{:.2}G", x / 1e9),
        x if x >= 1e6 => format!("{:.1}M", x / 1e6),
        x if x >= 1e3 => format!("{:.1}k", x / 1e3),
        x => format!("{x:.0}"),
    }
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
        assert_eq!(human(2.5e7), "25.0M");
    }
}
