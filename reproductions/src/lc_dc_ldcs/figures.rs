//! Figures 2 and 3 as SVG (plotters' SVG backend writes text as SVG `<text>` elements, so no
//! font file is needed).

use std::path::{Path, PathBuf};

use plotters::prelude::*;

use super::tables::{BOUND_AP_MM, BOUND_IE_DEG, COMPONENTS, Computed, unit};
use super::{SCENARIOS, label};
use arthro::plot::{PressureMap, pressure_maps_svg};

use crate::Error;
use crate::implant::LoadedImplant;
use crate::study::figure::{
    BLUE, GREEN, PanelLayout, RED, box_key, legend_box, line_key, panel, svg_figure,
};
use crate::study::write_file;

const COLOURS: [RGBColor; 3] = [BLUE, RED, GREEN];
const BAND: RGBColor = RGBColor(215, 215, 215);

/// The panels of Figure 2.
const GRID: PanelLayout = PanelLayout {
    caption_px: 16,
    margin: 10,
    x_label_area: 25,
    y_label_area: 55,
};

/// The single panels of Figure 3 (the caption is the figure's title).
const SINGLE: PanelLayout = PanelLayout {
    caption_px: 20,
    margin: 15,
    x_label_area: 40,
    y_label_area: 60,
};

/// Measurement error of a component for Figure 2's grey band: 1 mm and 1 deg for the
/// fluoroscopic kinematics (Taylor et al. 2017, papers.md "Measurement errors"); `None` for
/// the loads, for which papers.md states no telemetry error.
fn measurement_error(unit: &str) -> Option<f64> {
    match unit {
        "mm" => Some(BOUND_AP_MM),
        "deg" => Some(BOUND_IE_DEG),
        _ => None,
    }
}

pub(crate) fn draw(
    c: &Computed,
    implant: &LoadedImplant,
    out: &Path,
) -> Result<Vec<PathBuf>, Error> {
    Ok(vec![
        figure2(c, out)?,
        figure3_cop(c, out)?,
        figure3_psd(c, out)?,
        pressure_maps(c, implant, out)?,
    ])
}

/// The insert's pressure at Figure 3's trial's peak measured axial load under LC, DC and LDCS,
/// side by side on one colour scale (arthro-plot): where each control puts the contact. The
/// pressures are the contact model's at each simulation's converged pose (normal pressure does
/// not depend on the friction state).
fn pressure_maps(c: &Computed, implant: &LoadedImplant, out: &Path) -> Result<PathBuf, Error> {
    let f = &c.pressure_frame;
    let points: Vec<[f64; 3]> = implant
        .insert_mesh
        .vertices()
        .iter()
        .map(|v| [v.x, v.y, v.z])
        .collect();
    let mut results = Vec::with_capacity(3);
    for q in &f.poses {
        let r = implant.model.evaluate(q, &mut implant.model.new_cache())?;
        results.push(r);
    }
    let captions: Vec<String> = SCENARIOS
        .iter()
        .zip(&results)
        .map(|(p, r)| {
            format!(
                "{}: {:.0} N, peak {:.1} MPa",
                label(*p),
                r.total.axial_force(),
                r.total.peak_pressure
            )
        })
        .collect();
    let maps: Vec<PressureMap> = results
        .iter()
        .zip(&captions)
        .map(|(r, caption)| PressureMap {
            points: &points,
            triangles: implant.insert_mesh.triangles(),
            pressure_mpa: &r.pressure,
            cop_mm: r.total.cop.map(|p| [p.x, p.y]),
            caption: Some(caption),
        })
        .collect();
    let title = format!(
        "Insert pressure at the peak measured axial load ({:.0} N) of {}, t = {:.2} s (red cross: centre of pressure)",
        f.axial_n, f.trial, f.time_s
    );
    let svg = pressure_maps_svg(&maps, (1500, 560), Some(&title)).map_err(|e| Error::Plot {
        file: PRESSURE_MAPS.to_string(),
        message: e.to_string(),
    })?;
    write_file(out, PRESSURE_MAPS, &svg)
}

/// The pressure-map figure's file name.
pub(crate) const PRESSURE_MAPS: &str = "figure_pressure_maps.svg";

fn figure2(c: &Computed, out: &Path) -> Result<PathBuf, Error> {
    let title =
        "Maximum absolute error per trial (bar: min to max over trials); grey: measurement error";
    svg_figure(
        out,
        "figure2_max_error.svg",
        (1400, 900),
        Some(title),
        |root| {
            for (ci, (area, comp)) in root.split_evenly((3, 4)).iter().zip(COMPONENTS).enumerate() {
                let u = unit(comp);
                let top = (0..3)
                    .map(|si| c.max_error[ci][si].1)
                    .chain(measurement_error(u))
                    .fold(0.0f64, f64::max)
                    .max(1e-9)
                    * 1.1;
                let mut chart = panel(area, comp.name(), GRID, -0.5f64..2.5f64, 0f64..top)?;
                chart
                    .configure_mesh()
                    .disable_x_mesh()
                    .x_labels(3)
                    .x_label_formatter(&|x| {
                        // Only the bar centres 0, 1, 2 get a name.
                        let i = x.round();
                        if (x - i).abs() > 1e-6 || i < 0.0 {
                            return String::new();
                        }
                        SCENARIOS
                            .get(i as usize)
                            .map(|p| label(*p).to_string())
                            .unwrap_or_default()
                    })
                    .y_desc(format!("max |error| ({u})"))
                    .draw()?;
                if let Some(band) = measurement_error(u) {
                    chart
                        .draw_series(std::iter::once(Rectangle::new(
                            [(-0.5, 0.0), (2.5, band)],
                            BAND.filled(),
                        )))?
                        .label(format!("measurement error ({band} {u})"))
                        .legend(box_key(BAND.filled()));
                }
                for (si, p) in SCENARIOS.iter().enumerate() {
                    let (lo, hi) = c.max_error[ci][si];
                    let x = si as f64;
                    let colour = COLOURS[si];
                    chart
                        .draw_series(std::iter::once(Rectangle::new(
                            [(x - 0.3, lo), (x + 0.3, hi)],
                            colour.filled(),
                        )))?
                        .label(label(*p))
                        .legend(box_key(colour.filled()));
                }
                if ci == 6 {
                    legend_box(&mut chart, Some(SeriesLabelPosition::UpperLeft), None)?;
                }
            }
            Ok(())
        },
    )
}

fn figure3_cop(c: &Computed, out: &Path) -> Result<PathBuf, Error> {
    let (trial, time, cops) = &c.figure3;
    let (t0, t1) = (
        time.first().copied().unwrap_or(0.0),
        time.last().copied().unwrap_or(1.0),
    );
    let all = cops.iter().flatten().copied();
    let lo = all.clone().fold(f64::INFINITY, f64::min);
    let hi = all.fold(f64::NEG_INFINITY, f64::max);
    let pad = ((hi - lo) * 0.05).max(0.5);
    svg_figure(out, "figure3_cop.svg", (900, 500), None, |root| {
        let mut chart = panel(
            root,
            &format!("AP centre of pressure, {trial}"),
            SINGLE,
            t0..t1.max(t0 + 1e-6),
            (lo - pad)..(hi + pad),
        )?;
        chart
            .configure_mesh()
            .x_desc("time (s)")
            .y_desc("AP CoP (mm, + anterior)")
            .draw()?;
        for (si, p) in SCENARIOS.iter().enumerate() {
            let colour = COLOURS[si];
            chart
                .draw_series(LineSeries::new(
                    time.iter().copied().zip(cops[si].iter().copied()),
                    colour.stroke_width(2),
                ))?
                .label(label(*p))
                .legend(line_key(colour.stroke_width(2), 20));
        }
        legend_box(&mut chart, None, None)
    })
}

fn figure3_psd(c: &Computed, out: &Path) -> Result<PathBuf, Error> {
    let trial = &c.figure3.0;
    let curves: Vec<(usize, Vec<(f64, f64)>)> = c
        .psd
        .iter()
        .filter(|p| &p.trial == trial)
        .map(|p| {
            let pts = p
                .freqs_hz
                .iter()
                .zip(&p.psd)
                .filter(|(f, v)| **f > 0.0 && **v > 0.0)
                .map(|(f, v)| (*f, *v))
                .collect();
            (p.scenario, pts)
        })
        .collect();
    let pts = curves.iter().flat_map(|(_, p)| p.iter());
    let f_max = pts.clone().map(|p| p.0).fold(1.0, f64::max);
    let y_lo = pts
        .clone()
        .map(|p| p.1)
        .fold(f64::INFINITY, f64::min)
        .min(1.0);
    let y_hi = pts
        .map(|p| p.1)
        .fold(f64::NEG_INFINITY, f64::max)
        .max(y_lo * 10.0);
    svg_figure(out, "figure3_psd.svg", (900, 500), None, |root| {
        let mut chart = panel(
            root,
            &format!("PSD of the AP centre of pressure (Welch), {trial}"),
            PanelLayout {
                y_label_area: 70,
                ..SINGLE
            },
            0f64..f_max,
            (y_lo * 0.5..y_hi * 2.0).log_scale(),
        )?;
        chart
            .configure_mesh()
            .x_desc("frequency (Hz)")
            .y_desc("PSD (mm^2/Hz)")
            .y_label_formatter(&|v| format!("{v:.0e}"))
            .draw()?;
        chart
            .draw_series(LineSeries::new(
                [(6.0, y_lo * 0.5), (6.0, y_hi * 2.0)],
                BLACK.mix(0.5).stroke_width(1),
            ))?
            .label("6 Hz (filter cut-off, jitter band above)")
            .legend(line_key(BLACK.mix(0.5), 20));
        for (si, pts) in curves {
            let colour = COLOURS[si];
            chart
                .draw_series(LineSeries::new(pts, colour.stroke_width(2)))?
                .label(label(SCENARIOS[si]))
                .legend(line_key(colour.stroke_width(2), 20));
        }
        legend_box(&mut chart, None, None)
    })
}
