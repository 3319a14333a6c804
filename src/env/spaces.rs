//! Observation and action spaces, and an observation type that never allocates.

use std::ops::Deref;

/// The widest observation of any environment here (Acrobot's six numbers).
pub const MAX_OBS_DIM: usize = 6;

/// A continuous observation held inline, so a step costs no allocation at tens of millions of
/// steps per second.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BoxObs {
    len: u8,
    vals: [f32; MAX_OBS_DIM],
}

impl BoxObs {
    /// Builds an observation from up to [`MAX_OBS_DIM`] values.
    ///
    /// # Panics
    /// If `vals` is longer than [`MAX_OBS_DIM`]: only environment code builds these.
    #[inline]
    pub fn new(vals: &[f32]) -> Self {
        assert!(
            vals.len() <= MAX_OBS_DIM,
            "observation wider than MAX_OBS_DIM"
        );
        let mut buf = [0.0; MAX_OBS_DIM];
        buf[..vals.len()].copy_from_slice(vals);
        BoxObs {
            len: vals.len() as u8,
            vals: buf,
        }
    }

    /// Rounds each f64 component to f32 (nearest-even), as numpy's `astype(float32)` does.
    #[inline]
    pub fn from_f64(vals: &[f64]) -> Self {
        assert!(
            vals.len() <= MAX_OBS_DIM,
            "observation wider than MAX_OBS_DIM"
        );
        let mut buf = [0.0; MAX_OBS_DIM];
        for (b, v) in buf.iter_mut().zip(vals) {
            *b = *v as f32;
        }
        BoxObs {
            len: vals.len() as u8,
            vals: buf,
        }
    }
}

impl BoxObs {
    /// All [`MAX_OBS_DIM`] slots, zeros past the observation's end: a fixed-size view the
    /// discretiser reads without length checks.
    #[inline(always)]
    pub fn padded(&self) -> &[f32; MAX_OBS_DIM] {
        &self.vals
    }
}

impl Deref for BoxObs {
    type Target = [f32];
    #[inline]
    fn deref(&self) -> &[f32] {
        &self.vals[..self.len as usize]
    }
}

/// What the agent sees after a reset or a step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Obs {
    /// A state index of a tabular environment.
    Discrete(usize),
    /// A float32 vector of a classic-control environment.
    Box(BoxObs),
}

impl Obs {
    /// The state index, for tabular environments.
    #[inline]
    pub fn as_discrete(&self) -> Option<usize> {
        match self {
            Obs::Discrete(s) => Some(*s),
            Obs::Box(_) => None,
        }
    }

    /// The float32 components, for continuous environments.
    #[inline]
    pub fn as_box(&self) -> Option<&[f32]> {
        match self {
            Obs::Box(b) => Some(b),
            Obs::Discrete(_) => None,
        }
    }
}

/// A Gymnasium space: `Discrete(n)` or a float32 `Box(low, high)`.
#[derive(Clone, Debug, PartialEq)]
pub enum Space {
    Discrete(usize),
    Box { low: Vec<f32>, high: Vec<f32> },
}

impl Space {
    /// Number of components of an observation in this space (1 for `Discrete`).
    pub fn dim(&self) -> usize {
        match self {
            Space::Discrete(_) => 1,
            Space::Box { low, .. } => low.len(),
        }
    }

    /// Number of elements of a discrete space.
    pub fn n(&self) -> Option<usize> {
        match self {
            Space::Discrete(n) => Some(*n),
            Space::Box { .. } => None,
        }
    }
}
