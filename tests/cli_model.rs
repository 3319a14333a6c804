//! Model agents through the real binary: a run of Q-learning on RBF features writes its
//! model and its loss, resumes to the uninterrupted run's files, and refuses the settings it
//! cannot take with one line each.

mod common;

use std::path::Path;

use common::{metrics_but_wall, refused, rltui, stderr, temp_dir, train_json, trained_run};

fn strs(v: &[String]) -> Vec<&str> {
    v.iter().map(String::as_str).collect()
}

/// Resumes `parts` to `budget` (`--episodes N` or `--steps N`) and checks it then holds the
/// uninterrupted run's metrics (but wall_s) and model byte for byte.
fn resume_matches(parts: &Path, whole: &Path, flag: &str, budget: &str) {
    let out = rltui(&[
        "train",
        "--headless",
        "--resume",
        parts.to_str().unwrap(),
        flag,
        budget,
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert_same_run(whole, parts);
}

/// The same metrics (but wall_s) and the same model, byte for byte.
fn assert_same_run(a: &Path, b: &Path) {
    assert_eq!(metrics_but_wall(a), metrics_but_wall(b));
    assert_eq!(
        std::fs::read(a.join("model.json")).unwrap(),
        std::fs::read(b.join("model.json")).unwrap()
    );
}

#[test]
fn an_rbf_run_saves_its_model_and_logs_its_loss() {
    let dir = temp_dir("rbf-run");
    let out = dir.join("run");
    let s = train_json(&[
        "--preset",
        "mountaincar_rbf_q",
        "--episodes",
        "5",
        "--set",
        "eval.episodes=3",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(s["agent"], "rbf_q");
    assert_eq!(s["episodes"], 5);
    assert_eq!(s["eval"]["episodes"], 3);
    // Evaluated at the standard limit although training ran with 1000 steps.
    assert!(s["eval"]["mean_length"].as_f64().unwrap() <= 200.0, "{s}");
    let model: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("model.json")).unwrap()).unwrap();
    let weights = model["LinearQ"]["weights"].as_array().unwrap();
    assert_eq!(
        weights.len(),
        3 * 401,
        "3 actions x (400 features + intercept)"
    );
    assert!(weights.iter().any(|w| w.as_f64().unwrap() != 0.0));
    assert!(!out.join("qtable.npy").exists());
    let metrics = std::fs::read_to_string(out.join("metrics.csv")).unwrap();
    let header: Vec<&str> = metrics.lines().next().unwrap().split(',').collect();
    let loss = header
        .iter()
        .position(|h| *h == "loss")
        .expect("a loss column");
    for row in metrics.lines().skip(1) {
        let v: f64 = row
            .split(',')
            .nth(loss)
            .unwrap()
            .parse()
            .expect("a loss value");
        assert!(v.is_finite() && v >= 0.0, "{row}");
    }
    // The same seed gives the same run.
    let again = dir.join("again");
    train_json(&[
        "--preset",
        "mountaincar_rbf_q",
        "--episodes",
        "5",
        "--set",
        "eval.episodes=3",
        "--out",
        again.to_str().unwrap(),
    ]);
    assert_same_run(&out, &again);
}

#[test]
fn a_resumed_rbf_run_matches_the_uninterrupted_one() {
    let dir = temp_dir("rbf-resume");
    let (whole, parts) = (dir.join("whole"), dir.join("parts"));
    let base = |out: &Path, episodes: &str| {
        vec![
            "--preset".to_string(),
            "acrobot_rbf_q".into(),
            "--episodes".into(),
            episodes.into(),
            "--set".into(),
            "eval.episodes=2".into(),
            "--set".into(),
            "features.components=20".into(),
            "--out".into(),
            out.to_str().unwrap().to_string(),
        ]
    };
    train_json(&strs(&base(&whole, "8")));
    train_json(&strs(&base(&parts, "3")));
    resume_matches(&parts, &whole, "--episodes", "8");
}

/// A DQN small enough for a debug build: it learns, saves both networks, its optimiser and
/// its replay buffer, and a resumed run gives the uninterrupted one's files.
#[test]
fn a_small_dqn_run_learns_saves_and_resumes() {
    let dir = temp_dir("dqn-run");
    let base = |out: &Path, episodes: &str| {
        vec![
            "--preset".to_string(),
            "cartpole_dqn".into(),
            "--episodes".into(),
            episodes.into(),
            "--set".into(),
            "dqn.hidden=[16]".into(),
            "--set".into(),
            "dqn.batch=8".into(),
            "--set".into(),
            "dqn.warmup=50".into(),
            "--set".into(),
            "dqn.target_every=2".into(),
            "--set".into(),
            "eval.episodes=2".into(),
            "--out".into(),
            out.to_str().unwrap().to_string(),
        ]
    };
    let (whole, parts) = (dir.join("whole"), dir.join("parts"));
    let s = train_json(&strs(&base(&whole, "12")));
    assert_eq!(s["agent"], "dqn");
    let model: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(whole.join("model.json")).unwrap()).unwrap();
    let dqn = &model["Dqn"];
    assert_eq!(
        dqn["online"]["layers"].as_array().unwrap().len(),
        2,
        "4-16-2"
    );
    assert!(dqn["updates"].as_u64().unwrap() > 0, "it learned");
    assert!(
        dqn["replay"]["actions"].as_array().unwrap().len() as u64 == s["steps"].as_u64().unwrap()
    );
    let metrics = std::fs::read_to_string(whole.join("metrics.csv")).unwrap();
    assert!(
        metrics.lines().skip(1).any(|l| {
            let loss = l.split(',').nth(12).unwrap();
            loss.parse::<f64>().is_ok_and(|v| v.is_finite())
        }),
        "a loss once learning started:\n{metrics}"
    );
    train_json(&strs(&base(&parts, "5")));
    resume_matches(&parts, &whole, "--episodes", "12");
    let eval = rltui(&[
        "eval",
        "--preset",
        "cartpole_dqn",
        "--set",
        "dqn.hidden=[16]",
        "--load",
        whole.join("model.json").to_str().unwrap(),
        "--episodes",
        "3",
        "--json",
    ]);
    assert!(eval.status.success(), "{}", stderr(&eval));
}

/// REINFORCE learns once per episode and holds its actions: a resumed run (stopped between
/// episodes, and cut inside one by a step budget) gives the uninterrupted one's files.
#[test]
fn a_reinforce_run_resumes_to_the_uninterrupted_one() {
    let dir = temp_dir("reinforce-run");
    // The preset on a step budget.
    let preset = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/presets/mountaincar_reinforce.toml"
    ))
    .unwrap();
    let config = |steps: u64| {
        let path = dir.join(format!("steps{steps}.toml"));
        let text = preset.replace("episodes = 1000", &format!("steps = {steps}"));
        std::fs::write(&path, text).unwrap();
        path.to_str().unwrap().to_string()
    };
    let base = |out: &Path, steps: u64| {
        vec![
            "--config".to_string(),
            config(steps),
            "--set".into(),
            "features.components=10".into(),
            "--set".into(),
            "eval.episodes=2".into(),
            "--out".into(),
            out.to_str().unwrap().to_string(),
        ]
    };
    let (whole, parts) = (dir.join("whole"), dir.join("parts"));
    let s = train_json(&strs(&base(&whole, 2500)));
    assert_eq!(s["agent"], "reinforce");
    assert_eq!(s["steps"], 2500);
    let model: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(whole.join("model.json")).unwrap()).unwrap();
    assert_eq!(model["Reinforce"]["hold"], 5);
    // 1234 steps: inside the second 1000-step episode, inside a held action.
    train_json(&strs(&base(&parts, 1234)));
    resume_matches(&parts, &whole, "--steps", "2500");
}

/// The parameters the screen changes live, replayed from `train.changes`: each takes effect at
/// its episode, lands in `events.csv` and in the saved model, and a batch larger than the
/// replay buffer is held to the buffer's size.
#[test]
fn a_dqn_takes_batch_and_target_changes_at_their_episodes() {
    let dir = temp_dir("dqn-changes").join("run");
    let out = dir.to_str().unwrap();
    train_json(&[
        "--preset",
        "cartpole_dqn",
        "--episodes",
        "6",
        "--set",
        "dqn.hidden=[16]",
        "--set",
        "dqn.batch=8",
        "--set",
        "dqn.warmup=50",
        "--set",
        "dqn.replay=100",
        "--set",
        "eval.episodes=1",
        "--set",
        "train.changes=[{episode = 2, key = \"batch\", value = 4}, \
         {episode = 3, key = \"target_every\", value = 3}, \
         {episode = 4, key = \"batch\", value = 500}]",
        "--out",
        out,
    ]);
    let events = std::fs::read_to_string(dir.join("events.csv")).unwrap();
    let sets: Vec<Vec<&str>> = events
        .lines()
        .filter(|l| l.contains(",set,"))
        .map(|l| l.split(',').collect())
        .collect();
    let at = |i: usize| (sets[i][0], sets[i][3], sets[i][4], sets[i][5]);
    assert_eq!(sets.len(), 3, "{events}");
    assert_eq!(at(0), ("2", "batch", "8", "4"));
    assert_eq!(at(1), ("3", "target_every", "10", "3"));
    assert_eq!(at(2), ("4", "batch", "4", "100"), "held to the replay size");
    let model: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("model.json")).unwrap()).unwrap();
    assert_eq!(model["Dqn"]["params"]["batch"], 100);
    assert_eq!(model["Dqn"]["params"]["target_every"], 3);
}

#[test]
fn reinforce_takes_the_running_mean_of_returns_as_its_baseline_when_asked() {
    let dir = temp_dir("reinforce-running-mean");
    let run = dir.join("run");
    trained_run(
        &run,
        "acrobot_reinforce",
        3,
        &[
            "--set",
            "reinforce.baseline=\"running_mean\"",
            "--set",
            "eval.episodes=1",
        ],
    );
    let config = std::fs::read_to_string(run.join("config.toml")).unwrap();
    assert!(config.contains("baseline = \"running_mean\""), "{config}");
    let model: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(run.join("model.json")).unwrap()).unwrap();
    let running = &model["Reinforce"]["running"];
    assert_eq!(running["episodes"], 3, "{running}");
    assert!(
        running["mean"].as_f64().unwrap() < 0.0,
        "Acrobot pays -1 a step: {running}"
    );
    refused(
        &[
            "--headless",
            "--preset",
            "acrobot_reinforce",
            "--set",
            "reinforce.baseline=\"median\"",
        ],
        &["reinforce.baseline", "learned", "running_mean"],
    );
}
