//! `mountaincar_q` written as plainly as a person would, with nothing of the engine: Gymnasium's
//! MountainCar-v0 dynamics in f64 (the observation rounded to f32, as Gymnasium's is), 20 x 20
//! equal bins over [-1.2, 0.6] x [-0.07, 0.07], Q-learning with alpha 0.1, gamma 0.99, epsilon
//! 1.0 x 0.995 an episode down to 0.01, the 200-step limit, 6000 episodes. A floor to hold
//! `rltui bench --train --preset mountaincar_q` against (issue 21 asks for 0.9 of it).
//!
//! `cargo run --release --example floor_mountaincar [REPEATS]`

use rand::{RngExt as _, SeedableRng};
use rltui::env::Rng;
use std::time::Instant;

const BINS: usize = 20;

/// One step of MountainCar-v0; whether the car reached the flag.
fn step(pos: &mut f64, vel: &mut f64, action: usize) -> bool {
    let v =
        (*vel + (action as f64 - 1.0) * 0.001 + (3.0 * *pos).cos() * (-0.0025)).clamp(-0.07, 0.07);
    let p = (*pos + v).clamp(-1.2, 0.6);
    *vel = if p == -1.2 && v < 0.0 { 0.0 } else { v };
    *pos = p;
    p >= 0.5 && *vel >= 0.0
}

/// The bin of each coordinate of the f32 observation, as a table index.
fn state(pos: f64, vel: f64) -> usize {
    let bin = |x: f64, lo: f64, hi: f64| {
        let x = f64::from(x as f32);
        (((x - lo) / (hi - lo) * BINS as f64) as usize).min(BINS - 1)
    };
    bin(pos, -1.2, 0.6) * BINS + bin(vel, -0.07, 0.07)
}

fn main() {
    let repeats = std::env::args()
        .nth(1)
        .and_then(|v| v.parse().ok())
        .unwrap_or(5);
    for _ in 0..repeats {
        let mut rng = Rng::seed_from_u64(0);
        let mut q = vec![0f64; BINS * BINS * 3];
        let (alpha, gamma) = (0.1, 0.99);
        let mut eps = 1.0f64;
        let greedy = |q: &[f64], s: usize| {
            let row = &q[3 * s..3 * s + 3];
            (0..3).fold(0, |best, a| if row[a] > row[best] { a } else { best })
        };
        let t0 = Instant::now();
        let mut steps = 0u64;
        for _ep in 0..6000 {
            let (mut pos, mut vel) = (rng.random_range(-0.6..-0.4), 0.0);
            let mut s = state(pos, vel);
            for _t in 0..200 {
                let a = if rng.random::<f64>() < eps {
                    rng.random_range(0..3)
                } else {
                    greedy(&q, s)
                };
                let done = step(&mut pos, &mut vel, a);
                let s2 = state(pos, vel);
                let best = q[3 * s2..3 * s2 + 3]
                    .iter()
                    .copied()
                    .fold(f64::MIN, f64::max);
                let target = if done { -1.0 } else { -1.0 + gamma * best };
                q[3 * s + a] += alpha * (target - q[3 * s + a]);
                s = s2;
                steps += 1;
                if done {
                    break;
                }
            }
            eps = (eps * 0.995).max(0.01);
        }
        let dt = t0.elapsed().as_secs_f64();
        println!("{steps} steps {:.1}M/s", steps as f64 / dt / 1e6);
    }
}
