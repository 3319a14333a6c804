//! # Acrobot-v1
//!
//! Two links chained from a fixed pivot, with torque applied only at the middle
//! joint. The goal is to swing the tip above a line one link length above the
//! pivot.
//!
//! **Action space** `Discrete(3)`: torque = `[-1.0, 0.0, +1.0][action]`.
//!
//! **State** (f64 after the first step): `[θ1, θ2, ω1, ω2]`. θ1 is the angle of
//! link 1 from straight down. θ2 is the angle of link 2 relative to link 1. Both
//! are kept in [−π, π].
//!
//! **Observation** `Box(6,) float32`:
//! `[cos θ1, sin θ1, cos θ2, sin θ2, ω1, ω2]`, each computed in f64 and then
//! rounded to f32. Bounds (float32): high = `[1, 1, 1, 1, 4π, 9π]` =
//! `[1,1,1,1,12.566371,28.274334]`, low = −high.
//!
//! **Constants**: dt = 0.2; link lengths l1 = l2 = 1.0; masses m1 = m2 = 1.0;
//! centre-of-mass positions lc1 = lc2 = 0.5; moments of inertia I1 = I2 = 1.0;
//! g = 9.8; MAX_VEL_1 = 4·π = 12.566370614359172; MAX_VEL_2 = 9·π =
//! 28.274333882308138. The model is **"book"** (Sutton & Barto / Java variant),
//! not "nips". `torque_noise_max` = 0.0, so no noise is ever drawn.
//!
//! **Derivative function** `f(y)` for `y = [θ1, θ2, ω1, ω2, a]` (`a` = torque).
//! All values are f64. Folding in the unit masses and lengths only removes
//! multiplications by exactly 1.0, which change nothing. The remaining constants
//! are exactly the ones shown, with the grouping shown:
//!
//! ```text
//! c2   = cos(θ2);  s2 = sin(θ2)
//! d1   = ((0.25 + (1.25 + c2)) + 1.0) + 1.0
//! d2   = (0.25 + 0.5 * c2) + 1.0
//! phi2 = 4.9 * cos((θ1 + θ2) - PI_2)                 # PI_2 = π/2 = 1.5707963267948966
//! phi1 = (((-0.5 * POW2(ω2)) * s2) - ((ω2 * ω1) * s2))
//!        + 14.700000000000001 * cos(θ1 - PI_2)
//!        + phi2                                       # left to right: ((A - B) + C) + phi2
//! ddθ2 = (((a + (d2 / d1) * phi1) - (0.5 * POW2(ω1)) * s2) - phi2)
//!        / (1.25 - POW2(d2) / d1)
//! ddθ1 = (-(d2 * ddθ2 + phi1)) / d1
//! f(y) = [ω1, ω2, ddθ1, ddθ2, 0.0]
//! ```
//!
//! * `14.700000000000001` is `(m1·lc1 + m2·l1)·g = 1.5 * 9.8` evaluated in f64
//!   (bits 0x402D666666666667). It is **not** the literal 14.7. `4.9` is
//!   `0.5 * 9.8`, which does equal the literal 4.9.
//! * The gravity terms use `cos(angle − π/2)`, with the subtraction rounded
//!   first. Do not replace them with `sin(angle)`.
//! * **POW2(v) must be the C library `pow(v, 2.0)`, not `v*v`.** Gymnasium writes
//!   `dtheta1**2`, `dtheta2**2` and `d2**2` on numpy float64 scalars, and numpy
//!   evaluates a scalar `**` by calling C `pow`. glibc's `pow(v, 2.0)` differs
//!   from the correctly rounded `v*v` for roughly 1 in 1,200 inputs, and those
//!   1-ulp differences grow over a 500-step episode (see the gotchas in the `env` module documentation). The other squares
//!   (lc1², l1², lc2²) are of exact constants and fold to 0.25 / 1.0 / 1.25 as
//!   shown.
//!
//! **Integration.** Gymnasium calls its `rk4(derivs, y0, [0, dt])` with the
//! 5-vector `y0 = [θ1, θ2, ω1, ω2, torque]` and keeps only the final row's first
//! four entries. With times `[0, 0.2]` this is exactly one classic RK4 step of
//! size `dt = 0.2 - 0 = 0.2`:
//!
//! ```text
//! h  = dt / 2.0                          # 0.1
//! k1 = f(y0)
//! k2 = f(y0 + h * k1)                    # element-wise: y0[i] + (h * k1[i])
//! k3 = f(y0 + h * k2)
//! k4 = f(y0 + dt * k3)
//! y1[i] = y0[i] + (dt / 6.0) * (((k1[i] + 2.0*k2[i]) + 2.0*k3[i]) + k4[i])
//! ```
//!
//! `dt / 6.0` is the f64 quotient 0.03333333333333333, computed once. The
//! torque entry has derivative 0.0, so it stays exactly equal to the torque in
//! every stage. After the step:
//!
//! ```text
//! θ1' = wrap(y1[0]);  θ2' = wrap(y1[1])
//! ω1' = bound(y1[2], -4π, 4π);  ω2' = bound(y1[3], -9π, 9π)
//! wrap(x):  d = π - (-π)  (= 2π, 6.283185307179586)
//!           while x > π:  x = x - d
//!           while x < -π: x = x + d          # loops: angles far outside wrap several times
//! bound(x, lo, hi) = min(max(x, lo), hi)
//! terminated = (-cos(θ1')) - cos(θ2' + θ1') > 1.0     # tip height above the bar
//! reward     = 0.0 if terminated else -1.0
//! obs        = [cos θ1', sin θ1', cos θ2', sin θ2', ω1', ω2']  each `as f32`
//! ```
//!
//! Wrap and bound run **after** integration, so the RK4 stages may see angles
//! outside [−π, π] and velocities beyond the bounds. Termination and the
//! observation use the wrapped and bounded state.
//!
//! **reset**: the four components are uniform on [−0.1, 0.1) (`options` can
//! override), **then rounded to float32**. Until the first step the internal
//! state is a float32 array. The first `step()` promotes it to f64 with no
//! change in value, so a Rust implementation can keep f64 state that holds
//! f32-representable values. The very first observation after a real reset is
//! computed by numpy in **float32** precision: numpy's own float32 cos/sin of
//! the f32 angles. Its values differ in the last f32 bit from
//! `(cos(x as f64)) as f32` for roughly 0.03–0.07 % of arguments (measured on
//! 10⁶ draws). This affects only the reset observation, which cannot be
//! replayed anyway. The fixtures set f64 start states and record `start_obs`
//! computed in f64 and then cast. For every fixture start state this equals
//! what Gymnasium's observation function returns.
//!
//! ---
//!
//! ## Implementation notes
//!
//! Acrobot-v1: the "book" dynamics, one classic RK4 step of 0.2 s, angles
//! wrapped and velocities bounded only after the whole step.
//!
//! The squares of velocities and of `d2` go through the C library's `pow`, as numpy's scalar
//! `**` does; `x * x` differs in the last bit for about one input in 1,200 and the difference
//! grows over an episode.

use std::f64::consts::PI;
use std::hint::black_box;

use rand::distr::{Distribution, Uniform};

use super::error::expect_continuous;
use super::registry::{KwargReader, Kwargs, Registered};
use super::{
    BoxObs, Dynamics, EnvError, EnvSpec, EnvState, GymEnv, Obs, Rng, Space, SuccessRule, View,
};

const DT: f64 = 0.2;
const MAX_VEL_1: f64 = 4.0 * PI;
const MAX_VEL_2: f64 = 9.0 * PI;
const PI_2: f64 = PI / 2.0;
/// `(m1 * lc1 + m2 * l1) * g` = `1.5 * 9.8` in f64, which is not the literal 14.7.
const GRAVITY_1: f64 = 1.5 * 9.8;
/// `m2 * lc2 * g` = `0.5 * 9.8`.
const GRAVITY_2: f64 = 0.5 * 9.8;
const TORQUES: [f64; 3] = [-1.0, 0.0, 1.0];

pub struct Acrobot {
    state: [f64; 4],
    /// Gymnasium's reset range (its `options` low/high), drawn per component.
    reset: Uniform<f64>,
}

/// The C library's `pow(v, 2.0)`; `black_box` keeps LLVM from rewriting it into `v * v`.
#[inline(never)]
fn libc_pow2(v: f64) -> f64 {
    v.powf(black_box(2.0))
}

/// Bit for bit the C library's `pow(v, 2.0)`, without calling it when the answer is certain.
///
/// glibc's `pow` is accurate to 0.54 ulp in the worst case (its source says so), so when the
/// exact square lies within 0.4 ulp of the rounded product `v * v`, no other double is within
/// 0.54 ulp of it and `pow` must return that product. The exact error of the product comes from
/// Dekker's splitting (no FMA, so no call either). Near a rounding boundary, at a power of two
/// or at extreme magnitudes, the real `pow` is called. About four calls in five are saved.
#[inline(always)]
fn pow2(v: f64) -> f64 {
    let a = v.abs();
    if !(1e-140..=1e140).contains(&a) {
        return libc_pow2(v);
    }
    let p = v * v;
    let c = 134_217_729.0 * v; // 2^27 + 1
    let hi = c - (c - v);
    let lo = v - hi;
    let err = ((hi * hi - p) + 2.0 * hi * lo) + lo * lo; // v * v - p, exactly
    let bits = p.to_bits();
    let ulp = f64::from_bits(bits & 0x7ff0_0000_0000_0000) * f64::EPSILON;
    if bits & 0x000f_ffff_ffff_ffff != 0 && err.abs() <= 0.4 * ulp {
        p
    } else {
        libc_pow2(v)
    }
}

/// The time derivative of `[θ1, θ2, ω1, ω2]` under torque `a`, grouped exactly as Gymnasium's
/// `_dsdt` evaluates it.
#[inline(always)]
fn derivs(s: [f64; 4], a: f64) -> [f64; 4] {
    let [theta1, theta2, dtheta1, dtheta2] = s;
    let c2 = theta2.cos();
    let s2 = theta2.sin();
    let d1 = ((0.25 + (1.25 + c2)) + 1.0) + 1.0;
    let d2 = (0.25 + 0.5 * c2) + 1.0;
    let phi2 = GRAVITY_2 * ((theta1 + theta2) - PI_2).cos();
    let phi1 = (((-0.5 * pow2(dtheta2)) * s2) - ((dtheta2 * dtheta1) * s2))
        + GRAVITY_1 * (theta1 - PI_2).cos()
        + phi2;
    let ddtheta2 =
        (((a + (d2 / d1) * phi1) - (0.5 * pow2(dtheta1)) * s2) - phi2) / (1.25 - pow2(d2) / d1);
    let ddtheta1 = (-(d2 * ddtheta2 + phi1)) / d1;
    [dtheta1, dtheta2, ddtheta1, ddtheta2]
}

#[inline(always)]
fn add_scaled(y: [f64; 4], h: f64, k: [f64; 4]) -> [f64; 4] {
    [
        y[0] + h * k[0],
        y[1] + h * k[1],
        y[2] + h * k[2],
        y[3] + h * k[3],
    ]
}

/// Gymnasium's `wrap`: a loop, so an angle several turns out comes back, and ±π is kept.
#[inline]
fn wrap(mut x: f64) -> f64 {
    let diff = PI - (-PI);
    while x > PI {
        x -= diff;
    }
    while x < -PI {
        x += diff;
    }
    x
}

/// Python's `min(max(x, lo), hi)`.
#[inline]
fn bound(x: f64, lo: f64, hi: f64) -> f64 {
    let x = if lo > x { lo } else { x };
    if hi < x { hi } else { x }
}

impl Acrobot {
    /// Makes `Acrobot-v1`; `reset_low`/`reset_high` stand for Gymnasium's reset options.
    pub fn make(reg: &Registered, kwargs: &Kwargs) -> Result<GymEnv<Acrobot>, EnvError> {
        let id = reg.id;
        let args = KwargReader::new(id, kwargs, &["reset_low", "reset_high"])?;
        let reset = args.range("reset_low", "reset_high", -0.1, 0.1)?;
        let high = [1.0, 1.0, 1.0, 1.0, MAX_VEL_1 as f32, MAX_VEL_2 as f32];
        let spec = EnvSpec {
            id: id.to_string(),
            kwargs: args.resolved(),
            observation_space: Space::Box {
                low: high.iter().map(|h| -h).collect(),
                high: high.to_vec(),
            },
            action_space: Space::Discrete(3),
            action_names: vec!["-1", "0", "+1"],
            obs_names: vec![
                "cos_theta1",
                "sin_theta1",
                "cos_theta2",
                "sin_theta2",
                "omega1",
                "omega2",
            ],
            max_episode_steps: reg.max_episode_steps,
            reward_threshold: reg.reward_threshold,
            success: SuccessRule::Terminated,
            penalty_reward: None,
            states: super::StateLayout::None,
        };
        let dynamics = Acrobot {
            state: [0.0; 4],
            reset,
        };
        Ok(GymEnv::new(dynamics, spec))
    }

    #[inline]
    fn obs_from(state: &[f64; 4], c1: f64, s1: f64) -> Obs {
        Obs::Box(BoxObs::from_f64(&[
            c1,
            s1,
            state[1].cos(),
            state[1].sin(),
            state[2],
            state[3],
        ]))
    }

    fn obs(&self) -> Obs {
        Self::obs_from(&self.state, self.state[0].cos(), self.state[0].sin())
    }
}

impl Dynamics for Acrobot {
    const ACTIONS: usize = 3;

    fn reset(&mut self, rng: &mut Rng) -> Obs {
        // Gymnasium draws in f64 and stores float32 until the first step.
        for v in &mut self.state {
            *v = self.reset.sample(rng) as f32 as f64;
        }
        self.obs()
    }

    #[inline]
    fn step(&mut self, action: usize, _rng: &mut Rng) -> (Obs, f64, bool) {
        let torque = TORQUES[action];
        let y0 = self.state;
        let h = DT / 2.0;
        let k1 = derivs(y0, torque);
        let k2 = derivs(add_scaled(y0, h, k1), torque);
        let k3 = derivs(add_scaled(y0, h, k2), torque);
        let k4 = derivs(add_scaled(y0, DT, k3), torque);
        let w = DT / 6.0;
        let y1: [f64; 4] =
            std::array::from_fn(|i| y0[i] + w * (((k1[i] + 2.0 * k2[i]) + 2.0 * k3[i]) + k4[i]));
        let s = [
            wrap(y1[0]),
            wrap(y1[1]),
            bound(y1[2], -MAX_VEL_1, MAX_VEL_1),
            bound(y1[3], -MAX_VEL_2, MAX_VEL_2),
        ];
        self.state = s;
        let c1 = s[0].cos();
        let terminated = (-c1) - (s[1] + s[0]).cos() > 1.0;
        let reward = if terminated { 0.0 } else { -1.0 };
        (Self::obs_from(&s, c1, s[0].sin()), reward, terminated)
    }

    fn state(&self) -> EnvState {
        EnvState::Continuous(self.state.to_vec())
    }

    fn set_state(&mut self, state: &EnvState) -> Result<Obs, EnvError> {
        self.state = expect_continuous::<4>("Acrobot", state)?;
        Ok(self.obs())
    }

    fn view(&self) -> View {
        View::Acrobot {
            theta1: self.state[0],
            theta2: self.state[1],
            link1: 1.0,
            link2: 1.0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::env::{Env, make};

    #[test]
    fn computed_constants_have_the_right_bits() {
        assert_eq!(GRAVITY_1.to_bits(), 0x402D666666666667);
        assert_ne!(GRAVITY_1, 14.7);
        assert_eq!(GRAVITY_2, 4.9);
        assert_eq!(DT / 6.0, 0.03333333333333333);
    }

    #[test]
    fn fast_square_is_bit_identical_to_the_c_library_pow() {
        use rand::{RngExt, SeedableRng};
        let mut rng = Rng::seed_from_u64(42);
        let mut called = 0usize;
        let n = 2_000_000;
        for i in 0..n {
            // Magnitudes across the range the dynamics see, and far beyond it.
            let scale = 10f64.powi(i % 17 - 8);
            let v: f64 = rng.random_range(-1.0..1.0) * scale;
            let want = libc_pow2(v);
            assert_eq!(pow2(v).to_bits(), want.to_bits(), "v = {v:e}");
            called += (v * v != want) as usize;
        }
        // Some inputs do differ from v * v, and those went through pow.
        assert!(called > 0);
        for v in [0.0, -0.0, 1.0, 2.0, 0.5, 1e-300, 1e300, f64::MAX, 3.0, 1.75] {
            assert_eq!(pow2(v).to_bits(), libc_pow2(v).to_bits(), "v = {v:e}");
        }
    }

    #[test]
    fn wrap_loops_and_keeps_pi() {
        assert_eq!(wrap(PI), PI);
        assert_eq!(wrap(-PI), -PI);
        let far = wrap(5.0 * PI + 0.1);
        assert!((-PI..=PI).contains(&far));
    }

    #[test]
    fn reset_states_are_float32_values_in_range() {
        let mut env = make("Acrobot-v1", &Kwargs::new()).unwrap();
        for seed in 0..200 {
            env.reset(Some(seed));
            let EnvState::Continuous(s) = env.state() else {
                panic!()
            };
            for v in s {
                assert!((-0.1..=0.1).contains(&v));
                assert_eq!(v as f32 as f64, v);
            }
        }
    }

    #[test]
    fn hanging_still_never_terminates_and_truncates_at_500() {
        let mut env = make("Acrobot-v1", &Kwargs::new()).unwrap();
        env.set_state(&EnvState::Continuous(vec![0.0; 4])).unwrap();
        for t in 1..=500 {
            let s = env.step(1);
            assert_eq!(s.reward, -1.0);
            assert_eq!(s.truncated, t == 500);
        }
    }
}
