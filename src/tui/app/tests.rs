use super::*;
use crate::train::stats::Chunk;
use ratatui::crossterm::event::{KeyCode, KeyEvent};

fn key(c: KeyCode) -> Msg {
    Msg::Key(KeyEvent::from(c))
}

fn progress(episodes: u64, state: RunState, alpha: f64) -> Event {
    let mut chunk = Chunk::default();
    chunk.push(-150.0, 150, false);
    Event::Progress(Progress {
        episodes,
        steps: episodes * 150,
        chunk,
        epsilon: 0.5,
        alpha,
        gamma: 0.99,
        mean_last100: Some(-150.0),
        mean_over: 100,
        steps_per_s: 1e7,
        loss: None,
        wall_s: 1.0,
        train_s: 1.0,
        running_s: 1.0,
        pace: Pace::EpisodesPerS(200.0),
        curve: None,
        last_return: Some(-150.0),
        state,
        budget: Budget::Episodes(1000),
        own: vec![],
    })
}

#[test]
fn pace_keys_walk_the_ladder_and_max_jumps_to_the_top() {
    let mut app = App::default();
    update(&mut app, Msg::Worker(progress(10, RunState::Running, 0.1)));
    assert_eq!(
        update(&mut app, key(KeyCode::Char('>'))),
        vec![Command::SetPace(Pace::EpisodesPerS(800.0))]
    );
    assert_eq!(
        update(&mut app, key(KeyCode::Char('<'))),
        vec![Command::SetPace(Pace::EpisodesPerS(200.0))]
    );
    // 150 steps an episode: 3.125 episodes a second are under a thousand steps, so the
    // pace is kept per step from there on.
    update(&mut app, key(KeyCode::Char('<')));
    update(&mut app, key(KeyCode::Char('<')));
    assert_eq!(
        update(&mut app, key(KeyCode::Char('<'))),
        vec![Command::SetPace(Pace::StepsPerS(468.75))]
    );
    assert_eq!(
        update(&mut app, key(KeyCode::Char('m'))),
        vec![Command::SetPace(Pace::Max)]
    );
    assert!(app.status.contains("max"), "{}", app.status);
    // 990 episodes left at training's own 10 episodes a second.
    assert_eq!(app.time_left().map(|t| t.round()), Some(99.0));
}

#[test]
fn a_resumed_runs_history_draws_the_curve_from_episode_one() {
    let mut app = App::default();
    let windows: Vec<crate::train::PastWindow> = (1..=300)
        .map(|e| {
            let mut chunk = Chunk::default();
            chunk.push(-(e as f64), 100, false);
            crate::train::PastWindow {
                episode: e,
                chunk,
                epsilon: 0.5,
                alpha: 0.1,
                loss: None,
            }
        })
        .collect();
    update(&mut app, Msg::Worker(Event::History(windows)));
    update(&mut app, Msg::Worker(progress(301, RunState::Running, 0.1)));
    let points = app.history.points();
    assert_eq!(points.first().map(|p| p.count > 0), Some(true));
    assert!(points.first().unwrap().episode <= 2, "{:?}", points.first());
    assert_eq!(points.last().unwrap().episode, 301);
}

#[test]
fn space_pauses_and_resumes_as_the_worker_reports() {
    let mut app = App::default();
    update(&mut app, Msg::Worker(progress(10, RunState::Running, 0.1)));
    assert_eq!(
        update(&mut app, key(KeyCode::Char(' '))),
        vec![Command::Pause]
    );
    update(&mut app, Msg::Worker(progress(12, RunState::Paused, 0.1)));
    assert_eq!(app.state(), RunState::Paused);
    assert_eq!(
        update(&mut app, key(KeyCode::Char('n'))),
        vec![Command::StepEpisode]
    );
    assert_eq!(
        update(&mut app, key(KeyCode::Char(' '))),
        vec![Command::Resume]
    );
    assert_eq!(app.history.points().iter().map(|p| p.count).sum::<u64>(), 2);
}

#[test]
fn arrows_select_and_change_parameters_within_their_ranges() {
    let mut app = App::default();
    assert!(
        update(&mut app, key(KeyCode::Right)).is_empty(),
        "nothing known yet"
    );
    update(&mut app, Msg::Worker(progress(1, RunState::Running, 0.1)));
    assert_eq!(
        update(&mut app, key(KeyCode::Right)),
        vec![Command::Set(Param::Alpha, 0.125)]
    );
    assert_eq!(
        update(&mut app, key(KeyCode::Left)),
        vec![Command::Set(Param::Alpha, 0.08)]
    );
    update(&mut app, key(KeyCode::Down));
    assert_eq!(
        update(&mut app, key(KeyCode::Char('+'))),
        vec![Command::Set(Param::Gamma, 1.0)]
    );
    update(&mut app, key(KeyCode::Down));
    update(&mut app, key(KeyCode::Down));
    assert_eq!(app.selected, 3);
    assert_eq!(
        update(&mut app, key(KeyCode::Right)),
        vec![Command::ExtendBudget(100)]
    );
    assert!(update(&mut app, key(KeyCode::Left)).is_empty());
    assert!(app.status.contains("enter types a lower one"));
    update(&mut app, key(KeyCode::Up));
    update(&mut app, key(KeyCode::Up));
    update(&mut app, key(KeyCode::Up));
    update(&mut app, key(KeyCode::Up));
    assert_eq!(app.selected, 3, "up wraps around");
}

#[test]
fn enter_types_a_value_and_bad_values_are_refused() {
    let mut app = App::default();
    update(&mut app, Msg::Worker(progress(1, RunState::Running, 0.1)));
    update(&mut app, key(KeyCode::Enter));
    for c in "0.3".chars() {
        update(&mut app, key(KeyCode::Char(c)));
    }
    assert_eq!(app.editing.as_deref(), Some("0.3"));
    assert_eq!(
        update(&mut app, key(KeyCode::Enter)),
        vec![Command::Set(Param::Alpha, 0.3)]
    );
    update(&mut app, key(KeyCode::Enter));
    for c in "7".chars() {
        update(&mut app, key(KeyCode::Char(c)));
    }
    assert!(update(&mut app, key(KeyCode::Enter)).is_empty());
    assert!(app.status.contains("alpha must be in"), "{}", app.status);
    assert_eq!(
        app.editing.as_deref(),
        Some("7"),
        "a refused value keeps its box"
    );
    update(&mut app, key(KeyCode::Esc));
    assert!(
        app.editing.is_none() && !app.quitting,
        "esc leaves editing, not the program"
    );
}

/// Issue 42, item 3: `abc` then enter closed the box with "type one such as 0.05, then
/// Enter", and typing `0.05` then ran `.` (smoothing). The box stays open with the reason; an
/// empty value says so; the budget's example is an episode count.
#[test]
fn a_refused_value_keeps_its_edit_box_open() {
    let mut app = App::default();
    update(&mut app, key(KeyCode::Enter));
    for c in "abc".chars() {
        update(&mut app, key(KeyCode::Char(c)));
    }
    assert!(update(&mut app, key(KeyCode::Enter)).is_empty());
    assert_eq!(app.editing.as_deref(), Some("abc"));
    assert!(
        app.status.contains("`abc` is not a number"),
        "{}",
        app.status
    );
    for _ in 0..3 {
        update(&mut app, key(KeyCode::Backspace));
    }
    for c in "0.05".chars() {
        update(&mut app, key(KeyCode::Char(c)));
    }
    assert_eq!(
        app.smoothing, 0.6,
        "the typed `.` went into the box, not to smoothing"
    );
    assert_eq!(
        update(&mut app, key(KeyCode::Enter)),
        vec![Command::Set(Param::Alpha, 0.05)]
    );
    assert!(app.editing.is_none());
    update(&mut app, key(KeyCode::Enter));
    assert!(update(&mut app, key(KeyCode::Enter)).is_empty());
    assert!(
        app.editing.is_some() && app.status.contains("type a value"),
        "{}",
        app.status
    );
    update(&mut app, key(KeyCode::Esc));
    // The last line is the budget: its example is a count of episodes.
    update(&mut app, key(KeyCode::Up));
    update(&mut app, key(KeyCode::Enter));
    for c in "abc".chars() {
        update(&mut app, key(KeyCode::Char(c)));
    }
    update(&mut app, key(KeyCode::Enter));
    assert!(app.status.contains("such as 8000"), "{}", app.status);
}

/// Issue 42, item 1: `?` then `q` (or esc) ended the run; the help closes on any key and
/// does only that, esc never quits, and q quits outside the help.
#[test]
fn the_help_closes_on_any_key_and_esc_never_quits() {
    let mut app = App::default();
    for closer in [KeyCode::Char('q'), KeyCode::Esc, KeyCode::Char(' ')] {
        update(&mut app, key(KeyCode::Char('?')));
        assert!(app.help);
        assert!(update(&mut app, key(closer)).is_empty(), "{closer:?}");
        assert!(
            !app.help && !app.quitting,
            "{closer:?} only closed the help"
        );
    }
    assert!(update(&mut app, key(KeyCode::Esc)).is_empty());
    assert!(!app.quitting, "esc never quits");
    assert!(app.status.contains("q quits"), "{}", app.status);
    assert_eq!(
        update(&mut app, key(KeyCode::Char('q'))),
        vec![Command::Quit]
    );
    assert!(
        app.status.contains("q again skips the test"),
        "{}",
        app.status
    );
    // A second q asks again: a final test in progress is cut short.
    assert_eq!(
        update(&mut app, key(KeyCode::Char('q'))),
        vec![Command::Quit]
    );
}

#[test]
fn quit_waits_for_the_worker_to_finish_the_folder() {
    let mut app = App::default();
    assert_eq!(
        update(&mut app, key(KeyCode::Char('q'))),
        vec![Command::Quit]
    );
    assert!(!app.should_exit());
    let summary = Summary {
        preset: None,
        env: "Taxi-v3".into(),
        agent: "q_learning".into(),
        seed: 0,
        episodes: 1,
        steps: 1,
        wall_s: 0.0,
        steps_per_s: 0.0,
        train_mean_return_last100: None,
        stopped: crate::train::StopReason::Quit,
        fault: None,
        eval: None,
        eval_wall_s: None,
        planning: None,
        run_dir: "runs/x".into(),
        program: None,
    };
    update(&mut app, Msg::Worker(Event::Finished(Box::new(summary))));
    assert!(app.should_exit());
    assert_eq!(app.state(), RunState::Done);
    // A finished worker no longer listens: no silent no-ops, a message instead.
    assert!(update(&mut app, key(KeyCode::Right)).is_empty());
    assert!(update(&mut app, key(KeyCode::Char('s'))).is_empty());
    assert!(app.status.contains("has finished"), "{}", app.status);
}

#[test]
fn a_lingering_run_trains_on_when_the_budget_grows() {
    let spec = crate::env::make("Taxi-v3", &Default::default())
        .unwrap()
        .spec()
        .clone();
    let info = RunInfo {
        name: "taxi_q".into(),
        agent: "Q-learning".into(),
        spec,
        shape: vec![500],
        centres: vec![],
        budget: Budget::Episodes(1000),
        run_dir: "runs/x".into(),
        seed: 0,
        lingers: true,
        params: DEFAULT_PARAMS
            .iter()
            .map(|&param| crate::train::ParamSlot {
                param,
                label: param.name(),
                note: String::new(),
                fixed: false,
            })
            .collect(),
        heat_title: "Q-table",
        heat_value: "max Q",
        q_start: Some(0.0),
        program: None,
    };
    let mut app = App::default();
    update(&mut app, Msg::Worker(Event::Started(Box::new(info))));
    update(&mut app, Msg::Worker(progress(1000, RunState::Done, 0.1)));
    let summary = Summary {
        preset: None,
        env: "Taxi-v3".into(),
        agent: "q_learning".into(),
        seed: 0,
        episodes: 1000,
        steps: 1,
        wall_s: 0.0,
        steps_per_s: 0.0,
        train_mean_return_last100: None,
        stopped: crate::train::StopReason::Budget,
        fault: None,
        eval: None,
        eval_wall_s: None,
        planning: None,
        run_dir: "runs/x".into(),
        program: None,
    };
    update(&mut app, Msg::Worker(Event::Finished(Box::new(summary))));
    assert_eq!(app.state(), RunState::Done);
    assert!(
        app.status.contains("→ on the budget trains on"),
        "{}",
        app.status
    );
    app.selected = 3;
    assert_eq!(
        update(&mut app, key(KeyCode::Right)),
        vec![Command::ExtendBudget(100)]
    );
    update(
        &mut app,
        Msg::Worker(progress(1001, RunState::Running, 0.1)),
    );
    assert_eq!(app.state(), RunState::Running);
    assert!(!app.should_exit());
}

#[test]
fn keys_for_views_help_export_and_smoothing() {
    let mut app = App::default();
    update(&mut app, key(KeyCode::Char('?')));
    assert!(app.help);
    update(&mut app, key(KeyCode::Char('x')));
    assert!(!app.help);
    let formats: Vec<Vec<Command>> = (0..4)
        .map(|_| update(&mut app, key(KeyCode::Char('e'))))
        .collect();
    assert_eq!(formats[0], vec![Command::Export(Format::Npy)]);
    assert_eq!(formats[1], vec![Command::Export(Format::Csv)]);
    assert_eq!(formats[2], vec![Command::Export(Format::Json)]);
    assert_eq!(formats[3], vec![Command::Export(Format::Npy)]);
    update(&mut app, key(KeyCode::Tab));
    assert_eq!(app.heat_mode, HeatMode::Greedy);
    update(&mut app, key(KeyCode::Char('.')));
    assert_eq!(app.smoothing, 0.7);
    for _ in 0..10 {
        update(&mut app, key(KeyCode::Char(',')));
    }
    assert_eq!(app.smoothing, 0.0);
    update(&mut app, key(KeyCode::Char(']')));
    assert_eq!(app.anim.speed, 4);
}

#[test]
fn ticks_ask_for_snapshots_and_replays_and_play_frames() {
    let mut app = App::default();
    let mut asked = Vec::new();
    for _ in 0..(2 * TICKS_PER_S + 1) {
        asked.extend(update(&mut app, Msg::Tick));
    }
    assert!(asked.contains(&Command::Snapshot));
    assert_eq!(asked.iter().filter(|c| **c == Command::Replay).count(), 1);
    let view = View::MountainCar {
        position: -0.5,
        velocity: 0.0,
        min: -1.2,
        max: 0.6,
        goal: 0.5,
    };
    update(
        &mut app,
        Msg::Worker(Event::Frames(crate::train::Replay {
            frames: vec![view.clone(); 5],
            ..Default::default()
        })),
    );
    for _ in 0..TICKS_PER_S / 2 {
        update(&mut app, Msg::Tick);
    }
    assert_eq!(app.anim.frame, 4, "played to the last frame");
}

#[test]
fn a_dqn_run_lists_its_own_parameters_and_changes_them_live() {
    let spec = crate::env::make("CartPole-v1", &Default::default())
        .unwrap()
        .spec()
        .clone();
    let slot = |param, label: &'static str| crate::train::ParamSlot {
        param,
        label,
        note: String::new(),
        fixed: false,
    };
    let info = RunInfo {
        name: "cartpole_dqn".into(),
        agent: "DQN".into(),
        spec,
        shape: vec![24, 24],
        centres: vec![],
        budget: Budget::Episodes(1000),
        run_dir: "runs/x".into(),
        seed: 0,
        lingers: false,
        params: vec![
            slot(Param::Alpha, "lr"),
            slot(Param::Gamma, "gamma"),
            slot(Param::Epsilon, "epsilon"),
            slot(Param::Batch, "batch"),
            slot(Param::TargetEvery, "target"),
        ],
        heat_title: "Q-network",
        heat_value: "max Q",
        q_start: Some(0.0),
        program: None,
    };
    let mut app = App::default();
    update(&mut app, Msg::Worker(Event::Started(Box::new(info))));
    let Event::Progress(mut p) = progress(10, RunState::Running, 0.001) else {
        unreachable!()
    };
    p.own = vec![(Param::Batch, 64.0), (Param::TargetEvery, 10.0)];
    update(&mut app, Msg::Worker(Event::Progress(p)));
    let rows = app.panel_rows();
    let labels: Vec<&str> = rows.iter().map(|r| r.label.as_str()).collect();
    assert_eq!(
        labels,
        ["lr", "gamma", "epsilon", "batch", "target", "budget"]
    );
    assert_eq!(rows[3].value, "64");
    assert_eq!(rows[4].value, "10");
    assert_eq!(rows[0].value, "1.000e-3");

    // Down to the batch: → doubles it, ← halves it.
    for _ in 0..3 {
        update(&mut app, key(KeyCode::Down));
    }
    assert_eq!(
        update(&mut app, key(KeyCode::Right)),
        vec![Command::Set(Param::Batch, 128.0)]
    );
    assert_eq!(
        update(&mut app, key(KeyCode::Left)),
        vec![Command::Set(Param::Batch, 32.0)]
    );
    // The target period moves by a quarter, at least by one.
    update(&mut app, key(KeyCode::Down));
    assert_eq!(
        update(&mut app, key(KeyCode::Right)),
        vec![Command::Set(Param::TargetEvery, 13.0)]
    );
    assert_eq!(
        update(&mut app, key(KeyCode::Left)),
        vec![Command::Set(Param::TargetEvery, 8.0)]
    );
    // A typed batch must be whole.
    update(&mut app, key(KeyCode::Up));
    update(&mut app, key(KeyCode::Enter));
    for c in "12.5".chars() {
        update(&mut app, key(KeyCode::Char(c)));
    }
    assert!(update(&mut app, key(KeyCode::Enter)).is_empty());
    assert!(
        app.status.contains("batch must be a whole number"),
        "{}",
        app.status
    );
    // The refused value stays in its box, to be corrected.
    assert_eq!(app.editing.as_deref(), Some("12.5"));
    for _ in 0..4 {
        update(&mut app, key(KeyCode::Backspace));
    }
    for c in "256".chars() {
        update(&mut app, key(KeyCode::Char(c)));
    }
    assert_eq!(
        update(&mut app, key(KeyCode::Enter)),
        vec![Command::Set(Param::Batch, 256.0)]
    );
    // Selection wraps over the six lines.
    for _ in 0..3 {
        update(&mut app, key(KeyCode::Down));
    }
    assert_eq!(app.selected, 0);
}

#[test]
fn the_heatmap_opens_on_the_dimensions_that_have_bins() {
    let spec = crate::env::make("CartPole-v0", &Default::default())
        .unwrap()
        .spec()
        .clone();
    let info = |shape: Vec<usize>| RunInfo {
        name: "cartpole_q_pole".into(),
        agent: "Q-learning".into(),
        spec: spec.clone(),
        shape,
        centres: vec![],
        budget: Budget::Episodes(1000),
        run_dir: "runs/x".into(),
        seed: 0,
        lingers: false,
        params: vec![],
        heat_title: "Q-table",
        heat_value: "max Q",
        q_start: Some(0.0),
        program: None,
    };
    let mut app = App::default();
    update(
        &mut app,
        Msg::Worker(Event::Started(Box::new(info(vec![1, 1, 25, 25])))),
    );
    assert_eq!(
        (app.view_a, app.view_b),
        (2, 3),
        "the pole's angle and angular velocity"
    );
    update(
        &mut app,
        Msg::Worker(Event::Started(Box::new(info(vec![6, 6, 6, 6])))),
    );
    assert_eq!((app.view_a, app.view_b), (0, 1));
}
