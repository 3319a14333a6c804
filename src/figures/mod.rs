//! Figure presets: every figure and table of the five reports rltui's users start from
//! (`figures/*.toml`, embedded), each made again by `rltui figure NAME`: the runs it needs
//! with the report's own settings, the image, the numbers drawn, and a table of rltui's
//! final figures beside the report's.

mod make;
mod measure;
mod path;
mod spec;

use anyhow::{Result, bail};

pub use make::{Made, MakeOptions, header, make};
pub use measure::{Spread, final_value, mean_at};
pub use spec::{FigureSpec, MeasureKind};

/// One line per figure: `figure!(name)` embeds `figures/name.toml`.
macro_rules! figures {
    ($($name:literal),* $(,)?) => {
        /// Every figure preset: name and TOML text, in report order.
        pub const FIGURES: &[(&str, &str)] = &[
            $(($name, include_str!(concat!("../../figures/", $name, ".toml")))),*
        ];
    };
}

figures! {
    "r000_cartpole_sarsa_q",
    "r000_mountaincar_sarsa_q",
    "r000_epsilon",
    "r000_gamma",
    "r000_bins",
    "r000_alpha",
    "r001_taxi_random",
    "r001_taxi_q",
    "r001_cartpole_random",
    "r001_cartpole_q",
    "r001_mountaincar_log",
    "r001_mountaincar_success",
    "r002_fig1",
    "r002_fig2",
    "r002_fig3",
    "r002_fig4",
    "r002_fig5",
    "r002_fig6",
    "r002_fig7",
    "r002_fig8_9",
    "r002_fig10_11",
    "r002_sarsa_alpha",
    "r002_sarsa_decay",
    "r002_fig12",
    "r002_fig13",
    "r002_fig14_15",
    "r002_s11_4_bins",
    "r002_s11_4_trends",
    "r003_training_log",
    "r003_test",
    "r004_pi_path",
    "r004_alpha",
    "r004_epsilon",
    "r004_rmse",
    "r004_fig7",
    "r004_fig8_9",
    "r004_fig10_11",
    "r004_fig12_13",
    "r004_fig14_15",
}

/// The figure preset `name`, parsed.
pub fn find(name: &str) -> Result<FigureSpec> {
    match FIGURES.iter().find(|(n, _)| *n == name) {
        Some((n, text)) => FigureSpec::parse(n, text),
        None => {
            let names: Vec<&str> = FIGURES.iter().map(|(n, _)| *n).collect();
            bail!(
                "no figure named `{name}`{}; `rltui figures` lists them",
                crate::env::did_you_mean(name, &names)
            )
        }
    }
}

/// Every figure preset, parsed, in report order.
pub fn all() -> Result<Vec<(&'static str, FigureSpec)>> {
    FIGURES
        .iter()
        .map(|(n, t)| Ok((*n, FigureSpec::parse(n, t)?)))
        .collect()
}

#[cfg(test)]
mod tests {
    #[test]
    fn every_figure_preset_parses_and_its_runs_load() {
        for (name, spec) in super::all().unwrap() {
            spec.sweep(name, false, None)
                .check_runs()
                .unwrap_or_else(|e| panic!("{name}: {e:#}"));
            spec.sweep(name, true, None)
                .check_runs()
                .unwrap_or_else(|e| panic!("{name} --quick: {e:#}"));
            assert!(
                !spec.settings.trim().is_empty(),
                "{name} says where its settings come from"
            );
        }
    }
}
