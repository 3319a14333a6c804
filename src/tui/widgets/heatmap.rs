//! The Q-table (or a model evaluated on a grid): max over actions of Q, a policy's top
//! probability, or the greedy action, as a heatmap over two discretised dimensions (the
//! others maximised out), or drawn on the map of a grid world.

use ratatui::Frame;
use ratatui::layout::Rect;
use ratatui::style::{Color, Style};
use ratatui::text::{Line, Span};
use ratatui::widgets::Paragraph;

use super::{panel, short, title};
use crate::agent::QTable;
use crate::env::{StateLayout, View};
use crate::fmt;
use crate::tui::app::{App, HeatMode};

/// An arrow or letter for an action, from its name.
pub fn glyph(name: &str) -> char {
    match name {
        "left" | "west" | "-1" => '←',
        "right" | "east" | "+1" => '→',
        "up" | "north" => '↑',
        "down" | "south" => '↓',
        "pickup" => 'P',
        "dropoff" => 'D',
        _ => '·',
    }
}

/// A colour from cold (low) to hot (high) for `t` in [0, 1].
pub fn heat(t: f64) -> Color {
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let r = (255.0 * (t * 1.6).min(1.0)) as u8;
    let g = (255.0 * (1.0 - (2.0 * t - 1.0).abs()).powf(0.8) * 0.85) as u8;
    let b = (255.0 * (1.0 - t * 1.6).max(0.0)) as u8;
    Color::Rgb(r, g, b)
}

fn value_range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
        (lo.min(v), hi.max(v))
    });
    if hi - lo < 1e-12 {
        (lo, lo + 1.0)
    } else {
        (lo, hi)
    }
}

pub fn render(f: &mut Frame, area: Rect, app: &App) {
    let (Some(info), Some(q)) = (&app.info, &app.q) else {
        f.render_widget(
            Paragraph::new("waiting for the table...").block(panel(" Q-table ".into())),
            area,
        );
        return;
    };
    let names = &info.spec.action_names;
    let mode = match app.heat_mode {
        HeatMode::Value => info.heat_value,
        HeatMode::Greedy if info.heat_value == "max Q" => "greedy action",
        HeatMode::Greedy => "preferred action",
    };
    if info.shape.len() >= 2 {
        render_bins(f, area, app, q, mode);
    } else if info.spec.states == StateLayout::Blackjack {
        let block = panel(heading(
            info.heat_title,
            mode,
            "sum x dealer card".into(),
            q,
            area,
        ));
        let inner = block.inner(area);
        f.render_widget(block, area);
        super::blackjack_map::render(f, inner, app, q);
    } else if let Some(view) = app.map_view() {
        render_grid(f, area, app, q, view, names, mode);
    } else {
        f.render_widget(
            Paragraph::new("waiting for the map...")
                .block(panel(format!(" {} · {mode} ", info.heat_title))),
            area,
        );
    }
}

/// The panel's title: what it draws and the whole table's range of the shown value (min and
/// max over every state, as `numpy` finds them in the saved table), the range kept longest.
fn heading(name: &str, mode: &str, what: String, q: &QTable, area: Rect) -> String {
    let (lo, hi) = (0..q.n_states())
        .map(|s| q.max(s))
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
    let range = if lo <= hi {
        format!("[{}, {}]", fmt::value(lo), fmt::value(hi))
    } else {
        String::new()
    };
    title(
        &[
            (9, name.to_string()),
            (5, mode.to_string()),
            (7, what),
            (8, range),
        ],
        area.width,
    )
}

/// A discretised table projected onto two dimensions, two bins per character row (half
/// blocks), the other dimensions maximised out.
fn render_bins(f: &mut Frame, area: Rect, app: &App, q: &QTable, mode: &str) {
    let info = app.info.as_ref().expect("checked");
    let shape = &info.shape;
    let dims = shape.len();
    let dx = app.view_a % dims;
    let mut dy = app.view_b % dims;
    if dy == dx {
        dy = (dx + 1) % dims;
    }
    let (nx, ny) = (shape[dx], shape[dy]);
    let n_actions = q.n_actions();
    // Best value and its action over every state, per (x, y) cell.
    let mut best = vec![(f64::NEG_INFINITY, 0usize); nx * ny];
    let mut idx = vec![0usize; dims];
    for s in 0..q.n_states() {
        let mut rest = s;
        for d in (0..dims).rev() {
            idx[d] = rest % shape[d];
            rest /= shape[d];
        }
        let row = q.row(s);
        let a = crate::agent::qtable::argmax(row);
        let cell = &mut best[idx[dx] * ny + idx[dy]];
        if row[a] > cell.0 {
            *cell = (row[a], a);
        }
    }
    let (lo, hi) = value_range(best.iter().map(|c| c.0));
    let xname = info.spec.obs_names.get(dx).copied().unwrap_or("x");
    let yname = info.spec.obs_names.get(dy).copied().unwrap_or("y");
    let block = panel(heading(
        info.heat_title,
        mode,
        format!("{xname} × {yname}"),
        q,
        area,
    ));
    let inner = block.inner(area);
    f.render_widget(block, area);
    let label_w = 7u16;
    let width = inner.width.saturating_sub(label_w) as usize;
    let legend_rows = (app.heat_mode == HeatMode::Greedy) as u16;
    let height = inner.height.saturating_sub(1 + legend_rows) as usize;
    if width == 0 || height == 0 {
        return;
    }
    // The table fills the panel: every column and half-row maps to a bin, so a small table
    // is drawn large and a large one sampled down.
    let cols = width;
    let greedy_glyphs = app.heat_mode == HeatMode::Greedy && height >= ny;
    let rows = height;
    let centres = |d: usize, i: usize| {
        info.centres
            .get(d)
            .and_then(|c| c.get(i))
            .copied()
            .unwrap_or(i as f64)
    };
    // (column, sub-row of `subs` per text row) to the cell's best value and action.
    let cell_at = |c: usize, sub: usize, subs: usize| -> (f64, usize) {
        let bx = (c * nx / cols).min(nx - 1);
        let by = (sub * ny / (rows * subs)).min(ny - 1);
        best[bx * ny + by]
    };
    let names = &info.spec.action_names;
    let mut lines = Vec::with_capacity(rows + 2);
    for r in 0..rows {
        // Velocity grows upward: the top text row holds the highest bins.
        let label = if r == 0 {
            short(centres(dy, ny - 1))
        } else if r == rows - 1 {
            short(centres(dy, 0))
        } else {
            String::new()
        };
        let mut spans = vec![Span::styled(
            format!("{label:>6} "),
            Style::default().fg(Color::DarkGray),
        )];
        for c in 0..cols {
            let span = if greedy_glyphs {
                let (_, a) = cell_at(c, rows - 1 - r, 1);
                Span::styled(
                    glyph(names.get(a).copied().unwrap_or("")).to_string(),
                    Style::default().fg(action_color(a, n_actions)),
                )
            } else {
                let (vt, at) = cell_at(c, 2 * (rows - 1 - r) + 1, 2);
                let (vb, ab) = cell_at(c, 2 * (rows - 1 - r), 2);
                let (fg, bg) = match app.heat_mode {
                    HeatMode::Value => (heat((vt - lo) / (hi - lo)), heat((vb - lo) / (hi - lo))),
                    // Too few rows for a glyph per bin: each half-row in its action's colour.
                    HeatMode::Greedy => (action_color(at, n_actions), action_color(ab, n_actions)),
                };
                Span::styled("▀", Style::default().fg(fg).bg(bg))
            };
            spans.push(span);
        }
        lines.push(Line::from(spans));
    }
    let left = short(centres(dx, 0));
    let right = short(centres(dx, nx - 1));
    let pad = cols.saturating_sub(left.len() + right.len() + xname.len() + 2);
    lines.push(Line::styled(
        format!("{:>7}{left} {xname}{}{right}", "", " ".repeat(pad)),
        Style::default().fg(Color::DarkGray),
    ));
    if app.heat_mode == HeatMode::Greedy && !greedy_glyphs {
        let mut legend = vec![Span::raw(format!("{:>7}", ""))];
        for (a, name) in names.iter().enumerate() {
            legend.push(Span::styled(
                "▀",
                Style::default().fg(action_color(a, n_actions)),
            ));
            legend.push(Span::styled(
                format!(" {name}  "),
                Style::default().fg(Color::Gray),
            ));
        }
        lines.push(Line::from(legend));
    }
    f.render_widget(Paragraph::new(lines), inner);
}

fn action_color(a: usize, n: usize) -> Color {
    const COLORS: [Color; 6] = [
        Color::LightBlue,
        Color::LightGreen,
        Color::LightRed,
        Color::LightYellow,
        Color::LightMagenta,
        Color::LightCyan,
    ];
    if n <= COLORS.len() {
        COLORS[a % COLORS.len()]
    } else {
        Color::White
    }
}

/// A grid world's table on its own map: the greedy arrow in each cell, coloured by value.
fn render_grid(
    f: &mut Frame,
    area: Rect,
    app: &App,
    q: &QTable,
    view: &View,
    names: &[&str],
    mode: &str,
) {
    let (rows, cols, tiles): (usize, usize, Vec<u8>) = match view {
        View::Grid(g) => (g.rows, g.cols, g.tiles.clone()),
        View::Taxi(_) => (5, 5, vec![b' '; 25]),
        _ => return,
    };
    let layout = app
        .info
        .as_ref()
        .map_or(StateLayout::None, |i| i.spec.states);
    let cells: Vec<Option<usize>> = (0..rows * cols)
        .map(|i| layout.state_at(i / cols, i % cols, app.view_a, app.view_b))
        .collect();
    let values: Vec<f64> = cells.iter().flatten().map(|&s| q.max(s)).collect();
    let (lo, hi) = value_range(values.into_iter());
    let held = match layout {
        StateLayout::Taxi => format!(
            "passenger {} · destination {}",
            ["R", "G", "Y", "B", "in taxi"][app.view_a % 5],
            ["R", "G", "Y", "B"][app.view_b % 4]
        ),
        StateLayout::Maze => format!("flag set {} (a)", app.view_a % 8),
        _ => String::new(),
    };
    let name = app.info.as_ref().map_or("Q-table", |i| i.heat_title);
    let block = panel(heading(name, mode, held, q, area));
    let inner = block.inner(area);
    f.render_widget(block, area);
    // Each cell grows to fill the panel: as wide and as tall as the map allows.
    let cw = (inner.width as usize / cols).clamp(1, 14);
    let ch = (inner.height as usize / rows).clamp(1, 5);
    let mut lines = Vec::new();
    for r in 0..rows {
        for line in 0..ch {
            let middle = line == ch / 2;
            let mut spans = Vec::new();
            for c in 0..cols {
                let tile = tiles[r * cols + c];
                let cell = cells[r * cols + c];
                let text = match cell {
                    None => "█".repeat(cw),
                    Some(_) if !middle => " ".repeat(cw),
                    Some(s) => {
                        let a = q.argmax(s);
                        let g = glyph(names.get(a).copied().unwrap_or(""));
                        let mark = match tile {
                            b'H' | b'C' => 'x',
                            b'G' => '◎',
                            _ => g,
                        };
                        let value = fmt::value(q.max(s));
                        let shown = match app.heat_mode {
                            HeatMode::Value if value.chars().count() < cw => value,
                            HeatMode::Value if cw >= 2 => mark.to_string(),
                            _ => mark.to_string(),
                        };
                        let w = shown.chars().count().min(cw);
                        let left = (cw - w) / 2;
                        format!("{}{shown}{}", " ".repeat(left), " ".repeat(cw - w - left))
                    }
                };
                let color = cell.map_or(Color::DarkGray, |s| heat((q.max(s) - lo) / (hi - lo)));
                spans.push(Span::styled(
                    text,
                    Style::default().fg(Color::Black).bg(color),
                ));
            }
            lines.push(Line::from(spans));
        }
    }
    f.render_widget(Paragraph::new(lines), inner);
}
