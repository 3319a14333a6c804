//! An environment's spaces as a table (`rltui envs ID`): each observation component with its
//! bounds, each action with its name, the time limit and the solved threshold. What reports
//! 000 and 002 tabulate (report 002's Tables 1 to 4), read off the spec rltui steps with.

use std::fmt::Write as _;

use super::{EnvError, Kwargs, Space, make};

/// A bound as Gymnasium prints it: `inf` for float32's largest value or infinity.
fn bound(v: f32) -> String {
    if v.is_infinite() || v.abs() == f32::MAX {
        if v > 0.0 { "inf".into() } else { "-inf".into() }
    } else {
        // Short decimals for the f32 bounds (`0.41887903`, not `0.4188790321350098`).
        format!("{v}")
    }
}

/// The markdown tables of environment `id` with its default constructor arguments.
pub fn spaces_table(id: &str) -> Result<String, EnvError> {
    let env = make(id, &Kwargs::default())?;
    let spec = env.spec();
    let mut out = format!("### {}\n\n", spec.id);
    match &spec.observation_space {
        Space::Discrete(n) => {
            let _ = writeln!(out, "Observation space: Discrete({n}), {n} states.\n");
        }
        Space::Box { low, high } => {
            let _ = writeln!(
                out,
                "Observation space: Box of {} numbers.\n\n| index | observation | min | max |\n|---:|---|---:|---:|",
                low.len()
            );
            for (i, (lo, hi)) in low.iter().zip(high).enumerate() {
                let name = spec.obs_names.get(i).copied().unwrap_or("?");
                let _ = writeln!(out, "| {i} | {name} | {} | {} |", bound(*lo), bound(*hi));
            }
            out.push('\n');
        }
    }
    let n = spec.n_actions();
    let _ = writeln!(
        out,
        "Action space: Discrete({n}).\n\n| action | meaning |\n|---:|---|"
    );
    for (a, name) in spec.action_names.iter().enumerate() {
        let _ = writeln!(out, "| {a} | {name} |");
    }
    out.push('\n');
    let limit = spec
        .max_episode_steps
        .map_or("none".to_string(), |s| format!("{s} steps"));
    let solved = spec
        .reward_threshold
        .map_or("none".to_string(), |r| r.to_string());
    let _ = writeln!(out, "Time limit: {limit}. Reward threshold: {solved}.");
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cartpole_has_four_bounded_and_unbounded_components_and_two_actions() {
        let t = spaces_table("CartPole-v1").unwrap();
        assert!(t.contains("| 0 | x | -4.8 | 4.8 |"), "{t}");
        assert!(t.contains("| 1 | x_dot | -inf | inf |"), "{t}");
        assert!(t.contains("Discrete(2)"), "{t}");
        assert!(
            t.contains("Time limit: 500 steps. Reward threshold: 475."),
            "{t}"
        );
        let m = spaces_table("MountainCar-v0").unwrap();
        assert!(m.contains("| 1 | velocity | -0.07 | 0.07 |"), "{m}");
        assert!(spaces_table("CartPole-v9").is_err());
    }
}
