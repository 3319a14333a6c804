//! One widget per panel; each draws from the `App` state and nothing else.

pub mod blackjack_map;
pub mod env_view;
pub mod header;
pub mod heatmap;
pub mod help;
pub mod log_panel;
pub mod loss_chart;
pub mod params;
pub mod result;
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

pub use crate::fmt::short;

/// Joins the pieces that fit in `width` columns with `sep`, in their order, dropping whole
/// pieces with the lowest priority first (a higher number is kept longer): no number is ever
/// cut in the middle.
pub fn fit(pieces: &[(u8, String)], sep: &str, width: usize) -> String {
    let mut keep: Vec<bool> = pieces.iter().map(|(_, t)| !t.is_empty()).collect();
    let len = |keep: &[bool]| -> usize {
        let shown: Vec<&String> = pieces
            .iter()
            .zip(keep)
            .filter(|(_, k)| **k)
            .map(|((_, t), _)| t)
            .collect();
        shown.iter().map(|t| t.chars().count()).sum::<usize>()
            + sep.chars().count() * shown.len().saturating_sub(1)
    };
    while len(&keep) > width {
        let lowest = pieces
            .iter()
            .enumerate()
            .filter(|(i, _)| keep[*i])
            .min_by_key(|(i, (p, _))| (*p, usize::MAX - i))
            .map(|(i, _)| i);
        match lowest {
            Some(i) => keep[i] = false,
            None => break,
        }
    }
    pieces
        .iter()
        .zip(&keep)
        .filter(|(_, k)| **k)
        .map(|((_, t), _)| t.as_str())
        .collect::<Vec<_>>()
        .join(sep)
}

/// A panel title made of pieces that fit in a panel `width` wide (borders and padding
/// taken off).
pub fn title(pieces: &[(u8, String)], width: u16) -> String {
    format!(
        " {} ",
        fit(pieces, " · ", (width as usize).saturating_sub(4))
    )
}

/// The largest magnitude a chart is given. Why: a program may report returns of ±1e308;
/// their spans and window sums overflow to infinity, and ratatui's line drawing then walks
/// coordinates without end (issue 41: the screen froze at 100 % CPU). Values are brought
/// into a span whose every difference and sum is finite before any chart is built.
pub const DRAW_LIMIT: f64 = 1e100;

/// A value as a chart may draw it (`None`: not a number, left out).
pub fn drawable(v: f64) -> Option<f64> {
    (!v.is_nan()).then(|| v.clamp(-DRAW_LIMIT, DRAW_LIMIT))
}

/// Points as a chart may draw them: those that are no number left out, the others held
/// within [`DRAW_LIMIT`].
pub fn drawable_points(pts: impl IntoIterator<Item = (f64, f64)>) -> Vec<(f64, f64)> {
    pts.into_iter()
        .filter_map(|(x, y)| Some((drawable(x)?, drawable(y)?)))
        .collect()
}

/// Bounds a chart may take: finite, within [`DRAW_LIMIT`], and apart.
pub fn drawable_bounds(lo: f64, hi: f64) -> [f64; 2] {
    let (lo, hi) = (drawable(lo).unwrap_or(0.0), drawable(hi).unwrap_or(1.0));
    let (lo, hi) = if lo <= hi { (lo, hi) } else { (hi, lo) };
    let span = hi - lo;
    if span < 1e-12 * lo.abs().max(1.0) {
        let air = lo.abs().max(1.0) * 1e-3;
        [lo - air, hi + air]
    } else {
        [lo, hi]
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

#[cfg(test)]
mod tests {
    #[test]
    fn fit_drops_whole_pieces_lowest_priority_first() {
        let p = [
            (9, "return".to_string()),
            (5, "last -143.2".to_string()),
            (7, "mean(100) -151.0".to_string()),
        ];
        assert_eq!(
            super::fit(&p, " · ", 80),
            "return · last -143.2 · mean(100) -151.0"
        );
        assert_eq!(super::fit(&p, " · ", 30), "return · mean(100) -151.0");
        assert_eq!(super::fit(&p, " · ", 7), "return");
    }
}
