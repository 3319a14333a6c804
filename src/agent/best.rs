//! Each state's greedy action: kept up to date as the table changes for wide rows, so acting
//! greedily is one load instead of a scan of the row, and scanned for narrow ones.
//!
//! Why both: on Taxi the scan of six values sat on every step's dependency chain (the next
//! action waits on it, the next transition on the action). On CartPole's two values the kept
//! action cost more than it saved: reading it, then the value it points to, is two loads one
//! after the other where the scan's two loads go together, and keeping it up to date was a
//! store and a scan of its own every step (cartpole_q trained at 0.8 of its hand-written
//! floor, 0.93 without them; docs/speed.md).

use super::QTable;
use super::qtable::argmax;

/// Rows up to this wide are scanned: no greedy action is kept for them.
pub const SCAN_ALWAYS: usize = 4;

/// The first maximum of every row of one table (exactly what [`argmax`] of the row gives,
/// NaN included), maintained by [`BestActions::nudge`]; for a table of rows up to
/// [`SCAN_ALWAYS`] wide, the scan itself.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct BestActions {
    /// Empty when `scan` is set.
    best: Vec<u32>,
    scan: bool,
}

impl BestActions {
    /// The greedy action of every row of `q` (or, for narrow rows, the scan).
    pub fn of(q: &QTable) -> Self {
        if q.n_actions() <= SCAN_ALWAYS {
            return BestActions {
                best: Vec::new(),
                scan: true,
            };
        }
        BestActions {
            best: (0..q.n_states()).map(|s| argmax(q.row(s)) as u32).collect(),
            scan: false,
        }
    }

    /// Whether this was built for `q`'s rows and still agrees with them (checked after a
    /// checkpoint is read).
    pub fn fits(&self, q: &QTable) -> bool {
        if self.scan {
            return q.n_actions() <= SCAN_ALWAYS;
        }
        q.n_actions() > SCAN_ALWAYS
            && self.best.len() == q.n_states()
            && self
                .best
                .iter()
                .enumerate()
                .all(|(s, &b)| b as usize == argmax(q.row(s)))
    }

    /// The greedy action of row `s` of `q`, the table this was built for.
    #[inline(always)]
    pub fn get(&self, q: &QTable, s: usize) -> usize {
        if self.scan {
            argmax(q.row(s))
        } else {
            self.best[s] as usize
        }
    }

    /// `Q[s,a] += alpha * (target - Q[s,a])`, then the greedy action of `s` brought up to
    /// date and returned. Only a drop of the greedy action's own value (or a NaN) needs the
    /// row scanned again; otherwise the new value either takes the lead or it does not.
    ///
    /// A narrow row (up to [`SCAN_ALWAYS`] actions) keeps no greedy action: it is nudged, then
    /// scanned.
    #[inline(always)]
    pub fn nudge(&mut self, q: &mut QTable, s: usize, a: usize, target: f64, alpha: f64) -> usize {
        if self.scan {
            q.nudge(s, a, target, alpha);
            return argmax(q.row(s));
        }
        let g = self.get(q, s);
        let lead = q.get(s, g);
        let old = q.get(s, a);
        let new = old + alpha * (target - old);
        if !new.is_finite() {
            q.refuse(s, a, target, new);
            return g;
        }
        *q.get_mut(s, a) = new;
        let best = if a == g {
            if new < old { argmax(q.row(s)) } else { g }
        } else if new.is_nan() || lead.is_nan() {
            argmax(q.row(s))
        } else if new > lead || (new == lead && a < g) {
            a
        } else {
            g
        };
        self.best[s] = best as u32;
        best
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};

    /// Random updates, with ties, NaNs and infinities thrown in: the kept action is always
    /// the scan's.
    #[test]
    fn kept_actions_always_equal_a_fresh_scan() {
        let mut rng = rand_xoshiro_like(7);
        for n_actions in [1, 2, 3, 4, 5, 6, 9] {
            let mut q = QTable::new(5, n_actions, 0.0);
            let mut best = BestActions::of(&q);
            for i in 0..20_000 {
                let s = rng.random_range(0..5);
                let a = rng.random_range(0..n_actions);
                let target = match rng.random_range(0..40) {
                    0 => f64::NAN,
                    1 => f64::INFINITY,
                    2 => f64::NEG_INFINITY,
                    3..=12 => rng.random_range(-2..3) as f64,
                    _ => rng.random::<f64>() * 4.0 - 2.0,
                };
                let alpha = if rng.random::<bool>() { 1.0 } else { 0.5 };
                if i % 997 == 0 {
                    q = QTable::new(5, n_actions, 0.0);
                    best = BestActions::of(&q);
                }
                let b = best.nudge(&mut q, s, a, target, alpha);
                assert_eq!(b, argmax(q.row(s)), "{n_actions} actions, step {i}");
                assert_eq!(best.get(&q, s), b, "{n_actions} actions, step {i}");
                assert!(best.fits(&q), "{n_actions} actions, step {i}");
            }
        }
    }

    fn rand_xoshiro_like(seed: u64) -> crate::env::Rng {
        crate::env::Rng::seed_from_u64(seed)
    }
}
