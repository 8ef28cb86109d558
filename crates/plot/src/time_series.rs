//! Time-series figures: panels stacked on one time axis, each with its named series (a label
//! per series, the quantity and its unit on the y axis), a legend beside the panel and
//! optional shaded bands (a stance phase, a loading window) behind the lines.
//!
//! Every panel of a figure spans the same time range (the first to the last sample) and the
//! same plot width, so that a time lines up from panel to panel; the time axis is described
//! under the bottom panel. The y axis of a panel covers its data and 0 (forces read from 0),
//! with a 5 % margin. A value that is NaN is a gap: the line breaks there.
//!
//! ```
//! use arthro_plot::{Band, Panel, Series, TimeSeries, time_series_svg};
//!
//! let time = [0.0, 0.5, 1.0];
//! let quads = [100.0, 800.0, 200.0];
//! let hams = [300.0, 100.0, f64::NAN]; // the last sample is a gap
//! let muscles = [Series::new("quadriceps", &quads), Series::new("hamstrings", &hams)];
//! let figure = TimeSeries {
//!     time: &time,
//!     time_label: "time (s)",
//!     panels: &[Panel { quantity: "muscle force", unit: "N", series: &muscles, caption: None }],
//!     bands: &[Band { start: 0.0, end: 0.6, label: "stance" }],
//! };
//! let svg = time_series_svg(&figure, (800, 400), Some("walking"))?;
//! assert!(svg.contains("muscle force (N)") && svg.contains("stance"));
//! # Ok::<(), arthro_plot::PlotError>(())
//! ```

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use crate::{FONT, PlotError, draw_error};

/// matplotlib's `tab10` palette (`tab:blue`, `tab:orange`, `tab:green`, `tab:red`,
/// `tab:purple`, `tab:brown`, `tab:pink`, `tab:gray`, `tab:olive`, `tab:cyan`): the colours of
/// a panel's series in order, unless a series names its own.
pub const TAB10: [RGBColor; 10] = [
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

/// The fill of a shaded band (black at 12 % opacity).
pub const BAND_OPACITY: f64 = 0.12;

/// Width of the legend column on the right of every panel, px.
pub const LEGEND_PX: u32 = 190;

/// Stroke width of a series' line, px.
pub const LINE_PX: u32 = 2;

const MARGIN_PX: u32 = 8;
const X_LABEL_PX: u32 = 40;
const Y_LABEL_PX: u32 = 64;
const CAPTION_PX: u32 = 17;
const LEGEND_TEXT_PX: u32 = 15;
const LEGEND_ROW_PX: i32 = 20;

/// One named series of a panel: one value per sample of the figure's time (NaN for a gap, in
/// the panel's unit).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Series<'a> {
    /// The legend's label (not empty).
    pub label: &'a str,
    /// One value per time sample, in the panel's unit; NaN is a gap.
    pub values: &'a [f64],
    /// The line's colour; `None` for [`TAB10`] in the series' order.
    pub colour: Option<RGBColor>,
}

impl<'a> Series<'a> {
    /// A series in the palette's next colour.
    pub fn new(label: &'a str, values: &'a [f64]) -> Self {
        Self {
            label,
            values,
            colour: None,
        }
    }
}

/// One panel: its series, the quantity and unit of its y axis (drawn as `quantity (unit)`,
/// or `quantity` alone for an empty unit) and an optional caption over it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Panel<'a> {
    /// What the y axis measures (`muscle force`).
    pub quantity: &'a str,
    /// Its unit (`N`, `BW`), empty for a pure number.
    pub unit: &'a str,
    /// The series (at least one).
    pub series: &'a [Series<'a>],
    /// Caption over the panel.
    pub caption: Option<&'a str>,
}

impl Panel<'_> {
    /// The y axis's description: `quantity (unit)`, or `quantity` for an empty unit.
    pub fn y_label(&self) -> String {
        if self.unit.is_empty() {
            self.quantity.to_string()
        } else {
            format!("{} ({})", self.quantity, self.unit)
        }
    }

    /// The y range drawn: the finite values and 0, 5 % wider (on the side away from 0, or both
    /// sides when the data cross 0); `0..1` when every value is 0.
    fn y_range(&self) -> (f64, f64) {
        let (lo, hi) = self
            .series
            .iter()
            .flat_map(|s| s.values.iter().copied().filter(|v| v.is_finite()))
            .fold((0.0_f64, 0.0_f64), |(lo, hi), v| (lo.min(v), hi.max(v)));
        let span = hi - lo;
        if span <= 0.0 {
            return (0.0, 1.0);
        }
        (
            if lo < 0.0 { lo - 0.05 * span } else { 0.0 },
            if hi > 0.0 { hi + 0.05 * span } else { 0.0 },
        )
    }
}

/// A shaded interval of time behind every panel's lines, in the figure's time unit, with its
/// legend label (empty for none).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Band<'a> {
    /// Start time.
    pub start: f64,
    /// End time (> start).
    pub end: f64,
    /// The legend's label; empty for no legend entry.
    pub label: &'a str,
}

/// A figure of panels stacked on one time axis (top to bottom in [`Self::panels`] order).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TimeSeries<'a> {
    /// The samples' times, strictly increasing, at least two (the unit is the caller's,
    /// named in [`Self::time_label`]).
    pub time: &'a [f64],
    /// The time axis's description with its unit (`time (s)`, `gait cycle (%)`).
    pub time_label: &'a str,
    /// The panels, top to bottom (at least one).
    pub panels: &'a [Panel<'a>],
    /// Shaded bands, drawn in every panel.
    pub bands: &'a [Band<'a>],
}

impl TimeSeries<'_> {
    /// Checks the time, every panel's series and the bands.
    ///
    /// # Errors
    /// [`PlotError::InvalidInput`] naming the panel, the series and the first bad value: fewer
    /// than two times, a time not finite or not after the one before, no panel, a panel without
    /// series, a series without a label, of another length than the time, with an infinite
    /// value or with no finite value at all, a band not finite or not of positive length.
    pub fn validate(&self) -> Result<(), PlotError> {
        let bad = |m: String| Err(PlotError::InvalidInput(format!("time series: {m}")));
        if self.time.len() < 2 {
            return bad(format!(
                "{} time sample(s); at least 2 are needed",
                self.time.len()
            ));
        }
        if let Some(i) = self.time.iter().position(|t| !t.is_finite()) {
            return bad(format!("time {i} is {}", self.time[i]));
        }
        if let Some(i) = self.time.windows(2).position(|w| w[1] <= w[0]) {
            return bad(format!(
                "time {} ({}) is not after time {i} ({}): times must increase",
                i + 1,
                self.time[i + 1],
                self.time[i]
            ));
        }
        if self.panels.is_empty() {
            return bad("no panel to draw".into());
        }
        for (p, panel) in self.panels.iter().enumerate() {
            let name = format!("panel {p} ({})", panel.y_label());
            if panel.series.is_empty() {
                return bad(format!("{name} has no series"));
            }
            for (k, s) in panel.series.iter().enumerate() {
                if s.label.is_empty() {
                    return bad(format!("{name}: series {k} has no label"));
                }
                let name = format!("{name}, series '{}'", s.label);
                if s.values.len() != self.time.len() {
                    return bad(format!(
                        "{name} has {} values for {} times",
                        s.values.len(),
                        self.time.len()
                    ));
                }
                if let Some(i) = s.values.iter().position(|v| v.is_infinite()) {
                    return bad(format!("{name}: value {i} is {}", s.values[i]));
                }
                if s.values.iter().all(|v| v.is_nan()) {
                    return bad(format!("{name} has no finite value (all NaN)"));
                }
            }
        }
        for (b, band) in self.bands.iter().enumerate() {
            if !(band.start.is_finite() && band.end.is_finite() && band.end > band.start) {
                return bad(format!(
                    "band {b} ('{}') from {} to {}: finite, end after start expected",
                    band.label, band.start, band.end
                ));
            }
        }
        Ok(())
    }
}

/// The runs of consecutive finite values of `values` as `(time, value)` points.
fn segments(time: &[f64], values: &[f64]) -> Vec<Vec<(f64, f64)>> {
    let mut out = Vec::new();
    let mut run = Vec::new();
    for (&t, &v) in time.iter().zip(values) {
        if v.is_finite() {
            run.push((t, v));
        } else if !run.is_empty() {
            out.push(std::mem::take(&mut run));
        }
    }
    if !run.is_empty() {
        out.push(run);
    }
    out
}

/// Draws panel `p` of `figure` into `area`: the bands, the series' lines, the y axis as
/// [`Panel::y_label`], the time axis (described when `describe_time`) and, in the right
/// [`LEGEND_PX`] of `area`, the legend (a line per series, then a box per labelled band that
/// overlaps the time range).
///
/// # Errors
/// [`TimeSeries::validate`]'s errors, [`PlotError::InvalidInput`] for `p` out of range,
/// [`PlotError::Draw`] if the backend fails.
pub fn draw_time_series_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    figure: &TimeSeries,
    p: usize,
    describe_time: bool,
) -> Result<(), PlotError>
where
    DB::ErrorType: 'static,
{
    figure.validate()?;
    let Some(panel) = figure.panels.get(p) else {
        return Err(PlotError::InvalidInput(format!(
            "time series: panel {p} of {}",
            figure.panels.len()
        )));
    };
    let (w, _) = area.dim_in_pixel();
    let (plot, legend) = area.split_horizontally(w.saturating_sub(LEGEND_PX));
    let (t0, t1) = (figure.time[0], figure.time[figure.time.len() - 1]);
    let (y0, y1) = panel.y_range();
    let mut builder = ChartBuilder::on(&plot);
    builder
        .margin(MARGIN_PX)
        .x_label_area_size(X_LABEL_PX)
        .y_label_area_size(Y_LABEL_PX);
    if let Some(c) = panel.caption {
        builder.caption(c, (FONT, CAPTION_PX));
    }
    let mut chart = builder
        .build_cartesian_2d(t0..t1, y0..y1)
        .map_err(draw_error)?;
    let y_label = panel.y_label();
    // As many decimals as a tenth of the range needs (none for 1200 N, one for 4.5 BW).
    let decimals = (-((y1 - y0) / 10.0).log10().floor()).max(0.0) as usize;
    let y_format = |v: &f64| format!("{v:.decimals$}");
    let mut mesh = chart.configure_mesh();
    mesh.light_line_style(WHITE)
        .bold_line_style(BLACK.mix(0.08))
        .y_desc(y_label.as_str())
        .y_label_formatter(&y_format)
        .label_style((FONT, 14));
    if describe_time {
        mesh.x_desc(figure.time_label);
    }
    mesh.draw().map_err(draw_error)?;
    let band_style = BLACK.mix(BAND_OPACITY).filled();
    chart
        .draw_series(figure.bands.iter().filter_map(|b| {
            let (s, e) = (b.start.max(t0), b.end.min(t1));
            (e > s).then(|| Rectangle::new([(s, y0), (e, y1)], band_style))
        }))
        .map_err(draw_error)?;
    let colour = |k: usize, s: &Series| s.colour.unwrap_or(TAB10[k % TAB10.len()]);
    for (k, s) in panel.series.iter().enumerate() {
        let style = colour(k, s).stroke_width(LINE_PX);
        for run in segments(figure.time, s.values) {
            if run.len() == 1 {
                chart
                    .draw_series(std::iter::once(Circle::new(run[0], 2, style.filled())))
                    .map_err(draw_error)?;
            } else {
                chart
                    .draw_series(LineSeries::new(run, style))
                    .map_err(draw_error)?;
            }
        }
    }
    // The legend: rows from the top of the plot area, a 24 px key then the label.
    let text =
        TextStyle::from((FONT, LEGEND_TEXT_PX).into_font()).pos(Pos::new(HPos::Left, VPos::Center));
    let top = (MARGIN_PX + panel.caption.map_or(0, |_| CAPTION_PX + 6)) as i32 + 10;
    let mut row = 0;
    for (k, s) in panel.series.iter().enumerate() {
        let y = top + row * LEGEND_ROW_PX;
        legend
            .draw(&PathElement::new(
                vec![(4, y), (28, y)],
                colour(k, s).stroke_width(LINE_PX),
            ))
            .map_err(draw_error)?;
        legend
            .draw(&Text::new(s.label.to_string(), (34, y), text.clone()))
            .map_err(draw_error)?;
        row += 1;
    }
    let shown = |b: &&Band| !b.label.is_empty() && b.end > t0 && b.start < t1;
    for b in figure.bands.iter().filter(shown) {
        let y = top + row * LEGEND_ROW_PX;
        legend
            .draw(&Rectangle::new([(4, y - 6), (28, y + 6)], band_style))
            .map_err(draw_error)?;
        legend
            .draw(&Text::new(b.label.to_string(), (34, y), text.clone()))
            .map_err(draw_error)?;
        row += 1;
    }
    Ok(())
}

/// Draws every panel of `figure` into `area`, stacked in equal heights, the time described
/// under the bottom one.
///
/// # Errors
/// As [`draw_time_series_panel`].
pub fn draw_time_series<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    figure: &TimeSeries,
) -> Result<(), PlotError>
where
    DB::ErrorType: 'static,
{
    figure.validate()?;
    let n = figure.panels.len();
    for (p, cell) in area.split_evenly((n, 1)).iter().enumerate() {
        draw_time_series_panel(cell, figure, p, p + 1 == n)?;
    }
    Ok(())
}

/// One SVG document of `figure`, `size` pixels (width, height), an optional `title` on top.
///
/// # Errors
/// As [`draw_time_series_panel`].
pub fn time_series_svg(
    figure: &TimeSeries,
    size: (u32, u32),
    title: Option<&str>,
) -> Result<String, PlotError> {
    figure.validate()?;
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, size).into_drawing_area();
        root.fill(&WHITE).map_err(draw_error)?;
        let body = match title {
            Some(t) => root.titled(t, (FONT, 18)).map_err(draw_error)?,
            None => root.clone(),
        };
        draw_time_series(&body, figure)?;
        root.present().map_err(draw_error)?;
    }
    Ok(svg)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The `points` of every `<polyline>` of `svg` with `stroke` (`#RRGGBB`), as (x, y) pairs.
    fn polylines(svg: &str, stroke: RGBColor) -> Vec<Vec<(f64, f64)>> {
        let doc = roxmltree::Document::parse(svg).unwrap();
        let hex = format!("#{:02X}{:02X}{:02X}", stroke.0, stroke.1, stroke.2);
        doc.descendants()
            .filter(|n| n.has_tag_name("polyline"))
            .filter(|n| {
                n.attribute("stroke")
                    .is_some_and(|s| s.eq_ignore_ascii_case(&hex))
            })
            .map(|n| {
                n.attribute("points")
                    .unwrap()
                    .split_whitespace()
                    .map(|p| {
                        let (x, y) = p.split_once(',').unwrap();
                        (x.parse().unwrap(), y.parse().unwrap())
                    })
                    .collect()
            })
            .collect()
    }

    fn texts(svg: &str) -> Vec<String> {
        let doc = roxmltree::Document::parse(svg).unwrap();
        doc.descendants()
            .filter(|n| n.has_tag_name("text"))
            .map(|n| n.text().unwrap_or("").trim().to_string())
            .collect()
    }

    const TIME: [f64; 5] = [1.0, 1.25, 1.5, 1.75, 2.0];

    #[test]
    fn each_series_is_one_polyline_of_its_samples_with_axis_labels_and_legend() {
        let a = [0.0, 100.0, 400.0, 200.0, 50.0];
        let b = [10.0, 20.0, 30.0, 20.0, 10.0];
        let c = [1.0, 2.0, 3.5, 2.0, 1.0];
        let top = [Series::new("quadriceps", &a), Series::new("hamstrings", &b)];
        let bottom = [Series::new("tibiofemoral", &c)];
        let fig = TimeSeries {
            time: &TIME,
            time_label: "time (s)",
            panels: &[
                Panel {
                    quantity: "muscle force",
                    unit: "N",
                    series: &top,
                    caption: None,
                },
                Panel {
                    quantity: "contact force",
                    unit: "BW",
                    series: &bottom,
                    caption: Some("contact"),
                },
            ],
            bands: &[Band {
                start: 1.1,
                end: 1.6,
                label: "stance",
            }],
        };
        let svg = time_series_svg(&fig, (800, 600), Some("t")).unwrap();
        // A series' polyline has the 5 samples; its legend key is a 2-point polyline.
        for (colour, n_series) in [(TAB10[0], 2), (TAB10[1], 1)] {
            let lines = polylines(&svg, colour);
            let data: Vec<_> = lines.iter().filter(|l| l.len() > 2).collect();
            assert_eq!(data.len(), n_series, "{colour:?}: {lines:?}");
            assert!(data.iter().all(|l| l.len() == TIME.len()), "{data:?}");
            assert_eq!(lines.len(), 2 * n_series, "one key per series");
        }
        // The quadriceps line rises to its peak at the third sample (SVG y grows downwards)
        // and its x coordinates increase with time.
        let q = &polylines(&svg, TAB10[0])
            .into_iter()
            .find(|l| l.len() == 5)
            .unwrap();
        let ymin = q.iter().map(|p| p.1).fold(f64::INFINITY, f64::min);
        assert_eq!(q[2].1, ymin, "{q:?}");
        assert!(q.windows(2).all(|w| w[1].0 > w[0].0), "{q:?}");
        let t = texts(&svg);
        for want in [
            "muscle force (N)",
            "contact force (BW)",
            "time (s)",
            "quadriceps",
            "hamstrings",
            "tibiofemoral",
            "contact",
        ] {
            assert!(t.iter().any(|s| s == want), "{want} not in {t:?}");
        }
        // The band's legend entry in each panel, its time described once.
        assert_eq!(t.iter().filter(|s| *s == "stance").count(), 2, "{t:?}");
        assert_eq!(t.iter().filter(|s| *s == "time (s)").count(), 1, "{t:?}");
    }

    #[test]
    fn a_nan_is_a_gap_that_splits_the_line() {
        let a = [1.0, 2.0, f64::NAN, 4.0, 5.0];
        let s = [Series::new("a", &a)];
        let panels = [Panel {
            quantity: "x",
            unit: "",
            series: &s,
            caption: None,
        }];
        let fig = TimeSeries {
            time: &TIME,
            time_label: "time (s)",
            panels: &panels,
            bands: &[],
        };
        let svg = time_series_svg(&fig, (600, 300), None).unwrap();
        let lens: Vec<usize> = polylines(&svg, TAB10[0]).iter().map(Vec::len).collect();
        // Two runs of two samples each, and the 2-point legend key.
        assert_eq!(lens, vec![2, 2, 2], "{lens:?}");
        assert!(
            texts(&svg).iter().any(|s| s == "x"),
            "no unit, no parentheses"
        );
    }

    #[test]
    fn bad_series_are_refused_with_a_clear_message() {
        let ok = [1.0; 5];
        let nan = [f64::NAN; 5];
        let short = [1.0; 4];
        let inf = [1.0, f64::INFINITY, 1.0, 1.0, 1.0];
        let check = |values: &[f64], time: &[f64], want: &str| {
            let s = [Series::new("quadriceps", values)];
            let panels = [Panel {
                quantity: "muscle force",
                unit: "N",
                series: &s,
                caption: None,
            }];
            let fig = TimeSeries {
                time,
                time_label: "time (s)",
                panels: &panels,
                bands: &[],
            };
            let e = time_series_svg(&fig, (600, 300), None)
                .unwrap_err()
                .to_string();
            assert!(e.contains(want), "{e}");
            assert!(matches!(fig.validate(), Err(PlotError::InvalidInput(_))));
        };
        check(
            &nan,
            &TIME,
            "panel 0 (muscle force (N)), series 'quadriceps' has no finite value",
        );
        check(
            &short,
            &TIME,
            "series 'quadriceps' has 4 values for 5 times",
        );
        check(&inf, &TIME, "series 'quadriceps': value 1 is inf");
        check(&ok[..1], &TIME[..1], "1 time sample(s); at least 2");
        check(&[], &[], "0 time sample(s)");
        check(
            &ok,
            &[1.0, 2.0, 2.0, 3.0, 4.0],
            "time 2 (2) is not after time 1",
        );
        // No panels, an empty panel, an empty label, a reversed band.
        let mut fig = TimeSeries {
            time: &TIME,
            time_label: "time (s)",
            panels: &[],
            bands: &[],
        };
        assert!(fig.validate().unwrap_err().to_string().contains("no panel"));
        let empty = [Panel {
            quantity: "q",
            unit: "N",
            series: &[],
            caption: None,
        }];
        fig.panels = &empty;
        assert!(
            fig.validate()
                .unwrap_err()
                .to_string()
                .contains("has no series")
        );
        let unlabelled = [Series::new("", &ok)];
        let p = [Panel {
            series: &unlabelled,
            ..empty[0]
        }];
        fig.panels = &p;
        assert!(fig.validate().unwrap_err().to_string().contains("no label"));
        let s = [Series::new("s", &ok)];
        let p = [Panel {
            series: &s,
            ..empty[0]
        }];
        fig.panels = &p;
        let band = [Band {
            start: 2.0,
            end: 1.0,
            label: "stance",
        }];
        fig.bands = &band;
        assert!(fig.validate().unwrap_err().to_string().contains("band 0"));
    }

    #[test]
    fn the_y_range_holds_zero_and_the_data_with_a_margin() {
        let a = [100.0, 400.0];
        let s = [Series::new("a", &a)];
        let p = Panel {
            quantity: "q",
            unit: "N",
            series: &s,
            caption: None,
        };
        assert_eq!(p.y_range(), (0.0, 420.0));
        let b = [-100.0, 300.0];
        let s = [Series::new("b", &b)];
        assert_eq!(Panel { series: &s, ..p }.y_range(), (-120.0, 320.0));
        let z = [0.0, 0.0];
        let s = [Series::new("z", &z)];
        assert_eq!(Panel { series: &s, ..p }.y_range(), (0.0, 1.0));
    }
}
