//! Deep Q-learning (Mnih et al.): an MLP Q-network trained on minibatches drawn from a replay
//! buffer, toward targets from a second network copied from the first every so often.

use rand::RngExt;
use serde::{Deserialize, Serialize};

mod kind;
mod settings;

pub use settings::DqnConfig;

use super::model::{Explore, Transition};
use super::nn::{Adam, Grads, Mlp, Tape};
use super::spec::{AgentSpec, LiveParam, Note, Section};
use crate::env::Rng;
use crate::key_type::KeyType;
use crate::param::Param;

pub const SPEC: AgentSpec = AgentSpec {
    live: &[
        LiveParam {
            param: Param::Batch,
            label: "batch",
            note: Note::Fixed("transitions"),
        },
        LiveParam {
            param: Param::TargetEvery,
            label: "target",
            note: Note::Key {
                key: "dqn.target_unit",
                default: "episodes",
            },
        },
    ],
    section: Some(Section {
        name: "dqn",
        keys: &[
            ("hidden", KeyType::Counts),
            ("batch", KeyType::Int),
            ("replay", KeyType::Int),
            ("warmup", KeyType::Int),
            ("train_every", KeyType::Int),
            ("gradient_steps", KeyType::Int),
            ("max_grad_norm", KeyType::Float),
            ("target_every", KeyType::Int),
            ("target_unit", KeyType::Choice(&["episodes", "steps"])),
            ("loss", KeyType::Choice(&["huber", "mse"])),
        ],
    }),
    ..AgentSpec::model("dqn", "DQN", ("Q-network", "max Q"), &kind::DqnKind)
};

/// How the network's error is measured.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Loss {
    /// PyTorch's `SmoothL1Loss` (Huber with delta 1): quadratic near 0, linear beyond.
    Huber,
    Mse,
}

/// What the target network's period counts.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Period {
    Episodes,
    Steps,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DqnParams {
    pub hidden: Vec<usize>,
    pub batch: usize,
    pub replay: usize,
    /// Steps before the first update.
    pub warmup: u64,
    /// Steps between updates.
    pub train_every: u64,
    /// Minibatch updates each time.
    #[serde(default = "one")]
    pub gradient_steps: u64,
    /// Global gradient norm clipped to, if any.
    #[serde(default)]
    pub max_grad_norm: Option<f32>,
    pub target_every: u64,
    pub target_unit: Period,
    pub loss: Loss,
    pub gamma: f64,
}

fn one() -> u64 {
    1
}

/// The last `capacity` transitions, overwritten oldest first.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Replay {
    capacity: usize,
    dims: usize,
    obs: Vec<f32>,
    next: Vec<f32>,
    actions: Vec<u32>,
    rewards: Vec<f32>,
    terminated: Vec<bool>,
    head: usize,
}

impl Replay {
    fn new(capacity: usize, dims: usize) -> Replay {
        Replay {
            capacity,
            dims,
            obs: Vec::new(),
            next: Vec::new(),
            actions: Vec::new(),
            rewards: Vec::new(),
            terminated: Vec::new(),
            head: 0,
        }
    }

    pub fn len(&self) -> usize {
        self.actions.len()
    }

    pub fn is_empty(&self) -> bool {
        self.actions.is_empty()
    }

    /// Stores a transition; gives the slot it went to.
    fn push(&mut self, tr: &Transition) -> usize {
        let slot = self.head;
        let d = self.dims;
        let f = |v: &[f64]| v.iter().map(|x| *x as f32).collect::<Vec<f32>>();
        if self.len() < self.capacity {
            self.obs.extend(f(tr.obs));
            self.next.extend(f(tr.next));
            self.actions.push(tr.action as u32);
            self.rewards.push(tr.reward as f32);
            self.terminated.push(tr.terminated);
        } else {
            let i = self.head;
            self.obs[i * d..(i + 1) * d].copy_from_slice(&f(tr.obs));
            self.next[i * d..(i + 1) * d].copy_from_slice(&f(tr.next));
            self.actions[i] = tr.action as u32;
            self.rewards[i] = tr.reward as f32;
            self.terminated[i] = tr.terminated;
        }
        self.head = (self.head + 1) % self.capacity;
        slot
    }

    fn is_consistent(&self) -> bool {
        let n = self.len();
        self.capacity > 0
            && n <= self.capacity
            && self.head < self.capacity
            && self.obs.len() == n * self.dims
            && self.next.len() == n * self.dims
            && self.rewards.len() == n
            && self.terminated.len() == n
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Dqn {
    pub params: DqnParams,
    online: Mlp,
    target: Mlp,
    adam: Adam,
    replay: Replay,
    steps: u64,
    episodes: u64,
    updates: u64,
    #[serde(skip)]
    work: Work,
}

/// Buffers reused by every update and every action, so training allocates nothing.
#[derive(Clone, Debug, Default)]
struct Work {
    x: Vec<f32>,
    x2: Vec<f32>,
    tape: Tape,
    target_tape: Tape,
    grads: Grads,
    d_out: Vec<f32>,
    picks: Vec<usize>,
    one_in: Vec<f32>,
    one_out: Vec<f32>,
    scratch: [Vec<f32>; 2],
    targets: TargetCache,
    /// The picks whose target outputs the cache lacks.
    missing: Vec<usize>,
}

/// The target network's outputs at each replay slot's next observation, kept until the
/// target network or the slot changes.
///
/// Why: the target network changes only every `target_every` episodes or steps, while each
/// update draws 64 of a few thousand slots, so most draws were already worked out by the same
/// network; its forward pass was a quarter of an update. A row's outputs are its own dot
/// products, in the same order whatever else is in the batch (one block of `k`, alpha and
/// beta 1), so a kept row is the bit-for-bit row a full batch would give.
#[derive(Clone, Debug, Default)]
struct TargetCache {
    values: Vec<f32>,
    /// The network each slot's values came from (0: none).
    made_by: Vec<u64>,
    /// The target network's number: one more at every copy from the online one.
    current: u64,
}

impl TargetCache {
    /// Sized for `slots` slots of `n` outputs (anything kept before is dropped if not).
    fn fit(&mut self, slots: usize, n: usize) {
        if self.values.len() != slots * n || self.made_by.len() != slots {
            self.values = vec![0.0; slots * n];
            self.made_by = vec![0; slots];
        }
        self.current = self.current.max(1);
    }

    /// The target network changed: nothing kept is its.
    fn forget_all(&mut self) {
        self.current += 1;
    }

    /// Slot `i` holds another transition now.
    fn forget(&mut self, i: usize) {
        if let Some(v) = self.made_by.get_mut(i) {
            *v = 0;
        }
    }
}

impl PartialEq for Work {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

impl Dqn {
    pub fn new(dims: usize, n_actions: usize, params: DqnParams, lr: f64, rng: &mut Rng) -> Dqn {
        let mut sizes = vec![dims];
        sizes.extend(&params.hidden);
        sizes.push(n_actions);
        let online = Mlp::new(&sizes, rng);
        Dqn {
            target: online.clone(),
            adam: Adam::new(&online, lr as f32),
            replay: Replay::new(params.replay, dims),
            online,
            params,
            steps: 0,
            episodes: 0,
            updates: 0,
            work: Work::default(),
        }
    }

    pub fn n_actions(&self) -> usize {
        self.online.outputs()
    }

    pub fn obs_dims(&self) -> usize {
        self.online.inputs()
    }

    pub fn gamma(&self) -> f64 {
        self.params.gamma
    }

    pub fn set_gamma(&mut self, gamma: f64) {
        self.params.gamma = gamma;
    }

    /// Sets the minibatch size, kept within what the replay buffer can hold; gives the old one.
    pub fn set_batch(&mut self, batch: usize) -> usize {
        let batch = batch.clamp(1, self.replay.capacity.max(1));
        std::mem::replace(&mut self.params.batch, batch)
    }

    /// Sets the target network's period (at least 1, in the run's unit); gives the old one.
    pub fn set_target_every(&mut self, every: u64) -> u64 {
        std::mem::replace(&mut self.params.target_every, every.max(1))
    }

    pub fn is_consistent(&self) -> bool {
        self.online.is_consistent()
            && self.target.is_consistent()
            && self.target.inputs() == self.online.inputs()
            && self.target.outputs() == self.online.outputs()
            && self.adam.fits(&self.online)
            && self.replay.is_consistent()
            && self.replay.dims == self.online.inputs()
            && self.params.batch > 0
            && self.params.gamma.is_finite()
    }

    /// The online network's Q values at `obs`.
    pub fn values(&mut self, obs: &[f64], out: &mut [f64]) {
        let w = &mut self.work;
        w.one_in.clear();
        w.one_in.extend(obs.iter().map(|v| *v as f32));
        w.one_out.resize(self.online.outputs(), 0.0);
        self.online
            .forward_one(&w.one_in, &mut w.one_out, &mut w.scratch);
        for (o, v) in out.iter_mut().zip(&w.one_out) {
            *o = *v as f64;
        }
    }

    pub fn greedy(&mut self, obs: &[f64]) -> usize {
        let mut q = [0.0; 16];
        let n = self.n_actions().min(16);
        self.values(obs, &mut q[..n]);
        let mut best = 0;
        for a in 1..n {
            if q[a] > q[best] {
                best = a;
            }
        }
        best
    }

    pub fn act(&mut self, obs: &[f64], explore: &Explore, rng: &mut Rng) -> usize {
        if rng.random::<f64>() < explore.epsilon {
            rng.random_range(0..self.n_actions())
        } else {
            self.greedy(obs)
        }
    }

    /// Stores the transition, learns when it is time, and picks the next action.
    pub fn step(
        &mut self,
        tr: &Transition,
        explore: &Explore,
        rng: &mut Rng,
    ) -> (usize, Option<f64>) {
        let slot = self.replay.push(tr);
        self.work.targets.forget(slot);
        self.steps += 1;
        let p = &self.params;
        let mut loss = None;
        if self.steps >= p.warmup
            && self.steps.is_multiple_of(p.train_every.max(1))
            && self.replay.len() >= p.batch
        {
            self.adam.lr = explore.alpha as f32;
            let n = self.params.gradient_steps.max(1);
            let total: f64 = (0..n).map(|_| self.learn(rng)).sum();
            loss = Some(total / n as f64);
        }
        if self.params.target_unit == Period::Steps
            && self.steps.is_multiple_of(self.params.target_every.max(1))
        {
            self.copy_target();
        }
        (self.act(tr.next, explore, rng), loss)
    }

    /// The target network becomes the online one; what the cache kept was the old one's.
    fn copy_target(&mut self) {
        self.target.clone_from(&self.online);
        self.work.targets.forget_all();
    }

    /// An episode ended: the target network follows on an episode period.
    pub fn end_episode(&mut self) {
        self.episodes += 1;
        if self.params.target_unit == Period::Episodes
            && self
                .episodes
                .is_multiple_of(self.params.target_every.max(1))
        {
            self.copy_target();
        }
    }

    /// One minibatch update; gives its loss.
    fn learn(&mut self, rng: &mut Rng) -> f64 {
        let (b, d, n_actions) = (self.params.batch, self.replay.dims, self.n_actions());
        let r = &self.replay;
        let w = &mut self.work;
        w.picks.clear();
        w.picks.extend((0..b).map(|_| rng.random_range(0..r.len())));
        w.x.clear();
        for &i in &w.picks {
            w.x.extend_from_slice(&r.obs[i * d..(i + 1) * d]);
        }
        // The target network's outputs at the picks' next observations: worked out only for
        // the slots it has not given them for yet, in one batch.
        let cache = &mut w.targets;
        cache.fit(r.capacity, n_actions);
        w.x2.clear();
        w.missing.clear();
        for &i in &w.picks {
            if cache.made_by[i] != cache.current {
                cache.made_by[i] = cache.current;
                w.missing.push(i);
                w.x2.extend_from_slice(&r.next[i * d..(i + 1) * d]);
            }
        }
        if !w.missing.is_empty() {
            self.target
                .forward(&w.x2, w.missing.len(), &mut w.target_tape);
            let out = self.target.outputs_of(&w.target_tape);
            for (row, &i) in w.missing.iter().enumerate() {
                cache.values[i * n_actions..(i + 1) * n_actions]
                    .copy_from_slice(&out[row * n_actions..(row + 1) * n_actions]);
            }
        }
        self.online.forward(&w.x, b, &mut w.tape);
        let q = self.online.outputs_of(&w.tape);
        w.d_out.clear();
        w.d_out.resize(b * n_actions, 0.0);
        let gamma = self.params.gamma as f32;
        let mut loss = 0.0f64;
        for (row, &i) in w.picks.iter().enumerate() {
            let best = w.targets.values[i * n_actions..(i + 1) * n_actions]
                .iter()
                .fold(f32::NEG_INFINITY, |m, v| m.max(*v));
            let y = if r.terminated[i] {
                r.rewards[i]
            } else {
                r.rewards[i] + gamma * best
            };
            let a = r.actions[i] as usize;
            let diff = q[row * n_actions + a] - y;
            let (l, g) = match self.params.loss {
                Loss::Huber if diff.abs() > 1.0 => (diff.abs() - 0.5, diff.signum()),
                Loss::Huber => (0.5 * diff * diff, diff),
                Loss::Mse => (diff * diff, 2.0 * diff),
            };
            loss += l as f64;
            w.d_out[row * n_actions + a] = g / b as f32;
        }
        self.online.backward(&mut w.tape, &w.d_out, &mut w.grads);
        if let Some(max) = self.params.max_grad_norm {
            w.grads.clip_norm(max);
        }
        self.adam.step(&mut self.online, &w.grads);
        self.updates += 1;
        loss / b as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    /// The target outputs an update reads from the cache are, bit for bit, those of the
    /// whole minibatch through the target network, while slots are written over and the
    /// target network is copied again.
    #[test]
    fn kept_target_outputs_are_the_full_batch_outputs() {
        let params = DqnParams {
            hidden: vec![16, 16],
            batch: 8,
            replay: 40,
            warmup: 10,
            train_every: 1,
            gradient_steps: 1,
            max_grad_norm: None,
            target_every: 25,
            target_unit: Period::Steps,
            loss: Loss::Huber,
            gamma: 0.99,
        };
        let mut rng = Rng::seed_from_u64(3);
        let mut dqn = Dqn::new(3, 2, params, 1e-3, &mut rng);
        let explore = Explore {
            epsilon: 0.5,
            alpha: 1e-3,
        };
        let (mut kept_rows, mut checked) = (0, 0);
        for t in 0..300 {
            let obs = [rng.random::<f64>(), rng.random::<f64>(), t as f64 * 0.01];
            let next = [rng.random::<f64>(), -rng.random::<f64>(), 0.5];
            let tr = Transition {
                obs: &obs,
                action: t % 2,
                reward: 1.0,
                next: &next,
                terminated: t % 7 == 0,
            };
            dqn.step(&tr, &explore, &mut rng);
            if dqn.updates == 0 {
                continue;
            }
            let w = &dqn.work;
            kept_rows += w.picks.len() - w.missing.len();
            let d = dqn.replay.dims;
            let x2: Vec<f32> = w
                .picks
                .iter()
                .flat_map(|&i| dqn.replay.next[i * d..(i + 1) * d].to_vec())
                .collect();
            let mut tape = Tape::default();
            // The network the update used: copied after it on the copy's steps.
            if !dqn.steps.is_multiple_of(25) {
                dqn.target.forward(&x2, w.picks.len(), &mut tape);
                let full = dqn.target.outputs_of(&tape);
                for (row, &i) in w.picks.iter().enumerate() {
                    let kept = &w.targets.values[i * 2..i * 2 + 2];
                    let whole = &full[row * 2..row * 2 + 2];
                    assert_eq!(
                        kept.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
                        whole.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
                        "step {t}, slot {i}"
                    );
                    checked += 1;
                }
            }
        }
        assert!(kept_rows > 500 && checked > 1000, "{kept_rows} {checked}");
    }
}
