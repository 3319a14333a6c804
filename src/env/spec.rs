//! The declarative description of an environment, beside its dynamics (as envpool does): preset
//! validation, heatmap axes and screen labels all read it instead of asking the dynamics.

use super::registry::Kwargs;
use super::spaces::Space;

#[derive(Clone, Debug, PartialEq)]
pub struct EnvSpec {
    /// The id the environment was made with (an alias such as `Taxi-v3` is kept as given).
    pub id: String,
    /// The constructor arguments in force, defaults filled in.
    pub kwargs: Kwargs,
    pub observation_space: Space,
    /// Always `Discrete(n)` for the environments here.
    pub action_space: Space,
    /// One short name per action, in action order (`left`, `down`, ...).
    pub action_names: Vec<&'static str>,
    /// One name per observation component (`x`, `x_dot`, ...); `state` for tabular envs.
    pub obs_names: Vec<&'static str>,
    /// The time limit of the env id; `None` for CliffWalking, which has none.
    pub max_episode_steps: Option<u32>,
    /// Gymnasium's "solved" threshold, informational.
    pub reward_threshold: Option<f64>,
    /// What counts as a successful episode when evaluating.
    pub success: SuccessRule,
    /// A reward that marks a penalised action (Taxi's illegal pickup or drop-off, -10), which
    /// evaluation counts per episode.
    pub penalty_reward: Option<f64>,
    /// What a tabular state index stands for (exported tables name each row by it).
    pub states: StateLayout,
}

/// The meaning of a tabular environment's state index, as Gymnasium (or the course, for the
/// Maze) numbers it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StateLayout {
    /// Continuous observations: no state index.
    None,
    /// `row * ncol + col` (FrozenLake, CliffWalking).
    Grid { ncol: usize },
    /// `((row * 5 + col) * 5 + passenger) * 4 + destination`.
    Taxi,
    /// `8 * position + flag index`, positions numbered column by column (see the Maze module, `env::maze`).
    Maze,
    /// `(player_sum * 11 + dealer_card) * 2 + usable_ace` (see `env::blackjack`).
    Blackjack,
}

impl StateLayout {
    /// Names of a state's coordinates.
    pub fn names(&self) -> &'static [&'static str] {
        match self {
            StateLayout::None => &[],
            StateLayout::Grid { .. } => &["row", "col"],
            StateLayout::Taxi => &["taxi_row", "taxi_col", "passenger", "destination"],
            StateLayout::Maze => &["row", "col", "flags"],
            StateLayout::Blackjack => &["player_sum", "dealer_card", "usable_ace"],
        }
    }

    /// The state index of a map cell, for drawing a table on the map: FrozenLake and
    /// CliffWalking number cells row by row; the Maze adds a flag set (`a`, 0..7); Taxi a
    /// passenger location (`a`, 0..4, 4 = aboard) and a destination (`b`, 0..3). `None` for a
    /// wall, or a layout that is no map.
    pub fn state_at(&self, row: usize, col: usize, a: usize, b: usize) -> Option<usize> {
        match *self {
            StateLayout::Taxi => Some(super::taxi::encode(row, col, a % 5, b % 4)),
            StateLayout::Maze => super::maze::state_of((row, col), a),
            StateLayout::Grid { ncol } => Some(row * ncol + col),
            StateLayout::None | StateLayout::Blackjack => None,
        }
    }

    /// The coordinates of state `s`, in the order of [`Self::names`].
    pub fn coords(&self, s: usize) -> Vec<usize> {
        match *self {
            StateLayout::None => Vec::new(),
            StateLayout::Grid { ncol } => vec![s / ncol.max(1), s % ncol.max(1)],
            StateLayout::Taxi => {
                let (r, c, p, d) = super::taxi::decode(s);
                vec![r, c, p, d]
            }
            StateLayout::Maze => {
                let ((r, c), _) = super::maze::decode(s);
                vec![r, c, s % 8]
            }
            StateLayout::Blackjack => {
                let (sum, dealer, ace) = super::blackjack::decode(s);
                vec![sum, dealer, usize::from(ace)]
            }
        }
    }
}

/// How an evaluation decides that an episode succeeded.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SuccessRule {
    /// The episode terminated: the goal was reached (MountainCar, Acrobot, Taxi, Maze,
    /// CliffWalking).
    Terminated,
    /// The episode terminated with a positive last reward (FrozenLake: the goal, not a hole).
    TerminatedWithReward,
    /// The episode lasted until the time limit without terminating (CartPole).
    Survived,
}

impl SuccessRule {
    /// Whether an episode whose last step was `step` succeeded.
    #[inline]
    pub fn judge(self, step: &super::Step) -> bool {
        match self {
            SuccessRule::Terminated => step.terminated,
            SuccessRule::TerminatedWithReward => step.terminated && step.reward > 0.0,
            SuccessRule::Survived => step.truncated && !step.terminated,
        }
    }
}

impl EnvSpec {
    pub fn n_actions(&self) -> usize {
        self.action_space.n().unwrap_or(0)
    }

    /// Number of states of a tabular environment, `None` for a continuous one.
    pub fn n_states(&self) -> Option<usize> {
        self.observation_space.n()
    }

    /// Whether observations are state indices (Q-tables index them directly).
    pub fn is_tabular(&self) -> bool {
        matches!(self.observation_space, Space::Discrete(_))
    }
}
