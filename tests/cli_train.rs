//! Headless training through the real binary: the run folder, the summary, determinism and
//! what the presets learn.

mod common;
use common::*;

use std::path::Path;

fn run(preset: &str, dir: &Path, extra: &[&str]) -> serde_json::Value {
    let out = dir.to_str().unwrap();
    let mut args = vec!["--preset", preset, "--out", out];
    args.extend_from_slice(extra);
    train_json(&args)
}

fn without_wall(csv: &str) -> Vec<String> {
    common::without_wall(csv)
}

#[test]
fn a_run_folder_holds_config_metrics_events_summary_and_table() {
    let dir = temp_dir("run_folder").join("mc");
    let s = run("mountaincar_q", &dir, &["--episodes", "300"]);
    for key in [
        "preset",
        "env",
        "agent",
        "seed",
        "episodes",
        "steps",
        "wall_s",
        "steps_per_s",
        "train_mean_return_last100",
        "eval",
    ] {
        assert!(s.get(key).is_some(), "summary lacks {key}: {s}");
    }
    assert_eq!(s["episodes"], 300);
    assert_eq!(s["env"], "MountainCar-v0");
    for key in [
        "episodes",
        "mean_return",
        "std_return",
        "mean_length",
        "success_rate",
    ] {
        assert!(s["eval"].get(key).is_some(), "eval lacks {key}");
    }
    for f in [
        "config.toml",
        "metrics.csv",
        "events.csv",
        "eval.csv",
        "summary.json",
        "qtable.npy",
    ] {
        assert!(dir.join(f).exists(), "{f} missing");
    }
    let metrics = std::fs::read_to_string(dir.join("metrics.csv")).unwrap();
    assert!(metrics.starts_with("episode,steps,return,"));
    assert_eq!(metrics.lines().count(), 301);
    // The table: numpy's format, shape [20, 20, 3].
    let bytes = std::fs::read(dir.join("qtable.npy")).unwrap();
    let (shape, values) = rltui::io::npy::from_bytes(&bytes).unwrap();
    assert_eq!(shape, vec![20, 20, 3]);
    assert!(values.iter().any(|v| *v != 0.0));
    // The resolved config runs again as a config file, to the same table.
    let again = dir.parent().unwrap().join("again");
    let cfg = dir.join("config.toml");
    let out = rltui(&[
        "--headless",
        "--config",
        cfg.to_str().unwrap(),
        "--out",
        again.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert_eq!(std::fs::read(again.join("qtable.npy")).unwrap(), bytes);
}

#[test]
fn same_config_and_seed_give_the_same_metrics_but_wall_time() {
    let base = temp_dir("determinism");
    let a = run(
        "cartpole_sarsa",
        &base.join("a"),
        &["--episodes", "400", "--seed", "7"],
    );
    let b = run(
        "cartpole_sarsa",
        &base.join("b"),
        &["--episodes", "400", "--seed", "7"],
    );
    let c = run(
        "cartpole_sarsa",
        &base.join("c"),
        &["--episodes", "400", "--seed", "8"],
    );
    let read = |d: &str| std::fs::read_to_string(base.join(d).join("metrics.csv")).unwrap();
    assert_eq!(without_wall(&read("a")), without_wall(&read("b")));
    assert_ne!(without_wall(&read("a")), without_wall(&read("c")));
    assert_eq!(a["eval"], b["eval"]);
    assert_ne!(a["steps"], c["steps"]);
}

#[test]
fn a_looping_greedy_policy_cannot_hang_evaluation() {
    let dir = temp_dir("eval_cut").join("t");
    // One episode of training leaves Taxi's greedy policy going round in circles, and the
    // preset has no time limit.
    let s = run(
        "taxi_q",
        &dir,
        &[
            "--episodes",
            "1",
            "--set",
            "eval.max_steps=50",
            "--set",
            "eval.episodes=5",
        ],
    );
    assert_eq!(s["eval"]["cut_at_max_steps"], 5);
    assert_eq!(s["eval"]["success_rate"], 0.0);
}

#[test]
fn periodic_evaluation_every_n_steps_goes_into_the_metrics() {
    let dir = temp_dir("periodic").join("m");
    let s = run("maze_q", &dir, &["--set", "train.steps=2000"]);
    assert_eq!(s["steps"], 2000);
    let eval = std::fs::read_to_string(dir.join("eval.csv")).unwrap();
    assert_eq!(eval.lines().count(), 1 + 2000 / 50);
    assert!(
        eval.lines()
            .nth(1)
            .unwrap()
            .split(',')
            .nth(7)
            .unwrap()
            .parse::<f64>()
            .unwrap()
            > 0.0
    );
    let metrics = std::fs::read_to_string(dir.join("metrics.csv")).unwrap();
    assert!(
        metrics
            .lines()
            .skip(1)
            .any(|l| l.split(',').nth(11).is_some_and(|q| !q.is_empty()))
    );
}

#[test]
fn early_stop_on_the_mean_return() {
    let dir = temp_dir("early_stop").join("c");
    let s = run(
        "cartpole_q",
        &dir,
        &[
            "--set",
            "train.stop_mean=30",
            "--set",
            "train.stop_window=20",
        ],
    );
    assert_eq!(s["stopped"], "stop_mean");
    assert!(s["episodes"].as_u64().unwrap() < 2000);
}

fn mean_over_seeds(preset: &str, name: &str, f: impl Fn(&serde_json::Value) -> f64) -> f64 {
    let base = temp_dir(&format!("learning_{preset}_{name}"));
    let values: Vec<f64> = (0..3)
        .map(|seed| {
            let s = run(
                preset,
                &base.join(seed.to_string()),
                &["--seed", &seed.to_string()],
            );
            f(&s)
        })
        .collect();
    let mean = values.iter().sum::<f64>() / 3.0;
    println!("{preset} {name}: seeds 0,1,2 {values:?}, mean {mean}");
    mean
}

#[test]
fn taxi_q_learns_the_tutorials_policy() {
    let steps = mean_over_seeds("taxi_q", "steps", |s| {
        s["eval"]["mean_length"].as_f64().unwrap()
    });
    let pen = mean_over_seeds("taxi_q", "penalties", |s| {
        s["eval"]["penalties_per_episode"].as_f64().unwrap()
    });
    let solved = mean_over_seeds("taxi_q", "solved", |s| {
        s["eval"]["success_rate"].as_f64().unwrap()
    });
    assert!(steps <= 14.0, "{steps}");
    assert_eq!(pen, 0.0);
    assert_eq!(solved, 1.0);
}

#[test]
fn cartpole_q_balances_as_the_course_report() {
    let ret = mean_over_seeds("cartpole_q", "return", |s| {
        s["eval"]["mean_return"].as_f64().unwrap()
    });
    assert!(ret >= 130.0, "{ret}");
}

#[test]
fn mountaincar_q_reaches_the_flag() {
    let ret = mean_over_seeds("mountaincar_q", "return", |s| {
        s["eval"]["mean_return"].as_f64().unwrap()
    });
    let ok = mean_over_seeds("mountaincar_q", "success", |s| {
        s["eval"]["success_rate"].as_f64().unwrap()
    });
    assert!(ret >= -165.0, "{ret}");
    assert!(ok >= 0.85, "{ok}");
}

#[test]
fn maze_planners_and_learner_score_like_the_course() {
    for preset in ["maze_vi", "maze_pi"] {
        let dir = temp_dir(preset).join("r");
        let s = run(preset, &dir, &[]);
        let v = s["planning"]["v_start"].as_f64().unwrap();
        assert!((v - 0.52919).abs() < 1e-5, "{preset} V*(0) = {v}");
        let score = s["eval"]["mean_return"].as_f64().unwrap();
        assert!((1.9..=2.0).contains(&score), "{preset} scores {score}");
    }
    let score = mean_over_seeds("maze_q", "score", |s| {
        s["eval"]["mean_return"].as_f64().unwrap()
    });
    assert!(score >= 1.9, "{score}");
}

#[test]
fn a_budget_on_the_command_line_replaces_the_presets_whatever_its_kind() {
    let dir = temp_dir("budget-kind");
    // An episode preset on steps, a step preset on episodes.
    let s = run(
        "cartpole_q",
        &dir.join("steps"),
        &["--set", "train.steps=777"],
    );
    assert_eq!(s["steps"], 777);
    let s = run("maze_q", &dir.join("episodes"), &["--episodes", "20"]);
    assert_eq!(s["episodes"], 20);
    let s = run(
        "maze_q",
        &dir.join("set-episodes"),
        &["--set", "train.episodes=15"],
    );
    assert_eq!(s["episodes"], 15);
}

/// Blackjack-v1 by Q-learning: the learned table has the shape of the state layout (player
/// sum x dealer card x usable ace, 704 states x 2 actions), sticks on 20 and 21 whatever the
/// dealer shows, and hits on 12 to 16 against a dealer's 7 to 10 without a usable ace, as the
/// optimal policy of Sutton and Barto's Figure 5.2 does; its test return is near the
/// optimum's (about -0.04).
#[test]
fn blackjack_q_learns_to_stick_on_twenty_and_hit_low_sums_against_a_strong_dealer() {
    let run = temp_dir("blackjack-q").join("run");
    let s = train_json(&["--preset", "blackjack_q", "--out", run.to_str().unwrap()]);
    let ret = s["eval"]["mean_return"].as_f64().unwrap();
    assert!((-0.12..0.0).contains(&ret), "{s}");
    let bytes = std::fs::read(run.join("qtable.npy")).unwrap();
    let (shape, q) = rltui::io::npy::from_bytes(&bytes).unwrap();
    assert_eq!(shape, [704, 2]);
    let state = |sum: usize, dealer: usize, ace: usize| (sum * 11 + dealer) * 2 + ace;
    let greedy = |s: usize| usize::from(q[2 * s + 1] > q[2 * s]);
    for dealer in 1..=10 {
        for sum in [20, 21] {
            assert_eq!(
                greedy(state(sum, dealer, 0)),
                0,
                "sticks on {sum} against {dealer}"
            );
        }
    }
    let hits = (12..=16)
        .flat_map(|sum| (7..=10).map(move |d| (sum, d)))
        .filter(|&(sum, d)| greedy(state(sum, d, 0)) == 1)
        .count();
    assert!(
        hits >= 16,
        "hits on {hits} of the 20 low sums against a strong dealer"
    );
}

/// The optimal Blackjack policy of Sutton and Barto's Figure 5.2: stick or hit for each
/// player sum 12-21, dealer card 1-10 (1 the ace) and usable ace.
fn figure_5_2_sticks(sum: usize, dealer: usize, ace: bool) -> bool {
    if ace {
        sum >= 19 || (sum == 18 && (2..=8).contains(&dealer))
    } else {
        sum >= 17
            || ((13..=16).contains(&sum) && (2..=6).contains(&dealer))
            || (sum == 12 && (4..=6).contains(&dealer))
    }
}

/// `blackjack_mc` (first-visit Monte Carlo control, epsilon-soft, sample averages) learns
/// Figure 5.2's policy: over seeds 0, 1 and 2, at least 90% of its 200 states agree.
#[test]
fn blackjack_mc_learns_the_policy_of_sutton_and_bartos_figure_5_2() {
    for seed in ["0", "1", "2"] {
        let run = temp_dir(&format!("blackjack-mc-{seed}")).join("run");
        let s = train_json(&[
            "--preset",
            "blackjack_mc",
            "--seed",
            seed,
            "--out",
            run.to_str().unwrap(),
        ]);
        assert_eq!(s["agent"], "mc_control");
        let bytes = std::fs::read(run.join("qtable.npy")).unwrap();
        let (_, q) = rltui::io::npy::from_bytes(&bytes).unwrap();
        let mut agree = 0;
        for ace in [false, true] {
            for sum in 12..=21 {
                for dealer in 1..=10 {
                    let s = (sum * 11 + dealer) * 2 + usize::from(ace);
                    let sticks = q[2 * s] >= q[2 * s + 1];
                    agree += usize::from(sticks == figure_5_2_sticks(sum, dealer, ace));
                }
            }
        }
        eprintln!("seed {seed}: {agree} of 200 states agree with Figure 5.2");
        assert!(
            agree >= 180,
            "seed {seed}: {agree} of 200 states agree with Figure 5.2"
        );
    }
}

#[test]
fn a_visit_count_schedule_counts_per_run_or_per_episode_as_asked() {
    let dir = temp_dir("visits-per-episode");
    let run_of = |name: &str, count: &[&str]| {
        let out = dir.join(name);
        let mut args = vec!["--set", "train.steps=3000"];
        args.extend_from_slice(count);
        run("maze_q_visits", &out, &args);
        out
    };
    let per_run = run_of("run", &[]);
    let per_episode = run_of("episode", &["--set", "agent.epsilon.count=\"episode\""]);
    let per_run_again = run_of("run-again", &["--set", "agent.epsilon.count=\"run\""]);
    let config = std::fs::read_to_string(per_episode.join("config.toml")).unwrap();
    assert!(config.contains("count = \"episode\""), "{config}");
    // Counting over the run is the default, and an unchanged config says nothing of it.
    let plain = std::fs::read_to_string(per_run.join("config.toml")).unwrap();
    assert!(!plain.contains("count ="), "{plain}");
    let metrics = |d: &Path| without_wall(&std::fs::read_to_string(d.join("metrics.csv")).unwrap());
    assert_eq!(metrics(&per_run), metrics(&per_run_again));
    // Counts that start again each episode explore again each episode: another run.
    assert_ne!(metrics(&per_run), metrics(&per_episode));
    refused(
        &[
            "--headless",
            "--preset",
            "maze_q_visits",
            "--set",
            "agent.epsilon.count=\"weekly\"",
        ],
        &["agent.epsilon.count", "run", "episode"],
    );
}

/// `agent.q_init = { kind = "uniform", low, high }`: the table starts at random values in
/// the range (report 001's "small random values", Sentdex's uniform(-2, 0)), the same for a
/// seed and different for another; a number still fills it.
#[test]
fn a_q_table_can_start_uniform_from_the_runs_seed() {
    let root = temp_dir("q-init");
    let uniform = "agent.q_init={kind=\"uniform\",low=-2.0,high=0.0}";
    let table = |name: &str, seed: &str, init: &str| -> Vec<f64> {
        let dir = root.join(name);
        run(
            "mountaincar_q",
            &dir,
            &["--episodes", "1", "--seed", seed, "--set", init],
        );
        let bytes = std::fs::read(dir.join("qtable.npy")).unwrap();
        let (_, values) = rltui::io::npy::from_bytes(&bytes).unwrap();
        values
    };
    let a = table("a", "3", uniform);
    assert_eq!(a.len(), 20 * 20 * 3);
    // One episode of 200 steps updates at most 200 entries: the rest are as drawn.
    let in_range = a.iter().filter(|v| (-2.0..0.0).contains(*v)).count();
    assert!(in_range > 1000, "{in_range} of {} in [-2, 0)", a.len());
    let distinct: std::collections::BTreeSet<u64> = a.iter().map(|v| v.to_bits()).collect();
    assert!(distinct.len() > 1000, "drawn, not one value");
    assert_eq!(
        a,
        table("a-again", "3", uniform),
        "the same seed draws the same"
    );
    assert_ne!(a, table("b", "4", uniform), "another seed draws others");
    let constant = table("c", "3", "agent.q_init=-1.5");
    assert!(constant.iter().filter(|v| **v == -1.5).count() > 1000);
}

#[test]
fn a_wrong_q_init_is_one_line_naming_the_fix() {
    for (set, needle) in [
        (
            "agent.q_init={kind=\"uniform\",low=0.0,high=0.0}",
            "needs finite low < high",
        ),
        (
            "agent.q_init={kind=\"normal\",low=0.0,high=1.0}",
            "is a number or { kind = \"uniform\"",
        ),
        ("agent.q_init=\"zeros\"", "agent.q_init"),
    ] {
        refused(
            &["--preset", "mountaincar_q", "--headless", "--set", set],
            &[needle],
        );
    }
}

/// `rltui envs ID`: the spaces reports 000 and 002 tabulate (report 002's Tables 1-4).
#[test]
fn envs_with_ids_print_their_spaces() {
    let out = rltui(&["envs", "CartPole-v1", "MountainCar-v0", "Taxi-v3"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let text = stdout(&out);
    for needle in [
        "### CartPole-v1",
        "| 2 | theta | -0.41887903 | 0.41887903 |",
        "| 3 | theta_dot | -inf | inf |",
        "| 1 | right |",
        "### MountainCar-v0",
        "| 0 | position | -1.2 | 0.6 |",
        "| 2 | right |",
        "Time limit: 200 steps.",
        "Discrete(500), 500 states",
    ] {
        assert!(text.contains(needle), "no `{needle}` in\n{text}");
    }
    refused(
        &["envs", "CartPole-v9"],
        &["unknown environment id `CartPole-v9`"],
    );
}
