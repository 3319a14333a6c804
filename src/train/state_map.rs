//! Observation to table row: the identity for tabular environments, the discretiser for
//! continuous ones.

use crate::discretize::Discretizer;
use crate::env::Obs;

// The discretiser's padded form is the observation's own storage.
const _: () = assert!(crate::discretize::MAX_DIMS == crate::env::MAX_OBS_DIM);

#[derive(Clone, Debug, PartialEq)]
pub enum StateMap {
    Identity { n_states: usize },
    Bins(Discretizer),
}

impl StateMap {
    #[inline(always)]
    pub fn index(&self, obs: &Obs) -> usize {
        match (self, obs) {
            (_, Obs::Discrete(s)) => *s,
            (StateMap::Bins(d), Obs::Box(b)) => d.index_padded(b.padded()),
            (StateMap::Identity { .. }, Obs::Box(_)) => 0,
        }
    }

    pub fn n_states(&self) -> usize {
        match self {
            StateMap::Identity { n_states } => *n_states,
            StateMap::Bins(d) => d.n_states(),
        }
    }

    /// The Q-table's shape without the action axis: bins per dimension, or `[states]`.
    pub fn shape(&self) -> Vec<usize> {
        match self {
            StateMap::Identity { n_states } => vec![*n_states],
            StateMap::Bins(d) => d.shape(),
        }
    }

    pub fn discretizer(&self) -> Option<&Discretizer> {
        match self {
            StateMap::Bins(d) => Some(d),
            StateMap::Identity { .. } => None,
        }
    }
}
