//! Environments, re-implemented natively and bit-for-bit against Gymnasium 1.4.0.
//!
//! This module depends on nothing else in the crate: agents, the worker and the screen all talk to
//! an environment through [`Env`], and a viewer draws it from the plain data in [`View`].
//!
//! Each environment is written as raw [`Dynamics`] (what Gymnasium's `env.unwrapped` does) and
//! wrapped in [`GymEnv`], which adds what `gym.make` adds: the time limit, the seeded generator
//! and the last action for text rendering. Keeping the wrapper in one place means the subtle
//! rules (truncation at `count >= limit`, both flags on the same step) are written once.
//!
//! # Provenance
//!
//! | item | value |
//! | --- | --- |
//! | gymnasium | 1.4.0 |
//! | numpy | 2.4.6 |
//! | CPython | 3.11.7 |
//! | C library | glibc 2.36 (Debian 12), x86-64 with AVX2/FMA/AVX-512 |
//! | Rust used for the parity check | rustc 1.95.0, target x86_64-unknown-linux-gnu |
//!
//! Version notes:
//!
//! * In gymnasium 1.4.0 **`Taxi-v3` is deprecated**: `gym.make("Taxi-v3")` raises
//!   `DeprecatedEnv` and points to `Taxi-v4`. The v4 change only fixed the
//!   optional `is_rainy` / `fickle_passenger` variants. The default (dry,
//!   non-fickle) Taxi dynamics are unchanged: the Taxi-v3 transition table of
//!   gymnasium 1.0.0 is identical to the Taxi-v4 table here. So "Taxi-v3" in
//!   older material means the same MDP.
//! * `CliffWalking-v0` is deprecated too. The current id is `CliffWalking-v1`,
//!   which has the same default dynamics (the v1 change added an optional
//!   slippery variant, `CliffWalkingSlippery-v1`).
//! * Every trajectory fixture was also replayed with gymnasium 1.0.0 (ids
//!   Taxi-v3 and CliffWalking-v0 there) and matched bit for bit. There is one
//!   difference in the transition tables. In gymnasium 1.0.0, slippery
//!   FrozenLake gives all three outcomes probability `1/3`
//!   (0.3333333333333333). In 1.4.0 the two lateral outcomes get
//!   0.33333333333333337 (see `frozen_lake`). FrozenLake rewards also became integers in
//!   1.4.0; they were floats in 1.0.0.
//!
//! # Conventions shared by all environments
//!
//! ### 1.1 Episodes, termination and truncation
//!
//! `reset()` returns an initial observation. Each `step(action)` returns
//! `(observation, reward, terminated, truncated)`.
//!
//! * **terminated** is decided by the environment itself (pole fell, goal
//!   reached, ...).
//! * **truncated** comes only from the time-limit wrapper that `gym.make` adds.
//!   It keeps an elapsed-step counter. `reset()` sets it to 0. Every `step()`
//!   first runs the environment step, then increments the counter, and sets
//!   `truncated = true` when `counter >= max_episode_steps`. So the step that
//!   makes the counter equal to the limit is truncated. **Both flags can be true
//!   on the same step**: an episode that terminates exactly on the last allowed
//!   step reports terminated and truncated together.
//! * Neither flag stops you from calling `step()` again. Gymnasium leaves that
//!   undefined, and none of the fixtures step past a terminal or truncated step.
//!
//! | env id | max_episode_steps | reward threshold (informational) |
//! | --- | --- | --- |
//! | CartPole-v1 | 500 | 475 |
//! | CartPole-v0 | 200 | 195 |
//! | MountainCar-v0 | 200 | -110 |
//! | Acrobot-v1 | 500 | -100 |
//! | Taxi-v4 | 200 | 8 |
//! | FrozenLake-v1 (4x4 map by default) | 100 | 0.70 |
//! | FrozenLake8x8-v1 (8x8 map) | 200 | 0.85 |
//! | CliffWalking-v1 | **none** (no time limit, never truncated) | — |
//!
//! The limit belongs to the *env id*, not to the map. `FrozenLake-v1` with
//! `map_name="8x8"` still truncates at 100.
//!
//! ### 1.2 Floating point
//!
//! * All continuous dynamics are computed in IEEE-754 binary64 (`f64`). Each
//!   arithmetic operation is rounded on its own: no fused multiply-add, and no
//!   reassociation. Evaluate expressions **exactly in the order written below**.
//!   Parentheses are explicit wherever order matters. Otherwise evaluation is
//!   left to right, as in Python: `a * b * c` means `(a * b) * c` and
//!   `a - b + c` means `(a - b) + c`. Rust never contracts `a*b+c` into an FMA
//!   on its own, so plain Rust arithmetic is fine. Do not use `mul_add`.
//! * Observations of the continuous envs are `float32`. Each component is the
//!   internal f64 value rounded to nearest-even, which is Rust's `x as f32`. The
//!   **internal state stays f64** and is never rounded to f32 by a step.
//!   Termination is decided on the f64 state. The agent sees the f32
//!   observation.
//! * Transcendental functions must be the C library's (glibc) `sin`, `cos` and
//!   `pow`; see the gotchas below. Rust's `f64::sin` / `f64::cos` / `f64::powf` call glibc on
//!   `x86_64-unknown-linux-gnu`. The caveat is that LLVM turns `powf(2.0)` with
//!   a literal exponent into `x*x`; see the gotchas below. The pure-Rust `libm` crate gives
//!   different last bits and fails the fixtures.
//! * Comparisons (`<`, `>`, `>=`, `==`) are plain f64 comparisons against the
//!   constants given.
//!
//! ### 1.3 Randomness
//!
//! Gymnasium draws from numpy's PCG64 `Generator` (`env.np_random`), seeded by
//! `reset(seed=...)`. rltui cannot and need not reproduce that stream. The
//! fixtures therefore set the start state explicitly (see `tests/fixtures/gymnasium/README.md`). The reset
//! distributions are stated per environment so that a Rust implementation draws
//! from the same distributions with its own RNG. Where Gymnasium samples from a
//! discrete distribution (toy-text reset, slippery transitions), it uses
//! *inverse CDF over the listed order*. It draws `u` uniform in [0, 1) and picks
//! the first index `i` with `cumsum(p)[i] > u`. Keep the outcome order of Taxi, FrozenLake and CliffWalking
//! if you want the same semantics.
//!
//! ---
//!
//! # Gotchas for bit-exact reproduction
//!
//! 1. **Which sin/cos/pow.** CartPole uses numpy's `np.sin`/`np.cos`, Acrobot
//!    uses numpy's `cos`/`sin`, and MountainCar uses Python's `math.cos`. On the
//!    reference machine numpy's float64 sin/cos gave exactly glibc's results
//!    (0 differences in 2·10⁶ array values and 10⁵ scalar calls; the generator
//!    re-checks this at start-up). Rust's `f64::sin`/`cos` also matched Python's
//!    `math` module exactly (0 differences in 2·10⁵ arguments). So all three
//!    envs match with plain `f64::sin`/`cos`. The pure-Rust **`libm` crate does
//!    not match**: about 3 % of its sin/cos results differ in the last bit, and
//!    with it 7 of 21 MountainCar, 20 of 20 Acrobot and 1 of 20 CartPole public
//!    fixtures failed. glibc picks FMA-optimised variants of these functions at
//!    run time on CPUs with FMA, and the fixtures were made on such a CPU.
//!    Bit-exactness on a very different platform (another libc, macOS, Windows,
//!    a CPU without FMA) is therefore not guaranteed; the project's Linux
//!    machines are the reference.
//! 2. **Acrobot squares go through `pow`.** `ω1²`, `ω2²` and `d2²` must be
//!    `pow(x, 2.0)` from the C library. `x*x`, `x.powi(2)`, and even
//!    `x.powf(2.0)` with a literal 2.0 each failed 5 of 20 public Acrobot
//!    fixtures. LLVM rewrites `pow(x, 2.0)` into `x*x`. A form that works:
//!    `x.powf(std::hint::black_box(2.0))`. CartPole's squares, in contrast, are
//!    exact products (`np.square`).
//! 3. **Constants that are computed, not literal.** The CartPole angle
//!    threshold is `((12·2)·π)/360` = 0.20943951023931953, not `to_radians(12)`.
//!    The Acrobot gravity factor is `1.5*9.8` = 14.700000000000001, not 14.7.
//!    CartPole's 4/3 is computed by division. The Acrobot RK4 weight is
//!    `0.2/6.0`.
//! 4. **JSON parsing.** serde_json without `float_roundtrip` misparsed about
//!    10–12 % of the f64 state values by one ulp (for example 1,130 of 9,708 in
//!    the CartPole-v1 file). Enable the feature, or the fixtures will look wrong
//!    when the implementation is right. For writing, Rust's `{}` / `{:?}`
//!    formatting of f64 and serde_json's ryu output both round-trip.
//! 5. **f32 observations, f64 state.** Never feed the f32 observation back into
//!    the dynamics. Termination tests use the f64 state. The observation is a
//!    per-component round-to-nearest cast.
//! 6. **MountainCar**: add the combined increment once; clip velocity before
//!    moving; the wall rule uses `==` on the clipped position; there is no
//!    right-wall velocity reset; the goal needs `v >= 0`.
//! 7. **Acrobot**: wrap/bound only after the whole RK4 step; `cos(θ − π/2)`
//!    rather than `sin θ`; `wrap` is a loop, not `rem_euclid`; a value exactly
//!    equal to ±π is kept; reset states are f32-rounded.
//! 8. **Time limit**: count steps from reset, truncate when count ≥ limit, and
//!    allow terminated and truncated together. CliffWalking has no limit.
//!    FrozenLake's limit depends on the env id (100 for `FrozenLake-v1`, 200
//!    for `FrozenLake8x8-v1`).
//! 9. **Signed zero.** IEEE semantics carry `-0.0` through. For example, a
//!    CartPole state that starts at `x = -0.0, x_dot = -0.0` stays at
//!    `x = -0.0` after a step. Ordinary Rust arithmetic preserves this; do not
//!    normalise zeros.
//! 10. **Toy-text details.** FrozenLake slippery lateral probability
//!     0.33333333333333337 (not 1/3); G/H self-loops pay 0; duplicate outcomes
//!     are kept separate. In CliffWalking the cliff resets to 36 without
//!     terminating and the goal is not absorbing. Taxi: dropping the passenger
//!     at a wrong landmark is legal (−1); a pickup while carrying is −10. The
//!     action orders differ between envs (FrozenLake: L, D, R, U; CliffWalking:
//!     U, R, D, L; Taxi: S, N, E, W, pickup, dropoff).

mod ansi;
mod describe;
mod error;
mod gym_env;
mod model;
mod registry;
mod spaces;
mod spec;
mod tabular;
mod view;

pub use blackjack::figure_5_2_sticks;
pub use describe::spaces_table;
pub use error::EnvError;
pub use frozen_lake::{MAP_4X4, MAP_8X8};
pub use gym_env::GymEnv;
pub use model::{Outcome, TabularModel};
pub use registry::{
    EnvVisitor, Kwargs, Registered, canonical_id, closest, did_you_mean, known_ids, make, make_with,
};
pub use spaces::{BoxObs, MAX_OBS_DIM, Obs, Space};
pub use spec::{EnvSpec, StateLayout, SuccessRule};
pub use tabular::{Tabular, TabularWorld};
pub use taxi::TaxiWorld;
pub use view::{GridView, TaxiView, View};

/// The environment families: each line is a family, its module (declared here: the file
/// `src/env/<module>.rs`, whose doc is the env's spec) and the type whose `make` builds it
/// from a registry row. The ids of each family are rows in `registry.rs`.
macro_rules! families {
    ($($family:ident => $module:ident :: $ty:ident,)*) => {
        $(mod $module;)*
        $(pub use $module::$ty;)*

        /// The environment families, after aliases are resolved.
        #[derive(Clone, Copy, Debug, PartialEq, Eq)]
        pub enum EnvId {
            $($family,)*
        }

        /// Makes an environment of `family` and hands it, with its concrete type, to
        /// `visitor`.
        fn make_family<V: EnvVisitor>(
            family: EnvId,
            reg: &Registered,
            kwargs: &Kwargs,
            visitor: V,
        ) -> Result<V::Output, EnvError> {
            Ok(match family {
                $(EnvId::$family => visitor.visit($ty::make(reg, kwargs)?),)*
            })
        }
    };
}

families! {
    CartPole => cartpole::CartPole,
    MountainCar => mountain_car::MountainCar,
    Acrobot => acrobot::Acrobot,
    Taxi => taxi::Taxi,
    FrozenLake => frozen_lake::FrozenLake,
    CliffWalking => cliff_walking::CliffWalking,
    Blackjack => blackjack::Blackjack,
    Maze => maze::Maze,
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
    /// The size of the action space, `Discrete(ACTIONS)`: fixed for each environment class,
    /// as in Gymnasium, so a training loop compiled for the type can treat a Q-table row as
    /// an array of this many values.
    const ACTIONS: usize;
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
    /// The number of actions when the type fixes it (every environment class does; a boxed
    /// one does not say): what a training loop compiled for the type can rely on.
    fn fixed_actions() -> Option<usize>
    where
        Self: Sized,
    {
        None
    }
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
