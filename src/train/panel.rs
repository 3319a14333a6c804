//! What the screen's parameter panel and heatmap say about a run, from its configuration
//! alone: the worker and `rltui watch` (which has only the run folder) describe a run alike.

use super::protocol::ParamSlot;
use crate::agent::AgentKind;
use crate::agent::dqn::Period;
use crate::config::RunConfig;
use crate::param::Param;

/// The parameters the run's agent takes, as the panel lists them (the budget follows).
pub fn panel_params(config: &RunConfig) -> Vec<ParamSlot> {
    let kind = config.agent.kind;
    let slot = |param, label, note: String| ParamSlot { param, label, note };
    let alpha = slot(
        Param::Alpha,
        if kind.is_model() { "lr" } else { "alpha" },
        config.agent.alpha.describe(),
    );
    let gamma = slot(Param::Gamma, "gamma", String::new());
    let epsilon = slot(Param::Epsilon, "epsilon", config.agent.epsilon.describe());
    match kind {
        AgentKind::Dqn => {
            let unit = config
                .dqn
                .as_ref()
                .map_or(Period::Episodes, |d| d.target_unit);
            let unit = match unit {
                Period::Steps => "steps",
                Period::Episodes => "episodes",
            };
            vec![
                alpha,
                gamma,
                epsilon,
                slot(Param::Batch, "batch", "transitions".into()),
                slot(Param::TargetEvery, "target", unit.into()),
            ]
        }
        // The policy's own softmax explores: epsilon plays no part.
        AgentKind::Reinforce => vec![
            alpha,
            gamma,
            slot(Param::BaselineAlpha, "base lr", "baseline".into()),
        ],
        _ => vec![alpha, gamma, epsilon],
    }
}

/// The heatmap's name for what it draws, and what its value mode shows.
pub fn heat_labels(kind: AgentKind) -> (&'static str, &'static str) {
    match kind {
        AgentKind::Dqn => ("Q-network", "max Q"),
        AgentKind::RbfQ => ("Q on features", "max Q"),
        AgentKind::Reinforce => ("policy", "top probability"),
        _ => ("Q-table", "max Q"),
    }
}
