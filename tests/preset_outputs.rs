//! Every preset, at a small budget, writes exactly the files it wrote when
//! `tests/fixtures/preset_outputs.json` was made: metrics, events and evaluations (without
//! their wall-clock column), the table or model, the summary and the checkpoint (without
//! their times and paths), compared by hash. A change to the engine that changes what any run
//! learns fails here, naming the preset and the file.
//!
//! `RLTUI_BLESS=1 cargo test --test preset_outputs` writes the hashes again, for a change
//! that means to change results (say why in its commit).
//!
//! The model agents' networks multiply matrices with kernels chosen for the CPU (FMA or
//! not), which round differently: their hashes are compared only on a CPU with the features
//! the hashes were made on, and the test says when it skips them.

mod common;

use std::collections::BTreeMap;
use std::path::Path;

use serde_json::Value;

const GOLDEN: &str = "tests/fixtures/preset_outputs.json";

/// The budget of each preset's run here: small, but past warm-ups and first evaluations.
fn budget(preset: &str) -> &'static str {
    match preset {
        p if p.contains("dqn") => "40",
        p if p.contains("rbf") || p.contains("reinforce") => "20",
        p if p.starts_with("maze") => "200",
        _ => "300",
    }
}

/// FNV-1a, 64 bits: stable across Rust releases, unlike the standard library's hasher.
fn fnv(bytes: &[u8]) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in bytes {
        h ^= u64::from(*b);
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    format!("{h:016x}")
}

/// CSV rows without their `wall_s` column.
fn without_wall(text: &str) -> String {
    common::without_wall(text).join("\n")
}

fn drop_keys(v: &mut Value, keys: &[&str]) {
    if let Value::Object(m) = v {
        for k in keys {
            m.remove(*k);
        }
    }
}

/// The file as compared: times, rates and paths taken out.
fn normalized(name: &str, bytes: &[u8]) -> Vec<u8> {
    let text = || String::from_utf8_lossy(bytes).to_string();
    match name {
        "metrics.csv" | "events.csv" | "eval.csv" => without_wall(&text()).into_bytes(),
        "config.toml" => text()
            .lines()
            .filter(|l| !l.starts_with("dir = "))
            .collect::<Vec<_>>()
            .join("\n")
            .into_bytes(),
        "summary.json" | "checkpoint.json" => {
            let mut v: Value = serde_json::from_slice(bytes).unwrap();
            drop_keys(
                &mut v,
                &[
                    "wall_s",
                    "steps_per_s",
                    "eval_wall_s",
                    "run_dir",
                    "train_s",
                    "files",
                    "rltui_version",
                ],
            );
            if let Some(p) = v.get_mut("planning") {
                drop_keys(p, &["wall_s"]);
            }
            if let Some(Value::Object(out)) = v.pointer_mut("/config/output") {
                out.remove("dir");
            }
            serde_json::to_vec(&v).unwrap()
        }
        _ => bytes.to_vec(),
    }
}

fn cpu() -> String {
    #[cfg(target_arch = "x86_64")]
    {
        let mut f = vec![];
        if std::arch::is_x86_feature_detected!("fma") {
            f.push("fma");
        }
        if std::arch::is_x86_feature_detected!("avx2") {
            f.push("avx2");
        }
        format!("x86_64 {}", f.join(" "))
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        std::env::consts::ARCH.to_string()
    }
}

/// The presets `rltui bench --train` times against their floors, also kept at their whole
/// budgets and seed 0, exactly the runs the benchmark times: a faster training loop must
/// still learn every bit of them.
const BENCHED: &[(&str, u64)] = &[
    ("cartpole_q", 2000),
    ("mountaincar_q", 6000),
    ("taxi_q", 100_000),
];

fn outputs(preset: &str, root: &Path) -> BTreeMap<String, String> {
    outputs_of(
        preset,
        &root.join(preset),
        budget(preset).parse().unwrap(),
        "1",
    )
}

fn outputs_of(preset: &str, run: &Path, episodes: u64, seed: &str) -> BTreeMap<String, String> {
    common::trained_run(run, preset, episodes, &["--seed", seed]);
    let mut files = BTreeMap::new();
    for e in std::fs::read_dir(run).unwrap() {
        let e = e.unwrap();
        let name = e.file_name().to_string_lossy().to_string();
        if name.starts_with('.') {
            continue;
        }
        let bytes = std::fs::read(e.path()).unwrap();
        files.insert(name.clone(), fnv(&normalized(&name, &bytes)));
    }
    files
}

#[test]
fn every_preset_writes_what_it_wrote_before() {
    let root = common::temp_dir("preset-outputs");
    let presets: Vec<String> = common::stdout(&common::rltui(&["presets"]))
        .lines()
        .filter_map(|l| l.split_whitespace().next().map(String::from))
        .filter(|p| {
            !p.contains("_alpha")
                && !p.contains("_epsilon")
                && !p.contains("_gamma")
                && !p.contains("_bins")
        })
        .collect();
    assert!(presets.len() >= 20, "{presets:?}");
    let mut now = BTreeMap::new();
    for p in &presets {
        now.insert(p.clone(), outputs(p, &root));
    }
    for &(p, episodes) in BENCHED {
        let run = root.join(format!("{p}-whole"));
        now.insert(
            format!("{p} ({episodes} episodes, seed 0)"),
            outputs_of(p, &run, episodes, "0"),
        );
    }
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(GOLDEN);
    if std::env::var_os("RLTUI_BLESS").is_some() {
        let doc = serde_json::json!({ "cpu": cpu(), "presets": now });
        std::fs::write(&path, serde_json::to_string_pretty(&doc).unwrap() + "\n").unwrap();
        eprintln!("wrote {}", path.display());
        return;
    }
    let golden: Value = serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    let same_cpu = golden["cpu"] == cpu();
    let model = |p: &str| p.contains("dqn") || p.contains("rbf") || p.contains("reinforce");
    let mut differ = Vec::new();
    for (preset, files) in &now {
        if model(preset) && !same_cpu {
            eprintln!(
                "{preset}: not compared (hashes made on `{}`, this is `{}`)",
                golden["cpu"],
                cpu()
            );
            continue;
        }
        let Some(want) = golden["presets"].get(preset) else {
            differ.push(format!("{preset}: no stored outputs (bless to add it)"));
            continue;
        };
        for (name, hash) in files {
            if want.get(name).and_then(Value::as_str) != Some(hash.as_str()) {
                differ.push(format!("{preset}: {name} differs"));
            }
        }
        if let Some(w) = want.as_object() {
            for name in w.keys().filter(|n| !files.contains_key(*n)) {
                differ.push(format!("{preset}: {name} is no longer written"));
            }
        }
    }
    assert!(differ.is_empty(), "outputs changed:\n{}", differ.join("\n"));
}
