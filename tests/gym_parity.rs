//! Replays every Gymnasium fixture bit for bit: trajectories (`*.traj.jsonl`) step by step and
//! transition tables (`*.P.json`) entry by entry. The folders are the repository's
//! `tests/fixtures/gymnasium` (recorded from the real Gymnasium 1.4.0; `scripts/
//! gymnasium_fixtures.py` makes them again) and `tests/fixtures/maze`, plus any listed in
//! `$RLTUI_FIXTURES` (separated by `:`), each searched recursively. A fixture for an env id or
//! kwargs rltui does not know is a failure, never a skip.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use rltui::env::{Env, EnvState, Kwargs, make};
use serde_json::Value;

#[derive(Default)]
struct Counts {
    trajectories: usize,
    steps: usize,
    tables: usize,
    entries: usize,
}

/// The repository's fixtures, and the folders `$RLTUI_FIXTURES` adds to them.
fn fixture_dirs() -> Vec<PathBuf> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures");
    let mut dirs = vec![root.join("gymnasium"), root.join("maze")];
    if let Some(extra) = std::env::var_os("RLTUI_FIXTURES") {
        dirs.extend(std::env::split_paths(&extra).filter(|p| !p.as_os_str().is_empty()));
    }
    dirs
}

fn collect(dir: &Path, out: &mut Vec<PathBuf>) {
    let entries = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("cannot read fixture folder {}: {e}", dir.display()));
    for entry in entries {
        let path = entry.unwrap().path();
        if path.is_dir() {
            collect(&path, out);
        } else {
            let name = path.file_name().unwrap().to_string_lossy();
            if name.ends_with(".traj.jsonl") || name.ends_with(".P.json") {
                out.push(path);
            }
        }
    }
}

fn kwargs_of(v: &Value) -> Kwargs {
    v.get("kwargs")
        .and_then(Value::as_object)
        .cloned()
        .unwrap_or_default()
}

fn make_env(v: &Value) -> Result<Box<dyn Env>, String> {
    let id = v["env"].as_str().ok_or("fixture without `env`")?;
    let env = make(id, &kwargs_of(v)).map_err(|e| e.to_string())?;
    if let Some(limit) = v.get("max_episode_steps") {
        let expected = limit.as_u64().map(|n| n as u32);
        if env.spec().max_episode_steps != expected {
            return Err(format!(
                "{id}: max_episode_steps {:?}, fixture says {expected:?}",
                env.spec().max_episode_steps
            ));
        }
    }
    Ok(env)
}

fn state_of(v: &Value) -> EnvState {
    match v {
        Value::Array(xs) => EnvState::Continuous(xs.iter().map(|x| x.as_f64().unwrap()).collect()),
        other => EnvState::Discrete(other.as_u64().unwrap() as usize),
    }
}

/// Compares an observation as f32 bit patterns (continuous) or as an index (tabular).
fn obs_matches(got: &rltui::env::Obs, want: &Value) -> bool {
    match want {
        Value::Array(xs) => got.as_box().is_some_and(|o| {
            o.len() == xs.len()
                && o.iter()
                    .zip(xs)
                    .all(|(g, w)| g.to_bits() == (w.as_f64().unwrap() as f32).to_bits())
        }),
        other => got.as_discrete() == other.as_u64().map(|n| n as usize),
    }
}

fn state_matches(got: &EnvState, want: &Value) -> bool {
    match (got, state_of(want)) {
        (EnvState::Continuous(g), EnvState::Continuous(w)) => {
            g.len() == w.len() && g.iter().zip(&w).all(|(a, b)| a.to_bits() == b.to_bits())
        }
        (a, b) => *a == b,
    }
}

fn mask_matches(got: Option<Vec<bool>>, want: &Value) -> bool {
    let want: Vec<bool> = want
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_u64() == Some(1))
        .collect();
    got == Some(want)
}

/// A Blackjack observation `[player_sum, dealer_card, usable_ace]` against the state index,
/// read through the env's own state layout.
fn triple_matches(env: &dyn Env, got: &rltui::env::Obs, want: &Value) -> bool {
    let want: Vec<usize> = want
        .as_array()
        .map(|xs| {
            xs.iter()
                .filter_map(|x| x.as_u64())
                .map(|x| x as usize)
                .collect()
        })
        .unwrap_or_default();
    got.as_discrete()
        .is_some_and(|s| env.spec().states.coords(s) == want)
}

/// A card game's episode (`cards` in the order drawn): dealt from that deck as a reset deals,
/// then every step; at the end both hands are the fixture's and every card was drawn.
fn replay_cards(v: &Value, mut env: Box<dyn Env>, id: &str) -> Result<usize, String> {
    let cards: Vec<f64> = v["cards"]
        .as_array()
        .ok_or("no cards")?
        .iter()
        .filter_map(|c| c.as_f64())
        .collect();
    let mut script = vec![0.0, 0.0];
    script.extend(&cards);
    let start = env
        .set_state(&EnvState::Continuous(script))
        .map_err(|e| format!("{id}: {e}"))?;
    if !triple_matches(env.as_ref(), &start, &v["start_obs"]) {
        return Err(format!("{id}: start_obs {start:?} != {}", v["start_obs"]));
    }
    let steps = v["steps"].as_array().ok_or("no steps")?;
    for (k, s) in steps.iter().enumerate() {
        let action = s["action"].as_u64().unwrap() as usize;
        let got = env.step(action);
        let mut diff = String::new();
        if !triple_matches(env.as_ref(), &got.obs, &s["obs"]) {
            write!(diff, " obs {:?} != {};", got.obs, s["obs"]).unwrap();
        }
        if got.reward.to_bits() != s["reward"].as_f64().unwrap().to_bits() {
            write!(diff, " reward {} != {};", got.reward, s["reward"]).unwrap();
        }
        if got.terminated != s["terminated"].as_bool().unwrap()
            || got.truncated != s["truncated"].as_bool().unwrap()
        {
            write!(diff, " flags {} {};", got.terminated, got.truncated).unwrap();
        }
        if !diff.is_empty() {
            return Err(format!("{id}: step {k} (action {action}):{diff}"));
        }
    }
    let hand = |key: &str| -> Vec<f64> {
        v[key]
            .as_array()
            .map(|xs| xs.iter().filter_map(|x| x.as_f64()).collect())
            .unwrap_or_default()
    };
    let mut want = hand("player");
    want.push(0.0);
    want.extend(hand("dealer"));
    want.push(0.0);
    if env.state() != EnvState::Continuous(want.clone()) {
        return Err(format!(
            "{id}: hands {:?} != {want:?} (player, 0, dealer, 0)",
            env.state()
        ));
    }
    Ok(steps.len())
}

fn replay_trajectory(line: &str, counts: &mut BTreeMap<String, Counts>) -> Result<(), String> {
    let v: Value = serde_json::from_str(line).map_err(|e| format!("bad JSON: {e}"))?;
    let id = v["id"].as_str().unwrap_or("?").to_string();
    let mut env = make_env(&v).map_err(|e| format!("{id}: {e}"))?;
    if v.get("cards").is_some() {
        let env_id = env.spec().id.clone();
        let n = replay_cards(&v, env, &id)?;
        let c = counts.entry(env_id).or_default();
        c.trajectories += 1;
        c.steps += n;
        return Ok(());
    }
    let start = env
        .set_state(&state_of(&v["start_state"]))
        .map_err(|e| format!("{id}: {e}"))?;
    if !obs_matches(&start, &v["start_obs"]) {
        return Err(format!("{id}: start_obs {start:?} != {}", v["start_obs"]));
    }
    if let Some(mask) = v.get("start_action_mask")
        && !mask_matches(env.action_mask(), mask)
    {
        return Err(format!("{id}: start action mask differs"));
    }
    let steps = v["steps"].as_array().ok_or("no steps")?;
    for (k, s) in steps.iter().enumerate() {
        let action = s["action"].as_u64().unwrap() as usize;
        let got = env.step(action);
        let state = env.state();
        let mut diff = String::new();
        if !obs_matches(&got.obs, &s["obs"]) {
            write!(diff, " obs {:?} != {};", got.obs, s["obs"]).unwrap();
        }
        if !state_matches(&state, &s["state"]) {
            write!(diff, " state {state:?} != {};", s["state"]).unwrap();
        }
        if got.reward.to_bits() != s["reward"].as_f64().unwrap().to_bits() {
            write!(diff, " reward {} != {};", got.reward, s["reward"]).unwrap();
        }
        if got.terminated != s["terminated"].as_bool().unwrap() {
            write!(diff, " terminated {};", got.terminated).unwrap();
        }
        if got.truncated != s["truncated"].as_bool().unwrap() {
            write!(diff, " truncated {};", got.truncated).unwrap();
        }
        if let Some(mask) = s.get("action_mask")
            && !mask_matches(env.action_mask(), mask)
        {
            write!(diff, " action mask {:?} != {mask};", env.action_mask()).unwrap();
        }
        if !diff.is_empty() {
            return Err(format!("{id}: step {k} (action {action}):{diff}"));
        }
    }
    let c = counts.entry(env.spec().id.clone()).or_default();
    c.trajectories += 1;
    c.steps += steps.len();
    Ok(())
}

fn check_table(text: &str, counts: &mut BTreeMap<String, Counts>) -> Result<(), String> {
    let v: Value = serde_json::from_str(text).map_err(|e| format!("bad JSON: {e}"))?;
    let env = make_env(&v)?;
    let id = env.spec().id.clone();
    let model = env.model().ok_or(format!("{id}: no transition model"))?;
    let (ns, na) = (
        v["n_states"].as_u64().unwrap() as usize,
        v["n_actions"].as_u64().unwrap() as usize,
    );
    if (model.n_states(), model.n_actions()) != (ns, na) {
        return Err(format!(
            "{id}: shape {}x{}, fixture {ns}x{na}",
            model.n_states(),
            model.n_actions()
        ));
    }
    if let Some(names) = v.get("actions") {
        let names: Vec<&str> = names
            .as_array()
            .unwrap()
            .iter()
            .map(|n| n.as_str().unwrap())
            .collect();
        if env.spec().action_names != names {
            return Err(format!(
                "{id}: action names {:?} != {names:?}",
                env.spec().action_names
            ));
        }
    }
    let initial = v["initial_state_distrib"].as_array().unwrap();
    for (s, (g, w)) in model.initial().iter().zip(initial).enumerate() {
        if g.to_bits() != w.as_f64().unwrap().to_bits() {
            return Err(format!("{id}: initial_state_distrib[{s}] {g} != {w}"));
        }
    }
    let mut entries = 0;
    for (s, per_state) in v["P"].as_array().unwrap().iter().enumerate() {
        for (a, outs) in per_state.as_array().unwrap().iter().enumerate() {
            let outs = outs.as_array().unwrap();
            let got = model.outcomes(s, a);
            if got.len() != outs.len() {
                return Err(format!(
                    "{id}: P[{s}][{a}] has {} outcomes, fixture {}",
                    got.len(),
                    outs.len()
                ));
            }
            for (i, (g, w)) in got.iter().zip(outs).enumerate() {
                let w = w.as_array().unwrap();
                let same = g.prob.to_bits() == w[0].as_f64().unwrap().to_bits()
                    && Some(g.next as u64) == w[1].as_u64()
                    && g.reward.to_bits() == w[2].as_f64().unwrap().to_bits()
                    && Some(g.terminated) == w[3].as_bool();
                if !same {
                    return Err(format!("{id}: P[{s}][{a}][{i}] = {g:?}, fixture {w:?}"));
                }
                entries += 1;
            }
        }
    }
    let c = counts.entry(id).or_default();
    c.tables += 1;
    c.entries += entries;
    Ok(())
}

#[test]
fn every_fixture_replays_bit_for_bit() {
    let dirs = fixture_dirs();
    let mut files = Vec::new();
    for dir in &dirs {
        collect(dir, &mut files);
    }
    files.sort();
    files.dedup();
    assert!(!files.is_empty(), "no fixtures under {dirs:?}");

    let mut counts = BTreeMap::new();
    let mut failures = Vec::new();
    for path in &files {
        let text = std::fs::read_to_string(path).unwrap();
        let name = path.file_name().unwrap().to_string_lossy().to_string();
        if name.ends_with(".traj.jsonl") {
            for (n, line) in text
                .lines()
                .enumerate()
                .filter(|(_, l)| !l.trim().is_empty())
            {
                if let Err(e) = replay_trajectory(line, &mut counts) {
                    failures.push(format!("{name}:{}: {e}", n + 1));
                }
            }
        } else if let Err(e) = check_table(&text, &mut counts) {
            failures.push(format!("{name}: {e}"));
        }
    }

    println!("fixtures under {dirs:?} ({} files):", files.len());
    println!(
        "{:<26} {:>12} {:>8} {:>7} {:>9}",
        "env", "trajectories", "steps", "tables", "entries"
    );
    let mut total = Counts::default();
    for (id, c) in &counts {
        println!(
            "{id:<26} {:>12} {:>8} {:>7} {:>9}",
            c.trajectories, c.steps, c.tables, c.entries
        );
        total.trajectories += c.trajectories;
        total.steps += c.steps;
        total.tables += c.tables;
        total.entries += c.entries;
    }
    println!(
        "{:<26} {:>12} {:>8} {:>7} {:>9}",
        "total", total.trajectories, total.steps, total.tables, total.entries
    );
    assert!(
        failures.is_empty(),
        "{} fixture(s) differ:\n{}",
        failures.len(),
        failures.join("\n")
    );
}

/// Value iteration on the Maze's own model at gamma 0.9 pins the course's V*(0) = 0.52919.
#[test]
fn maze_optimal_value_of_the_start_state() {
    let env = make("Maze", &Kwargs::new()).unwrap();
    let m = env.model().unwrap();
    let mut v = vec![0.0f64; m.n_states()];
    loop {
        let mut delta = 0.0f64;
        for s in 0..m.n_states() {
            let best = (0..m.n_actions())
                .map(|a| {
                    m.outcomes(s, a)
                        .iter()
                        .map(|o| {
                            let future = if o.terminated { 0.0 } else { 0.9 * v[o.next] };
                            o.prob * (o.reward + future)
                        })
                        .sum::<f64>()
                })
                .fold(f64::MIN, f64::max);
            delta = delta.max((best - v[s]).abs());
            v[s] = best;
        }
        if delta < 1e-12 {
            break;
        }
    }
    println!("Maze V*(0) = {:.6}", v[0]);
    assert!((v[0] - 0.52919).abs() < 1e-5, "V*(0) = {}", v[0]);
}
