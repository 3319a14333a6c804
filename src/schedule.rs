//! Schedules for epsilon and alpha: what value a hyperparameter has at a given episode, step or
//! state visit count.
//!
//! A schedule is stateful where the reports compute it iteratively (`eps = max(min, eps *
//! decay)` after each episode), so the values match theirs to the bit, and its state is a few
//! numbers that a checkpoint can hold.

use serde::{Deserialize, Serialize};

/// Whether a linear schedule counts episodes or environment steps.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Unit {
    #[default]
    Episodes,
    Steps,
}

/// What a visit-count schedule counts: a state's visits over the whole run, or in the
/// current episode only (report 004's adaptive epsilon: "the number of times a state was
/// visited in that episode").
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum VisitCount {
    #[default]
    Run,
    Episode,
}

impl VisitCount {
    fn is_run(&self) -> bool {
        *self == VisitCount::Run
    }
}

/// How a value changes over training, as written in a config.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum ScheduleSpec {
    /// The same value throughout.
    Constant { value: f64 },
    /// `start`, multiplied by `decay` after every episode, never below `min`.
    Exponential { start: f64, decay: f64, min: f64 },
    /// From `start` to `end` in a straight line over `over` episodes or steps, then `end`.
    Linear {
        start: f64,
        end: f64,
        over: u64,
        #[serde(default)]
        unit: Unit,
    },
    /// `start` until episode `from`, then linearly to `end` at episode `to`, then `end`.
    Window {
        start: f64,
        end: f64,
        from: u64,
        to: u64,
    },
    /// `n0 / (n0 + visits(s))`, from the visit count of the current state; at least `min`.
    Visits {
        n0: f64,
        #[serde(default)]
        min: f64,
        /// Visits over the run (absent) or in the episode.
        #[serde(default, skip_serializing_if = "VisitCount::is_run")]
        count: VisitCount,
    },
}

impl ScheduleSpec {
    pub fn constant(value: f64) -> Self {
        ScheduleSpec::Constant { value }
    }

    /// The value at the start of training.
    pub fn initial(&self) -> f64 {
        match self {
            ScheduleSpec::Constant { value } => *value,
            ScheduleSpec::Exponential { start, .. }
            | ScheduleSpec::Linear { start, .. }
            | ScheduleSpec::Window { start, .. } => *start,
            ScheduleSpec::Visits { .. } => 1.0,
        }
    }

    /// Every value the schedule can take, to check a range once for all of them.
    pub fn extremes(&self) -> Vec<(&'static str, f64)> {
        match self {
            ScheduleSpec::Constant { value } => vec![("value", *value)],
            ScheduleSpec::Exponential { start, min, .. } => vec![("start", *start), ("min", *min)],
            ScheduleSpec::Linear { start, end, .. } | ScheduleSpec::Window { start, end, .. } => {
                vec![("start", *start), ("end", *end)]
            }
            ScheduleSpec::Visits { min, .. } => vec![("min", *min), ("n0/(n0+0)", 1.0)],
        }
    }

    /// Whether the value depends on the state's visit count (so it is computed per step).
    pub fn per_visit(&self) -> bool {
        matches!(self, ScheduleSpec::Visits { .. })
    }

    /// Whether its visit counts start again with each episode.
    pub fn counts_per_episode(&self) -> bool {
        matches!(
            self,
            ScheduleSpec::Visits {
                count: VisitCount::Episode,
                ..
            }
        )
    }

    /// Whether the value changes within an episode (linear over steps).
    pub fn per_step(&self) -> bool {
        matches!(
            self,
            ScheduleSpec::Linear {
                unit: Unit::Steps,
                ..
            }
        )
    }

    /// A one-line description for screens and logs.
    pub fn describe(&self) -> String {
        match self {
            ScheduleSpec::Constant { value } => format!("{value}"),
            ScheduleSpec::Exponential { start, decay, min } => {
                format!("{start} x {decay}/episode, min {min}")
            }
            ScheduleSpec::Linear {
                start,
                end,
                over,
                unit,
            } => format!(
                "{start} -> {end} over {over} {}",
                if *unit == Unit::Steps {
                    "steps"
                } else {
                    "episodes"
                }
            ),
            ScheduleSpec::Window {
                start,
                end,
                from,
                to,
            } => format!("{start} -> {end} from episode {from} to {to}"),
            ScheduleSpec::Visits { n0, min, count } => format!(
                "{n0}/({n0}+visits{}), min {min}",
                if *count == VisitCount::Episode {
                    " this episode"
                } else {
                    ""
                }
            ),
        }
    }
}

/// A schedule in use: its spec and where it stands.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Schedule {
    spec: ScheduleSpec,
    /// The value for the current episode (exponential: the running product).
    current: f64,
}

impl Schedule {
    pub fn new(spec: ScheduleSpec) -> Self {
        Schedule {
            current: spec.initial(),
            spec,
        }
    }

    pub fn spec(&self) -> &ScheduleSpec {
        &self.spec
    }

    /// Moves to episode `episode` (0-based), which starts after `steps` steps in all.
    pub fn begin_episode(&mut self, episode: u64, steps: u64) {
        self.current = match &self.spec {
            ScheduleSpec::Constant { value } => *value,
            // Applied once per finished episode, as the reports' loops do.
            ScheduleSpec::Exponential { decay, min, .. } if episode > 0 => {
                (self.current * decay).max(*min)
            }
            ScheduleSpec::Exponential { start, .. } => *start,
            ScheduleSpec::Linear {
                unit: Unit::Steps, ..
            } => self.at_step(steps),
            ScheduleSpec::Linear {
                start, end, over, ..
            } => linear(*start, *end, episode as f64 / (*over).max(1) as f64),
            ScheduleSpec::Window {
                start,
                end,
                from,
                to,
            } => {
                if episode <= *from {
                    *start
                } else if episode >= *to {
                    *end
                } else {
                    linear(*start, *end, (episode - from) as f64 / (to - from) as f64)
                }
            }
            ScheduleSpec::Visits { .. } => self.current,
        };
    }

    /// The value at total step `steps`, for step-based linear schedules (others: the
    /// episode's value).
    #[inline]
    pub fn at_step(&self, steps: u64) -> f64 {
        match &self.spec {
            ScheduleSpec::Linear {
                start,
                end,
                over,
                unit: Unit::Steps,
            } => linear(*start, *end, steps as f64 / (*over).max(1) as f64),
            _ => self.current,
        }
    }

    /// The value in a state visited `visits` times before, for visit-count schedules (others:
    /// the episode's value).
    #[inline]
    pub fn at_visits(&self, visits: u32) -> f64 {
        match &self.spec {
            ScheduleSpec::Visits { n0, min, .. } => (n0 / (n0 + visits as f64)).max(*min),
            _ => self.current,
        }
    }

    /// The value for the current episode (visit-count schedules: for an unvisited state).
    pub fn value(&self) -> f64 {
        self.current
    }

    /// Replaces the schedule by a constant from now on (a live change from the screen).
    pub fn set_constant(&mut self, value: f64) {
        self.spec = ScheduleSpec::Constant { value };
        self.current = value;
    }
}

fn linear(start: f64, end: f64, frac: f64) -> f64 {
    let frac = frac.clamp(0.0, 1.0);
    start + (end - start) * frac
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(spec: ScheduleSpec, episodes: u64) -> Vec<f64> {
        let mut s = Schedule::new(spec);
        (0..episodes)
            .map(|e| {
                s.begin_episode(e, e * 10);
                s.value()
            })
            .collect()
    }

    #[test]
    fn exponential_matches_the_iterated_product_with_floor() {
        let v = run(
            ScheduleSpec::Exponential {
                start: 1.0,
                decay: 0.995,
                min: 0.01,
            },
            2000,
        );
        let mut eps = 1.0f64;
        for (e, x) in v.iter().enumerate() {
            assert_eq!(x.to_bits(), eps.to_bits(), "episode {e}");
            eps = (eps * 0.995).max(0.01);
        }
        assert_eq!(*v.last().unwrap(), 0.01);
    }

    #[test]
    fn linear_window_and_constant() {
        let lin = run(
            ScheduleSpec::Linear {
                start: 1.0,
                end: 0.0,
                over: 100_000,
                unit: Unit::Episodes,
            },
            3,
        );
        assert_eq!(lin[0], 1.0);
        assert!((lin[1] - (1.0 - 1e-5)).abs() < 1e-15);
        let win = run(
            ScheduleSpec::Window {
                start: 1.0,
                end: 0.0,
                from: 1,
                to: 5,
            },
            7,
        );
        assert_eq!(win, vec![1.0, 1.0, 0.75, 0.5, 0.25, 0.0, 0.0]);
        assert_eq!(run(ScheduleSpec::constant(0.1), 3), vec![0.1; 3]);
    }

    #[test]
    fn step_and_visit_schedules() {
        let s = Schedule::new(ScheduleSpec::Linear {
            start: 1.0,
            end: 0.5,
            over: 100,
            unit: Unit::Steps,
        });
        assert_eq!(s.at_step(50), 0.75);
        assert_eq!(s.at_step(500), 0.5);
        let v = Schedule::new(ScheduleSpec::Visits {
            n0: 100.0,
            min: 0.0,
            count: VisitCount::Run,
        });
        assert_eq!(v.at_visits(0), 1.0);
        assert_eq!(v.at_visits(100), 0.5);
    }
}
