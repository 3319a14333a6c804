//! Evaluation episodes: the policy acting with little or no exploration, from its own seed,
//! counted the way each environment's users count success.

use rand::{RngExt, SeedableRng};
use serde::{Deserialize, Serialize};

use super::StateMap;
use super::stop::StopFlag;
use crate::agent::QTable;
use crate::env::{Env, Obs, Rng};

/// The `eval` block of a summary.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EvalResult {
    pub episodes: u64,
    /// Environment steps over all evaluation episodes.
    pub steps: u64,
    #[serde(deserialize_with = "super::summary::nan_if_null")]
    pub mean_return: f64,
    #[serde(deserialize_with = "super::summary::nan_if_null")]
    pub std_return: f64,
    #[serde(deserialize_with = "super::summary::nan_if_null")]
    pub mean_length: f64,
    #[serde(deserialize_with = "super::summary::nan_if_null")]
    pub success_rate: f64,
    /// Taxi: illegal pickups and drop-offs per episode.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub penalties_per_episode: Option<f64>,
    /// Episodes cut at `eval.max_steps` (counted as failures).
    pub cut_at_max_steps: u64,
    /// The evaluation was stopped (a quit, a signal) before its last episode: `episodes`
    /// counts those it finished.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub stopped: bool,
    /// With `stopped`: the episodes the test was to run, so a stopped test says how far it got
    /// ("test stopped after 1 of 200 episodes") instead of passing for a result.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub planned: Option<u64>,
}

impl EvalResult {
    /// "test stopped after 1 of 200 episodes": what a stopped test is, in place of its numbers.
    pub fn stopped_text(&self) -> Option<String> {
        self.stopped.then(|| match self.planned {
            Some(p) => format!("test stopped after {} of {} episodes", self.episodes, p),
            None => format!("test stopped after {} episodes", self.episodes),
        })
    }
}

/// How the evaluated policy acts.
pub struct Policy<'a> {
    /// Acts uniformly whatever the table says (the random baseline).
    pub uniform: bool,
    pub q: &'a QTable,
    pub epsilon: f64,
}

impl Policy<'_> {
    #[inline]
    fn act(&self, s: usize, rng: &mut Rng) -> usize {
        let n = self.q.n_actions();
        if self.uniform || (self.epsilon > 0.0 && rng.random::<f64>() < self.epsilon) {
            rng.random_range(0..n)
        } else {
            self.q.argmax(s)
        }
    }
}

/// Steps between two looks at the stop flag.
const STOP_CHECK_STEPS: u64 = 1 << 12;

/// Runs `episodes` evaluation episodes of a table policy, each at most `max_steps` long.
pub fn evaluate<E: Env + ?Sized>(
    env: &mut E,
    map: &StateMap,
    policy: &Policy,
    episodes: u64,
    max_steps: u64,
    seed: u64,
    stop: &StopFlag,
) -> EvalResult {
    evaluate_with(env, episodes, max_steps, seed, stop, |obs, rng| {
        policy.act(map.index(obs), rng)
    })
}

/// Runs `episodes` evaluation episodes of any policy (`act` picks an action for an
/// observation, drawing from the evaluation's own generator if it explores). Memory does not
/// grow with `episodes` (the mean and spread are kept running), and a raised `stop` ends it
/// within a few thousand steps: the result then counts the episodes finished and says it
/// was stopped.
pub fn evaluate_with<E: Env + ?Sized>(
    env: &mut E,
    episodes: u64,
    max_steps: u64,
    seed: u64,
    stop: &StopFlag,
    mut act: impl FnMut(&Obs, &mut Rng) -> usize,
) -> EvalResult {
    let spec = env.spec().clone();
    let mut rng = Rng::seed_from_u64(seed ^ 0x5eed_e7a1);
    // The sum in episode order (the mean as a list's sum gives it, to the bit), and Welford's
    // running mean and sum of squared deviations for the spread.
    let (mut sum, mut mean, mut m2) = (0.0f64, 0.0f64, 0.0f64);
    let (mut len_sum, mut successes, mut penalties, mut cut) = (0u64, 0u64, 0u64, 0u64);
    let (mut done, mut since_look, mut stopped) = (0u64, 0u64, false);
    'episodes: for e in 0..episodes {
        let mut obs = env.reset(Some(seed.wrapping_add(e)));
        let mut ret = 0.0;
        let mut len = 0u64;
        let success = loop {
            let step = env.step(act(&obs, &mut rng));
            ret += step.reward;
            len += 1;
            since_look += 1;
            if Some(step.reward) == spec.penalty_reward {
                penalties += 1;
            }
            if step.done() {
                break spec.success.judge(&step);
            }
            if len >= max_steps {
                cut += 1;
                break false;
            }
            if since_look >= STOP_CHECK_STEPS {
                since_look = 0;
                if stop.raised() {
                    stopped = true;
                    break 'episodes;
                }
            }
            obs = step.obs;
        };
        done += 1;
        successes += success as u64;
        len_sum += len;
        sum += ret;
        let delta = ret - mean;
        mean += delta / done as f64;
        m2 += delta * (ret - mean);
        if stop.raised() {
            stopped = done < episodes;
            break;
        }
    }
    let n = done.max(1) as f64;
    EvalResult {
        episodes: done,
        stopped,
        planned: stopped.then_some(episodes),
        steps: len_sum,
        mean_return: sum / n,
        std_return: (m2 / n).sqrt(),
        mean_length: len_sum as f64 / n,
        success_rate: successes as f64 / n,
        penalties_per_episode: spec.penalty_reward.map(|_| penalties as f64 / n),
        cut_at_max_steps: cut,
    }
}

/// Root-mean-square difference of two tables of the same shape over the rows of `states`
/// only (the states a learner acts in).
pub fn rmse_over(a: &QTable, b: &QTable, states: &[usize]) -> f64 {
    let mut sum = 0.0;
    let mut n = 0usize;
    for &s in states {
        for (x, y) in a.row(s).iter().zip(b.row(s)) {
            sum += (x - y) * (x - y);
            n += 1;
        }
    }
    (sum / n.max(1) as f64).sqrt()
}

/// Root-mean-square difference of two tables of the same shape.
pub fn rmse(a: &QTable, b: &QTable) -> f64 {
    let n = a.values().len().max(1) as f64;
    (a.values()
        .iter()
        .zip(b.values())
        .map(|(x, y)| (x - y) * (x - y))
        .sum::<f64>()
        / n)
        .sqrt()
}
