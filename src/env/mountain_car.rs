//! # MountainCar-v0
//!
//! A car in a valley (height ∝ sin 3x) must rock back and forth to reach the
//! flag at x ≥ 0.5.
//!
//! **Action space** `Discrete(3)`: 0 = accelerate left, 1 = no push,
//! 2 = accelerate right.
//!
//! **State** (f64): `(position, velocity)`. **Observation**
//! `Box(2,) float32`, low = `[-1.2, -0.07]`, high = `[0.6, 0.07]` (as f32), equal
//! to the state rounded to f32.
//!
//! **Constants**: min_position −1.2, max_position 0.6, max_speed 0.07,
//! goal_position 0.5, goal_velocity 0 (a `gym.make` kwarg, default 0), force
//! 0.001, gravity 0.0025.
//!
//! **step(action)** from `(p, v)`:
//!
//! ```text
//! inc = ((action - 1) as f64) * 0.001 + cos(3.0 * p) * (-0.0025)   # glibc cos, OLD position
//! v   = v + inc                         # add the COMBINED increment (see note)
//! v   = clamp(v, -0.07, 0.07)           # = min(max(v, -0.07), 0.07)
//! p   = p + v                           # uses the clipped NEW velocity
//! p   = clamp(p, -1.2, 0.6)
//! if p == -1.2 && v < 0.0 { v = 0.0 }   # inelastic left wall
//! terminated = p >= 0.5 && v >= 0.0     # 0.0 = goal_velocity
//! reward = -1.0                         # every step, including the terminating one
//! obs = [p as f32, v as f32]
//! ```
//!
//! Notes:
//!
//! * The increment is formed first and then added once. Computing
//!   `v + (a−1)·force − cos(3p)·gravity` as two separate additions rounds
//!   differently. Negating the constant first (`cos(3p) * (-0.0025)`) is
//!   identical to `-(cos(3p) * 0.0025)`.
//! * The order is: velocity update, **velocity clip**, position update,
//!   **position clip**, wall rule. The wall rule compares the *clipped* position
//!   with `==`. It therefore also fires when `p + v` lands exactly on −1.2
//!   without any clipping. Only a negative velocity is zeroed. The right end
//!   (0.6) is clipped but never zeroes the velocity. In practice the goal test
//!   fires first there.
//! * Termination needs **both** `p >= 0.5` and `v >= 0`. A car past the flag
//!   but moving left is not done. Position exactly 0.5 with velocity exactly 0.0
//!   *is* done.
//! * When Gymnasium applies the wall rule, the velocity it stores is the Python
//!   integer 0. Numerically that is +0.0. The fixtures write it as `0.0`.
//!
//! **reset**: position uniform on [−0.6, −0.4), velocity 0.0. Gymnasium's
//! docstring claims −0.5 for the upper bound; the code uses −0.4. `options`
//! low/high override the position range.
//!
//! ---
//!
//! ## Implementation notes
//!
//! MountainCar-v0: the increment is formed once, then added; velocity is
//! clipped before the car moves; the left wall stops the car.

use rand::distr::{Distribution, Uniform};

use super::error::expect_continuous;
use super::registry::{KwargReader, Kwargs, Registered};
use super::{
    BoxObs, Dynamics, EnvError, EnvSpec, EnvState, GymEnv, Obs, Rng, Space, SuccessRule, View,
};

pub const MIN_POSITION: f64 = -1.2;
pub const MAX_POSITION: f64 = 0.6;
pub const MAX_SPEED: f64 = 0.07;
pub const GOAL_POSITION: f64 = 0.5;
const FORCE: f64 = 0.001;
const GRAVITY: f64 = 0.0025;

pub struct MountainCar {
    position: f64,
    velocity: f64,
    goal_velocity: f64,
    /// Gymnasium's reset range (its `options` low/high), drawn per component.
    reset: Uniform<f64>,
}

impl MountainCar {
    /// Makes `MountainCar-v0` with Gymnasium's `goal_velocity`, plus `reset_low`/`reset_high`
    /// for the reset options.
    pub fn make(reg: &Registered, kwargs: &Kwargs) -> Result<GymEnv<MountainCar>, EnvError> {
        let id = reg.id;
        let args = KwargReader::new(id, kwargs, &["goal_velocity", "reset_low", "reset_high"])?;
        let goal_velocity = args.f64("goal_velocity", 0.0)?;
        let reset = args.range("reset_low", "reset_high", -0.6, -0.4)?;
        let spec = EnvSpec {
            id: id.to_string(),
            kwargs: args.resolved(),
            observation_space: Space::Box {
                low: vec![MIN_POSITION as f32, -MAX_SPEED as f32],
                high: vec![MAX_POSITION as f32, MAX_SPEED as f32],
            },
            action_space: Space::Discrete(3),
            action_names: vec!["left", "none", "right"],
            obs_names: vec!["position", "velocity"],
            max_episode_steps: reg.max_episode_steps,
            reward_threshold: reg.reward_threshold,
            success: SuccessRule::Terminated,
            penalty_reward: None,
            states: super::StateLayout::None,
        };
        let dynamics = MountainCar {
            position: -0.5,
            velocity: 0.0,
            goal_velocity,
            reset,
        };
        Ok(GymEnv::new(dynamics, spec))
    }

    #[inline]
    fn obs(&self) -> Obs {
        Obs::Box(BoxObs::new(&[self.position as f32, self.velocity as f32]))
    }
}

impl Dynamics for MountainCar {
    const ACTIONS: usize = 3;

    fn reset(&mut self, rng: &mut Rng) -> Obs {
        self.position = self.reset.sample(rng);
        self.velocity = 0.0;
        self.obs()
    }

    #[inline(always)]
    fn step(&mut self, action: usize, _rng: &mut Rng) -> (Obs, f64, bool) {
        let inc = (action as f64 - 1.0) * FORCE + (3.0 * self.position).cos() * (-GRAVITY);
        let mut velocity = (self.velocity + inc).clamp(-MAX_SPEED, MAX_SPEED);
        let position = (self.position + velocity).clamp(MIN_POSITION, MAX_POSITION);
        if position == MIN_POSITION && velocity < 0.0 {
            velocity = 0.0;
        }
        self.position = position;
        self.velocity = velocity;
        let terminated = position >= GOAL_POSITION && velocity >= self.goal_velocity;
        (self.obs(), -1.0, terminated)
    }

    fn state(&self) -> EnvState {
        EnvState::Continuous(vec![self.position, self.velocity])
    }

    fn set_state(&mut self, state: &EnvState) -> Result<Obs, EnvError> {
        [self.position, self.velocity] = expect_continuous::<2>("MountainCar", state)?;
        Ok(self.obs())
    }

    fn view(&self) -> View {
        View::MountainCar {
            position: self.position,
            velocity: self.velocity,
            min: MIN_POSITION,
            max: MAX_POSITION,
            goal: GOAL_POSITION,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::env::{Env, make};

    #[test]
    fn reset_position_in_gymnasium_code_range_with_zero_velocity() {
        let mut env = make("MountainCar-v0", &Kwargs::new()).unwrap();
        let (mut lo, mut hi) = (f64::MAX, f64::MIN);
        for seed in 0..500 {
            env.reset(Some(seed));
            let EnvState::Continuous(s) = env.state() else {
                panic!()
            };
            assert!((-0.6..-0.4).contains(&s[0]), "{}", s[0]);
            assert_eq!(s[1], 0.0);
            lo = lo.min(s[0]);
            hi = hi.max(s[0]);
        }
        // The code's range (-0.4), not the docstring's (-0.5).
        assert!(hi > -0.45 && lo < -0.55, "{lo}..{hi}");
    }

    #[test]
    fn left_wall_stops_the_car_and_idling_truncates_at_200() {
        let mut env = make("MountainCar-v0", &Kwargs::new()).unwrap();
        env.set_state(&EnvState::Continuous(vec![-1.19, -0.05]))
            .unwrap();
        let s = env.step(0);
        assert_eq!(env.state(), EnvState::Continuous(vec![-1.2, 0.0]));
        assert_eq!(s.reward, -1.0);
        env.reset(Some(0));
        let last = (0..200).map(|_| env.step(1)).last().unwrap();
        assert!(last.truncated && !last.terminated);
    }

    #[test]
    fn goal_needs_position_and_non_negative_velocity_and_stepping_on_is_allowed() {
        let mut env = make("MountainCar-v0", &Kwargs::new()).unwrap();
        env.set_state(&EnvState::Continuous(vec![0.49, 0.02]))
            .unwrap();
        let s = env.step(2);
        assert!(s.terminated);
        // Gymnasium leaves stepping past the end undefined but allowed; the dynamics go on.
        let again = env.step(2);
        assert_eq!(again.reward, -1.0);
        let mut kw = Kwargs::new();
        kw.insert("goal_velocity".into(), serde_json::json!(0.05));
        let mut env = make("MountainCar-v0", &kw).unwrap();
        env.set_state(&EnvState::Continuous(vec![0.49, 0.02]))
            .unwrap();
        assert!(!env.step(2).terminated);
    }
}
