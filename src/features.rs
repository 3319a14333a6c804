//! Features for linear function approximation over continuous observations, built the way
//! scikit-learn builds them in the reports rltui reproduces: a `StandardScaler` fitted on
//! observations sampled from the environment, then a union of `RBFSampler`s (random Fourier
//! features approximating Gaussian kernels of several widths).
//!
//! Why random Fourier features: `z(x) = sqrt(2 / D) cos(W x + b)`, with the rows of `W` drawn
//! from `N(0, 2 gamma I)` and `b` from `U(0, 2 pi)`, makes `z(x) . z(y)` an unbiased estimate
//! of `exp(-gamma |x - y|^2)`: a linear model on `z` behaves like a kernel machine, and the
//! union of several gammas gives it both coarse and fine detail (the reports use 100 features
//! each at gamma 5, 2, 1 and 0.5 on MountainCar and Acrobot).

use rand::RngExt;
use rand_distr_lite::standard_normal;
use serde::{Deserialize, Serialize};

use crate::env::Rng;

/// Per-dimension mean and scale, scikit-learn's `StandardScaler` (population standard
/// deviation; a dimension that never varies keeps scale 1).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Scaler {
    pub mean: Vec<f64>,
    pub scale: Vec<f64>,
}

impl Scaler {
    /// Fits on `samples` (each one observation). `None` without samples.
    pub fn fit(samples: &[Vec<f64>]) -> Option<Scaler> {
        let dims = samples.first()?.len();
        let n = samples.len() as f64;
        let mut mean = vec![0.0; dims];
        for s in samples {
            for (m, v) in mean.iter_mut().zip(s) {
                *m += v;
            }
        }
        mean.iter_mut().for_each(|m| *m /= n);
        let mut var = vec![0.0; dims];
        for s in samples {
            for ((acc, v), m) in var.iter_mut().zip(s).zip(&mean) {
                *acc += (v - m) * (v - m);
            }
        }
        let scale = var
            .iter()
            .map(|v| {
                let sd = (v / n).sqrt();
                if sd > 0.0 && sd.is_finite() { sd } else { 1.0 }
            })
            .collect();
        Some(Scaler { mean, scale })
    }

    pub fn apply(&self, x: &[f64], out: &mut [f64]) {
        for (((o, v), m), s) in out.iter_mut().zip(x).zip(&self.mean).zip(&self.scale) {
            *o = (v - m) / s;
        }
    }
}

/// One `RBFSampler`: `components` random Fourier features for a Gaussian kernel of width
/// `gamma`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RbfSampler {
    pub gamma: f64,
    /// `components x dims`, row-major.
    weights: Vec<f64>,
    offsets: Vec<f64>,
    dims: usize,
}

impl RbfSampler {
    pub fn new(dims: usize, components: usize, gamma: f64, rng: &mut Rng) -> RbfSampler {
        let sd = (2.0 * gamma).sqrt();
        RbfSampler {
            gamma,
            weights: (0..components * dims)
                .map(|_| sd * standard_normal(rng))
                .collect(),
            offsets: (0..components)
                .map(|_| rng.random_range(0.0..std::f64::consts::TAU))
                .collect(),
            dims,
        }
    }

    pub fn components(&self) -> usize {
        self.offsets.len()
    }

    fn is_consistent(&self, dims: usize) -> bool {
        self.dims == dims
            && self.weights.len() == self.offsets.len() * dims
            && self
                .weights
                .iter()
                .chain(&self.offsets)
                .all(|v| v.is_finite())
    }

    /// Writes this sampler's features of the scaled observation `x` into `out`.
    pub fn transform(&self, x: &[f64], out: &mut [f64]) {
        let norm = (2.0 / self.components() as f64).sqrt();
        for ((o, w), b) in out
            .iter_mut()
            .zip(self.weights.chunks_exact(self.dims))
            .zip(&self.offsets)
        {
            let proj: f64 = w.iter().zip(x).map(|(a, b)| a * b).sum::<f64>() + b;
            *o = norm * fast_cos(proj);
        }
    }
}

/// The scaler and the union of samplers: observation in, feature vector out.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RbfFeatures {
    pub scaler: Scaler,
    pub samplers: Vec<RbfSampler>,
}

impl RbfFeatures {
    /// Fits the scaler on `samples` and draws one sampler per `(components, gamma)`.
    pub fn fit(samples: &[Vec<f64>], union: &[(usize, f64)], rng: &mut Rng) -> Option<Self> {
        let scaler = Scaler::fit(samples)?;
        let dims = scaler.mean.len();
        let samplers = union
            .iter()
            .map(|&(n, gamma)| RbfSampler::new(dims, n, gamma, rng))
            .collect();
        Some(RbfFeatures { scaler, samplers })
    }

    /// Whether the scaler and every sampler agree on the observation's length and hold
    /// finite numbers (a saved model might not).
    pub fn is_consistent(&self) -> bool {
        let dims = self.scaler.mean.len();
        dims > 0
            && self.scaler.scale.len() == dims
            && self
                .scaler
                .mean
                .iter()
                .chain(&self.scaler.scale)
                .all(|v| v.is_finite())
            && self.scaler.scale.iter().all(|s| *s != 0.0)
            && self.samplers.iter().all(|s| s.is_consistent(dims))
    }

    /// Length of the feature vector.
    pub fn len(&self) -> usize {
        self.samplers.iter().map(RbfSampler::components).sum()
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The features of observation `x` into `out` (of length [`Self::len`]); `scaled` is
    /// scratch space of the observation's length, so a step allocates nothing.
    pub fn transform(&self, x: &[f64], scaled: &mut [f64], out: &mut [f64]) {
        self.scaler.apply(x, scaled);
        let mut at = 0;
        for s in &self.samplers {
            let n = s.components();
            s.transform(scaled, &mut out[at..at + n]);
            at += n;
        }
    }
}

/// `cos(x)` to within a few units in the last place for `|x| < 1e5`, without a call: glibc's
/// `cos` was two thirds of a feature vector's cost (features need no bit parity with anything,
/// only accuracy far below the learning noise). fdlibm's kernels after a two-part Cody-Waite
/// reduction by pi/2.
#[inline]
pub fn fast_cos(x: f64) -> f64 {
    const PIO2_HI: f64 = 1.570_796_326_734_125_6;
    const PIO2_LO: f64 = 6.077_100_506_506_192e-11;
    if x.is_nan() || x.abs() >= 1e5 {
        return x.cos();
    }
    let k = (x * std::f64::consts::FRAC_2_PI).round();
    let r = (x - k * PIO2_HI) - k * PIO2_LO;
    let z = r * r;
    let sin = r + r
        * z
        * (-1.666_666_666_666_663_2e-1
            + z * (8.333_333_333_322_49e-3
                + z * (-1.984_126_982_985_795e-4
                    + z * (2.755_731_370_707_007e-6
                        + z * (-2.505_076_025_340_686_3e-8 + z * 1.589_690_995_211_55e-10)))));
    let cos = 1.0 - 0.5 * z
        + z * z
            * (4.166_666_666_666_66e-2
                + z * (-1.388_888_888_887_411e-3
                    + z * (2.480_158_728_947_673e-5
                        + z * (-2.755_731_435_139_066_3e-7
                            + z * (2.087_572_321_298_175e-9 + z * -1.135_964_755_778_819_5e-11)))));
    match (k as i64) & 3 {
        0 => cos,
        1 => -sin,
        2 => -cos,
        _ => sin,
    }
}

/// A standard normal draw (Box-Muller on the run's own generator), so features depend on
/// nothing but the seed.
mod rand_distr_lite {
    use rand::RngExt;

    use crate::env::Rng;

    pub fn standard_normal(rng: &mut Rng) -> f64 {
        // 1 - u keeps the logarithm's argument in (0, 1].
        let u: f64 = 1.0 - rng.random::<f64>();
        let v: f64 = rng.random::<f64>();
        (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn fast_cos_agrees_with_the_library_cos() {
        let mut rng = Rng::seed_from_u64(11);
        let mut worst: f64 = 0.0;
        for i in 0..200_000 {
            let x = match i % 3 {
                0 => rng.random_range(-7.0..7.0),
                1 => rng.random_range(-100.0..100.0),
                _ => rng.random_range(-1e5..1e5),
            };
            worst = worst.max((fast_cos(x) - x.cos()).abs());
        }
        assert!(worst < 1e-11, "worst difference {worst:e}");
        for x in [
            0.0,
            std::f64::consts::FRAC_PI_2,
            std::f64::consts::PI,
            -3.0 * std::f64::consts::FRAC_PI_2,
        ] {
            assert!((fast_cos(x) - x.cos()).abs() < 1e-15, "{x}");
        }
        assert!(fast_cos(f64::NAN).is_nan());
        assert_eq!(fast_cos(1e300), 1e300f64.cos());
    }

    #[test]
    fn the_scaler_centres_and_scales_like_sklearn() {
        let s = Scaler::fit(&[vec![1.0, 5.0], vec![3.0, 5.0]]).unwrap();
        assert_eq!(s.mean, vec![2.0, 5.0]);
        assert_eq!(s.scale, vec![1.0, 1.0]); // population sd 1; a constant keeps 1
        let mut out = [0.0; 2];
        s.apply(&[3.0, 7.0], &mut out);
        assert_eq!(out, [1.0, 2.0]);
        assert!(Scaler::fit(&[]).is_none());
    }

    #[test]
    fn random_fourier_features_approximate_the_gaussian_kernel() {
        let mut rng = Rng::seed_from_u64(7);
        let gamma = 0.5;
        let s = RbfSampler::new(2, 20_000, gamma, &mut rng);
        let (x, y) = ([0.3, -0.2], [-0.4, 0.5]);
        let (mut zx, mut zy) = (vec![0.0; 20_000], vec![0.0; 20_000]);
        s.transform(&x, &mut zx);
        s.transform(&y, &mut zy);
        let dot: f64 = zx.iter().zip(&zy).map(|(a, b)| a * b).sum();
        let d2 = (x[0] - y[0]).powi(2) + (x[1] - y[1]).powi(2);
        let want = (-gamma * d2).exp();
        assert!((dot - want).abs() < 0.02, "{dot} vs {want}");
        let self_dot: f64 = zx.iter().map(|a| a * a).sum();
        assert!((self_dot - 1.0).abs() < 0.02, "{self_dot}");
    }

    #[test]
    fn a_union_is_the_samplers_side_by_side_and_depends_only_on_the_seed() {
        let samples: Vec<Vec<f64>> = (0..100).map(|i| vec![i as f64, -(i as f64)]).collect();
        let union = [(100, 5.0), (100, 2.0), (100, 1.0), (100, 0.5)];
        let a = RbfFeatures::fit(&samples, &union, &mut Rng::seed_from_u64(1)).unwrap();
        let b = RbfFeatures::fit(&samples, &union, &mut Rng::seed_from_u64(1)).unwrap();
        assert_eq!(a, b);
        assert_eq!(a.len(), 400);
        let mut scaled = [0.0; 2];
        let mut out = vec![0.0; a.len()];
        a.transform(&[10.0, -10.0], &mut scaled, &mut out);
        let bound = (2.0 / 100.0f64).sqrt();
        assert!(out.iter().all(|v| v.abs() <= bound + 1e-12));
        let mut first = vec![0.0; 100];
        a.samplers[0].transform(&scaled, &mut first);
        assert_eq!(&out[..100], &first[..]);
    }
}
