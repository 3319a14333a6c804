//! A model agent's update loss over training (mean per window), beside the return curve.
//! On a log scale when it spans more than two decades: TD losses start large and fall by
//! orders of magnitude.

use ratatui::Frame;
use ratatui::layout::Rect;
use ratatui::style::{Color, Style};
use ratatui::widgets::{Axis, Chart, Paragraph};

use super::{braille_line, panel, short};
use crate::tui::app::App;

/// Whether the run reports a loss at all (the panel is drawn only then).
pub fn has_loss(app: &App) -> bool {
    app.history.points().iter().any(|p| p.loss().is_some())
}

pub fn render(f: &mut Frame, area: Rect, app: &App) {
    let pts: Vec<(f64, f64)> = app
        .history
        .points()
        .iter()
        .filter_map(|p| {
            p.loss()
                .and_then(super::drawable)
                .map(|l| (p.episode as f64, l))
        })
        .collect();
    // The latest loss, in fewer digits where the narrow panel (80 columns give it 16) has no
    // room for them: `-7.9e-5`, else `-8e-5`; never cut by the frame.
    let room = (area.width as usize).saturating_sub(4 + "loss · ".len());
    let last = pts.last().map_or(String::from("-"), |p| {
        let full = short(p.1);
        if full.chars().count() <= room {
            full
        } else {
            format!("{:.0e}", p.1)
        }
    });
    let block = panel(super::title(&[(9, "loss".into()), (5, last)], area.width));
    let inner = block.inner(area);
    f.render_widget(block, area);
    if pts.is_empty() {
        f.render_widget(Paragraph::new("no update yet"), inner);
        return;
    }
    let lo = pts.iter().map(|p| p.1).fold(f64::INFINITY, f64::min);
    let hi = pts.iter().map(|p| p.1).fold(f64::NEG_INFINITY, f64::max);
    let log = lo > 0.0 && hi / lo > 100.0;
    let data: Vec<(f64, f64)> = if log {
        pts.iter().map(|(x, y)| (*x, y.log10())).collect()
    } else {
        pts
    };
    let (y0, y1) = if log {
        (lo.log10(), hi.log10())
    } else {
        (lo, hi)
    };
    let (y0, y1) = if y1 - y0 < 1e-12 {
        (y0 - 1.0, y1 + 1.0)
    } else {
        (y0, y1)
    };
    let [y0, y1] = super::drawable_bounds(y0, y1);
    let x0 = data.first().map_or(0.0, |p| p.0);
    let x1 = data.last().map_or(1.0, |p| p.0).max(x0 + 1.0);
    // ratatui gives the y labels a third of the panel: a narrow panel (80 columns) gets
    // labels of four characters (`9e-4`, `0.62`), so none is cut.
    let narrow = inner.width < 24;
    let fmt = |v: f64| if narrow { tiny(v) } else { short(v) };
    let label = |v: f64| if log { fmt(10f64.powf(v)) } else { fmt(v) };
    let chart = Chart::new(vec![braille_line(&data, Color::LightRed)])
        .x_axis(Axis::default().bounds([x0, x1]))
        .y_axis(
            Axis::default()
                .bounds([y0, y1])
                .labels([label(y0), label(y1)])
                .style(Style::default().fg(Color::DarkGray)),
        );
    f.render_widget(chart, inner);
}

/// A label of at most four characters: `9e-4`, `0.62`, `1.2`, `312`, `1e5`.
fn tiny(v: f64) -> String {
    let a = v.abs();
    if a != 0.0 && !(0.01..1e4).contains(&a) {
        format!("{v:.0e}")
    } else if a >= 10.0 {
        format!("{v:.0}")
    } else if a >= 1.0 {
        format!("{v:.1}")
    } else {
        format!("{v:.2}")
    }
}

#[cfg(test)]
mod tests {
    /// Issue 41: returns alternating ±1e308 and a loss between 1 and -5e306 left the screen
    /// in ratatui's line drawing for good. Drawn now, at both sizes, with numbers on the axes.
    #[test]
    fn extreme_finite_values_are_drawn_not_walked_without_end() {
        use crate::train::stats::LossSum;
        let mut app = crate::tui::app::App::default();
        for ep in 1..=400u64 {
            let ret = if ep % 2 == 0 { 1e308 } else { -1e308 };
            let loss = if ep % 3 == 0 { -5e306 } else { 1.0 };
            app.history.push_episode(
                ep,
                ret,
                f64::MAX,
                -f64::MAX,
                LossSum {
                    sum: loss,
                    count: 1,
                },
            );
        }
        for (w, h) in [(80, 24), (120, 40)] {
            let text = crate::tui::ui::screen_text(&app, w, h);
            assert!(text.contains("return"), "{text}");
            assert!(text.contains("loss"), "{text}");
        }
    }

    #[test]
    fn tiny_labels_fit_four_columns() {
        for (v, want) in [
            (9.4e-4, "9e-4"),
            (0.62, "0.62"),
            (1.23, "1.2"),
            (312.0, "312"),
            (2e5, "2e5"),
        ] {
            assert_eq!(super::tiny(v), want);
        }
    }
}
