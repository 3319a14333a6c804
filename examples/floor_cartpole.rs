//! The numba loop of `benches/python/b_cartpole_numba.py` written in plain Rust: its own
//! CartPole dynamics in f64, six bins a dimension, Q-learning with the same schedule, and
//! nothing of the engine. It shows what "above numba" asks of `rltui bench --train --preset
//! cartpole_q`: the speed of a loop with no abstraction at all.
//!
//! `cargo run --release --example floor_cartpole [REPEATS]`

use rand::{RngExt as _, SeedableRng};
use rltui::env::Rng;
use std::time::Instant;

fn step(s: &mut [f64; 4], a: usize) -> bool {
    let (g, mc, mp) = (9.8, 1.0, 0.1);
    let tm = mp + mc;
    let l = 0.5;
    let pml = mp * l;
    let tau = 0.02;
    let thr = 12.0 * 2.0 * std::f64::consts::PI / 360.0;
    let [x, xd, th, thd] = *s;
    let f = if a == 1 { 10.0 } else { -10.0 };
    let (st, ct) = th.sin_cos();
    let temp = (f + pml * thd * thd * st) / tm;
    let tha = (g * st - ct * temp) / (l * (4.0 / 3.0 - mp * ct * ct / tm));
    let xa = temp - pml * tha * ct / tm;
    *s = [x + tau * xd, xd + tau * xa, th + tau * thd, thd + tau * tha];
    s[0] < -2.4 || s[0] > 2.4 || s[2] < -thr || s[2] > thr
}

fn main() {
    let bounds = [(-2.4f64, 2.4f64), (-3.0, 3.0), (-0.418, 0.418), (-3.5, 3.5)];
    let edges: Vec<[f64; 5]> = bounds
        .iter()
        .map(|&(lo, hi)| std::array::from_fn(|i| lo + (hi - lo) * (i + 1) as f64 / 6.0))
        .collect();
    let disc = |s: &[f64; 4]| {
        let mut idx = 0;
        for d in 0..4 {
            idx = idx * 6 + edges[d].iter().filter(|&&e| e <= s[d]).count();
        }
        idx
    };
    let repeats = std::env::args()
        .nth(1)
        .and_then(|v| v.parse().ok())
        .unwrap_or(5);
    for _ in 0..repeats {
        let mut rng = Rng::seed_from_u64(0);
        let mut q = vec![0f64; 1296 * 2];
        let (alpha, gamma) = (0.1, 0.99);
        let mut eps = 1.0f64;
        let t0 = Instant::now();
        let mut steps = 0u64;
        for _ep in 0..2000 {
            let mut st: [f64; 4] = std::array::from_fn(|_| rng.random_range(-0.05..0.05));
            let mut s = disc(&st);
            let greedy = |q: &[f64], s: usize| if q[2 * s] >= q[2 * s + 1] { 0 } else { 1 };
            let mut a = if rng.random::<f64>() < eps {
                rng.random_range(0..2)
            } else {
                greedy(&q, s)
            };
            for _t in 0..500 {
                let term = step(&mut st, a);
                let s2 = disc(&st);
                let a2 = if rng.random::<f64>() < eps {
                    rng.random_range(0..2)
                } else {
                    greedy(&q, s2)
                };
                let target = if term {
                    1.0
                } else {
                    1.0 + gamma * q[2 * s2].max(q[2 * s2 + 1])
                };
                q[2 * s + a] += alpha * (target - q[2 * s + a]);
                s = s2;
                a = a2;
                steps += 1;
                if term {
                    break;
                }
            }
            eps = (eps * 0.995).max(0.01);
        }
        let dt = t0.elapsed().as_secs_f64();
        println!("{steps} steps {:.1}M/s", steps as f64 / dt / 1e6);
    }
}
