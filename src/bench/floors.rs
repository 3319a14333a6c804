//! The floors `rltui bench --train` holds three presets against: each preset's training
//! written as plainly as a person would write it by hand, with nothing of the engine (no
//! budgets, schedules, statistics, run folder, commands or checks), the same dynamics and the
//! same update rule. What the engine costs is the gap between a preset and its floor.
//!
//! Plain means what a person writes first: a flat `Vec<f64>` table indexed `s * n + a`,
//! `rng.random::<f64>() < epsilon`, a scan of the row for the greedy action and for the
//! bootstrap, the observation rounded to f32 as Gymnasium's is. No kept greedy actions, no
//! integer thresholds: those are the engine's own work, and it must earn them.

use std::time::Instant;

use rand::{RngExt as _, SeedableRng};

use crate::env::Rng;

/// One timed run of a floor.
#[derive(Clone, Copy, Debug)]
pub struct FloorRun {
    pub steps: u64,
    pub seconds: f64,
    /// The mean return of the last 100 episodes: a check that the loop learned.
    pub last100: f64,
}

impl FloorRun {
    pub fn steps_per_s(&self) -> f64 {
        self.steps as f64 / self.seconds.max(1e-9)
    }
}

/// The floor of a preset, if it has one.
pub fn floor_of(preset: &str) -> Option<fn(u64) -> FloorRun> {
    match preset {
        "cartpole_q" => Some(cartpole_q),
        "mountaincar_q" => Some(mountaincar_q),
        "taxi_q" => Some(taxi_q),
        _ => None,
    }
}

/// The first greedy action of a row (numpy's `argmax`).
fn argmax(row: &[f64]) -> usize {
    let mut best = 0;
    for a in 1..row.len() {
        if row[a] > row[best] {
            best = a;
        }
    }
    best
}

/// The largest value of a row.
fn max(row: &[f64]) -> f64 {
    row.iter().copied().fold(f64::NEG_INFINITY, f64::max)
}

/// Epsilon-greedy on row `s` of `q`.
fn act(q: &[f64], s: usize, n: usize, epsilon: f64, rng: &mut Rng) -> usize {
    if rng.random::<f64>() < epsilon {
        rng.random_range(0..n)
    } else {
        argmax(&q[s * n..s * n + n])
    }
}

/// The Q-learning update of `Q[s, a]` from reward `r` and next state `s2`: no bootstrap past
/// a terminal state.
fn learn(
    q: &mut [f64],
    n: usize,
    (s, a, r, s2): (usize, usize, f64, usize),
    terminated: bool,
    alpha: f64,
    gamma: f64,
) {
    let target = if terminated {
        r
    } else {
        r + gamma * max(&q[s2 * n..s2 * n + n])
    };
    q[s * n + a] += alpha * (target - q[s * n + a]);
}

/// Keeps the last 100 returns' mean.
fn mean_last(returns: &[f64]) -> f64 {
    let tail = &returns[returns.len().saturating_sub(100)..];
    tail.iter().sum::<f64>() / tail.len().max(1) as f64
}

/// `cartpole_q`: CartPole-v1 (Gymnasium's equations in f64, the observation rounded to f32,
/// the 500-step limit), 6 bins a dimension (`np.digitize` on `linspace` edges), Q-learning
/// with alpha 0.1, gamma 0.99, epsilon 1.0 x 0.995 an episode down to 0.01, for `episodes`
/// episodes (the preset's 2000, or a longer budget).
pub fn cartpole_q(episodes: u64) -> FloorRun {
    const BINS: usize = 6;
    let bounds = [(-2.4f64, 2.4f64), (-3.0, 3.0), (-0.418, 0.418), (-3.5, 3.5)];
    let edges: Vec<Vec<f64>> = bounds
        .iter()
        .map(|&(lo, hi)| {
            let step = (hi - lo) / BINS as f64;
            (1..BINS).map(|i| i as f64 * step + lo).collect()
        })
        .collect();
    let state_of = |x: &[f64; 4]| {
        let mut s = 0;
        for d in 0..4 {
            let v = f64::from(x[d] as f32);
            s = s * BINS + edges[d].iter().filter(|&&e| e <= v).count();
        }
        s
    };
    let step = |x: &mut [f64; 4], a: usize| {
        let (gravity, masscart, masspole, length, tau) = (9.8, 1.0, 0.1, 0.5, 0.02);
        let total_mass = masscart + masspole;
        let polemass_length = masspole * length;
        let theta_threshold = 12.0 * 2.0 * std::f64::consts::PI / 360.0;
        let [pos, vel, theta, theta_dot] = *x;
        let force = if a == 1 { 10.0 } else { -10.0 };
        let (sin, cos) = theta.sin_cos();
        let temp = (force + polemass_length * theta_dot * theta_dot * sin) / total_mass;
        let theta_acc = (gravity * sin - cos * temp)
            / (length * (4.0 / 3.0 - masspole * cos * cos / total_mass));
        let x_acc = temp - polemass_length * theta_acc * cos / total_mass;
        *x = [
            pos + tau * vel,
            vel + tau * x_acc,
            theta + tau * theta_dot,
            theta_dot + tau * theta_acc,
        ];
        x[0] < -2.4 || x[0] > 2.4 || x[2] < -theta_threshold || x[2] > theta_threshold
    };
    let mut rng = Rng::seed_from_u64(0);
    let n = 2;
    let mut q = vec![0.0; BINS.pow(4) * n];
    let (alpha, gamma) = (0.1, 0.99);
    let mut epsilon = 1.0f64;
    let mut returns = Vec::new();
    let mut steps = 0u64;
    let t0 = Instant::now();
    for _ in 0..episodes {
        let mut x: [f64; 4] = std::array::from_fn(|_| rng.random_range(-0.05..0.05));
        let mut s = state_of(&x);
        let mut ret = 0.0;
        for _ in 0..500 {
            let a = act(&q, s, n, epsilon, &mut rng);
            let terminated = step(&mut x, a);
            let s2 = state_of(&x);
            learn(&mut q, n, (s, a, 1.0, s2), terminated, alpha, gamma);
            s = s2;
            ret += 1.0;
            steps += 1;
            if terminated {
                break;
            }
        }
        returns.push(ret);
        epsilon = (epsilon * 0.995).max(0.01);
    }
    FloorRun {
        steps,
        seconds: t0.elapsed().as_secs_f64(),
        last100: mean_last(&returns),
    }
}

/// `mountaincar_q`: MountainCar-v0 (Gymnasium's equations in f64, the observation rounded to
/// f32, the 200-step limit), 20 x 20 bins over [-1.2, 0.6] x [-0.07, 0.07] (`np.digitize` on
/// `linspace` edges, as the preset's), Q-learning with alpha 0.1, gamma 0.99, epsilon 1.0 x
/// 0.995 an episode down to 0.01, for `episodes` episodes (the preset's 6000, or longer).
pub fn mountaincar_q(episodes: u64) -> FloorRun {
    mountaincar(Bins::Digitize, episodes)
}

/// How the MountainCar floor finds a bin.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Bins {
    /// `np.digitize(x, np.linspace(lo, hi, 21)[1:-1])`: the preset's rule, the edges counted.
    Digitize,
    /// `int((x - lo) / (hi - lo) * 20)`, capped at 19: the tutorials' arithmetic form, which
    /// can differ from the preset's rule by a bin at an edge.
    Arithmetic,
}

/// The MountainCar floor with the given way of finding bins.
pub fn mountaincar(bins: Bins, episodes: u64) -> FloorRun {
    const BINS: usize = 20;
    let edges = |lo: f64, hi: f64| -> Vec<f64> {
        let step = (hi - lo) / BINS as f64;
        (1..BINS).map(|i| i as f64 * step + lo).collect()
    };
    let (pos_edges, vel_edges) = (edges(-1.2, 0.6), edges(-0.07, 0.07));
    let bin = |x: f64, lo: f64, hi: f64, edges: &[f64]| {
        let x = f64::from(x as f32);
        match bins {
            Bins::Digitize => edges.iter().filter(|&&e| e <= x).count(),
            Bins::Arithmetic => (((x - lo) / (hi - lo) * BINS as f64) as usize).min(BINS - 1),
        }
    };
    let state_of = |pos: f64, vel: f64| {
        bin(pos, -1.2, 0.6, &pos_edges) * BINS + bin(vel, -0.07, 0.07, &vel_edges)
    };
    let mut rng = Rng::seed_from_u64(0);
    let n = 3;
    let mut q = vec![0.0; BINS * BINS * n];
    let (alpha, gamma) = (0.1, 0.99);
    let mut epsilon = 1.0f64;
    let mut returns = Vec::new();
    let mut steps = 0u64;
    let t0 = Instant::now();
    for _ in 0..episodes {
        let (mut pos, mut vel): (f64, f64) = (rng.random_range(-0.6..-0.4), 0.0);
        let mut s = state_of(pos, vel);
        let mut ret = 0.0;
        for _ in 0..200 {
            let a = act(&q, s, n, epsilon, &mut rng);
            vel =
                (vel + (a as f64 - 1.0) * 0.001 + (3.0 * pos).cos() * (-0.0025)).clamp(-0.07, 0.07);
            pos = (pos + vel).clamp(-1.2, 0.6);
            if pos == -1.2 && vel < 0.0 {
                vel = 0.0;
            }
            let terminated = pos >= 0.5 && vel >= 0.0;
            let s2 = state_of(pos, vel);
            learn(&mut q, n, (s, a, -1.0, s2), terminated, alpha, gamma);
            s = s2;
            ret -= 1.0;
            steps += 1;
            if terminated {
                break;
            }
        }
        returns.push(ret);
        epsilon = (epsilon * 0.995).max(0.01);
    }
    FloorRun {
        steps,
        seconds: t0.elapsed().as_secs_f64(),
        last100: mean_last(&returns),
    }
}

/// `taxi_q`: Taxi-v3 through Gymnasium's transition table `P[s][a]` (built once, as
/// Gymnasium's constructor does; Taxi is deterministic, so one outcome each) and its start
/// distribution, no time limit, Q-learning with alpha 0.1, gamma 0.6, epsilon 0.1, 100,000
/// episodes (the preset's) or `episodes`: the loop of the tutorial the preset follows.
pub fn taxi_q(episodes: u64) -> FloorRun {
    let env = crate::env::make("Taxi-v3", &Default::default()).expect("Taxi-v3 is registered");
    let model = env.model().expect("Taxi has a transition table");
    let (n_states, n) = (model.n_states(), model.n_actions());
    // P[s][a] = (next state, reward, terminated).
    let p: Vec<(usize, f64, bool)> = (0..n_states * n)
        .map(|i| {
            let o = &model.outcomes(i / n, i % n)[0];
            (o.next, o.reward, o.terminated)
        })
        .collect();
    let mut rng = Rng::seed_from_u64(0);
    let mut q = vec![0.0; n_states * n];
    let (alpha, gamma, epsilon) = (0.1, 0.6, 0.1);
    let mut returns = Vec::new();
    let mut steps = 0u64;
    let t0 = Instant::now();
    for _ in 0..episodes {
        let mut s = model.sample_initial(&mut rng);
        let mut ret = 0.0;
        loop {
            let a = act(&q, s, n, epsilon, &mut rng);
            let (s2, r, terminated) = p[s * n + a];
            learn(&mut q, n, (s, a, r, s2), terminated, alpha, gamma);
            s = s2;
            ret += r;
            steps += 1;
            if terminated {
                break;
            }
        }
        returns.push(ret);
    }
    FloorRun {
        steps,
        seconds: t0.elapsed().as_secs_f64(),
        last100: mean_last(&returns),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Each floor is a working learner, not only a fast loop: its last 100 episodes are far
    /// above a random agent's (CartPole ~22, MountainCar -200, Taxi ~ -770).
    #[test]
    fn every_floor_learns() {
        let c = cartpole_q(2000);
        assert!(c.last100 > 60.0, "cartpole {}", c.last100);
        let t = taxi_q(100_000);
        assert!(t.last100 > 0.0, "taxi {}", t.last100);
        let m = mountaincar_q(6000);
        assert!(m.last100 > -200.0, "mountaincar {}", m.last100);
        assert!(floor_of("maze_q").is_none() && floor_of("taxi_q").is_some());
    }
}
