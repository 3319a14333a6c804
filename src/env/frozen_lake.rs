//! # FrozenLake-v1 / FrozenLake8x8-v1
//!
//! A grid of tiles: `S` start, `F` frozen, `H` hole, `G` goal. State index =
//! `row * ncol + col`.
//!
//! Maps (rows top to bottom):
//!
//! * 4x4 (`FrozenLake-v1`, default `map_name="4x4"`): `SFFF`, `FHFH`, `FFFH`,
//!   `HFFG`. Holes are 5, 7, 11, 12; the goal is 15.
//! * 8x8 (`FrozenLake8x8-v1`): `SFFFFFFF`, `FFFFFFFF`, `FFFHFFFF`, `FFFFFHFF`,
//!   `FFFHFFFF`, `FHHFFFHF`, `FHFFHFHF`, `FFFHFFFG`. The goal is 63.
//!
//! **Actions** `Discrete(4)`: 0 LEFT, 1 DOWN, 2 RIGHT, 3 UP. A move that would
//! leave the grid clamps, so the agent stays where it is.
//!
//! **Transition table** for state s on tile L and action a:
//!
//! * If L is `G` or `H`: one outcome `(1.0, s, 0, true)`. This is an absorbing
//!   self-loop with reward **0**, even on the goal.
//! * Otherwise, for each direction b in the list below, the outcome is
//!   `(prob, s', reward, terminated)`. Here s' is the clamped move from s in
//!   direction b, reward = 1 if tile(s') is `G` else 0, and terminated =
//!   tile(s') ∈ {G, H}.
//!   * non-slippery (`is_slippery=False`): b ∈ [a], prob 1.0.
//!   * slippery (`is_slippery=True`, the default): b ∈ [(a−1) mod 4, a, (a+1) mod 4],
//!     **in that order**. The intended direction a gets probability
//!     `success_rate = 1/3 = 0.3333333333333333`. Each of the two perpendicular
//!     ones gets `(1.0 − success_rate) / 2.0 = 0.33333333333333337`. These three
//!     numbers add to exactly 1.0 in list order. Outcomes that lead to the same s'
//!     (for example at walls) are **not merged**; each keeps its own entry.
//! * Reward comes from the tile entered (`S` counts as `F`). The kwarg
//!   `reward_schedule=(goal, hole, frozen)` defaults to (1, 0, 0). Rewards are
//!   Python ints.
//!
//! **reset**: always state 0 (`S`): the initial distribution is 1.0 on the
//! `S` tile.
//!
//! The fixtures hold full P tables for 4x4 and 8x8, slippery and non-slippery,
//! and step trajectories for the non-slippery variants. Slippery steps depend on
//! numpy's RNG and are not replayable.
//!
//! ---
//!
//! ## Implementation notes
//!
//! FrozenLake-v1 and FrozenLake8x8-v1: 4x4, 8x8 or a custom map, slippery
//! or not, with Gymnasium's probabilities to the last bit (the lateral `(1 - 1/3) / 2` is
//! 0.33333333333333337, not 1/3).

use super::ansi::{Color, colorize};
use super::registry::{KwargReader, Kwargs, Registered};
use super::tabular::{Tabular, TabularWorld};
use super::{EnvError, EnvSpec, GridView, GymEnv, Outcome, Space, SuccessRule, TabularModel, View};

pub const MAP_4X4: [&str; 4] = ["SFFF", "FHFH", "FFFH", "HFFG"];
pub const MAP_8X8: [&str; 8] = [
    "SFFFFFFF", "FFFFFFFF", "FFFHFFFF", "FFFFFHFF", "FFFHFFFF", "FHHFFFHF", "FHFFHFHF", "FFFHFFFG",
];
const LEFT: usize = 0;
const DOWN: usize = 1;
const RIGHT: usize = 2;
const UP: usize = 3;
const ACTION_LABELS: [&str; 4] = ["Left", "Down", "Right", "Up"];

/// The lake's map; the table does the stepping.
pub struct LakeWorld {
    desc: Vec<Vec<u8>>,
}

pub type FrozenLake = Tabular<LakeWorld>;

/// Rewards for entering a goal, a hole and any other tile: Gymnasium's `reward_schedule`.
#[derive(Clone, Copy)]
struct RewardSchedule {
    goal: f64,
    hole: f64,
    frozen: f64,
}

fn build_model(
    desc: &[Vec<u8>],
    slippery: bool,
    success_rate: f64,
    r: RewardSchedule,
) -> TabularModel {
    let nrow = desc.len();
    let ncol = desc[0].len();
    let fail_rate = (1.0 - success_rate) / 2.0;
    let to_s = |row: usize, col: usize| row * ncol + col;
    let inc = |row: usize, col: usize, a: usize| match a {
        LEFT => (row, col.saturating_sub(1)),
        DOWN => ((row + 1).min(nrow - 1), col),
        RIGHT => (row, (col + 1).min(ncol - 1)),
        UP => (row.saturating_sub(1), col),
        _ => unreachable!("FrozenLake has four actions"),
    };
    let outcome = |prob: f64, row: usize, col: usize, b: usize| {
        let (nr, nc) = inc(row, col, b);
        let letter = desc[nr][nc];
        let reward = match letter {
            b'G' => r.goal,
            b'H' => r.hole,
            _ => r.frozen,
        };
        Outcome {
            prob,
            next: to_s(nr, nc),
            reward,
            terminated: letter == b'G' || letter == b'H',
        }
    };
    let mut p = Vec::with_capacity(nrow * ncol);
    for (row, line) in desc.iter().enumerate() {
        for (col, &letter) in line.iter().enumerate() {
            let per_action = (0..4)
                .map(|a| {
                    if letter == b'G' || letter == b'H' {
                        vec![Outcome {
                            prob: 1.0,
                            next: to_s(row, col),
                            reward: 0.0,
                            terminated: true,
                        }]
                    } else if slippery {
                        [(a + 3) % 4, a, (a + 1) % 4]
                            .iter()
                            .map(|&b| {
                                let prob = if b == a { success_rate } else { fail_rate };
                                outcome(prob, row, col, b)
                            })
                            .collect()
                    } else {
                        vec![outcome(1.0, row, col, a)]
                    }
                })
                .collect();
            p.push(per_action);
        }
    }
    let starts = desc.iter().flatten().filter(|&&c| c == b'S').count() as f64;
    let initial = desc
        .iter()
        .flatten()
        .map(|&c| if c == b'S' { 1.0 / starts } else { 0.0 })
        .collect();
    TabularModel::new(p, initial)
}

impl FrozenLake {
    /// Makes `FrozenLake-v1` (4x4 by default, 100 steps) or `FrozenLake8x8-v1` (200 steps) with
    /// Gymnasium's kwargs: `map_name`, `desc` (rows of `S F H G`), `is_slippery` (default true),
    /// `success_rate` and `reward_schedule` (goal, hole, frozen).
    pub fn make(reg: &Registered, kwargs: &Kwargs) -> Result<GymEnv<FrozenLake>, EnvError> {
        let id = reg.id;
        let args = KwargReader::new(
            id,
            kwargs,
            &[
                "map_name",
                "desc",
                "is_slippery",
                "success_rate",
                "reward_schedule",
            ],
        )?;
        let desc: Vec<Vec<u8>> = match args.strings("desc")? {
            Some(rows) => {
                check_desc(&rows).map_err(|problem| args.error("desc", problem))?;
                rows.into_iter().map(String::into_bytes).collect()
            }
            None => {
                let name = args
                    .string("map_name")?
                    .unwrap_or_else(|| "4x4".to_string());
                let rows: &[&str] = match name.as_str() {
                    "4x4" => &MAP_4X4,
                    "8x8" => &MAP_8X8,
                    other => {
                        return Err(args.error(
                            "map_name",
                            format!("must be \"4x4\" or \"8x8\", got \"{other}\" (or give the map as `desc`)"),
                        ));
                    }
                };
                args.set_resolved("map_name", name.clone().into());
                rows.iter().map(|r| r.as_bytes().to_vec()).collect()
            }
        };
        let slippery = args.bool("is_slippery", true)?;
        let success_rate = args.probability("success_rate", 1.0 / 3.0)?;
        let schedule = args
            .numbers("reward_schedule", 3)?
            .unwrap_or(vec![1.0, 0.0, 0.0]);
        let rewards = RewardSchedule {
            goal: schedule[0],
            hole: schedule[1],
            frozen: schedule[2],
        };
        let n = desc.len() * desc[0].len();
        let spec = EnvSpec {
            id: id.to_string(),
            kwargs: args.resolved(),
            observation_space: Space::Discrete(n),
            action_space: Space::Discrete(4),
            action_names: vec!["left", "down", "right", "up"],
            obs_names: vec!["state"],
            max_episode_steps: reg.max_episode_steps,
            reward_threshold: reg.reward_threshold,
            success: SuccessRule::TerminatedWithReward,
            penalty_reward: None,
            states: super::StateLayout::Grid {
                ncol: desc[0].len(),
            },
        };
        let model = build_model(&desc, slippery, success_rate, rewards);
        Ok(GymEnv::new(Tabular::new(LakeWorld { desc }, model), spec))
    }
}

/// A custom map must be a non-empty rectangle of `S F H G` with at least one start.
fn check_desc(rows: &[String]) -> Result<(), String> {
    let width = rows.first().map_or(0, String::len);
    if rows.is_empty() || width == 0 {
        return Err("must be a non-empty list of rows such as [\"SFFF\", \"FHFH\", ...]".into());
    }
    if let Some(r) = rows.iter().find(|r| r.len() != width) {
        return Err(format!(
            "rows must all be {width} tiles wide, \"{r}\" is not"
        ));
    }
    if let Some(c) = rows
        .iter()
        .flat_map(|r| r.chars())
        .find(|c| !"SFHG".contains(*c))
    {
        return Err(format!(
            "has tile '{c}'; tiles are S (start), F (frozen), H (hole), G (goal)"
        ));
    }
    if !rows.iter().any(|r| r.contains('S')) {
        return Err("needs a start tile 'S'".into());
    }
    Ok(())
}

impl TabularWorld for LakeWorld {
    const ACTIONS: usize = 4;
    const NAME: &'static str = "FrozenLake";

    fn view(&self, s: usize) -> View {
        let cols = self.desc[0].len();
        View::Grid(GridView {
            rows: self.desc.len(),
            cols,
            tiles: self.desc.concat(),
            agent: (s / cols, s % cols),
            collected: Vec::new(),
        })
    }

    /// Gymnasium's `_render_text`: the last action, then the map with the agent on red.
    fn render_ansi(&self, s: usize, last_action: Option<usize>) -> String {
        let cols = self.desc[0].len();
        let (row, col) = (s / cols, s % cols);
        let mut text = match last_action {
            Some(a) => format!("  ({})\n", ACTION_LABELS[a]),
            None => "\n".to_string(),
        };
        let lines: Vec<String> = self
            .desc
            .iter()
            .enumerate()
            .map(|(r, line)| {
                line.iter()
                    .enumerate()
                    .map(|(c, &t)| {
                        let t = (t as char).to_string();
                        if (r, c) == (row, col) {
                            colorize(&t, Color::Red, false, true)
                        } else {
                            t
                        }
                    })
                    .collect()
            })
            .collect();
        text.push_str(&lines.join("\n"));
        text.push('\n');
        text
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::env::{Env, EnvState, make};
    use serde_json::json;

    fn kw(v: serde_json::Value) -> Kwargs {
        v.as_object().unwrap().clone()
    }

    #[test]
    fn time_limit_belongs_to_the_id_not_the_map() {
        let env = make("FrozenLake-v1", &kw(json!({"map_name": "8x8"}))).unwrap();
        assert_eq!(env.spec().max_episode_steps, Some(100));
        assert_eq!(env.spec().n_states(), Some(64));
        let env = make("FrozenLake8x8-v1", &Kwargs::new()).unwrap();
        assert_eq!(env.spec().max_episode_steps, Some(200));
    }

    #[test]
    fn custom_map_is_used_and_bad_maps_are_refused() {
        let mut env = make(
            "FrozenLake-v1",
            &kw(json!({"desc": ["SFG", "HFF"], "is_slippery": false})),
        )
        .unwrap();
        assert_eq!(env.spec().n_states(), Some(6));
        assert_eq!(env.reset(Some(0)).as_discrete(), Some(0));
        env.step(RIGHT);
        let s = env.step(RIGHT);
        assert!(s.terminated && s.reward == 1.0);
        for bad in [json!(["SFX"]), json!(["SF", "F"]), json!(["FF"]), json!([])] {
            let err = make("FrozenLake-v1", &kw(json!({"desc": bad})))
                .err()
                .unwrap();
            assert!(err.to_string().contains("`desc`"), "{err}");
        }
        let err = make("FrozenLake-v1", &kw(json!({"map_name": "5x5"})))
            .err()
            .unwrap();
        assert!(err.to_string().contains("\"4x4\" or \"8x8\""), "{err}");
    }

    #[test]
    fn reset_is_always_the_start_and_holes_absorb() {
        let mut env = make("FrozenLake-v1", &Kwargs::new()).unwrap();
        for seed in 0..20 {
            assert_eq!(env.reset(Some(seed)), crate::env::Obs::Discrete(0));
        }
        env.set_state(&EnvState::Discrete(5)).unwrap();
        let s = env.step(DOWN);
        assert_eq!(
            (s.obs.as_discrete(), s.reward, s.terminated),
            (Some(5), 0.0, true)
        );
    }

    #[test]
    fn slippery_moves_go_three_ways() {
        let mut env = make("FrozenLake-v1", &Kwargs::new()).unwrap();
        let mut seen = std::collections::BTreeSet::new();
        for seed in 0..200 {
            env.reset(Some(seed));
            seen.insert(env.step(DOWN).obs.as_discrete().unwrap());
        }
        // Down from 0 slips right (1) or left (stays at 0), or goes down (4).
        assert_eq!(seen.into_iter().collect::<Vec<_>>(), vec![0, 1, 4]);
    }

    #[test]
    fn ansi_frame_matches_gymnasium() {
        let mut env = make("FrozenLake-v1", &Kwargs::new()).unwrap();
        assert_eq!(
            env.render_ansi().unwrap(),
            "\n\x1b[41mS\x1b[0mFFF\nFHFH\nFFFH\nHFFG\n"
        );
        env.step(LEFT);
        assert!(env.render_ansi().unwrap().starts_with("  (Left)\n"));
    }
}
