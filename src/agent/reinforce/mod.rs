//! REINFORCE with a learned state-value baseline (Williams; Sutton and Barto 13.4): a softmax
//! policy, linear on RBF features, updated once per episode from Monte-Carlo returns; a linear
//! baseline on the same features takes the variance out of the returns.
//!
//! An action can be held for several steps (`hold`): the policy then decides every `hold`
//! steps and learns from each decision with the rewards it collected, which makes
//! MountainCar's long episodes short enough for Monte-Carlo returns.

use rand::RngExt;
use serde::{Deserialize, Serialize};

mod kind;
mod settings;

pub use kind::ReinforceKind;
pub use settings::{Baseline, ReinforceConfig};

use super::model::{Explore, Transition};
use super::spec::{AgentSpec, LiveParam, Note, Section};
use crate::env::Rng;
use crate::features::RbfFeatures;
use crate::key_type::KeyType;
use crate::param::Param;

/// The policy's own softmax explores: epsilon plays no part.
pub const SPEC: AgentSpec = AgentSpec {
    explores: false,
    live: &[LiveParam {
        param: Param::BaselineAlpha,
        label: "base lr",
        note: Note::Fixed("baseline"),
    }],
    section: Some(Section {
        name: "reinforce",
        keys: &[
            ("hold", KeyType::Int),
            ("baseline_alpha", KeyType::Float),
            ("normalize", KeyType::Bool),
            ("baseline", KeyType::Choice(&["learned", "running_mean"])),
        ],
    }),
    uses_features: true,
    ..AgentSpec::model(
        "reinforce",
        "REINFORCE with baseline",
        ("policy", "top probability"),
        &ReinforceKind,
    )
};

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Reinforce {
    features: RbfFeatures,
    n_actions: usize,
    /// Policy weights `[action][feature]`, intercept last.
    theta: Vec<f64>,
    /// Baseline weights, intercept last.
    w: Vec<f64>,
    pub gamma: f64,
    pub hold: u32,
    pub baseline_alpha: f64,
    /// Scale each episode's advantages to zero mean and unit deviation before the policy
    /// step (as PyTorch's REINFORCE example does with its returns): the step then no longer
    /// grows with the episode's length and the size of its returns.
    #[serde(default)]
    pub normalize: bool,
    /// The running mean of past episodes' returns, when that is the baseline (absent: the
    /// learned one in `w`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub running: Option<RunningMean>,
    /// This episode's decisions: features, action, rewards collected until the next one.
    episode: Vec<Decision>,
    /// The action being held and for how many more steps.
    held: Option<(usize, u32)>,
    #[serde(skip)]
    scratch: Vec<f64>,
}

/// The mean of the returns of the episodes so far, each from its start.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct RunningMean {
    pub mean: f64,
    pub episodes: u64,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
struct Decision {
    phi: Vec<f64>,
    action: usize,
    reward: f64,
}

impl Reinforce {
    pub fn new(
        features: RbfFeatures,
        n_actions: usize,
        gamma: f64,
        hold: u32,
        baseline_alpha: f64,
    ) -> Reinforce {
        let width = features.len() + 1;
        Reinforce {
            features,
            n_actions,
            theta: vec![0.0; n_actions * width],
            w: vec![0.0; width],
            gamma,
            hold: hold.max(1),
            baseline_alpha,
            normalize: false,
            running: None,
            episode: Vec::new(),
            held: None,
            scratch: Vec::new(),
        }
    }

    pub fn n_actions(&self) -> usize {
        self.n_actions
    }

    pub fn obs_dims(&self) -> usize {
        self.features.scaler.mean.len()
    }

    fn width(&self) -> usize {
        self.features.len() + 1
    }

    pub fn is_consistent(&self) -> bool {
        let width = self.width();
        self.n_actions > 0
            && self.features.is_consistent()
            && self.theta.len() == self.n_actions * width
            && self.w.len() == width
            && self.theta.iter().chain(&self.w).all(|v| v.is_finite())
            && self
                .episode
                .iter()
                .all(|d| d.phi.len() == width && d.action < self.n_actions)
            && self.held.is_none_or(|(a, _)| a < self.n_actions)
            && self.gamma.is_finite()
            && self.running.is_none_or(|r| r.mean.is_finite())
            && self.baseline_alpha.is_finite()
    }

    fn phi(&mut self, obs: &[f64]) -> Vec<f64> {
        let width = self.width();
        let mut phi = vec![0.0; width];
        self.scratch.resize(obs.len(), 0.0);
        self.features
            .transform(obs, &mut self.scratch, &mut phi[..width - 1]);
        phi[width - 1] = 1.0;
        phi
    }

    /// The policy's action probabilities at features `phi`.
    fn probs(&self, phi: &[f64], out: &mut [f64]) {
        let width = phi.len();
        for (a, o) in out.iter_mut().enumerate() {
            *o = dot(&self.theta[a * width..(a + 1) * width], phi);
        }
        let max = out.iter().fold(f64::NEG_INFINITY, |m, v| m.max(*v));
        let mut sum = 0.0;
        for o in out.iter_mut() {
            *o = (*o - max).exp();
            sum += *o;
        }
        for o in out.iter_mut() {
            *o /= sum;
        }
    }

    /// The policy's probabilities at `obs` (what the screen shows for this agent).
    pub fn values(&mut self, obs: &[f64], out: &mut [f64]) {
        let phi = self.phi(obs);
        self.probs(&phi, out);
    }

    /// The most probable action.
    pub fn greedy(&mut self, obs: &[f64]) -> usize {
        let mut p = vec![0.0; self.n_actions];
        self.values(obs, &mut p);
        let mut best = 0;
        for a in 1..p.len() {
            if p[a] > p[best] {
                best = a;
            }
        }
        best
    }

    /// Samples an action from the policy at `obs` and opens a decision for it.
    fn decide(&mut self, obs: &[f64], rng: &mut Rng) -> usize {
        let phi = self.phi(obs);
        let mut p = vec![0.0; self.n_actions];
        self.probs(&phi, &mut p);
        let u: f64 = rng.random();
        let mut acc = 0.0;
        let mut action = self.n_actions - 1;
        for (a, pa) in p.iter().enumerate() {
            acc += pa;
            if u < acc {
                action = a;
                break;
            }
        }
        self.episode.push(Decision {
            phi,
            action,
            reward: 0.0,
        });
        self.held = Some((action, self.hold - 1));
        action
    }

    /// The first action of an episode (a new episode forgets an unfinished one).
    pub fn start(&mut self, obs: &[f64], rng: &mut Rng) -> usize {
        self.episode.clear();
        self.decide(obs, rng)
    }

    /// Collects the reward; the action is held or a new one decided.
    pub fn step(&mut self, tr: &Transition, _explore: &Explore, rng: &mut Rng) -> usize {
        if let Some(d) = self.episode.last_mut() {
            d.reward += tr.reward;
        }
        match self.held {
            Some((a, left)) if left > 0 => {
                self.held = Some((a, left - 1));
                a
            }
            _ => self.decide(tr.next, rng),
        }
    }

    /// The episode ended: one Monte-Carlo update of policy and baseline over its decisions.
    /// Gives the mean policy loss `-(G - v) log pi(a|s)`.
    pub fn end_episode(&mut self, explore: &Explore) -> Option<f64> {
        let episode = std::mem::take(&mut self.episode);
        self.held = None;
        if episode.is_empty() {
            return None;
        }
        // Returns per decision; the discount counts decisions (a held action is one step of
        // the decision process).
        let mut returns = vec![0.0; episode.len()];
        let mut g = 0.0;
        for (i, d) in episode.iter().enumerate().rev() {
            g = d.reward + self.gamma * g;
            returns[i] = g;
        }
        let width = self.width();
        let mut p = vec![0.0; self.n_actions];
        let mut loss = 0.0;
        // With normalising, every advantage is taken against the baseline as it stood at the
        // episode's end, then scaled; otherwise each follows the baseline's own steps.
        let scaled: Option<Vec<f64>> = self.normalize.then(|| {
            let deltas: Vec<f64> = episode
                .iter()
                .zip(&returns)
                .map(|(d, g)| g - self.baseline_at(&d.phi))
                .collect();
            let n = deltas.len() as f64;
            let mean = deltas.iter().sum::<f64>() / n;
            let std = (deltas.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n).sqrt();
            deltas.iter().map(|x| (x - mean) / (std + 1e-8)).collect()
        });
        for (i, (d, g)) in episode.iter().zip(&returns).enumerate() {
            let v = self.baseline_at(&d.phi);
            let delta = g - v;
            if self.running.is_none() {
                for (w, f) in self.w.iter_mut().zip(&d.phi) {
                    *w += self.baseline_alpha * delta * f;
                }
            }
            let advantage = scaled.as_ref().map_or(delta, |s| s[i]);
            self.probs(&d.phi, &mut p);
            loss -= advantage * p[d.action].max(1e-300).ln();
            for (b, pb) in p.iter().enumerate() {
                let grad = if b == d.action { 1.0 - pb } else { -pb };
                let step = explore.alpha * advantage * grad;
                for (t, f) in self.theta[b * width..(b + 1) * width]
                    .iter_mut()
                    .zip(&d.phi)
                {
                    *t += step * f;
                }
            }
        }
        // The running mean takes this episode in only now: no return is its own baseline.
        if let Some(r) = self.running.as_mut() {
            r.episodes += 1;
            r.mean += (returns[0] - r.mean) / r.episodes as f64;
        }
        Some(loss / episode.len() as f64)
    }

    /// What a decision's return is measured against.
    fn baseline_at(&self, phi: &[f64]) -> f64 {
        match &self.running {
            Some(r) => r.mean,
            None => dot(&self.w, phi),
        }
    }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    /// A one-step bandit: action 1 pays 1, action 0 nothing. The policy learns to prefer 1.
    #[test]
    fn the_policy_moves_toward_the_rewarded_action() {
        let samples: Vec<Vec<f64>> = (0..50).map(|i| vec![i as f64 / 50.0]).collect();
        let f = RbfFeatures::fit(&samples, &[(20, 1.0)], &mut Rng::seed_from_u64(1)).unwrap();
        let mut agent = Reinforce::new(f, 2, 1.0, 1, 0.1);
        let mut rng = Rng::seed_from_u64(2);
        let explore = Explore {
            epsilon: 0.0,
            alpha: 0.1,
        };
        let s = [0.5];
        for _ in 0..300 {
            let a = agent.start(&s, &mut rng);
            agent.step(
                &Transition {
                    obs: &s,
                    action: a,
                    reward: a as f64,
                    next: &s,
                    terminated: true,
                },
                &explore,
                &mut rng,
            );
            agent.end_episode(&explore);
        }
        let mut p = [0.0; 2];
        agent.values(&s, &mut p);
        assert!(p[1] > 0.9, "{p:?}");
        assert_eq!(agent.greedy(&s), 1);
        assert!(agent.is_consistent());
    }

    /// Normalised, an episode's policy step is the same whatever the scale of its rewards:
    /// a long episode of -1s no longer throws the softmax into a corner.
    #[test]
    fn normalised_advantages_do_not_scale_with_the_rewards() {
        let samples: Vec<Vec<f64>> = (0..50).map(|i| vec![i as f64 / 50.0]).collect();
        let f = RbfFeatures::fit(&samples, &[(20, 1.0)], &mut Rng::seed_from_u64(1)).unwrap();
        let explore = Explore {
            epsilon: 0.0,
            alpha: 0.01,
        };
        let run = |scale: f64, normalize: bool| {
            let mut agent = Reinforce::new(f.clone(), 3, 1.0, 1, 0.0);
            agent.normalize = normalize;
            let mut rng = Rng::seed_from_u64(3);
            let mut a = agent.start(&samples[0], &mut rng);
            for k in 0..40 {
                let (obs, next) = (&samples[k], &samples[k + 1]);
                a = agent.step(
                    &Transition {
                        obs,
                        action: a,
                        reward: -scale * (1 + k % 3) as f64,
                        next,
                        terminated: k == 39,
                    },
                    &explore,
                    &mut rng,
                );
            }
            agent.end_episode(&explore);
            let mut p = [0.0; 3];
            agent.values(&samples[10], &mut p);
            p
        };
        let (small, large) = (run(1.0, true), run(100.0, true));
        for (x, y) in small.iter().zip(&large) {
            assert!((x - y).abs() < 1e-9, "{small:?} vs {large:?}");
        }
        let top = |p: [f64; 3]| p.iter().copied().fold(0.0, f64::max);
        assert!(
            top(small) < 0.9,
            "one normalised step keeps the policy soft: {small:?}"
        );
        let raw = run(100.0, false);
        assert!(
            top(raw) > 0.999,
            "unnormalised, one long episode saturates it: {raw:?}"
        );
    }

    #[test]
    fn a_held_action_is_one_decision() {
        let samples: Vec<Vec<f64>> = (0..50).map(|i| vec![i as f64]).collect();
        let f = RbfFeatures::fit(&samples, &[(10, 1.0)], &mut Rng::seed_from_u64(1)).unwrap();
        let mut agent = Reinforce::new(f, 3, 0.9, 5, 0.1);
        let mut rng = Rng::seed_from_u64(3);
        let explore = Explore {
            epsilon: 0.0,
            alpha: 0.01,
        };
        let first = agent.start(&[1.0], &mut rng);
        for i in 0..4 {
            let tr = Transition {
                obs: &[1.0],
                action: first,
                reward: -1.0,
                next: &[2.0],
                terminated: false,
            };
            assert_eq!(agent.step(&tr, &explore, &mut rng), first, "step {i}");
        }
        assert_eq!(agent.episode.len(), 1);
        assert_eq!(agent.episode[0].reward, -4.0);
    }

    /// With the running-mean baseline the returns are measured against the mean of the
    /// episodes before, and no baseline weight is learned.
    #[test]
    fn the_running_mean_baseline_is_the_mean_of_earlier_returns() {
        let samples: Vec<Vec<f64>> = (0..50).map(|i| vec![i as f64 / 50.0]).collect();
        let f = RbfFeatures::fit(&samples, &[(20, 1.0)], &mut Rng::seed_from_u64(1)).unwrap();
        let mut agent = Reinforce::new(f, 2, 1.0, 1, 0.1);
        agent.running = Some(RunningMean::default());
        let mut rng = Rng::seed_from_u64(2);
        let explore = Explore {
            epsilon: 0.0,
            alpha: 0.1,
        };
        let s = [0.5];
        for reward in [3.0, 1.0, 2.0] {
            let a = agent.start(&s, &mut rng);
            let tr = Transition {
                obs: &s,
                action: a,
                reward,
                next: &s,
                terminated: true,
            };
            agent.step(&tr, &explore, &mut rng);
            agent.end_episode(&explore);
        }
        assert_eq!(
            agent.running,
            Some(RunningMean {
                mean: 2.0,
                episodes: 3
            })
        );
        assert!(agent.w.iter().all(|w| *w == 0.0));
        assert!(agent.is_consistent());
        let text = serde_json::to_string(&agent).unwrap();
        assert!(text.contains(r#""running":{"mean":2.0,"episodes":3}"#), "{text}");
        let back: Reinforce = serde_json::from_str(&text).unwrap();
        assert_eq!(serde_json::to_string(&back).unwrap(), text);
    }
}
