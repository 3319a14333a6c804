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
        own_process: true,
    };
    let started = if args.headless {
        external::start(opts, run).and_then(|h| headless::follow(super::train::armed(h)?))
    } else {
        tui::watch(|| external::start(opts, run))
    };
    let summary = match started {
        Ok(s) => s,
        Err(e) => {
            if e.downcast_ref::<external::NotStarted>().is_some() {
                // The program never started (a wrong name): the folder made for it goes, so
                // the same command, corrected, can use it. Any other error (a full disk) keeps
                // every row the run recorded.
                for name in ["metrics.csv", "events.csv", "eval.csv", "program.log"] {
                    let _ = std::fs::remove_file(dir.join(name));
                }
                let _ = std::fs::remove_dir(&dir);
            }
            return Err(e);
        }
    };
    say!("{}", headless::describe(&summary));
    let Some(program) = &summary.program else {
        return Ok(());
    };
    if !args.headless {
        // Said on the status line as they came, which has gone with the screen; headless
        // runs said each on stderr already.
        for p in &program.problems {
            say!("rltui: {p}");
        }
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
