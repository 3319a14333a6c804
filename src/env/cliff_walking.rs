//! # CliffWalking-v1
//!
//! A 4×12 grid with state = `row * 12 + col`. The start is 36 = (3,0) and the
//! goal is 47 = (3,11). The cliff is row 3, columns 1..10 (states 37..46).
//!
//! **Actions** `Discrete(4)`: **0 UP, 1 RIGHT, 2 DOWN, 3 LEFT**. This order
//! differs from FrozenLake.
//!
//! **Transition** (non-slippery default; prob 1.0) from *any* state, including
//! cliff cells and the goal. Clamp the target cell to the grid. Then:
//!
//! * target is a cliff cell: `(1.0, 36, -100, false)`. The agent is sent back to
//!   the start and the episode does **not** end.
//! * otherwise: `(1.0, target, -1, target == 47)`.
//!
//! Consequences: the goal is *not* absorbing (UP from 47 goes to 35 with −1, not
//! terminated). Bumping into the border at 47 stays at 47 and reports terminated
//! again. Cliff cells are never occupied in normal play, but they have normal
//! outgoing transitions.
//!
//! `CliffWalkingSlippery-v1` (`is_slippery=True`): outcomes for moves
//! [(a−1) mod 4, a, (a+1) mod 4] in that order, each with probability `1/3`
//! (0.3333333333333333), using the same per-outcome rule.
//!
//! **No time limit**: `gym.make("CliffWalking-v1")` adds no TimeLimit, so
//! `truncated` is always false. The fixtures record `max_episode_steps: null`.
//! **reset**: always 36. Rewards are Python ints.
//!
//! ---
//!
//! ## Implementation notes
//!
//! CliffWalking-v1 (alias v0) and CliffWalkingSlippery-v1: a fall sends the
//! agent back to the start without ending the episode, the goal is not absorbing, and there is
//! no time limit.

use super::registry::{KwargReader, Kwargs, Registered};
use super::tabular::{Tabular, TabularWorld};
use super::{EnvError, EnvSpec, GridView, GymEnv, Outcome, Space, SuccessRule, TabularModel, View};

pub const ROWS: usize = 4;
pub const COLS: usize = 12;
pub const START: usize = 36;
pub const GOAL: usize = 47;
/// Row and column deltas of UP, RIGHT, DOWN, LEFT (this env's action order).
const MOVES: [(isize, isize); 4] = [(-1, 0), (0, 1), (1, 0), (0, -1)];

/// The cliff's layout; the table does the stepping.
pub struct CliffWorld;

pub type CliffWalking = Tabular<CliffWorld>;

fn is_cliff(row: usize, col: usize) -> bool {
    row == ROWS - 1 && (1..COLS - 1).contains(&col)
}

fn build_model(slippery: bool) -> TabularModel {
    let p = (0..ROWS * COLS)
        .map(|s| {
            let (row, col) = (s / COLS, s % COLS);
            (0..4)
                .map(|a| {
                    let moves: Vec<usize> = if slippery {
                        vec![(a + 3) % 4, a, (a + 1) % 4]
                    } else {
                        vec![a]
                    };
                    let prob = 1.0 / moves.len() as f64;
                    moves
                        .into_iter()
                        .map(|m| {
                            let (dr, dc) = MOVES[m];
                            let r = (row as isize + dr).clamp(0, ROWS as isize - 1) as usize;
                            let c = (col as isize + dc).clamp(0, COLS as isize - 1) as usize;
                            if is_cliff(r, c) {
                                Outcome {
                                    prob,
                                    next: START,
                                    reward: -100.0,
                                    terminated: false,
                                }
                            } else {
                                let next = r * COLS + c;
                                Outcome {
                                    prob,
                                    next,
                                    reward: -1.0,
                                    terminated: next == GOAL,
                                }
                            }
                        })
                        .collect()
                })
                .collect()
        })
        .collect();
    let initial = (0..ROWS * COLS)
        .map(|s| if s == START { 1.0 } else { 0.0 })
        .collect();
    TabularModel::new(p, initial)
}

impl CliffWalking {
    /// Makes `CliffWalking-v1` (or `-v0`), or `CliffWalkingSlippery-v1`; `is_slippery` as in
    /// Gymnasium. No time limit, like `gym.make`.
    pub fn make(reg: &Registered, kwargs: &Kwargs) -> Result<GymEnv<CliffWalking>, EnvError> {
        let id = reg.id;
        let args = KwargReader::new(id, kwargs, &["is_slippery"])?;
        let slippery = args.bool("is_slippery", false)?;
        let spec = EnvSpec {
            id: id.to_string(),
            kwargs: args.resolved(),
            observation_space: Space::Discrete(ROWS * COLS),
            action_space: Space::Discrete(4),
            action_names: vec!["up", "right", "down", "left"],
            obs_names: vec!["state"],
            max_episode_steps: reg.max_episode_steps,
            reward_threshold: reg.reward_threshold,
            success: SuccessRule::Terminated,
            penalty_reward: None,
            states: super::StateLayout::Grid { ncol: COLS },
        };
        Ok(GymEnv::new(
            Tabular::new(CliffWorld, build_model(slippery)),
            spec,
        ))
    }
}

impl TabularWorld for CliffWorld {
    const ACTIONS: usize = 4;
    const NAME: &'static str = "CliffWalking";

    fn view(&self, s: usize) -> View {
        let tiles = (0..ROWS * COLS)
            .map(|i| match i {
                START => b'S',
                GOAL => b'G',
                _ if is_cliff(i / COLS, i % COLS) => b'C',
                _ => b'.',
            })
            .collect();
        View::Grid(GridView {
            rows: ROWS,
            cols: COLS,
            tiles,
            agent: (s / COLS, s % COLS),
            collected: Vec::new(),
        })
    }

    /// Gymnasium's `_render_text`: `x` agent, `T` goal, `C` cliff, `o` elsewhere.
    fn render_ansi(&self, s: usize, _last_action: Option<usize>) -> String {
        let mut out = String::new();
        for i in 0..ROWS * COLS {
            let (row, col) = (i / COLS, i % COLS);
            let cell = if i == s {
                " x "
            } else if i == GOAL {
                " T "
            } else if is_cliff(row, col) {
                " C "
            } else {
                " o "
            };
            let cell = if col == 0 { cell.trim_start() } else { cell };
            if col == COLS - 1 {
                out.push_str(cell.trim_end());
                out.push('\n');
            } else {
                out.push_str(cell);
            }
        }
        out.push('\n');
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::env::{Env, EnvState, make};

    #[test]
    fn v0_alias_has_no_time_limit_and_falls_do_not_end_episodes() {
        let mut env = make("CliffWalking-v0", &Kwargs::new()).unwrap();
        assert_eq!(env.spec().max_episode_steps, None);
        assert_eq!(env.reset(Some(1)).as_discrete(), Some(START));
        let s = env.step(1); // right, into the cliff
        assert_eq!(
            (s.obs.as_discrete(), s.reward, s.terminated),
            (Some(START), -100.0, false)
        );
        for _ in 0..5000 {
            assert!(!env.step(3).truncated);
        }
    }

    #[test]
    fn goal_is_not_absorbing() {
        let mut env = make("CliffWalking-v1", &Kwargs::new()).unwrap();
        env.set_state(&EnvState::Discrete(GOAL)).unwrap();
        let s = env.step(0);
        assert_eq!((s.obs.as_discrete(), s.terminated), (Some(35), false));
        let s = env.step(2);
        assert!(s.terminated);
    }

    #[test]
    fn ansi_frame_matches_gymnasium() {
        let env = make("CliffWalking-v1", &Kwargs::new()).unwrap();
        let frame = env.render_ansi().unwrap();
        let lines: Vec<&str> = frame.lines().collect();
        assert_eq!(lines[0], "o  o  o  o  o  o  o  o  o  o  o  o");
        assert_eq!(lines[3], "x  C  C  C  C  C  C  C  C  C  C  T");
        assert!(frame.ends_with("T\n\n"));
    }
}
