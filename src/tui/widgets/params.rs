//! The parameters that can change while training runs, with the selected one highlighted:
//! what each is, its current value (after a change too), and the schedule or unit behind it.

use ratatui::Frame;
use ratatui::layout::Rect;
use ratatui::style::{Color, Modifier, Style};
use ratatui::text::{Line, Span};
use ratatui::widgets::Paragraph;

use super::{fit, panel};
use crate::tui::app::App;

/// Columns: the marker, the name, the value (as wide as the widest value, so the schedule
/// column keeps its room at 80 columns).
const NAME_W: usize = 8;
const MAX_VALUE_W: usize = 12;

pub fn render(f: &mut Frame, area: Rect, app: &App) {
    let rows = app.panel_rows();
    let value_w = rows
        .iter()
        .map(|r| r.value.chars().count())
        .chain([6, app.editing.as_ref().map_or(0, |b| b.chars().count() + 1)])
        .max()
        .unwrap_or(6)
        .min(MAX_VALUE_W);
    let inner_w = area.width.saturating_sub(2) as usize;
    // A program's own names (`exploration_rate`) widen the name column as far as the values
    // leave room, and are abbreviated beyond that.
    let longest = rows
        .iter()
        .map(|r| r.label.chars().count())
        .max()
        .unwrap_or(0);
    let name_w = longest
        .min(inner_w.saturating_sub(2 + 1 + value_w + 1))
        .max(NAME_W);
    let note_w = inner_w.saturating_sub(2 + name_w + 1 + value_w + 2);
    let grey = Style::default().fg(Color::DarkGray);
    let heading = match note_w {
        8.. => "schedule",
        5..=7 => "sched",
        _ => "",
    };
    let mut lines = vec![Line::styled(
        format!("  {:<name_w$} {:<value_w$} {heading}", "param", "now"),
        grey.add_modifier(Modifier::UNDERLINED),
    )];
    for (i, row) in rows.into_iter().enumerate() {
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
        // A schedule's description in whole pieces ("1 x 0.995/episode", "min 0.01").
        let parts: Vec<(u8, String)> = row
            .note
            .split(", ")
            .enumerate()
            .map(|(i, p)| (u8::MAX - i as u8, p.to_string()))
            .collect();
        let note = fit(&parts, ", ", note_w);
        lines.push(Line::from(vec![
            Span::styled(
                format!(
                    "{} {:<name_w$} {value:<value_w$}",
                    if selected { "▶" } else { " " },
                    abbrev_label(&row.label, name_w)
                ),
                style,
            ),
            Span::styled(format!(" {note}"), grey),
        ]));
    }
    // A short terminal shows the lines around the selected one (the heading stays).
    let rows = area.height.saturating_sub(3) as usize;
    let top = (app.selected + 1).saturating_sub(rows.max(1));
    let mut shown = vec![lines[0].clone()];
    shown.extend(lines.into_iter().skip(1 + top));
    f.render_widget(
        Paragraph::new(shown).block(panel(" parameters ".into())),
        area,
    );
}

/// A parameter's name in at most `w` characters: a snake_case name keeps its last word and
/// shortens the rest (`explora.rate`), any other is cut after a letter and marked.
fn abbrev_label(name: &str, w: usize) -> String {
    if name.chars().count() <= w {
        return name.to_string();
    }
    if let Some((head, last)) = name.rsplit_once('_') {
        let room = w.saturating_sub(last.chars().count() + 1);
        if room >= 3 {
            let head: String = head.chars().take(room).collect();
            return format!("{head}.{last}");
        }
    }
    let head: String = name.chars().take(w.saturating_sub(1)).collect();
    format!("{head}.")
}

#[cfg(test)]
mod tests {
    #[test]
    fn a_long_snake_case_name_keeps_its_last_word() {
        assert_eq!(super::abbrev_label("exploration_rate", 12), "explora.rate");
        assert_eq!(super::abbrev_label("exploration_rate", 8), "exp.rate");
        assert_eq!(super::abbrev_label("learning_rate", 13), "learning_rate");
        assert_eq!(super::abbrev_label("temperature", 8), "tempera.");
    }
}
