//! `rltui run -- CMD`: a program of the user's on the screen, or headless.

use anyhow::Result;

use crate::cli::RunArgs;
use rltui::external::{self, Options};
use rltui::io::RunDir;
use rltui::{headless, tui};

pub(crate) fn run_program(args: RunArgs) -> Result<()> {
    if !args.headless {
        tui::terminal::check()?;
    }
    let name = external::info::default_name(&args.command);
    let dir = args
        .out
        .clone()
        .unwrap_or_else(|| RunDir::default_path(&name));
    let run = RunDir::create(&dir)?;
    let opts = Options {
        command: args.command.clone(),
        screen: !args.headless,
        pace: args.pace.unwrap_or(rltui::pace::Pace::Max),
        tensorboard: args.tensorboard,
        changes: args.change.clone(),
        grace: std::time::Duration::from_secs_f64(args.grace),
    };
    let summary = if args.headless {
        headless::follow(super::train::armed(external::start(opts, run)?)?)?
    } else {
        tui::watch(|| external::start(opts, run))?
    };
    say!("{}", headless::describe(&summary));
    let Some(program) = &summary.program else {
        return Ok(());
    };
    for p in &program.problems {
        say!("rltui: {p}");
    }
    match program.shell_status() {
        0 => Ok(()),
        code => Err(rltui::signals::Interrupted {
            code: code.clamp(1, 255) as u8,
            message: format!(
                "the program {}; its run is in {}",
                program.ended, summary.run_dir
            ),
        }
        .into()),
    }
}
