//! Policy iteration (Sutton and Barto, section 4.3) as an agent kind: it plans on the
//! environment's model instead of learning from episodes. The algorithm is in
//! [`super::planning::policy_iteration`].

use super::spec::AgentSpec;

pub const SPEC: AgentSpec = AgentSpec::planner(
    "policy_iteration",
    "policy iteration",
    super::planning::policy_iteration,
);
