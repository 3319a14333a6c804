//! One line of results: once the run has ended, the final evaluation (mean return ± std,
//! success rate, mean length, Taxi's penalties) and a planner's V(start), iterations and
//! sweeps; while it runs, the latest periodic evaluation, shown until the next.

use ratatui::Frame;
use ratatui::layout::Rect;
use ratatui::style::{Color, Modifier, Style};
use ratatui::text::{Line, Span};
use ratatui::widgets::Paragraph;

use super::fit;
use crate::fmt;
use crate::train::EvalResult;
use crate::tui::app::App;

fn eval_pieces(e: &EvalResult, out: &mut Vec<(u8, String)>) {
    out.push((
        9,
        format!(
            "mean return {} ± {}",
            fmt::value(e.mean_return),
            fmt::value(e.std_return)
        ),
    ));
    out.push((8, format!("success {:.0}%", e.success_rate * 100.0)));
    // Taxi's penalties say more than its length: they are kept longer.
    out.push((6, format!("length {}", fmt::value(e.mean_length))));
    if let Some(p) = e.penalties_per_episode {
        out.push((7, format!("penalties {}", fmt::value(p))));
    }
    if e.cut_at_max_steps > 0 {
        out.push((
            4,
            format!("{} cut at max steps", fmt::count(e.cut_at_max_steps)),
        ));
    }
}

pub fn render(f: &mut Frame, area: Rect, app: &App) {
    let mut pieces: Vec<(u8, String)> = Vec::new();
    let head = if app.is_program() {
        program_pieces(app, &mut pieces)
    } else if let Some(s) = &app.finished {
        if let Some(p) = &s.planning {
            // The plan's value first, then its test's return and success, then its counts.
            pieces.push((9, format!("V(start) {}", fmt::value(p.v_start))));
            pieces.push((4, format!("{} iterations", fmt::count(p.iterations))));
            pieces.push((2, format!("{} sweeps", fmt::count(p.sweeps))));
            if !p.converged {
                pieces.push((8, "not converged".into()));
            }
        }
        match &s.eval {
            Some(e) if e.stopped => {
                pieces.push((9, e.stopped_text().unwrap_or_default()));
                pieces.push((5, "not a result".into()));
            }
            Some(e) => {
                let mut test = vec![(9, format!("test {} ep", fmt::count(e.episodes)))];
                eval_pieces(e, &mut test);
                // Under a plan's V(start): the test comes after it.
                let less = s.planning.is_some() as u8;
                pieces.extend(test.into_iter().map(|(p, t)| (p - less, t)));
            }
            None => {
                if let Some(m) = s.train_mean_return_last100 {
                    pieces.push((9, format!("training mean(100) {}", fmt::value(m))));
                }
            }
        }
        if s.eval.as_ref().is_some_and(|e| e.stopped) {
            "stopped"
        } else {
            "final"
        }
    } else if let Some(p) = &app.last_eval {
        pieces.push((9, format!("at ep {}", fmt::count(p.episode))));
        eval_pieces(&p.result, &mut pieces);
        if let Some(r) = p.q_rmse {
            pieces.push((3, format!("Q rmse {}", fmt::value(r))));
        }
        "eval"
    } else {
        pieces.push((1, "the policy is tested when the run ends".into()));
        "result"
    };
    let width = (area.width as usize).saturating_sub(head.len() + 4);
    let line = Line::from(vec![
        Span::styled(
            format!(" {head} "),
            Style::default()
                .fg(Color::Cyan)
                .add_modifier(Modifier::BOLD),
        ),
        Span::raw(fit(&pieces, " · ", width)),
    ]);
    f.render_widget(Paragraph::new(line), area);
}

/// A program's run has no test of rltui's: its own figures, and how it ended.
fn program_pieces(app: &App, pieces: &mut Vec<(u8, String)>) -> &'static str {
    let p = app.progress.as_ref();
    if let Some(ended) = app.finished.as_ref().and_then(|s| s.program.as_ref()) {
        pieces.push((9, format!("the program {}", ended.ended)));
        if !ended.problems.is_empty() {
            pieces.push((
                7,
                format!("{} problems (summary.json)", ended.problems.len()),
            ));
        }
    }
    if let Some(m) = p.and_then(|p| p.mean_last100) {
        pieces.push((8, format!("mean(100) {}", fmt::value(m))));
    }
    if let Some(r) = p.and_then(|p| p.last_return) {
        pieces.push((6, format!("last return {}", fmt::value(r))));
    }
    if let Some(p) = p.filter(|p| p.steps_per_s > 0.0) {
        pieces.push((4, format!("{} steps/s", fmt::rate(p.steps_per_s))));
    }
    if app.finished.is_some() {
        "final"
    } else if p.is_some_and(|p| p.episodes > 0) {
        "program"
    } else {
        pieces.push((9, "waiting for the program's first episode".into()));
        "program"
    }
}
