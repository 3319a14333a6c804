//! Value iteration (Sutton and Barto, section 4.4) as an agent kind: it plans on the
//! environment's model instead of learning from episodes. The algorithm is in
//! [`super::planning::value_iteration`].

use super::spec::AgentSpec;

pub const SPEC: AgentSpec = AgentSpec::planner(
    "value_iteration",
    "value iteration",
    super::planning::value_iteration,
);
