//! Every bad input rltui is known to meet, in one place: each is run through the real binary
//! and must get one line naming the problem and the fix, exit code 2, no panic, and no file
//! changed. (Faults of the machine rather than the input, a full disk, signals, a panic,
//! are in `faults.rs`; inputs the fuzzers found are in `fuzz_regressions.rs`.)

mod common;
use common::*;
use std::path::{Path, PathBuf};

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
        &with(&["--set", "discretize.low=true"]),
        &["`discretize.low` must be a number for every dimension or a list"],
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
            "Taxi-v4 already has discrete states",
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
    let args = ["--preset", "taxi_q", "--out", out.to_str().unwrap()];
    let got = common::rltui_detached(&args);
    let err = common::stderr(&got);
    assert_eq!(got.status.code(), Some(2), "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(err.contains("there is no terminal to draw on"), "{err}");
    assert!(err.contains("--headless"), "{err}");
    assert!(!out.exists(), "no run folder for a run that did not start");
}

#[test]
fn settings_a_model_agent_cannot_take_are_refused_with_one_line() {
    let dir = temp_dir("rbf-bad");
    let cases: &[(&[&str], &str)] = &[
        (
            &["--preset", "taxi_q", "--set", "agent.kind=rbf_q"],
            "learns from continuous observations, but Taxi-v4 has 500 discrete states",
        ),
        (
            &["--preset", "cartpole_q", "--set", "agent.kind=rbf_q"],
            "remove the [discretize] section",
        ),
        (
            &["--preset", "mountaincar_q", "--set", "features.samples=100"],
            "`[features]` is for the rbf_q and reinforce agents",
        ),
        (
            &[
                "--preset",
                "mountaincar_rbf_q",
                "--set",
                "features.gammas=[]",
            ],
            "`features.gammas` is empty",
        ),
        (
            &[
                "--preset",
                "mountaincar_rbf_q",
                "--set",
                "features.gammas=[1.0, -2.0]",
            ],
            "every kernel width must be a positive number",
        ),
        (
            &[
                "--preset",
                "mountaincar_rbf_q",
                "--set",
                "features.components=[10, 20]",
            ],
            "has 2 counts for 4 gammas",
        ),
        (
            &[
                "--preset",
                "mountaincar_rbf_q",
                "--set",
                "features.samples=1",
            ],
            "`features.samples` is 1",
        ),
        (
            &[
                "--preset",
                "mountaincar_rbf_q",
                "--set",
                "features.gamma=[1.0]",
            ],
            "did you mean `features.gammas`?",
        ),
        (
            &[
                "--preset",
                "cartpole_q",
                "--set",
                "train.changes=[{episode = 2, key = \"batch\", value = 4}]",
            ],
            "\"batch\" is a parameter of the dqn agent, not q_learning",
        ),
        (
            &[
                "--preset",
                "cartpole_dqn",
                "--set",
                "train.changes=[{episode = 2, key = \"bach\", value = 4}]",
            ],
            "(did you mean \"batch\"?)",
        ),
    ];
    for (args, want) in cases {
        let mut all = vec!["train", "--headless", "--out"];
        let out_dir = dir.join("never");
        all.push(out_dir.to_str().unwrap());
        all.extend_from_slice(args);
        refused(&all, &[want]);
        assert!(!out_dir.exists(), "{args:?} made a run folder");
    }
}

#[test]
fn bad_sweeps_and_plots_fail_before_anything_runs_with_one_line() {
    let dir = temp_dir("sweep-bad");
    let never = dir.join("never");
    let n = never.to_str().unwrap();
    let cases: &[(&[&str], &str)] = &[
        (
            &[
                "sweep",
                "--preset",
                "cartpole_q",
                "--vary",
                "agent.alhpa=0.1,0.2",
                "--out",
                n,
            ],
            "did you mean `agent.alpha`?",
        ),
        (
            &[
                "sweep",
                "--preset",
                "cartpole_q",
                "--vary",
                "agent.alpha=0.1,2.0",
                "--out",
                n,
            ],
            "sweep point agent.alpha=2.0",
        ),
        (
            &[
                "sweep",
                "--preset",
                "cartpole_q",
                "--vary",
                "agent.alpha",
                "--out",
                n,
            ],
            "needs the form KEY=V1,V2",
        ),
        (
            &["sweep", "--preset", "cartpole_q", "--out", n],
            "nothing to vary",
        ),
        (
            &[
                "sweep",
                "--preset",
                "cartpole_q",
                "--vary",
                "agent.alpha=0.1",
                "--seeds",
                "0",
                "--out",
                n,
            ],
            "--seeds is 0",
        ),
        (
            &[
                "sweep",
                "--preset",
                "cartpole_q",
                "--vary",
                "agent.alpha=0.1",
                "--shard",
                "4/3",
                "--out",
                n,
            ],
            "--shard `4/3` is not K/N",
        ),
        (
            &[
                "sweep",
                "--preset",
                "cartpol_q",
                "--vary",
                "agent.alpha=0.1",
                "--out",
                n,
            ],
            "did you mean `cartpole_q`?",
        ),
        (
            &["sweep", "--vary", "agent.alpha=0.1", "--out", n],
            "say what to sweep",
        ),
        (&["sweep", "merge", n, "--out", n], "is not a sweep folder"),
        (
            &["--preset", "cartpole_epsilon", "--headless", "--out", n],
            "is a sweep preset",
        ),
        (
            &["plot", n, "-o", "x.svg"],
            "neither a run folder nor a sweep folder",
        ),
        (
            &["plot", n, "-o", "x.jpg"],
            "end the file name in .svg or .png",
        ),
    ];
    for (args, want) in cases {
        refused(args, &[want]);
        assert!(!never.exists(), "{args:?} made a folder");
    }
}

/// Bad files give one line, exit 2, no panic, and leave every file as it was.
#[test]
fn foreign_damaged_and_misfit_tables_are_refused_without_touching_disk() {
    let dir = temp_dir("tables-refused");
    let npy = trained_table(&dir, "taxi_q", &["--episodes", "500"]);
    let good = std::fs::read(&npy).unwrap();
    let json = dir.join("q.json");
    assert!(export(&npy, "json", &json, Some("taxi_q")).status.success());
    let json_text = std::fs::read_to_string(&json).unwrap();
    let png = dir.join("image.npy");
    std::fs::write(&png, b"\x89PNG\r\n\x1a\n\0\0\0\rIHDR").unwrap();
    let cut = dir.join("cut.npy");
    std::fs::write(&cut, &good[..good.len() / 2]).unwrap();
    let no_field = dir.join("no_field.json");
    std::fs::write(&no_field, json_text.replacen("\"shape\":[500,6],", "", 1)).unwrap();
    let nan_csv = dir.join("nan.csv");
    let csv = dir.join("q.csv");
    assert!(export(&npy, "csv", &csv, Some("taxi_q")).status.success());
    let csv_text = std::fs::read_to_string(&csv).unwrap();
    let mut lines: Vec<String> = csv_text.lines().map(String::from).collect();
    let mut fields: Vec<String> = lines[3].split(',').map(String::from).collect();
    fields[6] = "NaN".into();
    lines[3] = fields.join(",");
    std::fs::write(&nan_csv, lines.join("\n") + "\n").unwrap();
    let eval = |preset: &str, file: &Path| -> Vec<String> {
        let file = file.display().to_string();
        ["eval", "--preset", preset, "--load", &file]
            .map(String::from)
            .to_vec()
    };
    let export_to = |file: &Path, to: &str| -> Vec<String> {
        let file = file.display().to_string();
        ["export", &file, "--to", to].map(String::from).to_vec()
    };
    // A .npy away from its run's config.toml says nothing of what it is for.
    let lone = dir.join("lone.npy");
    std::fs::copy(&npy, &lone).unwrap();
    let cases: Vec<(Vec<String>, &str)> = vec![
        (eval("taxi_q", &png), "magic"),
        (eval("taxi_q", &cut), "truncated"),
        (export_to(&no_field, "npy"), "shape"),
        (eval("taxi_q", &nan_csv), "finite"),
        (eval("cartpole_q", &npy), "expects [6, 6, 6, 6, 2]"),
        (eval("frozenlake_q", &json), "does not fit"),
        (export_to(&lone, "csv"), "add --preset"),
        (export_to(&npy, "png"), "not a table format"),
        (export_to(&json, "json"), "overwrite its own input"),
        (
            vec!["eval".into(), "--load".into(), lone.display().to_string()],
            "--preset NAME",
        ),
    ];
    let before: Vec<(PathBuf, Vec<u8>)> = std::fs::read_dir(&dir)
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.path().is_file())
        .map(|e| (e.path(), std::fs::read(e.path()).unwrap()))
        .collect();
    for (args, needle) in &cases {
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        refused(&args, &[needle]);
    }
    let after: Vec<(PathBuf, Vec<u8>)> = std::fs::read_dir(&dir)
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.path().is_file())
        .map(|e| (e.path(), std::fs::read(e.path()).unwrap()))
        .collect();
    assert_eq!(before, after, "a refused table changed the folder");
    println!("{} bad tables refused", cases.len());
}

#[test]
fn a_json_table_for_other_bins_is_refused_naming_both() {
    let dir = temp_dir("tables-other-bins");
    let npy = trained_table(&dir, "mountaincar_q", &["--episodes", "20"]);
    let json = dir.join("q.json");
    assert!(
        export(&npy, "json", &json, Some("mountaincar_q"))
            .status
            .success()
    );
    let out = rltui(&[
        "eval",
        "--preset",
        "mountaincar_q",
        "--set",
        "discretize.high=[0.6, 0.08]",
        "--load",
        json.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(2));
    let err = stderr(&out);
    assert!(
        err.contains("discretisation") && err.contains("0.07") && err.contains("0.08"),
        "{err}"
    );
    assert_eq!(err.trim().lines().count(), 1, "{err}");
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

#[test]
fn a_budget_given_both_ways_is_a_contradiction() {
    refused(
        &with(&["--set", "train.steps=5", "--episodes", "5"]),
        &["not both"],
    );
}

/// `--resume` on folders that cannot be resumed: finished, damaged, foreign, empty.
#[test]
fn runs_that_cannot_be_resumed_say_why_and_change_nothing() {
    let dir = temp_dir("bad-resume");
    let parts = dir.join("run");
    let first = rltui(&[
        "train",
        "--headless",
        "--preset",
        "frozenlake_q",
        "--episodes",
        "300",
        "--set",
        "eval.episodes=5",
        "--out",
        parts.to_str().unwrap(),
    ]);
    assert!(first.status.success(), "{}", stderr(&first));
    let resume = |dir: &Path, extra: &[&str]| {
        let mut args = vec!["--resume", dir.to_str().unwrap(), "--headless"];
        args.extend_from_slice(extra);
        rltui(&args)
    };
    // A finished run says how to go on; a folder without a checkpoint says what is missing.
    let out = resume(&parts, &[]);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        stderr(&out).contains("give --episodes above"),
        "{}",
        stderr(&out)
    );
    // A damaged checkpoint is refused before anything in the folder changes.
    let metrics_before = std::fs::read(parts.join("metrics.csv")).unwrap();
    let good = std::fs::read(parts.join("checkpoint.json")).unwrap();
    for (bad, needle) in [
        (good[..good.len() / 3].to_vec(), "damaged or cut short"),
        (b"\x89PNG\r\n\x1a\n".to_vec(), "damaged or cut short"),
        (br#"{"format": 7}"#.to_vec(), "format 7"),
        (
            String::from_utf8(good.clone())
                .unwrap()
                .replacen("\"steps\":", "\"stepz\":", 1)
                .into_bytes(),
            "not a valid checkpoint",
        ),
        (
            String::from_utf8(good.clone())
                .unwrap()
                .replacen("\"n_states\":16,", "\"n_states\":1000000000000,", 1)
                .into_bytes(),
            "do not fill their shapes",
        ),
        (
            String::from_utf8(good.clone())
                .unwrap()
                .replacen("\"n_states\":16,", "\"n_states\":15,", 1)
                .into_bytes(),
            "do not fill their shapes",
        ),
    ] {
        std::fs::write(parts.join("checkpoint.json"), &bad).unwrap();
        let out = resume(&parts, &["--episodes", "600"]);
        assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
        assert!(stderr(&out).contains(needle), "{needle}: {}", stderr(&out));
        assert!(!stderr(&out).contains("panicked"));
        assert_eq!(
            std::fs::read(parts.join("metrics.csv")).unwrap(),
            metrics_before
        );
    }
    let empty = dir.join("empty");
    std::fs::create_dir_all(&empty).unwrap();
    let out = resume(&empty, &[]);
    assert_eq!(out.status.code(), Some(2));
    assert!(stderr(&out).contains("no checkpoint"), "{}", stderr(&out));
}

#[test]
fn a_table_numpy_saved_for_other_bins_is_refused_saying_what_fits() {
    let f32_table =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/numpy/mountaincar_q_f32.npy");
    refused(
        &[
            "eval",
            "--preset",
            "mountaincar_q",
            "--load",
            f32_table.to_str().unwrap(),
        ],
        &["[19, 15, 3]", "expects [20, 20, 3]"],
    );
}

#[test]
fn merging_two_of_three_shards_names_the_missing_one_and_writes_nothing() {
    let dir = temp_dir("bad-merge");
    let shard = |k: u32| {
        let d = dir.join(format!("shard{k}"));
        let out = rltui(&[
            "sweep",
            "--preset",
            "cartpole_q",
            "--vary",
            "agent.alpha=0.1,0.2,0.3",
            "--episodes",
            "5",
            "--set",
            "eval.episodes=1",
            "--shard",
            &format!("{k}/3"),
            "--headless",
            "--out",
            d.to_str().unwrap(),
        ]);
        assert!(out.status.success(), "{}", stderr(&out));
        d
    };
    let (first, third) = (shard(1), shard(3));
    let partial = dir.join("partial");
    refused(
        &[
            "sweep",
            "merge",
            first.to_str().unwrap(),
            third.to_str().unwrap(),
            "--out",
            partial.to_str().unwrap(),
        ],
        &["are missing (shards 2/3)"],
    );
    assert!(!partial.exists(), "nothing written for a refused merge");
    // An output inside a shard would copy the shard into itself, level after level.
    let second = shard(2);
    let inside = first.join("runs").join("merged");
    refused(
        &[
            "sweep",
            "merge",
            first.to_str().unwrap(),
            second.to_str().unwrap(),
            third.to_str().unwrap(),
            "--out",
            inside.to_str().unwrap(),
        ],
        &["is inside the shard", "choose a folder outside every shard"],
    );
    assert!(!inside.exists(), "nothing written into the shard");
}

#[test]
fn a_pace_that_is_not_one_is_refused_in_one_line() {
    refused(
        &["--preset", "taxi_q", "--pace", "fast"],
        &["the pace `fast` is not `max`", "8steps"],
    );
    refused(
        &["--preset", "taxi_q", "--pace", "0"],
        &["the pace `0` is not"],
    );
    refused(
        &["--preset", "taxi_q", "--headless", "--pace", "10"],
        &["'--headless' cannot be used with '--pace"],
    );
    refused(
        &["--preset", "taxi_q", "--headless", "--set", "tui.pace=-5"],
        &["`tui.pace`", "the pace `-5` is not"],
    );
    refused(
        &["--preset", "taxi_q", "--headless", "--set", "tui.pace=true"],
        &["`tui.pace` must be \"max\""],
    );
    // Any wrong command line is one line, with clap's suggestion on it.
    refused(&["--prest", "taxi_q"], &["'--prest'", "'--preset'"]);
}

/// A reader that goes away (`rltui presets | head -1`) ends the program quietly; a stdout that
/// cannot be written (a full disk) is one line and exit 2; neither panics.
#[test]
fn a_closed_or_full_stdout_never_panics() {
    use std::process::{Command, Stdio};
    let bin = env!("CARGO_BIN_EXE_rltui");
    for args in [&["presets"][..], &["envs"][..]] {
        let mut child = Command::new(bin)
            .args(args)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        // The reader leaves before reading a byte.
        drop(child.stdout.take());
        let out = child.wait_with_output().unwrap();
        let err = stderr(&out);
        assert!(!err.contains("panicked"), "{args:?}: {err}");
        assert_eq!(out.status.code(), Some(0), "{args:?}: {err}");
        assert!(err.is_empty(), "{args:?}: {err}");
    }
    if std::path::Path::new("/dev/full").exists() {
        let dir = temp_dir("stdout_full");
        let full = std::fs::OpenOptions::new()
            .write(true)
            .open("/dev/full")
            .unwrap();
        let out = Command::new(bin)
            .args([
                "--preset",
                "taxi_q",
                "--episodes",
                "10",
                "--headless",
                "--json",
            ])
            .args(["--out", dir.join("run").to_str().unwrap()])
            .stdout(full)
            .output()
            .unwrap();
        let err = stderr(&out);
        assert_eq!(out.status.code(), Some(2), "{err}");
        let last = err.trim_end().lines().last().unwrap_or_default();
        assert!(
            last.contains("cannot write to stdout") && last.contains("No space left"),
            "{err}"
        );
        assert!(!err.contains("panicked"), "{err}");
        assert!(
            dir.join("run/summary.json").exists(),
            "the run itself is whole"
        );
    }
}

/// Whole numbers at or past 2^63 are said to be too large, never wrapped to negative ones;
/// a whole number written as a float (`1e3`) is taken as one.
#[test]
fn numbers_past_two_to_the_63_are_too_large_not_negative() {
    refused(
        &[
            "--preset",
            "taxi_q",
            "--headless",
            "--episodes",
            "9223372036854775808",
        ],
        &[
            "--episodes 9223372036854775808 is too large",
            "9223372036854775807",
        ],
    );
    refused(
        &[
            "--preset",
            "taxi_q",
            "--headless",
            "--seed",
            "18446744073709551615",
        ],
        &["--seed 18446744073709551615 is too large"],
    );
    refused(
        &[
            "--preset",
            "taxi_q",
            "--headless",
            "--set",
            "train.seed=1e300",
        ],
        &["`train.seed` is 1e300, too large to be a whole number exactly"],
    );
    let dir = temp_dir("whole_float");
    let out = rltui(&[
        "--preset",
        "taxi_q",
        "--headless",
        "--episodes",
        "10",
        "--set",
        "train.seed=1e3",
        "--out",
        dir.join("run").to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let config = std::fs::read_to_string(dir.join("run/config.toml")).unwrap();
    assert!(config.contains("seed = 1000"), "{config}");
}

/// rltui writes only into a new or empty folder and never through a link: a folder of the
/// user's files, a dangling `metrics.csv` link, a sweep folder for a run and a run folder for
/// a sweep are refused with nothing touched; a resume refuses a streamed file that is a link.
#[test]
fn only_new_or_empty_folders_are_written_and_never_through_a_link() {
    use std::os::unix::fs::symlink;
    let dir = temp_dir("guard");
    let mine = dir.join("mine");
    std::fs::create_dir_all(&mine).unwrap();
    std::fs::write(mine.join("qtable.npy"), b"my own table").unwrap();
    refused(
        &[
            "--preset",
            "taxi_q",
            "--headless",
            "--out",
            mine.to_str().unwrap(),
        ],
        &[
            "is not empty (it holds qtable.npy)",
            "choose another --out folder",
        ],
    );
    assert_eq!(
        std::fs::read(mine.join("qtable.npy")).unwrap(),
        b"my own table"
    );

    let dangling = dir.join("dangling");
    std::fs::create_dir_all(&dangling).unwrap();
    symlink(dir.join("nowhere.csv"), dangling.join("metrics.csv")).unwrap();
    refused(
        &[
            "--preset",
            "taxi_q",
            "--headless",
            "--out",
            dangling.to_str().unwrap(),
        ],
        &["already holds a run"],
    );

    // A run folder is not a sweep's, nor a sweep folder a run's.
    let run = dir.join("run");
    let out = rltui(&[
        "--preset",
        "taxi_q",
        "--headless",
        "--episodes",
        "20",
        "--out",
        run.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    refused(
        &[
            "sweep",
            "--preset",
            "cartpole_epsilon",
            "--seeds",
            "1",
            "--episodes",
            "5",
            "--headless",
            "--out",
            run.to_str().unwrap(),
        ],
        &["is not empty"],
    );
    let sweep = dir.join("sweep");
    let out = rltui(&[
        "sweep",
        "--preset",
        "cartpole_epsilon",
        "--seeds",
        "1",
        "--episodes",
        "5",
        "--headless",
        "--out",
        sweep.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    refused(
        &[
            "--preset",
            "taxi_q",
            "--headless",
            "--out",
            sweep.to_str().unwrap(),
        ],
        &["is not empty"],
    );

    // A resume does not write through a link planted in the folder.
    let victim = dir.join("victim.txt");
    std::fs::write(&victim, b"precious").unwrap();
    std::fs::remove_file(run.join("events.csv")).unwrap();
    symlink(&victim, run.join("events.csv")).unwrap();
    refused(
        &[
            "--resume",
            run.to_str().unwrap(),
            "--headless",
            "--episodes",
            "40",
        ],
        &["is not a plain file"],
    );
    assert_eq!(std::fs::read(&victim).unwrap(), b"precious");
}

/// A --set holding a line break is refused (what followed it was dropped, silently).
#[test]
fn a_set_with_a_line_break_is_refused() {
    refused(
        &[
            "--preset",
            "taxi_q",
            "--headless",
            "--set",
            "agent.alpha=0.2\nagent.gamma=0.5",
        ],
        &["holds a line break", "give each key its own --set"],
    );
}

/// `discretize.step` (and `low`, `high`) take one value for every dimension, as the README
/// says; a value that is no number is refused with an example that is a valid step.
#[test]
fn one_discretize_step_stands_for_every_dimension() {
    let dir = temp_dir("one_step");
    let out = rltui(&[
        "--preset",
        "mountaincar_q_round",
        "--headless",
        "--episodes",
        "10",
        "--set",
        "discretize.step=0.1",
        "--out",
        dir.join("run").to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let config = std::fs::read_to_string(dir.join("run/config.toml")).unwrap();
    assert!(config.contains("step = [0.1]"), "{config}");
    refused(
        &[
            "--preset",
            "mountaincar_q_round",
            "--headless",
            "--set",
            "discretize.step=\"x\"",
        ],
        &[
            "a number for every dimension or a list of one per dimension",
            "[0.1, 0.01]",
        ],
    );
}

/// A checkpoint edited so that its parts disagree is refused as strictly as a config or a
/// table: a key written twice, a generator that cannot have been seeded, values outside
/// their ranges, counters that contradict each other or the rows on disk. Nothing in the
/// folder changes.
#[test]
fn a_checkpoint_edited_to_disagree_with_itself_is_refused() {
    let dir = temp_dir("bad-resume-edited").join("run");
    common::trained_run(&dir, "frozenlake_q", 300, &[]);
    let path = dir.join("checkpoint.json");
    let good = std::fs::read_to_string(&path).unwrap();
    let value: serde_json::Value = serde_json::from_str(&good).unwrap();
    let edit = |f: &dyn Fn(&mut serde_json::Value)| {
        let mut v = value.clone();
        f(&mut v);
        serde_json::to_string(&v).unwrap()
    };
    let metrics = std::fs::read(dir.join("metrics.csv")).unwrap();
    let cases: Vec<(String, &str)> = vec![
        (
            // The last `episodes` is what serde_json would believe.
            good.trim_end().strip_suffix('}').unwrap().to_string() + ",\"episodes\":6}",
            "`episodes` is written twice",
        ),
        (
            edit(&|v| v["rng"]["s"] = serde_json::json!([0, 0, 0, 0])),
            "`rng` state is all zeros",
        ),
        (
            edit(&|v| v["env_rng"]["s"] = serde_json::json!([0, 0, 0, 0])),
            "`env_rng` state",
        ),
        (
            edit(&|v| v["epsilon"]["current"] = 5.into()),
            "`epsilon.current` is 5",
        ),
        (
            edit(&|v| v["epsilon"]["spec"]["start"] = 3.into()),
            "`epsilon.start` is 3",
        ),
        (
            edit(&|v| v["alpha"]["spec"]["value"] = 0.into()),
            "`alpha` is 0",
        ),
        (edit(&|v| v["agent"]["gamma"] = 7.into()), "`gamma` is 7"),
        (edit(&|v| v["steps"] = 1.into()), "`steps` (1) is fewer"),
        (
            edit(&|v| v["row_chunk"]["episodes"] = 301.into()),
            "more than the 300 trained",
        ),
        (
            edit(&|v| v["episodes"] = 250.into()),
            "last row is episode 300",
        ),
    ];
    for (bad, needle) in cases {
        std::fs::write(&path, &bad).unwrap();
        let out = rltui(&[
            "--resume",
            dir.to_str().unwrap(),
            "--headless",
            "--episodes",
            "600",
        ]);
        let err = stderr(&out);
        assert_eq!(out.status.code(), Some(2), "{needle}: {err}");
        assert!(err.contains(needle), "{needle}: {err}");
        assert!(err.contains("not a valid checkpoint"), "{err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{err}");
        assert_eq!(
            std::fs::read(dir.join("metrics.csv")).unwrap(),
            metrics,
            "{needle}"
        );
    }
    // The file as it was resumes.
    std::fs::write(&path, &good).unwrap();
    let out = rltui(&[
        "--resume",
        dir.to_str().unwrap(),
        "--headless",
        "--episodes",
        "600",
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
}

/// A resume goes on with the run's own settings and writes them back to `config.toml`, so an
/// edit made there since would be undone without a word: it is refused, naming the key.
#[test]
fn a_resume_refuses_a_config_toml_edited_since_the_checkpoint() {
    let dir = temp_dir("bad-resume-config").join("run");
    let d = dir.to_str().unwrap();
    common::trained_run(&dir, "frozenlake_q", 300, &[]);
    let path = dir.join("config.toml");
    let good = std::fs::read_to_string(&path).unwrap();
    assert!(good.contains("gamma = 0.99"), "{good}");
    std::fs::write(&path, good.replace("gamma = 0.99", "gamma = 0.5")).unwrap();
    let metrics = std::fs::read(dir.join("metrics.csv")).unwrap();
    let out = rltui(&["--resume", d, "--headless", "--episodes", "600"]);
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(
        err.contains("was edited after the checkpoint (agent.gamma)"),
        "{err}"
    );
    assert!(err.contains("--config"), "{err}");
    assert_eq!(std::fs::read(dir.join("metrics.csv")).unwrap(), metrics);
    assert!(
        std::fs::read_to_string(&path)
            .unwrap()
            .contains("gamma = 0.5"),
        "the edit stays"
    );
    // A comment or a reformatting is no edit.
    std::fs::write(&path, format!("# my notes\n{good}")).unwrap();
    let out = rltui(&["--resume", d, "--headless", "--episodes", "600"]);
    assert!(out.status.success(), "{}", stderr(&out));
}

/// Settings each within its bounds whose product takes the machine (a table of 96 million
/// states, 100 million RBF features, a DQN at every maximum, a window of a billion returns)
/// are refused before anything starts, with the estimate and the key that raises the limit.
#[test]
fn runs_whose_sizes_add_up_past_the_limits_are_refused_before_they_start() {
    let gammas = format!("features.gammas=[{}]", vec!["1.0"; 1000].join(","));
    let dir = temp_dir("bad-footprint").join("run");
    let out = dir.to_str().unwrap();
    for (preset, sets, part) in [
        (
            "cartpole_q",
            vec!["discretize.bins=99"],
            "the Q-table (96059601 states x 2 actions)",
        ),
        (
            "mountaincar_q",
            vec!["discretize.bins=[10000,10000]"],
            "100000000 states x 3 actions",
        ),
        (
            "acrobot_rbf_q",
            vec![gammas.as_str(), "features.components=100000"],
            "100000000 RBF features",
        ),
        (
            "cartpole_dqn",
            vec![
                "dqn.hidden=[4096,4096,4096,4096,4096,4096,4096,4096]",
                "dqn.batch=65536",
                "dqn.replay=10000000",
            ],
            "the network (117497858 weights)",
        ),
        (
            "taxi_q",
            vec!["train.stop_window=10000000000", "train.episodes=1000000000"],
            "the stop window (1000000000 returns)",
        ),
        (
            "taxi_q",
            vec!["limits.memory_gib=0.00001"],
            "`limits.memory_gib` = 0.00001",
        ),
        ("taxi_q", vec!["limits.files_gib=0.00001"], "in saved files"),
    ] {
        let mut args = vec!["--headless", "--preset", preset, "--out", out];
        for s in &sets {
            args.extend(["--set", s]);
        }
        common::refused(
            &args,
            &[
                "would take up to about",
                part,
                "raise the limit with --set limits.",
            ],
        );
        assert!(!dir.exists(), "{preset} {sets:?}: a folder was made");
    }
    common::refused(
        &[
            "--headless",
            "--preset",
            "taxi_q",
            "--set",
            "limits.memory_gib=-1",
        ],
        &["`limits.memory_gib` is -1"],
    );
}

/// Issue 42, item 15: `--episodes -5` got clap's "unexpected argument '-5'".
#[test]
fn a_negative_episode_count_says_what_is_wanted() {
    for args in [
        vec!["--preset", "taxi_q", "--episodes", "-5", "--headless"],
        vec![
            "train",
            "--preset",
            "taxi_q",
            "--episodes",
            "-5",
            "--headless",
        ],
    ] {
        let out = common::rltui(&args);
        let err = common::stderr(&out);
        assert_eq!(out.status.code(), Some(2), "{err}");
        assert!(
            err.contains("`-5` is not a number of episodes") && err.contains("above 0"),
            "{err}"
        );
    }
}
