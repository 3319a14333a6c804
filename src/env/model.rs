//! The full transition model `P` of a tabular environment, in Gymnasium's outcome order.
//!
//! Stored flat (one outcome array plus offsets) because the toy-text environments step by
//! looking it up: at a hundred million steps per second, a `Vec<Vec<Vec<_>>>` walk would be
//! the bottleneck. Policy and value iteration read the same table.

use rand::RngExt;

use super::Rng;

/// One possible result of taking an action: Gymnasium's `(prob, next_state, reward, terminated)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Outcome {
    pub prob: f64,
    pub next: usize,
    pub reward: f64,
    pub terminated: bool,
}

#[derive(Clone, Debug, PartialEq)]
pub struct TabularModel {
    n_states: usize,
    n_actions: usize,
    /// `offsets[s * n_actions + a]..offsets[s * n_actions + a + 1]` indexes `outcomes`.
    offsets: Vec<u32>,
    outcomes: Vec<Outcome>,
    initial: Vec<f64>,
    /// Running sums of `initial`, so a reset is one scan and no additions.
    initial_cdf: Vec<f64>,
}

impl TabularModel {
    /// Builds the table from `p[state][action] = [outcomes...]` and the reset distribution.
    ///
    /// # Panics
    /// If the nesting is ragged in states or actions; the environments build it from loops.
    pub fn new(p: Vec<Vec<Vec<Outcome>>>, initial: Vec<f64>) -> Self {
        let n_states = p.len();
        let n_actions = p.first().map_or(0, Vec::len);
        assert_eq!(initial.len(), n_states, "initial distribution per state");
        let mut offsets = Vec::with_capacity(n_states * n_actions + 1);
        let mut outcomes = Vec::new();
        offsets.push(0);
        for per_state in p {
            assert_eq!(per_state.len(), n_actions, "every state has every action");
            for list in per_state {
                outcomes.extend(list);
                offsets.push(outcomes.len() as u32);
            }
        }
        let mut acc = 0.0;
        let initial_cdf = initial
            .iter()
            .map(|p| {
                acc += p;
                acc
            })
            .collect();
        TabularModel {
            n_states,
            n_actions,
            offsets,
            outcomes,
            initial,
            initial_cdf,
        }
    }

    pub fn n_states(&self) -> usize {
        self.n_states
    }

    pub fn n_actions(&self) -> usize {
        self.n_actions
    }

    /// The outcomes of `action` in `state`, in Gymnasium's order (duplicates kept).
    #[inline]
    pub fn outcomes(&self, state: usize, action: usize) -> &[Outcome] {
        let i = state * self.n_actions + action;
        &self.outcomes[self.offsets[i] as usize..self.offsets[i + 1] as usize]
    }

    /// Gymnasium's reset distribution (`initial_state_distrib`).
    pub fn initial(&self) -> &[f64] {
        &self.initial
    }

    /// Draws one outcome as Gymnasium's `categorical_sample` does: the first outcome whose
    /// running probability exceeds a uniform draw, or the first one if rounding leaves none.
    /// A deterministic transition draws nothing.
    #[inline]
    pub fn sample(&self, state: usize, action: usize, rng: &mut Rng) -> &Outcome {
        let outs = self.outcomes(state, action);
        if outs.len() == 1 {
            return &outs[0];
        }
        let u: f64 = rng.random();
        let mut acc = 0.0;
        for o in outs {
            acc += o.prob;
            if acc > u {
                return o;
            }
        }
        &outs[0]
    }

    /// Draws a start state from the reset distribution, with the same inverse-CDF rule.
    pub fn sample_initial(&self, rng: &mut Rng) -> usize {
        let u: f64 = rng.random();
        self.initial_cdf.iter().position(|&c| c > u).unwrap_or(0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    fn o(prob: f64, next: usize) -> Outcome {
        Outcome {
            prob,
            next,
            reward: 0.0,
            terminated: false,
        }
    }

    #[test]
    fn sampling_follows_the_listed_probabilities() {
        let m = TabularModel::new(
            vec![vec![vec![o(0.25, 0), o(0.75, 1)]], vec![vec![o(1.0, 1)]]],
            vec![0.5, 0.5],
        );
        let mut rng = Rng::seed_from_u64(7);
        let ones = (0..40_000)
            .filter(|_| m.sample(0, 0, &mut rng).next == 1)
            .count();
        let frac = ones as f64 / 40_000.0;
        assert!((frac - 0.75).abs() < 0.01, "got {frac}");
        assert_eq!(m.sample(1, 0, &mut rng).next, 1);
        let starts = (0..10_000).filter(|_| m.sample_initial(&mut rng) == 1).count();
        assert!((4_500..5_500).contains(&starts), "got {starts}");
    }
}
