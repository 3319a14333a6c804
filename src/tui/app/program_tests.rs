//! The screen's state for a program of the user's (`rltui run`): its own parameters steered by
//! key, no replay, its output kept and shown, and its end said with its last lines.

use super::*;
use crate::external::info::{self, ProgramFile};
use crate::external::wire::{Hello, ParamDecl};
use crate::train::summary::ProgramSummary;

fn key(c: KeyCode) -> Msg {
    Msg::Key(KeyEvent::from(c))
}

fn program_app() -> App {
    let hello = Hello {
        params: vec![ParamDecl {
            name: "learning_rate".into(),
            value: 0.001,
            min: None,
            max: None,
            whole: false,
        }],
        ..Default::default()
    };
    let params = info::params(&hello);
    let file = ProgramFile {
        command: vec!["python".into(), "train.py".into()],
        name: "train".into(),
        env: Some("Taxi-v4".into()),
        env_known: true,
        params: vec![("learning_rate".into(), 0.001)],
        episodes: None,
        table_shape: vec![500, 6],
        metrics: vec![],
        client: String::new(),
    };
    let (spec, _) = info::environment(Some("Taxi-v4"));
    let run_info = info::run_info(&file, &spec, &params, std::path::Path::new("runs/x"));
    let mut app = App::default();
    let asked = update(&mut app, Msg::Worker(Event::Started(Box::new(run_info))));
    assert_eq!(asked, vec![Command::Snapshot], "a table, never a replay");
    let mut chunk = crate::train::stats::Chunk::default();
    chunk.push(-20.0, 20, false);
    update(
        &mut app,
        Msg::Worker(Event::Progress(Progress {
            episodes: 12,
            steps: 240,
            chunk,
            epsilon: 0.1,
            alpha: 0.001,
            gamma: 0.0,
            mean_last100: Some(-20.0),
            mean_over: 100,
            steps_per_s: 1e4,
            loss: None,
            wall_s: 1.0,
            train_s: 1.0,
            running_s: 1.0,
            pace: Pace::Max,
            curve: None,
            last_return: Some(-20.0),
            state: RunState::Running,
            budget: Budget::None,
            own: params.iter().map(|p| (*p, 0.001)).collect(),
        })),
    );
    app
}

fn drawn(app: &App, w: u16, h: u16) -> String {
    crate::tui::ui::screen_text(app, w, h)
}

#[test]
fn a_programs_parameter_is_stepped_by_its_own_name_and_r_has_nothing_to_replay() {
    let mut app = program_app();
    assert!(app.is_program());
    let cmds = update(&mut app, key(KeyCode::Right));
    match &cmds[..] {
        [Command::Set(p, v)] => {
            assert_eq!(p.name(), "learning_rate");
            assert!((v - 0.00125).abs() < 1e-12, "{v}");
        }
        other => panic!("{other:?}"),
    }
    assert!(update(&mut app, key(KeyCode::Char('r'))).is_empty());
    assert!(
        app.status.contains("plays its own episodes"),
        "{}",
        app.status
    );
    // The panel keeps a small rate's digits.
    assert!(
        app.panel_rows()[0].value.contains("1.000e-3"),
        "{:?}",
        app.panel_rows()
    );
}

#[test]
fn its_output_is_kept_shown_by_l_and_by_itself_at_the_end() {
    let mut app = program_app();
    for i in 0..OUTPUT_LINES + 10 {
        update(
            &mut app,
            Msg::Worker(Event::Output {
                stderr: false,
                line: format!("line {i}"),
            }),
        );
    }
    assert_eq!(app.output.len(), OUTPUT_LINES, "the panel keeps the latest");
    assert!(!app.show_log);
    update(&mut app, key(KeyCode::Char('l')));
    assert!(app.show_log);
    let text = drawn(&app, 80, 24);
    assert!(
        text.contains(&format!("line {}", OUTPUT_LINES + 9)),
        "{text}"
    );
    assert!(text.contains("program.log has it all"), "{text}");
    update(&mut app, key(KeyCode::Char('l')));
    assert!(!app.show_log);
    let summary = Summary {
        preset: None,
        env: "Taxi-v4".into(),
        agent: "python train.py".into(),
        seed: 0,
        episodes: 12,
        steps: 240,
        wall_s: 1.0,
        steps_per_s: 240.0,
        train_mean_return_last100: Some(-20.0),
        stopped: crate::train::StopReason::Exited,
        fault: None,
        eval: None,
        eval_wall_s: None,
        planning: None,
        run_dir: "runs/x".into(),
        program: Some(ProgramSummary {
            command: vec!["python".into(), "train.py".into()],
            exit_code: Some(1),
            signal: None,
            ended: "exited with status 1".into(),
            connected: true,
            params: Default::default(),
            problems: vec![],
        }),
    };
    update(&mut app, Msg::Worker(Event::Finished(Box::new(summary))));
    assert!(app.show_log, "the last lines say how it ended");
    for (w, h) in [(80, 24), (120, 40)] {
        let text = drawn(&app, w, h);
        assert!(
            text.contains("the program exited with status 1"),
            "{w}x{h}:\n{text}"
        );
        assert!(text.contains("l log"), "{text}");
    }
    assert!(update(&mut app, key(KeyCode::Right)).is_empty());
    assert!(
        app.status.contains("the program has ended"),
        "{}",
        app.status
    );
}

#[test]
fn a_change_from_a_schedules_long_value_is_shown_short() {
    let mut app = program_app();
    update(
        &mut app,
        Msg::Worker(Event::Applied(crate::train::protocol::Change {
            episode: 24,
            steps: 502,
            kind: crate::train::protocol::EventKind::Set,
            key: "learning_rate".into(),
            old: "0.9920675000000001".into(),
            new: "1".into(),
        })),
    );
    assert_eq!(app.status, "set learning_rate 0.992 → 1 at episode 24");
}
