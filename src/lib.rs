//! rltui: reinforcement learning on Gymnasium-exact classic environments, watched and steered
//! live in the terminal.

pub mod bench;
pub mod env;
