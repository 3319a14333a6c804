//! The `rltui watch` screen over a log folder, drawn once as SVG (for docs/screens/):
//! `cargo run --release --example watch_screenshot -- LOGDIR OUT.svg [COLSxROWS] [KEYS]`,
//! KEYS being the keys pressed first, as characters: `j` down, `l` right, `o` enter, `.`
//! more smoothing.

use anyhow::{Context, Result, bail};
use ratatui::crossterm::event::{KeyCode, KeyEvent};
use rltui::watch::{LogWatch, STALE_AFTER};

fn main() -> Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [dir, out, rest @ ..] = args.as_slice() else {
        bail!("usage: watch_screenshot LOGDIR OUT.svg [COLSxROWS] [KEYS]");
    };
    let (w, h) = match rest.first() {
        Some(size) => {
            let (w, h) = size
                .split_once('x')
                .context("the size is COLSxROWS, such as 120x40")?;
            (w.parse()?, h.parse()?)
        }
        None => (120u16, 40u16),
    };
    let mut watch = LogWatch::new(&[dir.into()], STALE_AFTER);
    watch.poll();
    while watch.reading > 0 {
        watch.poll();
    }
    let mut terminal = ratatui::Terminal::new(ratatui::backend::TestBackend::new(w, h))?;
    // A first draw lays out the table, so the curves of the rows in view are made.
    terminal.draw(|f| rltui::watch::log_draw::draw(f, &watch))?;
    for c in rest.get(1).map_or("", |k| k.as_str()).chars() {
        let code = match c {
            'j' => KeyCode::Down,
            'k' => KeyCode::Up,
            'l' => KeyCode::Right,
            'h' => KeyCode::Left,
            'o' => KeyCode::Enter,
            c => KeyCode::Char(c),
        };
        watch.on_key(KeyEvent::from(code));
    }
    watch.refresh();
    terminal.draw(|f| rltui::watch::log_draw::draw(f, &watch))?;
    std::fs::write(out, rltui::tui::svg::to_svg(terminal.backend().buffer()))?;
    Ok(())
}
