//! Loading: a preset, a file or text, with `--set` overrides and the command line's flags.

use super::*;

/// Where a config comes from, for messages.
pub enum Source<'a> {
    Preset(&'a str),
    File(&'a Path),
    /// TOML text already in memory, named `origin` in errors (what the fuzzer feeds).
    Text {
        text: &'a str,
        origin: &'a str,
    },
}

/// Parses TOML text, turning a syntax error into one line with line and column.
pub fn parse_toml(text: &str, origin: &str) -> Result<toml::Table, ConfigError> {
    toml::from_str::<toml::Table>(text).map_err(|e| {
        let (line, col) = e.span().map(|s| line_col(text, s.start)).unwrap_or((1, 1));
        let msg = e.message().lines().next().unwrap_or("invalid TOML").trim();
        ConfigError::Syntax {
            origin: origin.to_string(),
            line,
            col,
            message: msg.to_string(),
        }
    })
}

pub(super) fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, col)
}

/// Parses a `--set` value as TOML (`0.2`, `true`, `[20, 20]`, `"x"`), or as a bare string.
pub(super) fn parse_set_value(raw: &str) -> Value {
    toml::from_str::<toml::Table>(&format!("v = {raw}"))
        .ok()
        .and_then(|mut t| t.remove("v"))
        .unwrap_or_else(|| Value::String(raw.to_string()))
}

/// Applies `key=value` with a dotted key, creating sections as needed.
pub fn apply_set(doc: &mut toml::Table, assignment: &str) -> Result<(), ConfigError> {
    let Some((key, raw)) = assignment.split_once('=') else {
        return err(format!(
            "--set `{assignment}` needs the form key=value, for example --set agent.alpha=0.2"
        ));
    };
    let key = key.trim();
    // One key a --set: what followed a line break was dropped once, silently.
    if assignment.contains(['\n', '\r']) {
        return err(format!(
            "--set `{}` holds a line break; give each key its own --set, for example --set \
             agent.alpha=0.2 --set agent.gamma=0.5",
            assignment.escape_debug()
        ));
    }
    // Digits past what TOML's integers hold would be taken as a string, and refused as one.
    let digits = raw.trim().trim_start_matches(['-', '+']);
    if !digits.is_empty()
        && digits.bytes().all(|b| b.is_ascii_digit())
        && raw.trim().parse::<i64>().is_err()
    {
        return err(format!(
            "`{key}` is {}, beyond the largest whole number a config holds ({}); give a \
             smaller number",
            raw.trim(),
            i64::MAX
        ));
    }
    let parts: Vec<&str> = key.split('.').collect();
    if parts.iter().any(|p| p.is_empty()) {
        return err(format!(
            "--set key `{key}` is not a dotted key such as agent.alpha"
        ));
    }
    let under_kwargs = key.starts_with("env.kwargs.");
    if !under_kwargs && leaf_type(key).is_none() {
        return Err(unknown_key(key));
    }
    let mut table = doc;
    for part in &parts[..parts.len() - 1] {
        let entry = table
            .entry(part.to_string())
            .or_insert_with(|| Value::Table(toml::Table::new()));
        // A number where a schedule table is being filled in becomes a table.
        if !entry.is_table() {
            *entry = Value::Table(toml::Table::new());
        }
        table = entry.as_table_mut().expect("just made a table");
    }
    let last = parts[parts.len() - 1].to_string();
    table.insert(last, parse_set_value(raw.trim()));
    Ok(())
}

/// The flags that shape a run, as the command line gives them.
#[derive(Clone, Debug, Default)]
pub struct Overrides {
    pub sets: Vec<String>,
    pub seed: Option<u64>,
    pub episodes: Option<u64>,
    pub out: Option<String>,
}

/// Loads a preset or a file, applies overrides, checks everything, and resolves defaults.
/// The most a config file may hold: the largest preset is a few kilobytes, and a file past
/// this (`/dev/zero`, a log given by mistake) is not read into memory.
pub const MAX_CONFIG_BYTES: u64 = 1 << 20;

/// A config file's text: a regular file (not a FIFO that would block, nor a device) of at most
/// [`MAX_CONFIG_BYTES`], refused in one line otherwise.
fn read_config_file(path: &std::path::Path) -> Result<String, ConfigError> {
    use std::io::Read;
    let cannot = |e: String| {
        ConfigError::Source(format!(
            "cannot read config file {}: {e}; check the path",
            path.display()
        ))
    };
    let meta = std::fs::metadata(path).map_err(|e| cannot(e.to_string()))?;
    if !meta.is_file() {
        return Err(ConfigError::Source(format!(
            "config file {} is not a regular file (a folder, a device or a pipe); give a .toml file",
            path.display()
        )));
    }
    let mut text = String::new();
    std::fs::File::open(path)
        .and_then(|f| f.take(MAX_CONFIG_BYTES + 1).read_to_string(&mut text))
        .map_err(|e| cannot(e.to_string()))?;
    if text.len() as u64 > MAX_CONFIG_BYTES {
        return Err(ConfigError::Source(format!(
            "config file {} is over {} KiB, larger than any config; give the run's .toml file",
            path.display(),
            MAX_CONFIG_BYTES >> 10
        )));
    }
    Ok(text)
}

pub fn load(source: Source, overrides: &Overrides) -> Result<RunConfig, ConfigError> {
    let (mut doc, preset) = match source {
        Source::Preset(name) => {
            let text = crate::presets::find(name).ok_or_else(|| {
                if crate::presets::find_sweep(name).is_some() {
                    return ConfigError::Source(format!(
                        "`{name}` is a sweep preset; run it with `rltui sweep --preset {name}`"
                    ));
                }
                let names = crate::presets::names();
                let hint = closest(name, &names)
                    .map(|c| format!(" (did you mean `{c}`?)"))
                    .unwrap_or_default();
                ConfigError::Source(format!(
                    "unknown preset `{name}`{hint}; known presets: {} (list them with `rltui presets`)",
                    names.join(", ")
                ))
            })?;
            (
                parse_toml(text, &format!("preset {name}"))?,
                Some(name.to_string()),
            )
        }
        Source::File(path) => {
            let text = read_config_file(path)?;
            (parse_toml(&text, &path.display().to_string())?, None)
        }
        Source::Text { text, origin } => (parse_toml(text, origin)?, None),
    };
    check_table("", &mut doc)?;
    // A budget given on the command line replaces the file's, whichever kind each is: a
    // preset trained on episodes runs on steps with `--set train.steps=N`, and the reverse.
    let given = |key: &str| {
        overrides
            .sets
            .iter()
            .any(|s| s.split_once('=').is_some_and(|(k, _)| k.trim() == key))
    };
    let cli_episodes = overrides.episodes.is_some() || given("train.episodes");
    let cli_steps = given("train.steps");
    if cli_episodes != cli_steps
        && let Some(Value::Table(train)) = doc.get_mut("train")
    {
        train.remove(if cli_episodes { "steps" } else { "episodes" });
    }
    for s in &overrides.sets {
        apply_set(&mut doc, s)?;
    }
    // A config holds whole numbers as TOML's 64-bit signed integers: a flag's value past
    // that is said to be too large, never wrapped into a negative one.
    let whole = |flag: &str, n: u64| -> Result<Value, ConfigError> {
        i64::try_from(n).map(Value::Integer).or_else(|_| {
            err(format!(
                "{flag} {n} is too large; the largest a run takes is {}",
                i64::MAX
            ))
        })
    };
    if let Some(seed) = overrides.seed {
        doc_set(&mut doc, "train", "seed", whole("--seed", seed)?);
    }
    if let Some(episodes) = overrides.episodes {
        doc_set(
            &mut doc,
            "train",
            "episodes",
            whole("--episodes", episodes)?,
        );
    }
    if let Some(out) = &overrides.out {
        doc_set(&mut doc, "output", "dir", Value::String(out.clone()));
    }
    check_table("", &mut doc)?;
    for section in ["env", "agent"] {
        if !doc.contains_key(section) {
            return err(format!("the config has no [{section}] section; add one"));
        }
    }
    if doc.get("env").and_then(|e| e.get("id")).is_none() {
        return err("the config needs `env.id`, for example id = \"MountainCar-v0\"");
    }
    if doc.get("agent").and_then(|e| e.get("kind")).is_none() {
        return err(format!(
            "the config needs `agent.kind`: one of {}",
            AGENT_KINDS.join(", ")
        ));
    }
    let mut config: RunConfig = Value::Table(doc)
        .try_into()
        .map_err(|e: toml::de::Error| ConfigError::Invalid(e.message().replace('\n', " ")))?;
    if preset.is_some() {
        config.preset = preset;
    }
    config.train.changes.sort_by_key(|c| c.episode);
    config.validate()?;
    // What the settings add up to, before anything is made of them.
    let env = config.make_env()?;
    footprint::check(&config, env.spec())?;
    Ok(config)
}

pub(super) fn doc_set(doc: &mut toml::Table, section: &str, key: &str, value: Value) {
    let entry = doc
        .entry(section.to_string())
        .or_insert_with(|| Value::Table(toml::Table::new()));
    if let Some(t) = entry.as_table_mut() {
        t.insert(key.to_string(), value);
    }
}
