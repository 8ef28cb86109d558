//! # arthro-plot
//!
//! SVG figures of arthro's results, drawn with plotters: the contact **pressure map** of an
//! insert seen from above (the tibial frame's x-y plane, millimetres: +x lateral and +y anterior
//! for a right knee), each triangle filled by its pressure on the viridis colour map, the
//! triangles out of contact in light grey, the insert's outline, the centre of pressure marked
//! with a cross, and a colour bar in MPa. Several maps side by side share one colour scale and
//! one extent ([`pressure_maps_svg`]), so that their colours compare.
//!
//! The maps are drawn into any plotters drawing area ([`draw_pressure_map`],
//! [`draw_colour_bar`]), so that a study places them in its own figures, or into a whole SVG
//! document ([`pressure_map_svg`]). plotters' SVG backend writes text as `<text>` elements: no
//! font file is needed.
//!
//! The **time-series figure** ([`time_series`]: [`TimeSeries`], [`time_series_svg`]) stacks
//! panels on one time axis, each with its named series, the quantity and unit on its y axis, a
//! legend and optional shaded bands (a stance phase).
//!
//! ```
//! use arthro_plot::{PressureMap, pressure_map_svg};
//!
//! // Two triangles of a 10 mm square, one in contact at 4 MPa.
//! let points = [[0.0, 0.0, 0.0], [10.0, 0.0, 0.0], [10.0, 10.0, 0.0], [0.0, 10.0, 0.0]];
//! let triangles = [[0, 1, 2], [0, 2, 3]];
//! let pressure = [4.0, 0.0];
//! let map = PressureMap {
//!     points: &points,
//!     triangles: &triangles,
//!     pressure_mpa: &pressure,
//!     cop_mm: Some([6.7, 3.3]),
//!     caption: Some("one pose"),
//! };
//! let svg = pressure_map_svg(&map, (520, 420), None)?;
//! assert!(svg.starts_with("<svg") && svg.contains("MPa"));
//! # Ok::<(), arthro_plot::PlotError>(())
//! ```
#![deny(missing_docs)]

use std::collections::HashMap;

pub mod time_series;
pub use time_series::{
    Band, Panel, Series, TAB10, TimeSeries, draw_time_series, draw_time_series_panel,
    time_series_svg,
};

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::colors::colormaps::ViridisRGB;

/// The fill of a triangle out of contact (pressure 0).
pub const NO_CONTACT: RGBColor = RGBColor(225, 225, 225);

/// The font of the maps' text.
pub const FONT: &str = "sans-serif";

/// What went wrong: the data (lengths, indices, values) or the drawing backend; the message
/// names the figure kind (`pressure map`, `time series`) and the bad value.
#[derive(Debug, Clone, PartialEq)]
pub enum PlotError {
    /// The map's data cannot be drawn; the message says which value.
    InvalidInput(String),
    /// The backend failed; its message.
    Draw(String),
}

impl std::fmt::Display for PlotError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::InvalidInput(m) => write!(f, "{m}"),
            Self::Draw(m) => write!(f, "drawing failed: {m}"),
        }
    }
}

impl std::error::Error for PlotError {}

fn draw_error<E: std::error::Error + Send + Sync>(e: DrawingAreaErrorKind<E>) -> PlotError {
    PlotError::Draw(e.to_string())
}

/// One insert's pressures: the surface in the tibial frame (mm; only x and y are drawn), one
/// pressure per triangle (MPa, 0 out of contact), the centre of pressure (x, y in mm) and an
/// optional caption over the map.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PressureMap<'a> {
    /// Vertex coordinates (mm), tibial frame.
    pub points: &'a [[f64; 3]],
    /// Triangles as indices into [`Self::points`].
    pub triangles: &'a [[u32; 3]],
    /// Pressure of each triangle (MPa), finite and not negative.
    pub pressure_mpa: &'a [f64],
    /// Centre of pressure (x, y in mm), `None` without contact.
    pub cop_mm: Option<[f64; 2]>,
    /// Caption over the map.
    pub caption: Option<&'a str>,
}

/// The drawn window of a map in the x-y plane (mm): `[x_min, x_max, y_min, y_max]`.
pub type Extent = [f64; 4];

impl PressureMap<'_> {
    /// Checks lengths, indices and values.
    ///
    /// # Errors
    /// [`PlotError::InvalidInput`] naming the first bad value.
    pub fn validate(&self) -> Result<(), PlotError> {
        let bad = |m: String| Err(PlotError::InvalidInput(format!("pressure map: {m}")));
        if self.triangles.is_empty() {
            return bad("the map has no triangles".into());
        }
        if self.pressure_mpa.len() != self.triangles.len() {
            return bad(format!(
                "{} pressures for {} triangles",
                self.pressure_mpa.len(),
                self.triangles.len()
            ));
        }
        let n = self.points.len();
        for (t, tri) in self.triangles.iter().enumerate() {
            if let Some(v) = tri.iter().find(|&&v| v as usize >= n) {
                return bad(format!("triangle {t} names point {v} of {n}"));
            }
        }
        if let Some(i) = self
            .points
            .iter()
            .position(|p| !p.iter().all(|x| x.is_finite()))
        {
            return bad(format!("point {i} is not finite"));
        }
        if let Some(t) = self
            .pressure_mpa
            .iter()
            .position(|p| !p.is_finite() || *p < 0.0)
        {
            return bad(format!(
                "the pressure of triangle {t} is {} MPa (finite and >= 0 expected)",
                self.pressure_mpa[t]
            ));
        }
        if let Some(c) = self.cop_mm
            && !c.iter().all(|x| x.is_finite())
        {
            return bad("the centre of pressure is not finite".into());
        }
        Ok(())
    }

    /// The largest pressure (MPa).
    pub fn peak_mpa(&self) -> f64 {
        self.pressure_mpa.iter().copied().fold(0.0, f64::max)
    }

    /// The bounding window of the points in x and y (mm).
    pub fn extent(&self) -> Extent {
        self.points.iter().fold(
            [
                f64::INFINITY,
                f64::NEG_INFINITY,
                f64::INFINITY,
                f64::NEG_INFINITY,
            ],
            |e, p| {
                [
                    e[0].min(p[0]),
                    e[1].max(p[0]),
                    e[2].min(p[1]),
                    e[3].max(p[1]),
                ]
            },
        )
    }

    /// Edges that belong to one triangle only: the outline (and any holes).
    fn boundary_edges(&self) -> Vec<(u32, u32)> {
        let mut count: HashMap<(u32, u32), u32> = HashMap::new();
        for t in self.triangles {
            for k in 0..3 {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                *count.entry((a.min(b), a.max(b))).or_default() += 1;
            }
        }
        let mut edges: Vec<_> = count
            .into_iter()
            .filter(|&(_, n)| n == 1)
            .map(|(e, _)| e)
            .collect();
        edges.sort_unstable();
        edges
    }
}

/// The colour of `p` MPa on a scale from 0 to `max_mpa` (viridis; [`NO_CONTACT`] at 0).
pub fn pressure_colour(p: f64, max_mpa: f64) -> RGBColor {
    if p <= 0.0 {
        NO_CONTACT
    } else {
        ViridisRGB::get_color_normalized(p.min(max_mpa), 0.0, max_mpa)
    }
}

/// A colour scale's upper end: the peak, or 1 MPa when nothing is in contact.
fn scale_top(peak: f64) -> f64 {
    if peak > 0.0 { peak } else { 1.0 }
}

/// `extent` grown about its centre to the aspect of `pixels` (width, height), so that a
/// millimetre is as long in x as in y, with a 2 % margin.
fn equal_aspect(extent: Extent, pixels: (u32, u32)) -> Extent {
    let (w, h) = (f64::from(pixels.0.max(1)), f64::from(pixels.1.max(1)));
    let (cx, cy) = ((extent[0] + extent[1]) / 2.0, (extent[2] + extent[3]) / 2.0);
    let (dx, dy) = (
        (extent[1] - extent[0]).max(1e-9),
        (extent[3] - extent[2]).max(1e-9),
    );
    let mm_per_px = (dx / w).max(dy / h) * 1.04;
    let (hx, hy) = (mm_per_px * w / 2.0, mm_per_px * h / 2.0);
    [cx - hx, cx + hx, cy - hy, cy + hy]
}

const X_LABEL_PX: u32 = 40;
const Y_LABEL_PX: u32 = 50;
const MARGIN_PX: u32 = 8;
const CAPTION_PX: u32 = 16;

/// Draws `map` into `area` on the colour scale 0..`max_mpa`, within `extent` (mm; grown to an
/// equal aspect) or the map's own.
///
/// # Errors
/// [`PlotError::InvalidInput`] for bad data or a scale top that is not finite and > 0;
/// [`PlotError::Draw`] if the backend fails.
pub fn draw_pressure_map<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    map: &PressureMap,
    max_mpa: f64,
    extent: Option<Extent>,
) -> Result<(), PlotError>
where
    DB::ErrorType: 'static,
{
    map.validate()?;
    if !(max_mpa.is_finite() && max_mpa > 0.0) {
        return Err(PlotError::InvalidInput(format!(
            "pressure map: colour scale top {max_mpa} MPa (finite and > 0 expected)"
        )));
    }
    let (w, h) = area.dim_in_pixel();
    let caption = if map.caption.is_some() {
        CAPTION_PX + 6
    } else {
        0
    };
    let plot_px = (
        w.saturating_sub(Y_LABEL_PX + 2 * MARGIN_PX),
        h.saturating_sub(X_LABEL_PX + 2 * MARGIN_PX + caption),
    );
    let e = equal_aspect(extent.unwrap_or_else(|| map.extent()), plot_px);
    let mut builder = ChartBuilder::on(area);
    builder
        .margin(MARGIN_PX)
        .x_label_area_size(X_LABEL_PX)
        .y_label_area_size(Y_LABEL_PX);
    if let Some(c) = map.caption {
        builder.caption(c, (FONT, CAPTION_PX));
    }
    let mut chart = builder
        .build_cartesian_2d(e[0]..e[1], e[2]..e[3])
        .map_err(draw_error)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc("x (mm)")
        .y_desc("y (mm)")
        .label_style((FONT, 12))
        .draw()
        .map_err(draw_error)?;
    let xy = |i: u32| {
        let p = map.points[i as usize];
        (p[0], p[1])
    };
    chart
        .draw_series(map.triangles.iter().zip(map.pressure_mpa).map(|(t, &p)| {
            Polygon::new(
                vec![xy(t[0]), xy(t[1]), xy(t[2])],
                pressure_colour(p, max_mpa).filled(),
            )
        }))
        .map_err(draw_error)?;
    chart
        .draw_series(
            map.boundary_edges()
                .into_iter()
                .map(|(a, b)| PathElement::new(vec![xy(a), xy(b)], BLACK.stroke_width(1))),
        )
        .map_err(draw_error)?;
    if let Some([x, y]) = map.cop_mm {
        chart
            .draw_series(std::iter::once(Cross::new((x, y), 6, RED.stroke_width(2))))
            .map_err(draw_error)?;
    }
    Ok(())
}

/// Draws a vertical colour bar for 0..`max_mpa` into `area`, labelled in MPa.
///
/// # Errors
/// [`PlotError::InvalidInput`] for a top that is not finite and > 0; [`PlotError::Draw`].
pub fn draw_colour_bar<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    max_mpa: f64,
) -> Result<(), PlotError>
where
    DB::ErrorType: 'static,
{
    if !(max_mpa.is_finite() && max_mpa > 0.0) {
        return Err(PlotError::InvalidInput(format!(
            "pressure map: colour scale top {max_mpa} MPa (finite and > 0 expected)"
        )));
    }
    let mut chart = ChartBuilder::on(area)
        .margin_top(MARGIN_PX + CAPTION_PX + 6)
        .margin_bottom(MARGIN_PX + X_LABEL_PX)
        .margin_left(4)
        .y_label_area_size(0)
        .right_y_label_area_size(56)
        .build_cartesian_2d(0.0..1.0, 0.0..max_mpa)
        .map_err(draw_error)?
        .set_secondary_coord(0.0..1.0, 0.0..max_mpa);
    chart
        .configure_secondary_axes()
        .y_desc("pressure (MPa)")
        .label_style((FONT, 12))
        .draw()
        .map_err(draw_error)?;
    const STEPS: usize = 64;
    chart
        .draw_series((0..STEPS).map(|k| {
            let (lo, hi) = (
                max_mpa * k as f64 / STEPS as f64,
                max_mpa * (k + 1) as f64 / STEPS as f64,
            );
            Rectangle::new(
                [(0.0, lo), (1.0, hi)],
                pressure_colour((lo + hi) / 2.0, max_mpa).filled(),
            )
        }))
        .map_err(draw_error)?;
    Ok(())
}

/// One SVG document of `maps` side by side (one extent, one colour scale from 0 to the largest
/// peak) with one colour bar on the right, `size` pixels, an optional `title` on top.
///
/// # Errors
/// [`PlotError::InvalidInput`] for no maps or bad data; [`PlotError::Draw`].
pub fn pressure_maps_svg(
    maps: &[PressureMap],
    size: (u32, u32),
    title: Option<&str>,
) -> Result<String, PlotError> {
    if maps.is_empty() {
        return Err(PlotError::InvalidInput(
            "pressure map: no map to draw".into(),
        ));
    }
    for m in maps {
        m.validate()?;
    }
    let top = scale_top(maps.iter().map(PressureMap::peak_mpa).fold(0.0, f64::max));
    let extent = maps.iter().map(PressureMap::extent).fold(
        [
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ],
        |a, e| {
            [
                a[0].min(e[0]),
                a[1].max(e[1]),
                a[2].min(e[2]),
                a[3].max(e[3]),
            ]
        },
    );
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, size).into_drawing_area();
        root.fill(&WHITE).map_err(draw_error)?;
        let body = match title {
            Some(t) => root.titled(t, (FONT, 18)).map_err(draw_error)?,
            None => root.clone(),
        };
        let (w, _) = body.dim_in_pixel();
        let (panels, bar) = body.split_horizontally(w.saturating_sub(90));
        let cells = panels.split_evenly((1, maps.len()));
        for (cell, map) in cells.iter().zip(maps) {
            draw_pressure_map(cell, map, top, Some(extent))?;
        }
        draw_colour_bar(&bar, top)?;
        root.present().map_err(draw_error)?;
    }
    Ok(svg)
}

/// One SVG document of one map with its colour bar (0 to the map's peak), `size` pixels, an
/// optional `title` on top.
///
/// # Errors
/// As [`pressure_maps_svg`].
pub fn pressure_map_svg(
    map: &PressureMap,
    size: (u32, u32),
    title: Option<&str>,
) -> Result<String, PlotError> {
    pressure_maps_svg(std::slice::from_ref(map), size, title)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn strip() -> (Vec<[f64; 3]>, Vec<[u32; 3]>) {
        // A 4 x 1 strip of 8 triangles.
        let mut points = Vec::new();
        for i in 0..5 {
            points.push([i as f64, 0.0, 0.0]);
            points.push([i as f64, 1.0, 0.0]);
        }
        let mut tris = Vec::new();
        for i in 0..4u32 {
            tris.push([2 * i, 2 * i + 2, 2 * i + 3]);
            tris.push([2 * i, 2 * i + 3, 2 * i + 1]);
        }
        (points, tris)
    }

    #[test]
    fn the_outline_of_a_strip_is_its_ten_boundary_edges() {
        let (points, triangles) = strip();
        let p = vec![0.0; 8];
        let map = PressureMap {
            points: &points,
            triangles: &triangles,
            pressure_mpa: &p,
            cop_mm: None,
            caption: None,
        };
        // 4 + 4 long sides and the 2 ends; the 7 inner diagonals and 3 rungs are shared.
        assert_eq!(map.boundary_edges().len(), 10);
    }

    #[test]
    fn colours_run_from_viridis_dark_to_yellow_and_grey_out_of_contact() {
        assert_eq!(pressure_colour(0.0, 5.0), NO_CONTACT);
        // matplotlib's viridis ends: #440154 and #fde725.
        let lo = pressure_colour(1e-12, 5.0);
        let hi = pressure_colour(5.0, 5.0);
        assert!(lo.0 < 80 && lo.1 < 10 && lo.2 > 70, "{lo:?}");
        assert!(hi.0 > 240 && hi.1 > 220 && hi.2 < 50, "{hi:?}");
        assert_eq!(pressure_colour(9.0, 5.0), hi, "clipped at the top");
    }

    #[test]
    fn equal_aspect_keeps_a_millimetre_square() {
        let e = equal_aspect([0.0, 40.0, 0.0, 10.0], (400, 400));
        let (dx, dy) = (e[1] - e[0], e[3] - e[2]);
        assert!((dx - dy).abs() < 1e-9 && dx >= 40.0);
        assert!(e[0] <= 0.0 && e[1] >= 40.0 && e[2] <= 0.0 && e[3] >= 10.0);
    }

    #[test]
    fn bad_data_is_refused_with_the_value() {
        let (points, triangles) = strip();
        let neg = [1.0, -1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
        let map = PressureMap {
            points: &points,
            triangles: &triangles,
            pressure_mpa: &neg,
            cop_mm: None,
            caption: None,
        };
        let e = map.validate().unwrap_err().to_string();
        assert!(e.contains("triangle 1 is -1 MPa"), "{e}");
        let short = [1.0];
        let e = PressureMap {
            pressure_mpa: &short,
            ..map
        }
        .validate()
        .unwrap_err()
        .to_string();
        assert!(e.contains("1 pressures for 8 triangles"), "{e}");
        assert!(pressure_maps_svg(&[], (100, 100), None).is_err());
    }
}
