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

/// The lowest and highest of `values`; infinite both where there are none (nothing visited).
fn value_range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
        (lo.min(v), hi.max(v))
    });
    if lo > hi {
        return (f64::INFINITY, f64::INFINITY);
    }
    if hi - lo < 1e-12 {
        (lo, lo + 1.0)
    } else {
        (lo, hi)
    }
}

pub fn render(f: &mut Frame, area: Rect, app: &App) {
    let (Some(info), Some(q)) = (&app.info, &app.q) else {
        f.render_widget(
            Paragraph::new(if app.is_program() {
                "no table yet: your program shows one here with mon.table(Q)"
            } else {
                "waiting for the table..."
            })
            .wrap(ratatui::widgets::Wrap { trim: true })
            .block(panel(" Q-table ".into())),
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
        // The action view holds the policy against the book's: how many cells agree.
        let what = match app.heat_mode {
            HeatMode::Value => "sum x dealer card".to_string(),
            HeatMode::Greedy => {
                let (same, of) = super::blackjack_map::agreement(&info.spec.states, q);
                format!("{same}/{of} as Fig. 5.2")
            }
        };
        let block = panel(heading(info.heat_title, mode, what, q, app, area));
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

/// The panel's title: what it draws, what the view holds, and in the value view the whole
/// table's range of the shown value (min and max over every state, as `numpy` finds them in
/// the saved table); in the action view the actions' marks instead (the colours' key is the
/// line under the table).
fn heading(name: &str, mode: &str, what: String, q: &QTable, app: &App, area: Rect) -> String {
    let last = match app.heat_mode {
        HeatMode::Value => {
            let (lo, hi) = (0..q.n_states())
                .map(|s| q.max(s))
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
                    (lo.min(v), hi.max(v))
                });
            if lo <= hi {
                format!("table [{}, {}]", fmt::value(lo), fmt::value(hi))
            } else {
                String::new()
            }
        }
        HeatMode::Greedy => String::new(),
    };
    title(
        &[
            (9, name.to_string()),
            (5, mode.to_string()),
            (8, what),
            (4, last),
        ],
        area.width,
    )
}

/// The colour of a cell no episode has visited yet (its row still holds the start value in
/// every action): apart from every value's colour, so an unvisited corner never looks best.
const UNVISITED: Color = Color::Rgb(58, 58, 58);

/// Whether state `s`'s row has moved from the value the table started at.
fn visited(q: &QTable, s: usize, start: Option<f64>) -> bool {
    start.is_none_or(|v| q.row(s).iter().any(|&x| x != v))
}

/// The key under the table: in the value view the colours from low to high between the values
/// they stand for; in the action view each action's colour and mark; and the unvisited mark.
fn key_line(
    mode: HeatMode,
    names: &[&str],
    (lo, hi): (f64, f64),
    unvisited: bool,
    width: usize,
) -> Line<'static> {
    let grey = Style::default().fg(Color::Gray);
    let mut spans = Vec::new();
    let mut used = 0;
    // A column of air before the panel's border.
    let width = width.saturating_sub(1);
    match mode {
        // Nothing visited yet: no values to key, only the mark.
        HeatMode::Value if !lo.is_finite() || !hi.is_finite() => {}
        HeatMode::Value => {
            let (l, h) = (fmt::value(lo), fmt::value(hi));
            let n = width
                .saturating_sub(l.len() + h.len() + 2 + if unvisited { 13 } else { 0 })
                .clamp(2, 10);
            spans.push(Span::styled(format!("{l} "), grey));
            for i in 0..n {
                spans.push(Span::styled(
                    "█",
                    Style::default().fg(heat(i as f64 / (n - 1) as f64)),
                ));
            }
            spans.push(Span::styled(format!(" {h}"), grey));
            used += l.len() + h.len() + 2 + n;
        }
        HeatMode::Greedy => {
            for (a, name) in names.iter().enumerate() {
                let piece = format!("{} {name} ", glyph(name));
                if used + piece.chars().count() > width {
                    break;
                }
                used += piece.chars().count();
                spans.push(Span::styled(
                    piece,
                    Style::default().fg(action_color(a, names.len())),
                ));
            }
        }
    }
    if unvisited && used + 13 <= width {
        spans.push(Span::raw("  "));
        spans.push(Span::styled("█", Style::default().fg(UNVISITED)));
        spans.push(Span::styled(" unvisited", grey));
    }
    Line::from(spans)
}

/// A dimension's name in at most `w` characters: cut after a letter and marked (`veloc.`).
fn abbrev(name: &str, w: usize) -> String {
    if name.chars().count() <= w {
        return name.to_string();
    }
    let head: String = name.chars().take(w.saturating_sub(1)).collect();
    format!("{head}.")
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
    // Best value and its action over the visited states, per (x, y) cell: a cell no visited
    // state falls in is `None`.
    let mut best: Vec<Option<(f64, usize)>> = vec![None; nx * ny];
    let mut idx = vec![0usize; dims];
    for s in 0..q.n_states() {
        if !visited(q, s, info.q_start) {
            continue;
        }
        let mut rest = s;
        for d in (0..dims).rev() {
            idx[d] = rest % shape[d];
            rest /= shape[d];
        }
        let row = q.row(s);
        let a = crate::agent::qtable::argmax(row);
        let cell = &mut best[idx[dx] * ny + idx[dy]];
        if cell.is_none_or(|(v, _)| row[a] > v) {
            *cell = Some((row[a], a));
        }
    }
    let unvisited = best.iter().any(Option::is_none);
    let (lo, hi) = value_range(best.iter().flatten().map(|c| c.0));
    let xname = info.spec.obs_names.get(dx).copied().unwrap_or("x");
    let yname = info.spec.obs_names.get(dy).copied().unwrap_or("y");
    let block = panel(heading(
        info.heat_title,
        mode,
        format!("{xname} × {yname}"),
        q,
        app,
        area,
    ));
    let inner = block.inner(area);
    f.render_widget(block, area);
    let label_w = 7u16;
    let width = inner.width.saturating_sub(label_w) as usize;
    // Under the table: the x axis, then the key.
    let height = inner.height.saturating_sub(2) as usize;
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
    let cell_at = |c: usize, sub: usize, subs: usize| -> Option<(f64, usize)> {
        let bx = (c * nx / cols).min(nx - 1);
        let by = (sub * ny / (rows * subs)).min(ny - 1);
        best[bx * ny + by]
    };
    let colour = |cell: Option<(f64, usize)>| match (cell, app.heat_mode) {
        (None, _) => UNVISITED,
        (Some((v, _)), HeatMode::Value) => heat((v - lo) / (hi - lo)),
        (Some((_, a)), HeatMode::Greedy) => action_color(a, n_actions),
    };
    let names = &info.spec.action_names;
    let mut lines = Vec::with_capacity(rows + 2);
    for r in 0..rows {
        // Velocity grows upward: the top text row holds the highest bins; the y axis is
        // named in the middle row.
        let label = if r == 0 {
            short(centres(dy, ny - 1))
        } else if r == rows - 1 {
            short(centres(dy, 0))
        } else if r == rows / 2 {
            abbrev(yname, 6)
        } else {
            String::new()
        };
        let mut spans = vec![Span::styled(
            format!("{label:>6} "),
            Style::default().fg(Color::DarkGray),
        )];
        for c in 0..cols {
            let span = if greedy_glyphs {
                let cell = cell_at(c, rows - 1 - r, 1);
                let g = match cell {
                    Some((_, a)) => glyph(names.get(a).copied().unwrap_or("")),
                    None => '·',
                };
                Span::styled(g.to_string(), Style::default().fg(colour(cell)))
            } else {
                // Two bins a text row, in half blocks: each half in its own colour.
                let top = cell_at(c, 2 * (rows - 1 - r) + 1, 2);
                let bottom = cell_at(c, 2 * (rows - 1 - r), 2);
                Span::styled("▀", Style::default().fg(colour(top)).bg(colour(bottom)))
            };
            spans.push(span);
        }
        lines.push(Line::from(spans));
    }
    // The x axis: its first and last bins' centres, and its name.
    let left = short(centres(dx, 0));
    let right = short(centres(dx, nx - 1));
    let named = |n: &str| {
        let room = cols.saturating_sub(left.len() + right.len() + 2);
        // A program's table comes without its bins' centres: its axes count bins.
        let long = if info.centres.is_empty() {
            format!("{n} (bins)")
        } else {
            format!("{n} (bin centres)")
        };
        if long.chars().count() <= room {
            long
        } else {
            abbrev(n, room)
        }
    };
    let xlabel = named(xname);
    let pad = cols.saturating_sub(left.len() + right.len() + xlabel.chars().count() + 2);
    lines.push(Line::styled(
        format!("{:>7}{left} {xlabel}{}{right}", "", " ".repeat(pad)),
        Style::default().fg(Color::DarkGray),
    ));
    let mut key = vec![Span::raw(format!("{:>7}", ""))];
    key.extend(key_line(app.heat_mode, names, (lo, hi), unvisited, cols).spans);
    lines.push(Line::from(key));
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
    let start = app.info.as_ref().and_then(|i| i.q_start);
    let values: Vec<f64> = cells
        .iter()
        .flatten()
        .filter(|&&s| visited(q, s, start))
        .map(|&s| q.max(s))
        .collect();
    let unvisited = cells.iter().flatten().any(|&s| !visited(q, s, start));
    let (lo, hi) = value_range(values.into_iter());
    let held = match layout {
        StateLayout::Taxi => format!(
            "passenger {} → {} (a b)",
            ["R", "G", "Y", "B", "in taxi"][app.view_a % 5],
            ["R", "G", "Y", "B"][app.view_b % 4]
        ),
        StateLayout::Maze => format!("flag set {} (a)", app.view_a % 8),
        _ => String::new(),
    };
    let name = app.info.as_ref().map_or("Q-table", |i| i.heat_title);
    let block = panel(heading(name, mode, held, q, app, area));
    let inner = block.inner(area);
    f.render_widget(block, area);
    // Each cell grows to fill the panel: as wide and as tall as the map allows, a line kept
    // for the key where the panel has one to spare.
    let keyed = inner.height as usize > rows;
    let cw = (inner.width as usize / cols).clamp(1, 14);
    let ch = ((inner.height as usize - keyed as usize) / rows).clamp(1, 5);
    let mut lines = Vec::new();
    for r in 0..rows {
        for line in 0..ch {
            let middle = line == ch / 2;
            let mut spans = Vec::new();
            for c in 0..cols {
                let tile = tiles[r * cols + c];
                let cell = cells[r * cols + c];
                let seen = cell.is_some_and(|s| visited(q, s, start));
                let text = match cell {
                    None => "█".repeat(cw),
                    Some(_) if !middle => " ".repeat(cw),
                    Some(_) if !seen => {
                        let left = (cw - 1) / 2;
                        format!("{}·{}", " ".repeat(left), " ".repeat(cw - 1 - left))
                    }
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
                            _ => mark.to_string(),
                        };
                        let w = shown.chars().count().min(cw);
                        let left = (cw - w) / 2;
                        format!("{}{shown}{}", " ".repeat(left), " ".repeat(cw - w - left))
                    }
                };
                let color = match cell {
                    None => Color::DarkGray,
                    Some(_) if !seen => UNVISITED,
                    Some(s) => heat((q.max(s) - lo) / (hi - lo)),
                };
                let fg = if seen { Color::Black } else { Color::Gray };
                spans.push(Span::styled(text, Style::default().fg(fg).bg(color)));
            }
            lines.push(Line::from(spans));
        }
    }
    if keyed {
        // The cells are coloured by value in both views: the key is the colours'.
        lines.push(key_line(
            HeatMode::Value,
            names,
            (lo, hi),
            unvisited,
            inner.width as usize,
        ));
    }
    f.render_widget(Paragraph::new(lines), inner);
}
