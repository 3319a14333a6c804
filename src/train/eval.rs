//! Evaluation episodes: the policy acting with little or no exploration, from its own seed,
//! counted the way each environment's users count success.

use rand::{RngExt, SeedableRng};
use serde::{Deserialize, Serialize};

use super::StateMap;
use crate::agent::{AgentKind, QTable};
use crate::env::{Env, Obs, Rng};

/// The `eval` block of a summary.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EvalResult {
    pub episodes: u64,
    /// Environment steps over all evaluation episodes.
    pub steps: u64,
    pub mean_return: f64,
    pub std_return: f64,
    pub mean_length: f64,
    pub success_rate: f64,
    /// Taxi: illegal pickups and drop-offs per episode.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub penalties_per_episode: Option<f64>,
    /// Episodes cut at `eval.max_steps` (counted as failures).
    pub cut_at_max_steps: u64,
}

/// How the evaluated policy acts.
pub struct Policy<'a> {
    pub kind: AgentKind,
    pub q: &'a QTable,
    pub epsilon: f64,
}

impl Policy<'_> {
    #[inline]
    fn act(&self, s: usize, rng: &mut Rng) -> usize {
        let n = self.q.n_actions();
        if self.kind == AgentKind::Random
            || (self.epsilon > 0.0 && rng.random::<f64>() < self.epsilon)
        {
            rng.random_range(0..n)
        } else {
            self.q.argmax(s)
        }
    }
}

/// Runs `episodes` evaluation episodes of a table policy, each at most `max_steps` long.
pub fn evaluate<E: Env + ?Sized>(
    env: &mut E,
    map: &StateMap,
    policy: &Policy,
    episodes: u64,
    max_steps: u64,
    seed: u64,
) -> EvalResult {
    evaluate_with(env, episodes, max_steps, seed, |obs, rng| {
        policy.act(map.index(obs), rng)
    })
}

/// Runs `episodes` evaluation episodes of any policy (`act` picks an action for an
/// observation, drawing from the evaluation's own generator if it explores).
pub fn evaluate_with<E: Env + ?Sized>(
    env: &mut E,
    episodes: u64,
    max_steps: u64,
    seed: u64,
    mut act: impl FnMut(&Obs, &mut Rng) -> usize,
) -> EvalResult {
    let spec = env.spec().clone();
    let mut rng = Rng::seed_from_u64(seed ^ 0x5eed_e7a1);
    let mut returns = Vec::with_capacity(episodes as usize);
    let (mut len_sum, mut successes, mut penalties, mut cut) = (0u64, 0u64, 0u64, 0u64);
    for e in 0..episodes {
        let mut obs = env.reset(Some(seed.wrapping_add(e)));
        let mut ret = 0.0;
        let mut len = 0u64;
        let success = loop {
            let step = env.step(act(&obs, &mut rng));
            ret += step.reward;
            len += 1;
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
            obs = step.obs;
        };
        successes += success as u64;
        len_sum += len;
        returns.push(ret);
    }
    let n = episodes.max(1) as f64;
    let mean = returns.iter().sum::<f64>() / n;
    let var = returns.iter().map(|r| (r - mean) * (r - mean)).sum::<f64>() / n;
    EvalResult {
        episodes,
        steps: len_sum,
        mean_return: mean,
        std_return: var.sqrt(),
        mean_length: len_sum as f64 / n,
        success_rate: successes as f64 / n,
        penalties_per_episode: spec.penalty_reward.map(|_| penalties as f64 / n),
        cut_at_max_steps: cut,
    }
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
