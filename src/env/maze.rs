//! The 4x5 flag maze of Cornell Tech ECE 5242's project 4 (ENVIRONMENTS.md §10). Its state
//! numbering is the course's, so a 112 x 4 Q-table lines up with the students' `.npy` files.

use super::ansi::{Color, colorize};
use super::registry::{KwargReader, Kwargs};
use super::tabular::{Tabular, TabularWorld};
use super::{EnvError, EnvSpec, GridView, GymEnv, Outcome, Space, SuccessRule, TabularModel, View};

pub const MAP: [&str; 4] = ["SWFWG", "OOOOO", "WOOOW", "FOWFW"];
const ROWS: usize = 4;
const COLS: usize = 5;
/// Open cells in the course's order: column by column, top to bottom.
const POSITIONS: [(usize, usize); 14] = [
    (0, 0),
    (1, 0),
    (3, 0),
    (1, 1),
    (2, 1),
    (3, 1),
    (0, 2),
    (1, 2),
    (2, 2),
    (1, 3),
    (2, 3),
    (3, 3),
    (0, 4),
    (1, 4),
];
/// Flags F0, F1, F2.
const FLAGS: [(usize, usize); 3] = [(0, 2), (3, 0), (3, 3)];
/// The course's flag index of each held-set bitmask (bit i = flag Fi): 0 none, 1 {F0},
/// 2 {F1}, 3 {F2}, 4 {F0,F1}, 5 {F0,F2}, 6 {F1,F2}, 7 all.
const INDEX_OF_MASK: [usize; 8] = [0, 1, 2, 4, 3, 5, 6, 7];
const MASK_OF_INDEX: [usize; 8] = [0, 1, 2, 4, 3, 5, 6, 7];
const GOAL_POSITION: usize = 12;
pub const N_STATES: usize = 8 * POSITIONS.len();
const ACTION_LABELS: [&str; 4] = ["Up", "Down", "Left", "Right"];
/// The action a slip replaces each action with: UP->RIGHT, DOWN->LEFT, LEFT->UP, RIGHT->DOWN.
const SLIP_TO: [usize; 4] = [3, 2, 0, 1];

/// The maze's layout; the table does the stepping.
pub struct MazeWorld;

pub type Maze = Tabular<MazeWorld>;

fn tile(row: usize, col: usize) -> u8 {
    MAP[row].as_bytes()[col]
}

/// (row, col) and the held-flag bitmask of a state.
pub fn decode(s: usize) -> ((usize, usize), usize) {
    (POSITIONS[s / 8], MASK_OF_INDEX[s % 8])
}

/// The state of standing on `cell` with flag set `flag_index` (the course's 0..7), or `None`
/// for a wall.
pub fn state_of(cell: (usize, usize), flag_index: usize) -> Option<usize> {
    let pos = POSITIONS.iter().position(|&p| p == cell)?;
    Some(8 * pos + flag_index % 8)
}

fn encode(cell: (usize, usize), mask: usize) -> usize {
    let pos = POSITIONS
        .iter()
        .position(|&p| p == cell)
        .expect("an open cell");
    8 * pos + INDEX_OF_MASK[mask]
}

/// Where `action` takes the agent from state `s`, and what it earns.
fn moved(s: usize, action: usize, prob: f64) -> Outcome {
    let ((row, col), mask) = decode(s);
    let (r, c) = match action {
        0 => (row.saturating_sub(1), col),
        1 => ((row + 1).min(ROWS - 1), col),
        2 => (row, col.saturating_sub(1)),
        _ => (row, (col + 1).min(COLS - 1)),
    };
    match tile(r, c) {
        b'G' => Outcome {
            prob,
            next: 8 * GOAL_POSITION + INDEX_OF_MASK[mask],
            reward: mask.count_ones() as f64,
            terminated: true,
        },
        b'W' => Outcome {
            prob,
            next: s,
            reward: 0.0,
            terminated: false,
        },
        _ => {
            let flag_bit = FLAGS
                .iter()
                .position(|&f| f == (r, c))
                .map_or(0, |i| 1 << i);
            Outcome {
                prob,
                next: encode((r, c), mask | flag_bit),
                reward: 0.0,
                terminated: false,
            }
        }
    }
}

fn build_model(slip: f64) -> TabularModel {
    let p = (0..N_STATES)
        .map(|s| {
            (0..4)
                .map(|a| vec![moved(s, a, 1.0 - slip), moved(s, SLIP_TO[a], slip)])
                .collect()
        })
        .collect();
    let initial = (0..N_STATES)
        .map(|s| if s == 0 { 1.0 } else { 0.0 })
        .collect();
    TabularModel::new(p, initial)
}

impl Maze {
    /// Makes the flag maze; `slip` (default 0.1) is the chance an action is replaced.
    pub fn make(id: &str, kwargs: &Kwargs) -> Result<GymEnv<Maze>, EnvError> {
        let args = KwargReader::new(id, kwargs, &["slip"])?;
        let slip = args.probability("slip", 0.1)?;
        let spec = EnvSpec {
            id: id.to_string(),
            kwargs: args.resolved(),
            observation_space: Space::Discrete(N_STATES),
            action_space: Space::Discrete(4),
            action_names: vec!["up", "down", "left", "right"],
            obs_names: vec!["state"],
            max_episode_steps: None,
            reward_threshold: None,
            success: SuccessRule::Terminated,
            penalty_reward: None,
            states: super::StateLayout::Maze,
        };
        Ok(GymEnv::new(
            Tabular::new(MazeWorld, build_model(slip)),
            spec,
        ))
    }
}

impl TabularWorld for MazeWorld {
    const NAME: &'static str = "Maze";

    fn view(&self, s: usize) -> View {
        let (agent, mask) = decode(s);
        View::Grid(GridView {
            rows: ROWS,
            cols: COLS,
            tiles: MAP.concat().into_bytes(),
            agent,
            collected: (0..3)
                .filter(|i| mask & (1 << i) != 0)
                .map(|i| FLAGS[i])
                .collect(),
        })
    }

    /// FrozenLake's text style: the last action, then the map with the agent on red and the
    /// flags already taken in lower case.
    fn render_ansi(&self, s: usize, last_action: Option<usize>) -> String {
        let (agent, mask) = decode(s);
        let mut text = match last_action {
            Some(a) => format!("  ({})\n", ACTION_LABELS[a]),
            None => "\n".to_string(),
        };
        for (r, row) in MAP.iter().enumerate() {
            for (c, t) in row.chars().enumerate() {
                let taken = FLAGS
                    .iter()
                    .position(|&f| f == (r, c))
                    .is_some_and(|i| mask & (1 << i) != 0);
                let t = if taken { 'f' } else { t }.to_string();
                if (r, c) == agent {
                    text.push_str(&colorize(&t, Color::Red, false, true));
                } else {
                    text.push_str(&t);
                }
            }
            text.push('\n');
        }
        text
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::env::{Env, EnvState, make};

    #[test]
    fn numbering_is_the_courses() {
        assert_eq!(N_STATES, 112);
        assert_eq!(decode(0), ((0, 0), 0));
        assert_eq!(decode(96).0, (0, 4));
        // The twelve states that can never occur: standing on a flag without holding it.
        let impossible: Vec<usize> = (0..N_STATES)
            .filter(|&s| {
                let (cell, mask) = decode(s);
                FLAGS
                    .iter()
                    .position(|&f| f == cell)
                    .is_some_and(|i| mask & (1 << i) == 0)
            })
            .collect();
        assert_eq!(impossible, [16, 17, 19, 21, 48, 50, 51, 54, 88, 89, 90, 92]);
    }

    #[test]
    fn the_greedy_path_collects_two_flags_in_twelve_moves() {
        let mut kw = Kwargs::new();
        kw.insert("slip".into(), 0.0.into());
        let mut env = make("Maze", &kw).unwrap();
        assert_eq!(env.spec().max_episode_steps, None);
        env.set_state(&EnvState::Discrete(0)).unwrap();
        // down, right, right, up, down, right, down, down, up, up, right, up
        let path = [1, 3, 3, 0, 1, 3, 1, 1, 0, 0, 3, 0];
        let mut last = None;
        for a in path {
            last = Some(env.step(a));
        }
        let last = last.unwrap();
        assert!(last.terminated);
        assert_eq!(last.reward, 2.0);
        assert_eq!(env.render_ansi().unwrap().lines().count(), 5);
    }
}
