//! What the screen's parameter panel and heatmap say about a run, from its configuration
//! alone: the worker and `rltui watch` (which has only the run folder) describe a run alike.

use super::protocol::ParamSlot;
use crate::agent::{AgentKind, Note};
use crate::config::RunConfig;
use crate::param::Param;

/// The parameters the run's agent takes, as the panel lists them (the budget follows): the
/// learning rate, the discount, epsilon where the agent explores by it, and the agent's own
/// live parameters as its spec lists them.
pub fn panel_params(config: &RunConfig) -> Vec<ParamSlot> {
    use crate::agent::Family;
    let spec = config.agent.kind.spec();
    let slot = |param, label, note: String| ParamSlot {
        param,
        label,
        note,
        fixed: false,
    };
    if let Family::Planner(_) = spec.family {
        // A planner solves the model once: no rate, no exploration; its discount is what
        // it solved with, shown and not steerable.
        return vec![ParamSlot {
            fixed: true,
            ..slot(
                Param::Gamma,
                "gamma",
                format!("solved with, theta {}", config.agent.theta),
            )
        }];
    }
    // Monte Carlo control averaging each return in (1/n) takes no step size.
    let averages = config.value_at("mc.sample_average").as_deref() == Some("true");
    let mut slots = Vec::new();
    if !averages {
        slots.push(slot(
            Param::Alpha,
            spec.rate_label,
            config.agent.alpha.describe(),
        ));
    }
    slots.push(slot(Param::Gamma, "gamma", String::new()));
    if spec.explores {
        slots.push(slot(
            Param::Epsilon,
            "epsilon",
            config.agent.epsilon.describe(),
        ));
    }
    for live in spec.live {
        let note = match live.note {
            Note::Fixed(text) => text.to_string(),
            Note::Key { key, default } => {
                config.value_at(key).unwrap_or_else(|| default.to_string())
            }
        };
        slots.push(slot(live.param, live.label, note));
    }
    slots
}

/// The heatmap's name for what it draws, and what its value mode shows.
pub fn heat_labels(kind: AgentKind) -> (&'static str, &'static str) {
    kind.spec().heat
}

/// What a learned table starts at, for the heatmap's unvisited cells: a tabular learner's
/// `agent.q_init`; nothing for a planner or a model.
pub fn q_start(config: &RunConfig) -> Option<f64> {
    let kind = config.agent.kind;
    (!kind.is_model() && !kind.is_planning())
        .then(|| config.agent.q_init.constant())
        .flatten()
}
