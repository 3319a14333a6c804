//! The hyperparameters a run can change while it trains: named the same in `events.csv`, in
//! `train.changes` and on the screen.

/// A hyperparameter that can change while training runs: the schedules' two, the discount,
/// and the model agents' own (DQN's minibatch and target period, REINFORCE's baseline rate).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Param {
    Alpha,
    Gamma,
    Epsilon,
    /// DQN's minibatch size.
    Batch,
    /// DQN's target-network period, in the unit the run counts it in.
    TargetEvery,
    /// REINFORCE's baseline learning rate.
    BaselineAlpha,
}

impl Param {
    pub const ALL: [Param; 6] = [
        Param::Alpha,
        Param::Gamma,
        Param::Epsilon,
        Param::Batch,
        Param::TargetEvery,
        Param::BaselineAlpha,
    ];

    /// The name in `events.csv` and in `train.changes`.
    pub fn name(self) -> &'static str {
        match self {
            Param::Alpha => "alpha",
            Param::Gamma => "gamma",
            Param::Epsilon => "epsilon",
            Param::Batch => "batch",
            Param::TargetEvery => "target_every",
            Param::BaselineAlpha => "baseline_alpha",
        }
    }

    pub fn from_name(name: &str) -> Option<Param> {
        Param::ALL.into_iter().find(|p| p.name() == name)
    }

    /// The values a parameter may take, inclusive.
    pub fn range(self) -> (f64, f64) {
        match self {
            Param::Alpha | Param::BaselineAlpha => (1e-6, 1.0),
            Param::Gamma | Param::Epsilon => (0.0, 1.0),
            Param::Batch => (1.0, 65_536.0),
            Param::TargetEvery => (1.0, 1e9),
        }
    }

    /// The value one key press up (or down) from `v`: the discount by 0.01, a minibatch by
    /// powers of two, a period by a quarter and at least one, a rate by a quarter (rounded
    /// to six decimals), each within its range.
    pub fn step(self, v: f64, up: bool) -> f64 {
        match self {
            Param::Gamma => (v + if up { 0.01 } else { -0.01 }).clamp(0.0, 1.0),
            Param::Batch => {
                if up {
                    v * 2.0
                } else {
                    (v / 2.0).floor().max(1.0)
                }
            }
            Param::TargetEvery => {
                if up {
                    (v * 1.25).round().max(v + 1.0)
                } else {
                    (v / 1.25).round().min(v - 1.0).max(1.0)
                }
            }
            Param::Alpha | Param::Epsilon | Param::BaselineAlpha => {
                let (lo, hi) = self.range();
                let x = if up {
                    if v <= 0.0 { 0.01 } else { v * 1.25 }
                } else {
                    v / 1.25
                };
                ((x * 1e6).round() / 1e6).clamp(lo.max(0.0), hi)
            }
        }
    }

    /// Counts take whole values only.
    pub fn is_whole(self) -> bool {
        matches!(self, Param::Batch | Param::TargetEvery)
    }
}
