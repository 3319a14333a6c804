//! `rltui watch` and `rltui plot`.

use anyhow::Result;

use crate::cli::{PlotArgs, WatchArgs};

pub(crate) fn run_watch(args: WatchArgs) -> Result<()> {
    rltui::watch::run(rltui::watch::screen_for(&args.dirs)?, None)
}

pub(crate) fn run_plot(args: PlotArgs) -> Result<()> {
    use rltui::plot::{Band, Metric, PlotOptions, XAxis};
    let dirs: Vec<&std::path::Path> = args.dirs.iter().map(|d| d.as_path()).collect();
    let opts = PlotOptions {
        metric: args.metric.as_deref().map(Metric::parse).transpose()?,
        x: args
            .x
            .as_deref()
            .map(XAxis::parse)
            .transpose()?
            .unwrap_or_default(),
        from: args.from,
        to: args.to,
        smooth: args.smooth,
        band: args.band.as_deref().map(Band::parse).transpose()?,
        extremes: args.extremes,
    };
    rltui::plot::plot(&dirs, &args.out, &opts)?;
    say!("plot: {}", args.out.display());
    Ok(())
}
