//! The return curve: per-window min, mean and max, the smoothed mean, markers where a
//! parameter changed, and a sparkline of the latest progress chunks. Negative returns
//! (MountainCar, Acrobot) read the right way up: the axes follow the data.

use ratatui::Frame;
use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::style::{Color, Style};
use ratatui::symbols::Marker;
use ratatui::widgets::{Axis, Chart, Dataset, GraphType, Paragraph, Sparkline};

use super::{braille_line, panel, short};
use crate::tui::app::App;

pub fn render(f: &mut Frame, area: Rect, app: &App) {
    let pts = app.history.points();
    let per = pts.last().map_or(0, |p| p.episode) / pts.len().max(1) as u64;
    let title = format!(
        " return · min/mean/max per ~{} ep · EMA {:.1} ",
        per.max(1),
        app.smoothing
    );
    let block = panel(title);
    let inner = block.inner(area);
    f.render_widget(block, area);
    let [chart_area, spark_area] =
        Layout::vertical([Constraint::Min(3), Constraint::Length(2)]).areas(inner);
    if pts.is_empty() {
        f.render_widget(
            Paragraph::new("waiting for the first episodes..."),
            chart_area,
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
    let x0 = xs
        .first()
        .copied()
        .unwrap_or(0.0)
        .min(xs.last().copied().unwrap_or(1.0) - 1.0);
    let x1 = xs.last().copied().unwrap_or(1.0);
    let marks: Vec<(f64, f64)> = app
        .markers
        .iter()
        .filter(|(e, _)| (*e as f64) >= x0)
        .flat_map(|(e, _)| {
            let x = *e as f64;
            (0..8).map(move |i| (x, lo + (hi - lo) * i as f64 / 7.0))
        })
        .collect();
    let datasets = vec![
        braille_line(&min, Color::DarkGray),
        braille_line(&max, Color::DarkGray),
        braille_line(&mean, Color::Blue).name("mean"),
        braille_line(&ema, Color::LightYellow).name("smoothed"),
        Dataset::default()
            .marker(Marker::Dot)
            .graph_type(GraphType::Scatter)
            .style(Style::default().fg(Color::Magenta))
            .data(&marks),
    ];
    let chart = Chart::new(datasets)
        .x_axis(
            Axis::default()
                .bounds([x0, x1])
                .labels([short(x0), short((x0 + x1) / 2.0), short(x1)])
                .style(Style::default().fg(Color::DarkGray)),
        )
        .y_axis(
            Axis::default()
                .bounds([lo, hi])
                .labels([short(lo), short((lo + hi) / 2.0), short(hi)])
                .style(Style::default().fg(Color::DarkGray)),
        )
        .legend_position(None);
    f.render_widget(chart, chart_area);
    // The sparkline shows heights above the lowest recent value, so negative returns work.
    let width = spark_area.width as usize;
    let recent: Vec<f64> = app.recent.iter().rev().take(width).rev().copied().collect();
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
