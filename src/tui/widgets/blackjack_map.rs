//! Blackjack's table as Sutton and Barto draw it (Figures 5.1 and 5.2): player sum 12-21 down
//! the side, the dealer's showing card across, one panel without a usable ace and one with.
//! In value mode a cell is coloured by its best action's value; in action mode by the
//! greedy action (S stick, H hit), which is the policy of Figure 5.2.

use ratatui::Frame;
use ratatui::layout::{Constraint, Direction, Layout, Rect};
use ratatui::style::{Color, Style};
use ratatui::text::{Line, Span};
use ratatui::widgets::Paragraph;

use super::heatmap::heat;
use crate::agent::QTable;
use crate::env::StateLayout;
use crate::fmt;
use crate::tui::app::{App, HeatMode};

/// The sums the figures show: below 12 hitting is always right.
const SUMS: std::ops::RangeInclusive<usize> = 12..=21;

/// The state of each `(ace, sum, dealer)` cell the figures show, read through the env's own
/// layout: `[ace][sum - 12][dealer - 1]`.
fn states(layout: &StateLayout, n_states: usize) -> [[[Option<usize>; 10]; 10]; 2] {
    let mut out = [[[None; 10]; 10]; 2];
    for s in 0..n_states {
        if let [sum, d, ace] = layout.coords(s)[..]
            && SUMS.contains(&sum)
            && (1..=10).contains(&d)
            && ace < 2
        {
            out[ace][sum - 12][d - 1] = Some(s);
        }
    }
    out
}

pub fn render(f: &mut Frame, inner: Rect, app: &App, q: &QTable) {
    let Some(info) = app.info.as_ref() else {
        return;
    };
    let layout = info.spec.states;
    let halves = Layout::default()
        .direction(Direction::Horizontal)
        .constraints([Constraint::Percentage(50), Constraint::Percentage(50)])
        .split(inner);
    let grid = states(&layout, q.n_states());
    let values: Vec<f64> = grid
        .iter()
        .flatten()
        .flatten()
        .flatten()
        .map(|&s| q.max(s))
        .collect();
    let lo = values.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    for (i, ace) in [false, true].into_iter().enumerate() {
        let area = halves[i];
        let cw = ((area.width as usize).saturating_sub(4) / 10).clamp(1, 7);
        let mut lines = vec![Line::from(Span::styled(
            if ace { "usable ace" } else { "no usable ace" },
            Style::default().fg(Color::Gray),
        ))];
        let mut head = vec![Span::raw("    ")];
        for d in 1..=10 {
            let label = if d == 1 {
                "A".to_string()
            } else {
                d.to_string()
            };
            head.push(Span::raw(format!("{label:^cw$}")));
        }
        lines.push(Line::from(head));
        for sum in SUMS.rev() {
            let mut spans = vec![Span::raw(format!("{sum:>3} "))];
            for d in 1..=10 {
                let Some(s) = grid[usize::from(ace)][sum - 12][d - 1] else {
                    spans.push(Span::raw(" ".repeat(cw)));
                    continue;
                };
                let a = q.argmax(s);
                let (text, bg) = match app.heat_mode {
                    HeatMode::Value => {
                        let v = fmt::value(q.max(s));
                        let t = if v.chars().count() <= cw {
                            v
                        } else {
                            String::new()
                        };
                        (t, heat((q.max(s) - lo) / (hi - lo)))
                    }
                    HeatMode::Greedy => {
                        let stick = a == 0;
                        (
                            if stick { "S" } else { "H" }.to_string(),
                            if stick { Color::Cyan } else { Color::Yellow },
                        )
                    }
                };
                spans.push(Span::styled(
                    format!("{text:^cw$}"),
                    Style::default().fg(Color::Black).bg(bg),
                ));
            }
            lines.push(Line::from(spans));
        }
        f.render_widget(Paragraph::new(lines), area);
    }
}
