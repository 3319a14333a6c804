//! Every panel drawn for each kind of environment, on ratatui's TestBackend (no terminal),
//! at the classic 80x24, at 120x40, at 200x60 and at 250x80: no number cut, the key hints
//! visible, the finished screen showing the final table, policy and evaluation.

mod common;

use std::time::{Duration, Instant};

use ratatui::Terminal;
use ratatui::backend::TestBackend;
use rltui::config::{Overrides, Source, load};
use rltui::io::RunDir;
use rltui::train::{Command, Event, Pace, spawn_paced};
use rltui::tui::app::{App, Msg, update};
use rltui::tui::ui;

const SIZES: [(u16, u16); 4] = [(80, 24), (120, 40), (200, 60), (250, 80)];

/// An App fed with every event of a short real run on the screen's worker (at max pace),
/// asking for a table and a replay early and changing alpha; with the screens drawn at
/// `SIZES` halfway through.
fn app_after(preset: &str, sets: &[&str]) -> (App, Vec<String>) {
    // A folder of its own per call: tests running at once may draw the same preset.
    static CALLS: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let n = CALLS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let dir = common::temp_dir(&format!("render_{preset}_{n}")).join("run");
    let overrides = Overrides {
        sets: sets.iter().map(|s| s.to_string()).collect(),
        ..Default::default()
    };
    let config = load(Source::Preset(preset), &overrides).unwrap();
    let (budget, by_steps) = match (config.train.episodes, config.train.steps) {
        (Some(e), _) => (e, false),
        (None, Some(s)) => (s, true),
        _ => (0, false),
    };
    let h = spawn_paced(config, RunDir::create(&dir).unwrap(), Pace::Max).unwrap();
    for c in [
        Command::Snapshot,
        Command::Replay,
        Command::Set(rltui::train::Param::Alpha, 0.2),
    ] {
        h.commands.send(c).unwrap();
    }
    let mut app = App::default();
    let mut halfway = Vec::new();
    loop {
        let e = h
            .events
            .recv_timeout(Duration::from_secs(60))
            .expect("events");
        let done = matches!(e, Event::Finished(_));
        update(&mut app, Msg::Worker(e));
        if halfway.is_empty()
            && budget > 0
            && app
                .progress
                .as_ref()
                .is_some_and(|p| (if by_steps { p.steps } else { p.episodes }) >= budget / 2)
            && !app.history.points().is_empty()
        {
            halfway = SIZES.iter().map(|&(w, h)| screen(&app, w, h)).collect();
        }
        if done {
            break;
        }
    }
    h.commands.send(Command::Quit).unwrap();
    h.thread.join().unwrap().unwrap();
    (app, halfway)
}

fn screen(app: &App, w: u16, h: u16) -> String {
    ui::screen_text(app, w, h)
}

fn has_all(s: &str, needles: &[&str]) {
    for n in needles {
        assert!(s.contains(n), "screen lacks `{n}`:\n{s}");
    }
}

/// No number or word is cut by a border or the screen's edge, the header's counts parse whole,
/// and the key hints are on the last line.
fn whole(s: &str, what: &str) {
    let lines: Vec<Vec<char>> = s.lines().map(|l| l.chars().collect()).collect();
    let w = lines[0].len();
    let word = |c: char| c.is_ascii_alphanumeric() || matches!(c, '%' | ')' | ']' | '/');
    for (y, l) in lines.iter().enumerate() {
        // Text that runs into the edge of the screen may have been cut.
        assert!(
            l[w - 1] == ' ' || !word(l[w - 1]) || l[w - 2] == ' ',
            "{what}: line {y} runs into the edge:\n{s}"
        );
        for x in 0..w - 1 {
            let (a, b) = (l[x], l[x + 1]);
            // A title cut by its frame, or a panel's text by its right border.
            let cut_title = word(a) && matches!(b, '─' | '┐');
            let cut_text = word(a) && b == '│' && (x + 2 == w || l[x + 2] == '│');
            assert!(
                !(cut_title || cut_text),
                "{what}: `{a}{b}` at line {y}, column {x} is cut:\n{s}"
            );
        }
    }
    let header: String = lines[0].iter().collect();
    for key in ["ep ", "step "] {
        if let Some(at) = header.find(key) {
            let rest = &header[at + key.len()..];
            let token = rest.split_whitespace().next().unwrap_or("");
            if let Some((a, b)) = token.split_once('/') {
                let (a, b) = (common::tmux::count(a), common::tmux::count(b));
                assert!(
                    a.is_some() && b.is_some() && a <= b,
                    "{what}: the header's `{token}` does not parse whole:\n{s}"
                );
            }
        }
    }
    let hints: String = lines[lines.len() - 1].iter().collect();
    assert!(
        hints.contains("? help") && hints.contains("q quit") && hints.contains("pause"),
        "{what}: the key hints are not on the last line:\n{s}"
    );
}

/// The finished screen at every size, and halfway through at every size, for one preset.
fn check_sizes(preset: &str, app: &App, halfway: &[String], needles: &[&str]) {
    assert_eq!(halfway.len(), SIZES.len(), "{preset}: drawn halfway");
    for (i, &(w, h)) in SIZES.iter().enumerate() {
        whole(&halfway[i], &format!("{preset} halfway at {w}x{h}"));
        let s = screen(app, w, h);
        let what = format!("{preset} finished at {w}x{h}");
        whole(&s, &what);
        has_all(
            &s,
            &["rltui", preset, "DONE", "return", "parameters", "final"],
        );
        if w >= 120 {
            has_all(&s, needles);
        }
    }
}

/// The finished heatmap is of the final table: its range is the saved table's.
fn range_is_the_tables(app: &App) {
    let q = app.q.as_ref().expect("a final table");
    let maxes: Vec<f64> = (0..q.n_states()).map(|s| q.max(s)).collect();
    let lo = maxes.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = maxes.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let (plo, phi) = common::printed_range(&screen(app, 120, 40));
    let close = |a: f64, b: f64| (a - b).abs() <= 0.006 * b.abs().max(1.0);
    assert!(
        close(plo, lo) && close(phi, hi),
        "[{plo}, {phi}] vs [{lo}, {hi}]"
    );
}

#[test]
fn mountaincar_shows_position_by_velocity_and_the_hill() {
    let (app, halfway) = app_after("mountaincar_q", &["train.episodes=300"]);
    check_sizes(
        "mountaincar_q",
        &app,
        &halfway,
        &[
            "MountainCar-v0",
            "ep 300/300",
            "max Q",
            "position × velocity",
            "final policy",
            "mean return",
            "set at ep",
        ],
    );
    range_is_the_tables(&app);
    assert!(
        app.anim.replay.final_policy,
        "the replay is of the final policy"
    );
    let s = screen(&app, 120, 40);
    assert!(s.contains('⣀') || s.contains('⠤'), "braille curves:\n{s}");
    has_all(
        &s,
        &["finished (budget)", "per episode", "━ mean", "┊ change"],
    );
    // A point per episode from episode 1: the curve is at the chart's resolution.
    assert_eq!(app.history.points().len(), 300);
    assert_eq!(app.history.points()[0].episode, 1);
}

#[test]
fn a_model_agent_is_shown_on_a_grid_of_its_values() {
    let (app, halfway) = app_after(
        "acrobot_rbf_q",
        &[
            "train.episodes=6",
            "eval.episodes=2",
            "features.components=20",
        ],
    );
    check_sizes(
        "acrobot_rbf_q",
        &app,
        &halfway,
        &[
            "Q on features",
            "Q-learning on RBF features",
            "ep 6/6",
            "cos_theta1 × sin_theta1",
            "final policy",
            "loss · ",
        ],
    );
    let (dqn, halfway) = app_after(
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
    check_sizes(
        "cartpole_dqn",
        &dqn,
        &halfway,
        &["lr       0.2000", "batch    4", "target   10", "episodes"],
    );
    let (tabular, _) = app_after("mountaincar_q", &["train.episodes=50"]);
    assert!(
        !screen(&tabular, 120, 36).contains("loss · "),
        "a table run has no loss panel"
    );
}

#[test]
fn taxi_shows_its_map_and_the_table_on_it() {
    let (mut app, halfway) = app_after("taxi_q", &["train.episodes=3000"]);
    check_sizes(
        "taxi_q",
        &app,
        &halfway,
        &[
            "passenger R → G (a b)",
            "|R: | : :G|",
            "penalties",
            "destination",
        ],
    );
    range_is_the_tables(&app);
    update(
        &mut app,
        Msg::Key(ratatui::crossterm::event::KeyEvent::from(
            ratatui::crossterm::event::KeyCode::Char('a'),
        )),
    );
    has_all(&screen(&app, 120, 40), &["passenger G → G"]);
}

#[test]
fn maze_shows_walls_flags_and_the_flag_set() {
    let (app, halfway) = app_after("maze_q", &["train.steps=3000"]);
    check_sizes(
        "maze_q",
        &app,
        &halfway,
        &["flag set 0", "█", "step 3000/3000"],
    );
    range_is_the_tables(&app);
}

#[test]
fn cartpole_shows_a_slice_of_four_dimensions_and_the_cart() {
    let (mut app, halfway) = app_after("cartpole_q", &["train.episodes=300"]);
    check_sizes("cartpole_q", &app, &halfway, &["max Q", "x × x_dot"]);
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
    let s = screen(&app, 120, 40);
    has_all(&s, &["greedy action", "x_dot × theta"]);
    whole(&s, "cartpole_q's greedy actions");
}

#[test]
fn frozenlake_and_cliff_grids_and_a_planner() {
    for (preset, sets) in [
        ("frozenlake_q", vec!["train.episodes=300"]),
        ("cliffwalking_sarsa", vec![]),
    ] {
        let (app, halfway) = app_after(preset, &sets);
        check_sizes(preset, &app, &halfway, &["Q-table", "final policy"]);
    }
    let (plan, _) = app_after("maze_vi", &[]);
    for &(w, h) in &SIZES {
        let s = screen(&plan, w, h);
        whole(&s, &format!("maze_vi at {w}x{h}"));
        // The plan's value and its test's return and success at every size (issue 31);
        // its counts where there is room.
        has_all(
            &s,
            &["maze_vi", "DONE", "V(start)", "mean return", "success 100%"],
        );
        if w >= 120 {
            has_all(&s, &["iterations"]);
        }
    }
}

#[test]
fn a_small_terminal_is_asked_to_grow_and_help_fits() {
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
    for &(w, h) in &SIZES {
        let s = screen(&app, w, h);
        // Every line of the key table, whole, inside the overlay's frame.
        for (keys, what, _) in rltui::tui::keymap::KEYS {
            let line = s
                .lines()
                .find(|l| l.contains(what))
                .unwrap_or_else(|| panic!("help at {w}x{h} lacks `{what}`:\n{s}"));
            assert!(line.contains(keys), "{line}");
        }
        has_all(&s, &["keys · any key closes"]);
    }
}

#[test]
fn frame_time_at_200_by_60() {
    // Reported, not asserted: timing belongs to benchmarks on this shared machine.
    let (app, _) = app_after("mountaincar_q", &["train.episodes=300"]);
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

/// Blackjack's two tables keep every player sum the figures show (12 to 21) in view at every
/// size: one a row where the panel is tall enough, two a row in half blocks where it is not
/// (80x24), with the greedy actions' colours named there since their letters do not fit.
#[test]
fn blackjack_shows_every_sum_at_every_size() {
    let (mut app, halfway) = app_after("blackjack_mc", &["train.episodes=20000"]);
    check_sizes("blackjack_mc", &app, &halfway, &["usable ace"]);
    let small = screen(&app, 80, 24);
    has_all(&small, &["no usable ace", "21-20", "13-12", "A23456789T"]);
    for &(w, h) in &SIZES[1..] {
        let s = screen(&app, w, h);
        let rows = |sum: &str| {
            s.lines()
                .filter(|l| l.contains(&format!("│{sum:>3} ")))
                .count()
        };
        assert!(
            rows("21") >= 1 && rows("12") >= 1,
            "{w}x{h}: sums 21 and 12 in view:\n{s}"
        );
    }
    update(
        &mut app,
        Msg::Key(ratatui::crossterm::event::KeyEvent::from(
            ratatui::crossterm::event::KeyCode::Tab,
        )),
    );
    has_all(&screen(&app, 80, 24), &[" S  stick    H  hit"]);
    let big = screen(&app, 120, 40);
    assert!(
        big.contains(" S ") && big.contains(" H "),
        "the greedy letters:\n{big}"
    );
}
