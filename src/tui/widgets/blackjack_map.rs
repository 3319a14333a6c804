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

/// Whether state `s`'s greedy action is not the one Figure 5.2 draws for its cell.
fn differs(layout: &StateLayout, q: &QTable, s: usize) -> bool {
    match layout.coords(s)[..] {
        [sum, d, ace] => (q.argmax(s) == 0) != crate::env::figure_5_2_sticks(sum, d, ace == 1),
        _ => false,
    }
}

/// How many of the figures' 200 cells (sums 12-21, every dealer card, with and without a
/// usable ace) the greedy policy plays as Figure 5.2 does, and of how many.
pub fn agreement(layout: &StateLayout, q: &QTable) -> (usize, usize) {
    let cells: Vec<usize> = states(layout, q.n_states())
        .iter()
        .flatten()
        .flatten()
        .flatten()
        .copied()
        .collect();
    let same = cells.iter().filter(|&&s| !differs(layout, q, s)).count();
    (same, cells.len())
}

/// Rows the table takes with one sum a row: its title, the dealer's cards, sums 21 to 12.
const FULL_ROWS: u16 = 2 + 10;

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
    let colour = |s: usize| match app.heat_mode {
        HeatMode::Value => heat((q.max(s) - lo) / (hi - lo)),
        // Where the policy is not Figure 5.2's, the cell says so in a colour of its own.
        HeatMode::Greedy if differs(&layout, q, s) => DIFFERS,
        HeatMode::Greedy if q.argmax(s) == 0 => STICK,
        HeatMode::Greedy => HIT,
    };
    // A panel too short for every sum on a row of its own (80x24 gives it 8) draws two sums a
    // row, the higher in a half block's top, so all of 12 to 21 stay in view.
    let paired = inner.height < FULL_ROWS;
    let gutter = if paired { 6 } else { 4 };
    for (i, ace) in [false, true].into_iter().enumerate() {
        let area = halves[i];
        let cw = ((area.width as usize).saturating_sub(gutter) / 10).clamp(1, 7);
        let mut lines = vec![Line::from(Span::styled(
            if ace { "usable ace" } else { "no usable ace" },
            Style::default().fg(Color::Gray),
        ))];
        let mut head = vec![Span::raw(" ".repeat(gutter))];
        for d in 1..=10 {
            // In one-character columns a ten is T, as strategy cards write it.
            let label = match d {
                1 => "A".to_string(),
                10 if cw < 2 => "T".to_string(),
                _ => d.to_string(),
            };
            head.push(Span::raw(format!("{label:^cw$}")));
        }
        lines.push(Line::from(head));
        let at = |sum: usize, d: usize| grid[usize::from(ace)][sum - 12][d - 1];
        let sums: Vec<usize> = SUMS.rev().collect();
        if paired {
            // Ten sums, so every row holds two.
            for pair in sums.chunks_exact(2) {
                let (top, bottom) = (pair[0], pair[1]);
                // `21-20 `: the gutter's six columns.
                let mut spans = vec![Span::raw(format!("{top}-{bottom} "))];
                for d in 1..=10 {
                    let half = |sum: usize| at(sum, d).map_or(Color::Reset, colour);
                    spans.push(Span::styled(
                        "\u{2580}".repeat(cw),
                        Style::default().fg(half(top)).bg(half(bottom)),
                    ));
                }
                lines.push(Line::from(spans));
            }
        } else {
            // Only the value view prints numbers; the greedy view prints its letter.
            let decimals = match app.heat_mode {
                HeatMode::Value => decimals_that_fit(&values, cw),
                HeatMode::Greedy => None,
            };
            for &sum in &sums {
                let mut spans = vec![Span::raw(format!("{sum:>3} "))];
                for d in 1..=10 {
                    let Some(s) = at(sum, d) else {
                        spans.push(Span::raw(" ".repeat(cw)));
                        continue;
                    };
                    let text = match app.heat_mode {
                        HeatMode::Value => {
                            decimals.map_or_else(String::new, |p| format!("{:.p$}", q.max(s)))
                        }
                        HeatMode::Greedy if q.argmax(s) == 0 => "S".into(),
                        HeatMode::Greedy => "H".into(),
                    };
                    let bg = colour(s);
                    spans.push(Span::styled(
                        format!("{text:^cw$}"),
                        Style::default().fg(Color::Black).bg(bg),
                    ));
                }
                lines.push(Line::from(spans));
            }
        }
        f.render_widget(Paragraph::new(lines), area);
    }
    // Half blocks have no room for the greedy letters: a line under the tables names the
    // colours, where the panel has one to spare.
    let legend_row = 2 + SUMS.count().div_ceil(2) as u16;
    if paired && app.heat_mode == HeatMode::Greedy && inner.height > legend_row {
        let mut spans = Vec::new();
        for (label, bg, what) in [
            (" S ", STICK, " stick   "),
            (" H ", HIT, " hit   "),
            ("   ", DIFFERS, " not Fig. 5.2's"),
        ] {
            spans.push(Span::styled(
                label,
                Style::default().fg(Color::Black).bg(bg),
            ));
            spans.push(Span::raw(what));
        }
        let row = Rect {
            y: inner.y + legend_row,
            height: 1,
            ..inner
        };
        f.render_widget(Paragraph::new(Line::from(spans)), row);
    }
}

/// The most decimals (3 at most) with which every value leaves a blank between it and the next
/// in a column `cw` wide, so that neighbours never run together; none where not even whole
/// numbers do (the colours alone speak).
fn decimals_that_fit(values: &[f64], cw: usize) -> Option<usize> {
    (0..=3).rev().find(|&p| {
        values
            .iter()
            .all(|v| format!("{v:.p$}").chars().count() < cw)
    })
}

/// The greedy action's colours: stick, hit.
const STICK: Color = Color::Cyan;
const HIT: Color = Color::Yellow;
/// A cell the greedy policy plays otherwise than Figure 5.2.
const DIFFERS: Color = Color::LightRed;
