//! A run's stop flag: raised with every `Quit` (a key, a signal), read by the long stretches
//! of work that do not look at the command channel — evaluations above all, which can run for
//! as long as their episode count and step limit allow — so a stop is noticed within a
//! fraction of a second wherever the worker is.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use crossbeam_channel::Sender;

use super::protocol::Command;

#[derive(Clone, Debug, Default)]
pub struct StopFlag(Arc<AtomicBool>);

impl StopFlag {
    /// A flag nothing raises (work that has no run to stop).
    pub fn never() -> StopFlag {
        StopFlag::default()
    }

    pub fn raise(&self) {
        self.0.store(true, Ordering::Relaxed);
    }

    pub fn raised(&self) -> bool {
        self.0.load(Ordering::Relaxed)
    }

    /// Lowers the flag: the stop it stood for has been carried out (training has ended), and
    /// the work after it (the final test) listens for another.
    pub fn lower(&self) {
        self.0.store(false, Ordering::Relaxed);
    }
}

/// What asks a run to stop: the `Quit` for the worker's next look, and the flag for the work
/// in between.
#[derive(Clone, Debug)]
pub struct Quitter {
    pub commands: Sender<Command>,
    pub stop: StopFlag,
}

impl Quitter {
    pub fn quit(&self) {
        self.stop.raise();
        let _ = self.commands.send(Command::Quit);
    }
}
