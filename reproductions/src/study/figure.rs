//! The figures' preamble, once for every study: an SVG drawn into memory on a white canvas
//! (with a title or without) and written whole with [`write_file`], the
//! panels' caption, margin and label areas ([`PanelLayout`], [`panel`]), the legend box
//! ([`legend_box`]) and legend keys ([`line_key`], [`box_key`]), and the colours the studies
//! share. plotters' SVG backend writes text as SVG `<text>` elements, so no font file is
//! needed.
//!
//! Drawing code returns plotters' own error ([`PlotError`]) with `?`; [`svg_figure`] turns it
//! into [`Error::Plot`] naming the figure.

use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::coord::ranged1d::AsRangedCoord;
use plotters::prelude::*;

use super::write_file;
use crate::Error;

/// The drawing area of a figure (or of one of its panels).
pub type Canvas<'a> = DrawingArea<SVGBackend<'a>, Shift>;

/// What plotters' SVG backend returns when it cannot draw.
pub type PlotError = DrawingAreaErrorKind<std::io::Error>;

/// Blue, the first colour of every study (matplotlib's `tab:blue`, from arthro-plot's
/// [`TAB10`](arthro::plot::TAB10) palette).
pub const BLUE: RGBColor = arthro::plot::TAB10[0];
/// Red, the second colour (`tab:red`).
pub const RED: RGBColor = arthro::plot::TAB10[3];
/// Green, the third colour (`tab:green`).
pub const GREEN: RGBColor = arthro::plot::TAB10[2];

/// The font of the figures' text.
pub const FONT: &str = "sans-serif";

/// Size of a figure's title, px.
pub const TITLE_PX: u32 = 20;

/// Draws a figure of `size` pixels into memory and writes it to `out/name`: a white canvas,
/// `title` on top (20 px, [`FONT`]) when given, `draw` on the area below it. A figure is
/// written whole or not at all: a failed or interrupted run never leaves half a figure, and an
/// output path that is not a regular file is refused as for the tables.
///
/// # Errors
/// [`Error::Plot`] naming `name` if the backend cannot draw; [`write_file`]'s errors.
pub fn svg_figure(
    out: &Path,
    name: &str,
    size: (u32, u32),
    title: Option<&str>,
    draw: impl FnOnce(&Canvas<'_>) -> Result<(), PlotError>,
) -> Result<PathBuf, Error> {
    let svg = render(size, title, draw).map_err(|e| Error::Plot {
        file: name.to_string(),
        message: e.to_string(),
    })?;
    write_file(out, name, &svg)
}

/// The SVG text of the figure [`svg_figure`] writes.
fn render(
    size: (u32, u32),
    title: Option<&str>,
    draw: impl FnOnce(&Canvas<'_>) -> Result<(), PlotError>,
) -> Result<String, PlotError> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, size).into_drawing_area();
        root.fill(&WHITE)?;
        match title {
            Some(t) => draw(&root.titled(t, (FONT, TITLE_PX))?)?,
            None => draw(&root)?,
        }
        root.present()?;
    }
    Ok(svg)
}

/// The frame of a panel: caption size, margin and the sizes of the axis label areas, px.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PanelLayout {
    /// Caption font size, px.
    pub caption_px: u32,
    /// Margin on every side, px.
    pub margin: u32,
    /// Height of the x-axis label area, px.
    pub x_label_area: u32,
    /// Width of the y-axis label area, px.
    pub y_label_area: u32,
}

/// A chart on `area` with `caption` on top, framed by `layout`, over the axis ranges `x` and
/// `y` (`a..b`, or `(a..b).log_scale()`).
///
/// # Errors
/// [`PlotError`] if the backend cannot draw.
#[allow(clippy::type_complexity)]
pub fn panel<'c, 'a, X: AsRangedCoord, Y: AsRangedCoord>(
    area: &Canvas<'a>,
    caption: &str,
    layout: PanelLayout,
    x: X,
    y: Y,
) -> Result<
    ChartContext<'c, SVGBackend<'a>, Cartesian2d<X::CoordDescType, Y::CoordDescType>>,
    PlotError,
> {
    ChartBuilder::on(area)
        .caption(caption, (FONT, layout.caption_px))
        .margin(layout.margin)
        .x_label_area_size(layout.x_label_area)
        .y_label_area_size(layout.y_label_area)
        .build_cartesian_2d(x, y)
}

/// Draws the legend of `chart`'s labelled series in the studies' box (white at 85 %, black
/// border), at `position` (plotters' default, middle right, for `None`), labels in
/// `label_px` pixels of [`FONT`] (plotters' default for `None`).
///
/// # Errors
/// [`PlotError`] if the backend cannot draw.
pub fn legend_box<'c, 'a: 'c, CT: CoordTranslate>(
    chart: &mut ChartContext<'c, SVGBackend<'a>, CT>,
    position: Option<SeriesLabelPosition>,
    label_px: Option<u32>,
) -> Result<(), PlotError> {
    let mut labels = chart.configure_series_labels();
    labels.background_style(WHITE.mix(0.85)).border_style(BLACK);
    if let Some(p) = position {
        labels.position(p);
    }
    if let Some(px) = label_px {
        labels.label_font((FONT, px));
    }
    labels.draw()
}

/// A legend key for a line series: a `length` px line in `style`.
pub fn line_key(
    style: impl Into<ShapeStyle>,
    length: i32,
) -> impl Fn((i32, i32)) -> PathElement<(i32, i32)> {
    let style = style.into();
    move |(x, y)| PathElement::new(vec![(x, y), (x + length, y)], style)
}

/// A legend key for a filled area: a 15 x 10 px rectangle in `style`.
pub fn box_key(style: impl Into<ShapeStyle>) -> impl Fn((i32, i32)) -> Rectangle<(i32, i32)> {
    let style = style.into();
    move |(x, y)| Rectangle::new([(x, y - 5), (x + 15, y + 5)], style)
}

/// The colour of slope `i` of `n` in the tibial-slope studies' figures: blue (least slope) to
/// red (most slope).
pub fn slope_colour(i: usize, n: usize) -> RGBColor {
    let t = if n > 1 {
        i as f64 / (n - 1) as f64
    } else {
        0.0
    };
    RGBColor(
        (30.0 + 200.0 * t) as u8,
        (60.0 + 40.0 * (1.0 - (2.0 * t - 1.0).abs())) as u8,
        (220.0 - 190.0 * t) as u8,
    )
}

/// The range of `vals` padded by 5 % on each side (at least 1e-3), or `(-1, 1)` when there is
/// no finite value: a panel's y axis.
pub fn padded_range(vals: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = vals.fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| {
        (l.min(v), h.max(v))
    });
    if !lo.is_finite() {
        return (-1.0, 1.0);
    }
    let pad = ((hi - lo) * 0.05).max(1e-3);
    (lo - pad, hi + pad)
}

/// One row of a slope sweep's table for [`sweep_summary`]: the activity, the slope (deg) and
/// one value per output, in the outputs' order.
pub struct SweepPoint<'a> {
    /// The activity's label.
    pub activity: &'a str,
    /// The posterior tibial slope, deg.
    pub slope_deg: f64,
    /// One value per output (non-finite values are not drawn).
    pub values: &'a [f64],
}

/// `sweep_summary.svg` of the tibial-slope studies: one panel per output (`grid` = rows,
/// columns; the unit is the name's last `_` part) against the slope, one line per activity
/// (blue, red), the legend in the first panel; the x axis 1 deg beyond `slopes_deg`'s ends.
///
/// # Errors
/// [`svg_figure`]'s.
pub fn sweep_summary(
    out: &Path,
    size: (u32, u32),
    grid: (usize, usize),
    outputs: &[&str],
    slopes_deg: &[f64],
    activities: &[&str],
    rows: &[SweepPoint<'_>],
) -> Result<PathBuf, Error> {
    const LAYOUT: PanelLayout = PanelLayout {
        caption_px: 14,
        margin: 8,
        x_label_area: 30,
        y_label_area: 55,
    };
    let title = "Outputs of sweep.csv against the posterior tibial slope";
    let (x0, x1) = (
        slopes_deg.first().copied().unwrap_or(-5.0) - 1.0,
        slopes_deg.last().copied().unwrap_or(19.0) + 1.0,
    );
    let styles = [BLUE, RED];
    svg_figure(out, "sweep_summary.svg", size, Some(title), |root| {
        for (oi, (area, output)) in root.split_evenly(grid).iter().zip(outputs).enumerate() {
            let vals = rows.iter().map(|r| r.values[oi]).filter(|v| v.is_finite());
            let (lo, hi) = padded_range(vals);
            let unit = output.rsplit('_').next().unwrap_or("");
            let mut chart = panel(area, output, LAYOUT, x0..x1, lo..hi)?;
            chart
                .configure_mesh()
                .x_desc("PTS (deg)")
                .y_desc(unit)
                .draw()?;
            for (ai, a) in activities.iter().enumerate() {
                let col = styles[ai % 2];
                let pts: Vec<(f64, f64)> = rows
                    .iter()
                    .filter(|r| r.activity == *a && r.values[oi].is_finite())
                    .map(|r| (r.slope_deg, r.values[oi]))
                    .collect();
                chart
                    .draw_series(LineSeries::new(pts.clone(), col.stroke_width(2)))?
                    .label(*a)
                    .legend(line_key(col.stroke_width(2), 18));
                chart.draw_series(pts.into_iter().map(|p| Circle::new(p, 3, col.filled())))?;
            }
            if oi == 0 {
                legend_box(&mut chart, None, None)?;
            }
        }
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_figure_is_drawn_in_memory_and_written_whole_or_not_at_all() {
        let svg = render((120, 80), Some("t"), |_| Ok(())).unwrap();
        assert!(
            svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"),
            "{svg}"
        );
        assert!(svg.contains("\nt\n</text>"), "{svg}");
        let dir = tempfile::tempdir().unwrap();
        // A symbolic link at the figure's path is refused and left as it is.
        let target = dir.path().join("elsewhere.svg");
        std::fs::write(&target, "keep").unwrap();
        #[cfg(unix)]
        {
            std::os::unix::fs::symlink(&target, dir.path().join("f.svg")).unwrap();
            let e = svg_figure(dir.path(), "f.svg", (120, 80), Some("t"), |_| Ok(()));
            assert!(e.is_err());
            assert_eq!(std::fs::read_to_string(&target).unwrap(), "keep");
            std::fs::remove_file(dir.path().join("f.svg")).unwrap();
        }
        let p = svg_figure(dir.path(), "f.svg", (120, 80), Some("t"), |_| Ok(())).unwrap();
        assert_eq!(std::fs::read_to_string(p).unwrap(), svg);
    }

    #[test]
    fn a_drawing_error_names_the_figure_and_writes_nothing() {
        let dir = tempfile::tempdir().unwrap();
        let e = svg_figure(dir.path(), "bad.svg", (120, 80), None, |_| {
            Err(DrawingAreaErrorKind::LayoutError)
        });
        match e {
            Err(Error::Plot { file, .. }) => assert_eq!(file, "bad.svg"),
            other => panic!("expected a plot error, got {other:?}"),
        }
        assert!(!dir.path().join("bad.svg").exists());
    }
}
