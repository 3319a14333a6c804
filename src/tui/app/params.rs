//! The parameter panel's part of the state: which parameters this run's agent takes (the
//! budget last), what each line shows, and how a key or a typed value changes one (within its
//! range, a batch by powers of two, the budget only upward).

use super::*;

impl App {
    /// The panel's lines: the run's parameters (`None` is the budget, always last).
    pub(super) fn slots(&self) -> Vec<Option<Param>> {
        let mut slots: Vec<Option<Param>> = match &self.info {
            Some(info) => info.params.iter().map(|s| Some(s.param)).collect(),
            None => DEFAULT_PARAMS.iter().copied().map(Some).collect(),
        };
        slots.push(None);
        slots
    }

    /// Whether this run's agent takes `param` (the panel lists it).
    pub fn has_param(&self, param: Param) -> bool {
        match &self.info {
            Some(info) => info.params.iter().any(|s| s.param == param),
            None => DEFAULT_PARAMS.contains(&param),
        }
    }

    /// How many lines the parameter panel has.
    pub fn panel_len(&self) -> usize {
        self.slots().len()
    }

    pub(super) fn slot(&self, i: usize) -> Option<Param> {
        self.slots().get(i).copied().flatten()
    }

    pub(super) fn label(&self, i: usize) -> String {
        match self.slot(i) {
            Some(p) => self
                .info
                .as_ref()
                .and_then(|info| info.params.iter().find(|s| s.param == p))
                .map_or(p.name(), |s| s.label)
                .to_string(),
            None => "budget".into(),
        }
    }

    /// What the parameter panel shows, line by line.
    pub fn panel_rows(&self) -> Vec<PanelRow> {
        (0..self.panel_len())
            .map(|i| {
                let param = self.slot(i);
                let value = match (param, self.progress.as_ref()) {
                    (_, None) => String::new(),
                    (None, Some(p)) => match p.budget {
                        Budget::Episodes(n) => format!("{} ep", crate::fmt::count(n)),
                        Budget::Steps(n) => format!("{} steps", crate::fmt::count(n)),
                        // A program of the user's runs for as long as it decides.
                        Budget::None if self.is_program() => "its own".into(),
                        Budget::None => "-".into(),
                    },
                    (Some(param), Some(p)) => match p.value(param) {
                        Some(v) if param.is_whole() => format!("{v:.0}"),
                        // A learning rate of 3e-4 keeps its digits, where four decimals would
                        // show 0.0003 for 3.75e-4 too.
                        Some(v) if v != 0.0 && v.abs() < 0.01 => format!("{v:.3e}"),
                        Some(v) => format!("{v:.4}"),
                        None => "-".into(),
                    },
                };
                // A change makes a schedule a constant from the episode it took effect at.
                let changed = param.and_then(|p| {
                    let what = format!("set {}", p.name());
                    self.markers.iter().rev().find(|(_, w)| *w == what)
                });
                let note = match (param, changed) {
                    (_, Some((episode, _))) => {
                        format!("set at ep {}", crate::fmt::count(*episode))
                    }
                    (None, _) => String::new(),
                    (Some(p), None) => self
                        .info
                        .as_ref()
                        .and_then(|i| i.params.iter().find(|s| s.param == p))
                        .map(|s| s.note.clone())
                        .unwrap_or_default(),
                };
                PanelRow {
                    label: self.label(i),
                    value,
                    note,
                }
            })
            .collect()
    }

    pub(super) fn param_value(&self, i: usize) -> Option<f64> {
        let p = self.progress.as_ref()?;
        match self.slot(i) {
            Some(param) => p.value(param),
            None => Some(match p.budget {
                Budget::Episodes(n) | Budget::Steps(n) => n as f64,
                Budget::None => 0.0,
            }),
        }
    }

    /// Whether line `i` is shown but not steerable (a planner's discount); says why and how
    /// to plan with another value in the status line.
    pub(super) fn refuses_fixed(&mut self, i: usize) -> bool {
        let Some(info) = &self.info else {
            return false;
        };
        let Some(slot) = self
            .slot(i)
            .and_then(|p| info.params.iter().find(|s| s.param == p && s.fixed))
        else {
            return false;
        };
        let value = self
            .param_value(i)
            .map_or(String::new(), |v| format!(" {v}"));
        let why = format!(
            "{} solves the model once, with {}{value}: to plan with another, run again with \
             --set agent.{}=VALUE",
            info.agent,
            slot.label,
            slot.param.name()
        );
        self.refuse(why);
        true
    }

    pub(super) fn set(&mut self, i: usize, value: f64) -> Vec<Command> {
        if self.refuses_fixed(i) {
            return vec![];
        }
        let Some(param) = self.slot(i) else {
            return self.set_budget(value);
        };
        let label = self.label(i);
        let (lo, hi) = param.range();
        if !value.is_finite() || value < lo || value > hi {
            self.refuse(format!("{label} must be in [{lo}, {hi}]"));
            return vec![];
        }
        if param.is_whole() && value.fract() != 0.0 {
            self.refuse(format!("{label} must be a whole number"));
            return vec![];
        }
        self.status = format!("{label} → {value} from the next episode");
        vec![Command::Set(param, value)]
    }

    /// A typed budget: up to anything (asked once more past a hundredfold: `1e9` for `7000`
    /// is a typo more often than a plan), down to anything above what is done (issue 42).
    fn set_budget(&mut self, value: f64) -> Vec<Command> {
        let Some(p) = self.progress.as_ref() else {
            return vec![];
        };
        let (current, done, unit) = match p.budget {
            Budget::Episodes(n) => (n, p.episodes, "episodes"),
            Budget::Steps(n) => (n, p.steps, "steps"),
            Budget::None => {
                self.refuse("this run has no budget to change");
                return vec![];
            }
        };
        let target = value.round();
        if !target.is_finite() || target <= done as f64 || target > u64::MAX as f64 {
            self.refuse(format!(
                "the budget must stay above the {} {unit} done",
                crate::fmt::count(done)
            ));
            return vec![];
        }
        let target = target as u64;
        if target == current {
            self.refuse(format!(
                "the budget is {} already",
                crate::fmt::count(current)
            ));
            return vec![];
        }
        let fold = target as f64 / current.max(1) as f64;
        if fold > 100.0 && self.confirm_budget != Some(target) {
            self.confirm_budget = Some(target);
            self.refuse(format!(
                "{} is {}x the budget of {}: enter again to grow it that far, or correct it",
                crate::fmt::count(target),
                crate::fmt::count(fold.round() as u64),
                crate::fmt::count(current)
            ));
            return vec![];
        }
        self.confirm_budget = None;
        if target > current {
            self.status = format!(
                "budget +{} {unit} from the next look at the commands",
                target - current
            );
            vec![Command::ExtendBudget(target - current)]
        } else {
            self.status = format!("budget down to {} {unit}", crate::fmt::count(target));
            vec![Command::SetBudget(target)]
        }
    }

    pub(super) fn step_param(&mut self, up: bool) -> Vec<Command> {
        if self.refuses_fixed(self.selected) || !self.worker_listens() {
            return vec![];
        }
        let Some(v) = self.param_value(self.selected) else {
            return vec![];
        };
        let next = match self.slot(self.selected) {
            None => {
                if !up {
                    self.refuse(
                        "← grows no budget down: enter types a lower one (above the episodes done)",
                    );
                    return vec![];
                }
                v + (v / 10.0).max(1.0).round()
            }
            Some(param) => param.step(v, up),
        };
        self.set(self.selected, next)
    }
}
