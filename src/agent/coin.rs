//! Epsilon-greedy's draw, as cheap as the step loop needs it.

use rand::{Rng as _, RngExt as _};

use crate::env::Rng;

/// Epsilon-greedy's coin as one integer compare. `rng.random::<f64>()` is `(x >> 11) *
/// 2^-53` for the generator's next `x`, so `random() < epsilon` holds exactly when `x >> 11`
/// is below `ceil(epsilon * 2^53)` (a scaling by a power of two, exact): the same draw and
/// the same answer as the float compare, without the conversion and multiply on every step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Coin {
    below: u64,
}

impl Coin {
    pub fn new(epsilon: f64) -> Self {
        const ONE: f64 = (1u64 << 53) as f64;
        let below = if epsilon.is_nan() || epsilon <= 0.0 {
            0
        } else if epsilon >= 1.0 {
            1 << 53
        } else {
            (epsilon * ONE).ceil() as u64
        };
        Coin { below }
    }

    /// Whether to explore: draws one value, as `rng.random::<f64>() < epsilon` does.
    #[inline(always)]
    pub fn explores(self, rng: &mut Rng) -> bool {
        (rng.next_u64() >> 11) < self.below
    }

    /// Epsilon-greedy given the greedy action.
    #[inline(always)]
    pub fn choose(self, greedy: usize, n_actions: usize, rng: &mut Rng) -> usize {
        if self.explores(rng) {
            uniform_action(rng, n_actions)
        } else {
            greedy
        }
    }
}

/// A uniform action, drawn as `rng.random_range(0..n)` draws it. rand keeps that call out of
/// line; given the caller's generator itself, the generator's address escapes and the whole
/// training loop keeps it in memory. Given a copy, only this rare path pays.
#[inline(always)]
pub(super) fn uniform_action(rng: &mut Rng, n: usize) -> usize {
    let mut copy = rng.clone();
    let a = copy.random_range(0..n);
    *rng = copy;
    a
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    /// The integer coin answers as the float compare it stands for, on the same draws, at
    /// the epsilons the schedules give and at the edges (0, 1, NaN, past 1, subnormal, the
    /// two halves of a power of two).
    #[test]
    fn the_integer_coin_is_the_float_compare() {
        let mut epsilons = vec![
            0.0,
            -0.0,
            1.0,
            0.5,
            0.1,
            0.01,
            1e-300,
            f64::MIN_POSITIVE / 4.0,
            1.5,
            -1.0,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            1.0 - f64::EPSILON / 2.0,
        ];
        let mut e = 1.0f64;
        for _ in 0..1500 {
            e = (e * 0.995).max(0.01);
            epsilons.push(e);
        }
        let mut rng = Rng::seed_from_u64(9);
        for eps in epsilons {
            let coin = Coin::new(eps);
            for _ in 0..200 {
                let mut copy = rng.clone();
                let by_float = rng.random::<f64>() < eps;
                assert_eq!(coin.explores(&mut copy), by_float, "epsilon {eps}");
                assert_eq!(copy, rng, "the same draw");
            }
        }
        // Draws at the threshold itself: m = ceil(eps * 2^53) - 1 explores, m + 1 does not.
        for eps in [0.1, 0.3, 0.7, 0.01] {
            let below = (eps * (1u64 << 53) as f64).ceil() as u64;
            for (m, explores) in [(below - 1, true), (below, false)] {
                assert_eq!((m as f64) * (1.0 / (1u64 << 53) as f64) < eps, explores);
                assert_eq!(m < Coin::new(eps).below, explores, "epsilon {eps}, m {m}");
            }
        }
    }
}
