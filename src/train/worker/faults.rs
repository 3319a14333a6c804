//! Numbers that stop being numbers: a table's refused update or a model's non-finite
//! weights, caught within the stretch that made them and said once, with the parameter to
//! change.

use super::*;

impl Trainer {
    /// Catches values that stopped being numbers, within the stretch that made them: a
    /// table's refused update (looked at after every stretch, at most one episode), a
    /// model's non-finite weights (after every episode). A run with a screen pauses, so the
    /// user can lower the parameter and go on; one without stops.
    pub(super) fn check_numbers(&mut self, ended: bool) -> Result<()> {
        // Only a fault costs more than a look: the parameters are read once one is found.
        let fault = match &mut self.learner {
            Learner::Table(agent) => match agent.take_fault() {
                Some(f) => Some(f),
                None => return Ok(()),
            },
            Learner::Model(m) => {
                if !ended || self.poisoned || m.is_consistent() {
                    return Ok(());
                }
                None
            }
        };
        let (alpha, gamma) = (self.alpha.value(), self.learner.gamma());
        let (what, message) = match fault {
            Some(f) => (
                format!("Q[{}, {}]", f.state, f.action),
                describe_fault(&f, alpha, gamma, self.episodes, self.steps),
            ),
            None => {
                self.poisoned = true;
                (
                    "weights".to_string(),
                    format!(
                        "the model's weights became infinite or NaN in episode {} (step {}): \
                         lower agent.alpha, the learning rate (now {alpha}), or agent.gamma \
                         (now {gamma}), or make the rewards smaller; the model saved before \
                         stays on disk",
                        self.episodes + 1,
                        self.steps
                    ),
                )
            }
        };
        self.record(EventKind::Fault, &what, "", "non-finite")?;
        if self.control.linger {
            let _ = self
                .events
                .try_send(Event::Log(format!("paused: {message}")));
            if !self.control.paused {
                self.control.paused = true;
                self.send_progress(true);
            }
        } else {
            self.stopped = Some(StopReason::NonFinite);
        }
        self.fault.get_or_insert(message);
        Ok(())
    }
}

/// One line on a refused update: where, what it would have written, and which parameter to
/// change (the discount or the rewards when the target itself is not a number, else the step
/// size).
fn describe_fault(
    f: &crate::agent::Fault,
    alpha: f64,
    gamma: f64,
    episodes: u64,
    steps: u64,
) -> String {
    let advice = if f.target.is_finite() {
        format!(
            "lower agent.alpha (now {alpha}) or make the rewards smaller (agent.gamma is {gamma})"
        )
    } else {
        format!(
            "make the rewards smaller or lower agent.gamma (now {gamma}; agent.alpha is {alpha})"
        )
    };
    format!(
        "Q[{}, {}] would have become {} in episode {} (step {}; value {:e}, target {:e}): the \
         update was refused and the table kept finite; {advice}",
        f.state,
        f.action,
        f.would_be,
        episodes + 1,
        steps,
        f.value,
        f.target
    )
}
