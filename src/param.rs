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
    /// A setting a program of the user's declared (`rltui run`), by its own name.
    Program(ProgramRef),
}

/// A parameter a program declared: its name, range and how a key steps it. Made once per
/// run and kept for the life of the process ([`ProgramParam::declare`]), so that `Param`
/// stays a small `Copy` value however many names programs bring.
#[derive(Debug, PartialEq)]
pub struct ProgramParam {
    pub name: &'static str,
    pub min: f64,
    pub max: f64,
    /// A count (a batch size): whole values only.
    pub whole: bool,
    /// A discount: stepped by 0.01 rather than by a quarter.
    pub additive: bool,
}

/// A declared parameter, compared by identity.
#[derive(Clone, Copy, Debug)]
pub struct ProgramRef(pub &'static ProgramParam);

impl PartialEq for ProgramRef {
    fn eq(&self, other: &Self) -> bool {
        std::ptr::eq(self.0, other.0)
    }
}
impl Eq for ProgramRef {}
impl std::hash::Hash for ProgramRef {
    fn hash<H: std::hash::Hasher>(&self, h: &mut H) {
        (self.0 as *const ProgramParam as usize).hash(h)
    }
}

impl ProgramParam {
    /// A program's parameter `name` with the range it declared; where it declared none, the
    /// range its well-known name implies (a rate, a discount, an exploration rate lie in
    /// [0, 1]), else any value of its sign.
    pub fn declare(
        name: &str,
        value: f64,
        min: Option<f64>,
        max: Option<f64>,
        whole: bool,
    ) -> Param {
        let known = matches!(
            name,
            "alpha"
                | "lr"
                | "learning_rate"
                | "gamma"
                | "discount"
                | "epsilon"
                | "eps"
                | "exploration_rate"
        );
        let (lo, hi) = if known {
            (0.0, 1.0)
        } else if value >= 0.0 {
            (0.0, f64::INFINITY)
        } else {
            (f64::NEG_INFINITY, f64::INFINITY)
        };
        let p = ProgramParam {
            name: Box::leak(name.to_string().into_boxed_str()),
            min: min.unwrap_or(lo).min(value),
            max: max.unwrap_or(hi).max(value),
            whole,
            additive: matches!(name, "gamma" | "discount"),
        };
        Param::Program(ProgramRef(Box::leak(Box::new(p))))
    }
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
            Param::Program(p) => p.0.name,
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
            Param::Program(p) => (p.0.min, p.0.max),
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
            Param::Program(p) if p.0.additive => {
                (v + if up { 0.01 } else { -0.01 }).clamp(p.0.min, p.0.max)
            }
            Param::Program(p) if p.0.whole => {
                let x = if up {
                    (v * 1.25).round().max(v + 1.0)
                } else {
                    (v / 1.25).round().min(v - 1.0)
                };
                x.clamp(p.0.min, p.0.max)
            }
            Param::Program(p) => {
                let x = match (v, up) {
                    (0.0, true) => 0.01,
                    (v, true) if v < 0.0 => v / 1.25,
                    (v, true) => v * 1.25,
                    (v, false) if v < 0.0 => v * 1.25,
                    (v, false) => v / 1.25,
                };
                // Six significant digits: a learning rate of 3e-4 steps to 3.75e-4, not 0.
                let x = if x == 0.0 {
                    0.0
                } else {
                    let mag = 10f64.powi(5 - x.abs().log10().floor() as i32);
                    (x * mag).round() / mag
                };
                x.clamp(p.0.min, p.0.max)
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
        match self {
            Param::Batch | Param::TargetEvery => true,
            Param::Program(p) => p.0.whole,
            _ => false,
        }
    }
}
