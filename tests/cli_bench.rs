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
