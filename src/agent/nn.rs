//! A small multilayer perceptron (ReLU hidden layers, linear output) with Adam, over
//! matrixmultiply's sgemm: for networks of this size (tens of thousands of weights, batch 64)
//! the cost is the per-update overhead, and a hand-written net over one gemm crate measured
//! faster than candle or burn at no build cost (see the closing notes of issue 6).
//!
//! Layout: each layer's weights are `[out][in]` row-major, batches `[row][feature]`.

use rand::RngExt;
use serde::{Deserialize, Serialize};

use crate::env::Rng;

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Layer {
    pub inputs: usize,
    pub outputs: usize,
    pub w: Vec<f32>,
    pub b: Vec<f32>,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Mlp {
    pub layers: Vec<Layer>,
}

/// Units [`Mlp::forward_one`] sums side by side.
const UNITS: usize = 8;

/// Gradients of one batch, the shape of an [`Mlp`].
#[derive(Clone, Debug, Default)]
pub struct Grads {
    w: Vec<Vec<f32>>,
    b: Vec<Vec<f32>>,
}

impl Grads {
    /// Scales the gradients down to global norm `max` when longer, as PyTorch's
    /// `clip_grad_norm_` does (with its 1e-6 guard); gives the norm before clipping.
    pub fn clip_norm(&mut self, max: f32) -> f32 {
        let all = || self.w.iter().chain(&self.b).flatten();
        let norm = all().map(|g| g * g).sum::<f32>().sqrt();
        let coef = max / (norm + 1e-6);
        if coef < 1.0 {
            for g in self.w.iter_mut().chain(self.b.iter_mut()).flatten() {
                *g *= coef;
            }
        }
        norm
    }
}

/// Activations kept from a forward pass for the backward one.
#[derive(Clone, Debug, Default)]
pub struct Tape {
    /// The input and each layer's output (after ReLU for hidden layers).
    acts: Vec<Vec<f32>>,
    rows: usize,
    delta: Vec<f32>,
    delta_prev: Vec<f32>,
}

impl Mlp {
    /// `sizes` = inputs, hidden..., outputs; weights as PyTorch's `nn.Linear` initialises
    /// them (uniform within `1/sqrt(inputs)`), from the run's generator.
    pub fn new(sizes: &[usize], rng: &mut Rng) -> Mlp {
        let layers = sizes
            .windows(2)
            .map(|io| {
                let (i, o) = (io[0], io[1]);
                let bound = 1.0 / (i as f32).sqrt();
                let mut draw = || rng.random_range(-bound..bound);
                Layer {
                    inputs: i,
                    outputs: o,
                    w: (0..i * o).map(|_| draw()).collect(),
                    b: (0..o).map(|_| draw()).collect(),
                }
            })
            .collect();
        Mlp { layers }
    }

    pub fn inputs(&self) -> usize {
        self.layers.first().map_or(0, |l| l.inputs)
    }

    pub fn outputs(&self) -> usize {
        self.layers.last().map_or(0, |l| l.outputs)
    }

    pub fn n_params(&self) -> usize {
        self.layers.iter().map(|l| l.w.len() + l.b.len()).sum()
    }

    /// Whether the shapes chain and every number is finite (a checkpoint might not).
    pub fn is_consistent(&self) -> bool {
        !self.layers.is_empty()
            && self.layers.windows(2).all(|p| p[0].outputs == p[1].inputs)
            && self.layers.iter().all(|l| {
                l.w.len() == l.inputs * l.outputs
                    && l.b.len() == l.outputs
                    && l.w.iter().chain(&l.b).all(|v| v.is_finite())
            })
    }

    /// One observation through the net with plain loops (a batch of one through sgemm is
    /// several times slower). `scratch` holds two buffers of the widest layer.
    ///
    /// Each unit's sum is a chain of additions in input order (its bits are the order's);
    /// [`UNITS`] units are summed side by side, so the chains overlap instead of each
    /// waiting on the one before (one unit at a time, the adder's latency set the pace).
    pub fn forward_one(&self, x: &[f32], out: &mut [f32], scratch: &mut [Vec<f32>; 2]) {
        let [a, b] = scratch;
        a.clear();
        a.extend_from_slice(x);
        let last = self.layers.len() - 1;
        for (li, l) in self.layers.iter().enumerate() {
            b.clear();
            let relu = |s: f32| if li < last { s.max(0.0) } else { s };
            let n = l.inputs;
            let mut o = 0;
            while o + UNITS <= l.outputs {
                let rows: [&[f32]; UNITS] =
                    std::array::from_fn(|k| &l.w[(o + k) * n..(o + k + 1) * n]);
                let mut s: [f32; UNITS] = std::array::from_fn(|k| l.b[o + k]);
                for (i, v) in a.iter().enumerate().take(n) {
                    for k in 0..UNITS {
                        s[k] += rows[k][i] * v;
                    }
                }
                b.extend(s.map(relu));
                o += UNITS;
            }
            for o in o..l.outputs {
                let row = &l.w[o * n..(o + 1) * n];
                let mut s = l.b[o];
                for (w, v) in row.iter().zip(a.iter()) {
                    s += w * v;
                }
                b.push(relu(s));
            }
            std::mem::swap(a, b);
        }
        out.copy_from_slice(&a[..self.outputs()]);
    }

    /// A batch of `rows` inputs (`x`, row-major) through the net; the outputs end the tape.
    pub fn forward(&self, x: &[f32], rows: usize, tape: &mut Tape) {
        tape.rows = rows;
        tape.acts.resize(self.layers.len() + 1, Vec::new());
        tape.acts[0].clear();
        tape.acts[0].extend_from_slice(x);
        let last = self.layers.len() - 1;
        for (li, l) in self.layers.iter().enumerate() {
            let (before, after) = tape.acts.split_at_mut(li + 1);
            let input = &before[li];
            let out = &mut after[0];
            out.clear();
            for _ in 0..rows {
                out.extend_from_slice(&l.b);
            }
            // out[rows x outputs] += input[rows x inputs] * W^T
            unsafe {
                matrixmultiply::sgemm(
                    rows,
                    l.inputs,
                    l.outputs,
                    1.0,
                    input.as_ptr(),
                    l.inputs as isize,
                    1,
                    l.w.as_ptr(),
                    1,
                    l.inputs as isize,
                    1.0,
                    out.as_mut_ptr(),
                    l.outputs as isize,
                    1,
                );
            }
            if li < last {
                for v in out.iter_mut() {
                    *v = v.max(0.0);
                }
            }
        }
    }

    /// The outputs of the last [`Mlp::forward`].
    pub fn outputs_of<'t>(&self, tape: &'t Tape) -> &'t [f32] {
        &tape.acts[self.layers.len()]
    }

    /// Back-propagates `d_out` (the loss's gradient at the outputs of the taped batch) into
    /// `grads`.
    pub fn backward(&self, tape: &mut Tape, d_out: &[f32], grads: &mut Grads) {
        let rows = tape.rows;
        grads.w.resize(self.layers.len(), Vec::new());
        grads.b.resize(self.layers.len(), Vec::new());
        tape.delta.clear();
        tape.delta.extend_from_slice(d_out);
        for li in (0..self.layers.len()).rev() {
            let l = &self.layers[li];
            let input = &tape.acts[li];
            let gw = &mut grads.w[li];
            // sgemm writes every value with beta 0 and reads none: no need to zero it first.
            gw.resize(l.w.len(), 0.0);
            // dW[out x in] = delta^T[out x rows] * input[rows x in]
            unsafe {
                matrixmultiply::sgemm(
                    l.outputs,
                    rows,
                    l.inputs,
                    1.0,
                    tape.delta.as_ptr(),
                    1,
                    l.outputs as isize,
                    input.as_ptr(),
                    l.inputs as isize,
                    1,
                    0.0,
                    gw.as_mut_ptr(),
                    l.inputs as isize,
                    1,
                );
            }
            let gb = &mut grads.b[li];
            gb.clear();
            gb.resize(l.outputs, 0.0);
            for r in 0..rows {
                for (g, d) in gb
                    .iter_mut()
                    .zip(&tape.delta[r * l.outputs..(r + 1) * l.outputs])
                {
                    *g += d;
                }
            }
            if li == 0 {
                break;
            }
            // delta_prev[rows x in] = delta[rows x out] * W[out x in], through the ReLU.
            // Written whole by sgemm (beta 0), as the weights' gradient is.
            tape.delta_prev.resize(rows * l.inputs, 0.0);
            unsafe {
                matrixmultiply::sgemm(
                    rows,
                    l.outputs,
                    l.inputs,
                    1.0,
                    tape.delta.as_ptr(),
                    l.outputs as isize,
                    1,
                    l.w.as_ptr(),
                    l.inputs as isize,
                    1,
                    0.0,
                    tape.delta_prev.as_mut_ptr(),
                    l.inputs as isize,
                    1,
                );
            }
            // A select, not a branch: which units are alive is unpredictable.
            for (d, a) in tape.delta_prev.iter_mut().zip(input) {
                *d = if *a > 0.0 { *d } else { 0.0 };
            }
            std::mem::swap(&mut tape.delta, &mut tape.delta_prev);
        }
    }
}

/// Adam (Kingma and Ba), PyTorch's defaults but the learning rate.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Adam {
    pub lr: f32,
    m: Vec<Vec<f32>>,
    v: Vec<Vec<f32>>,
    t: u64,
}

const BETA1: f32 = 0.9;
const BETA2: f32 = 0.999;
const EPS: f32 = 1e-8;
/// Moments below this are set to zero: weights behind dead ReLUs get zero gradients, their
/// moments decay into subnormal floats, and subnormal arithmetic made every step ~2x slower.
const TINY: f32 = 1e-30;

impl Adam {
    pub fn new(net: &Mlp, lr: f32) -> Adam {
        let shapes: Vec<Vec<f32>> = net
            .layers
            .iter()
            .flat_map(|l| [vec![0.0; l.w.len()], vec![0.0; l.b.len()]])
            .collect();
        Adam {
            lr,
            m: shapes.clone(),
            v: shapes,
            t: 0,
        }
    }

    /// Whether the moments fit `net` (a checkpoint might not).
    pub fn fits(&self, net: &Mlp) -> bool {
        let want: Vec<usize> = net
            .layers
            .iter()
            .flat_map(|l| [l.w.len(), l.b.len()])
            .collect();
        let got = |m: &Vec<Vec<f32>>| m.iter().map(Vec::len).collect::<Vec<_>>();
        got(&self.m) == want && got(&self.v) == want && self.lr.is_finite()
    }

    /// One Adam step over every weight.
    ///
    /// On a CPU with AVX2 the same loop is compiled for eight lanes instead of SSE2's four:
    /// a division and a square root per weight made it a tenth of an update. Each lane's
    /// operations are the same correctly rounded ones (no fused multiply-add is allowed
    /// either way), so the weights are the same to the bit.
    pub fn step(&mut self, net: &mut Mlp, grads: &Grads) {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has AVX2, checked just above.
            return unsafe { self.step_avx2(net, grads) };
        }
        self.step_portable(net, grads);
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn step_avx2(&mut self, net: &mut Mlp, grads: &Grads) {
        self.step_portable(net, grads);
    }

    #[inline(always)]
    fn step_portable(&mut self, net: &mut Mlp, grads: &Grads) {
        self.t += 1;
        let t = self.t.min(i32::MAX as u64) as i32;
        let c1 = 1.0 - BETA1.powi(t);
        let c2 = 1.0 - BETA2.powi(t);
        let step = self.lr / c1;
        let c2_sqrt = c2.sqrt();
        let params = net
            .layers
            .iter_mut()
            .zip(grads.w.iter().zip(&grads.b))
            .flat_map(|(l, (gw, gb))| [(&mut l.w, gw), (&mut l.b, gb)]);
        for ((p, g), (m, v)) in params.zip(self.m.iter_mut().zip(self.v.iter_mut())) {
            for (((p, g), m), v) in p.iter_mut().zip(g).zip(m.iter_mut()).zip(v.iter_mut()) {
                let mm = BETA1 * *m + (1.0 - BETA1) * g;
                let vv = BETA2 * *v + (1.0 - BETA2) * g * g;
                *m = if mm.abs() < TINY { 0.0 } else { mm };
                *v = if vv < TINY { 0.0 } else { vv };
                *p -= step * *m / (v.sqrt() / c2_sqrt + EPS);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn batch_and_single_forward_agree_and_gradients_match_finite_differences() {
        let mut rng = Rng::seed_from_u64(5);
        let net = Mlp::new(&[3, 7, 5, 2], &mut rng);
        let x: Vec<f32> = (0..4 * 3).map(|i| (i as f32 * 0.37).sin()).collect();
        let mut tape = Tape::default();
        net.forward(&x, 4, &mut tape);
        let batch = net.outputs_of(&tape).to_vec();
        let mut scratch = [Vec::new(), Vec::new()];
        for r in 0..4 {
            let mut one = [0.0; 2];
            net.forward_one(&x[r * 3..(r + 1) * 3], &mut one, &mut scratch);
            for k in 0..2 {
                assert!((one[k] - batch[r * 2 + k]).abs() < 1e-5);
            }
        }
        // Loss: half the sum of squared outputs; its gradient at the outputs is the outputs.
        let loss = |net: &Mlp| {
            let mut t = Tape::default();
            net.forward(&x, 4, &mut t);
            net.outputs_of(&t)
                .iter()
                .map(|v| 0.5 * (*v as f64).powi(2))
                .sum::<f64>()
        };
        let mut grads = Grads::default();
        net.backward(&mut tape, &batch, &mut grads);
        for (li, wi) in [(0, 4), (1, 10), (2, 3)] {
            let mut plus = net.clone();
            let mut minus = net.clone();
            let h = 1e-3;
            plus.layers[li].w[wi] += h;
            minus.layers[li].w[wi] -= h;
            let numeric = (loss(&plus) - loss(&minus)) / (2.0 * h as f64);
            let analytic = grads.w[li][wi] as f64;
            assert!(
                (numeric - analytic).abs() < 2e-3 * (1.0 + analytic.abs()),
                "layer {li} weight {wi}: {numeric} vs {analytic}"
            );
        }
    }

    #[test]
    fn clipping_scales_the_global_norm_down_and_leaves_short_gradients_alone() {
        let mut g = Grads {
            w: vec![vec![3.0, 0.0], vec![0.0]],
            b: vec![vec![4.0], vec![0.0]],
        };
        assert_eq!(g.clip_norm(10.0), 5.0);
        assert_eq!(g.w[0], [3.0, 0.0], "norm 5 is within 10");
        assert_eq!(g.clip_norm(1.0), 5.0);
        let after = g.clip_norm(100.0);
        assert!((after - 1.0).abs() < 1e-5, "{after}");
        assert!((g.w[0][0] - 0.6).abs() < 1e-6 && (g.b[0][0] - 0.8).abs() < 1e-6);
    }

    #[test]
    fn adam_fits_a_small_regression() {
        let mut rng = Rng::seed_from_u64(9);
        let mut net = Mlp::new(&[1, 32, 1], &mut rng);
        let mut adam = Adam::new(&net, 1e-2);
        let x: Vec<f32> = (0..64).map(|i| i as f32 / 32.0 - 1.0).collect();
        let y: Vec<f32> = x.iter().map(|v| v * v).collect();
        let (mut tape, mut grads) = (Tape::default(), Grads::default());
        let mut last = f32::INFINITY;
        for _ in 0..2000 {
            net.forward(&x, 64, &mut tape);
            let out = net.outputs_of(&tape).to_vec();
            let d: Vec<f32> = out.iter().zip(&y).map(|(o, t)| (o - t) / 64.0).collect();
            last = out
                .iter()
                .zip(&y)
                .map(|(o, t)| (o - t) * (o - t))
                .sum::<f32>()
                / 64.0;
            net.backward(&mut tape, &d, &mut grads);
            adam.step(&mut net, &grads);
        }
        assert!(last < 1e-3, "mse {last}");
        assert!(adam.fits(&net) && net.is_consistent());
    }
}
