//! The layout: header, return curve, schedules and parameters, Q-table and environment, and a
//! status line; fits 80x24 and uses a larger terminal's space.

use ratatui::Frame;
use ratatui::layout::{Alignment, Constraint, Layout, Rect};
use ratatui::style::{Color, Style};
use ratatui::text::Line;
use ratatui::widgets::Paragraph;

use super::app::App;
use super::keymap::{HINTS, PROGRAM_HINTS};
use super::widgets::{
    env_view, fit, header, heatmap, help, log_panel, loss_chart, params, result, reward_chart,
    schedule,
};

pub const MIN_WIDTH: u16 = 80;
pub const MIN_HEIGHT: u16 = 24;

/// The screen `app` draws on a `w` x `h` terminal, as text, a line per row: what the screen
/// tests read (with a test backend, no terminal).
pub fn screen_text(app: &App, w: u16, h: u16) -> String {
    let backend = ratatui::backend::TestBackend::new(w, h);
    let mut t = ratatui::Terminal::new(backend).expect("a test backend always starts");
    t.draw(|f| draw(f, app))
        .expect("a test backend always draws");
    let buf = t.backend().buffer();
    (0..h)
        .map(|y| (0..w).map(|x| buf[(x, y)].symbol()).collect::<String>())
        .collect::<Vec<_>>()
        .join("\n")
}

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
    if app.show_log {
        log_panel::render(f, lower, app);
    } else {
        let [heat, env] =
            Layout::horizontal([Constraint::Percentage(55), Constraint::Percentage(45)])
                .areas(lower);
        heatmap::render(f, heat, app);
        env_view::render(f, env, app);
    }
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
    let hints_of = if app.is_program() {
        PROGRAM_HINTS
    } else {
        HINTS
    };
    let pieces: Vec<(u8, String)> = hints_of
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
        message = shorten_longest_word(&app.status, room).unwrap_or_default();
    }
    if message.is_empty() && !app.status.is_empty() {
        // One long sentence: cut between words, a path among them shortened in its middle
        // to a third of the line first, so the words after it are not all lost.
        let most = (room / 3).max(12);
        let mut cut = String::new();
        for word in app.status.split(' ') {
            let word = crate::fmt::middle(word, most);
            if cut.chars().count() + word.chars().count() + 2 > room {
                break;
            }
            cut.push_str(&word);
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

/// `text` in `room` columns by shortening its longest word (a deep folder's path) in the
/// middle, so the sentence around it stays whole: `waiting for /home/…/runs/x to appear`.
/// None where that word would have to shrink below 12 characters.
fn shorten_longest_word(text: &str, room: usize) -> Option<String> {
    let len = text.chars().count();
    if len <= room {
        return Some(text.to_string());
    }
    let over = len - room;
    let longest = text.split(' ').max_by_key(|w| w.chars().count())?;
    let keep = longest.chars().count().checked_sub(over)?;
    if keep < 12 {
        return None;
    }
    Some(text.replacen(longest, &crate::fmt::middle(longest, keep), 1))
}

#[cfg(test)]
mod tests {
    #[test]
    fn a_long_path_in_the_status_is_shortened_in_the_middle() {
        let text = "waiting for /a/very/deep/folder/of/a/user/runs/later to appear";
        let got = super::shorten_longest_word(text, 40).unwrap();
        assert_eq!(got.chars().count(), 40, "{got}");
        assert!(
            got.starts_with("waiting for /a/") && got.ends_with("later to appear"),
            "{got}"
        );
        assert!(super::shorten_longest_word(text, 20).is_none());
    }
}
