//! `agent.q_init`: what a learned Q-table starts at. A number fills every entry with it (0,
//! the default, or an optimistic constant); `{ kind = "uniform", low, high }` draws each entry
//! from uniform(low, high) with the run's seed, as the tutorials two reports build on do
//! (Sentdex's MountainCar starts uniform(-2, 0), Genevieve Hayes's uniform(-1, 1)).

use rand::{RngExt, SeedableRng};
use serde::{Deserialize, Serialize};

use crate::agent::QTable;

/// Salt of the generator the uniform draws come from: its own stream, so starting at random
/// values changes nothing else a seed draws (exploration, the environment).
const Q_INIT_SALT: u64 = 0x5149_4e49_5451_4e49;

#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum QInit {
    /// Every entry the same number.
    Constant(f64),
    /// Each entry drawn from uniform(low, high).
    Uniform(UniformInit),
}

#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UniformInit {
    pub kind: UniformKind,
    pub low: f64,
    pub high: f64,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum UniformKind {
    Uniform,
}

impl Default for QInit {
    fn default() -> Self {
        QInit::Constant(0.0)
    }
}

impl QInit {
    pub fn uniform(low: f64, high: f64) -> QInit {
        QInit::Uniform(UniformInit {
            kind: UniformKind::Uniform,
            low,
            high,
        })
    }

    /// The value every entry starts at, when they all start at one (what the heatmap calls
    /// unvisited).
    pub fn constant(&self) -> Option<f64> {
        match self {
            QInit::Constant(v) => Some(*v),
            QInit::Uniform(_) => None,
        }
    }

    /// The starting table of a run with seed `seed`.
    pub fn table(&self, n_states: usize, n_actions: usize, seed: u64) -> QTable {
        match self {
            QInit::Constant(v) => QTable::new(n_states, n_actions, *v),
            QInit::Uniform(u) => {
                let mut rng = crate::env::Rng::seed_from_u64(seed ^ Q_INIT_SALT);
                let values = (0..n_states * n_actions)
                    .map(|_| rng.random_range(u.low..u.high))
                    .collect();
                QTable::from_values(n_states, n_actions, values)
                    .expect("the values are n_states x n_actions")
            }
        }
    }

    /// Why the setting cannot be used, if it cannot.
    pub fn problem(&self) -> Option<String> {
        match self {
            QInit::Constant(v) if !v.is_finite() => {
                Some("`agent.q_init` must be a finite number".into())
            }
            QInit::Uniform(u) if !(u.low.is_finite() && u.high.is_finite() && u.low < u.high) => {
                Some(format!(
                    "`agent.q_init` draws from uniform(low, high) and needs finite low < high, \
                     got low {} and high {}; such as {{ kind = \"uniform\", low = -2.0, high = 0.0 }}",
                    u.low, u.high
                ))
            }
            _ => None,
        }
    }
}

/// Shown beside the other settings: `0`, `uniform(-2, 0)`.
impl std::fmt::Display for QInit {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            QInit::Constant(v) => write!(f, "{v}"),
            QInit::Uniform(u) => write!(f, "uniform({}, {})", u.low, u.high),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_uniform_start_is_drawn_in_its_range_the_same_for_a_seed() {
        let init = QInit::uniform(-2.0, 0.0);
        let a = init.table(50, 3, 7);
        assert!(a.values().iter().all(|v| (-2.0..0.0).contains(v)));
        assert_eq!(a, init.table(50, 3, 7));
        assert_ne!(a, init.table(50, 3, 8));
        let mean = a.values().iter().sum::<f64>() / 150.0;
        assert!((mean + 1.0).abs() < 0.2, "mean {mean}");
    }

    #[test]
    fn a_number_fills_every_entry() {
        let t = QInit::Constant(1.5).table(4, 2, 0);
        assert!(t.values().iter().all(|v| *v == 1.5));
        assert_eq!(QInit::Constant(1.5).constant(), Some(1.5));
        assert_eq!(QInit::uniform(-1.0, 1.0).constant(), None);
        assert!(QInit::uniform(1.0, 1.0).problem().is_some());
    }
}
