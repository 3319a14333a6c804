//! Every fact on the screen at 80x24 and 120x40, read as a newcomer reads it (issue 31): the
//! return chart's range and its key, Taxi's penalties, slice and replay, a planner's result
//! and its one setting, the heatmap's key, axes and unvisited cells, Blackjack against Figure
//! 5.2, the "enlarge" message whole, and a watched windowed run's mean. The real program in
//! tmux; skipped where tmux is not installed.

mod common;

use common::tmux::{Session, start_sized, tmux, wait_for};
use common::{temp_dir, trained_run};

const SIZES: [(u16, u16); 2] = [(80, 24), (120, 40)];

fn open(name: &str, args: &str, size: (u16, u16)) -> Session {
    start_sized(
        format!(
            "rltui-facts-{name}-{}x{}-{}",
            size.0,
            size.1,
            std::process::id()
        ),
        "",
        args,
        size,
    )
}

fn quit(s: &Session) {
    tmux(&["send-keys", "-t", &s.0, "q"]);
    let end = wait_for(s, "EXIT=", 30);
    assert!(end.contains("EXIT=0"), "{end}");
}

#[test]
fn taxi_shows_its_learning_penalties_slice_and_replay_at_both_sizes() {
    if common::tmux::missing() {
        return;
    }
    let dir = temp_dir("facts-taxi");
    for size in SIZES {
        let run = dir.join(format!("taxi{}", size.0));
        let s = open(
            "taxi",
            &format!("--preset taxi_q --pace max --out {}", run.display()),
            size,
        );
        let done = wait_for(&s, "DONE", 60);
        for fact in [
            "means' range",
            "penalties",
            "passenger R → G (a b)",
            "passenger at",
            "destination",
            "episode return",
        ] {
            assert!(done.contains(fact), "{size:?}: no `{fact}`:\n{done}");
        }
        // The key under the table: its lowest and highest value around the colours.
        assert!(done.contains("██████"), "{size:?}: no colour key:\n{done}");
        tmux(&["send-keys", "-t", &s.0, "f"]);
        wait_for(&s, "full range", 10);
        tmux(&["send-keys", "-t", &s.0, "f"]);
        wait_for(&s, "means' range", 10);
        // The replay's outcome shows once its last frame is on screen.
        wait_for(&s, "delivered", 30);
        quit(&s);
    }
}

#[test]
fn a_planner_shows_its_result_and_only_the_setting_it_solved_with() {
    if common::tmux::missing() {
        return;
    }
    let dir = temp_dir("facts-vi");
    for size in SIZES {
        let run = dir.join(format!("vi{}", size.0));
        let s = open(
            "vi",
            &format!("--preset maze_vi --out {}", run.display()),
            size,
        );
        let done = wait_for(&s, "DONE", 60);
        let result = done
            .lines()
            .find(|l| l.starts_with(" final V(start)"))
            .unwrap_or_default();
        for fact in ["mean return", "success 100%", "test 1000 ep"] {
            assert!(
                result.contains(fact),
                "{size:?}: `{fact}` not in `{result}`"
            );
        }
        assert!(done.contains("a plan: no training steps"), "{done}");
        let panel: Vec<&str> = done
            .lines()
            .skip_while(|l| !l.contains("parameters"))
            .take(4)
            .collect();
        let panel = panel.join("\n");
        assert!(panel.contains("gamma"), "{panel}");
        assert!(
            !panel.contains("alpha") && !panel.contains("epsilon"),
            "{panel}"
        );
        tmux(&["send-keys", "-t", &s.0, "Right"]);
        let said = wait_for(&s, "solves the model once", 10);
        assert!(!said.contains("larger --episodes"), "{said}");
        // The refusal goes when the person moves on.
        tmux(&["send-keys", "-t", &s.0, "Down"]);
        wait_for(&s, "budget", 10);
        std::thread::sleep(std::time::Duration::from_millis(400));
        let moved = common::tmux::screen(&s);
        assert!(!moved.contains("solves the model once"), "{moved}");
        quit(&s);
    }
}

#[test]
fn the_heatmap_names_its_axes_keys_its_colours_and_marks_unvisited_cells() {
    if common::tmux::missing() {
        return;
    }
    let dir = temp_dir("facts-heat");
    for size in SIZES {
        let run = dir.join(format!("mc{}", size.0));
        let s = open(
            "mc",
            &format!(
                "--preset mountaincar_q --episodes 300 --pace max --out {}",
                run.display()
            ),
            size,
        );
        let done = wait_for(&s, "DONE", 60);
        for fact in ["position", "bin centres", "unvisited", "██", "veloc"] {
            assert!(done.contains(fact), "{size:?}: no `{fact}`:\n{done}");
        }
        // The parameter panel's third column has its heading.
        assert!(done.contains("sched"), "{size:?}:\n{done}");
        tmux(&["send-keys", "-t", &s.0, "Tab"]);
        // The action view's key names the actions.
        wait_for(&s, "← left · none → right", 10);
        quit(&s);
    }
}

#[test]
fn blackjack_counts_its_cells_against_figure_5_2() {
    if common::tmux::missing() {
        return;
    }
    let dir = temp_dir("facts-bj");
    let run = dir.join("bj");
    let s = open(
        "bj",
        &format!(
            "--preset blackjack_mc --episodes 200000 --pace max --out {}",
            run.display()
        ),
        (120, 40),
    );
    let done = wait_for(&s, "DONE", 120);
    // Averaging returns in, Monte Carlo control takes no step size.
    let panel: String = done
        .lines()
        .skip_while(|l| !l.contains("parameters"))
        .take(5)
        .collect::<Vec<_>>()
        .join("\n");
    assert!(!panel.contains("alpha"), "{panel}");
    tmux(&["send-keys", "-t", &s.0, "Tab"]);
    let greedy = wait_for(&s, "/200 as Fig. 5.2", 10);
    let n: u32 = greedy
        .split("/200 as Fig. 5.2")
        .next()
        .and_then(|h| h.rsplit(' ').next())
        .and_then(|n| n.parse().ok())
        .expect("a count");
    assert!((100..=200).contains(&n), "{n}");
    quit(&s);
}

#[test]
fn a_terminal_too_small_says_so_whole() {
    if common::tmux::missing() {
        return;
    }
    let dir = temp_dir("facts-small");
    let s = open(
        "small",
        &format!(
            "--preset mountaincar_q --episodes 200000000 --out {}",
            dir.join("run").display()
        ),
        (60, 20),
    );
    let text = wait_for(&s, "24 (it is 60x20)", 30);
    let joined: String = text.split_whitespace().collect::<Vec<_>>().join(" ");
    assert!(
        joined.contains("enlarge the terminal to at least 80x24 (it is 60x20); training goes on"),
        "{text}"
    );
    quit(&s);
}

/// A run written one row per 1000 episodes (as cartpole_q_600k is), watched: the chart says
/// its points' width and the mean the run itself gives.
#[test]
fn a_watched_windowed_run_shows_its_own_mean() {
    if common::tmux::missing() {
        return;
    }
    let dir = temp_dir("facts-watch-windowed");
    let run = dir.join("run");
    trained_run(
        &run,
        "cartpole_q",
        20_000,
        &["--set", "output.metrics_every=1000"],
    );
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(run.join("summary.json")).unwrap()).unwrap();
    let mean = summary["train_mean_return_last100"].as_f64().unwrap();
    let s = open("watchwin", &format!("watch {}", run.display()), (120, 40));
    let text = wait_for(&s, "per 1000 ep", 30);
    let shown = format!("mean(100) {}", rltui::fmt::value(mean));
    assert!(text.contains(&shown), "`{shown}` not on\n{text}");
    quit(&s);
}
