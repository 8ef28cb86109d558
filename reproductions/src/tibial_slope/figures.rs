//! Figures in the manner of the paper's Figures 4, 5 and 7 (one curve per slope over the cycle,
//! walking and squat side by side) and a summary of the sweep, as SVG (text as SVG `<text>`, no
//! font file needed).
//!
//! - `figure4_kinematics_cop.svg`: femoral AP translation relative to the tibial component, and
//!   the medial and lateral AP centres of pressure;
//! - `figure5_contact_forces.svg`: total AP and axial contact force;
//! - `figure7_contact_moments.svg`: FE, AA and IE contact moments;
//! - `sweep_summary.svg`: every output of `sweep.csv` against the slope.

use std::path::{Path, PathBuf};

use plotters::prelude::*;

use super::run::{Batch, Series};
use super::tables::{Computed, OUTPUTS};
use crate::Error;
use crate::study::figure::{
    PanelLayout, SweepPoint, legend_box, line_key, padded_range, panel, slope_colour, svg_figure,
    sweep_summary,
};

type Pick = fn(&Series) -> &[f64];

pub(crate) fn draw(b: &Batch, c: &Computed, out: &Path) -> Result<Vec<PathBuf>, Error> {
    let fig4: [(&str, Pick); 3] = [
        ("femoral AP translation (mm, + anterior)", |s| &s.ap_mm),
        ("medial CoP AP (mm, + anterior)", |s| &s.cop_medial_ap_mm),
        ("lateral CoP AP (mm, + anterior)", |s| &s.cop_lateral_ap_mm),
    ];
    let fig5: [(&str, Pick); 2] = [
        ("AP contact force (N, + anterior on tibia)", |s| {
            &s.force_ap_n
        }),
        ("axial contact force F_z (N, - compression)", |s| {
            &s.force_si_n
        }),
    ];
    let fig7: [(&str, Pick); 3] = [
        ("FE contact moment (N m)", |s| &s.moment_fe_nm),
        ("AA contact moment (N m)", |s| &s.moment_aa_nm),
        ("IE contact moment (N m)", |s| &s.moment_ie_nm),
    ];
    Ok(vec![
        grid(
            b,
            out,
            "figure4_kinematics_cop.svg",
            "Femoral AP translation and AP centres of pressure (tibial component frame) per posterior tibial slope",
            &fig4,
        )?,
        grid(
            b,
            out,
            "figure5_contact_forces.svg",
            "Total contact forces on the tibial component per posterior tibial slope",
            &fig5,
        )?,
        grid(
            b,
            out,
            "figure7_contact_moments.svg",
            "Contact moments on the tibial component (at its origin) per posterior tibial slope",
            &fig7,
        )?,
        summary(c, b, out)?,
    ])
}

/// Converged frames of one series as (% of cycle, value).
fn points(time: &[f64], s: &Series, pick: Pick) -> Vec<(f64, f64)> {
    let (t0, t1) = (
        time.first().copied().unwrap_or(0.0),
        time.last().copied().unwrap_or(1.0),
    );
    let span = (t1 - t0).max(1e-9);
    pick(s)
        .iter()
        .enumerate()
        .filter(|(k, v)| s.converged.get(*k).copied().unwrap_or(false) && v.is_finite())
        .map(|(k, v)| (100.0 * (time[k] - t0) / span, *v))
        .collect()
}

fn grid(
    b: &Batch,
    out: &Path,
    name: &str,
    title: &str,
    rows: &[(&str, Pick)],
) -> Result<PathBuf, Error> {
    const LAYOUT: PanelLayout = PanelLayout {
        caption_px: 15,
        margin: 10,
        x_label_area: 35,
        y_label_area: 60,
    };
    let cols = b.activities.len().max(1);
    let size = (700 * cols as u32, 330 * rows.len() as u32 + 40);
    svg_figure(out, name, size, Some(title), |root| {
        let panels = root.split_evenly((rows.len(), cols));
        let n = b.slopes_deg.len();
        for (ri, (label, pick)) in rows.iter().enumerate() {
            for (ai, a) in b.activities.iter().enumerate() {
                let area = &panels[ri * cols + ai];
                let curves: Vec<(usize, Vec<(f64, f64)>)> = a
                    .per_slope
                    .iter()
                    .enumerate()
                    .filter_map(|(si, r)| {
                        r.as_ref()
                            .ok()
                            .map(|ser| (si, points(&a.time_s, ser, *pick)))
                    })
                    .collect();
                let (lo, hi) = padded_range(curves.iter().flat_map(|(_, p)| p.iter().map(|q| q.1)));
                let caption = format!("{}: {label}", a.label);
                let mut chart = panel(area, &caption, LAYOUT, 0f64..100f64, lo..hi)?;
                chart
                    .configure_mesh()
                    .x_desc("cycle (%)")
                    .y_desc(
                        label
                            .split(" (")
                            .nth(1)
                            .map_or(String::new(), |u| format!("({}", u)),
                    )
                    .draw()?;
                for (si, pts) in curves {
                    let col = slope_colour(si, n);
                    chart
                        .draw_series(LineSeries::new(pts, col.stroke_width(2)))?
                        .label(format!("PTS {:+} deg", b.slopes_deg[si]))
                        .legend(line_key(col.stroke_width(2), 18));
                }
                if ri == 0 && ai == 0 {
                    legend_box(&mut chart, Some(SeriesLabelPosition::UpperRight), Some(11))?;
                }
            }
        }
        Ok(())
    })
}

fn summary(c: &Computed, b: &Batch, out: &Path) -> Result<PathBuf, Error> {
    let activities: Vec<&str> = b.activities.iter().map(|a| a.label).collect();
    let rows: Vec<SweepPoint<'_>> = c
        .sweep
        .iter()
        .map(|r| SweepPoint {
            activity: r.activity,
            slope_deg: r.slope_deg,
            values: &r.values[..],
        })
        .collect();
    sweep_summary(
        out,
        (1500, 800),
        (2, 5),
        &OUTPUTS,
        &b.slopes_deg,
        &activities,
        &rows,
    )
}
