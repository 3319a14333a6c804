//! What a program's run is, as the screen and `rltui watch` describe it: its environment (when
//! rltui knows the id, the same spec and views as a preset of it), its parameters as panel
//! lines, and the frame an observation it reports stands for.

use serde::{Deserialize, Serialize};
use serde_json::Value;

use super::wire::Hello;
use crate::env::{Env, EnvSpec, EnvState, Space, StateLayout, SuccessRule, View};
use crate::param::{Param, ProgramParam};
use crate::train::{Budget, ParamSlot, RunInfo};

/// The file a program's run folder describes it in (written once the program has said hello):
/// what `rltui watch` and `rltui eval --load` read where a preset's run has `config.toml`.
pub const PROGRAM_FILE: &str = "program.json";

/// `program.json`: the command and what its hello declared.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ProgramFile {
    /// The command line, as given after `--`.
    pub command: Vec<String>,
    /// The program's name for its run (its hello's, else the program's file name).
    pub name: String,
    /// The environment id it declared, if any; `env_known` says whether rltui can make it.
    pub env: Option<String>,
    pub env_known: bool,
    /// The parameters, in the order declared, with their starting values.
    pub params: Vec<(String, f64)>,
    /// The episodes it meant to run, when it said.
    pub episodes: Option<u64>,
    /// The registered table's shape (actions last), once a table came.
    #[serde(default)]
    pub table_shape: Vec<usize>,
    /// The program's own metric columns in metrics.csv, after rltui's.
    #[serde(default)]
    pub metrics: Vec<String>,
    /// The client that spoke for it (`rltui-python 0.1.0`).
    #[serde(default)]
    pub client: String,
}

/// The environment a program names: rltui's own when it knows the id (views, a map for the
/// heatmap), else a spec that says only the id.
pub fn environment(id: Option<&str>) -> (EnvSpec, Option<Box<dyn Env>>) {
    if let Some(id) = id
        && let Ok(env) = crate::env::make(id, &Default::default())
    {
        return (env.spec().clone(), Some(env));
    }
    let spec = EnvSpec {
        id: id.unwrap_or("").to_string(),
        kwargs: Default::default(),
        observation_space: Space::Box {
            low: Vec::new(),
            high: Vec::new(),
        },
        action_space: Space::Discrete(0),
        action_names: Vec::new(),
        obs_names: Vec::new(),
        max_episode_steps: None,
        reward_threshold: None,
        success: SuccessRule::Terminated,
        penalty_reward: None,
        states: StateLayout::None,
    };
    (spec, None)
}

/// The panel's parameters of a hello, in its order: each by the program's own name.
pub fn params(hello: &Hello) -> Vec<Param> {
    hello
        .params
        .iter()
        .map(|d| ProgramParam::declare(&d.name, d.value, d.min, d.max, d.whole))
        .collect()
}

/// The run as the screen is told it.
pub fn run_info(
    file: &ProgramFile,
    spec: &EnvSpec,
    params: &[Param],
    run_dir: &std::path::Path,
) -> RunInfo {
    let mut spec = spec.clone();
    if let Some(&actions) = file.table_shape.last()
        && spec.n_actions() == 0
    {
        // An environment rltui does not know: the table says how many actions it has.
        spec.action_space = Space::Discrete(actions);
    }
    let shape = match file.table_shape.len() {
        0 => spec.n_states().map(|n| vec![n]).unwrap_or_default(),
        n => file.table_shape[..n - 1].to_vec(),
    };
    RunInfo {
        name: file.name.clone(),
        agent: program_title(&file.command),
        spec,
        shape,
        centres: Vec::new(),
        budget: file.episodes.map_or(Budget::None, Budget::Episodes),
        run_dir: run_dir.to_path_buf(),
        seed: 0,
        lingers: false,
        params: params
            .iter()
            .map(|&param| ParamSlot {
                param,
                label: param.name(),
                note: String::new(),
                fixed: false,
            })
            .collect(),
        heat_title: "Q-table",
        heat_value: "max Q",
        q_start: None,
        program: Some(file.command.join(" ")),
    }
}

/// `python train.py` for the header: the program and its first argument, its folder dropped.
pub fn program_title(command: &[String]) -> String {
    let base = |s: &String| {
        std::path::Path::new(s)
            .file_name()
            .map_or(s.clone(), |n| n.to_string_lossy().into_owned())
    };
    match command {
        [] => "program".into(),
        [one] => base(one),
        [p, first, ..] => format!("{} {}", base(p), base(first)),
    }
}

/// The run's name where the program gives none: its script's file name without extension.
pub fn default_name(command: &[String]) -> String {
    let script = command
        .iter()
        .skip(1)
        .find(|a| !a.starts_with('-'))
        .or(command.first());
    script
        .and_then(|s| std::path::Path::new(s).file_stem())
        .map_or("program".into(), |s| s.to_string_lossy().into_owned())
}

/// The frame an observation stands for, on rltui's own copy of the environment: a state
/// index for the grid worlds and Taxi, the state vector for CartPole and MountainCar, the
/// angles behind Acrobot's cosines and sines. `None` where it cannot tell.
pub fn view_of(env: &mut dyn Env, obs: &Value) -> Option<View> {
    let state = match obs {
        Value::Number(n) => EnvState::Discrete(usize::try_from(n.as_u64()?).ok()?),
        Value::Array(a) if a.len() <= 16 => {
            let v: Vec<f64> = a.iter().map(Value::as_f64).collect::<Option<_>>()?;
            if env.spec().id.starts_with("Acrobot") && v.len() == 6 {
                EnvState::Continuous(vec![v[1].atan2(v[0]), v[3].atan2(v[2]), v[4], v[5]])
            } else if env.spec().is_tabular() && v.len() == 1 {
                EnvState::Discrete(v[0] as usize)
            } else {
                EnvState::Continuous(v)
            }
        }
        _ => return None,
    };
    if let EnvState::Discrete(s) = state
        && env.spec().n_states().is_some_and(|n| s >= n)
    {
        return None;
    }
    env.set_state(&state).ok()?;
    Some(env.view())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_taxi_state_and_a_cartpole_vector_are_drawn_as_rltui_draws_them() {
        let (_, env) = environment(Some("Taxi-v3"));
        let mut env = env.unwrap();
        assert!(matches!(
            view_of(env.as_mut(), &Value::from(328)),
            Some(View::Taxi(_))
        ));
        assert!(
            view_of(env.as_mut(), &Value::from(500)).is_none(),
            "out of range"
        );
        let (_, env) = environment(Some("CartPole-v1"));
        let obs = serde_json::json!([0.1, 0.0, -0.05, 0.0]);
        assert!(
            matches!(view_of(env.unwrap().as_mut(), &obs), Some(View::CartPole { x, .. }) if (x - 0.1).abs() < 1e-12)
        );
        let (spec, env) = environment(Some("MyEnv-v0"));
        assert!(env.is_none());
        assert_eq!(spec.id, "MyEnv-v0");
    }

    #[test]
    fn names_come_from_the_command() {
        let cmd: Vec<String> = ["python3", "-u", "examples/python/taxi_q.py", "--fast"]
            .map(String::from)
            .into();
        assert_eq!(default_name(&cmd), "taxi_q");
        assert_eq!(program_title(&cmd[..1]), "python3");
    }
}
