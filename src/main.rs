//! rltui's entry point: parse, dispatch, and turn every error into one line and exit code 2.

mod cli;

use std::io::IsTerminal;
use std::process::ExitCode;

use anyhow::Result;
use clap::{CommandFactory, Parser};

use cli::{Cli, Command};
use rltui::{env, presets};

/// `eprintln!` that never panics: after a hang-up stderr is a dead terminal, and a panic here
/// would end the process before the run has closed.
macro_rules! say {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stderr(), $($t)*);
    }};
}

/// `println!` that returns its failure instead of panicking: a closed pipe (`| head`) as
/// [`ClosedStdout`], which ends the program quietly, anything else (a full disk) as a
/// one-line error.
macro_rules! out {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        let mut o = std::io::stdout().lock();
        writeln!(o, $($t)*).and_then(|_| o.flush()).map_err(stdout_error)
    }};
}

/// [`out!`] without the newline.
macro_rules! out_raw {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        let mut o = std::io::stdout().lock();
        write!(o, $($t)*).and_then(|_| o.flush()).map_err(stdout_error)
    }};
}

mod commands;

use commands::{
    run_bench, run_eval, run_export, run_figure, run_figures, run_plot, run_program, run_sweep,
    run_train, run_watch,
};

/// Whoever read stdout has gone (`rltui presets | head -1`): nothing is wrong, nothing is said.
#[derive(Debug, thiserror::Error)]
#[error("stdout was closed")]
struct ClosedStdout;

pub(crate) fn stdout_error(e: std::io::Error) -> anyhow::Error {
    if e.kind() == std::io::ErrorKind::BrokenPipe {
        ClosedStdout.into()
    } else {
        anyhow::anyhow!("cannot write to stdout: {e}")
    }
}

fn main() -> ExitCode {
    rltui::train::panics::install();
    rltui::signals::survive_file_size_limit();
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => return command_line_error(e),
    };
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) if e.downcast_ref::<ClosedStdout>().is_some() => ExitCode::SUCCESS,
        Err(e) => {
            say!("rltui: {e:#}");
            match e.downcast_ref::<rltui::signals::Interrupted>() {
                Some(i) => ExitCode::from(i.code),
                None => ExitCode::from(2),
            }
        }
    }
}

/// Help and the version as clap prints them; a wrong command line as one line, exit 2.
fn command_line_error(e: clap::Error) -> ExitCode {
    use clap::error::ErrorKind;
    if matches!(
        e.kind(),
        ErrorKind::DisplayHelp
            | ErrorKind::DisplayVersion
            | ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand
    ) {
        let _ = e.print();
        return ExitCode::SUCCESS;
    }
    let text = e.render().to_string();
    say!("rltui: {}", one_line_usage_error(&text));
    ExitCode::from(2)
}

/// clap's several-line error as one line: its first line, with the names it lists under it
/// ("the following required arguments were not provided: --out <FILE>"), clap's tip, and the
/// help of the (sub)command the usage line names (`rltui plot --help`).
fn one_line_usage_error(text: &str) -> String {
    let mut lines = text.lines();
    let first = lines.next().unwrap_or_default();
    let first = first.strip_prefix("error: ").unwrap_or(first).trim_end();
    // The lines a "…:" first line introduces: indented, up to the first blank line.
    let listed: Vec<&str> = text
        .lines()
        .skip(1)
        .take_while(|l| !l.trim().is_empty())
        .filter(|l| l.starts_with(' '))
        .map(str::trim)
        .collect();
    let head = match first.strip_suffix(':') {
        Some(intro) if !listed.is_empty() => format!("{intro}: {}", listed.join(", ")),
        _ => first.to_string(),
    };
    // clap's suggestion ("a similar argument exists: '--preset'") is kept on the line.
    let tip = text
        .lines()
        .find_map(|l| l.trim().strip_prefix("tip: "))
        .map(|t| format!(" ({t})"))
        .unwrap_or_default();
    format!("{head}{tip}; see `{} --help`", usage_command(text))
}

/// The command a clap usage line names: `rltui plot` from "Usage: rltui plot --out <FILE> …".
fn usage_command(text: &str) -> String {
    let words: Vec<&str> = text
        .lines()
        .find_map(|l| l.trim().strip_prefix("Usage: "))
        .map(|u| {
            u.split_whitespace()
                .take_while(|w| !w.starts_with(['-', '<', '[']))
                .collect()
        })
        .unwrap_or_default();
    if !words.is_empty() {
        return words.join(" ");
    }
    // A value clap could not parse comes without a usage line: the subcommand typed, if any.
    let typed = std::env::args().nth(1).unwrap_or_default();
    match Cli::command().find_subcommand(&typed) {
        Some(sub) => format!("rltui {}", sub.get_name()),
        None => "rltui".to_string(),
    }
}

fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Some(Command::Bench(args)) => run_bench(args),
        Some(Command::Train(args)) => run_train(args),
        Some(Command::Presets) => {
            // Wrapped to a terminal's width; one line each for a pipe (grep, cut).
            let width = std::io::stdout()
                .is_terminal()
                .then(|| ratatui::crossterm::terminal::size().ok())
                .flatten()
                .map(|(w, _)| w as usize);
            for name in presets::names().into_iter().chain(presets::sweep_names()) {
                out_raw!("{}", presets::listing(name, width))?;
            }
            Ok(())
        }
        Some(Command::Sweep(args)) => run_sweep(args),
        Some(Command::Figures) => run_figures(),
        Some(Command::Figure(args)) => run_figure(args),
        Some(Command::Plot(args)) => run_plot(args),
        Some(Command::Watch(args)) => run_watch(args),
        Some(Command::Export(args)) => run_export(args),
        Some(Command::Eval(args)) => run_eval(args),
        Some(Command::Run(args)) => run_program(args),
        Some(Command::Envs(args)) if args.ids.is_empty() => {
            for id in env::known_ids() {
                out!("{id}")?;
            }
            Ok(())
        }
        Some(Command::Envs(args)) => {
            let tables: Vec<String> = args
                .ids
                .iter()
                .map(|id| env::spaces_table(id))
                .collect::<Result<_, _>>()?;
            out!("{}", tables.join("\n").trim_end())?;
            Ok(())
        }
        // `rltui` alone shows the help; any flag without a run (`rltui --headless`) is an
        // error naming what is missing.
        None if std::env::args_os().len() <= 1 => {
            Cli::command().print_help()?;
            Ok(())
        }
        None => run_train(cli.train),
    }
}
