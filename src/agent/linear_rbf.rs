//! Q-learning with a linear model per action on random-Fourier RBF features: the agent of the
//! reports that leave the table behind on MountainCar and Acrobot (scikit-learn's
//! `StandardScaler` + `FeatureUnion` of `RBFSampler`s + one `SGDRegressor` per action).
//!
//! Semi-gradient updates: `w_a += lr * (target - q(s, a)) * phi(s)`, the target held fixed
//! (no gradient through `q(s2, .)`), no bootstrap past `terminated`.

use rand::RngExt;
use serde::{Deserialize, Serialize};

use super::model::{Explore, Model, ModelInputs, ModelKind, ModelAgent, Transition};
use super::spec::AgentSpec;
use crate::env::Rng;
use crate::features::RbfFeatures;

pub const SPEC: AgentSpec = AgentSpec {
    uses_features: true,
    ..AgentSpec::model(
        "rbf_q",
        "Q-learning on RBF features",
        ("Q on features", "max Q"),
        &LinearQKind,
    )
};

pub struct LinearQKind;

impl ModelKind for LinearQKind {
    /// One linear model per action on the run's fitted features, all weights zero.
    fn build(&self, inputs: ModelInputs) -> Result<ModelAgent, String> {
        let features = inputs.features.ok_or("rbf_q needs fitted features")?;
        Ok(ModelAgent::LinearQ(Box::new(LinearQ::new(
            features,
            inputs.n_actions,
            inputs.gamma,
        ))))
    }

}

impl Model for LinearQ {
    fn n_actions(&self) -> usize {
        LinearQ::n_actions(self)
    }
    fn obs_dims(&self) -> usize {
        LinearQ::obs_dims(self)
    }
    fn gamma(&self) -> f64 {
        self.gamma
    }
    fn set_gamma(&mut self, gamma: f64) {
        self.gamma = gamma;
    }
    fn start(&mut self, obs: &[f64], explore: &Explore, rng: &mut Rng) -> usize {
        self.act(obs, explore, rng)
    }
    fn step(&mut self, tr: &Transition, explore: &Explore, rng: &mut Rng) -> (usize, Option<f64>) {
        let (a, loss) = LinearQ::step(self, tr, explore, rng);
        (a, Some(loss))
    }
    fn greedy(&mut self, obs: &[f64]) -> usize {
        LinearQ::greedy(self, obs)
    }
    fn values(&mut self, obs: &[f64], out: &mut [f64]) {
        LinearQ::values(self, obs, out);
    }
    fn is_consistent(&self) -> bool {
        LinearQ::is_consistent(self)
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LinearQ {
    features: RbfFeatures,
    n_actions: usize,
    /// `[action][feature]`, the last feature of each row being the intercept.
    weights: Vec<f64>,
    pub gamma: f64,
    /// The last two observations featurised: a step's next state is the next step's state,
    /// so each observation is featurised once.
    #[serde(skip)]
    cache: Cache,
}

/// Two observations and their features (the intercept included), least recently used out.
#[derive(Clone, Debug, Default, PartialEq)]
struct Cache {
    obs: [Vec<f64>; 2],
    phi: [Vec<f64>; 2],
    filled: [bool; 2],
    recent: usize,
    scaled: Vec<f64>,
}

impl Cache {
    /// The slot holding `obs`'s features, computed into the older slot if neither has them.
    fn slot(&mut self, features: &RbfFeatures, obs: &[f64]) -> usize {
        for i in [self.recent, 1 - self.recent] {
            if self.filled[i] && self.obs[i] == obs {
                self.recent = i;
                return i;
            }
        }
        let i = 1 - self.recent;
        let width = features.len() + 1;
        self.obs[i].clear();
        self.obs[i].extend_from_slice(obs);
        self.phi[i].resize(width, 0.0);
        self.scaled.resize(obs.len(), 0.0);
        features.transform(obs, &mut self.scaled, &mut self.phi[i][..width - 1]);
        self.phi[i][width - 1] = 1.0;
        self.filled[i] = true;
        self.recent = i;
        i
    }
}

impl LinearQ {
    pub fn new(features: RbfFeatures, n_actions: usize, gamma: f64) -> LinearQ {
        let width = features.len() + 1;
        LinearQ {
            features,
            n_actions,
            weights: vec![0.0; n_actions * width],
            gamma,
            cache: Cache::default(),
        }
    }

    pub fn n_actions(&self) -> usize {
        self.n_actions
    }

    pub fn obs_dims(&self) -> usize {
        self.features.scaler.mean.len()
    }

    /// Features plus the intercept.
    pub fn width(&self) -> usize {
        self.features.len() + 1
    }

    pub fn weights(&self) -> &[f64] {
        &self.weights
    }

    /// Whether the weights fit the features and actions (a checkpoint might not).
    pub fn is_consistent(&self) -> bool {
        self.n_actions > 0
            && self.features.is_consistent()
            && self.weights.len() == self.n_actions * self.width()
            && self.weights.iter().all(|w| w.is_finite())
            && self.gamma.is_finite()
    }

    /// The model's Q values at `obs`.
    pub fn values(&mut self, obs: &[f64], out: &mut [f64]) {
        let i = self.cache.slot(&self.features, obs);
        let phi = &self.cache.phi[i];
        for (a, o) in out.iter_mut().enumerate() {
            *o = q_of(&self.weights, phi, a);
        }
    }

    pub fn greedy(&mut self, obs: &[f64]) -> usize {
        let i = self.cache.slot(&self.features, obs);
        best(&self.weights, &self.cache.phi[i], self.n_actions).0
    }

    /// Epsilon-greedy on the model.
    pub fn act(&mut self, obs: &[f64], explore: &Explore, rng: &mut Rng) -> usize {
        if rng.random::<f64>() < explore.epsilon {
            rng.random_range(0..self.n_actions)
        } else {
            self.greedy(obs)
        }
    }

    /// Learns from one transition and picks the next action; gives the squared TD error.
    pub fn step(&mut self, tr: &Transition, explore: &Explore, rng: &mut Rng) -> (usize, f64) {
        let i = self.cache.slot(&self.features, tr.obs);
        let j = self.cache.slot(&self.features, tr.next);
        let (phi, next_phi) = (&self.cache.phi[i], &self.cache.phi[j]);
        let target = if tr.terminated {
            tr.reward
        } else {
            tr.reward + self.gamma * best(&self.weights, next_phi, self.n_actions).1
        };
        let error = target - q_of(&self.weights, phi, tr.action);
        let w = phi.len();
        let step = explore.alpha * error;
        for (wi, f) in self.weights[tr.action * w..(tr.action + 1) * w]
            .iter_mut()
            .zip(phi)
        {
            *wi += step * f;
        }
        let a = self.act(tr.next, explore, rng);
        (a, error * error)
    }
}

/// `q(s, a)` from the weights and the features of `s`.
#[inline]
fn q_of(weights: &[f64], phi: &[f64], a: usize) -> f64 {
    let w = phi.len();
    dot(&weights[a * w..(a + 1) * w], phi)
}

/// The first best action and its value.
fn best(weights: &[f64], phi: &[f64], n_actions: usize) -> (usize, f64) {
    let mut best = (0, q_of(weights, phi, 0));
    for a in 1..n_actions {
        let v = q_of(weights, phi, a);
        if v > best.1 {
            best = (a, v);
        }
    }
    best
}

#[inline]
fn dot(a: &[f64], b: &[f64]) -> f64 {
    // Four partial sums: the additions do not wait on each other.
    let mut s = [0.0; 4];
    let (ca, cb) = (a.chunks_exact(4), b.chunks_exact(4));
    let (ra, rb) = (ca.remainder(), cb.remainder());
    for (x, y) in ca.zip(cb) {
        for i in 0..4 {
            s[i] += x[i] * y[i];
        }
    }
    let mut tail = 0.0;
    for (x, y) in ra.iter().zip(rb) {
        tail += x * y;
    }
    (s[0] + s[1]) + (s[2] + s[3]) + tail
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    fn agent() -> LinearQ {
        let samples: Vec<Vec<f64>> = (0..200)
            .map(|i| vec![(i % 20) as f64 / 10.0 - 1.0, (i / 20) as f64 / 10.0 - 0.5])
            .collect();
        let f = RbfFeatures::fit(
            &samples,
            &[(50, 1.0), (50, 0.5)],
            &mut Rng::seed_from_u64(3),
        )
        .unwrap();
        LinearQ::new(f, 2, 0.9)
    }

    #[test]
    fn a_terminal_transition_moves_q_toward_the_reward_alone() {
        let mut q = agent();
        let mut rng = Rng::seed_from_u64(0);
        let explore = Explore {
            epsilon: 0.0,
            alpha: 0.1,
        };
        let (s, s2) = ([0.2, 0.1], [0.3, 0.1]);
        for _ in 0..500 {
            q.step(
                &Transition {
                    obs: &s,
                    action: 1,
                    reward: 1.0,
                    next: &s2,
                    terminated: true,
                },
                &explore,
                &mut rng,
            );
        }
        let mut v = [0.0; 2];
        q.values(&s, &mut v);
        assert!((v[1] - 1.0).abs() < 1e-3, "{v:?}");
        assert_eq!(q.greedy(&s), 1);
    }

    #[test]
    fn bootstrapping_converges_to_the_discounted_fixed_point() {
        // A state that leads to itself with reward 1, never terminating: q = 1 / (1 - 0.9).
        let mut q = agent();
        let mut rng = Rng::seed_from_u64(0);
        let explore = Explore {
            epsilon: 0.0,
            alpha: 0.05,
        };
        let s = [-0.4, 0.2];
        for _ in 0..20_000 {
            q.step(
                &Transition {
                    obs: &s,
                    action: 0,
                    reward: 1.0,
                    next: &s,
                    terminated: false,
                },
                &explore,
                &mut rng,
            );
        }
        let mut v = [0.0; 2];
        q.values(&s, &mut v);
        assert!((v[0] - 10.0).abs() < 0.05, "{v:?}");
    }

    #[test]
    fn the_cache_never_serves_stale_features() {
        let mut q = agent();
        let mut fresh = agent();
        for obs in [[0.1, 0.2], [0.3, 0.4], [0.1, 0.2], [0.5, 0.5], [0.3, 0.4]] {
            let (mut a, mut b) = ([0.0; 2], [0.0; 2]);
            q.values(&obs, &mut a);
            fresh.cache = Cache::default();
            fresh.values(&obs, &mut b);
            assert_eq!(a, b);
        }
    }
}
