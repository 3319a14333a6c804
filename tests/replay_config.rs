//! A run's folder replays it (issue 42, item 5): changes made by key and a budget raised on
//! the way are written into the run's `config.toml` (`train.changes`, `train.episodes`), so
//! `rltui --config RUN/config.toml` runs it again byte for byte; a change to the value a
//! parameter has already is no change, neither written nor replayed.

mod common;

use std::time::Duration;

use std::path::{Path, PathBuf};

use rltui::config::{Overrides, Source, load};
use rltui::io::RunDir;
use rltui::train::{Command, Event, Handle, Pace, Param, spawn_paced};

/// taxi_q for 2000 episodes on the screen's worker at `per_s` episodes a second, into
/// `name/run`.
fn paced_taxi(name: &str, per_s: f64) -> (PathBuf, Handle) {
    let overrides = Overrides {
        episodes: Some(2000),
        ..Default::default()
    };
    let config = load(Source::Preset("taxi_q"), &overrides).unwrap();
    let run = common::temp_dir(name).join("run");
    let h = spawn_paced(
        config,
        RunDir::create(&run).unwrap(),
        Pace::EpisodesPerS(per_s),
    )
    .unwrap();
    (run, h)
}

/// The run's config.toml, read back.
fn written_config(run: &Path) -> (toml::Value, String) {
    let text = std::fs::read_to_string(run.join("config.toml")).unwrap();
    (toml::from_str(&text).unwrap(), text)
}

#[test]
fn a_run_changed_by_key_and_extended_replays_from_its_config() {
    let (run, h) = paced_taxi("replay_config", 4000.0);
    // (after this many episodes, what the keys send)
    let mut plan = vec![
        (300, Command::Set(Param::Alpha, 0.2)),
        (700, Command::Set(Param::Gamma, 0.8)),
        (900, Command::Set(Param::Gamma, 0.8)),
        (1100, Command::Set(Param::Epsilon, 0.05)),
        (1500, Command::ExtendBudget(500)),
    ];
    plan.reverse();
    loop {
        let e = h
            .events
            .recv_timeout(Duration::from_secs(60))
            .expect("events");
        match e {
            Event::Progress(p) => {
                while plan.last().is_some_and(|(at, _)| p.episodes >= *at) {
                    let (_, c) = plan.pop().unwrap();
                    h.commands.send(c).unwrap();
                }
            }
            Event::Finished(s) if plan.is_empty() && s.episodes == 2500 => break,
            _ => {}
        }
    }
    h.commands.send(Command::Quit).unwrap();
    h.thread.join().unwrap().unwrap();

    let (written, text) = written_config(&run);
    assert_eq!(
        written["train"]["episodes"].as_integer(),
        Some(2500),
        "{text}"
    );
    let changes = written["train"]["changes"]
        .as_array()
        .expect("train.changes");
    let keys: Vec<&str> = changes.iter().map(|c| c["key"].as_str().unwrap()).collect();
    assert_eq!(
        keys,
        ["alpha", "gamma", "epsilon"],
        "the no-op gamma is left out: {text}"
    );
    let events = std::fs::read_to_string(run.join("events.csv")).unwrap();
    assert_eq!(events.matches(",set,gamma,").count(), 1, "{events}");

    let again = run.with_file_name("again");
    let out = common::rltui(&[
        "--config",
        run.join("config.toml").to_str().unwrap(),
        "--headless",
        "--out",
        again.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", common::stderr(&out));
    assert_eq!(
        common::metrics_but_wall(&again),
        common::metrics_but_wall(&run),
        "metrics.csv but its clock"
    );
    assert_eq!(
        std::fs::read(again.join("qtable.npy")).unwrap(),
        std::fs::read(run.join("qtable.npy")).unwrap(),
        "qtable.npy byte for byte"
    );

    // Resumed further, the folder's config still lists the changes made before, with the
    // budget as it now stands.
    let out = common::rltui(&[
        "train",
        "--headless",
        "--resume",
        run.to_str().unwrap(),
        "--episodes",
        "2600",
    ]);
    assert!(out.status.success(), "{}", common::stderr(&out));
    let (written, text) = written_config(&run);
    assert_eq!(
        written["train"]["episodes"].as_integer(),
        Some(2600),
        "{text}"
    );
    assert_eq!(
        written["train"]["changes"].as_array().map(Vec::len),
        Some(3),
        "{text}"
    );
}

/// Issue 42, item 4: `1e9` typed as the budget of a 2000-episode run gave `ep 547/1G`, and
/// 1000 afterwards was "the budget can only grow". A budget past a hundredfold is asked for
/// twice; one typed lower, above the episodes done, is taken: the run ends there, and its
/// config.toml says so.
#[test]
fn a_budget_typo_is_asked_about_and_can_be_taken_back() {
    use ratatui::crossterm::event::{KeyCode, KeyEvent};
    use rltui::tui::app::{App, Msg, update};
    let (run, h) = paced_taxi("budget_typo", 1000.0);
    let mut app = App::default();
    let mut typed = false;
    let press = |app: &mut App, code: KeyCode| update(app, Msg::Key(KeyEvent::from(code)));
    let summary = loop {
        let e = h
            .events
            .recv_timeout(Duration::from_secs(60))
            .expect("events");
        let done = match &e {
            Event::Finished(s) => Some(s.clone()),
            _ => None,
        };
        update(&mut app, Msg::Worker(e));
        if let Some(s) = done {
            break s;
        }
        if !typed && app.progress.as_ref().is_some_and(|p| p.episodes >= 300) {
            typed = true;
            // The budget is the last line of the parameters.
            press(&mut app, KeyCode::Up);
            press(&mut app, KeyCode::Enter);
            for c in "1e9".chars() {
                press(&mut app, KeyCode::Char(c));
            }
            assert!(press(&mut app, KeyCode::Enter).is_empty());
            assert!(app.status.contains("enter again"), "{}", app.status);
            assert_eq!(app.editing.as_deref(), Some("1e9"));
            // Asked for again, it would be taken (not sent here: the typo is corrected).
            assert_eq!(
                press(&mut app, KeyCode::Enter),
                vec![Command::ExtendBudget(1_000_000_000 - 2000)]
            );
            // Down to 1000 instead, above the episodes done.
            press(&mut app, KeyCode::Enter);
            for c in "1000".chars() {
                press(&mut app, KeyCode::Char(c));
            }
            let cmds = press(&mut app, KeyCode::Enter);
            assert_eq!(cmds, vec![Command::SetBudget(1000)], "{}", app.status);
            for c in cmds {
                h.commands.send(c).unwrap();
            }
        }
    };
    h.commands.send(Command::Quit).unwrap();
    h.thread.join().unwrap().unwrap();
    assert_eq!(summary.episodes, 1000);
    let (written, text) = written_config(&run);
    assert_eq!(
        written["train"]["episodes"].as_integer(),
        Some(1000),
        "{text}"
    );
}
