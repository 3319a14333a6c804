//! Epsilon (and alpha, when it is scheduled) over training, with the current values, and the
//! rates training itself reaches (pauses, pacing and the finished state not counted).

use ratatui::Frame;
use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::style::{Color, Style};
use ratatui::text::{Line, Span};
use ratatui::widgets::{Axis, Chart, Paragraph};

use super::{braille_line, fit, panel, title};
use crate::fmt;
use crate::train::Pace;
use crate::tui::app::App;

pub fn render(f: &mut Frame, area: Rect, app: &App) {
    let (eps, alpha, gamma) = app
        .progress
        .as_ref()
        .map_or((0.0, 0.0, 0.0), |p| (p.epsilon, p.alpha, p.gamma));
    let pts = app.history.points();
    let alpha_moves = pts.windows(2).any(|w| w[0].alpha != w[1].alpha);
    let block = panel(title(
        &[
            (9, format!("ε {}", fmt::value(eps))),
            (8, format!("α {}", fmt::value(alpha))),
            (7, format!("γ {}", fmt::value(gamma))),
        ],
        area.width,
    ));
    let inner = block.inner(area);
    f.render_widget(block, area);
    let [curve, legend, text] = Layout::vertical([
        Constraint::Min(1),
        Constraint::Length(1),
        Constraint::Length(1),
    ])
    .areas(inner);
    let e: Vec<(f64, f64)> = pts.iter().map(|p| (p.episode as f64, p.epsilon)).collect();
    let a: Vec<(f64, f64)> = pts.iter().map(|p| (p.episode as f64, p.alpha)).collect();
    let x1 = e.last().map_or(1.0, |p| p.0).max(1.0);
    let mut datasets = vec![braille_line(&e, Color::Cyan)];
    if alpha_moves {
        datasets.push(braille_line(&a, Color::Magenta));
    }
    let chart = Chart::new(datasets)
        .x_axis(Axis::default().bounds([0.0, x1]))
        .y_axis(
            Axis::default()
                .bounds([0.0, 1.0])
                .labels(["0", "1"])
                .style(Style::default().fg(Color::DarkGray)),
        )
        .legend_position(None);
    f.render_widget(chart, curve);
    let mut spans = vec![
        Span::styled("━", Style::default().fg(Color::Cyan)),
        Span::styled(" epsilon  ", Style::default().fg(Color::Gray)),
    ];
    if alpha_moves {
        spans.push(Span::styled("━", Style::default().fg(Color::Magenta)));
        spans.push(Span::styled(" alpha", Style::default().fg(Color::Gray)));
    }
    f.render_widget(Paragraph::new(Line::from(spans)), legend);
    let (sps, eps_rate) = app.train_rates();
    let mut pieces = vec![
        (9, format!("trains at {} steps/s", fmt::rate(sps))),
        (7, format!("{} ep/s", fmt::rate(eps_rate))),
    ];
    if let Some(p) = &app.progress
        && p.pace != Pace::Max
    {
        pieces.push((8, format!("paced to {}", p.pace.label())));
    }
    f.render_widget(
        Paragraph::new(fit(&pieces, " · ", (text.width as usize).saturating_sub(1))),
        text,
    );
}
