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

    /// Counts take whole values only.
    pub fn is_whole(self) -> bool {
        matches!(self, Param::Batch | Param::TargetEvery)
    }
}
