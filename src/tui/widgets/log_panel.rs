//! A program's output (`rltui run`): its latest lines, in place of the table and the
//! environment while `l` shows them, and by itself once the program has ended, so the lines
//! that say how it ended are what the screen shows.

use ratatui::Frame;
use ratatui::layout::Rect;
use ratatui::style::{Color, Style};
use ratatui::text::Line;
use ratatui::widgets::Paragraph;

use super::panel;
use crate::tui::app::App;

pub fn render(f: &mut Frame, area: Rect, app: &App) {
    let title = match &app.info {
        Some(info) => format!(
            " output of {} · program.log has it all · l hides ",
            info.agent
        ),
        None => " the program's output · l hides ".into(),
    };
    let block = panel(title);
    let inner = block.inner(area);
    f.render_widget(block, area);
    let rows = inner.height as usize;
    let width = inner.width as usize;
    if app.output.is_empty() {
        f.render_widget(
            Paragraph::new(if app.finished.is_some() {
                "(the program printed nothing)"
            } else {
                "(the program has printed nothing yet)"
            })
            .style(Style::default().fg(Color::DarkGray)),
            inner,
        );
        return;
    }
    // The last lines, each wrapped over as many rows as it takes (never cut), newest at the
    // bottom.
    let mut shown: Vec<Line> = Vec::new();
    for (stderr, text) in app.output.iter().rev() {
        let chars: Vec<char> = text.chars().collect();
        let mut pieces: Vec<String> = chars
            .chunks(width.max(1))
            .map(|c| c.iter().collect())
            .collect();
        if pieces.is_empty() {
            pieces.push(String::new());
        }
        let style = if *stderr {
            Style::default().fg(Color::LightYellow)
        } else {
            Style::default()
        };
        for p in pieces.into_iter().rev() {
            shown.push(Line::styled(p, style));
        }
        if shown.len() >= rows {
            break;
        }
    }
    shown.truncate(rows);
    shown.reverse();
    f.render_widget(Paragraph::new(shown), inner);
}
