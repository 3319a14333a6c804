//! # Maze (the 4x5 flag maze of the course projects)
//!
//! Not a Gymnasium environment: a small stochastic grid from a robotics course's reinforcement-learning
//! project (Cornell Tech ECE 5242, Project 4), used in one of the reports rltui reproduces. Its
//! numbering must be kept exactly, so that a 112 x 4 Q-table exported by rltui lines up with the
//! `.npy` tables students produce for that project.
//!
//! * Grid 4 rows x 5 columns, (row, col) with row 0 at the top. Map, one string a row:
//!   `SWFWG`, `OOOOO`, `WOOOW`, `FOWFW` (S start, G goal, F flag, W wall, O open).
//!   Walls: (0,1), (0,3), (2,0), (2,4), (3,2), (3,4). 14 open cells.
//! * Positions are numbered column by column: 0 (0,0), 1 (1,0), 2 (3,0), 3 (1,1), 4 (2,1), 5 (3,1),
//!   6 (0,2), 7 (1,2), 8 (2,2), 9 (1,3), 10 (2,3), 11 (3,3), 12 (0,4), 13 (1,4).
//! * Flags F0 (0,2), F1 (3,0), F2 (3,3). The flag index 0..7 names which are held:
//!   0 none, 1 {F0}, 2 {F1}, 3 {F2}, 4 {F0,F1}, 5 {F0,F2}, 6 {F1,F2}, 7 all three.
//! * State = 8 x position + flag index: 112 states. Start state 0. Goal cell states 96..103.
//! * Actions 0 UP, 1 DOWN, 2 LEFT, 3 RIGHT.
//! * Slip: with probability 0.1 the action is replaced by one fixed other action:
//!   UP -> RIGHT, DOWN -> LEFT, LEFT -> UP, RIGHT -> DOWN (not a uniform draw). One draw per step,
//!   before the move.
//! * Move: the target cell is clamped to the grid. If the target is the goal cell: reward = number
//!   of flags held (as a float), next state = 96 + flag index, terminated. Else if the target is a
//!   wall: reward 0, state unchanged (bumping the grid edge also leaves the state unchanged). Else
//!   the agent moves, entering a flag cell sets that flag; reward 0.
//! * No time limit inside the environment; the course evaluates with at most 100 steps per episode,
//!   epsilon-greedy with epsilon 0.05, undiscounted return averaged over 10 runs.
//! * Discount used by the course: 0.9. With it, the optimal value of the start state is
//!   V*(0) = 0.52919 (value iteration to 1e-12), and the greedy optimal path without slips is
//!   12 moves: (0,0) (1,0) (1,1) (1,2) (0,2)F0 (1,2) (1,3) (2,3) (3,3)F2 (2,3) (1,3) (1,4) (0,4).
//!   It collects two flags: the three-flag route (18 moves) is worth less at gamma 0.9. The
//!   optimal policy's undiscounted score is about 2.0 (the "reward of 2" that Q-learning reaches).
//!   The 0.56 quoted in the report is 2 x 0.9^12, one discount too many.
//! * Twelve states can never occur (standing on a flag cell implies holding that flag):
//!   16, 17, 19, 21, 48, 50, 51, 54, 88, 89, 90, 92.
//! * `tests/fixtures/maze/Maze.P.json` holds the full table in the layout `tests/fixtures/gymnasium/README.md` describes: for each state
//!   and action, first the intended move with probability 0.9, then the slipped move with 0.1
//!   (kept as two entries even when they land in the same place).
//!
//! ## Implementation notes
//!
//! The 4x5 flag maze of Cornell Tech ECE 5242's project 4. Its state
//! numbering is the course's, so a 112 x 4 Q-table lines up with the students' `.npy` files.

use super::ansi::{Color, colorize};
use super::registry::{KwargReader, Kwargs, Registered};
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
    pub fn make(reg: &Registered, kwargs: &Kwargs) -> Result<GymEnv<Maze>, EnvError> {
        let id = reg.id;
        let args = KwargReader::new(id, kwargs, &["slip"])?;
        let slip = args.probability("slip", 0.1)?;
        let spec = EnvSpec {
            id: id.to_string(),
            kwargs: args.resolved(),
            observation_space: Space::Discrete(N_STATES),
            action_space: Space::Discrete(4),
            action_names: vec!["up", "down", "left", "right"],
            obs_names: vec!["state"],
            max_episode_steps: reg.max_episode_steps,
            reward_threshold: reg.reward_threshold,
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
    const ACTIONS: usize = 4;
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
