//! The parameters that can change while training runs, with the selected one highlighted.

use ratatui::Frame;
use ratatui::layout::Rect;
use ratatui::style::{Color, Modifier, Style};
use ratatui::text::{Line, Span};
use ratatui::widgets::Paragraph;

use super::panel;
use crate::tui::app::App;

pub fn render(f: &mut Frame, area: Rect, app: &App) {
    let lines: Vec<Line> = app
        .panel_rows()
        .into_iter()
        .enumerate()
        .map(|(i, row)| {
            let selected = i == app.selected;
            let value = match (&app.editing, selected) {
                (Some(buf), true) => format!("{buf}▏"),
                _ => row.value,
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
                    format!(
                        "{} {:<8} {value:<14}",
                        if selected { "▶" } else { " " },
                        row.label
                    ),
                    style,
                ),
                Span::styled(
                    format!(" {}", row.note),
                    Style::default().fg(Color::DarkGray),
                ),
            ])
        })
        .collect();
    // A short terminal shows the lines around the selected one.
    let rows = area.height.saturating_sub(2) as usize;
    let top = (app.selected + 1).saturating_sub(rows.max(1)) as u16;
    f.render_widget(
        Paragraph::new(lines)
            .block(panel(" parameters ".into()))
            .scroll((top, 0)),
        area,
    );
}
