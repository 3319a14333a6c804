//! Files: the run folder, Q-tables (`.npy`, `.csv`, `.json`), and the atomic write every save goes
//! through (temporary file, flush, rename), so a crash leaves the old file or the new one.

mod atomic;
mod float_cells;
mod lock;
mod metrics_row;
pub mod npy;
mod run_dir;
pub mod safe_fs;
mod strict_json;
pub mod table_file;
mod tb_encoder;
mod tb_writer;
pub mod tf_event;
pub mod tfrecord;
mod timestamp;

pub use atomic::{is_unfinished_write, write_atomic};
pub use lock::{FolderLock, LOCK_FILE};
pub use metrics_row::{
    EVAL_HEADER, EVENTS_HEADER, METRICS_HEADER, MetricsRow, parse_metrics_line, read_evaluations,
    read_metrics,
};
pub use run_dir::{FileLengths, RunDir, claim_empty, is_disk_full};
pub use strict_json::check_no_duplicate_keys;
pub use tb_encoder::{TB_DIR, row_scalars};
pub use tb_writer::TbWriter;
pub use timestamp::utc_stamp;
