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

#[test]
fn unknown_env_is_one_line_and_exit_2() {
    let out = rltui(&["bench", "--env", "CartPole-v9"]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8(out.stderr).unwrap();
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(
        err.contains("unknown environment id `CartPole-v9`"),
        "{err}"
    );
    assert!(err.contains("did you mean `CartPole-v1`?"), "{err}");
    assert!(!err.contains("panicked"));
}

#[test]
fn bad_seconds_is_refused_by_the_parser() {
    let out = rltui(&["bench", "--seconds", "0"]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(err.contains("not a number of seconds"), "{err}");
}
