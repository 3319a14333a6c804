//! What rltui sends a program: one JSON line each (docs/protocol.md).

use serde_json::{Value, json};

use super::{PROTOCOL, TableWhy};

/// A change planned on the command line, which the program applies at the end of `episode`.
#[derive(Clone, Debug, PartialEq)]
pub struct Planned {
    pub id: u64,
    pub episode: u64,
    pub name: String,
    pub value: f64,
}

/// What rltui sends a program.
#[derive(Clone, Debug, PartialEq)]
pub enum Outgoing {
    Welcome {
        paused: bool,
        pace: crate::pace::Pace,
        frames_per_s: f64,
        planned: Vec<Planned>,
    },
    Set {
        id: u64,
        name: String,
        value: f64,
    },
    Pause,
    Resume,
    /// Let one more episode through, then pause.
    StepEpisode,
    Pace(crate::pace::Pace),
    /// Send the table (why: snapshot or save) at the next `episode()` or `step()`.
    WantTable(TableWhy),
    Frames(f64),
    Stop,
    Error(String),
}

fn pace_json(p: crate::pace::Pace) -> Value {
    use crate::pace::Pace;
    match p {
        Pace::Max => json!({"unit": "max"}),
        Pace::EpisodesPerS(e) => json!({"unit": "episodes", "per_s": e}),
        Pace::StepsPerS(s) => json!({"unit": "steps", "per_s": s}),
    }
}

impl Outgoing {
    /// The message as one line, newline included.
    pub fn line(&self) -> String {
        let v = match self {
            Outgoing::Welcome {
                paused,
                pace,
                frames_per_s,
                planned,
            } => json!({
                "t": "welcome", "protocol": PROTOCOL, "paused": paused,
                "pace": pace_json(*pace), "frames_per_s": frames_per_s,
                "planned": planned.iter().map(|p| json!({
                    "id": p.id, "episode": p.episode, "name": p.name, "value": p.value,
                })).collect::<Vec<_>>(),
            }),
            Outgoing::Set { id, name, value } => {
                json!({"t": "set", "id": id, "name": name, "value": value})
            }
            Outgoing::Pause => json!({"t": "pause"}),
            Outgoing::Resume => json!({"t": "resume"}),
            Outgoing::StepEpisode => json!({"t": "step_episode"}),
            Outgoing::Pace(p) => json!({"t": "pace", "pace": pace_json(*p)}),
            Outgoing::WantTable(why) => {
                json!({"t": "table", "why": if *why == TableWhy::Save { "save" } else { "snapshot" }})
            }
            Outgoing::Frames(f) => json!({"t": "frames", "per_s": f}),
            Outgoing::Stop => json!({"t": "stop"}),
            Outgoing::Error(text) => json!({"t": "error", "text": text}),
        };
        let mut s = v.to_string();
        s.push('\n');
        s
    }
}
