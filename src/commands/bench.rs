//! `rltui bench`: raw stepping, training beside stepping, and training with the screen.

use anyhow::Result;

use crate::cli::BenchArgs;
use crate::stdout_error;
use rltui::bench::{self, BenchOptions};
use rltui::config::{self, Overrides, Source};
use rltui::env;

pub(crate) fn run_bench(args: BenchArgs) -> Result<()> {
    if let Some(name) = &args.sweep {
        let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
        let r = bench::bench_sweep(name, cores.max(2), (args.repeats as usize).clamp(1, 5))?;
        if args.json {
            out!("{}", serde_json::to_string(&r)?)?;
        } else {
            out!(
                "sweep {}: {} runs · 1 job {:.2} s · {} jobs {:.2} s · speed-up {:.2}x (medians of {})",
                r.sweep,
                r.runs,
                r.one_job_s,
                r.jobs,
                r.many_jobs_s,
                r.speedup,
                r.repeats
            )?;
        }
        return Ok(());
    }
    if args.train {
        return run_train_bench(args);
    }
    if args.tensorboard {
        return run_tensorboard_bench(args);
    }
    if args.tui {
        return run_tui_bench(args);
    }
    let ids: Vec<String> = if args.envs.is_empty() {
        bench::DEFAULT_ENVS.iter().map(|s| s.to_string()).collect()
    } else {
        args.envs
    };
    // Check every id before measuring anything.
    for id in &ids {
        env::EnvId::parse(id)?;
    }
    let opts = BenchOptions {
        seconds: args.seconds,
        repeats: args.repeats as usize,
        seed: 0,
    };
    let mut results = Vec::new();
    for id in &ids {
        if !args.json {
            eprint!("measuring {id}...\r");
        }
        results.push(bench::bench_env(id, &opts)?);
    }
    if args.json {
        let map: serde_json::Map<String, serde_json::Value> = results
            .iter()
            .map(|r| (r.env.clone(), serde_json::json!(r.steps_per_s_median)))
            .collect();
        out!("{}", serde_json::Value::Object(map))?;
    } else {
        eprint!("{:40}\r", "");
        out_raw!("{}", bench::format_table(&results))?;
    }
    Ok(())
}

pub(crate) fn run_tensorboard_bench(args: BenchArgs) -> Result<()> {
    let presets = presets_or(args.presets, bench::DEFAULT_TRAIN_PRESETS);
    let mut results = Vec::new();
    for p in &presets {
        results.push(bench::bench_tensorboard(p, args.repeats as usize)?);
    }
    if args.json {
        out!("{}", serde_json::to_string(&results)?)?;
    } else {
        out!(
            "{:<16} {:>12} {:>14} {:>7}",
            "preset",
            "plain/s",
            "tensorboard/s",
            "ratio"
        )?;
        for r in &results {
            out!(
                "{:<16} {:>12} {:>14} {:>7.3}",
                r.preset,
                rltui::fmt::human(r.plain_steps_per_s),
                rltui::fmt::human(r.tensorboard_steps_per_s),
                r.ratio
            )?;
        }
    }
    Ok(())
}

pub(crate) fn run_tui_bench(args: BenchArgs) -> Result<()> {
    let presets = presets_or(args.presets, &["mountaincar_q", "cartpole_q", "taxi_q"]);
    let repeats = (args.repeats as usize).min(5);
    let mut results = Vec::new();
    for p in &presets {
        results.push(bench::bench_tui(p, args.episodes, repeats)?);
    }
    if args.json {
        out!("{}", serde_json::to_string(&results)?)?;
    } else {
        out!(
            "{:<16} {:>10} {:>12} {:>12} {:>7} {:>14}",
            "preset",
            "episodes",
            "headless/s",
            "screen/s",
            "ratio",
            "frame 200x60"
        )?;
        for r in &results {
            out!(
                "{:<16} {:>10} {:>12} {:>12} {:>7.2} {:>11.2} ms",
                r.preset,
                r.episodes,
                rltui::fmt::human(r.headless_steps_per_s),
                rltui::fmt::human(r.tui_steps_per_s),
                r.ratio,
                r.frame_ms_200x60
            )?;
        }
    }
    Ok(())
}

pub(crate) fn run_train_bench(args: BenchArgs) -> Result<()> {
    let presets = presets_or(args.presets, bench::DEFAULT_TRAIN_PRESETS);
    for p in &presets {
        config::load(Source::Preset(p), &Overrides::default())?;
    }
    let mut results = Vec::new();
    for p in &presets {
        if !args.json {
            eprint!("training {p}...\r");
        }
        results.extend(bench::bench_training(
            p,
            args.repeats as usize,
            args.budget,
            args.long_episodes,
        )?);
    }
    if args.json {
        out!("{}", serde_json::to_string(&results)?)?;
    } else {
        eprint!("{:40}\r", "");
        out_raw!("{}", bench::format_train_table(&results))?;
    }
    Ok(())
}

/// The presets given, or these.
fn presets_or(given: Vec<String>, defaults: &[&str]) -> Vec<String> {
    if given.is_empty() {
        defaults.iter().map(|s| s.to_string()).collect()
    } else {
        given
    }
}
