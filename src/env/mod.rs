//! Environments, re-implemented natively and bit-for-bit against Gymnasium 1.4.0.
//!
//! This module depends on nothing else in the crate: agents, the worker and the screen all talk to
//! an environment through [`Env`], and a viewer draws it from the plain data in [`View`].
//!
//! Each environment is written as raw [`Dynamics`] (what Gymnasium's `env.unwrapped` does) and
//! wrapped in [`GymEnv`], which adds what `gym.make` adds: the time limit, the seeded generator
//! and the last action for text rendering. Keeping the wrapper in one place means the subtle
//! rules (truncation at `count >= limit`, both flags on the same step) are written once.

mod acrobot;
mod ansi;
mod cartpole;
mod cliff_walking;
mod error;
mod frozen_lake;
mod gym_env;
mod maze;
mod model;
mod mountain_car;
mod registry;
mod spaces;
mod spec;
mod tabular;
mod taxi;
mod view;

pub use acrobot::Acrobot;
pub use cartpole::CartPole;
pub use cliff_walking::CliffWalking;
pub use error::EnvError;
pub use frozen_lake::{FrozenLake, MAP_4X4, MAP_8X8};
pub use gym_env::GymEnv;
pub use maze::Maze;
pub use model::{Outcome, TabularModel};
pub use mountain_car::MountainCar;
pub use registry::{
    EnvId, EnvVisitor, Kwargs, canonical_id, closest, did_you_mean, known_ids, make, make_with,
};
pub use spaces::{BoxObs, MAX_OBS_DIM, Obs, Space};
pub use spec::{EnvSpec, StateLayout, SuccessRule};
pub use tabular::{Tabular, TabularWorld};
pub use taxi::{Taxi, TaxiWorld};
pub use view::{GridView, TaxiView, View};

/// The state index of a grid cell, for drawing a table on the map: FrozenLake and CliffWalking
/// number cells row by row; the Maze adds a flag set (`a`, 0..7); Taxi a passenger location
/// (`a`, 0..4, 4 = aboard) and a destination (`b`, 0..3). `None` for a wall or another env.
pub fn grid_state(view: &View, row: usize, col: usize, a: usize, b: usize) -> Option<usize> {
    match view {
        View::Taxi(_) => Some(taxi::encode(row, col, a % 5, b % 4)),
        View::Grid(g) if g.tiles.contains(&b'W') => maze::state_of((row, col), a),
        View::Grid(g) => Some(row * g.cols + col),
        _ => None,
    }
}

/// The one random generator type of a run: fast, `Clone`, serialisable for checkpoints, and
/// seeded identically on every platform.
pub type Rng = rand::rngs::Xoshiro256PlusPlus;

/// What one `step` returns, in Gymnasium's order. `terminated` comes from the environment,
/// `truncated` only from the time limit; learners bootstrap past the second but not the first.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Step {
    pub obs: Obs,
    pub reward: f64,
    pub terminated: bool,
    pub truncated: bool,
}

impl Step {
    /// Whether the episode is over for either reason, i.e. the caller should reset.
    #[inline]
    pub fn done(&self) -> bool {
        self.terminated || self.truncated
    }
}

/// The full internal state of an environment: f64 for the classic-control envs (never rounded
/// to the f32 the agent sees), an index for the tabular ones. Used to start from a given state
/// (fixtures, replays, the TUI's animation) and to inspect one.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum EnvState {
    Discrete(usize),
    Continuous(Vec<f64>),
}

/// The raw dynamics of one environment, without time limit: Gymnasium's `env.unwrapped`.
///
/// The generator is passed in rather than owned so that [`GymEnv`] can keep the one generator
/// of the run and reseed it on `reset(Some(seed))` as Gymnasium does.
pub trait Dynamics: Send {
    /// Draws a start state from the environment's reset distribution.
    fn reset(&mut self, rng: &mut Rng) -> Obs;
    /// Advances one step; returns observation, reward and `terminated`.
    fn step(&mut self, action: usize, rng: &mut Rng) -> (Obs, f64, bool);
    fn state(&self) -> EnvState;
    /// Puts the environment in `state` and returns its observation.
    fn set_state(&mut self, state: &EnvState) -> Result<Obs, EnvError>;
    fn view(&self) -> View;
    /// The full transition model, for the tabular environments.
    fn model(&self) -> Option<&TabularModel> {
        None
    }
    /// A Gymnasium-style ANSI text frame, for the grid worlds.
    fn render_ansi(&self, _last_action: Option<usize>) -> Option<String> {
        None
    }
    /// Which actions do something in the current state (Taxi's `info["action_mask"]`).
    fn action_mask(&self) -> Option<Vec<bool>> {
        None
    }
}

/// An environment as agents and the worker see it: Gymnasium's API after `gym.make`.
pub trait Env: Send {
    fn spec(&self) -> &EnvSpec;
    /// Starts an episode. `Some(seed)` reseeds the environment's generator first, `None` goes on
    /// with the current stream, exactly as Gymnasium's `reset(seed=...)`.
    fn reset(&mut self, seed: Option<u64>) -> Obs;
    /// One step, with the time limit applied. `action` must be below `spec().n_actions()`:
    /// an out-of-range action is a programming error in the caller and panics with its value.
    fn step(&mut self, action: usize) -> Step;
    fn state(&self) -> EnvState;
    /// Starts an episode from a given internal state: resets the step counter, then sets the
    /// state, as a fixture replay does after `reset()`.
    fn set_state(&mut self, state: &EnvState) -> Result<Obs, EnvError>;
    /// Steps taken since the last reset (the time-limit wrapper's counter).
    fn elapsed_steps(&self) -> u64;
    /// Changes the time limit (`None` removes it), like `gym.make(..., max_episode_steps=N)`.
    fn set_max_episode_steps(&mut self, limit: Option<u32>);
    fn view(&self) -> View;
    fn model(&self) -> Option<&TabularModel>;
    fn render_ansi(&self) -> Option<String>;
    fn action_mask(&self) -> Option<Vec<bool>>;
    /// The environment's own random generator (resets, slips), for checkpoints: a resumed
    /// run draws what the uninterrupted one would have.
    fn rng_state(&self) -> Rng;
    fn set_rng_state(&mut self, rng: Rng);
    /// Restores the time-limit counter of an episode in progress (after `set_state`, which
    /// starts it at 0).
    fn set_elapsed_steps(&mut self, steps: u64);
}

impl<E: Env + ?Sized> Env for Box<E> {
    fn spec(&self) -> &EnvSpec {
        (**self).spec()
    }
    fn reset(&mut self, seed: Option<u64>) -> Obs {
        (**self).reset(seed)
    }
    #[inline]
    fn step(&mut self, action: usize) -> Step {
        (**self).step(action)
    }
    fn state(&self) -> EnvState {
        (**self).state()
    }
    fn set_state(&mut self, state: &EnvState) -> Result<Obs, EnvError> {
        (**self).set_state(state)
    }
    fn elapsed_steps(&self) -> u64 {
        (**self).elapsed_steps()
    }
    fn set_max_episode_steps(&mut self, limit: Option<u32>) {
        (**self).set_max_episode_steps(limit)
    }
    fn view(&self) -> View {
        (**self).view()
    }
    fn model(&self) -> Option<&TabularModel> {
        (**self).model()
    }
    fn render_ansi(&self) -> Option<String> {
        (**self).render_ansi()
    }
    fn action_mask(&self) -> Option<Vec<bool>> {
        (**self).action_mask()
    }
    fn rng_state(&self) -> Rng {
        (**self).rng_state()
    }
    fn set_rng_state(&mut self, rng: Rng) {
        (**self).set_rng_state(rng)
    }
    fn set_elapsed_steps(&mut self, steps: u64) {
        (**self).set_elapsed_steps(steps)
    }
}
