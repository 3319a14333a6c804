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
            pieces.push((
                8,
                format!("mean({}) {}", fmt::count(p.mean_over), fmt::value(m)),
            ));
        }
    }
    let pts_empty = pts.is_empty();
    // The episodes a point holds: the history's window, or wider where the rows it was
    // given are (a folder written one row per 1000 episodes).
    let window = pts
        .iter()
        .map(|p| p.count)
        .max()
        .unwrap_or(1)
        .max(app.history.window());
    if !pts_empty {
        // Which range the y axis has is kept longer than the last return.
        pieces.push((
            8,
            if app.full_range {
                "full range"
            } else {
                "means' range"
            }
            .to_string(),
        ));
        pieces.push((
            4,
            if window == 1 {
                "per episode".to_string()
            } else {
                format!("per {} ep", fmt::count(window))
            },
        ));
    }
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
    // Every value within what a chart can draw (super::DRAW_LIMIT), before any bound is
    // taken of them.
    let series =
        |ys: Vec<f64>| -> Vec<(f64, f64)> { super::drawable_points(xs.iter().copied().zip(ys)) };
    let mean = series(pts.iter().map(|p| p.mean()).collect());
    let ema = series(app.history.smoothed(app.smoothing));
    let d = |v: f64| super::drawable(v).unwrap_or(0.0);
    let band_lo = pts.iter().map(|p| d(p.min)).fold(f64::INFINITY, f64::min);
    let band_hi = pts
        .iter()
        .map(|p| d(p.max))
        .fold(f64::NEG_INFINITY, f64::max);
    let (lo, hi) = if app.full_range {
        (band_lo, band_hi)
    } else {
        means_range(mean.iter().chain(&ema).map(|p| p.1), band_lo, band_hi)
    };
    let (lo, hi) = if hi - lo < 1e-9 {
        (lo - 1.0, hi + 1.0)
    } else {
        (lo, hi)
    };
    let [lo, hi] = super::drawable_bounds(lo, hi);
    // The band and the lines inside the range, and where they leave it, a mark on the edge
    // they cross.
    let clip = |v: f64| v.clamp(lo, hi);
    let clip_all = |s: Vec<(f64, f64)>| -> Vec<(f64, f64)> {
        s.into_iter().map(|(x, y)| (x, clip(y))).collect()
    };
    let (mean, ema) = (clip_all(mean), clip_all(ema));
    let min = series(pts.iter().map(|p| clip(d(p.min))).collect());
    let max = series(pts.iter().map(|p| clip(d(p.max))).collect());
    let clipped: Vec<(f64, f64)> = pts
        .iter()
        .flat_map(|p| {
            let x = p.episode as f64;
            let below = (p.min < lo).then_some((x, lo));
            let above = (p.max > hi).then_some((x, hi));
            below.into_iter().chain(above)
        })
        .collect();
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
        Dataset::default()
            .marker(Marker::Braille)
            .graph_type(GraphType::Scatter)
            .style(Style::default().fg(Color::Red))
            .data(&clipped),
    ];
    // A column of air on the right: the last x label does not touch the frame.
    let chart_area = Rect {
        width: chart_area.width.saturating_sub(1),
        ..chart_area
    };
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
                .labels(y_labels(lo, hi, chart_area.height.saturating_sub(2)))
                .style(Style::default().fg(Color::DarkGray)),
        )
        .legend_position(None);
    f.render_widget(chart, chart_area);
    f.render_widget(
        Paragraph::new(legend(app, !clipped.is_empty(), legend_area.width as usize)),
        legend_area,
    );
    // The sparkline: the latest windows' means, as heights above the lowest of them.
    let width = spark_area.width as usize;
    let recent: Vec<f64> = pts
        .iter()
        .rev()
        .take(width)
        .rev()
        .filter_map(|p| super::drawable(p.mean()))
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

/// The y range that shows the learning: the windows' means and the smoothed line from their
/// 5th percentile to their highest, with a twentieth of that span of air each side (never past
/// the band's own extremes). The band, and the first episodes' means below the 5th percentile,
/// are drawn clipped and marked: Taxi's first -2000s and CliffWalking's first -1657 would
/// otherwise squash the whole curve into the top row.
fn means_range(values: impl Iterator<Item = f64>, band_lo: f64, band_hi: f64) -> (f64, f64) {
    let mut v: Vec<f64> = values.filter(|v| v.is_finite()).collect();
    if v.is_empty() {
        return (band_lo, band_hi);
    }
    v.sort_by(f64::total_cmp);
    let lo = v[(v.len() * 5 / 100).min(v.len() - 1)];
    let hi = v[v.len() - 1];
    let air = (hi - lo) / 20.0;
    ((lo - air).max(band_lo), (hi + air).min(band_hi))
}

/// The y labels for a graph `rows` high over `lo..hi`: the bottom and top values, and between
/// them the value at the middle of the row the chart prints the middle label on (ratatui puts
/// it `(rows - 1) / 2` rows above the bottom; braille maps `lo..hi` onto `4 * rows` dots).
pub fn y_labels(lo: f64, hi: f64, rows: u16) -> Vec<String> {
    if rows < 3 {
        return vec![short(lo), short(hi)];
    }
    let dots = 4.0 * rows as f64 - 1.0;
    let from_top = (rows - 1 - (rows - 1) / 2) as f64;
    let mid = hi - (4.0 * from_top + 1.5) / dots * (hi - lo);
    vec![short(lo), short(mid), short(hi)]
}

/// What each mark is, in its colour: as many as fit in `width`.
fn legend(app: &App, clipped: bool, width: usize) -> Line<'static> {
    let mut entries = vec![("━", Color::Blue, "mean".to_string())];
    // Where the chart clips, it says so before anything else is named.
    if clipped {
        entries.push(("⠶", Color::Red, "off the chart (f)".to_string()));
    }
    entries.extend([
        (
            "━",
            Color::LightYellow,
            format!("smoothed {:.1}", app.smoothing),
        ),
        ("━", Color::DarkGray, "min/max".to_string()),
    ]);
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

    #[test]
    fn the_middle_label_is_the_value_of_its_row() {
        // 4 rows over 0..15 (15 dots): the middle label goes on the second row from the
        // bottom, whose dots 8..11 from the top hold 15 - 9.5 = 5.5.
        assert_eq!(super::y_labels(0.0, 15.0, 4), ["0.000", "5.5", "15.0"]);
        // 5 rows: the middle row holds the middle value.
        assert_eq!(super::y_labels(0.0, 19.0, 5), ["0.000", "9.5", "19.0"]);
        assert_eq!(super::y_labels(0.0, 1.0, 2).len(), 2);
    }

    #[test]
    fn the_means_range_leaves_the_first_extremes_out() {
        // Twenty windows: the first (-700) is below the 5th percentile and left out.
        let means = [-700.0]
            .into_iter()
            .chain((0..19).map(|i| -200.0 + 10.0 * i as f64));
        let (lo, hi) = super::means_range(means, -2563.0, 15.0);
        assert!((lo - -209.0).abs() < 1e-9, "{lo}");
        assert!((hi - -11.0).abs() < 1e-9, "{hi}");
        // Never past the band.
        let (lo, hi) = super::means_range([-5.0, 5.0].into_iter(), -5.2, 5.1);
        assert_eq!((lo, hi), (-5.2, 5.1));
    }
}
