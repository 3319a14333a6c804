//! The command line: clap definitions only; `main` dispatches.

use clap::{Args, Parser, Subcommand};

#[derive(Debug, Parser)]
#[command(
    name = "rltui",
    version,
    about = "Train reinforcement-learning agents on Gymnasium-exact environments and watch them learn"
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Option<Command>,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Raw environment stepping speed with pre-drawn random actions
    Bench(BenchArgs),
    /// List the environment ids rltui knows
    Envs,
}

#[derive(Debug, Args)]
pub struct BenchArgs {
    /// Print one JSON object mapping each env id to its steps per second
    #[arg(long)]
    pub json: bool,
    /// Environments to measure (repeatable); default: one of each family
    #[arg(long = "env", value_name = "ID")]
    pub envs: Vec<String>,
    /// Seconds aimed at for one timed run
    #[arg(long, default_value_t = 0.3, value_parser = positive_seconds)]
    pub seconds: f64,
    /// Timed runs per environment (the median is reported)
    #[arg(long, default_value_t = 5, value_parser = clap::value_parser!(u32).range(1..=1000))]
    pub repeats: u32,
}

fn positive_seconds(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(x) if x > 0.0 && x <= 600.0 => Ok(x),
        _ => Err(format!("`{s}` is not a number of seconds in (0, 600]")),
    }
}
