//! Drawing a [`Figure`] with plotters, on any backend: SVG text or a PNG bitmap.

use anyhow::{Result, anyhow};
use plotters::coord::Shift;
use plotters::prelude::*;

use super::curves::{Curve, Figure};

/// Tableau's ten colours: distinct, and readable printed in a report.
const COLORS: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];
const EPSILON_COLOR: RGBColor = RGBColor(110, 110, 110);

fn color(i: usize) -> RGBColor {
    COLORS[i % COLORS.len()]
}

/// How the `i`-th curve's line is drawn: the ten colours solid, then dashed, then dotted, so
/// thirty curves stay apart. `(dash, gap)` in pixels; none for a solid line.
pub(super) fn dashes(i: usize) -> Option<(u32, u32)> {
    match (i / COLORS.len()) % 3 {
        0 => None,
        1 => Some((12, 6)),
        _ => Some((3, 5)),
    }
}

/// Points a thick line is drawn through at most: about two pixels apart across the plot.
const MAX_LINE_POINTS: usize = 500;

/// The points of a line, averaged in runs of consecutive points down to at most `max`.
///
/// Why: plotters draws a thick line as a polygon with mitred joins, and where thousands of
/// points fall a pixel apart, consecutive segments double back on each other and each
/// doubling-back draws a small spike (the "breaks" in PNG lines). A smooth curve loses
/// nothing at two pixels a point; the CSV keeps every point.
fn thinned(x: &[f64], y: &[f64], max: usize) -> Vec<(f64, f64)> {
    let n = x.len().min(y.len());
    if n <= max {
        return x.iter().copied().zip(y.iter().copied()).collect();
    }
    (0..max)
        .map(|b| {
            let (lo, hi) = (b * n / max, ((b + 1) * n / max).max(b * n / max + 1));
            let k = (hi - lo) as f64;
            (
                x[lo..hi].iter().sum::<f64>() / k,
                y[lo..hi].iter().sum::<f64>() / k,
            )
        })
        .collect()
}

fn range(curves: &[&Curve]) -> (f64, f64, f64, f64) {
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for c in curves {
        for &x in &c.x {
            x0 = x0.min(x);
            x1 = x1.max(x);
        }
        let band = c.band.iter().flat_map(|(lo, hi)| lo.iter().chain(hi));
        for &y in c.y.iter().chain(band).filter(|y| y.is_finite()) {
            y0 = y0.min(y);
            y1 = y1.max(y);
        }
    }
    if x1 <= x0 {
        x1 = x0 + 1.0;
    }
    // Returns near ±f64::MAX would make the span infinite, and the axis's tick search then
    // never ends: the range is held to where its span and padding stay finite.
    const LIMIT: f64 = f64::MAX / 8.0;
    (y0, y1) = (y0.clamp(-LIMIT, LIMIT), y1.clamp(-LIMIT, LIMIT));
    if y1 <= y0 {
        (y0, y1) = (y0 - 1.0, y0 + 1.0);
    }
    let pad = (y1 - y0) * 0.04;
    (x0, x1, y0 - pad, y1 + pad)
}

fn err<E: std::fmt::Debug>(e: E) -> anyhow::Error {
    anyhow!("cannot draw the plot: {e:?}")
}

/// How thick lines are drawn.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Lines {
    /// As the backend strokes them (SVG: the viewer joins segments smoothly).
    Stroked,
    /// Five one-pixel lines a pixel apart, for bitmaps: plotters fills a thick bitmap line
    /// segment by segment with mitred joins, and every one-pixel step of a dense curve left a
    /// notch or a spike in it (the "breaks" of PNG lines).
    Brushed,
}

/// A legend line: its label, colour and dashes (`None`: solid), its stroke width.
struct Entry {
    label: String,
    color: RGBAColor,
    dashes: Option<(u32, u32)>,
    width: u32,
}

/// What a figure's legend lists: the thin raw line, each curve, epsilon.
fn entries(fig: &Figure) -> Vec<Entry> {
    let mut out = Vec::new();
    if let Some(raw) = &fig.raw {
        out.push(Entry {
            label: raw.label.clone(),
            color: color(0).mix(0.3),
            dashes: None,
            width: 1,
        });
    }
    for (i, c) in fig.curves.iter().enumerate() {
        out.push(Entry {
            label: c.label.clone(),
            color: color(i).to_rgba(),
            dashes: dashes(i),
            width: 3,
        });
    }
    if fig.epsilon.is_some() {
        out.push(Entry {
            label: "epsilon (right axis)".into(),
            color: EPSILON_COLOR.to_rgba(),
            dashes: None,
            width: 2,
        });
    }
    out
}

/// Characters a legend label keeps; a longer one ends in `…` (the CSV keeps it whole).
const LEGEND_CHARS: usize = 56;
/// Pixels per character of the legend's 16-pixel font (a little over its mean advance).
const LEGEND_CHAR_PX: u32 = 8;
/// The line sample and the gap before the label.
const LEGEND_SAMPLE_PX: u32 = 52;

fn legend_label(label: &str) -> String {
    if label.chars().count() <= LEGEND_CHARS {
        label.to_string()
    } else {
        let kept: String = label.chars().take(LEGEND_CHARS - 1).collect();
        format!("{kept}…")
    }
}

/// The width of the legend column beside the plots: the longest label's, so a legend never
/// lies over the curves (inside the plot it covered a third of some report figures).
pub fn legend_width(figs: &[Figure]) -> u32 {
    let longest = figs
        .iter()
        .flat_map(entries)
        .map(|e| legend_label(&e.label).chars().count())
        .max();
    longest.map_or(0, |n| LEGEND_SAMPLE_PX + 24 + n as u32 * LEGEND_CHAR_PX)
}

/// Draws a figure's legend in its own column: a line sample in the curve's colour and
/// dashes, then the label, a row each from the plot's top.
fn draw_legend<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, fig: &Figure) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let list = entries(fig);
    if list.is_empty() {
        return Ok(());
    }
    let (_, height) = area.dim_in_pixel();
    let top = 64i32;
    let room = (height as i32 - top - 60).max(40);
    let row = (room / list.len() as i32).clamp(12, 24);
    let font = ("sans-serif", if row >= 18 { 16 } else { 12 });
    for (k, e) in list.iter().enumerate() {
        let y = top + k as i32 * row;
        let style = ShapeStyle {
            color: e.color,
            filled: false,
            stroke_width: e.width,
        };
        let spans: Vec<(i32, i32)> = match e.dashes {
            None => vec![(8, 44)],
            Some((dash, gap)) => {
                let (dash, step) = (dash as i32, (dash + gap) as i32);
                (0..)
                    .map(|j| 8 + j * step)
                    .take_while(|a| *a < 44)
                    .map(|a| (a, (a + dash).min(44)))
                    .collect()
            }
        };
        for (a, b) in spans {
            area.draw(&PathElement::new(vec![(a, y), (b, y)], style))
                .map_err(err)?;
        }
        area.draw(&Text::new(
            legend_label(&e.label),
            (LEGEND_SAMPLE_PX as i32, y - 8),
            font.into_font().color(&BLACK),
        ))
        .map_err(err)?;
    }
    Ok(())
}

/// Draws the figures one under the other, filling `root`: one panel per figure.
pub fn draw_panels<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    figs: &[Figure],
    lines: Lines,
) -> Result<()>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE).map_err(err)?;
    // Panels one under the other share their x axis: each spans every panel's episodes, so
    // the same x sits at the same place and the labels agree.
    let every: Vec<&Curve> = figs
        .iter()
        .flat_map(|f| f.curves.iter().chain(f.raw.iter()))
        .collect();
    let (x0, x1, _, _) = range(&every);
    // And the same right margin, so their plots line up.
    let right = if figs.iter().any(|f| f.epsilon.is_some()) {
        64
    } else {
        40
    };
    let legend = legend_width(figs);
    for (area, fig) in root.split_evenly((figs.len().max(1), 1)).iter().zip(figs) {
        let (w, _) = area.dim_in_pixel();
        let (plot, beside) = area.split_horizontally(w.saturating_sub(legend));
        draw(&plot, fig, lines, (x0, x1), right)?;
        draw_legend(&beside, fig)?;
    }
    root.present().map_err(err)?;
    Ok(())
}

/// Draws the figure filling `root`, its x axis over `x0..x1`, `right` pixels kept on the
/// right.
fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    fig: &Figure,
    lines: Lines,
    (x0, x1): (f64, f64),
    right: u32,
) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let mut all: Vec<&Curve> = fig.curves.iter().collect();
    all.extend(fig.raw.iter());
    let (_, _, y0, y1) = range(&all);
    // Enough decimals that neighbouring ticks differ: two for spans down to about 1, more
    // for a success rate that moves in the third decimal.
    let span = y1 - y0;
    let y_decimals = if span >= 20.0 {
        0
    } else {
        (2.0 - span.log10().floor()).clamp(2.0, 8.0) as usize
    };
    let mut builder = ChartBuilder::on(root);
    builder
        .caption(&fig.title, ("sans-serif", 26))
        .margin(16)
        .x_label_area_size(48)
        // Room for the longest tick label beside the axis's name.
        .y_label_area_size(72 + 9 * y_decimals.saturating_sub(2) as u32);
    // Room on the right in every panel: epsilon's axis where one is drawn, else the half of
    // the last x label that stands past the plot (`100000` was cut to `10000`).
    builder.right_y_label_area_size(right);
    let mut chart = builder
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(err)?
        .set_secondary_coord(x0..x1, 0.0..1.05);
    chart
        .configure_mesh()
        .x_label_formatter(&|x| {
            if x.abs() >= 1e6 {
                format!("{x:.1e}")
            } else if x1 - x0 < 20.0 {
                format!("{x:.1}")
            } else {
                format!("{x:.0}")
            }
        })
        .y_label_formatter(&|y| {
            // Huge returns as powers of ten, not three hundred digits.
            if y.abs() >= 1e6 {
                format!("{y:.1e}")
            } else {
                format!("{y:.*}", y_decimals)
            }
        })
        .x_desc(fig.x_label.as_str())
        .y_desc(fig.y_label.as_str())
        .label_style(("sans-serif", 16))
        .axis_desc_style(("sans-serif", 20))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(err)?;
    for (i, c) in fig.curves.iter().enumerate() {
        if let Some((lo, hi)) = &c.band {
            let mut outline: Vec<(f64, f64)> =
                c.x.iter().copied().zip(lo.iter().copied()).collect();
            outline.extend(c.x.iter().copied().zip(hi.iter().copied()).rev());
            chart
                .draw_series(std::iter::once(Polygon::new(
                    outline,
                    color(i).mix(0.18).filled(),
                )))
                .map_err(err)?;
        }
    }
    if let Some(raw) = &fig.raw {
        chart
            .draw_series(LineSeries::new(
                raw.x.iter().copied().zip(raw.y.iter().copied()),
                color(0).mix(0.3).stroke_width(1),
            ))
            .map_err(err)?;
    }
    for (i, c) in fig.curves.iter().enumerate() {
        let style = color(i).stroke_width(3);
        let points = thinned(&c.x, &c.y, MAX_LINE_POINTS);
        let drawn = match (dashes(i), lines) {
            (None, Lines::Brushed) => {
                let area = chart.plotting_area();
                let (bx, by) = area.get_base_pixel();
                let pixels: Vec<(i32, i32)> = points
                    .iter()
                    .map(|p| {
                        let (x, y) = area.map_coordinate(p);
                        (x - bx, y - by)
                    })
                    .collect();
                let flat = area.strip_coord_spec();
                for (dx, dy) in [(0, 0), (1, 0), (-1, 0), (0, 1), (0, -1)] {
                    let shifted: Vec<(i32, i32)> =
                        pixels.iter().map(|(x, y)| (x + dx, y + dy)).collect();
                    flat.draw(&PathElement::new(shifted, color(i).stroke_width(1)))
                        .map_err(err)?;
                }
                // An empty series carries the legend entry.
                chart.draw_series(std::iter::empty::<PathElement<(f64, f64)>>())
            }
            (None, Lines::Stroked) => chart.draw_series(LineSeries::new(points, style)),
            (Some((dash, gap)), _) => {
                chart.draw_series(DashedLineSeries::new(points, dash, gap, style))
            }
        };
        drawn.map_err(err)?;
    }
    if let Some(eps) = &fig.epsilon {
        chart
            .configure_secondary_axes()
            .y_desc("epsilon")
            .label_style(("sans-serif", 16))
            .axis_desc_style(("sans-serif", 20))
            .draw()
            .map_err(err)?;
        let style = EPSILON_COLOR.stroke_width(2);
        chart
            .draw_secondary_series(LineSeries::new(
                thinned(&eps.x, &eps.y, MAX_LINE_POINTS),
                style,
            ))
            .map_err(err)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_dense_line_is_averaged_down_and_a_short_one_kept() {
        let x: Vec<f64> = (0..1000).map(f64::from).collect();
        let short = thinned(&x[..10], &x[..10], 500);
        assert_eq!(short.len(), 10);
        let thin = thinned(&x, &x, 500);
        assert_eq!(thin.len(), 500);
        assert_eq!(thin[0], (0.5, 0.5));
        assert_eq!(thin[499], (998.5, 998.5));
    }

    #[test]
    fn the_legend_has_a_column_as_wide_as_its_longest_label_and_long_ones_end_in_an_ellipsis() {
        let curve = |label: &str| Curve {
            label: label.into(),
            x: vec![1.0],
            y: vec![1.0],
            band: None,
        };
        let fig = |labels: &[&str]| Figure {
            title: String::new(),
            x_label: String::new(),
            y_label: String::new(),
            curves: labels.iter().map(|l| curve(l)).collect(),
            raw: None,
            epsilon: None,
            smoothing: 1,
        };
        let short = legend_width(&[fig(&["a"])]);
        let long = legend_width(&[fig(&["a", "agent.gamma=0.99, agent.alpha=0.001"])]);
        assert!(long > short && short > 0);
        assert_eq!(legend_width(&[fig(&[])]), 0, "nothing to list: no column");
        let very = "x".repeat(80);
        let kept = legend_label(&very);
        assert_eq!(kept.chars().count(), LEGEND_CHARS);
        assert!(kept.ends_with('…'));
    }

    #[test]
    fn thirty_curves_each_have_their_own_colour_and_dash() {
        type Style = ((u8, u8, u8), Option<(u32, u32)>);
        let styles: std::collections::HashSet<Style> = (0..30)
            .map(|i| {
                let c = color(i);
                ((c.0, c.1, c.2), dashes(i))
            })
            .collect();
        assert_eq!(styles.len(), 30);
    }
}
