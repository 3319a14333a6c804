//! Drawing [`LogWatch`]: one run's chart and its panel of scalars, or the table of runs and
//! their curves overlaid.

use std::time::SystemTime;

use ratatui::Frame;
use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::style::{Color, Modifier, Style};
use ratatui::symbols::Marker;
use ratatui::text::{Line, Span};
use ratatui::widgets::{Axis, Chart, Dataset, GraphType, Paragraph, Row, Table};
use unicode_width::{UnicodeWidthChar, UnicodeWidthStr};

use super::log_run::{Freshness, LogRun, Source};
use super::log_view::{LogWatch, freshness_text};
use super::series::Series;
use super::sweep_view::COLORS;
use crate::fmt::short;
use crate::tui::widgets::panel;

pub fn draw(f: &mut Frame, w: &LogWatch) {
    let [head, body, foot] = Layout::vertical([
        Constraint::Length(1),
        Constraint::Min(6),
        Constraint::Length(1),
    ])
    .areas(f.area());
    let now = SystemTime::now();
    let (title, hints) = match w.shown() {
        Some(i) => {
            let run = &w.runs[i];
            draw_run(f, w, run, body);
            let back = if w.runs.len() > 1 { " · esc back" } else { "" };
            (
                run_title(w, run, now, f.area().width as usize),
                format!("↑↓ tag · , . smoothing · q quit{back}"),
            )
        }
        None => {
            draw_table(f, w, body, now);
            (
                table_title(w, now),
                "↑↓ run · ←→ tag · enter open · , . smoothing · q quit".to_string(),
            )
        }
    };
    f.render_widget(
        Paragraph::new(Line::styled(
            title,
            Style::default().add_modifier(Modifier::BOLD),
        )),
        head,
    );
    f.render_widget(
        Paragraph::new(Line::styled(
            format!(" {}", footer(w, now, &hints, foot.width as usize)),
            Style::default().fg(Color::Gray),
        )),
        foot,
    );
    w.drawn();
}

/// The status line in `width` columns: what reading skipped or is still doing, then the keys,
/// which give way first (whole parts are left out; none is cut).
fn footer(w: &LogWatch, now: SystemTime, hints: &str, width: usize) -> String {
    let mut parts: Vec<(u8, String)> = Vec::new();
    if w.runs.is_empty() {
        let dirs: Vec<String> = w.roots.iter().map(|r| r.display().to_string()).collect();
        parts.push((
            9,
            format!(
                "waiting for runs in {} (TensorBoard event files, monitor.csv, rltui runs)",
                dirs.join(", ")
            ),
        ));
    }
    if w.reading > 0 {
        parts.push((
            8,
            format!("reading {} of {} runs…", w.reading, w.runs.len()),
        ));
    }
    if w.truncated {
        parts.push((
            8,
            format!(
                "stopped looking after {} files: give a narrower folder",
                crate::fmt::count(super::discover::MAX_ENTRIES as u64)
            ),
        ));
    }
    let run = w.shown().or(Some(w.selected)).and_then(|i| w.runs.get(i));
    if let Some(run) = run {
        let stale = matches!(w.freshness(run, now), Freshness::Stale(_));
        if let Some(s) = run.skipped(stale) {
            // One run on screen: its name is in the title already.
            let text = if w.shown().is_some() {
                s
            } else {
                format!("{}: {s}", run.name)
            };
            parts.push((9, text));
        }
    }
    if !w.status.is_empty() {
        parts.push((7, w.status.clone()));
    }
    parts.push((3, hints.to_string()));
    let room = width.saturating_sub(2);
    let shown = crate::tui::widgets::fit(&parts, " · ", room);
    if !shown.is_empty() {
        return shown;
    }
    // Not even the first part fits: it is cut between words, and says so with an ellipsis.
    let first = parts
        .iter()
        .max_by_key(|p| p.0)
        .map_or("", |p| p.1.as_str());
    let mut cut = String::new();
    for word in first.split(' ') {
        if cut.chars().count() + word.chars().count() + 2 > room {
            break;
        }
        cut.push_str(word);
        cut.push(' ');
    }
    format!("{}…", cut.trim_end())
}

fn source_text(run: &LogRun) -> String {
    match &run.source {
        Source::Events(files) if files.len() > 1 => format!("TensorBoard, {} files", files.len()),
        Source::Monitor(m) => match &m.env_id {
            Some(env) => format!("monitor.csv, {env}"),
            None => "monitor.csv".into(),
        },
        s => s.kind().to_string(),
    }
}

/// A step as the title says it: abbreviated, its sign kept (a writer may log step -1).
fn step_text(s: f64) -> String {
    if s < 0.0 {
        format!("-{}", crate::fmt::count((-s).min(u64::MAX as f64) as u64))
    } else {
        crate::fmt::count(s.min(u64::MAX as f64) as u64)
    }
}

/// The title of one run's view in `width` columns: the run's name (a deep folder's path) gives
/// way first, shortened in its middle, so its step, freshness and tags stay whole.
fn run_title(w: &LogWatch, run: &LogRun, now: SystemTime, width: usize) -> String {
    let step = run.step().map_or("-".into(), step_text);
    let facts = format!(
        "{} · step {step} · {} · {} tags",
        source_text(run),
        freshness_text(w.freshness(run, now)),
        run.tags.len()
    );
    let fixed = " rltui watch ·  · ".chars().count() + facts.chars().count();
    let name = crate::fmt::middle(&run.name, width.saturating_sub(fixed).max(12));
    format!(" rltui watch · {name} · {facts}")
}

fn table_title(w: &LogWatch, now: SystemTime) -> String {
    let (mut live, mut stale) = (0, 0);
    for r in &w.runs {
        match w.freshness(r, now) {
            Freshness::Live => live += 1,
            Freshness::Stale(_) => stale += 1,
            _ => {}
        }
    }
    format!(
        " rltui watch · {} runs · {live} live · {stale} stale · {}",
        w.runs.len(),
        w.chosen.as_ref().map_or("no scalars yet", |c| c.label())
    )
}

/// The chosen tag's chart: its raw points faint, the smoothed curve bright, as TensorBoard.
fn draw_run(f: &mut Frame, w: &LogWatch, run: &LogRun, area: Rect) {
    let side = (area.width * 2 / 5).clamp(24, 60);
    let [chart_area, tags_area] =
        Layout::horizontal([Constraint::Min(20), Constraint::Length(side)]).areas(area);
    let tag = w
        .chosen
        .as_ref()
        .and_then(|c| c.of(run))
        .map_or("", |t| t.as_str());
    let curve = w.curves.get(&run.path);
    let title = format!(" {tag} · smoothed {} ", w.smoothing);
    match curve.filter(|c| !c.raw.is_empty()) {
        Some(c) => {
            let data = [
                (c.raw.as_slice(), Color::DarkGray),
                (c.smooth.as_slice(), Color::LightYellow),
            ];
            chart(f, chart_area, title, &data);
        }
        None => f.render_widget(
            Paragraph::new(" no points of this tag yet").block(panel(title)),
            chart_area,
        ),
    }
    let block = panel(format!(" scalars ({}) ", run.tags.len()));
    let inner = block.inner(tags_area);
    f.render_widget(block, tags_area);
    let rows = inner.height as usize;
    let at = run.tags.keys().position(|t| t == tag).unwrap_or(0);
    let first = (at + 1).saturating_sub(rows.max(1));
    let width = inner.width as usize;
    let lines: Vec<Line> = run
        .tags
        .iter()
        .enumerate()
        .skip(first)
        .take(rows)
        .map(|(i, (name, series))| tag_line(name, series, width, i == at))
        .collect();
    f.render_widget(Paragraph::new(lines), inner);
}

/// A tag's row of the panel: its name, last value and a sparkline of its whole history.
fn tag_line(name: &str, s: &Series, width: usize, chosen: bool) -> Line<'static> {
    const VALUE_W: usize = 7;
    let spark_w = (width / 4).clamp(4, 16);
    let value = s.last().map_or(String::new(), |p| crate::fmt::value(p.1));
    let name_w = width.saturating_sub(spark_w + VALUE_W + 2);
    let shown = shorten(name, name_w);
    // Padded by display columns: a CJK or emoji tag takes two a character.
    let pad = name_w.saturating_sub(UnicodeWidthStr::width(shown.as_str()));
    let style = if chosen {
        Style::default().fg(Color::Black).bg(Color::Yellow)
    } else {
        Style::default()
    };
    Line::from(vec![
        Span::styled(
            format!("{shown}{}{value:>VALUE_W$}", " ".repeat(pad)),
            style,
        ),
        Span::raw(" "),
        Span::styled(
            sparkline(&s.view(), spark_w),
            Style::default().fg(Color::Green),
        ),
    ])
}

/// `name` in `width` display columns: cut in the middle, so tags that share a prefix
/// (`charts/episodic_length`, `charts/episodic_return`) still differ by their ends.
fn shorten(name: &str, width: usize) -> String {
    let w = |c: &char| UnicodeWidthChar::width(*c).unwrap_or(0);
    let chars: Vec<char> = name.chars().collect();
    let total: usize = chars.iter().map(w).sum();
    let take = |chars: &mut dyn Iterator<Item = &char>, room: usize| -> Vec<char> {
        let mut used = 0;
        let mut out = Vec::new();
        for c in chars {
            if used + w(c) > room {
                break;
            }
            used += w(c);
            out.push(*c);
        }
        out
    };
    if total <= width || width < 4 {
        return take(&mut chars.iter(), width).into_iter().collect();
    }
    let head_room = (width - 1) / 3;
    let head = take(&mut chars.iter(), head_room);
    let tail_room = width - 1 - head.iter().map(w).sum::<usize>();
    let mut tail = take(&mut chars.iter().rev(), tail_room);
    tail.reverse();
    let mut out: String = head.into_iter().collect();
    out.push('…');
    out.extend(tail);
    out
}

/// Block heights of `points`' values (means over `width` stretches), lowest to highest.
pub fn sparkline(points: &[(f64, f64)], width: usize) -> String {
    const BARS: [char; 8] = ['▁', '▂', '▃', '▄', '▅', '▆', '▇', '█'];
    if points.is_empty() || width == 0 {
        return String::new();
    }
    let n = points.len().min(width);
    let means: Vec<f64> = (0..n)
        .map(|k| {
            let (a, b) = (
                k * points.len() / n,
                ((k + 1) * points.len() / n).max(k * points.len() / n + 1),
            );
            let part = &points[a..b.min(points.len())];
            part.iter().map(|p| p.1).sum::<f64>() / part.len() as f64
        })
        .collect();
    let finite = means.iter().copied().filter(|v| v.is_finite());
    let lo = finite.clone().fold(f64::INFINITY, f64::min);
    let hi = finite.fold(f64::NEG_INFINITY, f64::max);
    means
        .iter()
        .map(|v| {
            if !v.is_finite() {
                ' '
            } else if hi - lo < 1e-12 {
                BARS[3]
            } else {
                BARS[(((v - lo) / (hi - lo)) * 7.0).round() as usize]
            }
        })
        .collect()
}

fn draw_table(f: &mut Frame, w: &LogWatch, area: Rect, now: SystemTime) {
    // The table as wide as its names need (up to 55%), the chart the rest.
    let visible = (area.height.saturating_sub(3) as usize).max(1);
    let first = (w.selected + 1).saturating_sub(visible);
    let longest = w.runs[first.min(w.runs.len())..]
        .iter()
        .take(visible)
        .map(|r| r.name.chars().count())
        .max()
        .unwrap_or(3)
        .max(12) as u16;
    let width = (longest + 45).clamp(area.width * 2 / 5, area.width * 55 / 100);
    let [table_area, chart_area] =
        Layout::horizontal([Constraint::Length(width), Constraint::Min(10)]).areas(area);
    w.view.set((first, visible));
    let label = w.chosen.as_ref().map_or("", |c| c.label());
    // The last raw value too where there is room (TensorBoard's tooltip: smoothed, value,
    // step).
    let wide = table_area.width >= 56;
    let rows: Vec<Row> = w
        .runs
        .iter()
        .enumerate()
        .skip(first)
        .take(visible)
        .map(|(i, r)| {
            // The selected row in its curve's colour, as a bar.
            let color = COLORS[i % COLORS.len()];
            let style = if i == w.selected {
                Style::default().fg(Color::Black).bg(color)
            } else {
                Style::default().fg(color)
            };
            let last = w
                .chosen
                .as_ref()
                .and_then(|c| c.of(r))
                .and_then(|t| r.tags.get(t))
                .and_then(Series::last);
            let smooth = w
                .curves
                .get(&r.path)
                .and_then(|c| c.smooth.last())
                .map_or(String::new(), |p| short(p.1));
            let mut status = freshness_text(w.freshness(r, now));
            if r.skipped(false).is_some() {
                status.push('!');
            }
            let mut cells = vec![
                r.name.clone(),
                status,
                last.map_or(String::new(), |p| crate::fmt::human(p.0.max(0.0))),
                smooth,
            ];
            if wide {
                cells.push(last.map_or(String::new(), |p| short(p.1)));
            }
            Row::new(cells).style(style)
        })
        .collect();
    let mut widths = vec![
        Constraint::Min(12),
        Constraint::Length(10),
        Constraint::Length(6),
        Constraint::Length(8),
    ];
    let mut header = vec!["run", "status", "step", "smoothed"];
    if wide {
        widths.push(Constraint::Length(8));
        header.push("value");
    }
    let table = Table::new(rows, widths)
        .column_spacing(1)
        .header(Row::new(header).style(Style::default().add_modifier(Modifier::BOLD)))
        .block(panel(format!(" runs ({}) ", w.runs.len())));
    f.render_widget(table, table_area);
    // The selected run's curve is drawn last, over the others.
    let data: Vec<(&[(f64, f64)], Color)> = w
        .runs
        .iter()
        .enumerate()
        .skip(first)
        .take(visible)
        .filter(|(i, _)| *i != w.selected)
        .chain(w.runs.get(w.selected).map(|r| (w.selected, r)))
        .filter_map(|(i, r)| {
            let c = w.curves.get(&r.path)?;
            Some((c.smooth.as_slice(), COLORS[i % COLORS.len()]))
        })
        .collect();
    let title = format!(" {label} · smoothed {} ", w.smoothing);
    if data.iter().all(|(d, _)| d.is_empty()) {
        f.render_widget(
            Paragraph::new(" no points of this tag yet").block(panel(title)),
            chart_area,
        );
    } else {
        chart(f, chart_area, title, &data);
    }
}

/// A chart of `lines` (points and colour), bounds from all of them; every point within what
/// a chart can draw first (`DRAW_LIMIT`: a log's ±1e308 froze the screen).
fn chart(f: &mut Frame, area: Rect, title: String, lines: &[(&[(f64, f64)], Color)]) {
    let kept: Vec<Vec<(f64, f64)>> = lines
        .iter()
        .map(|(pts, _)| crate::tui::widgets::drawable_points(pts.iter().copied()))
        .collect();
    let lines: Vec<(&[(f64, f64)], Color)> = kept
        .iter()
        .zip(lines)
        .map(|(k, (_, c))| (k.as_slice(), *c))
        .collect();
    let lines = lines.as_slice();
    let (mut x0, mut x1) = (f64::INFINITY, f64::NEG_INFINITY);
    let (mut y0, mut y1) = (f64::INFINITY, f64::NEG_INFINITY);
    for (pts, _) in lines {
        for &(x, y) in pts.iter().filter(|p| p.0.is_finite() && p.1.is_finite()) {
            (x0, x1, y0, y1) = (x0.min(x), x1.max(x), y0.min(y), y1.max(y));
        }
    }
    if !x0.is_finite() {
        (x0, x1, y0, y1) = (0.0, 1.0, 0.0, 1.0);
    }
    if x1 - x0 < 1e-9 {
        x1 = x0 + 1.0;
    }
    if y1 - y0 < 1e-9 {
        (y0, y1) = (y0 - 1.0, y1 + 1.0);
    }
    [y0, y1] = crate::tui::widgets::drawable_bounds(y0, y1);
    let datasets: Vec<Dataset> = lines
        .iter()
        .map(|(pts, color)| {
            Dataset::default()
                .marker(Marker::Braille)
                .graph_type(GraphType::Line)
                .style(Style::default().fg(*color))
                .data(pts)
        })
        .collect();
    let axis_style = Style::default().fg(Color::DarkGray);
    let chart = Chart::new(datasets)
        .block(panel(title))
        .x_axis(
            Axis::default()
                .bounds([x0, x1])
                .labels([
                    crate::fmt::human(x0.max(0.0)),
                    crate::fmt::human(x1.max(0.0)),
                ])
                .style(axis_style),
        )
        .y_axis(
            Axis::default()
                .bounds([y0, y1])
                .labels([short(y0), short((y0 + y1) / 2.0), short(y1)])
                .style(axis_style),
        )
        .legend_position(None);
    f.render_widget(chart, area);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_sparkline_rises_with_its_values() {
        let pts: Vec<(f64, f64)> = (0..100).map(|i| (i as f64, i as f64)).collect();
        let s = sparkline(&pts, 8);
        assert_eq!(s.chars().count(), 8);
        assert!(s.starts_with('▁') && s.ends_with('█'), "{s}");
        assert_eq!(sparkline(&[(0.0, 5.0)], 8), "▄");
        assert_eq!(sparkline(&[], 8), "");
        assert_eq!(shorten("charts/episodic_return", 14), "char…ic_return");
        assert_eq!(shorten("charts/episodic_length", 14), "char…ic_length");
        assert_eq!(shorten("loss", 14), "loss");
    }
}
