//! One widget per panel; each draws from the `App` state and nothing else.

pub mod env_view;
pub mod header;
pub mod heatmap;
pub mod help;
pub mod loss_chart;
pub mod params;
pub mod reward_chart;
pub mod schedule;

use ratatui::style::{Color, Style};
use ratatui::symbols::Marker;
use ratatui::widgets::{Block, Borders, Dataset, GraphType};

/// A panel's frame with its title.
pub fn panel(title: String) -> Block<'static> {
    Block::default()
        .borders(Borders::ALL)
        .border_style(Style::default().fg(Color::DarkGray))
        .title(title)
}

/// A number short enough for a label: `-143.2`, `1.2e6`.
pub fn short(v: f64) -> String {
    let a = v.abs();
    if a != 0.0 && !(1e-3..1e5).contains(&a) {
        format!("{v:.1e}")
    } else if a >= 100.0 {
        format!("{v:.0}")
    } else if a >= 1.0 {
        format!("{v:.1}")
    } else {
        format!("{v:.3}")
    }
}

/// A braille line through `data` in `color`: every curve on the screen.
pub fn braille_line(data: &[(f64, f64)], color: Color) -> Dataset<'_> {
    Dataset::default()
        .marker(Marker::Braille)
        .graph_type(GraphType::Line)
        .style(Style::default().fg(color))
        .data(data)
}
