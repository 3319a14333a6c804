//! The command line: clap definitions only; `main` dispatches.

use clap::{Args, Parser, Subcommand};

#[derive(Debug, Parser)]
#[command(
    name = "rltui",
    version,
    about = "Train reinforcement-learning agents on Gymnasium-exact environments and watch them learn"
)]
#[command(args_conflicts_with_subcommands = true)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Option<Command>,
    /// With no subcommand: train (the same options as `rltui train`)
    #[command(flatten)]
    pub train: TrainArgs,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Train an agent (the default): watch it in the terminal, or --headless
    Train(TrainArgs),
    /// List the presets with a one-line description each
    Presets,
    /// Raw environment stepping speed with pre-drawn random actions
    Bench(BenchArgs),
    /// List the environment ids rltui knows; with ids, their observation and action spaces
    Envs(EnvsArgs),
    /// Convert a saved Q-table between .npy, .csv and .json
    Export(ExportArgs),
    /// Evaluate a saved Q-table with a preset's (or config's) evaluation block
    Eval(EvalArgs),
    /// Train over a grid of varied keys times seeds, in parallel; `sweep merge` joins shards
    Sweep(SweepArgs),
    /// Draw the learning curves of run or sweep folders as an SVG or PNG image
    Plot(PlotArgs),
    /// Watch what other processes write, following it as it grows: run and sweep folders,
    /// and TensorBoard logs and Stable-Baselines3 monitor.csv files (a terminal TensorBoard)
    Watch(WatchArgs),
    /// List every figure and table of the five reports that `rltui figure` makes again
    Figures,
    /// Make one report figure again: its runs, its image (PNG and SVG), its numbers (CSV)
    /// and a table beside the report's
    Figure(FigureArgs),
    /// Run your own training program on the screen: `rltui run -- python train.py`
    /// (it reports through the rltui Python package in python/; see docs/protocol.md)
    Run(RunArgs),
}

#[derive(Debug, Args)]
pub struct RunArgs {
    /// The run folder (default runs/<script name>-<timestamp>)
    #[arg(long, value_name = "DIR")]
    pub out: Option<std::path::PathBuf>,
    /// No screen: the program's output and a progress line on the terminal, the run folder
    /// on disk
    #[arg(long)]
    pub headless: bool,
    /// The pace the program is held to from the start: max (the default: as fast as it
    /// goes), episodes per second (200), or steps per second (8steps)
    #[arg(long, value_name = "max|EP_PER_S", value_parser = parse_pace)]
    pub pace: Option<rltui::pace::Pace>,
    /// Also write a TensorBoard event file into the run folder's tb/
    #[arg(long)]
    pub tensorboard: bool,
    /// Change a parameter the program declared once it has reported EPISODE episodes, as a
    /// key would (repeatable): --change 2000:alpha=0.05
    #[arg(long, value_name = "EPISODE:NAME=VALUE")]
    pub change: Vec<rltui::external::PlannedChange>,
    /// Seconds a program asked to stop (q, Ctrl-C) has before SIGINT, then SIGTERM, then
    /// SIGKILL, each as long again
    #[arg(long, value_name = "SECS", default_value_t = 5.0, value_parser = grace_secs)]
    pub grace: f64,
    /// The program and its arguments, after --
    #[arg(last = true, required = true, value_name = "PROGRAM ARGS")]
    pub command: Vec<String>,
}

/// A count of episodes: `-5` is refused naming what is wanted (issue 42: clap said
/// "unexpected argument '-5'"). 0 goes on to the config's own check, which says what it means.
fn episode_count(s: &str) -> Result<u64, String> {
    s.trim().parse::<u64>().map_err(|_| {
        format!("`{s}` is not a number of episodes: give a whole number above 0 (say 2000)")
    })
}

fn grace_secs(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() && (0.1..=3600.0).contains(&v) => Ok(v),
        _ => Err(format!("`{s}` is not a number of seconds from 0.1 to 3600")),
    }
}

#[derive(Debug, Args)]
pub struct EnvsArgs {
    /// Environment ids to describe (their spaces, time limit and solved threshold as
    /// markdown tables); none: list every id
    pub ids: Vec<String>,
}

#[derive(Debug, Args)]
pub struct FigureArgs {
    /// The figure's name (see `rltui figures`)
    pub name: String,
    /// Seeds of every run (default: the figure's, 3 for most)
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..=1000))]
    pub seeds: Option<u64>,
    /// The figure folder (default runs/figure-NAME-<timestamp>); a folder that holds the
    /// figure's runs already is drawn again without training, an interrupted one finished
    #[arg(long, value_name = "DIR")]
    pub out: Option<std::path::PathBuf>,
    /// A small budget (a test's): the figure's quick settings, one seed unless --seeds
    #[arg(long)]
    pub quick: bool,
    /// Runs at a time (default: every core)
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..=1024))]
    pub jobs: Option<u64>,
}

#[derive(Debug, Args)]
pub struct WatchArgs {
    /// Run or sweep folders, or log folders other programs write (TensorBoard event files,
    /// as for `tensorboard --logdir`, and Stable-Baselines3 monitor.csv files)
    #[arg(required = true)]
    pub dirs: Vec<std::path::PathBuf>,
    /// Mark a log run stale once it has not been written to for this many seconds (default
    /// 180: PyTorch's SummaryWriter flushes every 120)
    #[arg(long, value_name = "SECS", value_parser = stale_secs)]
    pub stale: Option<f64>,
    /// Wait for a run folder that does not exist yet (a run about to start there), instead
    /// of refusing it
    #[arg(long)]
    pub wait: bool,
}

fn stale_secs(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 && v <= 1e9 => Ok(v),
        _ => Err(format!("{s} is not a number of seconds above 0 (say 60)")),
    }
}

#[derive(Debug, Args)]
pub struct PlotArgs {
    /// Run folders, or one sweep folder
    #[arg(required = true)]
    pub dirs: Vec<std::path::PathBuf>,
    /// The image to write: FILE.svg or FILE.png
    #[arg(short = 'o', long = "out", value_name = "FILE")]
    pub out: std::path::PathBuf,
    /// What to draw: return (default), length, success, eval_return, eval_success,
    /// eval_length, q_rmse, q_rmse_reachable, loss, epsilon, alpha, or cumulative_ before one
    /// (the mean from episode 1); repeat it for one panel per metric, one under the other
    #[arg(long, value_name = "NAME")]
    pub metric: Vec<String>,
    /// Against what: episode (default), steps or wall_s
    #[arg(long, value_name = "AXIS")]
    pub x: Option<String>,
    /// Draw from this x on
    #[arg(long, value_name = "X", allow_negative_numbers = true)]
    pub from: Option<f64>,
    /// Draw up to this x
    #[arg(long, value_name = "X", allow_negative_numbers = true)]
    pub to: Option<f64>,
    /// Points in the trailing mean (1: none; default: about a fiftieth of the curve)
    #[arg(long, value_name = "N")]
    pub smooth: Option<usize>,
    /// The band around a curve: min-max (one run's returns), std (a sweep point's seeds) or none
    #[arg(long, value_name = "KIND")]
    pub band: Option<String>,
    /// The highest and lowest value so far beside the cumulative mean (report 000's figures)
    #[arg(long)]
    pub extremes: bool,
}

#[derive(Debug, Args)]
#[command(args_conflicts_with_subcommands = true)]
pub struct SweepArgs {
    #[command(subcommand)]
    pub command: Option<SweepCommand>,
    /// The base of every run: a run preset (or a sweep preset such as cartpole_epsilon) or a
    /// config file, with `--set` overrides
    #[command(flatten)]
    pub run: RunChoice,
    /// A key and its values: --vary agent.epsilon=0.1,0.25,0.5 (repeatable: the grid is their product)
    #[arg(long, value_name = "KEY=V1,V2,...")]
    pub vary: Vec<String>,
    /// Seeds per grid point: --seed, --seed + 1, ... (default: the sweep preset's, or 1)
    #[arg(long)]
    pub seeds: Option<u64>,
    /// The first seed (default 0)
    #[arg(long)]
    pub seed: Option<u64>,
    /// The training budget of every run in episodes
    #[arg(long, allow_negative_numbers = true, value_parser = episode_count)]
    pub episodes: Option<u64>,
    /// Runs at a time (default: every core)
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..=1024))]
    pub jobs: Option<u64>,
    /// Run only the K-th of N slices of the grid: --shard 2/3 (merge them with `sweep merge`)
    #[arg(long, value_name = "K/N")]
    pub shard: Option<String>,
    /// The sweep folder (default runs/<sweep>-<timestamp>)
    #[arg(long, value_name = "DIR")]
    pub out: Option<std::path::PathBuf>,
    /// Print, instead of running, a Slurm study: an sbatch array of N shards (each of --jobs
    /// CPUs, default 1) that requeue themselves when stopped, then their merge into DIR/all;
    /// submit it with `bash FILE`
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64).range(1..=100_000),
          conflicts_with_all = ["shard", "resume", "json"])]
    pub slurm: Option<u64>,
    /// Finish the interrupted sweep in DIR: finished runs are kept, a stopped one resumes
    #[arg(long, value_name = "DIR")]
    pub resume: Option<std::path::PathBuf>,
    /// Print the summary table to stdout as one JSON object
    #[arg(long)]
    pub json: bool,
    /// Every run also writes a TensorBoard event file (`tensorboard --logdir DIR` overlays them)
    #[arg(long, conflicts_with = "resume")]
    pub tensorboard: bool,
    /// Progress on stderr instead of the screen
    #[arg(long)]
    pub headless: bool,
}

#[derive(Debug, Subcommand)]
pub enum SweepCommand {
    /// Join shard folders of one sweep into one sweep folder
    Merge(MergeArgs),
}

#[derive(Debug, Args)]
pub struct MergeArgs {
    /// The shard folders
    #[arg(required = true)]
    pub dirs: Vec<std::path::PathBuf>,
    /// The merged sweep folder
    #[arg(long, value_name = "DIR")]
    pub out: std::path::PathBuf,
    /// Print the summary table to stdout as one JSON object
    #[arg(long)]
    pub json: bool,
}

/// Which run a saved table belongs to: a preset or a config file, with overrides.
#[derive(Clone, Debug, Args, Default)]
pub struct RunChoice {
    /// A preset from `rltui presets`, such as mountaincar_q
    #[arg(long, value_name = "NAME", conflicts_with = "config")]
    pub preset: Option<String>,
    /// A TOML run configuration file
    #[arg(long, value_name = "FILE")]
    pub config: Option<std::path::PathBuf>,
    /// Override a config key, with a dotted name: --set agent.alpha=0.2 (repeatable)
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub sets: Vec<String>,
}

#[derive(Debug, Args)]
pub struct ExportArgs {
    /// The table to convert (.npy, .csv or .json)
    pub file: std::path::PathBuf,
    /// The format to write: npy, csv or json
    #[arg(long, value_name = "FORMAT")]
    pub to: String,
    /// Where to write (default: FILE with the new extension)
    #[arg(short = 'o', long = "out", value_name = "OUT")]
    pub out: Option<std::path::PathBuf>,
    /// The run the table belongs to (needed for .npy and .csv, which do not say)
    #[command(flatten)]
    pub run: RunChoice,
}

#[derive(Debug, Args)]
pub struct EvalArgs {
    /// The table to evaluate: a run folder (its qtable.npy or model.json, with its
    /// config.toml), or a table file (.npy, .csv or .json)
    #[arg(long, value_name = "RUN_OR_FILE")]
    pub load: std::path::PathBuf,
    /// Evaluation episodes (default: the run's eval.episodes)
    #[arg(long)]
    pub episodes: Option<u64>,
    /// The evaluation seed's base (train.seed; eval.seed overrides it)
    #[arg(long)]
    pub seed: Option<u64>,
    /// Print the result to stdout as one JSON object (the result's line goes to stderr)
    #[arg(long)]
    pub json: bool,
    #[command(flatten)]
    pub run: RunChoice,
}

#[derive(Debug, Args, Default)]
pub struct TrainArgs {
    #[command(flatten)]
    pub run: RunChoice,
    /// The training seed (train.seed)
    #[arg(long)]
    pub seed: Option<u64>,
    /// The training budget in episodes (train.episodes)
    #[arg(long, allow_negative_numbers = true, value_parser = episode_count)]
    pub episodes: Option<u64>,
    /// Train without the screen: progress on stderr, the run folder on disk
    #[arg(long)]
    pub headless: bool,
    /// The run folder (default runs/<preset>-<timestamp>)
    #[arg(long, value_name = "DIR")]
    pub out: Option<String>,
    /// Print the summary to stdout as one JSON object
    #[arg(long)]
    pub json: bool,
    /// The screen's pace from the start: max, or episodes per second (200), or steps per
    /// second (8steps); default: the budget stretched to about 30 seconds
    #[arg(long, value_name = "max|EP_PER_S", value_parser = parse_pace, conflicts_with = "headless")]
    pub pace: Option<rltui::pace::Pace>,
    /// With --resume: train on to this many steps in all
    #[arg(long, requires = "resume", conflicts_with = "episodes")]
    pub steps: Option<u64>,
    /// Also write a TensorBoard event file into the run folder's tb/ (output.tensorboard)
    #[arg(long, conflicts_with = "resume")]
    pub tensorboard: bool,
    /// Continue the run in this folder from its checkpoint (with --episodes: to that total)
    #[arg(long, value_name = "RUN_DIR", conflicts_with_all = ["preset", "config", "sets", "seed", "out"])]
    pub resume: Option<std::path::PathBuf>,
}

#[derive(Debug, Args)]
pub struct BenchArgs {
    /// Print one JSON object mapping each env id to its steps per second
    #[arg(long)]
    pub json: bool,
    /// Environments to measure (repeatable); default: one of each family
    #[arg(long = "env", value_name = "ID")]
    pub envs: Vec<String>,
    /// Measure headless training of presets instead, beside raw stepping of their envs and, for cartpole_q, mountaincar_q and taxi_q, their hand-written floors (run alternately)
    #[arg(long)]
    pub train: bool,
    /// Measure training with the screen attached (on a test backend) against headless
    #[arg(long, conflicts_with = "train")]
    pub tui: bool,
    /// Headless training of presets without and with a TensorBoard event file (alternating)
    #[arg(long, conflicts_with_all = ["train", "tui"])]
    pub tensorboard: bool,
    /// Time a sweep preset on 1 thread and on every core (repeated, medians)
    #[arg(long, value_name = "SWEEP", conflicts_with_all = ["train", "tui"])]
    pub sweep: Option<String>,
    /// Presets to train with --train or --tui (repeatable)
    #[arg(long = "preset", value_name = "NAME")]
    pub presets: Vec<String>,
    /// Episodes per run with --tui
    #[arg(long, default_value_t = 200_000)]
    pub episodes: u64,
    /// Budgets to time with --train: the preset's own episodes, a long run of at least half a second, or both
    #[arg(long, value_name = "own|long|both", default_value = "both", value_parser = parse_budgets)]
    pub budget: rltui::bench::Budgets,
    /// With --train: the long budget's episodes instead of each preset's own long budget
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64).range(1..))]
    pub long_episodes: Option<u64>,
    /// Seconds aimed at for one timed run
    #[arg(long, default_value_t = 0.3, value_parser = positive_seconds)]
    pub seconds: f64,
    /// Timed runs per environment (the median is reported)
    #[arg(long, default_value_t = 5, value_parser = clap::value_parser!(u32).range(1..=1000))]
    pub repeats: u32,
}

fn parse_budgets(s: &str) -> Result<rltui::bench::Budgets, String> {
    s.parse()
}

fn parse_pace(s: &str) -> Result<rltui::pace::Pace, String> {
    s.parse()
}

fn positive_seconds(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(x) if x > 0.0 && x <= 600.0 => Ok(x),
        _ => Err(format!("`{s}` is not a number of seconds in (0, 600]")),
    }
}
