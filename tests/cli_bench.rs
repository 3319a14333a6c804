//! `rltui bench` as a script uses it: the real binary, its JSON, its errors.

use std::process::Command;

fn rltui(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_rltui"))
        .args(args)
        .output()
        .expect("run rltui")
}

#[test]
fn bench_json_maps_each_env_to_its_rate() {
    let out = rltui(&[
        "bench",
        "--json",
        "--env",
        "Taxi-v3",
        "--env",
        "CartPole-v1",
        "--seconds",
        "0.01",
        "--repeats",
        "1",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let map = v.as_object().unwrap();
    assert_eq!(map.len(), 2);
    for id in ["Taxi-v3", "CartPole-v1"] {
        assert!(map[id].as_f64().unwrap() > 1000.0, "{v}");
    }
}

#[test]
fn bench_table_lists_every_env() {
    let out = rltui(&["bench", "--seconds", "0.01", "--repeats", "1"]);
    assert!(out.status.success());
    let table = String::from_utf8(out.stdout).unwrap();
    for id in rltui::bench::DEFAULT_ENVS {
        assert!(
            table.lines().any(|l| l.starts_with(id)),
            "{id} missing:\n{table}"
        );
    }
}

/// `bench --train` runs a preset's hand-written floor beside it and gives the ratio; a
/// preset without a floor says so with a dash, and no ratio in its JSON.
#[test]
fn train_bench_sets_each_preset_beside_its_floor() {
    let out = rltui(&[
        "bench",
        "--train",
        "--json",
        "--preset",
        "cartpole_q",
        "--preset",
        "frozenlake_q",
        "--repeats",
        "2",
        "--budget",
        "own",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let rows = v.as_array().unwrap();
    let cartpole = &rows[0];
    assert_eq!(cartpole["preset"], "cartpole_q");
    assert!(cartpole["floor_steps_per_s_median"].as_f64().unwrap() > 1000.0);
    let ratio = cartpole["ratio_to_floor"].as_f64().unwrap();
    assert!(ratio > 0.0 && ratio.is_finite(), "{ratio}");
    assert!(rows[1]["ratio_to_floor"].is_null(), "{}", rows[1]);
    assert_eq!((rows.len(), &cartpole["budget"]), (2, &"own".into()));
    let (lo, hi) = (
        cartpole["ratio_to_floor_min"].as_f64().unwrap(),
        cartpole["ratio_to_floor_max"].as_f64().unwrap(),
    );
    assert!(lo <= ratio && ratio <= hi, "{cartpole}");

    let table = rltui(&[
        "bench",
        "--train",
        "--preset",
        "frozenlake_q",
        "--repeats",
        "1",
    ]);
    let text = String::from_utf8(table.stdout).unwrap();
    assert!(text.lines().next().unwrap().contains("/floor"), "{text}");
    let row = text.lines().nth(1).unwrap();
    assert!(row.split_whitespace().any(|c| c == "-"), "{text}");
}

/// The long budget is each floor preset's fixed one, or the episodes given; the floor runs
/// at the same episodes, and the table names the budget of each row.
#[test]
fn train_bench_times_a_long_budget_beside_the_floor_at_the_same_episodes() {
    let out = rltui(&[
        "bench",
        "--train",
        "--preset",
        "cartpole_q",
        "--repeats",
        "1",
        "--long-episodes",
        "3000",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).unwrap();
    let rows: Vec<Vec<&str>> = text
        .lines()
        .skip(1)
        .map(|l| l.split_whitespace().collect())
        .collect();
    assert_eq!(rows.len(), 2, "{text}");
    assert_eq!(&rows[0][..3], ["cartpole_q", "own", "2000"], "{text}");
    assert_eq!(&rows[1][..3], ["cartpole_q", "long", "3000"], "{text}");
    let bad = rltui(&["bench", "--train", "--budget", "short"]);
    assert_eq!(bad.status.code(), Some(2));
    let err = String::from_utf8_lossy(&bad.stderr);
    assert!(err.contains("give own, long or both"), "{err}");
}
