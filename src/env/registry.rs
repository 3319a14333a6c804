//! Environment ids, their aliases and constructor arguments: the counterpart of `gym.make`.

use rand::distr::Uniform;
use serde_json::Value;

use super::{Env, EnvError, EnvId};

/// Constructor arguments, as `gym.make(id, **kwargs)` takes them. JSON values so that TOML
/// configs, fixtures and the command line all convert to one neutral form.
pub type Kwargs = serde_json::Map<String, Value>;

/// One row per id, as Gymnasium's `register` calls are: the id, the family whose
/// constructor makes it, its time limit, its reward threshold and the constructor arguments
/// it sets (`FrozenLake8x8-v1` is FrozenLake with `map_name="8x8"`), or the id it stands for
/// when it is an alias. Adding an environment is its module, its family line in
/// `env/mod.rs` and its rows here; no constructor looks at the id it was made with.
struct Row {
    id: &'static str,
    family: EnvId,
    alias_of: Option<&'static str>,
    max_episode_steps: Option<u32>,
    reward_threshold: Option<f64>,
    kwargs: &'static [(&'static str, Arg)],
}

/// A constructor argument a row sets.
#[derive(Clone, Copy)]
enum Arg {
    Bool(bool),
    Str(&'static str),
}

impl Arg {
    fn value(self) -> Value {
        match self {
            Arg::Bool(b) => Value::Bool(b),
            Arg::Str(s) => Value::String(s.to_string()),
        }
    }
}

/// An id's row: its family, time limit and reward threshold; arguments are added with
/// [`Row::with`].
const fn row(
    id: &'static str,
    family: EnvId,
    max_episode_steps: Option<u32>,
    reward_threshold: Option<f64>,
) -> Row {
    Row {
        id,
        family,
        alias_of: None,
        max_episode_steps,
        reward_threshold,
        kwargs: &[],
    }
}

/// An old id that stands for a newer one, which gives it everything but its name.
const fn alias(id: &'static str, family: EnvId, of: &'static str) -> Row {
    Row {
        alias_of: Some(of),
        ..row(id, family, None, None)
    }
}

impl Row {
    const fn with(self, kwargs: &'static [(&'static str, Arg)]) -> Row {
        Row { kwargs, ..self }
    }
}

const REGISTRY: &[Row] = &[
    row("CartPole-v1", EnvId::CartPole, Some(500), Some(475.0)),
    row("CartPole-v0", EnvId::CartPole, Some(200), Some(195.0)),
    row(
        "MountainCar-v0",
        EnvId::MountainCar,
        Some(200),
        Some(-110.0),
    ),
    row("Acrobot-v1", EnvId::Acrobot, Some(500), Some(-100.0)),
    row("Taxi-v4", EnvId::Taxi, Some(200), Some(8.0)),
    alias("Taxi-v3", EnvId::Taxi, "Taxi-v4"),
    row("FrozenLake-v1", EnvId::FrozenLake, Some(100), Some(0.70)),
    row("FrozenLake8x8-v1", EnvId::FrozenLake, Some(200), Some(0.85))
        .with(&[("map_name", Arg::Str("8x8"))]),
    row("CliffWalking-v1", EnvId::CliffWalking, None, None),
    alias("CliffWalking-v0", EnvId::CliffWalking, "CliffWalking-v1"),
    row("CliffWalkingSlippery-v1", EnvId::CliffWalking, None, None)
        .with(&[("is_slippery", Arg::Bool(true))]),
    row("Blackjack-v1", EnvId::Blackjack, None, None)
        .with(&[("sab", Arg::Bool(true)), ("natural", Arg::Bool(false))]),
    row("Maze", EnvId::Maze, None, None),
    alias("Maze-v0", EnvId::Maze, "Maze"),
];

/// What a constructor is given besides its arguments: the id as the user wrote it (an alias
/// kept as given) and the row's time limit and threshold.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Registered<'a> {
    pub id: &'a str,
    pub max_episode_steps: Option<u32>,
    pub reward_threshold: Option<f64>,
}

/// The row `id` names, followed through its alias.
fn row_of(id: &str) -> Result<&'static Row, EnvError> {
    let row = REGISTRY.iter().find(|r| r.id == id).ok_or_else(|| {
        let names = known_ids();
        EnvError::UnknownId {
            id: id.to_string(),
            hint: did_you_mean(id, &names),
            known: names.join(", "),
        }
    })?;
    Ok(match row.alias_of {
        Some(of) => REGISTRY
            .iter()
            .find(|r| r.id == of)
            .expect("an alias names a row"),
        None => row,
    })
}

impl EnvId {
    /// Resolves an id (aliases included) to its family, or says which ids exist.
    pub fn parse(id: &str) -> Result<EnvId, EnvError> {
        row_of(id).map(|r| r.family)
    }
}

/// The id an alias stands for (an id that is no alias stands for itself); `None` when unknown.
pub fn canonical_id(id: &str) -> Option<&'static str> {
    REGISTRY
        .iter()
        .find(|r| r.id == id)
        .map(|r| r.alias_of.unwrap_or(r.id))
}

/// Every id `make` accepts, aliases included.
pub fn known_ids() -> Vec<&'static str> {
    REGISTRY.iter().map(|r| r.id).collect()
}

/// Makes an environment by id with Gymnasium's constructor arguments and time limit.
pub fn make(id: &str, kwargs: &Kwargs) -> Result<Box<dyn Env>, EnvError> {
    struct Boxed;
    impl EnvVisitor for Boxed {
        type Output = Box<dyn Env>;
        fn visit<E: Env + 'static>(self, env: E) -> Box<dyn Env> {
            Box::new(env)
        }
    }
    make_with(id, kwargs, Boxed)
}

/// Code that wants the concrete environment type, so its loop is compiled for that type with
/// no dynamic call per step (benchmarks, the training hot path).
pub trait EnvVisitor {
    type Output;
    fn visit<E: Env + 'static>(self, env: E) -> Self::Output;
}

/// Makes an environment and hands it, with its concrete type, to `visitor`.
pub fn make_with<V: EnvVisitor>(
    id: &str,
    kwargs: &Kwargs,
    visitor: V,
) -> Result<V::Output, EnvError> {
    let row = row_of(id)?;
    let reg = Registered {
        id,
        max_episode_steps: row.max_episode_steps,
        reward_threshold: row.reward_threshold,
    };
    // The row's arguments, under the caller's.
    let mut args: Kwargs = row
        .kwargs
        .iter()
        .map(|(k, v)| (k.to_string(), v.value()))
        .collect();
    args.extend(kwargs.iter().map(|(k, v)| (k.clone(), v.clone())));
    let args = &args;
    super::make_family(row.family, &reg, args, visitor)
}

/// `" (did you mean `x`?)"` when some candidate is close to `given`, else empty.
pub fn did_you_mean(given: &str, candidates: &[&str]) -> String {
    closest(given, candidates)
        .map(|c| format!(" (did you mean `{c}`?)"))
        .unwrap_or_default()
}

/// The candidate nearest to `given` by edit distance (ignoring case), if it is near enough to
/// be a plausible typo.
pub fn closest<'a>(given: &str, candidates: &[&'a str]) -> Option<&'a str> {
    let given = given.to_lowercase();
    candidates
        .iter()
        .map(|c| (levenshtein(&given, &c.to_lowercase()), *c))
        .filter(|(d, c)| *d <= (c.len().max(given.len()) / 3).max(2))
        .min_by_key(|(d, _)| *d)
        .map(|(_, c)| c)
}

fn levenshtein(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut prev = row[0];
        row[0] = i + 1;
        for (j, cb) in b.iter().enumerate() {
            let cur = row[j + 1];
            row[j + 1] = if ca == *cb {
                prev
            } else {
                1 + prev.min(cur).min(row[j])
            };
            prev = cur;
        }
    }
    row[b.len()]
}

/// Reads an environment's constructor arguments, refusing unknown names and wrong types with a
/// message that names the argument, and records the values in force for the spec.
pub(crate) struct KwargReader<'a> {
    env: &'a str,
    kwargs: &'a Kwargs,
    resolved: std::cell::RefCell<Kwargs>,
}

impl<'a> KwargReader<'a> {
    pub fn new(env: &'a str, kwargs: &'a Kwargs, known: &[&str]) -> Result<Self, EnvError> {
        for key in kwargs.keys() {
            // Gymnasium's render_mode is accepted and ignored: rltui draws frames itself.
            if key != "render_mode" && !known.contains(&key.as_str()) {
                return Err(EnvError::UnknownKwarg {
                    env: env.to_string(),
                    key: key.clone(),
                    hint: did_you_mean(key, known),
                    known: if known.is_empty() {
                        "no arguments".to_string()
                    } else {
                        known.join(", ")
                    },
                });
            }
        }
        Ok(KwargReader {
            env,
            kwargs,
            resolved: Default::default(),
        })
    }

    fn bad(&self, key: &str, problem: impl Into<String>) -> EnvError {
        EnvError::BadKwarg {
            env: self.env.to_string(),
            key: key.to_string(),
            problem: problem.into(),
        }
    }

    fn record(&self, key: &str, value: Value) {
        self.resolved.borrow_mut().insert(key.to_string(), value);
    }

    pub fn bool(&self, key: &str, default: bool) -> Result<bool, EnvError> {
        let v = match self.kwargs.get(key) {
            None => default,
            Some(Value::Bool(b)) => *b,
            Some(other) => return Err(self.bad(key, format!("must be true or false, got {other}"))),
        };
        self.record(key, Value::Bool(v));
        Ok(v)
    }

    pub fn f64(&self, key: &str, default: f64) -> Result<f64, EnvError> {
        let v = match self.kwargs.get(key) {
            None => default,
            Some(Value::Number(n)) => n.as_f64().unwrap_or(default),
            Some(other) => return Err(self.bad(key, format!("must be a number, got {other}"))),
        };
        if !v.is_finite() {
            return Err(self.bad(key, "must be a finite number"));
        }
        self.record(key, serde_json::json!(v));
        Ok(v)
    }

    /// A probability in `[0, 1]`.
    pub fn probability(&self, key: &str, default: f64) -> Result<f64, EnvError> {
        let v = self.f64(key, default)?;
        if !(0.0..=1.0).contains(&v) {
            return Err(self.bad(key, format!("must be a probability in [0, 1], got {v}")));
        }
        Ok(v)
    }

    /// A uniform reset range `[low, high)` from a `low`/`high` pair, checked `low < high`.
    pub fn range(
        &self,
        low_key: &str,
        high_key: &str,
        low: f64,
        high: f64,
    ) -> Result<Uniform<f64>, EnvError> {
        let low = self.f64(low_key, low)?;
        let high = self.f64(high_key, high)?;
        if low >= high {
            return Err(self.bad(
                low_key,
                format!("must be below {high_key} ({low} >= {high})"),
            ));
        }
        Uniform::new(low, high).map_err(|e| self.bad(low_key, e.to_string()))
    }

    pub fn string(&self, key: &str) -> Result<Option<String>, EnvError> {
        match self.kwargs.get(key) {
            None | Some(Value::Null) => Ok(None),
            Some(Value::String(s)) => {
                self.record(key, Value::String(s.clone()));
                Ok(Some(s.clone()))
            }
            Some(other) => Err(self.bad(key, format!("must be a string, got {other}"))),
        }
    }

    pub fn strings(&self, key: &str) -> Result<Option<Vec<String>>, EnvError> {
        match self.kwargs.get(key) {
            None | Some(Value::Null) => Ok(None),
            Some(Value::Array(items)) => {
                let rows = items
                    .iter()
                    .map(|v| v.as_str().map(str::to_string))
                    .collect::<Option<Vec<String>>>()
                    .ok_or_else(|| self.bad(key, "must be a list of strings"))?;
                self.record(key, Value::from(rows.clone()));
                Ok(Some(rows))
            }
            Some(other) => Err(self.bad(key, format!("must be a list of strings, got {other}"))),
        }
    }

    pub fn numbers(&self, key: &str, len: usize) -> Result<Option<Vec<f64>>, EnvError> {
        match self.kwargs.get(key) {
            None | Some(Value::Null) => Ok(None),
            Some(Value::Array(items)) if items.len() == len => {
                let vals = items
                    .iter()
                    .map(Value::as_f64)
                    .collect::<Option<Vec<f64>>>()
                    .filter(|v| v.iter().all(|x| x.is_finite()))
                    .ok_or_else(|| self.bad(key, format!("must be a list of {len} numbers")))?;
                self.record(key, serde_json::json!(vals));
                Ok(Some(vals))
            }
            Some(other) => {
                Err(self.bad(key, format!("must be a list of {len} numbers, got {other}")))
            }
        }
    }

    /// Records a value the constructor derived (a default map name, say) for the spec.
    pub fn set_resolved(&self, key: &str, value: Value) {
        self.record(key, value);
    }

    pub fn error(&self, key: &str, problem: impl Into<String>) -> EnvError {
        self.bad(key, problem)
    }

    pub fn resolved(self) -> Kwargs {
        self.resolved.into_inner()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn aliases_resolve_to_the_same_family() {
        assert_eq!(EnvId::parse("Taxi-v3").unwrap(), EnvId::Taxi);
        assert_eq!(
            EnvId::parse("CliffWalking-v0").unwrap(),
            EnvId::CliffWalking
        );
        assert_eq!(EnvId::parse("FrozenLake8x8-v1").unwrap(), EnvId::FrozenLake);
    }

    #[test]
    fn unknown_id_names_the_closest_and_lists_the_rest() {
        let err = make("CartPole-v2", &Kwargs::new())
            .err()
            .unwrap()
            .to_string();
        assert!(
            err.contains("unknown environment id `CartPole-v2`"),
            "{err}"
        );
        assert!(err.contains("did you mean `CartPole-v1`?"), "{err}");
        assert!(err.contains("MountainCar-v0"), "{err}");
        assert!(!err.contains('\n'));
    }

    #[test]
    fn unknown_or_mistyped_kwargs_are_errors() {
        let mut kw = Kwargs::new();
        kw.insert("is_slipery".into(), Value::Bool(false));
        let err = make("FrozenLake-v1", &kw).err().unwrap().to_string();
        assert!(err.contains("no argument `is_slipery`"), "{err}");
        assert!(err.contains("did you mean `is_slippery`?"), "{err}");

        let mut kw = Kwargs::new();
        kw.insert("is_slippery".into(), Value::from("yes"));
        let err = make("FrozenLake-v1", &kw).err().unwrap().to_string();
        assert!(err.contains("`is_slippery` must be true or false"), "{err}");

        let mut kw = Kwargs::new();
        kw.insert("anything".into(), Value::from(1));
        let err = make("Acrobot-v1", &kw).err().unwrap().to_string();
        assert!(err.contains("it takes: reset_low, reset_high"), "{err}");

        // render_mode is Gymnasium's and harmless.
        let mut kw = Kwargs::new();
        kw.insert("render_mode".into(), Value::from("ansi"));
        assert!(make("Taxi-v3", &kw).is_ok());
    }

    #[test]
    fn every_known_id_makes_an_env_whose_spec_keeps_the_id() {
        for id in known_ids() {
            let env = make(id, &Kwargs::new()).unwrap();
            assert_eq!(env.spec().id, id);
            assert!(env.spec().n_actions() >= 2);
        }
    }

    #[test]
    fn rows_set_the_time_limit_threshold_and_arguments_of_their_id() {
        let spec = |id: &str| make(id, &Kwargs::new()).unwrap().spec().clone();
        let v0 = spec("CartPole-v0");
        assert_eq!(
            (v0.max_episode_steps, v0.reward_threshold),
            (Some(200), Some(195.0))
        );
        let v1 = spec("CartPole-v1");
        assert_eq!(
            (v1.max_episode_steps, v1.reward_threshold),
            (Some(500), Some(475.0))
        );
        let big = spec("FrozenLake8x8-v1");
        assert_eq!(big.kwargs["map_name"], Value::from("8x8"));
        assert_eq!(
            (big.max_episode_steps, big.reward_threshold),
            (Some(200), Some(0.85))
        );
        // Gymnasium: the 8x8 map under the 4x4 id keeps that id's limit.
        let mut kw = Kwargs::new();
        kw.insert("map_name".into(), Value::from("8x8"));
        let lake = make("FrozenLake-v1", &kw).unwrap().spec().clone();
        assert_eq!(lake.max_episode_steps, Some(100));
        assert_eq!(
            spec("CliffWalkingSlippery-v1").kwargs["is_slippery"],
            Value::Bool(true)
        );
        assert_eq!(
            spec("CliffWalking-v1").kwargs["is_slippery"],
            Value::Bool(false)
        );
        let blackjack = spec("Blackjack-v1");
        assert_eq!(blackjack.kwargs["sab"], Value::Bool(true));
        // The caller's arguments win over the row's.
        let mut kw = Kwargs::new();
        kw.insert("sab".into(), Value::Bool(false));
        let own = make("Blackjack-v1", &kw).unwrap().spec().clone();
        assert_eq!(own.kwargs["sab"], Value::Bool(false));
        // An alias has its target's row and keeps its own name.
        let v3 = spec("Taxi-v3");
        assert_eq!(v3.id, "Taxi-v3");
        assert_eq!(
            (v3.max_episode_steps, v3.reward_threshold),
            (Some(200), Some(8.0))
        );
    }
}
