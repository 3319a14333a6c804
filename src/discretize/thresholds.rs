//! The step loop's form of a discretisation: per dimension, the f32 values at which the bin
//! goes up, compared four at a time.
//!
//! Why: an observation is f32 and a dimension's bin is a monotone function of it, so the
//! whole mapping is fixed by the smallest f32 of every bin. Those thresholds are found once
//! by bisection over the f32 line, with the exact f64 rule as the oracle, so counting them
//! gives that rule's answer for every f32, bit for bit. Counting is branch-free, all the
//! comparisons of an observation are independent, and each true comparison adds its
//! dimension's stride, so the sum is the table row itself: a few dozen instructions where a
//! search per dimension took two hundred (the training loop is bound by instruction count).

/// Dimensions with more bins than this keep the f64 rule (finding each threshold takes 32
/// evaluations of it, once, when the discretiser is built).
pub const MAX_BINS: usize = 4096;

/// Observation dimensions the table reads (the widest observation, Acrobot's, has six).
pub const MAX_DIMS: usize = 6;

/// Lanes per comparison.
const LANES: usize = 4;

/// Four thresholds and what each adds to the row when reached (0 in pad lanes), aligned so
/// one load fetches each half.
#[derive(Clone, Copy, Debug)]
#[repr(C, align(16))]
struct Entry {
    t: [f32; LANES],
    w: [u32; LANES],
}

/// How the thresholds sit in lanes.
#[derive(Clone, Debug)]
enum Layout {
    /// Lane d holds dimension d (at most four): entry j compares every dimension with its
    /// j-th threshold at once. Best when the dimensions have few thresholds each.
    Across,
    /// Runs of entries per dimension, four of its thresholds per entry.
    PerDim(Vec<(usize, usize)>),
    /// Per dimension, the bin guessed by arithmetic and corrected against the thresholds:
    /// for dimensions with many bins, where counting every threshold costs more than a
    /// guess that is almost always right (MountainCar's 20 bins: 19 compares a dimension
    /// against about six instructions).
    Guessed(Vec<Guess>),
}

/// Dimensions with more thresholds than this are guessed ([`Layout::Guessed`]).
const GUESS_ABOVE: usize = 8;

/// One dimension's thresholds for [`Layout::Guessed`]: `[-inf, t_0, .., t_(m-1), NaN]`, so
/// neither correction loop needs a bound (nothing is above -inf, nothing is at or below
/// NaN), and the line through the first and the last threshold to guess with.
#[derive(Clone, Debug)]
struct Guess {
    padded: Vec<f32>,
    first: f32,
    per_bin: f32,
    stride: usize,
    /// The number of thresholds: the largest bin.
    last: i32,
}

impl Guess {
    fn new(steps: &[f32], stride: usize) -> Self {
        let m = steps.len();
        let (first, end) = (steps[0], steps[m - 1]);
        // Thresholds per unit of x; anything odd (one threshold, infinite ends) guesses 0
        // or the end, and the loops walk from there: slower, never wrong.
        let per_bin = if m > 1 {
            (m - 1) as f32 / (end - first)
        } else {
            0.0
        };
        let per_bin = if per_bin.is_finite() { per_bin } else { 0.0 };
        let mut padded = Vec::with_capacity(m + 2);
        padded.push(f32::NEG_INFINITY);
        padded.extend_from_slice(steps);
        padded.push(f32::NAN);
        assert!(
            padded.len() == m + 2 && m <= MAX_BINS,
            "the reads in `weighted` rely on it"
        );
        Guess {
            padded,
            first,
            per_bin,
            stride,
            last: m as i32,
        }
    }

    /// The number of thresholds at or below `x` (not NaN), times the stride.
    #[inline(always)]
    fn weighted(&self, x: f32) -> usize {
        // Clamped in f32 (`max` and `min` drop a NaN, so none is left), then converted
        // without the saturating cast's checks, which cost more than the rest of the guess.
        let guess = ((x - self.first) * self.per_bin + 1.0)
            .max(0.0)
            .min(self.last as f32);
        // SAFETY: `guess` is finite and within 0..=last, and `last` fits an i32 (MAX_BINS).
        let mut k = unsafe { guess.to_int_unchecked::<i32>() } as usize;
        // padded[k] is threshold k-1, padded[k+1] threshold k. SAFETY of the unchecked
        // reads: k starts within 0..=last and stays there: padded[0] is -inf, never above
        // x, so the first loop stops at 0 at the latest; padded[last+1] is NaN, never at or
        // below x, so the second stops at last. Both read at most index last + 1, the end of
        // `padded` (asserted in `new`).
        unsafe {
            while *self.padded.get_unchecked(k) > x {
                k -= 1;
            }
            while *self.padded.get_unchecked(k + 1) <= x {
                k += 1;
            }
        }
        k * self.stride
    }
}

/// Every dimension's thresholds, weighted by their strides.
#[derive(Clone, Debug)]
pub struct Thresholds {
    entries: Vec<Entry>,
    layout: Layout,
    dims: usize,
    /// What a NaN is read as: +inf where the rule puts NaN in the last bin, -inf in the first.
    nan_as: [f32; MAX_DIMS],
}

impl PartialEq for Thresholds {
    /// Bitwise, so infinite pads and NaN stand-ins compare as they are.
    fn eq(&self, other: &Self) -> bool {
        let bits = |t: &Thresholds| {
            let mut v: Vec<u32> = t
                .entries
                .iter()
                .flat_map(|e| e.t.map(f32::to_bits).into_iter().chain(e.w))
                .collect();
            v.extend(t.nan_as.map(f32::to_bits));
            match &t.layout {
                Layout::Across => v.push(0),
                Layout::PerDim(runs) => {
                    v.push(1);
                    v.extend(runs.iter().flat_map(|&(a, b)| [a as u32, b as u32]));
                }
                Layout::Guessed(dims) => {
                    v.push(2);
                    for g in dims {
                        v.extend(g.padded.iter().map(|x| x.to_bits()));
                        v.extend([g.first.to_bits(), g.per_bin.to_bits(), g.stride as u32]);
                    }
                }
            }
            (v, t.dims)
        };
        bits(self) == bits(other)
    }
}

/// A total order on the non-NaN f32 values as unsigned keys (-0.0 just below +0.0).
fn key(x: f32) -> u32 {
    let b = x.to_bits();
    if b >> 31 == 1 { !b } else { b | 0x8000_0000 }
}

fn from_key(k: u32) -> f32 {
    f32::from_bits(if k >> 31 == 1 { k & 0x7FFF_FFFF } else { !k })
}

/// The smallest f32 whose bin is at least j, for j = 1..n_bins (+inf where none is: a pad
/// that only +inf reaches would be wrong, so the rule is checked there too).
fn steps_of(n_bins: usize, bin: &dyn Fn(f32) -> usize) -> Option<Vec<f32>> {
    let (lo, hi) = (key(f32::NEG_INFINITY), key(f32::INFINITY));
    let mut ts = Vec::with_capacity(n_bins.saturating_sub(1));
    for j in 1..n_bins {
        if bin(f32::INFINITY) < j {
            return None; // a bin no value reaches: leave it to the arithmetic form
        }
        let (mut a, mut b) = (lo, hi);
        while a < b {
            let mid = a + (b - a) / 2;
            if bin(from_key(mid)) >= j {
                b = mid;
            } else {
                a = mid + 1;
            }
        }
        ts.push(from_key(a));
    }
    Some(ts)
}

impl Thresholds {
    /// Builds the table from each dimension's exact rule (`bin(x)` must be monotone in `x`
    /// and give bins `0..n_bins`, NaN in the first or the last), or `None` when it does not
    /// fit the lanes (too many bins, dimensions or rows).
    pub fn build(dims: &[(usize, &dyn Fn(f32) -> usize)], strides: &[usize]) -> Option<Self> {
        let rows: usize = dims.iter().map(|(n, _)| n).product();
        if dims.len() > MAX_DIMS
            || dims.iter().any(|(n, _)| *n > MAX_BINS)
            || rows > u32::MAX as usize
        {
            return None;
        }
        let mut steps = Vec::with_capacity(dims.len());
        let mut nan_as = [0.0; MAX_DIMS];
        for (d, (n_bins, bin)) in dims.iter().enumerate() {
            nan_as[d] = match bin(f32::NAN) {
                0 => f32::NEG_INFINITY,
                b if b + 1 == *n_bins => f32::INFINITY,
                _ => return None,
            };
            steps.push(steps_of(*n_bins, *bin)?);
        }
        let entry = |pairs: &mut dyn Iterator<Item = Option<(f32, usize)>>| {
            let mut e = Entry {
                t: [f32::INFINITY; LANES],
                w: [0; LANES],
            };
            for (lane, p) in pairs.take(LANES).enumerate() {
                if let Some((t, stride)) = p {
                    e.t[lane] = t;
                    e.w[lane] = stride as u32;
                }
            }
            e
        };
        let deepest = steps.iter().map(Vec::len).max().unwrap_or(0);
        let per_dim_len: usize = steps.iter().map(|s| s.len().div_ceil(LANES)).sum();
        let (entries, layout) = if deepest > GUESS_ABOVE && steps.iter().all(|s| !s.is_empty()) {
            let guesses = steps
                .iter()
                .zip(strides)
                .map(|(s, &stride)| Guess::new(s, stride))
                .collect();
            (Vec::new(), Layout::Guessed(guesses))
        } else if dims.len() <= LANES && deepest <= per_dim_len {
            let entries = (0..deepest)
                .map(|j| {
                    entry(&mut (0..LANES).map(|d| {
                        steps
                            .get(d)
                            .and_then(|s| s.get(j))
                            .map(|&t| (t, strides[d]))
                    }))
                })
                .collect();
            (entries, Layout::Across)
        } else {
            let mut entries = Vec::new();
            let mut runs = Vec::new();
            for (d, s) in steps.iter().enumerate() {
                let start = entries.len();
                for chunk in s.chunks(LANES) {
                    entries.push(entry(&mut chunk.iter().map(|&t| Some((t, strides[d])))));
                }
                runs.push((start, entries.len()));
            }
            (entries, Layout::PerDim(runs))
        };
        Some(Thresholds {
            entries,
            layout,
            dims: dims.len(),
            nan_as,
        })
    }

    /// The table row of an observation, given as its first [`MAX_DIMS`] values (zeros past
    /// its end, which no entry reads).
    #[inline(always)]
    pub fn index(&self, obs: &[f32; MAX_DIMS]) -> usize {
        // Element by element, never the array as a whole: the observation was just written
        // one value at a time, and a wide read of narrow writes stalls until they land.
        match &self.layout {
            Layout::Across => {
                let n = &self.nan_as;
                lanes::across(
                    &self.entries,
                    [obs[0], obs[1], obs[2], obs[3]],
                    [n[0], n[1], n[2], n[3]],
                )
            }
            Layout::PerDim(runs) => {
                let mut acc = lanes::zero();
                for (d, &(start, end)) in runs.iter().enumerate().take(MAX_DIMS) {
                    let x = if obs[d].is_nan() {
                        self.nan_as[d]
                    } else {
                        obs[d]
                    };
                    acc = lanes::add_splat(acc, &self.entries[start..end], x);
                }
                lanes::total(acc)
            }
            Layout::Guessed(dims) => {
                let mut row = 0;
                for (d, g) in dims.iter().enumerate().take(MAX_DIMS) {
                    let x = if obs[d].is_nan() {
                        self.nan_as[d]
                    } else {
                        obs[d]
                    };
                    row += g.weighted(x);
                }
                row
            }
        }
    }
}

/// The comparisons, four lanes at a time.
#[cfg(target_arch = "x86_64")]
mod lanes {
    use super::Entry;
    use std::arch::x86_64::*;

    // SAFETY (every block here): SSE and SSE2 instructions, part of every x86-64 CPU (the
    // target's baseline), on values only; no memory is read through a pointer.

    #[inline(always)]
    fn weighted(acc: __m128i, e: &Entry, x: __m128) -> __m128i {
        unsafe {
            let t = _mm_set_ps(e.t[3], e.t[2], e.t[1], e.t[0]);
            let w = _mm_set_epi32(e.w[3] as i32, e.w[2] as i32, e.w[1] as i32, e.w[0] as i32);
            let hit = _mm_castps_si128(_mm_cmple_ps(t, x));
            _mm_add_epi32(acc, _mm_and_si128(hit, w))
        }
    }

    #[inline(always)]
    pub fn zero() -> __m128i {
        unsafe { _mm_setzero_si128() }
    }

    /// Lane d compares dimension d; a NaN lane reads as its `nan_as`.
    #[inline(always)]
    pub fn across(entries: &[Entry], x: [f32; 4], nan_as: [f32; 4]) -> usize {
        let xv = unsafe {
            let xv = _mm_set_ps(x[3], x[2], x[1], x[0]);
            let nan = _mm_cmpunord_ps(xv, xv);
            let sub = _mm_set_ps(nan_as[3], nan_as[2], nan_as[1], nan_as[0]);
            _mm_or_ps(_mm_andnot_ps(nan, xv), _mm_and_ps(nan, sub))
        };
        let mut acc = zero();
        for e in entries {
            acc = weighted(acc, e, xv);
        }
        total(acc)
    }

    #[inline(always)]
    pub fn add_splat(mut acc: __m128i, entries: &[Entry], x: f32) -> __m128i {
        let xv = unsafe { _mm_set1_ps(x) };
        for e in entries {
            acc = weighted(acc, e, xv);
        }
        acc
    }

    #[inline(always)]
    pub fn total(acc: __m128i) -> usize {
        unsafe {
            let acc = _mm_add_epi32(acc, _mm_shuffle_epi32::<0b01_00_11_10>(acc));
            let acc = _mm_add_epi32(acc, _mm_shuffle_epi32::<0b10_11_00_01>(acc));
            _mm_cvtsi128_si32(acc) as u32 as usize
        }
    }
}

/// The same sums one lane at a time, for other targets.
#[cfg(not(target_arch = "x86_64"))]
mod lanes {
    use super::Entry;

    #[inline(always)]
    fn weighted(e: &Entry, x: [f32; 4]) -> usize {
        (0..4)
            .filter(|&l| e.t[l] <= x[l])
            .map(|l| e.w[l] as usize)
            .sum()
    }

    pub fn zero() -> usize {
        0
    }

    pub fn across(entries: &[Entry], x: [f32; 4], nan_as: [f32; 4]) -> usize {
        let xv = [0, 1, 2, 3].map(|l| if x[l].is_nan() { nan_as[l] } else { x[l] });
        entries.iter().map(|e| weighted(e, xv)).sum()
    }

    pub fn add_splat(acc: usize, entries: &[Entry], x: f32) -> usize {
        acc + entries.iter().map(|e| weighted(e, [x; 4])).sum::<usize>()
    }

    pub fn total(acc: usize) -> usize {
        acc
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_order_the_f32_line() {
        let xs = [
            f32::NEG_INFINITY,
            -f32::MAX,
            -1.0,
            -f32::MIN_POSITIVE,
            -1e-45,
            -0.0,
            0.0,
            1e-45,
            1.0,
            f32::MAX,
            f32::INFINITY,
        ];
        for w in xs.windows(2) {
            assert!(key(w[0]) < key(w[1]), "{} {}", w[0], w[1]);
        }
        for x in xs {
            assert_eq!(from_key(key(x)).to_bits(), x.to_bits());
        }
    }

    #[test]
    fn thresholds_reproduce_a_rule_at_and_around_every_step() {
        let edges = [-1.5f64, -0.25, 0.1, 0.1, 2.0];
        let rule = |x: f32| -> usize {
            if x.is_nan() {
                return edges.len();
            }
            edges.iter().filter(|&&e| e <= x as f64).count()
        };
        let t = Thresholds::build(&[(edges.len() + 1, &rule)], &[1]).unwrap();
        let index = |x: f32| t.index(&[x, 0.0, 0.0, 0.0, 0.0, 0.0]);
        let mut probes = vec![f32::NEG_INFINITY, f32::INFINITY, f32::NAN, -0.0, 0.0];
        for e in edges {
            let e32 = e as f32;
            probes.extend([e32, e32.next_down(), e32.next_up()]);
        }
        for i in -3000..3000 {
            probes.push(i as f32 / 1000.0);
        }
        for x in probes {
            assert_eq!(index(x), rule(x), "x {x}");
        }
    }
}
