//! `rltui plot`: learning curves of run and sweep folders as SVG or PNG images for reports.

mod curves;
mod draw;
mod grid;
mod select;

use std::path::Path;
use std::sync::Once;

use anyhow::{Context, Result, bail};
use plotters::prelude::*;

pub use curves::{Curve, Figure, rows_for, run_figure, runs_figure, smooth, sweep_figure};
pub use grid::PathStep;
pub use select::{Band, Column, Metric, PlotOptions, Series, XAxis, series};

use crate::io::write_atomic;

/// Report size: readable on a page at full width.
const SIZE: (u32, u32) = (1200, 750);
/// Text is laid out (and in a PNG drawn) with this font (DejaVu Sans, its licence beside it), so an
/// image never depends on the fonts a machine has.
const FONT: &[u8] = include_bytes!("../../assets/DejaVuSans.ttf");

fn register_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        // The bytes are a valid TrueType font checked in a test; a failure here would only
        // leave text undrawn.
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, FONT);
    });
}

/// The figure for the folders given: one run (its band and epsilon), one sweep (a curve per
/// grid point), or several runs (a curve each), of the metric and stretch the options ask.
pub fn figure(dirs: &[&Path], opts: &PlotOptions) -> Result<Figure> {
    opts.check()?;
    match dirs {
        [] => bail!("give a run or sweep folder to plot: rltui plot DIR -o FILE.svg"),
        [one] if crate::sweep::is_sweep_dir(one) => sweep_figure(one, opts),
        [one] => run_figure(one, opts),
        many => {
            if let Some(s) = many.iter().find(|d| crate::sweep::is_sweep_dir(d)) {
                bail!(
                    "{} is a sweep folder; plot one sweep at a time (or several run folders together)",
                    s.display()
                );
            }
            runs_figure(many, opts)
        }
    }
}

/// Writes the figure of `dirs` to `out`, as SVG or PNG by its extension, replacing the file
/// only once the image is complete. Several metrics make several panels, one under the
/// other, as the reports' figures with more than one plot have them.
pub fn plot(dirs: &[&Path], out: &Path, opts: &PlotOptions, metrics: &[Metric]) -> Result<()> {
    // Before any figure is made: a wrong name costs nothing.
    ImageFormat::of(out)?;
    let figs: Vec<Figure> = if metrics.len() <= 1 {
        let mut one = opts.clone();
        one.metric = metrics.first().copied().or(opts.metric);
        vec![figure(dirs, &one)?]
    } else {
        metrics
            .iter()
            .map(|m| {
                figure(
                    dirs,
                    &PlotOptions {
                        metric: Some(*m),
                        ..opts.clone()
                    },
                )
            })
            .map(|f| {
                f.map(|mut f| {
                    f.title = format!("{} · {}", f.title, f.y_label);
                    f
                })
            })
            .collect::<Result<_>>()?
    };
    draw_figures(&figs, out)
}

/// Writes figures already made to `out` (SVG or PNG by its extension), one panel each, one
/// under the other, replacing the file only once the image is complete.
pub fn draw_figures(figs: &[Figure], out: &Path) -> Result<()> {
    // A panel is a little shorter than a lone figure, so a stack of them stays readable.
    let size = match figs.len() {
        1 => SIZE,
        n => (SIZE.0, 480 * n as u32),
    };
    // The legend has its own column beside the plots, which keep their width.
    let size = (size.0 + draw::legend_width(figs), size.1);
    render(
        out,
        size,
        |root| draw::draw_panels(root, figs, draw::Lines::Stroked),
        |root| draw::draw_panels(root, figs, draw::Lines::Brushed),
    )
}

/// Writes a path on a grid of cells to `out` (SVG or PNG by its extension).
pub fn draw_path(
    title: &str,
    cells: &[(usize, usize)],
    path: &[PathStep],
    out: &Path,
) -> Result<()> {
    render(
        out,
        (1000, 900),
        |root| grid::draw_grid_path(root, title, cells, path),
        |root| grid::draw_grid_path(root, title, cells, path),
    )
}

/// Draws an image of `size` with the backend `out`'s extension names (`svg` or `png`) and
/// writes it whole or not at all.
fn render(
    out: &Path,
    size: (u32, u32),
    svg: impl FnOnce(&DrawingArea<SVGBackend, plotters::coord::Shift>) -> Result<()>,
    png: impl FnOnce(&DrawingArea<BitMapBackend, plotters::coord::Shift>) -> Result<()>,
) -> Result<()> {
    let format = ImageFormat::of(out)?;
    // Both backends lay text out with the font's metrics.
    register_font();
    if format == ImageFormat::Svg {
        let mut text = String::new();
        svg(&SVGBackend::with_string(&mut text, size).into_drawing_area())?;
        return write_atomic(out, text.as_bytes());
    }
    let mut rgb = vec![0u8; (size.0 * size.1 * 3) as usize];
    png(&BitMapBackend::with_buffer(&mut rgb, size).into_drawing_area())?;
    write_png(&rgb, size, out)
}

/// The image formats a plot is written in, told by the file's extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum ImageFormat {
    Svg,
    Png,
}

impl ImageFormat {
    fn of(out: &Path) -> Result<ImageFormat> {
        let ext = out
            .extension()
            .map(|e| e.to_string_lossy().to_lowercase())
            .unwrap_or_default();
        match ext.as_str() {
            "svg" => Ok(ImageFormat::Svg),
            "png" => Ok(ImageFormat::Png),
            _ => bail!(
                "cannot tell the image format of {}; end the file name in .svg or .png",
                out.display()
            ),
        }
    }
}

/// Encodes an RGB buffer and writes it whole or not at all.
fn write_png(rgb: &[u8], size: (u32, u32), out: &Path) -> Result<()> {
    let png = encode_png(rgb, size.0, size.1)?;
    write_atomic(out, &png).with_context(|| format!("cannot write {}", out.display()))
}

/// 8-bit RGB PNG in memory (plotters' own encoder writes only to a path, and the image must
/// reach the disk whole or not at all).
fn encode_png(rgb: &[u8], w: u32, h: u32) -> Result<Vec<u8>> {
    let mut out = Vec::new();
    let mut enc = png::Encoder::new(&mut out, w, h);
    enc.set_color(png::ColorType::Rgb);
    enc.set_depth(png::BitDepth::Eight);
    let mut writer = enc.write_header().context("cannot encode the PNG")?;
    writer
        .write_image_data(rgb)
        .context("cannot encode the PNG")?;
    writer.finish().context("cannot encode the PNG")?;
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_vendored_font_is_a_font_and_a_png_starts_as_one() {
        assert!(plotters::style::register_font("test-font", FontStyle::Normal, FONT).is_ok());
        let png = encode_png(&[255; 2 * 2 * 3], 2, 2).unwrap();
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    }
}
