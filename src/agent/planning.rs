//! Policy iteration and value iteration on an environment's transition model: the exact
//! answer tabular learners are measured against.

use std::time::Instant;

use super::QTable;
use super::qtable::argmax;
use crate::env::TabularModel;

/// What a planner found.
#[derive(Clone, Debug, PartialEq)]
pub struct Plan {
    pub q: QTable,
    pub v: Vec<f64>,
    pub policy: Vec<usize>,
    /// Value iteration: sweeps. Policy iteration: policy improvements.
    pub iterations: u64,
    /// Value-update passes over all states (policy iteration: all evaluation sweeps).
    pub sweeps: u64,
    pub converged: bool,
    /// A stop (a quit, a signal) cut it short: the plan is the last sweep's.
    pub stopped: bool,
    pub wall_s: f64,
}

/// `Q[s,a] = sum over outcomes of p * (r + gamma * V[s'])`, with no future past a terminal.
pub fn q_from_v(model: &TabularModel, v: &[f64], gamma: f64) -> QTable {
    let (ns, na) = (model.n_states(), model.n_actions());
    let mut values = Vec::with_capacity(ns * na);
    for s in 0..ns {
        for a in 0..na {
            values.push(backup(model, v, gamma, s, a));
        }
    }
    QTable::from_values(ns, na, values).expect("shape")
}

#[inline]
fn backup(model: &TabularModel, v: &[f64], gamma: f64, s: usize, a: usize) -> f64 {
    model
        .outcomes(s, a)
        .iter()
        .map(|o| {
            let future = if o.terminated { 0.0 } else { gamma * v[o.next] };
            o.prob * (o.reward + future)
        })
        .sum()
}

/// Synchronous value iteration: `V <- max_a backup(V)` until the largest change is below
/// `theta`, or `max_sweeps`, or `stop()` says so (asked once a sweep: a sweep of the largest
/// model takes well under a millisecond, and `max_sweeps` may be hours of them).
pub fn value_iteration(
    model: &TabularModel,
    gamma: f64,
    theta: f64,
    max_sweeps: u64,
    stop: &dyn Fn() -> bool,
) -> Plan {
    let start = Instant::now();
    let (ns, na) = (model.n_states(), model.n_actions());
    let mut v = vec![0.0; ns];
    let mut next = vec![0.0; ns];
    let mut sweeps = 0;
    let mut converged = false;
    let mut stopped = false;
    while sweeps < max_sweeps {
        if stop() {
            stopped = true;
            break;
        }
        sweeps += 1;
        let mut delta = 0.0f64;
        for s in 0..ns {
            let best = (0..na)
                .map(|a| backup(model, &v, gamma, s, a))
                .fold(f64::NEG_INFINITY, f64::max);
            delta = delta.max((best - v[s]).abs());
            next[s] = best;
        }
        std::mem::swap(&mut v, &mut next);
        if delta < theta {
            converged = true;
            break;
        }
    }
    let q = q_from_v(model, &v, gamma);
    let policy = (0..ns).map(|s| q.argmax(s)).collect();
    Plan {
        q,
        v,
        policy,
        iterations: sweeps,
        sweeps,
        converged,
        stopped,
        wall_s: start.elapsed().as_secs_f64(),
    }
}

/// Policy iteration: evaluate the policy (sweeps to `theta`), improve it greedily (ties to
/// the lowest action), until it no longer changes or `max_iterations` improvements, or
/// `stop()` says so (asked before every evaluation sweep).
pub fn policy_iteration(
    model: &TabularModel,
    gamma: f64,
    theta: f64,
    max_iterations: u64,
    stop: &dyn Fn() -> bool,
) -> Plan {
    let start = Instant::now();
    let (ns, na) = (model.n_states(), model.n_actions());
    let mut v = vec![0.0; ns];
    let mut policy = vec![0usize; ns];
    let mut iterations = 0;
    let mut sweeps = 0;
    let mut converged = false;
    // An evaluation that cannot converge (gamma 1 with a loop) is cut here.
    let max_eval_sweeps = 100_000;
    let mut stopped = false;
    'improve: while iterations < max_iterations {
        iterations += 1;
        for _ in 0..max_eval_sweeps {
            if stop() {
                stopped = true;
                break 'improve;
            }
            sweeps += 1;
            let mut delta = 0.0f64;
            for s in 0..ns {
                let new = backup(model, &v, gamma, s, policy[s]);
                delta = delta.max((new - v[s]).abs());
                v[s] = new;
            }
            if delta < theta {
                break;
            }
        }
        let mut stable = true;
        for (s, p) in policy.iter_mut().enumerate() {
            let row: Vec<f64> = (0..na).map(|a| backup(model, &v, gamma, s, a)).collect();
            let best = argmax(&row);
            // Keep the current action unless another is strictly better, so ties cannot
            // make the policy oscillate.
            if row[best] > row[*p] + theta.max(1e-12) {
                *p = best;
                stable = false;
            }
        }
        if stable {
            converged = true;
            break;
        }
    }
    let q = q_from_v(model, &v, gamma);
    Plan {
        q,
        v,
        policy,
        iterations,
        sweeps,
        converged,
        stopped,
        wall_s: start.elapsed().as_secs_f64(),
    }
}

/// The value of the start: V averaged over the reset distribution.
pub fn start_value(model: &TabularModel, v: &[f64]) -> f64 {
    model.initial().iter().zip(v).map(|(p, x)| p * x).sum()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::env::{Kwargs, make};

    #[test]
    fn both_planners_find_the_mazes_optimum() {
        let env = make("Maze", &Kwargs::new()).unwrap();
        let m = env.model().unwrap();
        let vi = value_iteration(m, 0.9, 1e-12, 100_000, &|| false);
        let pi = policy_iteration(m, 0.9, 1e-12, 1000, &|| false);
        assert!(vi.converged && pi.converged);
        assert!((start_value(m, &vi.v) - 0.52919).abs() < 1e-5);
        assert!((start_value(m, &pi.v) - 0.52919).abs() < 1e-5);
        assert_eq!(vi.policy[0], pi.policy[0]);
        // The optimal first move is DOWN.
        assert_eq!(vi.policy[0], 1);
    }

    #[test]
    fn frozen_lake_8x8_value_is_the_known_optimum() {
        let env = make("FrozenLake8x8-v1", &Kwargs::new()).unwrap();
        let m = env.model().unwrap();
        let vi = value_iteration(m, 1.0, 1e-10, 100_000, &|| false);
        // Gymnasium's registry notes the optimum success rate is about 0.91 (undiscounted).
        let v0 = start_value(m, &vi.v);
        assert!(v0 > 0.95 && v0 <= 1.0, "{v0}");
    }
}
