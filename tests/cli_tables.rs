//! Saved Q-tables through the real binary: `rltui export` between the three formats, `rltui
//! eval --load`, tables numpy wrote, and files that must be refused without touching disk.

mod common;

use std::path::Path;

use common::{export, rltui, stderr, stdout, temp_dir, trained_table};

fn eval_json(preset: &str, file: &Path) -> serde_json::Value {
    let out = rltui(&[
        "eval",
        "--preset",
        preset,
        "--load",
        file.to_str().unwrap(),
        "--json",
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    serde_json::from_str(stdout(&out).trim()).unwrap()
}

/// npy -> csv and json -> npy again: byte-identical, and every copy evaluates alike.
#[test]
fn every_format_round_trips_for_discretised_tabular_and_maze_tables() {
    for (preset, extra) in [
        ("mountaincar_q_round", &["--episodes", "300"][..]),
        ("cartpole_q", &["--episodes", "300"][..]),
        ("taxi_q", &["--episodes", "2000"][..]),
        ("maze_q", &["--set", "train.steps=3000"][..]),
    ] {
        let dir = temp_dir(&format!("tables-roundtrip-{preset}"));
        let npy = trained_table(&dir, preset, extra);
        let original = std::fs::read(&npy).unwrap();
        let want = eval_json(preset, &npy);
        for to in ["csv", "json"] {
            let converted = dir.join(format!("q.{to}"));
            let out = export(&npy, to, &converted, Some(preset));
            assert!(out.status.success(), "{preset} -> {to}: {}", stderr(&out));
            assert_eq!(eval_json(preset, &converted), want, "{preset} via {to}");
            // JSON carries its own metadata; CSV needs the preset to go back.
            let back = dir.join(format!("back-from-{to}.npy"));
            let preset_arg = (to == "csv").then_some(preset);
            let out = export(&converted, "npy", &back, preset_arg);
            assert!(
                out.status.success(),
                "{preset} {to} -> npy: {}",
                stderr(&out)
            );
            assert_eq!(std::fs::read(&back).unwrap(), original, "{preset} via {to}");
        }
    }
}

#[test]
fn the_maze_table_is_112_by_4_in_the_course_numbering() {
    let dir = temp_dir("tables-maze-layout");
    let npy = trained_table(&dir, "maze_vi", &[]);
    let csv = dir.join("q.csv");
    let out = export(&npy, "csv", &csv, Some("maze_vi"));
    assert!(out.status.success(), "{}", stderr(&out));
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next().unwrap(),
        "state,row,col,flags,q_up,q_down,q_left,q_right"
    );
    // State 8 x position + flags: position 2 is (3,0), so state 17 is (3,0) holding flag 1.
    let row17 = lines.nth(17).unwrap();
    assert!(row17.starts_with("17,3,0,1,"), "{row17}");
    assert_eq!(text.lines().count(), 1 + 112);
    let bytes = std::fs::read(&npy).unwrap();
    let header = String::from_utf8_lossy(&bytes[10..80]);
    assert!(header.contains("'shape': (112, 4)"), "{header}");
}

/// A table numpy saved (tests/fixtures/numpy/make.py) loads, float64 and float32 alike.
#[test]
fn tables_numpy_wrote_load_and_evaluate() {
    let fixtures = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/numpy");
    let dir = temp_dir("tables-from-numpy");
    let json = dir.join("frozen.json");
    let out = export(
        &fixtures.join("frozenlake_q.npy"),
        "json",
        &json,
        Some("frozenlake_q"),
    );
    assert!(out.status.success(), "{}", stderr(&out));
    let doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).expect("json table");
    let values: Vec<f64> = serde_json::from_value(doc["values"].clone()).unwrap();
    // make.py: arange(64) * 0.01, +10 on "down", +20 on "right" in states 0..2.
    for (i, v) in values.iter().enumerate() {
        let (s, a) = (i / 4, i % 4);
        let mut want = i as f64 * 0.01;
        if a == 1 {
            want += 10.0;
        }
        if a == 2 && s < 3 {
            want += 20.0;
        }
        assert_eq!(v.to_bits(), want.to_bits(), "state {s} action {a}");
    }
    assert_eq!(doc["shape"], serde_json::json!([16, 4]));
    let result = eval_json("frozenlake_q", &fixtures.join("frozenlake_q.npy"));
    assert_eq!(result["episodes"], 1000);

    let f32_table = fixtures.join("mountaincar_q_f32.npy");
    let result = eval_json("mountaincar_q_round", &f32_table);
    assert_eq!(result["episodes"], 200);
}

/// Where Python with numpy is at hand, `numpy.load` reads what rltui wrote.
#[test]
fn numpy_reads_rltuis_npy() {
    let python = std::env::var("RLTUI_PYTHON").unwrap_or_else(|_| "python3".to_string());
    let probe = std::process::Command::new(&python)
        .args(["-c", "import numpy"])
        .output();
    if !matches!(&probe, Ok(o) if o.status.success()) {
        println!("skipped: `{python}` cannot import numpy (set RLTUI_PYTHON to a Python that can)");
        return;
    }
    let dir = temp_dir("tables-numpy-reads");
    let npy = trained_table(&dir, "mountaincar_q", &["--episodes", "200"]);
    let json = dir.join("q.json");
    assert!(
        export(&npy, "json", &json, Some("mountaincar_q"))
            .status
            .success()
    );
    let script = "import json, sys, numpy as np\n\
                  a = np.load(sys.argv[1])\n\
                  t = json.load(open(sys.argv[2]))\n\
                  assert a.dtype == np.float64 and a.flags['C_CONTIGUOUS'], a.dtype\n\
                  assert list(a.shape) == t['shape'] == [20, 20, 3], a.shape\n\
                  assert a.ravel().tolist() == t['values']\n\
                  print('numpy read', a.shape)";
    let out = std::process::Command::new(&python)
        .args(["-c", script, npy.to_str().unwrap(), json.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    println!("{}", String::from_utf8_lossy(&out.stdout).trim());
}
