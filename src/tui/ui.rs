//! The layout: header, return curve, schedules and parameters, Q-table and environment, and a
//! status line; fits 80x24 and uses a larger terminal's space.

use ratatui::Frame;
use ratatui::layout::{Alignment, Constraint, Layout, Rect};
use ratatui::style::{Color, Style};
use ratatui::text::Line;
use ratatui::widgets::Paragraph;

use super::app::App;
use super::keymap::HINTS;
use super::widgets::{
    env_view, fit, header, heatmap, help, loss_chart, params, result, reward_chart, schedule,
};

pub const MIN_WIDTH: u16 = 80;
pub const MIN_HEIGHT: u16 = 24;

pub fn draw(f: &mut Frame, app: &App) {
    let area = f.area();
    if area.width < MIN_WIDTH || area.height < MIN_HEIGHT {
        let msg = format!(
            "enlarge the terminal to at least {MIN_WIDTH}x{MIN_HEIGHT} (it is {}x{}); training goes on",
            area.width, area.height
        );
        // Wrapped over as many lines as it takes, in the middle: never cut.
        let width = area.width.max(1) as usize;
        let lines = msg.chars().count().div_ceil(width).max(1) as u16 + 1;
        let lines = lines.min(area.height);
        let y = area.height.saturating_sub(lines) / 2;
        f.render_widget(
            Paragraph::new(msg)
                .alignment(Alignment::Center)
                .wrap(ratatui::widgets::Wrap { trim: true }),
            Rect::new(area.x, area.y + y, area.width, lines),
        );
        return;
    }
    let [top_line, body, result_line, status, hints] = Layout::vertical([
        Constraint::Length(1),
        Constraint::Min(10),
        Constraint::Length(1),
        Constraint::Length(1),
        Constraint::Length(1),
    ])
    .areas(area);
    header::render(f, top_line, app);
    let [upper, lower] =
        Layout::vertical([Constraint::Percentage(52), Constraint::Percentage(48)]).areas(body);
    let [chart, side] =
        Layout::horizontal([Constraint::Percentage(62), Constraint::Percentage(38)]).areas(upper);
    // One line per parameter (a DQN has more than a table), borders included.
    let par_height = app.panel_len() as u16 + 3;
    let [sched, par] =
        Layout::vertical([Constraint::Min(4), Constraint::Length(par_height)]).areas(side);
    if loss_chart::has_loss(app) {
        let [ret, loss] =
            Layout::horizontal([Constraint::Percentage(68), Constraint::Percentage(32)])
                .areas(chart);
        reward_chart::render(f, ret, app);
        loss_chart::render(f, loss, app);
    } else {
        reward_chart::render(f, chart, app);
    }
    schedule::render(f, sched, app);
    params::render(f, par, app);
    let [heat, env] =
        Layout::horizontal([Constraint::Percentage(55), Constraint::Percentage(45)]).areas(lower);
    heatmap::render(f, heat, app);
    env_view::render(f, env, app);
    if let Some(failure) = &app.failed {
        // A failure is said whole, over the result and status lines.
        let both = Rect::new(area.x, result_line.y, area.width, 2);
        f.render_widget(
            Paragraph::new(format!(" the run stopped: {failure}"))
                .style(Style::default().fg(Color::LightRed))
                .wrap(ratatui::widgets::Wrap { trim: true }),
            both,
        );
    } else {
        result::render(f, result_line, app);
        render_status(f, status, app);
    }
    let pieces: Vec<(u8, String)> = HINTS
        .iter()
        .enumerate()
        .map(|(i, h)| (u8::MAX - i as u8, h.to_string()))
        .collect();
    f.render_widget(
        Paragraph::new(Line::styled(
            format!(" {}", fit(&pieces, " · ", hints.width as usize - 2)),
            Style::default().fg(Color::DarkGray),
        )),
        hints,
    );
    if app.help {
        help::render(f, area);
    }
}

/// The status line: the latest message, in whole parts.
fn render_status(f: &mut Frame, status: Rect, app: &App) {
    // A long message keeps its first parts whole rather than losing its end mid-number.
    let parts: Vec<(u8, String)> = app
        .status
        .split(" · ")
        .enumerate()
        .map(|(i, p)| (u8::MAX - i as u8, p.to_string()))
        .collect();
    let room = status.width as usize - 2;
    let mut message = fit(&parts, " · ", room);
    if message.is_empty() && !app.status.is_empty() {
        // One long sentence: cut between words.
        let mut cut = String::new();
        for word in app.status.split(' ') {
            if cut.chars().count() + word.chars().count() + 2 > room {
                break;
            }
            cut.push_str(word);
            cut.push(' ');
        }
        message = format!("{}…", cut.trim_end());
    }
    f.render_widget(
        Paragraph::new(Line::styled(
            format!(" {message}"),
            Style::default().fg(Color::Gray),
        )),
        status,
    );
}
