//! The top line: what runs, its state, how far, how long, and the pace. Pieces that do not
//! fit are dropped whole, the least needed first.

use ratatui::Frame;
use ratatui::layout::Rect;
use ratatui::style::{Color, Modifier, Style};
use ratatui::text::{Line, Span};
use ratatui::widgets::Paragraph;

use super::fit;
use crate::fmt;
use crate::train::{Budget, Pace, RunState};
use crate::tui::app::App;

pub fn render(f: &mut Frame, area: Rect, app: &App) {
    let (name, agent, env) = app
        .info
        .as_ref()
        .map(|i| (i.name.clone(), i.agent.clone(), i.spec.id.clone()))
        .unwrap_or_else(|| {
            let what = if app.watching {
                "no run yet"
            } else {
                "starting"
            };
            (what.into(), String::new(), String::new())
        });
    let (state, color) = match app.state() {
        // A watch that has not found its run yet: nothing is running that it knows of.
        _ if app.watching && app.info.is_none() => ("WAITING", Color::Yellow),
        RunState::Running => ("RUNNING", Color::Green),
        RunState::Paused => ("PAUSED", Color::Yellow),
        RunState::Done => ("DONE", Color::Cyan),
    };
    let mut right: Vec<(u8, String)> = Vec::new();
    if let Some(p) = app.progress.as_ref() {
        let of = match p.budget {
            Budget::Episodes(n) => format!("ep {}/{}", fmt::count(p.episodes), fmt::count(n)),
            Budget::Steps(n) => format!("step {}/{}", fmt::count(p.steps), fmt::count(n)),
            Budget::None if app.is_program() => format!("ep {}", fmt::count(p.episodes)),
            Budget::None => "planned".to_string(),
        };
        right.push((9, of));
        if let Budget::Steps(_) = p.budget {
            right.push((3, format!("ep {}", fmt::count(p.episodes))));
        }
        right.push((6, format!("{} elapsed", fmt::duration(p.running_s))));
        if let Some(left) = app.time_left() {
            right.push((7, format!("~{} left", fmt::duration(left))));
        }
        if app.state() != RunState::Done && (p.budget != Budget::None || app.is_program()) {
            let pace = match p.pace {
                Pace::Max => "pace max".to_string(),
                other => format!("pace {}", other.label()),
            };
            right.push((8, pace));
        }
    }
    let width = area.width as usize;
    // " rltui " "· NAME" "  " " STATE " "  ": the name and the state always show; the rest
    // shares what is left.
    let fixed = 7 + 2 + name.chars().count() + 2 + state.len() + 2 + 2 + 1;
    let progress = fit(&right, " · ", width.saturating_sub(fixed));
    let used = fixed + progress.chars().count();
    let about = fit(
        &[(2, agent), (1, env)],
        " · ",
        width.saturating_sub(used + 3),
    );
    let about = if about.is_empty() {
        String::new()
    } else {
        format!(" · {about}")
    };
    let line = Line::from(vec![
        Span::styled(" rltui ", Style::default().add_modifier(Modifier::BOLD)),
        Span::raw(format!("· {name}{about}  ")),
        Span::styled(
            format!(" {state} "),
            Style::default()
                .fg(Color::Black)
                .bg(color)
                .add_modifier(Modifier::BOLD),
        ),
        Span::raw(format!("  {progress}")),
    ]);
    f.render_widget(Paragraph::new(line), area);
}
