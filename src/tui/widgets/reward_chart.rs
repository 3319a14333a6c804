//! The return curve: per-window min and max (the band), the mean, the smoothed mean, markers
//! where a parameter changed, a legend naming each, and a sparkline of the latest windows.
//! The curve has a point per window from episode 1 on, at least as many as the chart is wide.
//! Negative returns (MountainCar, Acrobot) read the right way up: the axes follow the data.

use ratatui::Frame;
use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::style::{Color, Style};
use ratatui::symbols::Marker;
use ratatui::text::{Line, Span};
use ratatui::widgets::{Axis, Chart, Dataset, GraphType, Paragraph, Sparkline};

use super::{braille_line, panel, short, title};
use crate::fmt;
use crate::tui::app::App;

/// Labels for an axis over episodes `0..=x1`: readable units, never the same label twice.
pub fn episode_labels(x1: f64) -> Vec<String> {
    let top = x1.max(0.0).round() as u64;
    let mut labels = vec!["0".to_string()];
    for v in [top / 2, top] {
        let l = fmt::count(v);
        if !labels.contains(&l) {
            labels.push(l);
        }
    }
    labels
}

pub fn render(f: &mut Frame, area: Rect, app: &App) {
    let pts = app.history.points();
    let mut pieces = vec![(9, "return".to_string())];
    if let Some(p) = &app.progress {
        if let Some(r) = p.last_return {
            pieces.push((7, format!("last {}", fmt::value(r))));
        }
        if let Some(m) = p.mean_last100 {
            pieces.push((8, format!("mean(100) {}", fmt::value(m))));
        }
    }
    let window = app.history.window();
    pieces.push((
        4,
        if window == 1 {
            "per episode".to_string()
        } else {
            format!("per {} ep", fmt::count(window))
        },
    ));
    let block = panel(title(&pieces, area.width));
    let inner = block.inner(area);
    f.render_widget(block, area);
    let spark_h = if inner.height >= 10 { 2 } else { 1 };
    let [chart_area, legend_area, spark_area] = Layout::vertical([
        Constraint::Min(3),
        Constraint::Length(1),
        Constraint::Length(spark_h),
    ])
    .areas(inner);
    if pts.is_empty() {
        let planned = app.finished.as_ref().is_some_and(|s| s.planning.is_some());
        let text = if planned {
            "a planner trains no episodes: it solves the model; its V(start) and the test of \
             its policy are on the line below"
        } else {
            "waiting for the first episodes..."
        };
        f.render_widget(
            Paragraph::new(text).wrap(ratatui::widgets::Wrap { trim: true }),
            inner,
        );
        return;
    }
    let xs: Vec<f64> = pts.iter().map(|p| p.episode as f64).collect();
    let series = |ys: Vec<f64>| -> Vec<(f64, f64)> { xs.iter().copied().zip(ys).collect() };
    let min = series(pts.iter().map(|p| p.min).collect());
    let max = series(pts.iter().map(|p| p.max).collect());
    let mean = series(pts.iter().map(|p| p.mean()).collect());
    let ema = series(app.history.smoothed(app.smoothing));
    let lo = pts.iter().map(|p| p.min).fold(f64::INFINITY, f64::min);
    let hi = pts.iter().map(|p| p.max).fold(f64::NEG_INFINITY, f64::max);
    let (lo, hi) = if hi - lo < 1e-9 {
        (lo - 1.0, hi + 1.0)
    } else {
        (lo, hi)
    };
    let x1 = xs.last().copied().unwrap_or(1.0).max(1.0);
    let marks: Vec<(f64, f64)> = app
        .markers
        .iter()
        .flat_map(|(e, _)| {
            let x = *e as f64;
            (0..8).map(move |i| (x, lo + (hi - lo) * i as f64 / 7.0))
        })
        .collect();
    let datasets = vec![
        braille_line(&min, Color::DarkGray),
        braille_line(&max, Color::DarkGray),
        braille_line(&mean, Color::Blue),
        braille_line(&ema, Color::LightYellow),
        Dataset::default()
            .marker(Marker::Dot)
            .graph_type(GraphType::Scatter)
            .style(Style::default().fg(Color::Magenta))
            .data(&marks),
    ];
    let chart = Chart::new(datasets)
        .x_axis(
            Axis::default()
                .bounds([0.0, x1])
                .labels(episode_labels(x1))
                .style(Style::default().fg(Color::DarkGray)),
        )
        .y_axis(
            Axis::default()
                .bounds([lo, hi])
                .labels([short(lo), short((lo + hi) / 2.0), short(hi)])
                .style(Style::default().fg(Color::DarkGray)),
        )
        .legend_position(None);
    // A column of air on the right: the last x label does not touch the frame.
    let chart_area = Rect {
        width: chart_area.width.saturating_sub(1),
        ..chart_area
    };
    f.render_widget(chart, chart_area);
    f.render_widget(
        Paragraph::new(legend(app, legend_area.width as usize)),
        legend_area,
    );
    // The sparkline: the latest windows' means, as heights above the lowest of them.
    let width = spark_area.width as usize;
    let recent: Vec<f64> = pts
        .iter()
        .rev()
        .take(width)
        .rev()
        .map(|p| p.mean())
        .collect();
    let rlo = recent.iter().copied().fold(f64::INFINITY, f64::min);
    let rhi = recent.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let span = (rhi - rlo).max(1e-9);
    let bars: Vec<u64> = recent
        .iter()
        .map(|v| 1 + ((v - rlo) / span * 99.0).round() as u64)
        .collect();
    f.render_widget(
        Sparkline::default()
            .data(bars)
            .max(100)
            .style(Style::default().fg(Color::Green)),
        spark_area,
    );
}

/// What each mark is, in its colour: as many as fit in `width`.
fn legend(app: &App, width: usize) -> Line<'static> {
    let mut entries = vec![
        ("━", Color::Blue, "mean".to_string()),
        (
            "━",
            Color::LightYellow,
            format!("smoothed {:.1}", app.smoothing),
        ),
        ("━", Color::DarkGray, "min/max".to_string()),
    ];
    if !app.markers.is_empty() {
        entries.push(("┊", Color::Magenta, "change".to_string()));
    }
    entries.push(("▆", Color::Green, "latest".to_string()));
    let mut spans = Vec::new();
    let mut used = 0;
    for (mark, color, what) in entries {
        let w = 1 + 1 + what.chars().count() + 2;
        if used + w > width + 2 {
            break;
        }
        used += w;
        spans.push(Span::styled(mark, Style::default().fg(color)));
        spans.push(Span::styled(
            format!(" {what}  "),
            Style::default().fg(Color::Gray),
        ));
    }
    Line::from(spans)
}

#[cfg(test)]
mod tests {
    #[test]
    fn episode_labels_are_readable_and_distinct() {
        assert_eq!(super::episode_labels(202.0), ["0", "101", "202"]);
        assert_eq!(super::episode_labels(100_000.0), ["0", "50k", "100k"]);
        assert_eq!(super::episode_labels(1.0), ["0", "1"]);
        assert_eq!(super::episode_labels(3_000_000.0), ["0", "1.5M", "3M"]);
    }
}
