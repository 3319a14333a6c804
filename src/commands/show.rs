//! `rltui watch` and `rltui plot`.

use anyhow::Result;

use crate::cli::{PlotArgs, WatchArgs};

pub(crate) fn run_watch(args: WatchArgs) -> Result<()> {
    rltui::watch::run(rltui::watch::screen_for(&args.dirs)?, None)
}

pub(crate) fn run_plot(args: PlotArgs) -> Result<()> {
    let dirs: Vec<&std::path::Path> = args.dirs.iter().map(|d| d.as_path()).collect();
    rltui::plot::plot(&dirs, &args.out)?;
    say!("plot: {}", args.out.display());
    Ok(())
}
