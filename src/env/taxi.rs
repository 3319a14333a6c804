//! # Taxi-v4 (Taxi-v3 in older Gymnasium)
//!
//! A 5×5 grid with four landmarks. The taxi must drive to the passenger, pick
//! them up, drive to the destination and drop them off.
//!
//! Map (interior `:` = passage, `|` = wall):
//!
//! ```text
//! +---------+
//! |R: | : :G|
//! | : | : : |
//! | : : : : |
//! | | : | : |
//! |Y| : |B: |
//! +---------+
//! ```
//!
//! Landmarks (row, col), indexed 0..3: **R=(0,0), G=(0,4), Y=(4,0), B=(4,3)**.
//!
//! **Action space** `Discrete(6)`: 0 south (row+1), 1 north (row−1), 2 east
//! (col+1), 3 west (col−1), 4 pickup, 5 dropoff.
//!
//! **State / observation** `Discrete(500)`, an integer:
//! `state = ((taxi_row * 5 + taxi_col) * 5 + passenger_location) * 4 + destination`.
//! Here passenger_location is 0..3 for a landmark or 4 for "in the taxi", and
//! destination is 0..3. To decode: `dest = s % 4`, `pass = (s / 4) % 5`,
//! `col = (s / 20) % 5`, `row = s / 100`.
//!
//! **Walls.** North and south moves have no interior walls: they clamp to rows
//! 0..4. An east move from (r, c) is allowed iff map row `1+r`, character
//! `2c+2` is `:`. A west move needs character `2c` to be `:`. Otherwise the
//! move is a no-op. Concretely, blocked moves (including the outer border) are:
//!
//! | row | east blocked from col | west blocked from col |
//! | --- | --- | --- |
//! | 0 | 1, 4 | 0, 2 |
//! | 1 | 1, 4 | 0, 2 |
//! | 2 | 4 | 0 |
//! | 3 | 0, 2, 4 | 0, 1, 3 |
//! | 4 | 0, 2, 4 | 0, 1, 3 |
//!
//! **Transition** (deterministic, probability 1.0). The default reward is −1 and
//! terminated is false:
//!
//! * moves 0–3: the position changes as above; a blocked move leaves the state
//!   unchanged and still costs −1.
//! * pickup (4): if `pass < 4` and the taxi is at `landmark[pass]`, then
//!   `pass = 4` with reward −1. Otherwise (wrong place, or passenger already
//!   aboard) the state is unchanged and the reward is **−10**.
//! * dropoff (5):
//!   * passenger aboard and taxi at `landmark[dest]`: `pass = dest`, reward
//!     **+20**, **terminated**.
//!   * passenger aboard and taxi at a *different* landmark: the passenger is
//!     left there (`pass` = that landmark's index), reward −1, not terminated.
//!   * anything else (no passenger aboard, or not at a landmark): unchanged,
//!     reward **−10**.
//!
//! Rewards are Python ints in Gymnasium (−1, −10, 20). The fixtures keep them as
//! JSON integers; treat them as f64 in Rust. States where the passenger sits at
//! its destination are never drawn by reset. One is entered by the successful
//! dropoff. They still have ordinary transitions in `P` (you can pick the
//! passenger up again).
//!
//! **Action mask** (Gymnasium's `info["action_mask"]`, int8 ×6, informational):
//! south if row < 4; north if row > 0; east if col < 4 and the east passage is
//! open; west if col > 0 and the west passage is open; pickup if `pass < 4` and
//! the taxi is at `landmark[pass]`; dropoff if `pass == 4` and the taxi is at any
//! landmark. The Taxi fixtures record it per step.
//!
//! **reset**: uniform over the 300 states with `pass < 4` and `pass != dest`.
//! Each has probability 1/300 = 0.0033333333333333335, all others 0
//! (`initial_state_distrib` in the P file). The optional `is_rainy`,
//! `rainy_probability` and `fickle_passenger` kwargs are not covered.
//!
//! ---
//!
//! ## Implementation notes
//!
//! Taxi-v4, also made as Taxi-v3: the default dry, non-fickle taxi, whose
//! dynamics v3 and v4 share. Built as Gymnasium builds its table, then stepped from the table.

use super::ansi::{Color, colorize};
use super::registry::{KwargReader, Kwargs, Registered};
use super::tabular::{Tabular, TabularWorld};
use super::{EnvError, EnvSpec, GymEnv, Outcome, Space, SuccessRule, TabularModel, TaxiView, View};

/// Gymnasium's map: `:` is a passage, `|` a wall.
pub const MAP: [&str; 7] = [
    "+---------+",
    "|R: | : :G|",
    "| : | : : |",
    "| : : : : |",
    "| | : | : |",
    "|Y| : |B: |",
    "+---------+",
];
/// Landmarks R, G, Y, B as (row, col).
pub const LOCS: [(usize, usize); 4] = [(0, 0), (0, 4), (4, 0), (4, 3)];
pub const N_STATES: usize = 500;
const ACTION_LABELS: [&str; 6] = ["South", "North", "East", "West", "Pickup", "Dropoff"];

/// The taxi's map and rules; the table does the stepping.
pub struct TaxiWorld;

pub type Taxi = Tabular<TaxiWorld>;

/// `((row * 5 + col) * 5 + passenger) * 4 + destination`.
pub fn encode(row: usize, col: usize, passenger: usize, destination: usize) -> usize {
    ((row * 5 + col) * 5 + passenger) * 4 + destination
}

/// The inverse of [`encode`]: (row, col, passenger, destination).
pub fn decode(s: usize) -> (usize, usize, usize, usize) {
    (s / 100, (s / 20) % 5, (s / 4) % 5, s % 4)
}

fn map_char(row: usize, col_char: usize) -> u8 {
    MAP[1 + row].as_bytes()[col_char]
}

fn east_open(row: usize, col: usize) -> bool {
    map_char(row, 2 * col + 2) == b':'
}

fn west_open(row: usize, col: usize) -> bool {
    map_char(row, 2 * col) == b':'
}

fn landmark_at(row: usize, col: usize) -> Option<usize> {
    LOCS.iter().position(|&l| l == (row, col))
}

fn transition(row: usize, col: usize, pass: usize, dest: usize, action: usize) -> Outcome {
    let (mut new_row, mut new_col, mut new_pass) = (row, col, pass);
    let mut reward = -1.0;
    let mut terminated = false;
    match action {
        0 => new_row = (row + 1).min(4),
        1 => new_row = row.saturating_sub(1),
        2 if east_open(row, col) => new_col = (col + 1).min(4),
        3 if west_open(row, col) => new_col = col.saturating_sub(1),
        4 => {
            if pass < 4 && LOCS[pass] == (row, col) {
                new_pass = 4;
            } else {
                reward = -10.0;
            }
        }
        5 => {
            if pass == 4 && LOCS[dest] == (row, col) {
                new_pass = dest;
                terminated = true;
                reward = 20.0;
            } else if let (4, Some(i)) = (pass, landmark_at(row, col)) {
                new_pass = i;
            } else {
                reward = -10.0;
            }
        }
        _ => {}
    }
    Outcome {
        prob: 1.0,
        next: encode(new_row, new_col, new_pass, dest),
        reward,
        terminated,
    }
}

/// Builds the 500 x 6 table and the reset distribution (uniform over the 300 states with the
/// passenger waiting at a landmark other than the destination).
pub fn build_model() -> TabularModel {
    let mut p = vec![Vec::new(); N_STATES];
    let mut initial = vec![0.0; N_STATES];
    for row in 0..5 {
        for col in 0..5 {
            for pass in 0..5 {
                for dest in 0..4 {
                    let s = encode(row, col, pass, dest);
                    if pass < 4 && pass != dest {
                        initial[s] += 1.0;
                    }
                    p[s] = (0..6)
                        .map(|a| vec![transition(row, col, pass, dest, a)])
                        .collect();
                }
            }
        }
    }
    let total: f64 = initial.iter().sum();
    for v in &mut initial {
        *v /= total;
    }
    TabularModel::new(p, initial)
}

/// Gymnasium's `info["action_mask"]`: which actions change something.
pub fn action_mask(s: usize) -> [bool; 6] {
    let (row, col, pass, dest) = decode(s);
    let here = (row, col);
    [
        row < 4,
        row > 0,
        col < 4 && east_open(row, col),
        col > 0 && west_open(row, col),
        pass < 4 && here == LOCS[pass],
        pass == 4 && (here == LOCS[dest] || LOCS.contains(&here)),
    ]
}

impl Taxi {
    /// Makes `Taxi-v4` (or `Taxi-v3`). The rainy and fickle variants are not covered.
    pub fn make(reg: &Registered, kwargs: &Kwargs) -> Result<GymEnv<Taxi>, EnvError> {
        let id = reg.id;
        let args = KwargReader::new(id, kwargs, &["is_rainy", "fickle_passenger"])?;
        for key in ["is_rainy", "fickle_passenger"] {
            if args.bool(key, false)? {
                return Err(args.error(
                    key,
                    "is not supported: rltui has only the default dry, non-fickle Taxi; set it to false",
                ));
            }
        }
        let spec = EnvSpec {
            id: id.to_string(),
            kwargs: args.resolved(),
            observation_space: Space::Discrete(N_STATES),
            action_space: Space::Discrete(6),
            action_names: vec!["south", "north", "east", "west", "pickup", "dropoff"],
            obs_names: vec!["state"],
            max_episode_steps: reg.max_episode_steps,
            reward_threshold: reg.reward_threshold,
            success: SuccessRule::Terminated,
            penalty_reward: Some(-10.0),
            states: super::StateLayout::Taxi,
        };
        Ok(GymEnv::new(Tabular::new(TaxiWorld, build_model()), spec))
    }
}

impl TabularWorld for TaxiWorld {
    const ACTIONS: usize = 6;
    const NAME: &'static str = "Taxi";

    fn view(&self, s: usize) -> View {
        let (row, col, passenger, destination) = decode(s);
        View::Taxi(TaxiView {
            row,
            col,
            passenger,
            destination,
            landmarks: LOCS,
            map: &MAP,
        })
    }

    fn action_mask(&self, s: usize) -> Option<Vec<bool>> {
        Some(action_mask(s).to_vec())
    }

    /// Gymnasium's `_render_text`: taxi highlighted yellow (green with the passenger aboard),
    /// passenger blue and bold, destination magenta, then the last action.
    fn render_ansi(&self, s: usize, last_action: Option<usize>) -> String {
        let mut out: Vec<Vec<String>> = MAP
            .iter()
            .map(|l| l.chars().map(String::from).collect())
            .collect();
        let (row, col, pass, dest) = decode(s);
        let taxi = &mut out[1 + row][2 * col + 1];
        if pass < 4 {
            *taxi = colorize(taxi, Color::Yellow, false, true);
            let (pi, pj) = LOCS[pass];
            let p = &mut out[1 + pi][2 * pj + 1];
            *p = colorize(p, Color::Blue, true, false);
        } else {
            let cell = if *taxi == " " { "_" } else { taxi.as_str() };
            *taxi = colorize(cell, Color::Green, false, true);
        }
        let (di, dj) = LOCS[dest];
        let d = &mut out[1 + di][2 * dj + 1];
        *d = colorize(d, Color::Magenta, false, false);
        let mut text = out
            .iter()
            .map(|r| r.concat())
            .collect::<Vec<_>>()
            .join("\n");
        text.push('\n');
        match last_action {
            Some(a) => text.push_str(&format!("  ({})\n", ACTION_LABELS[a])),
            None => text.push('\n'),
        }
        text
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::env::{Env, EnvState, make};

    #[test]
    fn encoding_round_trips() {
        for s in 0..N_STATES {
            let (r, c, p, d) = decode(s);
            assert_eq!(encode(r, c, p, d), s);
        }
    }

    #[test]
    fn v3_is_v4_and_resets_only_to_waiting_passengers() {
        let mut v3 = make("Taxi-v3", &Kwargs::new()).unwrap();
        let v4 = make("Taxi-v4", &Kwargs::new()).unwrap();
        assert_eq!(v3.model(), v4.model());
        assert_eq!(v3.spec().max_episode_steps, Some(200));
        let mut seen = std::collections::HashSet::new();
        for seed in 0..3000 {
            let s = v3.reset(Some(seed)).as_discrete().unwrap();
            let (_, _, p, d) = decode(s);
            assert!(p < 4 && p != d);
            seen.insert(s);
        }
        assert!(seen.len() > 280, "{}", seen.len());
    }

    #[test]
    fn rainy_taxi_is_refused_with_the_fix() {
        let mut kw = Kwargs::new();
        kw.insert("is_rainy".into(), true.into());
        let err = make("Taxi-v4", &kw).err().unwrap().to_string();
        assert!(
            err.contains("is_rainy") && err.contains("set it to false"),
            "{err}"
        );
    }

    #[test]
    fn ansi_frame_matches_gymnasium() {
        let mut env = make("Taxi-v4", &Kwargs::new()).unwrap();
        env.set_state(&EnvState::Discrete(314)).unwrap(); // (3, 0, 3, 2)
        let frame = env.render_ansi().unwrap();
        let lines: Vec<&str> = frame.lines().collect();
        assert_eq!(lines[0], "+---------+");
        assert_eq!(lines[4], "|\x1b[43m \x1b[0m| : | : |");
        assert_eq!(lines[5], "|\x1b[35mY\x1b[0m| : |\x1b[34;1mB\x1b[0m: |");
        assert!(frame.ends_with("+---------+\n\n"));
        env.step(1);
        assert!(env.render_ansi().unwrap().ends_with("  (North)\n"));
    }
}
