//! Bad input gets one line naming the problem and the fix, exit code 2, and no panic.

mod common;
use common::*;

fn refused(args: &[&str], needles: &[&str]) {
    let out = rltui(args);
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(2), "rltui {args:?}: {err}");
    assert_eq!(
        err.trim_end().lines().count(),
        1,
        "rltui {args:?} printed:\n{err}"
    );
    for n in needles {
        assert!(err.contains(n), "rltui {args:?}: `{err}` lacks `{n}`");
    }
    assert!(!err.contains("panicked"), "{err}");
}

const CP: &[&str] = &["--headless", "--preset", "cartpole_q"];

fn with(extra: &[&'static str]) -> Vec<&'static str> {
    let mut v = CP.to_vec();
    v.extend_from_slice(extra);
    v
}

#[test]
fn unknown_preset_lists_the_known_ones() {
    refused(
        &["--headless", "--preset", "mountaincar_qq"],
        &[
            "unknown preset `mountaincar_qq`",
            "did you mean `mountaincar_q`?",
            "taxi_q",
            "rltui presets",
        ],
    );
}

#[test]
fn unknown_key_suggests_the_closest() {
    refused(
        &with(&["--set", "agent.alpah=0.2"]),
        &["unknown key `agent.alpah`", "did you mean `agent.alpha`?"],
    );
    refused(
        &with(&["--set", "trian.episodes=5"]),
        &[
            "unknown key `trian.episodes`",
            "did you mean `train.episodes`?",
        ],
    );
}

#[test]
fn wrong_types_name_the_key() {
    refused(
        &with(&["--set", "agent.gamma=fast"]),
        &["`agent.gamma` must be a number", "\"fast\""],
    );
    refused(
        &with(&["--set", "train.episodes=1.5"]),
        &["`train.episodes` must be a whole number"],
    );
    refused(
        &with(&["--set", "discretize.low=3"]),
        &["`discretize.low` must be a list of numbers"],
    );
}

#[test]
fn out_of_range_values_say_the_range() {
    refused(
        &with(&["--set", "agent.alpha=0"]),
        &["`agent.alpha` is 0, outside (0, 1]"],
    );
    refused(&with(&["--set", "agent.alpha=1.2"]), &["outside (0, 1]"]);
    refused(
        &with(&["--set", "agent.gamma=-0.1"]),
        &["`agent.gamma` is -0.1, outside [0, 1]"],
    );
    refused(
        &with(&["--set", "discretize.bins=0"]),
        &["`discretize.bins` must be at least 1"],
    );
    refused(
        &with(&["--set", "discretize.low=[2.4, -3.0, -0.418, -3.5]"]),
        &["low must be below high", "x"],
    );
    refused(
        &with(&["--set", "agent.epsilon.decay=1.5"]),
        &["`agent.epsilon.decay` is 1.5, outside (0, 1]"],
    );
    refused(
        &with(&["--set", "agent.epsilon.decay=0"]),
        &["outside (0, 1]"],
    );
    refused(&with(&["--episodes", "0"]), &["`train.episodes` is 0"]);
}

#[test]
fn agents_and_discretisers_the_env_cannot_take() {
    refused(
        &with(&["--set", "agent.kind=value_iteration"]),
        &["value_iteration needs a transition model", "CartPole-v1"],
    );
    refused(
        &[
            "--headless",
            "--preset",
            "taxi_q",
            "--set",
            "discretize.bins=4",
        ],
        &[
            "Taxi-v3 already has discrete states",
            "remove the [discretize] section",
        ],
    );
    refused(
        &with(&["--set", "env.id=\"Taxi-v9\""]),
        &["unknown environment id `Taxi-v9`"],
    );
    refused(
        &[
            "--headless",
            "--preset",
            "taxi_q",
            "--set",
            "env.kwargs.is_rainy=true",
        ],
        &["is_rainy"],
    );
}

#[test]
fn malformed_toml_gives_line_and_column() {
    let dir = temp_dir("malformed_toml");
    let path = dir.join("bad.toml");
    std::fs::write(
        &path,
        "[env]\nid = \"Taxi-v3\"\n[agent]\nkind = \"q_learning\nalpha = 0.1\n",
    )
    .unwrap();
    let p = path.to_str().unwrap();
    refused(
        &["--headless", "--config", p],
        &[&format!("{p}:4:"), "fix the TOML syntax"],
    );
    refused(
        &["--headless", "--config", "/nonexistent/x.toml"],
        &["cannot read config file /nonexistent/x.toml"],
    );
}

#[test]
fn nothing_to_train_and_both_sources() {
    refused(
        &["train", "--headless"],
        &["--preset NAME", "--config FILE"],
    );
    let out = rltui(&["--preset", "taxi_q", "--config", "x.toml"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(stderr(&out).contains("cannot be used with"));
}

#[test]
fn an_existing_run_folder_is_not_overwritten() {
    let dir = temp_dir("existing_run");
    let out = dir.join("run");
    let o = out.to_str().unwrap();
    let first = rltui(&[
        "--headless",
        "--preset",
        "taxi_q",
        "--episodes",
        "10",
        "--out",
        o,
    ]);
    assert!(first.status.success(), "{}", stderr(&first));
    let before = std::fs::read(out.join("metrics.csv")).unwrap();
    refused(
        &[
            "--headless",
            "--preset",
            "taxi_q",
            "--episodes",
            "10",
            "--out",
            o,
        ],
        &["already holds a run"],
    );
    assert_eq!(std::fs::read(out.join("metrics.csv")).unwrap(), before);
}

#[test]
fn without_a_terminal_the_screen_asks_for_headless_and_writes_nothing() {
    let dir = temp_dir("no_terminal");
    let out = dir.join("run");
    refused(
        &["--preset", "taxi_q", "--out", out.to_str().unwrap()],
        &["no terminal on stdout", "--headless"],
    );
    assert!(!out.exists(), "no run folder for a run that did not start");
}
