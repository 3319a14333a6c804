//! Epsilon (and alpha, when it is scheduled) over training, with the current values.

use ratatui::Frame;
use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::style::{Color, Style};
use ratatui::text::Line;
use ratatui::widgets::{Axis, Chart, Paragraph};

use super::{braille_line, panel};
use crate::bench::human;
use crate::tui::app::App;

pub fn render(f: &mut Frame, area: Rect, app: &App) {
    let (eps, alpha, gamma, sps) = app.progress.as_ref().map_or((0.0, 0.0, 0.0, 0.0), |p| {
        (p.epsilon, p.alpha, p.gamma, p.steps_per_s)
    });
    let block = panel(format!(
        " epsilon {eps:.3} · alpha {alpha:.3} · γ {gamma:.3} "
    ));
    let inner = block.inner(area);
    f.render_widget(block, area);
    let [curve, text] = Layout::vertical([Constraint::Min(2), Constraint::Length(1)]).areas(inner);
    let pts = app.history.points();
    let e: Vec<(f64, f64)> = pts.iter().map(|p| (p.episode as f64, p.epsilon)).collect();
    let a: Vec<(f64, f64)> = pts.iter().map(|p| (p.episode as f64, p.alpha)).collect();
    let alpha_moves = pts.windows(2).any(|w| w[0].alpha != w[1].alpha);
    let x0 = e.first().map_or(0.0, |p| p.0);
    let x1 = e.last().map_or(1.0, |p| p.0).max(x0 + 1.0);
    let mut datasets = vec![braille_line(&e, Color::Cyan).name("epsilon")];
    if alpha_moves {
        datasets.push(braille_line(&a, Color::Magenta).name("alpha"));
    }
    let chart = Chart::new(datasets)
        .x_axis(Axis::default().bounds([x0, x1]))
        .y_axis(
            Axis::default()
                .bounds([0.0, 1.0])
                .labels(["0", "1"])
                .style(Style::default().fg(Color::DarkGray)),
        )
        .legend_position(None);
    f.render_widget(chart, curve);
    let eps_rate = app.progress.as_ref().map_or(0.0, |p| {
        if p.wall_s > 0.0 {
            p.episodes as f64 / p.wall_s
        } else {
            0.0
        }
    });
    f.render_widget(
        Paragraph::new(Line::from(format!(
            "steps/s {}  episodes/s {}",
            human(sps),
            human(eps_rate)
        ))),
        text,
    );
}
