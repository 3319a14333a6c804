//! The top line: what runs, its state, how far and how fast.

use ratatui::Frame;
use ratatui::layout::Rect;
use ratatui::style::{Color, Modifier, Style};
use ratatui::text::{Line, Span};
use ratatui::widgets::Paragraph;

use crate::bench::human;
use crate::train::{Budget, RunState};
use crate::tui::app::App;

pub fn render(f: &mut Frame, area: Rect, app: &App) {
    let (name, agent, env) = app
        .info
        .as_ref()
        .map(|i| (i.name.clone(), i.agent.clone(), i.spec.id.clone()))
        .unwrap_or_else(|| ("starting".into(), String::new(), String::new()));
    let (state, color) = match app.state() {
        RunState::Running => ("RUNNING", Color::Green),
        RunState::Paused => ("PAUSED", Color::Yellow),
        RunState::Done => ("DONE", Color::Cyan),
    };
    let progress = app.progress.as_ref().map_or(String::new(), |p| {
        let of = match p.budget {
            Budget::Episodes(n) => format!("ep {}/{n}", p.episodes),
            Budget::Steps(n) => format!("step {}/{n} · ep {}", p.steps, p.episodes),
            Budget::None => "planned".to_string(),
        };
        format!(
            "{of} · {} steps/s · {:.1} s",
            human(p.steps_per_s),
            p.wall_s
        )
    });
    let line = Line::from(vec![
        Span::styled(" rltui ", Style::default().add_modifier(Modifier::BOLD)),
        Span::raw(format!("· {name} · {agent} · {env}  ")),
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
