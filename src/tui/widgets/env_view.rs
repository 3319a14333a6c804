//! The environment at human speed: a greedy episode with the current table, replayed frame by
//! frame. Grid worlds and the taxi as coloured text, the cart, the car and the arm on a canvas.

use ratatui::Frame;
use ratatui::layout::Rect;
use ratatui::style::{Color, Modifier, Style};
use ratatui::symbols::Marker;
use ratatui::text::{Line, Span};
use ratatui::widgets::Paragraph;
use ratatui::widgets::canvas::{Canvas, Circle, Line as CLine, Points, Rectangle};

use super::{panel, title};
use crate::env::{GridView, StateLayout, TaxiView, View};
use crate::fmt;
use crate::train::RunState;
use crate::tui::app::App;

/// What the panel shows: the training episode (at a watching pace), a greedy replay of a
/// recent table, or the final policy once the run has ended.
fn heading(app: &App) -> Vec<(u8, String)> {
    if app.shows_training()
        && let Some(live) = &app.anim.live
    {
        let mut out = vec![
            (9, format!("training episode {}", fmt::count(live.episode))),
            (6, format!("step {}", fmt::count(live.step))),
            (7, format!("ε {}", fmt::value(live.epsilon))),
        ];
        match live.explored {
            Some(true) => out.push((8, "explored".into())),
            Some(false) => out.push((8, "greedy move".into())),
            None => {}
        }
        out.push((5, format!("return {}", fmt::value(live.ret))));
        return out;
    }
    let r = &app.anim.replay;
    let n = r.frames.len();
    if n <= 1 {
        // Nothing played yet, or a run followed through its folder (no replays there).
        return vec![(9, "environment".into())];
    }
    let at = format!("{}/{}", (app.anim.frame + 1).min(n), n);
    let running = app.state() == RunState::Running;
    let mut out = if r.final_policy {
        vec![(9, "final policy".to_string())]
    } else {
        vec![
            (9, "greedy replay".to_string()),
            (7, format!("table of ep {}", fmt::count(r.episode))),
        ]
    };
    out.push((8, format!("step {at}")));
    if n > 1 {
        out.push((6, format!("return {}", fmt::value(r.ret))));
    }
    if r.success && app.anim.frame + 1 >= n {
        out.push((8, "goal reached".into()));
    }
    out.push((3, format!("{} fps", app.anim.fps(running))));
    if r.final_policy {
        out.push((4, "r: another".into()));
    }
    out
}

pub fn render(f: &mut Frame, area: Rect, app: &App) {
    let block = panel(title(&heading(app), area.width));
    let Some(view) = app.current_frame() else {
        f.render_widget(
            Paragraph::new("waiting for an episode...").block(block),
            area,
        );
        return;
    };
    match view {
        View::Grid(g) => {
            let inner = block.inner(area);
            let maze = app
                .info
                .as_ref()
                .is_some_and(|i| i.spec.states == StateLayout::Maze);
            f.render_widget(
                Paragraph::new(grid_lines(g, maze, inner)).block(block),
                area,
            )
        }
        View::Taxi(t) => {
            let mut lines = taxi_lines(t);
            // Beside the map, what its colours say and how the episode stands: at 80
            // columns the title has room for neither. A line that does not fit is left out
            // whole (a column of air kept before the border).
            let room = (block.inner(area).width as usize).saturating_sub(11 + 2 + 1);
            for (line, text) in lines.iter_mut().zip(taxi_side(app, t)) {
                let text = if text.chars().count() <= room {
                    text
                } else {
                    match text.strip_prefix("episode ") {
                        Some(short) if short.chars().count() <= room => short.to_string(),
                        _ => String::new(),
                    }
                };
                line.spans.push(Span::styled(
                    format!("  {text}"),
                    Style::default().fg(Color::Gray),
                ));
            }
            f.render_widget(Paragraph::new(lines).block(block), area)
        }
        View::Blackjack {
            player,
            dealer,
            player_sum,
            dealer_sum,
        } => f.render_widget(
            Paragraph::new(blackjack_lines(player, dealer, *player_sum, *dealer_sum)).block(block),
            area,
        ),
        View::CartPole {
            x,
            theta,
            x_threshold,
            ..
        } => {
            let (x, theta, lim) = (*x, *theta, *x_threshold);
            let canvas = Canvas::default()
                .block(block)
                .marker(Marker::Braille)
                .x_bounds([-lim * 1.25, lim * 1.25])
                .y_bounds([-0.4, 1.3])
                .paint(move |ctx| {
                    ctx.draw(&CLine::new(-lim, 0.0, lim, 0.0, Color::DarkGray));
                    ctx.draw(&CLine::new(-lim, -0.1, -lim, 0.1, Color::Red));
                    ctx.draw(&CLine::new(lim, -0.1, lim, 0.1, Color::Red));
                    ctx.draw(&Rectangle {
                        x: x - 0.25,
                        y: 0.0,
                        width: 0.5,
                        height: 0.15,
                        color: Color::Yellow,
                    });
                    let (tx, ty) = (x + theta.sin(), 0.15 + theta.cos());
                    ctx.draw(&CLine::new(x, 0.15, tx, ty, Color::LightBlue));
                });
            f.render_widget(canvas, area);
        }
        View::MountainCar {
            position,
            min,
            max,
            goal,
            ..
        } => {
            let (p, lo, hi, goal) = (*position, *min, *max, *goal);
            let height = |x: f64| (3.0 * x).sin() * 0.45 + 0.55;
            let hill: Vec<(f64, f64)> = (0..=200)
                .map(|i| {
                    let x = lo + (hi - lo) * i as f64 / 200.0;
                    (x, height(x))
                })
                .collect();
            let canvas = Canvas::default()
                .block(block)
                .marker(Marker::Braille)
                .x_bounds([lo, hi])
                .y_bounds([0.0, 1.15])
                .paint(move |ctx| {
                    ctx.draw(&Points {
                        coords: &hill,
                        color: Color::DarkGray,
                    });
                    let gy = height(goal);
                    ctx.draw(&CLine::new(goal, gy, goal, gy + 0.15, Color::White));
                    ctx.draw(&CLine::new(
                        goal,
                        gy + 0.15,
                        goal + 0.06,
                        gy + 0.12,
                        Color::Red,
                    ));
                    ctx.draw(&Circle {
                        x: p,
                        y: height(p) + 0.04,
                        radius: 0.03,
                        color: Color::Yellow,
                    });
                });
            f.render_widget(canvas, area);
        }
        View::Acrobot {
            theta1,
            theta2,
            link1,
            link2,
        } => {
            let (t1, t2, l1, l2) = (*theta1, *theta2, *link1, *link2);
            let canvas = Canvas::default()
                .block(block)
                .marker(Marker::Braille)
                .x_bounds([-2.3, 2.3])
                .y_bounds([-2.3, 2.3])
                .paint(move |ctx| {
                    ctx.draw(&CLine::new(-2.2, 1.0, 2.2, 1.0, Color::DarkGray));
                    let (x1, y1) = (l1 * t1.sin(), -l1 * t1.cos());
                    let (x2, y2) = (x1 + l2 * (t1 + t2).sin(), y1 - l2 * (t1 + t2).cos());
                    ctx.draw(&CLine::new(0.0, 0.0, x1, y1, Color::LightBlue));
                    ctx.draw(&CLine::new(x1, y1, x2, y2, Color::LightGreen));
                    ctx.draw(&Circle {
                        x: x1,
                        y: y1,
                        radius: 0.06,
                        color: Color::Yellow,
                    });
                });
            f.render_widget(canvas, area);
        }
    }
}

/// A tile's look. `F` is a flag in the Maze (which has walls) and frozen ice in FrozenLake.
fn tile_style(t: u8, maze: bool) -> (char, Style) {
    match t {
        b'F' if !maze => ('·', Style::default().fg(Color::Cyan)),
        b'H' => ('○', Style::default().fg(Color::Blue)),
        b'C' => ('▒', Style::default().fg(Color::Red)),
        b'G' => (
            '◎',
            Style::default()
                .fg(Color::Green)
                .add_modifier(Modifier::BOLD),
        ),
        b'S' => ('S', Style::default().fg(Color::DarkGray)),
        b'W' => ('█', Style::default().fg(Color::Gray)),
        b'F' => ('⚑', Style::default().fg(Color::Red)),
        _ => ('·', Style::default().fg(Color::DarkGray)),
    }
}

/// A grid world as large as the panel allows: each cell `cw` characters wide and `ch` rows
/// tall, its mark in the middle.
/// `maze`: the Maze's `F` is a flag, FrozenLake's frozen ice.
fn grid_lines(g: &GridView, maze: bool, area: Rect) -> Vec<Line<'static>> {
    let cw = (area.width as usize / g.cols.max(1)).clamp(2, 8);
    let ch = (area.height as usize / g.rows.max(1)).clamp(1, 4);
    let mut lines = Vec::with_capacity(g.rows * ch);
    for r in 0..g.rows {
        for sub in 0..ch {
            let middle = sub == ch / 2;
            let spans: Vec<Span> = (0..g.cols)
                .map(|c| {
                    let (mark, style) = if (r, c) == g.agent {
                        (
                            '●',
                            Style::default()
                                .fg(Color::Yellow)
                                .add_modifier(Modifier::BOLD),
                        )
                    } else if g.collected.contains(&(r, c)) {
                        ('✓', Style::default().fg(Color::Green))
                    } else {
                        tile_style(g.tile(r, c), maze)
                    };
                    // Walls fill their cell; anything else shows its mark once, centred.
                    let text = if g.tile(r, c) == b'W' && (r, c) != g.agent {
                        "█".repeat(cw)
                    } else if middle {
                        let left = (cw - 1) / 2;
                        format!("{}{mark}{}", " ".repeat(left), " ".repeat(cw - 1 - left))
                    } else {
                        " ".repeat(cw)
                    };
                    Span::styled(text, style)
                })
                .collect();
            lines.push(Line::from(spans));
        }
    }
    lines
}

/// The two hands as cards (`A` for an ace), each with its sum; a bust sum in red.
fn blackjack_lines(player: &[u8], dealer: &[u8], p: u32, d: u32) -> Vec<Line<'static>> {
    let cards = |hand: &[u8]| -> String {
        hand.iter()
            .map(|&c| {
                if c == 1 {
                    "A".to_string()
                } else {
                    c.to_string()
                }
            })
            .map(|c| format!("[{c:>2}]"))
            .collect::<Vec<_>>()
            .join(" ")
    };
    let sum = |s: u32| {
        let style = if s > 21 {
            Style::default().fg(Color::Red).add_modifier(Modifier::BOLD)
        } else {
            Style::default().add_modifier(Modifier::BOLD)
        };
        Span::styled(format!("{s}"), style)
    };
    vec![
        Line::from(vec![
            Span::raw("dealer  "),
            Span::raw(cards(dealer)),
            Span::raw("  "),
            sum(d),
        ]),
        Line::from(""),
        Line::from(vec![
            Span::raw("player  "),
            Span::raw(cards(player)),
            Span::raw("  "),
            sum(p),
        ]),
    ]
}

/// The lines beside the taxi's map: the passenger and the destination by name, the step and
/// the return so far, and how the episode ended once its last frame is on screen.
fn taxi_side(app: &App, t: &TaxiView) -> Vec<String> {
    const NAMES: [&str; 4] = ["R", "G", "Y", "B"];
    let passenger = match t.passenger {
        4 => "in the taxi".to_string(),
        p => format!("at {}", NAMES.get(p).copied().unwrap_or("?")),
    };
    let mut side = vec![
        String::new(),
        format!("passenger {passenger}"),
        format!(
            "destination {}",
            NAMES.get(t.destination).copied().unwrap_or("?")
        ),
    ];
    if app.shows_training()
        && let Some(live) = &app.anim.live
    {
        side.push(format!("step {}", fmt::count(live.step)));
        side.push(format!("return {}", fmt::value(live.ret)));
        return side;
    }
    let r = &app.anim.replay;
    let n = r.frames.len();
    if n > 1 {
        let at = (app.anim.frame + 1).min(n);
        side.push(format!("step {at}/{n}"));
        side.push(format!("episode return {}", fmt::value(r.ret)));
        if at >= n {
            side.push(
                if r.success {
                    "delivered"
                } else {
                    "not delivered"
                }
                .to_string(),
            );
        }
    }
    side
}

fn taxi_lines(t: &TaxiView) -> Vec<Line<'static>> {
    t.map
        .iter()
        .enumerate()
        .map(|(i, row)| {
            let spans: Vec<Span> = row
                .chars()
                .enumerate()
                .map(|(j, ch)| {
                    let cell = (i >= 1 && j % 2 == 1).then(|| (i - 1, (j - 1) / 2));
                    let mut style = Style::default().fg(Color::DarkGray);
                    let mut ch = ch;
                    if let Some(cell) = cell {
                        if t.passenger < 4 && cell == t.landmarks[t.passenger] {
                            style = Style::default()
                                .fg(Color::Blue)
                                .add_modifier(Modifier::BOLD);
                        }
                        if cell == t.landmarks[t.destination] {
                            style = style.fg(Color::Magenta).add_modifier(Modifier::BOLD);
                        }
                        if cell == (t.row, t.col) {
                            let bg = if t.passenger == 4 {
                                Color::Green
                            } else {
                                Color::Yellow
                            };
                            style = Style::default().fg(Color::Black).bg(bg);
                            if ch == ' ' {
                                ch = if t.passenger == 4 { '▣' } else { '□' };
                            }
                        }
                    } else if ch == '|' {
                        style = Style::default().fg(Color::White);
                    }
                    Span::styled(ch.to_string(), style)
                })
                .collect();
            Line::from(spans)
        })
        .collect()
}
