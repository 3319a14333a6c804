//! The body of each command, one file per command family; `main.rs` only parses and
//! dispatches.

mod bench;
mod figure;
mod run;
mod show;
mod sweep;
mod tables;
mod train;

pub(crate) use bench::run_bench;
pub(crate) use figure::{run_figure, run_figures};
pub(crate) use run::run_program;
pub(crate) use show::{run_plot, run_watch};
pub(crate) use sweep::run_sweep;
pub(crate) use tables::{run_eval, run_export};
pub(crate) use train::run_train;

/// `--jobs`, or every core the machine offers.
pub(crate) fn jobs_or_cores(jobs: Option<u64>) -> usize {
    jobs.map_or_else(
        || std::thread::available_parallelism().map_or(1, |n| n.get()),
        |j| j as usize,
    )
}
