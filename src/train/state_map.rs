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
    /// The map a run uses: its discretiser, or the identity on a tabular environment.
    pub fn for_run(
        config: &crate::config::RunConfig,
        spec: &crate::env::EnvSpec,
    ) -> Result<StateMap, crate::config::ConfigError> {
        Ok(match config.discretizer(spec)? {
            Some(d) => StateMap::Bins(d),
            None => StateMap::Identity {
                n_states: spec.n_states().unwrap_or(1),
            },
        })
    }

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

impl StateMap {
    /// What a saved table of this map must fit, and how its rows are labelled: bin centres
    /// for a discretiser, the state's meaning (Taxi's row, column, passenger, destination)
    /// for a tabular environment.
    pub fn table_context(
        &self,
        spec: &crate::env::EnvSpec,
        label: &str,
    ) -> crate::io::table_file::TableContext {
        use crate::io::table_file::TableContext;
        let (coord_names, coords): (Vec<String>, crate::io::table_file::Coords) =
            match self.discretizer() {
                Some(d) => {
                    let centres: Vec<Vec<f64>> = (0..d.dims()).map(|i| d.centres(i)).collect();
                    let d = d.clone();
                    (
                        spec.obs_names.iter().map(|s| s.to_string()).collect(),
                        Box::new(move |s| {
                            d.unravel(s)
                                .iter()
                                .enumerate()
                                .map(|(i, b)| centres[i][*b])
                                .collect()
                        }),
                    )
                }
                None => {
                    let layout = spec.states;
                    (
                        layout.names().iter().map(|s| s.to_string()).collect(),
                        Box::new(move |s| layout.coords(s).iter().map(|&c| c as f64).collect()),
                    )
                }
            };
        TableContext {
            label: label.to_string(),
            env: spec.id.clone(),
            canonical_env: crate::env::canonical_id(&spec.id)
                .unwrap_or(&spec.id)
                .to_string(),
            kwargs: spec.kwargs.clone(),
            discretize: self.discretizer().map(|d| d.meta().clone()),
            action_names: spec.action_names.iter().map(|s| s.to_string()).collect(),
            state_shape: self.shape(),
            coord_names,
            coords,
        }
    }
}
