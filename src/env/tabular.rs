//! The one stepping rule of every tabular environment: look the state and action up in `P` and
//! draw an outcome. Each grid world only adds how it is drawn.

use std::sync::Arc;

use super::error::expect_discrete;
use super::{Dynamics, EnvError, EnvState, Obs, Rng, TabularModel, View};

/// What distinguishes one tabular environment from another once its table is built.
pub trait TabularWorld: Send + Sync {
    /// Name used in error messages.
    const NAME: &'static str;
    /// The size of its action space ([`Dynamics::ACTIONS`]).
    const ACTIONS: usize;
    fn view(&self, s: usize) -> View;
    fn render_ansi(&self, s: usize, last_action: Option<usize>) -> String;
    fn action_mask(&self, _s: usize) -> Option<Vec<bool>> {
        None
    }
}

/// A tabular environment: its world, its table (shared, since sweeps make many copies) and the
/// current state.
pub struct Tabular<W> {
    world: W,
    model: Arc<TabularModel>,
    s: usize,
    /// `model.row(s)`, kept so a step needs no multiplication on its critical path.
    row: usize,
}

impl<W: TabularWorld> Tabular<W> {
    pub fn new(world: W, model: TabularModel) -> Self {
        Tabular {
            world,
            model: Arc::new(model),
            s: 0,
            row: 0,
        }
    }

    pub fn world(&self) -> &W {
        &self.world
    }

    /// The current state index.
    pub fn s(&self) -> usize {
        self.s
    }
}

impl<W: TabularWorld> Dynamics for Tabular<W> {
    const ACTIONS: usize = W::ACTIONS;

    fn reset(&mut self, rng: &mut Rng) -> Obs {
        self.s = self.model.sample_initial(rng);
        self.row = self.model.row(self.s);
        Obs::Discrete(self.s)
    }

    #[inline(always)]
    fn step(&mut self, action: usize, rng: &mut Rng) -> (Obs, f64, bool) {
        let (o, row) = self.model.sample_row(self.row, action, rng);
        self.s = o.next;
        self.row = row;
        (Obs::Discrete(o.next), o.reward, o.terminated)
    }

    fn state(&self) -> EnvState {
        EnvState::Discrete(self.s)
    }

    fn set_state(&mut self, state: &EnvState) -> Result<Obs, EnvError> {
        self.s = expect_discrete(W::NAME, state, self.model.n_states())?;
        self.row = self.model.row(self.s);
        Ok(Obs::Discrete(self.s))
    }

    fn view(&self) -> View {
        self.world.view(self.s)
    }

    fn model(&self) -> Option<&TabularModel> {
        Some(&self.model)
    }

    fn render_ansi(&self, last_action: Option<usize>) -> Option<String> {
        Some(self.world.render_ansi(self.s, last_action))
    }

    fn action_mask(&self) -> Option<Vec<bool>> {
        self.world.action_mask(self.s)
    }
}
