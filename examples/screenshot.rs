//! The README's picture of the screen, drawn by the program itself from a real run: trains a
//! preset at full speed with the screen's worker, draws the finished screen into an in-memory
//! terminal and writes it as SVG.
//!
//!     cargo run --release --example screenshot -- mountaincar_q docs/screen.svg 120x40

use anyhow::{Context, Result, bail};
use rltui::config::{Overrides, Source, load};

fn main() -> Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (preset, out) = match args.as_slice() {
        [p, o] | [p, o, _] => (p.as_str(), o.as_str()),
        _ => bail!("usage: screenshot PRESET OUT.svg [COLSxROWS]"),
    };
    let (w, h) = match args.get(2) {
        Some(size) => {
            let (w, h) = size
                .split_once('x')
                .context("the size is COLSxROWS, such as 120x40")?;
            (w.parse()?, h.parse()?)
        }
        None => (120u16, 40u16),
    };
    let config = load(Source::Preset(preset), &Overrides::default())?;
    // The run goes where a person's would (`runs/<preset>-<time>`, as the screen says), in
    // a scratch folder removed afterwards.
    let out = std::path::absolute(out)?;
    let scratch = std::env::temp_dir().join(format!("rltui-screenshot-{}", std::process::id()));
    std::fs::create_dir_all(&scratch)?;
    std::env::set_current_dir(&scratch)?;
    let run = rltui::io::RunDir::create(&rltui::io::RunDir::default_path(&config.name()))?;
    let handle = rltui::train::spawn_paced(config, run, rltui::train::Pace::Max)?;
    let mut terminal = ratatui::Terminal::new(ratatui::backend::TestBackend::new(w, h))?;
    let keys = crossbeam_channel::never();
    let app = rltui::tui::drive(&mut terminal, &handle, &keys, true)?;
    // The finished screen, its replay a few frames in.
    for _ in 0..3 {
        terminal.draw(|f| rltui::tui::ui::draw(f, &app))?;
    }
    let svg = rltui::tui::svg::to_svg(terminal.backend().buffer());
    std::fs::write(&out, svg).with_context(|| format!("cannot write {}", out.display()))?;
    let _ = std::fs::remove_dir_all(&scratch);
    eprintln!("wrote {} ({w}x{h}, {preset})", out.display());
    Ok(())
}
