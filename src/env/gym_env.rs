//! What `gym.make` wraps around raw dynamics: the time limit, the seeded generator and the
//! last action (for the text frame).

use rand::SeedableRng;

use super::{Dynamics, Env, EnvError, EnvSpec, EnvState, Obs, Rng, Step, TabularModel, View};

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
    elapsed: u32,
    limit: Option<u32>,
    last_action: Option<usize>,
}

impl<D: Dynamics> GymEnv<D> {
    pub fn new(dynamics: D, spec: EnvSpec) -> Self {
        let mut env = GymEnv {
            n_actions: spec.n_actions(),
            limit: spec.max_episode_steps,
            dynamics,
            spec,
            rng: Rng::seed_from_u64(0),
            elapsed: 0,
            last_action: None,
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
        self.last_action = None;
        self.dynamics.reset(&mut self.rng)
    }

    #[inline]
    fn step(&mut self, action: usize) -> Step {
        assert!(
            action < self.n_actions,
            "action {action} out of range for {} ({} actions)",
            self.spec.id,
            self.n_actions
        );
        let (obs, reward, terminated) = self.dynamics.step(action, &mut self.rng);
        self.elapsed = self.elapsed.saturating_add(1);
        let truncated = match self.limit {
            Some(limit) => self.elapsed >= limit,
            None => false,
        };
        self.last_action = Some(action);
        Step {
            obs,
            reward,
            terminated,
            truncated,
        }
    }

    fn state(&self) -> EnvState {
        self.dynamics.state()
    }

    fn set_state(&mut self, state: &EnvState) -> Result<Obs, EnvError> {
        let obs = self.dynamics.set_state(state)?;
        self.elapsed = 0;
        self.last_action = None;
        Ok(obs)
    }

    fn elapsed_steps(&self) -> u32 {
        self.elapsed
    }

    fn set_max_episode_steps(&mut self, limit: Option<u32>) {
        self.limit = limit;
        self.spec.max_episode_steps = limit;
    }

    fn view(&self) -> View {
        self.dynamics.view()
    }

    fn model(&self) -> Option<&TabularModel> {
        self.dynamics.model()
    }

    fn render_ansi(&self) -> Option<String> {
        self.dynamics.render_ansi(self.last_action)
    }

    fn action_mask(&self) -> Option<Vec<bool>> {
        self.dynamics.action_mask()
    }
}
