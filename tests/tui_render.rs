//! Every panel drawn for each kind of environment, on ratatui's TestBackend (no terminal).

mod common;

use std::time::{Duration, Instant};

use ratatui::Terminal;
use ratatui::backend::TestBackend;
use rltui::config::{Overrides, Source, load};
use rltui::io::RunDir;
use rltui::train::{Command, Event, spawn};
use rltui::tui::app::{App, Msg, update};
use rltui::tui::ui;

/// An App fed with every event of a short real run (asking for a table and a replay early).
fn app_after(preset: &str, sets: &[&str]) -> App {
    let dir = common::temp_dir(&format!("render_{preset}")).join("run");
    let overrides = Overrides {
        sets: sets.iter().map(|s| s.to_string()).collect(),
        ..Default::default()
    };
    let config = load(Source::Preset(preset), &overrides).unwrap();
    let h = spawn(config, RunDir::create(&dir).unwrap()).unwrap();
    for c in [
        Command::Snapshot,
        Command::Replay,
        Command::Set(rltui::train::Param::Alpha, 0.2),
    ] {
        h.commands.send(c).unwrap();
    }
    let mut app = App::default();
    loop {
        let e = h
            .events
            .recv_timeout(Duration::from_secs(60))
            .expect("events");
        let done = matches!(e, Event::Finished(_));
        update(&mut app, Msg::Worker(e));
        if done {
            break;
        }
    }
    h.thread.join().unwrap().unwrap();
    app
}

fn screen(app: &App, w: u16, h: u16) -> String {
    let mut t = Terminal::new(TestBackend::new(w, h)).unwrap();
    t.draw(|f| ui::draw(f, app)).unwrap();
    let buf = t.backend().buffer().clone();
    (0..h)
        .map(|y| {
            (0..w)
                .map(|x| buf[(x, y)].symbol().to_string())
                .collect::<String>()
        })
        .collect::<Vec<_>>()
        .join("\n")
}

fn has_all(s: &str, needles: &[&str]) {
    for n in needles {
        assert!(s.contains(n), "screen lacks `{n}`:\n{s}");
    }
}

const PANELS: &[&str] = &[
    "rltui",
    "DONE",
    "return",
    "epsilon",
    "parameters",
    "alpha",
    "gamma",
    "budget",
    "Q-table",
    "environment",
];

#[test]
fn mountaincar_shows_position_by_velocity_and_the_hill() {
    let app = app_after("mountaincar_q", &["train.episodes=300"]);
    let s = screen(&app, 100, 30);
    has_all(&s, PANELS);
    has_all(
        &s,
        &[
            "mountaincar_q",
            "MountainCar-v0",
            "ep 300/300",
            "max Q over position × velocity",
            "greedy replay",
        ],
    );
    assert!(s.contains('⣀') || s.contains('⠤'), "braille curves:\n{s}");
    // The marker of the alpha change and its echo.
    has_all(&s, &["finished (budget)"]);
}

#[test]
fn a_model_agent_is_shown_on_a_grid_of_its_values() {
    let app = app_after(
        "acrobot_rbf_q",
        &[
            "train.episodes=6",
            "eval.episodes=2",
            "features.components=20",
        ],
    );
    let s = screen(&app, 120, 36);
    // Every panel, the table's named for what it is.
    let panels: Vec<&str> = PANELS.iter().copied().filter(|p| *p != "Q-table").collect();
    has_all(&s, &panels);
    has_all(&s, &["Q on features · max Q"]);
    has_all(
        &s,
        &[
            "acrobot_rbf_q",
            "Q-learning on RBF features",
            "ep 6/6",
            // The first two observation dimensions, the others held at their mean.
            "max Q over cos_theta1 × sin_theta1",
            "greedy replay",
            // The loss panel beside the return curve.
            "loss · ",
        ],
    );
    // A DQN's panel holds its own parameters, its alpha named as the learning rate.
    let dqn = app_after(
        "cartpole_dqn",
        &[
            "train.episodes=4",
            "eval.episodes=1",
            "dqn.hidden=[8]",
            "dqn.warmup=10",
            "dqn.batch=4",
        ],
    );
    let panel: Vec<String> = dqn.panel_rows().iter().map(|r| r.label.clone()).collect();
    assert_eq!(
        panel,
        ["lr", "gamma", "epsilon", "batch", "target", "budget"]
    );
    let s = screen(&dqn, 120, 36);
    has_all(
        &s,
        &["lr       0.2000", "batch    4", "target   10", "episodes"],
    );
    let tabular = screen(&app_after("mountaincar_q", &["train.episodes=50"]), 120, 36);
    assert!(
        !tabular.contains("loss · "),
        "a table run has no loss panel"
    );
}

#[test]
fn taxi_shows_its_map_and_the_table_on_it() {
    let mut app = app_after("taxi_q", &["train.episodes=500"]);
    let s = screen(&app, 100, 30);
    has_all(&s, PANELS);
    has_all(&s, &["passenger R · destination G", "|R: | : :G|"]);
    update(
        &mut app,
        Msg::Key(ratatui::crossterm::event::KeyEvent::from(
            ratatui::crossterm::event::KeyCode::Char('a'),
        )),
    );
    has_all(&screen(&app, 100, 30), &["passenger G · destination G"]);
}

#[test]
fn maze_shows_walls_flags_and_the_flag_set() {
    let app = app_after("maze_q", &["train.steps=3000"]);
    let s = screen(&app, 100, 30);
    has_all(&s, PANELS);
    has_all(&s, &["flag set 0", "█", "step 3000/3000"]);
}

#[test]
fn cartpole_shows_a_slice_of_four_dimensions_and_the_cart() {
    let mut app = app_after("cartpole_q", &["train.episodes=300"]);
    let s = screen(&app, 100, 30);
    has_all(&s, PANELS);
    has_all(&s, &["max Q over x × x_dot"]);
    update(
        &mut app,
        Msg::Key(ratatui::crossterm::event::KeyEvent::from(
            ratatui::crossterm::event::KeyCode::Char('a'),
        )),
    );
    update(
        &mut app,
        Msg::Key(ratatui::crossterm::event::KeyEvent::from(
            ratatui::crossterm::event::KeyCode::Tab,
        )),
    );
    has_all(
        &screen(&app, 100, 30),
        &["greedy action over x_dot × theta"],
    );
}

#[test]
fn frozenlake_and_cliff_grids_and_a_planner() {
    for (preset, sets) in [
        ("frozenlake_q", vec!["train.episodes=300"]),
        ("cliffwalking_sarsa", vec![]),
        ("maze_vi", vec![]),
    ] {
        let app = app_after(preset, &sets);
        let s = screen(&app, 80, 24);
        has_all(&s, &["rltui", "Q-table", "environment", preset]);
    }
}

#[test]
fn a_small_terminal_is_asked_to_grow_and_help_overlays() {
    let mut app = App::default();
    let s = screen(&app, 60, 20);
    has_all(
        &s,
        &["enlarge the terminal to at least 80x24 (it is 60x20)"],
    );
    update(
        &mut app,
        Msg::Key(ratatui::crossterm::event::KeyEvent::from(
            ratatui::crossterm::event::KeyCode::Char('?'),
        )),
    );
    has_all(
        &screen(&app, 80, 24),
        &["keys", "pause / resume", "save the Q-table"],
    );
}

#[test]
fn frame_time_at_200_by_60() {
    // Reported, not asserted: timing belongs to benchmarks on this shared machine.
    let app = app_after("mountaincar_q", &["train.episodes=300"]);
    let mut t = Terminal::new(TestBackend::new(200, 60)).unwrap();
    let start = Instant::now();
    for _ in 0..20 {
        t.draw(|f| ui::draw(f, &app)).unwrap();
    }
    println!(
        "frame at 200x60: {:.2} ms",
        start.elapsed().as_secs_f64() * 1000.0 / 20.0
    );
}
