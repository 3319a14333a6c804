//! rltui: reinforcement learning on Gymnasium-exact classic environments, watched and steered
//! live in the terminal.

pub mod agent;
pub mod bench;
pub mod config;
pub mod discretize;
pub mod env;
pub mod external;
pub mod features;
pub mod figures;
pub mod fmt;
pub mod headless;
pub mod io;
pub mod key_type;
pub mod pace;
pub mod param;
pub mod plot;
pub mod presets;
pub mod saved;
pub mod schedule;
pub mod signals;
pub mod sweep;
pub mod train;
pub mod tui;
pub mod watch;
