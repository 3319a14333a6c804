//! What can go wrong when making or driving an environment; every message names the fix.

use thiserror::Error;

use super::EnvState;

#[derive(Debug, Error, PartialEq)]
pub enum EnvError {
    #[error("unknown environment id `{id}`{hint}; known ids: {known}")]
    UnknownId {
        id: String,
        hint: String,
        known: String,
    },
    #[error("environment `{env}` has no argument `{key}`{hint}; it takes: {known}")]
    UnknownKwarg {
        env: String,
        key: String,
        hint: String,
        known: String,
    },
    #[error("environment `{env}`: argument `{key}` {problem}")]
    BadKwarg {
        env: String,
        key: String,
        problem: String,
    },
    #[error("environment `{env}`: {problem}")]
    BadState { env: String, problem: String },
}

/// Reads a continuous state of exactly `N` finite components, or says what was wrong.
pub(crate) fn expect_continuous<const N: usize>(
    env: &str,
    state: &EnvState,
) -> Result<[f64; N], EnvError> {
    let bad = |problem: String| EnvError::BadState {
        env: env.to_string(),
        problem,
    };
    match state {
        EnvState::Continuous(v) if v.len() == N => {
            if let Some(x) = v.iter().find(|x| !x.is_finite()) {
                return Err(bad(format!("state component {x} is not a finite number")));
            }
            let mut out = [0.0; N];
            out.copy_from_slice(v);
            Ok(out)
        }
        EnvState::Continuous(v) => Err(bad(format!("a state has {N} components, got {}", v.len()))),
        EnvState::Discrete(_) => Err(bad(format!(
            "expects a continuous state of {N} numbers, got a state index"
        ))),
    }
}

/// Reads a state index below `n`, or says what was wrong.
pub(crate) fn expect_discrete(env: &str, state: &EnvState, n: usize) -> Result<usize, EnvError> {
    let bad = |problem: String| EnvError::BadState {
        env: env.to_string(),
        problem,
    };
    match state {
        EnvState::Discrete(s) if *s < n => Ok(*s),
        EnvState::Discrete(s) => Err(bad(format!("state {s} is out of range 0..{n}"))),
        EnvState::Continuous(_) => Err(bad(format!(
            "expects a state index in 0..{n}, got a continuous state"
        ))),
    }
}
