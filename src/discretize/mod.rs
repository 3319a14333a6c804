//! Continuous observations to table rows: per-dimension bins (with the reports' `np.digitize`
//! rule), evenly spaced edges, or rounding to a step; and back (bin centres and edges, which the
//! heatmap's axes use).

mod thresholds;

use serde::{Deserialize, Serialize};

pub use thresholds::MAX_DIMS;
use thresholds::Thresholds;

/// How one dimension is cut, as written in a config.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Mode {
    /// `bins` equal bins over `[low, high]`; values outside fall into the end bins
    /// (interior edges `linspace(low, high, bins + 1)[1:-1]`, then `np.digitize`).
    #[default]
    Bins,
    /// `edges` evenly spaced edges over `[low, high]`, ends included, giving `edges + 1` bins
    /// (`np.digitize(x, linspace(low, high, edges))`).
    Edges,
    /// Rounds to a multiple of `step` (`np.round(x / step)`), over `[low, high]`.
    Round,
}

/// One dimension's cut points: bin `i` holds `edges[i-1] <= x < edges[i]`.
#[derive(Clone, Debug, PartialEq)]
enum Axis {
    Edges {
        edges: Vec<f64>,
        /// First edge and spacing, for an O(1) first guess that the edges then correct.
        first: f64,
        inv_step: f64,
        low: f64,
        high: f64,
    },
    Round {
        step: f64,
        /// `round(low / step)`: the multiple that is bin 0.
        offset: i64,
        n: usize,
    },
}

impl Axis {
    fn n_bins(&self) -> usize {
        match self {
            Axis::Edges { edges, .. } => edges.len() + 1,
            Axis::Round { n, .. } => *n,
        }
    }

    #[inline(always)]
    fn bin(&self, x: f64) -> usize {
        match self {
            Axis::Edges {
                edges,
                first,
                inv_step,
                ..
            } => {
                // `np.digitize`: the number of edges at or below x. Guess by arithmetic (a
                // truncating cast: `floor` is a library call on baseline x86-64), then let
                // the edges themselves correct the guess, so the answer is exact.
                let len = edges.len();
                if x.is_nan() {
                    return len; // numpy sorts NaN last
                }
                let guess = (((x - first) * inv_step) as i64).saturating_add(1);
                let mut k = guess.clamp(0, len as i64) as usize;
                while k > 0 && edges[k - 1] > x {
                    k -= 1;
                }
                while k < len && edges[k] <= x {
                    k += 1;
                }
                k
            }
            Axis::Round { step, offset, n } => {
                let r = (x / step).round_ties_even();
                // Saturating: an infinite value lands in an end bin.
                let i = if r.is_nan() {
                    0
                } else {
                    (r as i64).saturating_sub(*offset)
                };
                i.clamp(0, *n as i64 - 1) as usize
            }
        }
    }

    fn centres(&self) -> Vec<f64> {
        match self {
            Axis::Edges {
                edges, low, high, ..
            } => {
                let mut bounds = Vec::with_capacity(edges.len() + 2);
                let step = if edges.len() >= 2 {
                    edges[1] - edges[0]
                } else {
                    high - low
                };
                // Outer bins reach to low/high (bins mode) or half a step past the end edges.
                bounds.push(if edges.first() == Some(low) {
                    low - step
                } else {
                    *low
                });
                bounds.extend(edges);
                bounds.push(if edges.last() == Some(high) {
                    high + step
                } else {
                    *high
                });
                bounds.windows(2).map(|w| (w[0] + w[1]) / 2.0).collect()
            }
            Axis::Round { step, offset, n } => (0..*n)
                .map(|i| (*offset + i as i64) as f64 * step)
                .collect(),
        }
    }
}

/// numpy's `linspace(start, stop, num)`: `i * step + start`, the last value exactly `stop`.
fn linspace(start: f64, stop: f64, num: usize) -> Vec<f64> {
    let step = (stop - start) / (num - 1) as f64;
    let mut v: Vec<f64> = (0..num).map(|i| i as f64 * step + start).collect();
    if let Some(last) = v.last_mut() {
        *last = stop;
    }
    v
}

/// Maps a continuous observation to one table row, row-major over the dimensions.
#[derive(Clone, Debug, PartialEq)]
pub struct Discretizer {
    /// Boxed: read only to save tables, and the step loop's enum stays small.
    meta: Box<DiscretizeMeta>,
    axes: Vec<Axis>,
    /// When no axis has more than `thresholds::MAX_BINS` bins: the step loop's form.
    fast: Option<Thresholds>,
    /// Row-major multipliers: index = sum(bin[d] * strides[d]).
    strides: Vec<usize>,
    n_states: usize,
}

/// A discretisation as numbers, resolved (counts per dimension, bounds filled in): what a saved
/// table records so it is only ever read back against the same bins.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DiscretizeMeta {
    pub mode: Mode,
    /// Bins (mode `bins`) or edges (mode `edges`) per dimension; empty in mode `round`.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub counts: Vec<usize>,
    pub low: Vec<f64>,
    pub high: Vec<f64>,
    /// Rounding steps (mode `round`).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub step: Vec<f64>,
}

impl DiscretizeMeta {
    /// The discretiser these numbers describe.
    pub fn build(&self) -> Result<Discretizer, DiscretizeError> {
        Discretizer::new(self.mode, &self.counts, &self.low, &self.high, &self.step)
    }
}

/// Why a discretisation cannot be built; the config layer adds the key names.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum DiscretizeError {
    #[error("dimension {dim}: {problem}")]
    Dimension { dim: usize, problem: String },
    #[error("{0}")]
    Shape(String),
}

impl Discretizer {
    /// Builds a discretiser. `counts[d]` is the bins (Bins), edges (Edges) or ignored (Round);
    /// `steps` is used by Round only.
    pub fn new(
        mode: Mode,
        counts: &[usize],
        low: &[f64],
        high: &[f64],
        steps: &[f64],
    ) -> Result<Self, DiscretizeError> {
        let dims = low.len();
        let needs_counts = mode != Mode::Round;
        if (needs_counts && counts.len() != dims) || (!needs_counts && steps.len() != dims) {
            return Err(DiscretizeError::Shape(format!(
                "{dims} bounds but {} {}",
                if needs_counts {
                    counts.len()
                } else {
                    steps.len()
                },
                if needs_counts { "counts" } else { "steps" }
            )));
        }
        if high.len() != dims {
            return Err(DiscretizeError::Shape(format!(
                "low has {dims} values but high has {}",
                high.len()
            )));
        }
        let mut axes = Vec::with_capacity(dims);
        for d in 0..dims {
            let bad = |problem: String| DiscretizeError::Dimension { dim: d, problem };
            let (lo, hi) = (low[d], high[d]);
            if !(lo.is_finite() && hi.is_finite()) {
                return Err(bad(format!("bounds must be finite, got [{lo}, {hi}]")));
            }
            if lo >= hi {
                return Err(bad(format!("low must be below high, got {lo} >= {hi}")));
            }
            let axis = match mode {
                Mode::Bins | Mode::Edges => {
                    let n = counts[d];
                    let edges = match mode {
                        Mode::Bins if n >= 1 => {
                            let all = linspace(lo, hi, n + 1);
                            all[1..all.len() - 1].to_vec()
                        }
                        Mode::Edges if n >= 2 => linspace(lo, hi, n),
                        Mode::Bins => return Err(bad(format!("bins must be at least 1, got {n}"))),
                        _ => return Err(bad(format!("edges must be at least 2, got {n}"))),
                    };
                    let step = (hi - lo) / if mode == Mode::Bins { n } else { n - 1 } as f64;
                    Axis::Edges {
                        first: edges.first().copied().unwrap_or(lo),
                        inv_step: 1.0 / step,
                        edges,
                        low: lo,
                        high: hi,
                    }
                }
                Mode::Round => {
                    let step = steps[d];
                    if !(step.is_finite() && step > 0.0) {
                        return Err(bad(format!("step must be a positive number, got {step}")));
                    }
                    let offset = (lo / step).round_ties_even() as i64;
                    let last = (hi / step).round_ties_even() as i64;
                    let n = (last - offset + 1) as usize;
                    if n > 10_000_000 {
                        return Err(bad(format!("step {step} makes {n} bins")));
                    }
                    Axis::Round { step, offset, n }
                }
            };
            axes.push(axis);
        }
        let mut strides = vec![1; dims];
        let mut n_states: usize = 1;
        for d in (0..dims).rev() {
            strides[d] = n_states;
            n_states = n_states
                .checked_mul(axes[d].n_bins())
                .filter(|&n| n <= 100_000_000)
                .ok_or_else(|| {
                    DiscretizeError::Shape("more than 100 million table rows".to_string())
                })?;
        }
        let fast = {
            let rules: Vec<_> = axes.iter().map(|a| move |x: f32| a.bin(x as f64)).collect();
            let dims: Vec<(usize, &dyn Fn(f32) -> usize)> = axes
                .iter()
                .zip(&rules)
                .map(|(a, r)| (a.n_bins(), r as &dyn Fn(f32) -> usize))
                .collect();
            Thresholds::build(&dims, &strides)
        };
        let meta = DiscretizeMeta {
            mode,
            counts: if needs_counts {
                counts.to_vec()
            } else {
                Vec::new()
            },
            low: low.to_vec(),
            high: high.to_vec(),
            step: if needs_counts {
                Vec::new()
            } else {
                steps.to_vec()
            },
        };
        Ok(Discretizer {
            meta: Box::new(meta),
            axes,
            fast,
            strides,
            n_states,
        })
    }

    /// The table row of an observation (f32 compared in f64, as numpy upcasts).
    #[inline(always)]
    pub fn index(&self, obs: &[f32]) -> usize {
        if let Some(fast) = &self.fast
            && obs.len() <= MAX_DIMS
        {
            let mut padded = [0.0; MAX_DIMS];
            padded[..obs.len()].copy_from_slice(obs);
            return fast.index(&padded);
        }
        self.index_exact(obs)
    }

    /// [`Self::index`] for an observation already padded to [`MAX_DIMS`] values with zeros
    /// (the step loop's form: no copy, no length checks).
    #[inline(always)]
    pub fn index_padded(&self, obs: &[f32; MAX_DIMS]) -> usize {
        match &self.fast {
            Some(fast) => fast.index(obs),
            None => self.index_exact(&obs[..self.axes.len().min(MAX_DIMS)]),
        }
    }

    /// The rule itself, per axis in f64 (what the thresholds were built from).
    fn index_exact(&self, obs: &[f32]) -> usize {
        let mut idx = 0;
        for ((axis, stride), x) in self.axes.iter().zip(&self.strides).zip(obs) {
            idx += axis.bin(*x as f64) * stride;
        }
        idx
    }

    /// The numbers this discretiser was built from.
    pub fn meta(&self) -> &DiscretizeMeta {
        &self.meta
    }

    /// Bins per dimension: the Q-table's shape without the action axis.
    pub fn shape(&self) -> Vec<usize> {
        self.axes.iter().map(Axis::n_bins).collect()
    }

    pub fn n_states(&self) -> usize {
        self.n_states
    }

    pub fn dims(&self) -> usize {
        self.axes.len()
    }

    /// A representative value of each bin of dimension `dim` (heatmap axis labels).
    pub fn centres(&self, dim: usize) -> Vec<f64> {
        self.axes[dim].centres()
    }

    /// The cut points of dimension `dim` (empty in round mode).
    pub fn edges(&self, dim: usize) -> Vec<f64> {
        match &self.axes[dim] {
            Axis::Edges { edges, .. } => edges.clone(),
            Axis::Round { .. } => Vec::new(),
        }
    }

    /// The per-dimension bins of a table row.
    pub fn unravel(&self, mut index: usize) -> Vec<usize> {
        self.strides
            .iter()
            .map(|s| {
                let b = index / s;
                index %= s;
                b
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `np.digitize(x, edges)` written the slow, obvious way.
    fn digitize(x: f64, edges: &[f64]) -> usize {
        edges.iter().filter(|&&e| e <= x).count()
    }

    #[test]
    fn bins_match_numpy_digitize_on_linspace_edges_everywhere() {
        let d =
            Discretizer::new(Mode::Bins, &[20, 6], &[-1.2, -0.418], &[0.6, 0.418], &[]).unwrap();
        let edges0 = linspace(-1.2, 0.6, 21)[1..20].to_vec();
        let edges1 = linspace(-0.418, 0.418, 7)[1..6].to_vec();
        assert_eq!(d.edges(0), edges0);
        for i in 0..20_000 {
            let x = -1.5 + 2.4 * i as f64 / 20_000.0;
            let y = -0.6 + 1.2 * i as f64 / 20_000.0;
            let (x32, y32) = (x as f32, y as f32);
            let want = digitize(x32 as f64, &edges0) * 6 + digitize(y32 as f64, &edges1);
            assert_eq!(d.index(&[x32, y32]), want, "x {x32} y {y32}");
        }
        // Exactly on an edge goes up, as digitize does; outside goes to the end bins.
        assert_eq!(
            d.index(&[edges0[3] as f32, 0.0]) / 6,
            digitize(edges0[3] as f32 as f64, &edges0)
        );
        assert_eq!(d.index(&[-100.0, -100.0]), 0);
        assert_eq!(d.index(&[100.0, 100.0]), d.n_states() - 1);
        assert_eq!(d.shape(), vec![20, 6]);
        assert_eq!(
            d.unravel(d.index(&[0.0, 0.0])),
            vec![digitize(0.0, &edges0), digitize(0.0, &edges1)]
        );
        assert_eq!(d.index(&[f32::NAN, f32::NAN]), d.n_states() - 1);
    }

    #[test]
    fn the_step_loops_thresholds_agree_with_the_rule_on_every_kind_of_f32() {
        let cases = [
            Discretizer::new(
                Mode::Bins,
                &[6; 4],
                &[-2.4, -3.0, -0.418, -3.5],
                &[2.4, 3.0, 0.418, 3.5],
                &[],
            ),
            Discretizer::new(Mode::Round, &[], &[-1.2, -0.07], &[0.6, 0.07], &[0.1, 0.01]),
            Discretizer::new(Mode::Edges, &[40, 3], &[-1.0, 0.0], &[1.0, 1e-30], &[]),
            Discretizer::new(Mode::Bins, &[7; 6], &[-1.0; 6], &[1.0; 6], &[]),
            // Many bins: guessed by arithmetic, corrected against the thresholds.
            Discretizer::new(Mode::Bins, &[20, 20], &[-1.2, -0.07], &[0.6, 0.07], &[]),
            Discretizer::new(
                Mode::Bins,
                &[64, 2, 13],
                &[-3.0, 0.0, 5.0],
                &[1.0, 1.0, 5.5],
                &[],
            ),
            Discretizer::new(
                Mode::Round,
                &[],
                &[-1.2, -0.07],
                &[0.6, 0.07],
                &[0.01, 0.001],
            ),
        ];
        let mut bits = 0x9E37_79B9_7F4A_7C15u64;
        for d in cases.map(Result::unwrap) {
            assert!(d.fast.is_some(), "{:?}", d.shape());
            let dims = d.dims();
            let mut probes: Vec<f32> = vec![f32::NAN, f32::INFINITY, f32::NEG_INFINITY, 0.0, -0.0];
            for dim in 0..dims {
                for e in d.edges(dim).into_iter().chain(d.centres(dim)) {
                    let e = e as f32;
                    probes.extend([e, e.next_up(), e.next_down()]);
                }
            }
            for _ in 0..20_000 {
                bits ^= bits << 13;
                bits ^= bits >> 7;
                bits ^= bits << 17;
                // Half raw bit patterns (every exponent, NaNs), half values near the range.
                probes.push(if bits & 1 == 0 {
                    f32::from_bits((bits >> 32) as u32)
                } else {
                    ((bits >> 11) as f64 / (1u64 << 53) as f64 * 8.0 - 4.0) as f32
                });
            }
            for w in probes.windows(dims) {
                assert_eq!(d.index(w), d.index_exact(w), "{w:?} in {:?}", d.shape());
            }
        }
    }

    #[test]
    fn round_mode_sends_infinities_to_the_end_bins() {
        let d = Discretizer::new(Mode::Round, &[], &[-1.2], &[0.6], &[0.1]).unwrap();
        assert_eq!(d.index_exact(&[f32::NEG_INFINITY]), 0);
        assert_eq!(d.index_exact(&[f32::INFINITY]), 18);
        assert_eq!(d.index(&[f32::NAN]), 0);
    }

    #[test]
    fn edges_mode_gives_one_more_bin_than_edges() {
        let d = Discretizer::new(Mode::Edges, &[5], &[-2.4], &[2.4], &[]).unwrap();
        assert_eq!(d.shape(), vec![6]);
        assert_eq!(d.index(&[-3.0]), 0);
        assert_eq!(d.index(&[-2.0]), 1);
        assert_eq!(d.index(&[-2.4f64 as f32]), 0); // the f32 lies just below the edge
        assert_eq!(d.index(&[0.0]), 3);
        assert_eq!(d.index(&[2.4]), 5);
        assert_eq!(d.centres(0).len(), 6);
    }

    #[test]
    fn round_mode_gives_the_reports_19_by_15_grid() {
        let d =
            Discretizer::new(Mode::Round, &[], &[-1.2, -0.07], &[0.6, 0.07], &[0.1, 0.01]).unwrap();
        assert_eq!(d.shape(), vec![19, 15]);
        assert_eq!(d.index(&[-1.2, -0.07]), 0);
        assert_eq!(d.index(&[0.6, 0.07]), 19 * 15 - 1);
        assert_eq!(d.unravel(d.index(&[-0.52, 0.004])), vec![7, 7]);
        let c = d.centres(0);
        assert!((c[0] + 1.2).abs() < 1e-12 && (c[18] - 0.6).abs() < 1e-12);
    }

    #[test]
    fn bad_bounds_and_counts_are_errors() {
        assert!(Discretizer::new(Mode::Bins, &[0], &[0.0], &[1.0], &[]).is_err());
        assert!(Discretizer::new(Mode::Bins, &[3], &[1.0], &[1.0], &[]).is_err());
        assert!(Discretizer::new(Mode::Bins, &[3], &[0.0], &[f64::INFINITY], &[]).is_err());
        assert!(Discretizer::new(Mode::Round, &[], &[0.0], &[1.0], &[0.0]).is_err());
        assert!(Discretizer::new(Mode::Bins, &[1000; 4], &[0.0; 4], &[1.0; 4], &[]).is_err());
    }
}
