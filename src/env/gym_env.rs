//! What `gym.make` wraps around raw dynamics: the time limit, the seeded generator and the
//! last action (for the text frame).

use rand::SeedableRng;

use super::{Dynamics, Env, EnvError, EnvSpec, EnvState, Obs, Rng, Step, TabularModel, View};

const NO_ACTION: u32 = u32::MAX;

fn limit_of(max_episode_steps: Option<u32>) -> u64 {
    max_episode_steps.map_or(u64::MAX, u64::from)
}

/// An environment with Gymnasium's `TimeLimit` semantics: the counter starts at 0 on reset,
/// every step increments it after the dynamics ran, and `truncated` is `counter >= limit`, so an
/// episode can end terminated and truncated on the same step.
///
/// A new environment is already reset with seed 0, so it can be stepped at once and two fresh
/// environments behave identically.
pub struct GymEnv<D> {
    dynamics: D,
    spec: EnvSpec,
    n_actions: usize,
    rng: Rng,
    /// Steps since reset; u64 so it never wraps, even without a limit.
    elapsed: u64,
    /// The limit, `u64::MAX` for none: one comparison per step and no branch on `Option`.
    limit: u64,
    /// The last action, `NO_ACTION` after a reset (kept plain for the same reason).
    last_action: u32,
}

impl<D: Dynamics> GymEnv<D> {
    /// # Panics
    /// If the spec's action space is not the type's `Discrete(D::ACTIONS)` (a programming
    /// error in the environment's `make`).
    pub fn new(dynamics: D, spec: EnvSpec) -> Self {
        assert_eq!(
            spec.n_actions(),
            D::ACTIONS,
            "{}: the spec's actions and the type's differ",
            spec.id
        );
        let mut env = GymEnv {
            n_actions: spec.n_actions(),
            limit: limit_of(spec.max_episode_steps),
            dynamics,
            spec,
            rng: Rng::seed_from_u64(0),
            elapsed: 0,
            last_action: NO_ACTION,
        };
        env.reset(Some(0));
        env
    }

    /// The raw dynamics, for callers that know the concrete environment.
    pub fn dynamics(&self) -> &D {
        &self.dynamics
    }
}

impl<D: Dynamics> Env for GymEnv<D> {
    fn spec(&self) -> &EnvSpec {
        &self.spec
    }

    fn reset(&mut self, seed: Option<u64>) -> Obs {
        if let Some(seed) = seed {
            self.rng = Rng::seed_from_u64(seed);
        }
        self.elapsed = 0;
        self.last_action = NO_ACTION;
        self.dynamics.reset(&mut self.rng)
    }

    #[inline(always)]
    fn step(&mut self, action: usize) -> Step {
        assert!(
            action < self.n_actions,
            "action {action} out of range for {} ({} actions)",
            self.spec.id,
            self.n_actions
        );
        let (obs, reward, terminated) = self.dynamics.step(action, &mut self.rng);
        self.elapsed += 1;
        let truncated = self.elapsed >= self.limit;
        self.last_action = action as u32;
        Step {
            obs,
            reward,
            terminated,
            truncated,
        }
    }

    fn fixed_actions() -> Option<usize> {
        Some(D::ACTIONS)
    }

    fn state(&self) -> EnvState {
        self.dynamics.state()
    }

    fn set_state(&mut self, state: &EnvState) -> Result<Obs, EnvError> {
        let obs = self.dynamics.set_state(state)?;
        self.elapsed = 0;
        self.last_action = NO_ACTION;
        Ok(obs)
    }

    fn elapsed_steps(&self) -> u64 {
        self.elapsed
    }

    fn rng_state(&self) -> Rng {
        self.rng.clone()
    }

    fn set_rng_state(&mut self, rng: Rng) {
        self.rng = rng;
    }

    fn set_elapsed_steps(&mut self, steps: u64) {
        self.elapsed = steps;
    }

    fn set_max_episode_steps(&mut self, limit: Option<u32>) {
        self.limit = limit_of(limit);
        self.spec.max_episode_steps = limit;
    }

    fn view(&self) -> View {
        self.dynamics.view()
    }

    fn model(&self) -> Option<&TabularModel> {
        self.dynamics.model()
    }

    fn render_ansi(&self) -> Option<String> {
        let last = (self.last_action != NO_ACTION).then_some(self.last_action as usize);
        self.dynamics.render_ansi(last)
    }

    fn action_mask(&self) -> Option<Vec<bool>> {
        self.dynamics.action_mask()
    }
}
