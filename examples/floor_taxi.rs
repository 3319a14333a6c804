//! The fastest tabular Q-learning loop on Taxi we can write by hand, with none of the engine
//! (no budgets, schedules, statistics, commands or time limit): a floor to hold `rltui bench
//! --train --preset taxi_q` against. Its steps per second over `rltui bench --env Taxi-v3`
//! bounds what any training loop can reach of raw stepping (issue 3 asks for half).
//!
//! `cargo run --release --example floor_taxi [REPEATS]`

use rand::{Rng as _, RngExt as _, SeedableRng};
use rltui::env::Rng;
use std::time::Instant;

fn main() {
    let env = rltui::env::make("Taxi-v3", &Default::default()).expect("Taxi-v3 is registered");
    let m = env.model().expect("Taxi has a model").clone();
    let (ns, na) = (m.n_states(), m.n_actions());
    let mut next = vec![0u32; ns * na];
    let mut rew = vec![0f64; ns * na];
    let mut term = vec![false; ns * na];
    for s in 0..ns {
        for a in 0..na {
            let o = &m.outcomes(s, a)[0];
            next[s * na + a] = o.next as u32;
            rew[s * na + a] = o.reward;
            term[s * na + a] = o.terminated;
        }
    }
    let repeats = std::env::args()
        .nth(1)
        .and_then(|v| v.parse().ok())
        .unwrap_or(5);
    for _ in 0..repeats {
        let mut q = vec![0f64; ns * na];
        let mut best = vec![0u8; ns];
        let mut rng = Rng::seed_from_u64(0);
        let (alpha, gamma) = (0.1, 0.6);
        let thr = (0.1 * (u64::MAX as f64)) as u64;
        let t0 = Instant::now();
        let mut steps = 0u64;
        for _ep in 0..100_000 {
            let mut s = m.sample_initial(&mut rng);
            loop {
                let a = if rng.next_u64() < thr {
                    rng.random_range(0..na)
                } else {
                    best[s] as usize
                };
                let i = s * na + a;
                let s2 = next[i] as usize;
                let t = term[i];
                let boot = if t {
                    0.0
                } else {
                    gamma * q[s2 * na + best[s2] as usize]
                };
                let old = q[i];
                let new = old + alpha * (rew[i] + boot - old);
                q[i] = new;
                let b = best[s] as usize;
                if a == b {
                    if new < old {
                        let row = &q[s * na..s * na + na];
                        let mut bi = 0;
                        for k in 1..na {
                            if row[k] > row[bi] {
                                bi = k;
                            }
                        }
                        best[s] = bi as u8;
                    }
                } else if new > q[s * na + b] {
                    best[s] = a as u8;
                }
                steps += 1;
                s = s2;
                if t {
                    break;
                }
            }
        }
        let dt = t0.elapsed().as_secs_f64();
        println!("{steps} steps {:.1}M/s", steps as f64 / dt / 1e6);
    }
}
