//! Agents that learn a model of observations instead of a table: one interface for the
//! worker ([`Model`]), one for what builds, loads and sizes them ([`ModelKind`], in the
//! agent's spec), whatever the model is. Each model agent's file implements both.

use std::any::Any;
use std::fmt;

use serde::de::{self, MapAccess, Visitor};
use serde::ser::SerializeMap;
use serde::{Deserialize, Serialize};

use super::{AgentKind, AgentSections, Family};
use crate::env::Rng;
use crate::features::RbfFeatures;
use crate::param::Param;

/// One transition as a model-based agent sees it: observations as `f64` vectors.
pub struct Transition<'a> {
    pub obs: &'a [f64],
    pub action: usize,
    pub reward: f64,
    pub next: &'a [f64],
    /// No bootstrap past a terminal state (a truncated one still bootstraps).
    pub terminated: bool,
}

/// The schedules' values at this step: how much to explore and how fast to learn.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Explore {
    pub epsilon: f64,
    pub alpha: f64,
}

/// A learner on observations: what the training loop, the evaluation and the screen call.
pub trait Model: Send + fmt::Debug {
    /// The tag of its saved form (`{"Dqn": {...}}` in a checkpoint and `model.json`): its
    /// [`ModelKind::tag`].
    fn tag(&self) -> &'static str;
    fn n_actions(&self) -> usize;
    /// Length of the observations the model reads.
    fn obs_dims(&self) -> usize;
    fn gamma(&self) -> f64;
    fn set_gamma(&mut self, gamma: f64);
    /// The first action of an episode.
    fn start(&mut self, obs: &[f64], explore: &Explore, rng: &mut Rng) -> usize;
    /// Learns from a transition and gives the next action, with the loss of the update if
    /// one was made.
    fn step(&mut self, tr: &Transition, explore: &Explore, rng: &mut Rng) -> (usize, Option<f64>);
    /// An episode ended; gives the loss of an update made now.
    fn end_episode(&mut self, _explore: &Explore) -> Option<f64> {
        None
    }
    /// The action a greedy evaluation takes.
    fn greedy(&mut self, obs: &[f64]) -> usize;
    /// One value per action at `obs` (Q for value-based agents), for the heatmap.
    fn values(&mut self, obs: &[f64], out: &mut [f64]);
    /// Whether the parameters fit each other and are finite (a checkpoint might not).
    fn is_consistent(&self) -> bool;
    /// Its live parameters ([`super::AgentSpec::live`]) with their values.
    fn live(&self) -> Vec<(Param, f64)> {
        Vec::new()
    }
    /// Sets one of its live parameters; gives the old value and the one applied, or `None`
    /// if it has no such parameter.
    fn set_live(&mut self, _param: Param, _value: f64) -> Option<(f64, f64)> {
        None
    }
}

/// What a model is besides its behaviour: copied, compared and saved as JSON. Every
/// `Clone + PartialEq + Serialize` model has it.
pub trait ModelObject: Model {
    fn clone_box(&self) -> Box<dyn ModelObject>;
    fn same_as(&self, other: &dyn ModelObject) -> bool;
    fn as_any(&self) -> &dyn Any;
    fn to_json(&self) -> serde_json::Result<String>;
}

impl<T: Model + Clone + PartialEq + Serialize + 'static> ModelObject for T {
    fn clone_box(&self) -> Box<dyn ModelObject> {
        Box::new(self.clone())
    }

    fn same_as(&self, other: &dyn ModelObject) -> bool {
        other.as_any().downcast_ref::<T>() == Some(self)
    }

    fn as_any(&self) -> &dyn Any {
        self
    }

    fn to_json(&self) -> serde_json::Result<String> {
        serde_json::to_string(self)
    }
}

/// What a model agent's spec knows of its models: how one is built for a run, read back
/// from its saved form, and how much it takes.
pub trait ModelKind: Sync {
    /// The tag of its saved form.
    fn tag(&self) -> &'static str;
    /// A new model for a run.
    fn build(&self, inputs: ModelInputs) -> Result<Box<dyn ModelObject>, String>;
    /// A model from its saved form (the value under its tag).
    fn load(&self, value: serde_json::Value) -> serde_json::Result<Box<dyn ModelObject>>;
    /// What it takes beyond the features, for the estimate made before a run starts.
    fn footprint(&self, _need: &ModelNeeds) -> Vec<Cost> {
        Vec::new()
    }
}

/// What a model is built from.
pub struct ModelInputs<'a> {
    pub obs_dims: usize,
    pub n_actions: usize,
    pub gamma: f64,
    /// The learning rate's first value (`agent.alpha`).
    pub lr: f64,
    pub sections: &'a AgentSections,
    /// The fitted features, for an agent whose spec reads them.
    pub features: Option<RbfFeatures>,
    /// The run's generator for its initial weights.
    pub rng: &'a mut Rng,
}

/// What the size of a model depends on.
pub struct ModelNeeds<'a> {
    pub obs_dims: u64,
    pub n_actions: u64,
    pub sections: &'a AgentSections,
    /// Features over all kernel widths (0 when the agent reads none).
    pub features: u64,
    /// The longest an episode can be, if it is bounded.
    pub episode_limit: Option<u64>,
}

/// One part of a footprint: what it is, its bytes in memory and in the files a save writes.
#[derive(Clone, Debug, PartialEq)]
pub struct Cost {
    pub what: String,
    pub memory: u64,
    pub files: u64,
}

/// Bytes of a number in a saved JSON file (a checkpoint, `model.json`): shortest round-trip
/// text and a comma. A table not yet learned writes `0.0,`; this is the figure of one that
/// has.
pub const JSON_NUMBER: u64 = 20;

/// The product, saturating: sizes of settings at their maxima overflow.
pub fn mul(xs: &[u64]) -> u64 {
    xs.iter().fold(1u64, |t, x| t.saturating_mul(*x))
}

/// The model of a run, whichever agent's it is.
pub struct ModelAgent(Box<dyn ModelObject>);

impl ModelAgent {
    pub fn new(model: Box<dyn ModelObject>) -> Self {
        ModelAgent(model)
    }

    /// The model as its own type (tests, and code that knows which agent it runs).
    pub fn downcast_ref<T: 'static>(&self) -> Option<&T> {
        self.0.as_any().downcast_ref()
    }
}

impl std::ops::Deref for ModelAgent {
    type Target = dyn ModelObject;
    fn deref(&self) -> &Self::Target {
        self.0.as_ref()
    }
}

impl std::ops::DerefMut for ModelAgent {
    fn deref_mut(&mut self) -> &mut Self::Target {
        self.0.as_mut()
    }
}

impl Clone for ModelAgent {
    fn clone(&self) -> Self {
        ModelAgent(self.0.clone_box())
    }
}

impl PartialEq for ModelAgent {
    fn eq(&self, other: &Self) -> bool {
        self.0.same_as(other.0.as_ref())
    }
}

impl fmt::Debug for ModelAgent {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        self.0.fmt(f)
    }
}

/// The kind whose models are saved under `tag`.
fn kind_of_tag(tag: &str) -> Option<&'static dyn ModelKind> {
    AgentKind::ALL.iter().find_map(|k| match k.spec().family {
        Family::Model(m) if m.tag() == tag => Some(m),
        _ => None,
    })
}

/// `{"<tag>": <the model>}`, the form an enum of the models would take: the model's own
/// JSON text is written as it is, so every number keeps its shortest form.
impl Serialize for ModelAgent {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let text = self.0.to_json().map_err(serde::ser::Error::custom)?;
        let raw =
            serde_json::value::RawValue::from_string(text).map_err(serde::ser::Error::custom)?;
        let mut map = s.serialize_map(Some(1))?;
        map.serialize_entry(self.0.tag(), &raw)?;
        map.end()
    }
}

impl<'de> Deserialize<'de> for ModelAgent {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Tagged;
        impl<'de> Visitor<'de> for Tagged {
            type Value = ModelAgent;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a model under its agent's tag, such as {\"Dqn\": {...}}")
            }
            fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<ModelAgent, A::Error> {
                let Some(tag) = map.next_key::<String>()? else {
                    return Err(de::Error::custom("an empty object holds no model"));
                };
                let kind = kind_of_tag(&tag).ok_or_else(|| {
                    let tags: Vec<&str> = AgentKind::ALL
                        .iter()
                        .filter_map(|k| match k.spec().family {
                            Family::Model(m) => Some(m.tag()),
                            _ => None,
                        })
                        .collect();
                    de::Error::custom(format!(
                        "unknown model `{tag}`, expected one of {}",
                        tags.join(", ")
                    ))
                })?;
                let value: serde_json::Value = map.next_value()?;
                if map.next_key::<String>()?.is_some() {
                    return Err(de::Error::custom("a saved model holds one tag"));
                }
                kind.load(value).map(ModelAgent).map_err(de::Error::custom)
            }
        }
        d.deserialize_map(Tagged)
    }
}
