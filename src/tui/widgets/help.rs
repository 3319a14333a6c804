//! The `?` overlay, generated from the key table so it can never disagree with it.

use ratatui::Frame;
use ratatui::layout::Rect;
use ratatui::style::{Color, Style};
use ratatui::text::{Line, Span};
use ratatui::widgets::{Clear, Paragraph};

use super::panel;
use crate::tui::keymap::KEYS;

pub fn render(f: &mut Frame, area: Rect) {
    // As wide as its longest line (the screen is at least 80 columns, so it fits whole).
    let longest = KEYS
        .iter()
        .map(|(_, what, _)| what.chars().count())
        .max()
        .unwrap_or(0);
    let w = (longest as u16 + 11 + 3).max(30).min(area.width);
    let h = (KEYS.len() as u16 + 2).min(area.height);
    let r = Rect::new(
        area.x + (area.width - w) / 2,
        area.y + (area.height - h) / 2,
        w,
        h,
    );
    let lines: Vec<Line> = KEYS
        .iter()
        .map(|(keys, what, _)| {
            Line::from(vec![
                Span::styled(format!(" {keys:<10}"), Style::default().fg(Color::Yellow)),
                Span::raw(*what),
            ])
        })
        .collect();
    f.render_widget(Clear, r);
    f.render_widget(
        Paragraph::new(lines).block(panel(" keys · any key closes ".into())),
        r,
    );
}
