//! The parameters that can change while training runs, with the selected one highlighted.

use ratatui::Frame;
use ratatui::layout::Rect;
use ratatui::style::{Color, Modifier, Style};
use ratatui::text::{Line, Span};
use ratatui::widgets::Paragraph;

use super::panel;
use crate::train::Budget;
use crate::tui::app::{App, PARAMS};

pub fn render(f: &mut Frame, area: Rect, app: &App) {
    let p = app.progress.as_ref();
    let info = app.info.as_ref();
    let values = [
        p.map(|p| format!("{:.4}", p.alpha)).unwrap_or_default(),
        p.map(|p| format!("{:.4}", p.gamma)).unwrap_or_default(),
        p.map(|p| format!("{:.4}", p.epsilon)).unwrap_or_default(),
        p.map(|p| match p.budget {
            Budget::Episodes(n) => format!("{n} episodes"),
            Budget::Steps(n) => format!("{n} steps"),
            Budget::None => "-".into(),
        })
        .unwrap_or_default(),
    ];
    let notes = [
        info.map(|i| i.alpha_schedule.clone()).unwrap_or_default(),
        String::new(),
        info.map(|i| i.epsilon_schedule.clone()).unwrap_or_default(),
        String::new(),
    ];
    let lines: Vec<Line> = PARAMS
        .iter()
        .enumerate()
        .map(|(i, name)| {
            let selected = i == app.selected;
            let value = match (&app.editing, selected) {
                (Some(buf), true) => format!("{buf}▏"),
                _ => values[i].clone(),
            };
            let style = if selected {
                Style::default()
                    .fg(Color::Black)
                    .bg(Color::Yellow)
                    .add_modifier(Modifier::BOLD)
            } else {
                Style::default()
            };
            Line::from(vec![
                Span::styled(
                    format!("{} {name:<8} {value:<14}", if selected { "▶" } else { " " }),
                    style,
                ),
                Span::styled(
                    format!(" {}", notes[i]),
                    Style::default().fg(Color::DarkGray),
                ),
            ])
        })
        .collect();
    f.render_widget(
        Paragraph::new(lines).block(panel(" parameters ".into())),
        area,
    );
}
