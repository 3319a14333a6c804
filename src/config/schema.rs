//! The schema every key is checked against before serde sees the document: an unknown key
//! gets the closest valid name, a wrong type names the key and what it wants.

use super::*;

pub(super) use crate::key_type::KeyType as Ty;

pub(super) const AGENT_KINDS: &[&str] = &AgentKind::NAMES;
pub(super) const SCHEDULE_KINDS: &[&str] =
    &["constant", "exponential", "linear", "window", "visits"];

/// Every key a config may hold, with its type.
pub(super) const SCHEMA: &[(&str, Ty)] = &[
    ("preset", Ty::Str),
    ("description", Ty::Str),
    ("env.id", Ty::Str),
    ("env.max_episode_steps", Ty::Int),
    ("env.kwargs", Ty::AnyTable),
    ("discretize.mode", Ty::Choice(&["bins", "edges", "round"])),
    ("discretize.bins", Ty::Counts),
    ("discretize.edges", Ty::Counts),
    ("discretize.low", Ty::Floats),
    ("discretize.high", Ty::Floats),
    ("discretize.step", Ty::Floats),
    ("agent.kind", Ty::Choice(AGENT_KINDS)),
    ("agent.alpha", Ty::Schedule),
    ("agent.gamma", Ty::Float),
    ("agent.epsilon", Ty::Schedule),
    ("agent.q_init", Ty::QInit),
    ("agent.theta", Ty::Float),
    ("agent.max_iterations", Ty::Int),
    ("features.gammas", Ty::FloatList),
    ("features.components", Ty::Counts),
    ("features.samples", Ty::Int),
    ("features.fit", Ty::Choice(&["space", "episodes"])),
    ("train.episodes", Ty::Int),
    ("train.steps", Ty::Int),
    ("train.seed", Ty::Int),
    ("train.stop_mean", Ty::Float),
    ("train.stop_eval", Ty::Float),
    ("train.stop_window", Ty::Int),
    ("train.changes", Ty::Changes),
    ("train.checkpoint_every", Ty::Int),
    ("eval.episodes", Ty::Int),
    ("eval.epsilon", Ty::Float),
    ("eval.seed", Ty::Int),
    ("eval.every", Ty::Int),
    ("eval.periodic_episodes", Ty::Int),
    ("eval.max_steps", Ty::Int),
    ("eval.max_episode_steps", Ty::Int),
    ("output.dir", Ty::Str),
    ("output.metrics_every", Ty::Int),
    ("output.tensorboard", Ty::Bool),
    ("tui.pace", Ty::Pace),
    ("limits.memory_gib", Ty::Float),
    ("limits.files_gib", Ty::Float),
];

/// The keys of a schedule table, with their types.
pub(super) const SCHEDULE_KEYS: &[(&str, Ty)] = &[
    ("kind", Ty::Choice(SCHEDULE_KINDS)),
    ("value", Ty::Float),
    ("start", Ty::Float),
    ("end", Ty::Float),
    ("decay", Ty::Float),
    ("min", Ty::Float),
    ("over", Ty::Int),
    ("unit", Ty::Choice(&["episodes", "steps"])),
    ("from", Ty::Int),
    ("to", Ty::Int),
    ("n0", Ty::Float),
    ("count", Ty::Choice(&["run", "episode"])),
];

/// Which schedule keys each kind takes (besides `kind`).
pub(super) fn schedule_fields(kind: &str) -> &'static [&'static str] {
    match kind {
        "constant" => &["value"],
        "exponential" => &["start", "decay", "min"],
        "linear" => &["start", "end", "over", "unit"],
        "window" => &["start", "end", "from", "to"],
        _ => &["n0", "min", "count"],
    }
}

/// The keys of the agents' own sections (`dqn.batch`, ...), from each agent's spec.
fn section_keys() -> impl Iterator<Item = (String, Ty)> {
    AgentKind::ALL
        .iter()
        .filter_map(|k| k.spec().section)
        .flat_map(|section| {
            section
                .keys
                .iter()
                .map(move |(key, ty)| (format!("{}.{key}", section.name), *ty))
        })
}

/// Every valid dotted key, for suggestions.
pub(super) fn all_keys() -> Vec<String> {
    let mut keys: Vec<String> = SCHEMA.iter().map(|(k, _)| k.to_string()).collect();
    keys.extend(section_keys().map(|(k, _)| k));
    for base in ["agent.alpha", "agent.epsilon"] {
        keys.extend(SCHEDULE_KEYS.iter().map(|(k, _)| format!("{base}.{k}")));
    }
    keys
}

pub(super) fn leaf_type(path: &str) -> Option<Ty> {
    if let Some((_, ty)) = SCHEMA.iter().find(|(k, _)| *k == path) {
        return Some(*ty);
    }
    if let Some((_, ty)) = section_keys().find(|(k, _)| k == path) {
        return Some(ty);
    }
    for base in ["agent.alpha.", "agent.epsilon."] {
        if let Some(rest) = path.strip_prefix(base) {
            return SCHEDULE_KEYS
                .iter()
                .find(|(k, _)| *k == rest)
                .map(|(_, t)| *t);
        }
    }
    None
}

pub(super) fn is_section(path: &str) -> bool {
    let prefix = format!("{path}.");
    SCHEMA.iter().any(|(k, _)| k.starts_with(&prefix))
        || section_keys().any(|(k, _)| k.starts_with(&prefix))
}

pub(super) fn unknown_key(path: &str) -> ConfigError {
    let keys = all_keys();
    let (parent, _) = path.rsplit_once('.').unwrap_or(("", path));
    // Suggest among the siblings first, then among every key.
    let siblings: Vec<&str> = keys
        .iter()
        .map(String::as_str)
        .filter(|k| k.rsplit_once('.').map_or("", |(p, _)| p) == parent)
        .collect();
    let all: Vec<&str> = keys.iter().map(String::as_str).collect();
    // A key given without its section (`alpha` for `agent.alpha`) is named whole first.
    let suffix = format!(".{path}");
    let sectioned: Vec<&str> = all
        .iter()
        .copied()
        .filter(|k| k.ends_with(&suffix))
        .collect();
    let hint = (!sectioned.is_empty())
        .then(|| sectioned.join("` or `"))
        .or_else(|| closest(path, &siblings).map(str::to_string))
        .or_else(|| closest(path, &all).map(str::to_string))
        .map(|c| format!(" (did you mean `{c}`?)"))
        .unwrap_or_else(|| {
            if siblings.is_empty() {
                String::new()
            } else {
                format!("; valid keys here: {}", siblings.join(", "))
            }
        });
    ConfigError::UnknownKey {
        key: path.to_string(),
        hint,
    }
}

pub(super) fn describe(v: &Value) -> String {
    match v {
        Value::String(s) => format!("the string \"{s}\""),
        Value::Integer(i) => format!("the integer {i}"),
        Value::Float(f) => format!("the number {f}"),
        Value::Boolean(b) => format!("the boolean {b}"),
        Value::Datetime(d) => format!("the date {d}"),
        Value::Array(_) => "a list".to_string(),
        Value::Table(_) => "a table".to_string(),
    }
}

/// Checks a value against its type, turning integers into floats where numbers are wanted.
pub(super) fn check_leaf(path: &str, ty: Ty, v: &mut Value) -> Result<(), ConfigError> {
    let wrong = |want: &str, v: &Value| {
        err(format!(
            "`{path}` must be {want}, got {}; fix it in the config or with --set {path}=...",
            describe(v)
        ))
    };
    match ty {
        Ty::Float => match v {
            Value::Integer(i) => *v = Value::Float(*i as f64),
            // A subnormal number (1e-320) passes `> 0` yet loses its digits in any sum: no
            // rate or threshold means it.
            Value::Float(f) if *f != 0.0 && f.abs() < f64::MIN_POSITIVE => {
                return err(format!(
                    "`{path}` is {f:e}, too small to compute with (below {:e}); give 0 or a \
                     number such as 1e-12",
                    f64::MIN_POSITIVE
                ));
            }
            Value::Float(_) => {}
            other => return wrong("a number", other),
        },
        Ty::Bool => {
            if !v.is_bool() {
                return wrong("true or false", v);
            }
        }
        Ty::Int => {
            match v {
                Value::Integer(i) if *i >= 0 => {}
                Value::Integer(i) => {
                    return err(format!("`{path}` must be zero or more, got {i}"));
                }
                // `1e3` is a whole number written as a float: taken as 1000 (exactly, below 2^53).
                Value::Float(f)
                    if f.fract() == 0.0 && (0.0..=9_007_199_254_740_992.0).contains(f) =>
                {
                    *v = Value::Integer(*f as i64);
                }
                Value::Float(f) if f.is_finite() && f.fract() == 0.0 && *f > 0.0 => {
                    return err(format!(
                        "`{path}` is {f:e}, too large to be a whole number exactly; give it as an \
                     integer below {}",
                        i64::MAX
                    ));
                }
                other => return wrong("a whole number", other),
            }
            // Time limits are counted in 32 bits (Gymnasium's are small numbers).
            if let Some(i) = v.as_integer()
                && path.ends_with("max_episode_steps")
                && i > i64::from(u32::MAX)
            {
                return err(format!(
                    "`{path}` is {i}, more steps than an episode can count; give a limit up \
                     to {}, or 0 for none",
                    u32::MAX
                ));
            }
        }
        Ty::Str => {
            if !v.is_str() {
                return wrong("a string (in quotes)", v);
            }
        }
        Ty::FloatList => match v {
            Value::Array(items) => {
                for item in items.iter_mut() {
                    match item {
                        Value::Integer(i) => *item = Value::Float(*i as f64),
                        Value::Float(_) => {}
                        other => return wrong("a list of numbers", &other.clone()),
                    }
                }
            }
            other => return wrong("a list of numbers such as [-1.2, 0.6]", other),
        },
        // One number stands for every dimension: a list of one, checked as a list.
        Ty::Floats => {
            if v.is_integer() || v.is_float() {
                *v = Value::Array(vec![v.clone()]);
            }
            if !v.is_array() {
                return wrong(
                    "a number for every dimension or a list of one per dimension, such as \
                     [0.1, 0.01]",
                    v,
                );
            }
            return check_leaf(path, Ty::FloatList, v);
        }
        Ty::Counts => match v {
            Value::Integer(_) => {}
            Value::Array(items) if items.iter().all(Value::is_integer) => {}
            other => return wrong("a whole number or a list of them such as [20, 20]", other),
        },
        Ty::Changes => {
            let example = "[{ episode = 100, key = \"alpha\", value = 0.2 }]";
            let Value::Array(items) = v else {
                return wrong(&format!("a list such as {example}"), v);
            };
            for (i, item) in items.iter_mut().enumerate() {
                let Value::Table(t) = item else {
                    return err(format!("`{path}[{i}]` must be a table such as {example}"));
                };
                for k in t.keys() {
                    if !["episode", "key", "value"].contains(&k.as_str()) {
                        return err(format!(
                            "`{path}[{i}].{k}` is not a field; a change has episode, key and value"
                        ));
                    }
                }
                match t.get("episode") {
                    Some(Value::Integer(e)) if *e >= 0 => {}
                    _ => return err(format!("`{path}[{i}].episode` must be a whole number")),
                }
                match t.get("key").and_then(Value::as_str) {
                    Some(k) if Param::from_name(k).is_some() => {}
                    given => {
                        let names: Vec<&str> = Param::ALL.iter().map(|p| p.name()).collect();
                        let hint = given
                            .and_then(|k| closest(k, &names))
                            .map(|c| format!(" (did you mean \"{c}\"?)"))
                            .unwrap_or_default();
                        return err(format!(
                            "`{path}[{i}].key` must be one of {}{hint}",
                            names.join(", ")
                        ));
                    }
                }
                match t.get_mut("value") {
                    Some(Value::Integer(x)) => {
                        let f = *x as f64;
                        t.insert("value".into(), Value::Float(f));
                    }
                    Some(Value::Float(_)) => {}
                    _ => return err(format!("`{path}[{i}].value` must be a number")),
                }
            }
        }
        Ty::Pace => {
            let text = match v {
                Value::Integer(i) => i.to_string(),
                Value::Float(f) => f.to_string(),
                Value::String(s) => s.clone(),
                other => {
                    return wrong(
                        "\"max\", episodes per second such as 200, or \"8steps\"",
                        other,
                    );
                }
            };
            if let Err(e) = text.parse::<crate::pace::Pace>() {
                return err(format!("`{path}`: {e}"));
            }
            if let Value::Integer(i) = v {
                *v = Value::Float(*i as f64);
            }
        }
        Ty::AnyTable => {
            if !v.is_table() {
                return wrong("a table such as { is_slippery = false }", v);
            }
        }
        Ty::Choice(options) => match v.as_str() {
            Some(s) if options.contains(&s) => {}
            Some(s) => {
                let hint = closest(s, options)
                    .map(|c| format!(" (did you mean `{c}`?)"))
                    .unwrap_or_default();
                return err(format!(
                    "`{path}` cannot be \"{s}\"{hint}; choose one of: {}",
                    options.join(", ")
                ));
            }
            None => return wrong(&format!("one of: {}", options.join(", ")), v),
        },
        Ty::QInit => match v {
            Value::Integer(i) => *v = Value::Float(*i as f64),
            Value::Float(_) => {}
            Value::Table(t) => {
                let keys: Vec<&str> = t.keys().map(String::as_str).collect();
                let kind = t.get("kind").and_then(Value::as_str);
                if kind != Some("uniform")
                    || keys.iter().any(|k| !["kind", "low", "high"].contains(k))
                {
                    return err(format!(
                        "`{path}` is a number or {{ kind = \"uniform\", low = L, high = H }}, \
                         got {}",
                        describe(v)
                    ));
                }
                for key in ["low", "high"] {
                    match t.get_mut(key) {
                        Some(Value::Integer(i)) => {
                            let f = *i as f64;
                            t.insert(key.into(), Value::Float(f));
                        }
                        Some(Value::Float(_)) => {}
                        _ => {
                            return err(format!(
                                "`{path}.{key}` must be a number (uniform(low, high) draws each \
                                 entry between them)"
                            ));
                        }
                    }
                }
            }
            other => {
                return wrong(
                    "a number or { kind = \"uniform\", low = -2.0, high = 0.0 }",
                    other,
                );
            }
        },
        Ty::Schedule => match v {
            Value::Integer(i) => *v = Value::Float(*i as f64),
            Value::Float(_) => {}
            Value::Table(t) => check_schedule(path, t)?,
            other => return wrong("a number or a schedule table", other),
        },
    }
    Ok(())
}

pub(super) fn check_schedule(path: &str, t: &mut toml::Table) -> Result<(), ConfigError> {
    for (key, value) in t.iter_mut() {
        let full = format!("{path}.{key}");
        let ty = leaf_type(&full).ok_or_else(|| unknown_key(&full))?;
        check_leaf(&full, ty, value)?;
    }
    let Some(kind) = t.get("kind").and_then(Value::as_str) else {
        return err(format!(
            "`{path}` needs a `kind`: one of {}",
            SCHEDULE_KINDS.join(", ")
        ));
    };
    let allowed = schedule_fields(kind);
    for key in t.keys().filter(|k| *k != "kind") {
        if !allowed.contains(&key.as_str()) {
            return err(format!(
                "`{path}.{key}` does not belong to a {kind} schedule, which takes: {}",
                allowed.join(", ")
            ));
        }
    }
    for key in allowed {
        let optional = matches!(
            (kind, *key),
            ("linear", "unit") | ("visits", "min") | ("visits", "count")
        );
        if !optional && !t.contains_key(*key) {
            return err(format!(
                "`{path}` is a {kind} schedule and needs `{key}` (it takes: {})",
                allowed.join(", ")
            ));
        }
    }
    Ok(())
}

/// Walks a document against the schema, normalising numbers on the way.
pub(super) fn check_table(prefix: &str, t: &mut toml::Table) -> Result<(), ConfigError> {
    for (key, value) in t.iter_mut() {
        let path = if prefix.is_empty() {
            key.clone()
        } else {
            format!("{prefix}.{key}")
        };
        if let Some(ty) = leaf_type(&path) {
            check_leaf(&path, ty, value)?;
        } else if is_section(&path) {
            match value {
                Value::Table(inner) => check_table(&path, inner)?,
                other => {
                    return err(format!(
                        "`{path}` must be a section ([{path}]), got {}",
                        describe(other)
                    ));
                }
            }
        } else {
            return Err(unknown_key(&path));
        }
    }
    Ok(())
}
