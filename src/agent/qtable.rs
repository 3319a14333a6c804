//! The action-value table every tabular agent learns: one row per state, one column per action.

use serde::{Deserialize, Serialize};

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct QTable {
    n_states: usize,
    n_actions: usize,
    values: Vec<f64>,
    /// The first update refused since the worker last looked (see [`Fault`]).
    #[serde(skip)]
    fault: Option<Box<Fault>>,
}

/// An update that would have made a value infinite or NaN, refused so the table stays the
/// last good one. Why refuse rather than detect afterwards: once one value is NaN every
/// bootstrap from it spreads it, and the table the user saves is lost; a refused update costs
/// one predictable branch and leaves every value finite.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fault {
    pub state: usize,
    pub action: usize,
    /// The value kept.
    pub value: f64,
    pub target: f64,
    /// What the update would have written.
    pub would_be: f64,
}

impl QTable {
    pub fn new(n_states: usize, n_actions: usize, init: f64) -> Self {
        QTable {
            n_states,
            n_actions,
            values: vec![init; n_states * n_actions],
            fault: None,
        }
    }

    /// A table from row-major values, `None` if the length does not fit.
    pub fn from_values(n_states: usize, n_actions: usize, values: Vec<f64>) -> Option<Self> {
        (values.len() == n_states * n_actions).then_some(QTable {
            n_states,
            n_actions,
            values,
            fault: None,
        })
    }

    pub fn n_states(&self) -> usize {
        self.n_states
    }

    pub fn n_actions(&self) -> usize {
        self.n_actions
    }

    /// Row-major values, `[state][action]`.
    pub fn values(&self) -> &[f64] {
        &self.values
    }

    #[inline]
    pub fn row(&self, s: usize) -> &[f64] {
        &self.values[s * self.n_actions..(s + 1) * self.n_actions]
    }

    /// Row `s` of a table `N` actions wide, as an array: scanned with no loop and no bounds
    /// check, as a hand-written loop over a table of constant width is.
    #[inline(always)]
    pub fn row_n<const N: usize>(&self, s: usize) -> &[f64; N] {
        debug_assert_eq!(self.n_actions, N, "a row of the table's width");
        self.values[s * N..s * N + N]
            .try_into()
            .expect("a slice of N values")
    }

    #[inline]
    pub fn get(&self, s: usize, a: usize) -> f64 {
        self.values[s * self.n_actions + a]
    }

    #[inline]
    pub fn get_mut(&mut self, s: usize, a: usize) -> &mut f64 {
        &mut self.values[s * self.n_actions + a]
    }

    /// Moves `Q[s,a]` a step `alpha` toward `target`: every TD rule's last line.
    #[inline(always)]
    pub fn nudge(&mut self, s: usize, a: usize, target: f64, alpha: f64) {
        let old = self.get(s, a);
        let new = old + alpha * (target - old);
        if new.is_finite() {
            *self.get_mut(s, a) = new;
        } else {
            self.refuse(s, a, target, new);
        }
    }

    /// Records a refused update (the first one until [`Self::take_fault`]).
    #[cold]
    #[inline(never)]
    pub fn refuse(&mut self, s: usize, a: usize, target: f64, would_be: f64) {
        if self.fault.is_none() {
            self.fault = Some(Box::new(Fault {
                state: s,
                action: a,
                value: self.get(s, a),
                target,
                would_be,
            }));
        }
    }

    /// The first update refused since the last call, if any.
    pub fn take_fault(&mut self) -> Option<Fault> {
        self.fault.take().map(|f| *f)
    }

    /// The best action, the first one on ties (numpy's `argmax`, which the reports use).
    #[inline]
    pub fn argmax(&self, s: usize) -> usize {
        argmax(self.row(s))
    }

    /// The largest value of row `s` (a plain comparison chain: Q values are never NaN while
    /// a run is healthy, and this is on every update's path).
    #[inline]
    pub fn max(&self, s: usize) -> f64 {
        let row = self.row(s);
        let mut m = row[0];
        for &v in &row[1..] {
            m = if v > m { v } else { m };
        }
        m
    }

    /// Whether the values fill the shape (a table read from a file might not).
    pub fn is_consistent(&self) -> bool {
        self.n_actions > 0
            && self
                .n_states
                .checked_mul(self.n_actions)
                .is_some_and(|n| n == self.values.len())
    }

    /// Whether every value is finite (a diverging run shows up here first).
    pub fn all_finite(&self) -> bool {
        self.values.iter().all(|v| v.is_finite())
    }
}

/// Index of the first maximum; NaN never wins. Written as selects, not branches: which
/// action is best is unpredictable, and a mispredicted branch costs more than the compare.
#[inline(always)]
pub fn argmax(row: &[f64]) -> usize {
    argmax_max(row).0
}

/// The first maximum's index and value, in one pass.
#[inline(always)]
pub fn argmax_max(row: &[f64]) -> (usize, f64) {
    // The common widths get a fixed-size scan the compiler unrolls (no loop counter, no
    // bounds checks); the answer is the same scan's.
    match row.len() {
        2 => {
            let (a, b) = (row[0], row[1]);
            if b > a { (1, b) } else { (0, a) }
        }
        3 => scan::<3>(row),
        4 => scan::<4>(row),
        6 => scan::<6>(row),
        _ => scan_slice(row),
    }
}

#[inline(always)]
fn scan<const N: usize>(row: &[f64]) -> (usize, f64) {
    let row: &[f64; N] = row.try_into().expect("the width matched");
    scan_slice(row)
}

#[inline(always)]
fn scan_slice(row: &[f64]) -> (usize, f64) {
    let mut best = 0;
    let mut best_v = row[0];
    for (i, &v) in row.iter().enumerate().skip(1) {
        let better = v > best_v;
        best = if better { i } else { best };
        best_v = if better { v } else { best_v };
    }
    (best, best_v)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn argmax_takes_the_first_of_ties_like_numpy() {
        assert_eq!(argmax(&[0.0, 0.0, 0.0]), 0);
        assert_eq!(argmax(&[1.0, 3.0, 3.0]), 1);
        assert_eq!(argmax(&[-1.0, -0.5]), 1);
        let mut q = QTable::new(2, 3, 0.0);
        *q.get_mut(1, 2) = 5.0;
        assert_eq!((q.argmax(1), q.max(1), q.argmax(0)), (2, 5.0, 0));
        assert!(QTable::from_values(2, 3, vec![0.0; 5]).is_none());
    }
}
