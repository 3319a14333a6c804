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
    use crate::param::Param;
    let (eps, alpha, gamma) = app
        .progress
        .as_ref()
        .map_or((0.0, 0.0, 0.0), |p| (p.epsilon, p.alpha, p.gamma));
    // Only what this agent takes: a planner has no rate nor exploration, REINFORCE's softmax
    // no epsilon, a Monte Carlo average no step size.
    let pts = app.history.points();
    // A program's own names: its rate and exploration are what it declared or reports.
    let program = app.is_program();
    let declared = |names: &[&str]| {
        app.info
            .as_ref()
            .and_then(|i| i.params.iter().find(|s| names.contains(&s.param.name())))
            .map(|s| s.label)
    };
    let (has_eps, has_alpha) = if program {
        (
            declared(&["epsilon", "exploration_rate", "eps"]).is_some()
                || pts.iter().any(|p| p.epsilon != 0.0),
            declared(&["alpha", "learning_rate", "lr"]).is_some()
                || pts.iter().any(|p| p.alpha != 0.0),
        )
    } else {
        (app.has_param(Param::Epsilon), app.has_param(Param::Alpha))
    };
    let rate = if program {
        declared(&["learning_rate", "lr"]).unwrap_or("α")
    } else {
        app.info
            .as_ref()
            .and_then(|i| i.params.iter().find(|s| s.param == Param::Alpha))
            .map_or("α", |s| if s.label == "alpha" { "α" } else { s.label })
    };
    let alpha_moves = has_alpha && pts.windows(2).any(|w| w[0].alpha != w[1].alpha);
    let mut pieces = Vec::new();
    if has_eps {
        pieces.push((9, format!("ε {}", fmt::value(eps))));
    }
    if has_alpha {
        pieces.push((8, format!("{rate} {}", fmt::value(alpha))));
    }
    if !program || declared(&["gamma", "discount"]).is_some() {
        pieces.push((7, format!("γ {}", fmt::value(gamma))));
    }
    let block = panel(title(&pieces, area.width));
    let inner = block.inner(area);
    f.render_widget(block, area);
    let [curve, legend, text] = Layout::vertical([
        Constraint::Min(1),
        Constraint::Length(1),
        Constraint::Length(1),
    ])
    .areas(inner);
    let e = super::drawable_points(pts.iter().map(|p| (p.episode as f64, p.epsilon)));
    let a = super::drawable_points(pts.iter().map(|p| (p.episode as f64, p.alpha)));
    let x1 = e.last().map_or(1.0, |p| p.0).max(1.0);
    let mut datasets = Vec::new();
    if has_eps {
        datasets.push(braille_line(&e, Color::Cyan));
    }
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
    let mut spans = Vec::new();
    if has_eps {
        spans.push(Span::styled("━", Style::default().fg(Color::Cyan)));
        spans.push(Span::styled(" epsilon  ", Style::default().fg(Color::Gray)));
    }
    if alpha_moves {
        spans.push(Span::styled("━", Style::default().fg(Color::Magenta)));
        spans.push(Span::styled(
            format!(" {}", if rate == "α" { "alpha" } else { rate }),
            Style::default().fg(Color::Gray),
        ));
    }
    if spans.is_empty() {
        let pieces = if has_alpha {
            vec![
                (9, format!("{rate} constant")),
                (5, "nothing scheduled".into()),
            ]
        } else {
            vec![(9, "nothing is scheduled".to_string())]
        };
        let what = fit(&pieces, " · ", (legend.width as usize).saturating_sub(1));
        spans.push(Span::styled(what, Style::default().fg(Color::DarkGray)));
    }
    f.render_widget(Paragraph::new(Line::from(spans)), legend);
    if !has_eps && !has_alpha && !program {
        // A planner: it solved the model, it trains no steps.
        f.render_widget(
            Paragraph::new("a plan: no training steps").style(Style::default().fg(Color::Gray)),
            text,
        );
        return;
    }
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
