//! # CartPole-v1 (and CartPole-v0)
//!
//! A pole hinged on a cart that moves on a frictionless track. v0 and v1 are the
//! same class. They differ only in the time limit (200 vs 500) and the reward
//! threshold.
//!
//! **Action space** `Discrete(2)`: 0 = push left (force −10), 1 = push right
//! (force +10).
//!
//! **State** (f64): `[x, x_dot, theta, theta_dot]`. θ = 0 is upright. Positive θ
//! leans the pole to the right. A push to the right (action 1) makes θ̈ more
//! negative.
//!
//! **Observation** `Box(4,) float32` = the state rounded to f32. Bounds as
//! float32: low = −high, high = `[4.8, +inf, 0.41887903, +inf]`. Here 4.8 = 2 ×
//! x-threshold and 0.41887903 = 2 × θ-threshold rounded to f32. These bounds are
//! informational: the terminal observation can lie outside them.
//!
//! **Constants** (all f64):
//!
//! | name | value | note |
//! | --- | --- | --- |
//! | gravity | 9.8 | |
//! | masscart | 1.0 | |
//! | masspole | 0.1 | |
//! | total_mass | masspole + masscart = 1.1 | the f64 sum equals the literal 1.1 |
//! | length | 0.5 | half the pole length |
//! | polemass_length | masspole × length = 0.05 | equals the literal 0.05 |
//! | force_mag | 10.0 | |
//! | tau | 0.02 | seconds per step |
//! | integrator | "euler" (explicit) | the semi-implicit alternative is unused |
//! | theta_threshold | `12 * 2 * π / 360` evaluated as `((12·2)·π)/360` = **0.20943951023931953** (bits 0x3FCACEE9F37BEBD5) | **not** `12f64.to_radians()`, which gives …956 (one ulp more) |
//! | x_threshold | 2.4 | |
//!
//! **step(action)**, starting from state `(x, x_dot, θ, θ_dot)`:
//!
//! ```text
//! force    = +10.0 if action == 1 else -10.0
//! c        = cos(θ)                     # glibc cos, on the OLD θ
//! s        = sin(θ)
//! temp     = (force + (0.05 * (θ_dot * θ_dot)) * s) / 1.1
//! thetaacc = (9.8 * s - c * temp) / (0.5 * (4.0/3.0 - (0.1 * (c * c)) / 1.1))
//! xacc     = temp - ((0.05 * thetaacc) * c) / 1.1
//! x'       = x     + 0.02 * x_dot       # explicit Euler: positions use the OLD velocities
//! x_dot'   = x_dot + 0.02 * xacc
//! θ'       = θ     + 0.02 * θ_dot
//! θ_dot'   = θ_dot + 0.02 * thetaacc
//! ```
//!
//! `4.0/3.0` is the f64 quotient 1.3333333333333333. The squares here are exact
//! products `v*v` (Gymnasium uses `np.square`). Do **not** use `pow` in
//! CartPole; compare Acrobot below. In words: `temp = (force + pml·θ̇²·sinθ)/M`,
//! `θ̈ = (g·sinθ − cosθ·temp) / (l·(4/3 − m_p·cos²θ/M))`,
//! `ẍ = temp − pml·θ̈·cosθ/M`. Only the grouping shown above is bit-exact.
//!
//! * **terminated** = `x' < -2.4 || x' > 2.4 || θ' < -θ_thr || θ' > θ_thr` (strict
//!   inequalities on the new f64 state). A state exactly at ±2.4 or exactly at
//!   ±θ_thr is *not* terminal.
//! * **reward** = 1.0 on every step, including the terminating one. Gymnasium
//!   gives 0.0 for steps taken after termination, with a warning. Its optional
//!   `sutton_barto_reward=True` gives 0 per step and −1 on termination. Neither
//!   appears in the fixtures.
//! * **observation** = `[x', x_dot', θ', θ_dot'] as f32`.
//!
//! **reset**: the four components are i.i.d. uniform on [−0.05, 0.05) (f64).
//! Gymnasium accepts `options={"low": a, "high": b}` to change the range. The
//! observation is the state rounded to f32.
//!
//! ---
//!
//! ## Implementation notes
//!
//! CartPole-v1 / CartPole-v0: explicit Euler, f64 state, f32 observation.
//!
//! The expression grouping below is the one that reproduces Gymnasium bit for bit; do not
//! "simplify" it.

use rand::distr::{Distribution, Uniform};

use super::error::expect_continuous;
use super::registry::{KwargReader, Kwargs, Registered};
use super::{
    BoxObs, Dynamics, EnvError, EnvSpec, EnvState, GymEnv, Obs, Rng, Space, SuccessRule,
    TabularModel, View,
};

const GRAVITY: f64 = 9.8;
const TOTAL_MASS: f64 = 1.1;
const POLEMASS_LENGTH: f64 = 0.05;
const FORCE_MAG: f64 = 10.0;
const TAU: f64 = 0.02;
const X_THRESHOLD: f64 = 2.4;

/// `12 * 2 * pi / 360` evaluated left to right, one ulp below `12f64.to_radians()`.
pub const THETA_THRESHOLD: f64 = 12.0 * 2.0 * std::f64::consts::PI / 360.0;

pub struct CartPole {
    state: [f64; 4],
    steps_beyond_terminated: Option<u32>,
    sutton_barto_reward: bool,
    /// The reward of a step that does not terminate (1, or 0 with `sutton_barto_reward`).
    alive_reward: f64,
    /// Gymnasium's reset range (its `options` low/high), drawn per component.
    reset: Uniform<f64>,
}

impl CartPole {
    /// Makes `CartPole-v1` (500 steps) or `CartPole-v0` (200 steps) with Gymnasium's kwargs
    /// (`sutton_barto_reward`), plus `reset_low`/`reset_high` for Gymnasium's reset options.
    pub fn make(reg: &Registered, kwargs: &Kwargs) -> Result<GymEnv<CartPole>, EnvError> {
        let id = reg.id;
        let args = KwargReader::new(
            id,
            kwargs,
            &["sutton_barto_reward", "reset_low", "reset_high"],
        )?;
        let sutton_barto_reward = args.bool("sutton_barto_reward", false)?;
        let reset = args.range("reset_low", "reset_high", -0.05, 0.05)?;
        let high = [
            (X_THRESHOLD * 2.0) as f32,
            f32::INFINITY,
            (THETA_THRESHOLD * 2.0) as f32,
            f32::INFINITY,
        ];
        let spec = EnvSpec {
            id: id.to_string(),
            kwargs: args.resolved(),
            observation_space: Space::Box {
                low: high.iter().map(|h| -h).collect(),
                high: high.to_vec(),
            },
            action_space: Space::Discrete(2),
            action_names: vec!["left", "right"],
            obs_names: vec!["x", "x_dot", "theta", "theta_dot"],
            max_episode_steps: reg.max_episode_steps,
            // Sutton and Barto's reward is 0 a step, -1 at the end: its threshold is 0.
            reward_threshold: if sutton_barto_reward {
                Some(0.0)
            } else {
                reg.reward_threshold
            },
            success: SuccessRule::Survived,
            penalty_reward: None,
            states: super::StateLayout::None,
        };
        let dynamics = CartPole {
            state: [0.0; 4],
            steps_beyond_terminated: None,
            sutton_barto_reward,
            alive_reward: if sutton_barto_reward { 0.0 } else { 1.0 },
            reset,
        };
        Ok(GymEnv::new(dynamics, spec))
    }

    /// The reward of a terminating step, and of the undefined steps after it (Gymnasium: 0,
    /// or -1 with `sutton_barto_reward`). Kept out of line: it runs once per episode.
    #[cold]
    fn terminal_reward(&mut self) -> f64 {
        let first = self.steps_beyond_terminated.is_none();
        self.steps_beyond_terminated = Some(self.steps_beyond_terminated.map_or(0, |n| n + 1));
        match (self.sutton_barto_reward, first) {
            (true, _) => -1.0,
            (false, true) => 1.0,
            (false, false) => 0.0,
        }
    }

    #[inline]
    fn obs(&self) -> Obs {
        Obs::Box(BoxObs::from_f64(&self.state))
    }
}

impl Dynamics for CartPole {
    const ACTIONS: usize = 2;

    fn reset(&mut self, rng: &mut Rng) -> Obs {
        for v in &mut self.state {
            *v = self.reset.sample(rng);
        }
        self.steps_beyond_terminated = None;
        self.obs()
    }

    #[inline(always)]
    fn step(&mut self, action: usize, _rng: &mut Rng) -> (Obs, f64, bool) {
        let [x, x_dot, theta, theta_dot] = self.state;
        let force = if action == 1 { FORCE_MAG } else { -FORCE_MAG };
        let costheta = theta.cos();
        let sintheta = theta.sin();
        let temp = (force + (POLEMASS_LENGTH * (theta_dot * theta_dot)) * sintheta) / TOTAL_MASS;
        let thetaacc = (GRAVITY * sintheta - costheta * temp)
            / (0.5 * (4.0 / 3.0 - (0.1 * (costheta * costheta)) / TOTAL_MASS));
        let xacc = temp - ((POLEMASS_LENGTH * thetaacc) * costheta) / TOTAL_MASS;
        let x = x + TAU * x_dot;
        let x_dot = x_dot + TAU * xacc;
        let theta = theta + TAU * theta_dot;
        let theta_dot = theta_dot + TAU * thetaacc;
        self.state = [x, x_dot, theta, theta_dot];

        // Written as Gymnasium writes it: a NaN state is not terminal, `!contains` would say it is.
        #[allow(clippy::manual_range_contains)]
        let terminated = x < -X_THRESHOLD
            || x > X_THRESHOLD
            || theta < -THETA_THRESHOLD
            || theta > THETA_THRESHOLD;
        let reward = if terminated {
            self.terminal_reward()
        } else {
            self.alive_reward
        };
        (self.obs(), reward, terminated)
    }

    fn state(&self) -> EnvState {
        EnvState::Continuous(self.state.to_vec())
    }

    fn set_state(&mut self, state: &EnvState) -> Result<Obs, EnvError> {
        self.state = expect_continuous::<4>("CartPole", state)?;
        self.steps_beyond_terminated = None;
        Ok(self.obs())
    }

    fn view(&self) -> View {
        View::CartPole {
            x: self.state[0],
            theta: self.state[2],
            x_threshold: X_THRESHOLD,
            theta_threshold: THETA_THRESHOLD,
        }
    }

    fn model(&self) -> Option<&TabularModel> {
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::env::{Env, make};

    #[test]
    fn threshold_is_the_computed_constant_not_to_radians() {
        assert_eq!(THETA_THRESHOLD.to_bits(), 0x3FCACEE9F37BEBD5);
        assert_ne!(THETA_THRESHOLD, 12f64.to_radians());
    }

    #[test]
    fn reset_draws_each_component_in_gymnasium_range() {
        let mut env = make("CartPole-v1", &Kwargs::new()).unwrap();
        let mut seen_negative = false;
        for seed in 0..200 {
            let obs = env.reset(Some(seed));
            let EnvState::Continuous(s) = env.state() else {
                panic!("continuous")
            };
            for (v, o) in s.iter().zip(obs.as_box().unwrap()) {
                assert!((-0.05..0.05).contains(v), "{v}");
                assert_eq!(*v as f32, *o);
                seen_negative |= *v < 0.0;
            }
        }
        assert!(seen_negative);
        // Same seed, same start; no seed continues the stream.
        let a = env.reset(Some(3));
        assert_eq!(env.reset(Some(3)), a);
        assert_ne!(env.reset(None), a);
    }

    #[test]
    fn reward_after_termination_is_zero_and_truncation_comes_at_the_limit() {
        let mut env = make("CartPole-v0", &Kwargs::new()).unwrap();
        env.reset(Some(1));
        let mut step = env.step(1);
        while !step.terminated {
            step = env.step(1);
        }
        assert_eq!(step.reward, 1.0);
        let after = env.step(1);
        assert!(after.terminated);
        assert_eq!(after.reward, 0.0);

        // Balancing at the upright equilibrium never terminates: truncated exactly at 200.
        env.set_state(&EnvState::Continuous(vec![0.0; 4])).unwrap();
        for t in 1..=200 {
            let s = env.step(t % 2);
            assert_eq!(s.truncated, t >= 200, "step {t}");
        }
        assert_eq!(env.elapsed_steps(), 200);
    }

    #[test]
    fn bad_state_is_an_error() {
        let mut env = make("CartPole-v1", &Kwargs::new()).unwrap();
        assert!(env.set_state(&EnvState::Continuous(vec![0.0; 3])).is_err());
        assert!(env.set_state(&EnvState::Discrete(0)).is_err());
        assert!(
            env.set_state(&EnvState::Continuous(vec![f64::NAN, 0.0, 0.0, 0.0]))
                .is_err()
        );
    }
}
