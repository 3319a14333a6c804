use super::*;

fn from_text(text: &str, sets: &[&str]) -> Result<RunConfig, ConfigError> {
    let dir = std::env::temp_dir().join(format!("rltui-config-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(format!("{}.toml", text.len()));
    std::fs::write(&path, text).unwrap();
    let overrides = Overrides {
        sets: sets.iter().map(|s| s.to_string()).collect(),
        ..Default::default()
    };
    load(Source::File(&path), &overrides)
}

const TAXI: &str =
    "[env]\nid = \"Taxi-v3\"\n[agent]\nkind = \"q_learning\"\n[train]\nepisodes = 10\n";

#[test]
fn a_minimal_config_resolves_defaults_and_round_trips() {
    let c = from_text(TAXI, &[]).unwrap();
    assert_eq!(c.agent.alpha, ScheduleSpec::constant(0.1));
    assert_eq!(c.eval.episodes, 100);
    let again: RunConfig = toml::from_str(&c.to_toml()).unwrap();
    assert_eq!(again, c);
}

#[test]
fn set_overrides_numbers_schedules_and_kwargs() {
    let c = from_text(
        TAXI,
        &[
            "agent.alpha=0.2",
            "agent.epsilon.kind=\"exponential\"",
            "agent.epsilon.start=1",
            "agent.epsilon.decay=0.99",
            "agent.epsilon.min=0.01",
            "env.max_episode_steps=0",
        ],
    )
    .unwrap();
    assert_eq!(c.agent.alpha, ScheduleSpec::constant(0.2));
    assert_eq!(
        c.agent.epsilon,
        ScheduleSpec::Exponential {
            start: 1.0,
            decay: 0.99,
            min: 0.01
        }
    );
    assert_eq!(c.env.max_episode_steps, Some(0));
    assert!(c.make_env().unwrap().spec().max_episode_steps.is_none());
    // Bare words are strings.
    let c = from_text(TAXI, &["agent.kind=sarsa"]).unwrap();
    assert_eq!(c.agent.kind, AgentKind::Sarsa);
}

fn fails(text: &str, sets: &[&str], needle: &str) {
    let e = from_text(text, sets).unwrap_err().to_string();
    assert!(e.contains(needle), "`{e}` lacks `{needle}`");
    assert!(!e.contains('\n'), "multi-line: {e}");
}

#[test]
fn bad_input_names_the_key_and_the_fix() {
    fails(
        TAXI,
        &["agent.alpah=0.2"],
        "unknown key `agent.alpah` (did you mean `agent.alpha`?)",
    );
    fails(
        TAXI,
        &["agent.alpha=1.5"],
        "`agent.alpha` is 1.5, outside (0, 1]",
    );
    fails(TAXI, &["agent.alpha=0"], "outside (0, 1]");
    fails(
        TAXI,
        &["agent.gamma=1.01"],
        "`agent.gamma` is 1.01, outside [0, 1]",
    );
    fails(
        TAXI,
        &["agent.gamma=\"high\""],
        "`agent.gamma` must be a number, got the string \"high\"",
    );
    fails(TAXI, &["train.episodes=0"], "`train.episodes` is 0");
    fails(
        TAXI,
        &["agent.kind=qlearning"],
        "did you mean `q_learning`?",
    );
    fails(
        TAXI,
        &["agent.kind=value_iteration", "env.id=\"CartPole-v1\""],
        "needs a transition model",
    );
    fails(
        "[env]\nid = \"CartPole-v1\"\n[agent]\nkind = \"q_learning\"\n[train]\nepisodes = 5\n",
        &[],
        "has continuous observations",
    );
    fails(
        &format!("{TAXI}[discretize]\nbins = 3\n"),
        &[],
        "already has discrete states",
    );
    let cp = "[env]\nid = \"CartPole-v1\"\n[agent]\nkind = \"q_learning\"\n[train]\nepisodes = 5\n[discretize]\nbins = 6\nlow = [-2.4, -3, -0.418, -3.5]\nhigh = [2.4, 3, 0.418, 3.5]\n";
    assert!(from_text(cp, &[]).is_ok());
    fails(
        cp,
        &["discretize.bins=0"],
        "`discretize.bins` must be at least 1",
    );
    fails(
        cp,
        &["discretize.low=[2.4, -3, -0.418, -3.5]"],
        "low must be below high",
    );
    fails(
        cp,
        &[
            "agent.epsilon.kind=\"exponential\"",
            "agent.epsilon.start=1",
            "agent.epsilon.min=0",
            "agent.epsilon.decay=1.5",
        ],
        "`agent.epsilon.decay` is 1.5, outside (0, 1]",
    );
    fails(cp, &["agent.epsilon.kind=\"exponential\""], "needs `start`");
    fails("[env]\nid = \"Taxi-v3\"\n[agent\nkind = 1\n", &[], ":3:7:");
    fails(
        TAXI,
        &["env.id=\"Taxi-v9\""],
        "unknown environment id `Taxi-v9`",
    );
    fails(TAXI, &["env.kwargs.is_rainy=true"], "is_rainy");
    fails(TAXI, &["nonsense"], "needs the form key=value");
}
