//! `rltui watch` and `rltui plot`.

use anyhow::Result;

use crate::cli::{PlotArgs, WatchArgs};

pub(crate) fn run_watch(args: WatchArgs) -> Result<()> {
    let stale = args.stale.map_or(
        rltui::watch::STALE_AFTER,
        std::time::Duration::from_secs_f64,
    );
    // A folder that is not there is most often a typo: said in one line, unless the person
    // asked to wait for a run to appear there (issue 42: an empty screen waited for it).
    if !args.wait
        && let Some(missing) = args.dirs.iter().find(|d| !d.exists())
    {
        anyhow::bail!(
            "{} does not exist: check the path, or add --wait to wait for a run to start there",
            missing.display()
        );
    }
    // What was given is judged first; then whether there is a terminal to show it on.
    let screen = rltui::watch::screen_for(&args.dirs, stale)?;
    rltui::tui::terminal::check_for(
        "watch draws on a terminal only: `rltui plot DIR -o FILE.png` draws a run's curves to an image",
    )?;
    rltui::watch::run(screen, None)
}

pub(crate) fn run_plot(args: PlotArgs) -> Result<()> {
    use rltui::plot::{Band, Metric, PlotOptions, XAxis};
    let dirs: Vec<&std::path::Path> = args.dirs.iter().map(|d| d.as_path()).collect();
    let metrics = args
        .metric
        .iter()
        .map(|m| Metric::parse(m))
        .collect::<anyhow::Result<Vec<_>>>()?;
    if metrics.len() > 8 {
        anyhow::bail!(
            "{} panels are too many for one image; give at most 8 --metric",
            metrics.len()
        );
    }
    let opts = PlotOptions {
        metric: metrics.first().copied(),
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
    rltui::plot::plot(&dirs, &args.out, &opts, &metrics)?;
    say!("plot: {}", args.out.display());
    Ok(())
}
