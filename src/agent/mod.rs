//! Agents: what acts in an environment and learns from it. They see state indices,
//! observations and action counts only, never the channel or the screen. Each kind is one
//! file (its spec, its behaviour, its config section) and one line of the list below.

mod best;
mod coin;
pub mod memory;
pub mod model;
pub mod nn;
pub mod planning;
pub mod qtable;
pub mod spec;
mod td;

use serde::{Deserialize, Serialize};

pub use coin::Coin;
pub use qtable::{Fault, QTable};
pub use spec::{AgentSpec, Family, LiveParam, Note, Section, SectionConfig};
pub use td::rule as td_rule;
pub use td::{Rule, TdAgent, Transition as TdTransition};

use crate::param::Param;

/// The one registration list: each line is a kind's variant, its module (declared here: the
/// file `src/agent/<module>.rs`) whose `SPEC` describes it ([`AgentSpec`]), in brackets its
/// config section and the type in that module that reads it, and after `model` the type of
/// a model agent's model (the tag of its saved form). The enum, its names, the
/// sections of a config and every question about a kind are made from this list; adding an
/// agent is its file and one line here.
macro_rules! agents {
    ($($(#[$doc:meta])* $kind:ident => $module:ident $([$section:ident: $ty:ident])? $(model $model:ident)?,)*) => {
        $(pub mod $module;)*

        /// The model of a run, whichever model agent's it is: saved as `{"Dqn": {...}}`
        /// (the variant is the model's type), its behaviour through [`model::Model`].
        #[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
        pub enum ModelAgent {
            $($($model(Box<$module::$model>),)?)*
        }

        impl ModelAgent {
            /// The model, whichever it is.
            pub fn get(&self) -> &(dyn model::Model + 'static) {
                match self {
                    $($(ModelAgent::$model(m) => m.as_ref(),)?)*
                }
            }

            pub fn get_mut(&mut self) -> &mut (dyn model::Model + 'static) {
                match self {
                    $($(ModelAgent::$model(m) => m.as_mut(),)?)*
                }
            }
        }

        impl std::ops::Deref for ModelAgent {
            type Target = dyn model::Model;
            fn deref(&self) -> &Self::Target {
                self.get()
            }
        }

        impl std::ops::DerefMut for ModelAgent {
            fn deref_mut(&mut self) -> &mut Self::Target {
                self.get_mut()
            }
        }

        /// The agents a config can name (`agent.kind`), serialized by their spec's name.
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
        pub enum AgentKind {
            $($(#[$doc])* $kind,)*
        }

        impl AgentKind {
            pub const ALL: &'static [AgentKind] = &[$(AgentKind::$kind,)*];

            /// The kind's row, from its own file.
            pub const fn spec(self) -> &'static AgentSpec {
                match self {
                    $(AgentKind::$kind => &$module::SPEC,)*
                }
            }
        }

        /// The agents' own config sections, each read by the type its agent's file
        /// declares. A config holds at most its agent's (the checks refuse the others).
        #[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
        pub struct AgentSections {
            $($(
                #[serde(default, skip_serializing_if = "Option::is_none")]
                pub $section: Option<$module::$ty>,
            )?)*
        }

        impl AgentSections {
            /// The names of the sections present.
            pub fn present(&self) -> Vec<&'static str> {
                let mut names = Vec::new();
                $($(
                    if self.$section.is_some() {
                        names.push(stringify!($section));
                    }
                )?)*
                names
            }

            /// Each present section's own checks.
            pub fn check(&self) -> Result<(), String> {
                $($(
                    if let Some(section) = &self.$section {
                        SectionConfig::check(section)?;
                    }
                )?)*
                Ok(())
            }

            /// Sections holding only the named one, at its defaults (`None`: no such section).
            pub fn with_default(name: &str) -> Option<AgentSections> {
                let mut sections = AgentSections::default();
                match name {
                    $($(
                        stringify!($section) => sections.$section = Some(Default::default()),
                    )?)*
                    _ => return None,
                }
                Some(sections)
            }
        }
    };
}

agents! {
    Random => random,
    QLearning => q_learning,
    Sarsa => sarsa,
    ExpectedSarsa => expected_sarsa,
    DoubleQ => double_q,
    McControl => mc_control [mc: McConfig],
    PolicyIteration => policy_iteration,
    ValueIteration => value_iteration,
    RbfQ => linear_rbf model LinearQ,
    Dqn => dqn [dqn: DqnConfig] model Dqn,
    Reinforce => reinforce [reinforce: ReinforceConfig] model Reinforce,
}

impl AgentKind {
    /// The name of every kind, in [`Self::ALL`]'s order (what a config's `agent.kind` takes).
    pub const NAMES: [&'static str; Self::ALL.len()] = {
        let mut names = [""; Self::ALL.len()];
        let mut i = 0;
        while i < names.len() {
            names[i] = Self::ALL[i].name();
            i += 1;
        }
        names
    };

    /// The config name (`q_learning`, ...).
    pub const fn name(self) -> &'static str {
        self.spec().name
    }

    /// A name for people (`Q-learning`, ...).
    pub fn title(self) -> &'static str {
        self.spec().title
    }

    pub fn parse(name: &str) -> Option<AgentKind> {
        Self::ALL.iter().copied().find(|k| k.name() == name)
    }

    /// Agents that learn a model of the observations instead of a table.
    pub fn is_model(self) -> bool {
        matches!(self.spec().family, Family::Model(_))
    }

    /// Planners solve the environment's model instead of learning from episodes.
    pub fn is_planning(self) -> bool {
        matches!(self.spec().family, Family::Planner(_))
    }

    /// Acts uniformly at random whatever its table says (the random baseline).
    pub fn acts_uniformly(self) -> bool {
        self.spec().rule().is_some_and(|r| r.uniform())
    }

    /// The kind whose own parameter `param` is (DQN's batch, say), if it is one kind's.
    pub fn owner_of(param: Param) -> Option<AgentKind> {
        Self::ALL
            .iter()
            .copied()
            .find(|k| k.spec().live.iter().any(|l| l.param == param))
    }

    /// The kind whose own config section `section` is (`dqn`, `mc`, ...).
    pub fn owner_of_section(section: &str) -> Option<AgentKind> {
        Self::ALL
            .iter()
            .copied()
            .find(|k| k.spec().section.is_some_and(|s| s.name == section))
    }
}

impl Serialize for AgentKind {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.name())
    }
}

impl<'de> Deserialize<'de> for AgentKind {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let name = String::deserialize(d)?;
        AgentKind::parse(&name)
            .ok_or_else(|| serde::de::Error::unknown_variant(&name, &AgentKind::NAMES))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_section_a_spec_names_is_registered_under_that_name() {
        for kind in AgentKind::ALL {
            if let Some(section) = kind.spec().section {
                let sections = AgentSections::with_default(section.name)
                    .unwrap_or_else(|| panic!("{}'s section is not registered", kind.name()));
                assert_eq!(sections.present(), vec![section.name]);
                assert_eq!(AgentKind::owner_of_section(section.name), Some(*kind));
            }
        }
    }

    #[test]
    fn names_are_unique_and_parse_back() {
        for kind in AgentKind::ALL {
            assert_eq!(AgentKind::parse(kind.name()), Some(*kind));
        }
    }
}
