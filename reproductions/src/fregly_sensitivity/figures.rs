//! Figures 2-5 as SVG: medial and lateral contact force over the cycle, the nominal curve and
//! the range over the offsets of each panel's DOF shaded (plotters' SVG backend writes text as
//! `<text>` elements, so no font file is needed).

use std::path::{Path, PathBuf};

use plotters::prelude::*;

use super::sims::{Run, SPLITS, TABLE3_DOFS, TABLE12_DOFS};
use crate::Error;
use crate::study::figure::{
    BLUE, PanelLayout, RED, box_key, legend_box, line_key, panel, svg_figure,
};

const SIDE_COLOURS: [RGBColor; 2] = [BLUE, RED];
const SIDE_NAMES: [&str; 2] = ["medial", "lateral"];

/// One panel: a title and the runs whose range is shaded.
struct Panel<'a> {
    title: String,
    runs: Vec<&'a Run>,
}

/// Per frame, the smallest and largest value of `side`'s force over the nominal and `runs`
/// (frames that failed in a run are left out of that run's contribution).
fn band(nominal: &Run, runs: &[&Run], side: usize) -> Vec<(f64, f64)> {
    (0..nominal.contact.len())
        .map(|k| {
            let mut lo = f64::INFINITY;
            let mut hi = f64::NEG_INFINITY;
            for r in std::iter::once(nominal).chain(runs.iter().copied()) {
                if r.contact.len() > k && r.contact.valid[k] {
                    let v = r.contact.force[side][k];
                    if v.is_finite() {
                        lo = lo.min(v);
                        hi = hi.max(v);
                    }
                }
            }
            (lo, hi)
        })
        .collect()
}

/// The cycle in percent, 0 to 100, from the nominal run's time base.
fn cycle_pct(nominal: &Run) -> Vec<f64> {
    let t: Vec<f64> = nominal
        .output
        .as_ref()
        .map(|s| s.output.time_s().to_vec())
        .unwrap_or_default();
    let (t0, t1) = (
        t.first().copied().unwrap_or(0.0),
        t.last().copied().unwrap_or(1.0),
    );
    let span = (t1 - t0).max(1e-12);
    t.iter().map(|x| 100.0 * (x - t0) / span).collect()
}

fn figure(
    nominal: &Run,
    panels: &[Panel<'_>],
    layout: (usize, usize),
    title: &str,
    out: &Path,
    name: &str,
) -> Result<PathBuf, Error> {
    const LAYOUT: PanelLayout = PanelLayout {
        caption_px: 16,
        margin: 10,
        x_label_area: 35,
        y_label_area: 60,
    };
    let x = cycle_pct(nominal);
    let size = (480 * layout.1 as u32, 360 * layout.0 as u32 + 40);
    svg_figure(out, name, size, Some(title), |root| {
        for (pi, (area, panel_)) in root.split_evenly(layout).iter().zip(panels).enumerate() {
            let bands = [
                band(nominal, &panel_.runs, 0),
                band(nominal, &panel_.runs, 1),
            ];
            let top = bands
                .iter()
                .flatten()
                .map(|b| b.1)
                .filter(|v| v.is_finite())
                .fold(1.0f64, f64::max)
                * 1.3;
            let mut chart = panel(area, &panel_.title, LAYOUT, 0f64..100f64, 0f64..top)?;
            chart
                .configure_mesh()
                .light_line_style(WHITE)
                .x_desc("gait cycle (%)")
                .y_desc("contact force (N)")
                .draw()?;
            for side in 0..2 {
                let colour = SIDE_COLOURS[side];
                let pts: Vec<(f64, (f64, f64))> = x
                    .iter()
                    .copied()
                    .zip(bands[side].iter().copied())
                    .filter(|(_, (lo, hi))| lo.is_finite() && hi.is_finite())
                    .collect();
                let mut polygon: Vec<(f64, f64)> =
                    pts.iter().map(|(t, (_, hi))| (*t, *hi)).collect();
                polygon.extend(pts.iter().rev().map(|(t, (lo, _))| (*t, *lo)));
                chart
                    .draw_series(std::iter::once(Polygon::new(
                        polygon,
                        colour.mix(0.25).filled(),
                    )))?
                    .label(format!("{} range", SIDE_NAMES[side]))
                    .legend(box_key(colour.mix(0.25).filled()));
            }
            for side in 0..2 {
                let colour = SIDE_COLOURS[side];
                let line: Vec<(f64, f64)> = x
                    .iter()
                    .copied()
                    .zip(nominal.contact.force[side].iter().copied())
                    .zip(&nominal.contact.valid)
                    .filter(|((_, v), ok)| **ok && v.is_finite())
                    .map(|(p, _)| p)
                    .collect();
                chart
                    .draw_series(LineSeries::new(line, colour.stroke_width(2)))?
                    .label(format!("{} nominal", SIDE_NAMES[side]))
                    .legend(line_key(colour.stroke_width(2), 20));
            }
            if pi == 0 {
                legend_box(&mut chart, Some(SeriesLabelPosition::UpperRight), None)?;
            }
        }
        Ok(())
    })
}

fn unit(label: &str) -> &'static str {
    match label {
        "AP" | "SI" | "ML" => "mm",
        _ => "deg",
    }
}

/// Draws `figure2.svg` ... `figure5.svg` (analyses 1-4) into `out`.
pub(crate) fn draw(nominal: &Run, runs: &[Run], out: &Path) -> Result<Vec<PathBuf>, Error> {
    let of = |analysis: u8, label: &str| -> Vec<&Run> {
        runs.iter()
            .filter(|r| r.case.analysis == analysis && r.case.label == label)
            .collect()
    };
    let offset_panels = |analysis: u8, dofs: &[(&'static str, arthro::geometry::Dof)], mag: f64| {
        dofs.iter()
            .map(|(label, _)| Panel {
                title: format!("{label} offset +-{mag} {}", unit(label)),
                runs: of(analysis, label),
            })
            .collect::<Vec<_>>()
    };
    let mut files = Vec::new();
    files.push(figure(
        nominal,
        &offset_panels(1, &TABLE12_DOFS, 0.1),
        (2, 3),
        "Figure 2: all DOFs prescribed, offsets +-0.1 mm or deg (analysis 1); shaded: range over nominal and offsets",
        out,
        "figure2.svg",
    )?);
    files.push(figure(
        nominal,
        &offset_panels(2, &TABLE12_DOFS, 0.5),
        (2, 3),
        "Figure 3: all DOFs prescribed, offsets +-0.5 mm or deg (analysis 2); shaded: range over nominal and offsets",
        out,
        "figure3.svg",
    )?);
    files.push(figure(
        nominal,
        &offset_panels(3, &TABLE3_DOFS, 0.5),
        (1, 3),
        "Figure 4: SI, VV, ML load-controlled, offsets +-0.5 on AP, IE, FE (analysis 3); shaded: range over nominal and offsets",
        out,
        "figure4.svg",
    )?);
    let split_panels: Vec<Panel<'_>> = SPLITS
        .iter()
        .map(|(label, _)| Panel {
            title: format!("constant {label} medial-lateral split"),
            runs: of(4, label),
        })
        .collect();
    files.push(figure(
        nominal,
        &split_panels,
        (1, 2),
        "Figure 5: load control with a constant medial-lateral split (analysis 4); shaded: range from nominal to split",
        out,
        "figure5.svg",
    )?);
    Ok(files)
}
