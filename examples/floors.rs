//! The hand-written floors of `src/bench/floors.rs` alone, each run a few times: what a
//! plain loop reaches on this machine, with nothing of rltui's engine around it. `rltui bench
//! --train` runs the same floors alternately with the presets and gives the ratio; this also
//! runs MountainCar's floor with the tutorials' arithmetic bins, a different rule from the
//! preset's `np.digitize`, to set beside it.
//!
//! `cargo run --release --example floors [REPEATS]`

use rltui::bench::floors::{self, Bins, FloorRun};

/// A floor's name and its loop.
type Floor = (&'static str, fn() -> FloorRun);

fn main() {
    let repeats = std::env::args()
        .nth(1)
        .and_then(|v| v.parse().ok())
        .unwrap_or(5);
    // Each preset's own budget.
    let runs: [Floor; 4] = [
        ("cartpole_q", || floors::cartpole_q(2000)),
        ("mountaincar_q", || floors::mountaincar_q(6000)),
        ("mountaincar_q, arithmetic bins", || {
            floors::mountaincar(Bins::Arithmetic, 6000)
        }),
        ("taxi_q", || floors::taxi_q(100_000)),
    ];
    for (name, run) in runs {
        let mut rates: Vec<f64> = (0..repeats).map(|_| run().steps_per_s()).collect();
        rates.sort_by(f64::total_cmp);
        let r = run();
        println!(
            "{name:<32} {} steps, median {:.1}M steps/s of {repeats}, last-100 return {:.1}",
            r.steps,
            rates[rates.len() / 2] / 1e6,
            r.last100
        );
    }
}
