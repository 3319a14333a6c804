//! # Blackjack-v1
//!
//! Gymnasium's `Blackjack-v1` (`toy_text/blackjack.py`), the card game of Sutton and Barto's
//! Example 5.1: beat the dealer by getting a hand closer to 21 without going over.
//!
//! **Cards** are drawn with replacement from an infinite deck: `[1, 2, ..., 9, 10, 10, 10,
//! 10]` (an ace is 1, face cards are 10), each of the 13 equally likely.
//!
//! **Reset**: the dealer draws two cards, then the player two (in that order). Only the
//! dealer's first card shows.
//!
//! **Actions** `Discrete(2)`: 0 = stick (stop drawing), 1 = hit (draw a card).
//!
//! **Observation**: Gymnasium's `Tuple(Discrete(32), Discrete(11), Discrete(2))`, the player's
//! sum, the dealer's showing card (1-10) and whether the player holds a usable ace. Here it is
//! one state index: `(player_sum * 11 + dealer_card) * 2 + usable_ace`, 704 states (the state
//! layout `Blackjack` names the three parts).
//!
//! **Sums**: a hand's sum counts one ace as 11 when that keeps it at 21 or below (the ace is
//! then *usable*); a hand over 21 is bust and scores 0.
//!
//! **Steps**:
//! - hit: the player draws. Bust: reward -1, terminated. Otherwise reward 0.
//! - stick: terminated; the dealer draws while its sum is below 17; the reward is +1, 0 or -1
//!   as the player's score is above, equal to or below the dealer's.
//!
//! **kwargs**: `sab` (default true): a natural (an ace and a ten-card as the first two) wins
//! +1 unless the dealer also has one, as Sutton and Barto's rules say. `natural` (default
//! false, used only when `sab` is false): a winning natural pays 1.5.
//!
//! **Time limit**: none (an episode lasts a few steps). No `render` beyond the hands.
//!
//! ## Implementation notes
//!
//! Bit-exact by construction: every number is a small integer and every reward is one of
//! -1, 0, 1 or 1.5, computed as Gymnasium computes them. Gymnasium draws with numpy's
//! `np_random.choice(deck)`, so the cards of a seed differ between the two. The fixture
//! (`tests/fixtures/gymnasium/Blackjack-v1.traj.jsonl`) therefore records each episode's
//! cards in the order they were drawn, and [`Env::set_state`](super::Env::set_state) accepts
//! a scripted deck: `EnvState::Continuous` holds the player's cards, a 0, the dealer's cards,
//! a 0, and cards still to draw. With both hands empty it deals from the script as `reset`
//! does; later draws take the script's cards first, then the generator's.

use std::collections::VecDeque;

use rand::RngExt;

use super::registry::{KwargReader, Kwargs, Registered};
use super::{
    Dynamics, EnvError, EnvSpec, EnvState, GymEnv, Obs, Rng, Space, StateLayout, SuccessRule, View,
};

/// The infinite deck's faces: an ace is 1, face cards are 10.
const DECK: [u8; 13] = [1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 10, 10, 10];
/// Player sums 0..31, dealer cards 0..10, usable ace or not.
pub const SUMS: usize = 32;
pub const DEALER: usize = 11;
pub const N_STATES: usize = SUMS * DEALER * 2;

/// The state index of an observation `(player_sum, dealer_card, usable_ace)`.
pub fn encode(sum: usize, dealer: usize, ace: bool) -> usize {
    (sum * DEALER + dealer) * 2 + usize::from(ace)
}

/// `(player_sum, dealer_card, usable_ace)` of a state index.
pub fn decode(s: usize) -> (usize, usize, bool) {
    (s / (2 * DEALER), (s / 2) % DEALER, s % 2 == 1)
}

/// Whether the optimal policy of Sutton and Barto's Figure 5.2 (found by Monte Carlo ES)
/// sticks at `sum` (12-21) against the dealer's `dealer` card (1 = ace, ..., 10): with a usable
/// ace it sticks from 19, and at 18 against 2 to 8; without one it sticks from 17, from 13
/// against 2 and 3, and from 12 against 4 to 6. The screen and the preset's test hold a learned
/// policy against it.
pub fn figure_5_2_sticks(sum: usize, dealer: usize, usable_ace: bool) -> bool {
    if usable_ace {
        return sum >= 19 || (sum == 18 && (2..=8).contains(&dealer));
    }
    match dealer {
        2 | 3 => sum >= 13,
        4..=6 => sum >= 12,
        _ => sum >= 17,
    }
}

fn usable_ace(hand: &[u8]) -> bool {
    let sum: u32 = hand.iter().map(|&c| u32::from(c)).sum();
    hand.contains(&1) && sum + 10 <= 21
}

fn sum_hand(hand: &[u8]) -> u32 {
    let sum: u32 = hand.iter().map(|&c| u32::from(c)).sum();
    if usable_ace(hand) { sum + 10 } else { sum }
}

fn is_bust(hand: &[u8]) -> bool {
    sum_hand(hand) > 21
}

fn score(hand: &[u8]) -> u32 {
    if is_bust(hand) { 0 } else { sum_hand(hand) }
}

fn is_natural(hand: &[u8]) -> bool {
    hand.len() == 2 && hand.contains(&1) && hand.contains(&10)
}

pub struct Blackjack {
    player: Vec<u8>,
    dealer: Vec<u8>,
    sab: bool,
    natural: bool,
    /// Cards to draw before the generator's (a replayed episode's).
    script: VecDeque<u8>,
}

impl Blackjack {
    /// Makes `Blackjack-v1` with Gymnasium's `sab` and `natural`.
    pub fn make(reg: &Registered, kwargs: &Kwargs) -> Result<GymEnv<Blackjack>, EnvError> {
        let id = reg.id;
        let args = KwargReader::new(id, kwargs, &["natural", "sab"])?;
        let natural = args.bool("natural", false)?;
        let sab = args.bool("sab", false)?;
        let spec = EnvSpec {
            id: id.to_string(),
            kwargs: args.resolved(),
            observation_space: Space::Discrete(N_STATES),
            action_space: Space::Discrete(2),
            action_names: vec!["stick", "hit"],
            obs_names: vec!["state"],
            max_episode_steps: reg.max_episode_steps,
            reward_threshold: reg.reward_threshold,
            success: SuccessRule::TerminatedWithReward,
            penalty_reward: None,
            states: StateLayout::Blackjack,
        };
        let dynamics = Blackjack {
            player: Vec::new(),
            dealer: Vec::new(),
            sab,
            natural,
            script: VecDeque::new(),
        };
        Ok(GymEnv::new(dynamics, spec))
    }

    fn draw(&mut self, rng: &mut Rng) -> u8 {
        self.script
            .pop_front()
            .unwrap_or_else(|| DECK[rng.random_range(0..DECK.len())])
    }

    fn deal(&mut self, rng: &mut Rng) -> Obs {
        self.player.clear();
        self.dealer.clear();
        let d = [self.draw(rng), self.draw(rng)];
        let p = [self.draw(rng), self.draw(rng)];
        self.dealer.extend(d);
        self.player.extend(p);
        self.obs()
    }

    fn obs(&self) -> Obs {
        let sum = (sum_hand(&self.player) as usize).min(SUMS - 1);
        let dealer = self.dealer.first().map_or(0, |&c| c as usize);
        Obs::Discrete(encode(sum, dealer, usable_ace(&self.player)))
    }
}

impl Dynamics for Blackjack {
    const ACTIONS: usize = 2;

    fn reset(&mut self, rng: &mut Rng) -> Obs {
        self.deal(rng)
    }

    fn step(&mut self, action: usize, rng: &mut Rng) -> (Obs, f64, bool) {
        if action == 1 {
            let card = self.draw(rng);
            self.player.push(card);
            return if is_bust(&self.player) {
                (self.obs(), -1.0, true)
            } else {
                (self.obs(), 0.0, false)
            };
        }
        while sum_hand(&self.dealer) < 17 {
            let card = self.draw(rng);
            self.dealer.push(card);
        }
        let (p, d) = (score(&self.player), score(&self.dealer));
        let mut reward = f64::from(u8::from(p > d)) - f64::from(u8::from(p < d));
        if self.sab && is_natural(&self.player) && !is_natural(&self.dealer) {
            reward = 1.0;
        } else if !self.sab && self.natural && is_natural(&self.player) && reward == 1.0 {
            reward = 1.5;
        }
        (self.obs(), reward, true)
    }

    fn state(&self) -> EnvState {
        let mut v: Vec<f64> = self.player.iter().map(|&c| f64::from(c)).collect();
        v.push(0.0);
        v.extend(self.dealer.iter().map(|&c| f64::from(c)));
        v.push(0.0);
        v.extend(self.script.iter().map(|&c| f64::from(c)));
        EnvState::Continuous(v)
    }

    fn set_state(&mut self, state: &EnvState) -> Result<Obs, EnvError> {
        let bad = |problem: String| EnvError::BadState {
            env: "Blackjack".into(),
            problem,
        };
        let EnvState::Continuous(v) = state else {
            return Err(bad(
                "expects the player's cards, 0, the dealer's cards, 0, and cards to draw".into(),
            ));
        };
        let mut parts: Vec<Vec<u8>> = vec![Vec::new()];
        for &x in v {
            if x == 0.0 {
                parts.push(Vec::new());
            } else if x.fract() == 0.0 && (1.0..=10.0).contains(&x) {
                if let Some(last) = parts.last_mut() {
                    last.push(x as u8);
                }
            } else {
                return Err(bad(format!("{x} is not a card (1 to 10)")));
            }
        }
        if parts.len() != 3 {
            return Err(bad(format!(
                "expects three lists (player, dealer, deck) separated by 0, got {}",
                parts.len()
            )));
        }
        let script = parts.pop().unwrap_or_default();
        let dealer = parts.pop().unwrap_or_default();
        let player = parts.pop().unwrap_or_default();
        self.script = script.into();
        if player.is_empty() && dealer.is_empty() {
            // A deal from the script, as a reset makes it; no generator is needed for it.
            if self.script.len() < 4 {
                return Err(bad("a deal needs four cards to draw".into()));
            }
            let mut unused = <Rng as rand::SeedableRng>::seed_from_u64(0);
            return Ok(self.deal(&mut unused));
        }
        if player.len() < 2 || dealer.len() < 2 {
            return Err(bad("each hand holds at least two cards".into()));
        }
        self.player = player;
        self.dealer = dealer;
        Ok(self.obs())
    }

    fn view(&self) -> View {
        View::Blackjack {
            player: self.player.clone(),
            dealer: self.dealer.clone(),
            player_sum: sum_hand(&self.player),
            dealer_sum: sum_hand(&self.dealer),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sums_count_one_ace_as_eleven_when_it_fits() {
        assert_eq!(sum_hand(&[1, 6]), 17);
        assert!(usable_ace(&[1, 6]));
        assert_eq!(sum_hand(&[1, 6, 10]), 17);
        assert!(!usable_ace(&[1, 6, 10]));
        assert_eq!(sum_hand(&[1, 1]), 12);
        assert!(is_natural(&[10, 1]) && !is_natural(&[10, 1, 10]));
        assert_eq!(score(&[10, 10, 5]), 0);
        for s in 0..N_STATES {
            let (a, b, c) = decode(s);
            assert_eq!(encode(a, b, c), s);
        }
    }
}
