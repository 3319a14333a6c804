//! Keys to actions: one table, which the help overlay is generated from.

use ratatui::crossterm::event::{KeyCode, KeyEvent, KeyModifiers};

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Action {
    TogglePause,
    StepEpisode,
    SelectUp,
    SelectDown,
    Decrease,
    Increase,
    Edit,
    Save,
    Export,
    Replay,
    Slower,
    Faster,
    PaceSlower,
    PaceFaster,
    PaceMax,
    CycleView,
    NextA,
    NextB,
    SmoothLess,
    SmoothMore,
    ToggleRange,
    /// A program's output (`rltui run`), in place of the table and the environment.
    ToggleLog,
    Help,
    /// Closes what is open (the help, an edit box); never quits.
    Close,
    Quit,
}

/// (keys as shown, what they do, the action).
pub const KEYS: &[(&str, &str, Action)] = &[
    ("space", "pause / resume", Action::TogglePause),
    ("n", "one episode while paused", Action::StepEpisode),
    (
        "< >",
        "train slower / faster (x4 a press)",
        Action::PaceFaster,
    ),
    ("m", "train at max pace (no waiting)", Action::PaceMax),
    ("↑ ↓", "select a parameter", Action::SelectUp),
    (
        "← → - +",
        "change it (from the next episode)",
        Action::Increase,
    ),
    ("enter", "type a value for it", Action::Edit),
    ("s", "save the Q-table and a checkpoint", Action::Save),
    (
        "e",
        "export the Q-table as it is now (npy, csv, json)",
        Action::Export,
    ),
    ("r", "replay a greedy episode now", Action::Replay),
    ("[ ]", "replay animation slower / faster", Action::Faster),
    (
        "tab",
        "Q-table view: value / greedy action",
        Action::CycleView,
    ),
    ("a b", "what the table view holds fixed", Action::NextA),
    (
        ", .",
        "less / more smoothing of the curve",
        Action::SmoothMore,
    ),
    (
        "f",
        "return chart: the means' range / the full range",
        Action::ToggleRange,
    ),
    (
        "l",
        "your program's output (rltui run): show / hide",
        Action::ToggleLog,
    ),
    ("?", "this help (any key closes it)", Action::Help),
    ("esc", "close the help or an edit box", Action::Close),
    (
        "q ^c",
        "quit (the final test runs; q again skips it)",
        Action::Quit,
    ),
];

/// The key hints always on screen, most needed first: as many as fit are shown.
pub const HINTS: &[&str] = &[
    "? help",
    "q quit",
    "space pause",
    "< > pace",
    "m max",
    "↑↓ select",
    "←→ change",
    "s save",
    "r replay",
    "tab view",
];

/// The hints of a program's run (`rltui run`): it has no replay, and its output is a key away.
pub const PROGRAM_HINTS: &[&str] = &[
    "? help",
    "q quit",
    "space pause",
    "< > pace",
    "↑↓ select",
    "←→ change",
    "l log",
    "s save",
    "m max",
    "tab view",
];

/// The action of a key press, if any.
pub fn action(key: KeyEvent) -> Option<Action> {
    if key.modifiers.contains(KeyModifiers::CONTROL) && key.code == KeyCode::Char('c') {
        return Some(Action::Quit);
    }
    Some(match key.code {
        KeyCode::Char(' ') => Action::TogglePause,
        KeyCode::Char('n') => Action::StepEpisode,
        KeyCode::Up => Action::SelectUp,
        KeyCode::Down => Action::SelectDown,
        KeyCode::Left | KeyCode::Char('-') => Action::Decrease,
        KeyCode::Right | KeyCode::Char('+') | KeyCode::Char('=') => Action::Increase,
        KeyCode::Enter => Action::Edit,
        KeyCode::Char('s') => Action::Save,
        KeyCode::Char('e') => Action::Export,
        KeyCode::Char('r') => Action::Replay,
        KeyCode::Char('<') => Action::PaceSlower,
        KeyCode::Char('>') => Action::PaceFaster,
        KeyCode::Char('m') => Action::PaceMax,
        KeyCode::Char('[') => Action::Slower,
        KeyCode::Char(']') => Action::Faster,
        KeyCode::Tab => Action::CycleView,
        KeyCode::Char('a') => Action::NextA,
        KeyCode::Char('b') => Action::NextB,
        KeyCode::Char(',') => Action::SmoothLess,
        KeyCode::Char('.') => Action::SmoothMore,
        KeyCode::Char('f') => Action::ToggleRange,
        KeyCode::Char('l') => Action::ToggleLog,
        KeyCode::Char('?') | KeyCode::Char('h') => Action::Help,
        KeyCode::Char('q') => Action::Quit,
        KeyCode::Esc => Action::Close,
        _ => return None,
    })
}
