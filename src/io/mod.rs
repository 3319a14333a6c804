//! Files: the run folder, Q-tables in numpy's format, and the atomic write every save goes
//! through (temporary file, flush, rename), so a crash leaves the old file or the new one.

mod atomic;
pub mod npy;
pub mod qtable_files;
mod run_dir;
mod timestamp;

pub use atomic::write_atomic;
pub use run_dir::{MetricsRow, RunDir};
pub use timestamp::utc_stamp;
